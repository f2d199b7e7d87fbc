/* The arm model and its forward kinematics (include/uwmp/arm.h).
 *
 * FK is on the planner's hot path (N theta3 samples per waypoint, paper
 * §4), so the 3x3 arithmetic here is plain inline C; the linalg shim serves
 * the heavier operations (DLS, SVD) and the rpy conversions. */
#include <math.h>
#include <string.h>

#include "fault.h"
#include "uwmp/arm.h"
#include "uwmp/linalg.h"

#define PI 3.14159265358979323846
#define DEG (PI / 180.0)

/* Orthonormality tolerance of the tool rotation: |R R^T - I| entries. */
#define ARM_ORTHO_TOL 1e-9

/* No acceleration figure is published for the PA-10: each joint is given
 * the acceleration that reaches its top speed in this time (docs/arm.md). */
#define UWMP_PA10_FULL_SPEED_S 0.5

void uwmp_arm_default_pa10(uwmp_arm_t *arm)
{
    memset(arm, 0, sizeof *arm);
    strcpy(arm->name, "pa10-7c");
    arm->num_joints = 7;
    arm->redundant_joint = 2; /* theta3, paper eq. (2) */
    static const double alpha[7] = {-PI / 2, PI / 2, -PI / 2, PI / 2, -PI / 2, PI / 2, 0.0};
    static const double d_mm[7] = {317.0, 0.0, 450.0, 0.0, 480.0, 0.0, 70.0};
    static const double limit_deg[7] = {177.0, 91.0, 174.0, 137.0, 255.0, 165.0, 255.0};
    /* Rated joint speeds S1 S2 57, S3 E1 114, E2 W1 W2 360 deg/s and rated
     * torques (Mitsubishi's PA-10 specification, as tabulated by Bompos et
     * al. 2007; docs/arm.md). */
    static const double speed_rad_s[7] = {1.0, 1.0, 2.0, 2.0, 2.0 * PI, 2.0 * PI, 2.0 * PI};
    static const double effort_nm[7] = {232.0, 232.0, 100.0, 100.0, 14.5, 14.5, 14.5};
    for (int i = 0; i < 7; i++) {
        arm->dh[i] = (uwmp_dh_t){.alpha_rad = alpha[i], .a_mm = 0.0, .d_mm = d_mm[i]};
        arm->lower_rad[i] = -limit_deg[i] * DEG;
        arm->upper_rad[i] = limit_deg[i] * DEG;
        arm->max_velocity_rad_s[i] = speed_rad_s[i];
        arm->max_acceleration_rad_s2[i] = speed_rad_s[i] / UWMP_PA10_FULL_SPEED_S;
        arm->max_effort_nm[i] = effort_nm[i];
    }
    /* Base = B's origin; shoulder = frame 1 (joints 1, 2 axes meet there);
     * elbow = frame 3 (joint 4); wrist = frame 5 (axes 5, 6, 7 meet); tip =
     * tool frame 8. */
    static const int points[UWMP_ARM_POINTS] = {0, 1, 3, 5, 8};
    static const double radius_mm[UWMP_ARM_LINKS] = {60.0, 50.0, 45.0, 40.0};
    /* Drag cylinders: the link vectors' lengths (d1, d3, d5, d7) and, lacking
     * measured diameters, twice the collision radius. */
    static const double length_mm[UWMP_ARM_LINKS] = {317.0, 450.0, 480.0, 70.0};
    for (int m = 0; m < UWMP_ARM_POINTS; m++)
        arm->point_frame[m] = points[m];
    for (int m = 0; m < UWMP_ARM_LINKS; m++) {
        arm->link_radius_mm[m] = radius_mm[m];
        arm->drag_diameter_mm[m] = 2.0 * radius_mm[m];
        arm->drag_length_mm[m] = length_mm[m];
        arm->drag_cd[m] = UWMP_DEFAULT_DRAG_CD;
    }
    uwmp_pose_identity(&arm->tool);
}

uwmp_err_t uwmp_arm_validate(const uwmp_arm_t *arm, uwmp_fault_t *fault)
{
    if (!arm)
        return uwmp_fault(fault, UWMP_ERR_BAD_ARG, "arm", -1, "arm is NULL");
    const int n = arm->num_joints;
    if (n < 1 || n > UWMP_MAX_JOINTS)
        return uwmp_fault(fault, UWMP_ERR_RANGE, "num_joints", -1, "%d joints, expected 1..%d", n,
                          UWMP_MAX_JOINTS);
    if (arm->redundant_joint < 0 || arm->redundant_joint >= n)
        return uwmp_fault(fault, UWMP_ERR_RANGE, "redundant_joint", -1, "joint index %d, expected 0..%d",
                          arm->redundant_joint, n - 1);
    uwmp_err_t e;
    for (int i = 0; i < n; i++) {
        const double row[3] = {arm->dh[i].alpha_rad, arm->dh[i].a_mm, arm->dh[i].d_mm};
        if ((e = uwmp_check_finite(fault, "dh", i, row, 3)) ||
            (e = uwmp_check_range(fault, "lower_rad", i, arm->lower_rad[i], -2 * PI, 2 * PI)) ||
            (e = uwmp_check_range(fault, "upper_rad", i, arm->upper_rad[i], arm->lower_rad[i],
                                  2 * PI)) ||
            (e = uwmp_check_range(fault, "max_velocity_rad_s", i, arm->max_velocity_rad_s[i], 1e-6,
                                  1e6)) ||
            (e = uwmp_check_range(fault, "max_acceleration_rad_s2", i, arm->max_acceleration_rad_s2[i],
                                  1e-6, 1e8)) ||
            (e = uwmp_check_range(fault, "max_effort_nm", i, arm->max_effort_nm[i], 0, 1e9)))
            return e;
    }
    for (int k = 0; k < UWMP_ARM_POINTS; k++) {
        const int f = arm->point_frame[k];
        const int lo = k == 0 ? 0 : arm->point_frame[k - 1] + 1;
        if (f < lo || f > n + 1)
            return uwmp_fault(fault, UWMP_ERR_RANGE, "point_frame", k,
                              "frame %d, expected %d..%d (increasing, n+1 = tool)", f, lo, n + 1);
    }
    for (int m = 0; m < UWMP_ARM_LINKS; m++)
        if ((e = uwmp_check_range(fault, "link_radius_mm", m, arm->link_radius_mm[m], 1e-3, 1e4)) ||
            (e = uwmp_check_range(fault, "drag_diameter_mm", m, arm->drag_diameter_mm[m], 1e-3, 1e4)) ||
            (e = uwmp_check_range(fault, "drag_length_mm", m, arm->drag_length_mm[m], 1e-3, 1e5)) ||
            (e = uwmp_check_range(fault, "drag_cd", m, arm->drag_cd[m], 1e-3, 100.0)))
            return e;
    if ((e = uwmp_check_finite(fault, "tool", -1, arm->tool.r, 9)) ||
        (e = uwmp_check_finite(fault, "tool", -1, arm->tool.t_mm, 3)))
        return e;
    const double *r = arm->tool.r;
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) {
            const double dot = r[3 * i] * r[3 * j] + r[3 * i + 1] * r[3 * j + 1] +
                               r[3 * i + 2] * r[3 * j + 2];
            if (fabs(dot - (i == j)) > ARM_ORTHO_TOL)
                return uwmp_fault(fault, UWMP_ERR_RANGE, "tool", -1,
                                  "tool rotation is not orthonormal (row %d . row %d = %.17g)", i, j,
                                  dot);
        }
    const double det = r[0] * (r[4] * r[8] - r[5] * r[7]) - r[1] * (r[3] * r[8] - r[5] * r[6]) +
                       r[2] * (r[3] * r[7] - r[4] * r[6]);
    if (det < 0)
        return uwmp_fault(fault, UWMP_ERR_RANGE, "tool", -1, "tool rotation is a reflection");
    return UWMP_OK;
}

int uwmp_arm_first_outside_limits(const uwmp_arm_t *arm, const double q_rad[])
{
    for (int i = 0; i < arm->num_joints; i++)
        if (!(q_rad[i] >= arm->lower_rad[i] && q_rad[i] <= arm->upper_rad[i]))
            return i;
    return -1;
}

double uwmp_arm_drag_area_mm2(const uwmp_arm_t *arm, int link)
{
    if (link < 0 || link >= UWMP_ARM_LINKS)
        return 0.0;
    return arm->drag_diameter_mm[link] * arm->drag_length_mm[link]; /* eq. (8): a_j */
}

/* ---- poses ---- */

void uwmp_pose_identity(uwmp_pose_t *pose)
{
    static const uwmp_pose_t id = {{1, 0, 0, 0, 1, 0, 0, 0, 1}, {0, 0, 0}};
    *pose = id;
}

void uwmp_pose_from_xyz_rpy(uwmp_pose_t *pose, const double xyz_mm[3], const double rpy_rad[3])
{
    uwmp_la_rpy_to_rot(rpy_rad, pose->r);
    for (int i = 0; i < 3; i++)
        pose->t_mm[i] = xyz_mm[i];
}

void uwmp_pose_rpy(const uwmp_pose_t *pose, double rpy_rad[3])
{
    uwmp_la_rot_to_rpy(pose->r, rpy_rad);
}

static inline void rot_mul(const double a[9], const double b[9], double out[9])
{
    double o[9];
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++)
            o[3 * i + j] = a[3 * i] * b[j] + a[3 * i + 1] * b[3 + j] + a[3 * i + 2] * b[6 + j];
    memcpy(out, o, sizeof o);
}

static inline void rot_apply(const double a[9], const double v[3], double out[3])
{
    const double x = v[0], y = v[1], z = v[2];
    out[0] = a[0] * x + a[1] * y + a[2] * z;
    out[1] = a[3] * x + a[4] * y + a[5] * z;
    out[2] = a[6] * x + a[7] * y + a[8] * z;
}

void uwmp_pose_mul(const uwmp_pose_t *a, const uwmp_pose_t *b, uwmp_pose_t *out)
{
    uwmp_pose_t o;
    rot_mul(a->r, b->r, o.r);
    rot_apply(a->r, b->t_mm, o.t_mm);
    for (int i = 0; i < 3; i++)
        o.t_mm[i] += a->t_mm[i];
    *out = o;
}

void uwmp_pose_inverse(const uwmp_pose_t *a, uwmp_pose_t *out)
{
    uwmp_pose_t o;
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++)
            o.r[3 * i + j] = a->r[3 * j + i];
    rot_apply(o.r, a->t_mm, o.t_mm);
    for (int i = 0; i < 3; i++)
        o.t_mm[i] = -o.t_mm[i];
    *out = o;
}

void uwmp_pose_apply(const uwmp_pose_t *a, const double p_mm[3], double out_mm[3])
{
    double o[3];
    rot_apply(a->r, p_mm, o);
    for (int i = 0; i < 3; i++)
        out_mm[i] = o[i] + a->t_mm[i];
}

void uwmp_pose_error(const uwmp_pose_t *a, const uwmp_pose_t *b, double *err_mm, double *err_rad)
{
    const double dx = a->t_mm[0] - b->t_mm[0], dy = a->t_mm[1] - b->t_mm[1],
                 dz = a->t_mm[2] - b->t_mm[2];
    if (err_mm)
        *err_mm = sqrt(dx * dx + dy * dy + dz * dz);
    if (err_rad) {
        /* Angle of a^T b from its skew part and trace (accurate near 0 and pi). */
        double m[9];
        for (int i = 0; i < 3; i++)
            for (int j = 0; j < 3; j++)
                m[3 * i + j] = a->r[i] * b->r[j] + a->r[3 + i] * b->r[3 + j] + a->r[6 + i] * b->r[6 + j];
        const double sx = m[7] - m[5], sy = m[2] - m[6], sz = m[3] - m[1];
        const double s = 0.5 * sqrt(sx * sx + sy * sy + sz * sz);
        const double c = 0.5 * (m[0] + m[4] + m[8] - 1.0);
        *err_rad = atan2(s, c);
    }
}

/* ---- forward kinematics ---- */

/* T = Rz(theta) Tz(d) Tx(a) Rx(alpha): the DH step of one joint. */
static inline void dh_step(const uwmp_dh_t *dh, double theta, uwmp_pose_t *t)
{
    const double ct = cos(theta), st = sin(theta);
    const double ca = cos(dh->alpha_rad), sa = sin(dh->alpha_rad);
    t->r[0] = ct, t->r[1] = -st * ca, t->r[2] = st * sa;
    t->r[3] = st, t->r[4] = ct * ca, t->r[5] = -ct * sa;
    t->r[6] = 0, t->r[7] = sa, t->r[8] = ca;
    t->t_mm[0] = dh->a_mm * ct;
    t->t_mm[1] = dh->a_mm * st;
    t->t_mm[2] = dh->d_mm;
}

void uwmp_arm_fk(const uwmp_arm_t *arm, const double q_rad[], const uwmp_pose_t *base_in_w,
                 uwmp_fk_t *out)
{
    const int n = arm->num_joints;
    out->num_frames = n + 2;
    if (base_in_w)
        out->frame[0] = *base_in_w;
    else
        uwmp_pose_identity(&out->frame[0]);
    for (int i = 0; i < n; i++) {
        uwmp_pose_t step;
        dh_step(&arm->dh[i], q_rad[i], &step);
        uwmp_pose_mul(&out->frame[i], &step, &out->frame[i + 1]);
    }
    uwmp_pose_mul(&out->frame[n], &arm->tool, &out->frame[n + 1]);
    for (int k = 0; k < UWMP_ARM_POINTS; k++) {
        const int f = arm->point_frame[k];
        memcpy(out->point_mm[k], out->frame[f].t_mm, sizeof out->point_mm[k]);
    }
}

void uwmp_arm_fk_tool(const uwmp_arm_t *arm, const double q_rad[], uwmp_pose_t *tool_in_b)
{
    uwmp_pose_t t;
    uwmp_pose_identity(&t);
    for (int i = 0; i < arm->num_joints; i++) {
        uwmp_pose_t step;
        dh_step(&arm->dh[i], q_rad[i], &step);
        uwmp_pose_mul(&t, &step, &t);
    }
    uwmp_pose_mul(&t, &arm->tool, tool_in_b);
}

void uwmp_arm_jacobian(const uwmp_arm_t *arm, const double q_rad[], double j[6 * UWMP_MAX_JOINTS])
{
    uwmp_fk_t fk;
    uwmp_arm_fk(arm, q_rad, NULL, &fk);
    const int n = arm->num_joints;
    const double *p = fk.frame[n + 1].t_mm;
    for (int c = 0; c < UWMP_MAX_JOINTS; c++) {
        double col[6] = {0, 0, 0, 0, 0, 0};
        if (c < n) {
            /* Joint c turns about z of frame c (the frame before it). */
            const uwmp_pose_t *f = &fk.frame[c];
            const double z[3] = {f->r[2], f->r[5], f->r[8]};
            const double v[3] = {p[0] - f->t_mm[0], p[1] - f->t_mm[1], p[2] - f->t_mm[2]};
            col[0] = z[1] * v[2] - z[2] * v[1];
            col[1] = z[2] * v[0] - z[0] * v[2];
            col[2] = z[0] * v[1] - z[1] * v[0];
            col[3] = z[0], col[4] = z[1], col[5] = z[2];
        }
        for (int r = 0; r < 6; r++)
            j[UWMP_MAX_JOINTS * r + c] = col[r];
    }
}
