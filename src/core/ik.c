/* Inverse kinematics with theta3 fixed: closed form and damped least
 * squares (include/uwmp/ik.h has the method and the singularity rules).
 *
 * Notation: c_i = cos theta_i, s_i = sin theta_i. For the S-R-S structure
 * (alpha = -+-+-+ pi/2, a = 0, d2 = d4 = d6 = 0) the DH rotations collapse:
 *   Rz(t1) Rx(-pi/2) Rz(t2) Rx(pi/2) = Rz(t1) Ry(t2),
 * so R_07 Rx(-alpha7) = Rz(t1) Ry(t2) . Rz(t3) Ry(t4) . Rz(t5) Ry(t6) Rz(t7)
 * and the wrist centre W (frames 5 and 6) seen from the shoulder S (frames 1
 * and 2) is Rz(t1) Ry(t2) p with
 *   p = (d5 c3 s4, d5 s3 s4, d3 + d5 c4).
 * Everything below solves these two equations; sines and cosines are
 * carried algebraically and atan2 is called only for the reported angles. */
#include <math.h>
#include <string.h>

#include "fault.h"
#include "uwmp/ik.h"
#include "uwmp/linalg.h"

#define PI 3.14159265358979323846
#define TWO_PI (2.0 * PI)

/* The S-R-S pattern the closed form needs, and how close is close. */
#define IK_STRUCT_TOL 1e-12
#define IK_VARIANTS 3 /* theta - 2 pi, theta, theta + 2 pi: |limits| <= 2 pi */
#define IK_SOLVED_JOINTS 6

uwmp_err_t uwmp_ik_closed_form_check(const uwmp_arm_t *arm, uwmp_fault_t *fault)
{
    if (!arm)
        return uwmp_fault(fault, UWMP_ERR_BAD_ARG, "arm", -1, "arm is NULL");
    if (arm->num_joints != 7 || arm->redundant_joint != 2)
        return uwmp_fault(fault, UWMP_ERR_RANGE, "num_joints", -1,
                          "the closed form needs 7 joints with joint 3 redundant");
    static const double alpha[6] = {-PI / 2, PI / 2, -PI / 2, PI / 2, -PI / 2, PI / 2};
    for (int i = 0; i < 7; i++) {
        if (fabs(arm->dh[i].a_mm) > IK_STRUCT_TOL)
            return uwmp_fault(fault, UWMP_ERR_RANGE, "dh", i, "a = %g mm, the closed form needs 0",
                              arm->dh[i].a_mm);
        if (i < 6 && fabs(arm->dh[i].alpha_rad - alpha[i]) > IK_STRUCT_TOL)
            return uwmp_fault(fault, UWMP_ERR_RANGE, "dh", i,
                              "alpha = %.17g rad, the closed form needs %.17g",
                              arm->dh[i].alpha_rad, alpha[i]);
        if ((i == 1 || i == 3 || i == 5) && fabs(arm->dh[i].d_mm) > IK_STRUCT_TOL)
            return uwmp_fault(fault, UWMP_ERR_RANGE, "dh", i,
                              "d = %g mm, the closed form needs 0 (spherical shoulder/wrist)",
                              arm->dh[i].d_mm);
        if ((i == 2 || i == 4) && !(arm->dh[i].d_mm > 0))
            return uwmp_fault(fault, UWMP_ERR_RANGE, "dh", i,
                              "d = %g mm, the closed form needs a positive link length",
                              arm->dh[i].d_mm);
    }
    return UWMP_OK;
}

/* atan2 in one division of the argument reduction and one rational
 * approximation (the Cephes atan: reduction at tan(3 pi/8) and 0.66,
 * P(z)/Q(z) of degree 4/5 in z = t^2). Within 1 ulp-ish of libm (the test
 * bounds it by 1e-15 rad) and about twice as fast: the IK spends most of
 * its time here. Zeros, infinities and NaN go to libm. */
static inline double fast_atan2(double y, double x)
{
    static const double p0 = -8.750608600031904122785e-1, p1 = -1.615753718733365076637e1,
                        p2 = -7.500855792314704667340e1, p3 = -1.228866684490136173410e2,
                        p4 = -6.485021904942025371773e1;
    static const double q0 = 2.485846490142306297962e1, q1 = 1.650270098316988542046e2,
                        q2 = 4.328810604912902668951e2, q3 = 4.853903996359136964868e2,
                        q4 = 1.945506571482613964425e2;
    static const double tan_3pi_8 = 2.41421356237309504880, more_bits = 6.123233995736765886130e-17;
    const double ax = fabs(x), ay = fabs(y);
    if (!(ax > 0.0) || !(ax < INFINITY) || !(ay < INFINITY))
        return atan2(y, x);
    double num = ay, den = ax, base = 0.0, more = 0.0;
    if (ay > tan_3pi_8 * ax) /* atan(t) = pi/2 - atan(1/t) */
        num = -ax, den = ay, base = PI / 2, more = more_bits;
    else if (ay > 0.66 * ax) /* atan(t) = pi/4 + atan((t-1)/(t+1)) */
        num = ay - ax, den = ay + ax, base = PI / 4, more = 0.5 * more_bits;
    const double t = num / den, z = t * t;
    const double p = (((p0 * z + p1) * z + p2) * z + p3) * z + p4;
    const double q = ((((z + q0) * z + q1) * z + q2) * z + q3) * z + q4;
    double a = base + (t * (z * p / q) + t + more);
    if (x < 0.0)
        a = PI - a;
    return copysign(a, y);
}

double uwmp_ik_atan2(double y, double x)
{
    return fast_atan2(y, x);
}

static inline double wrap_pi(double a) /* a in (-2 pi, 2 pi] -> (-pi, pi] */
{
    if (a > PI)
        return a - TWO_PI;
    if (a <= -PI)
        return a + TWO_PI;
    return a;
}

/* The values theta + 2 pi k (k = -1, 0, 1) within [lo, hi], ascending. */
static inline int variants(double theta, double lo, double hi, double out[IK_VARIANTS])
{
    int n = 0;
    const double below = theta - TWO_PI, above = theta + TWO_PI;
    if (below >= lo && below <= hi)
        out[n++] = below;
    if (theta >= lo && theta <= hi)
        out[n++] = theta;
    if (above >= lo && above <= hi)
        out[n++] = above;
    return n;
}

/* Append every combination of in-limit variants of one branch candidate
 * (joints 1, 2, 4, 5, 6, 7 solved, joint 3 given): the block of solutions
 * so far is copied once per extra variant of each joint in turn. */
static void emit(const uwmp_arm_t *arm, const double q[7], uint32_t branch, uwmp_ik_result_t *out)
{
    static const int joint[IK_SOLVED_JOINTS] = {0, 1, 3, 4, 5, 6};
    double v[IK_SOLVED_JOINTS][IK_VARIANTS];
    int nv[IK_SOLVED_JOINTS];
    for (int k = 0; k < IK_SOLVED_JOINTS; k++) {
        const int j = joint[k];
        nv[k] = variants(q[j], arm->lower_rad[j], arm->upper_rad[j], v[k]);
        if (nv[k] == 0) {
            out->num_outside_limits++;
            return;
        }
    }
    if (out->count == UWMP_IK_MAX_SOLUTIONS) {
        out->flags |= UWMP_IK_TRUNCATED;
        return;
    }
    const int first = out->count;
    uwmp_ik_solution_t *s = &out->solution[out->count++];
    s->branch = branch;
    for (int j = 0; j < 7; j++)
        s->joints_rad[j] = q[j];
    for (int k = 0; k < IK_SOLVED_JOINTS; k++)
        s->joints_rad[joint[k]] = v[k][0];
    for (int k = 0; k < IK_SOLVED_JOINTS; k++) {
        if (nv[k] == 1)
            continue;
        const int block = out->count - first;
        for (int x = 1; x < nv[k]; x++)
            for (int i = 0; i < block; i++) {
                if (out->count == UWMP_IK_MAX_SOLUTIONS) {
                    out->flags |= UWMP_IK_TRUNCATED;
                    return;
                }
                uwmp_ik_solution_t *c = &out->solution[out->count++];
                *c = out->solution[first + i];
                c->joints_rad[joint[k]] = v[k][x];
            }
    }
}

/* Whether some theta + 2 pi k lies within joint j's limits. */
static inline bool in_limits(const uwmp_arm_t *arm, int j, double theta)
{
    double v[IK_VARIANTS];
    return variants(theta, arm->lower_rad[j], arm->upper_rad[j], v) > 0;
}

uwmp_err_t uwmp_ik_solve(const uwmp_arm_t *arm, const uwmp_pose_t *tool_in_b, double theta3_rad,
                         const double hint_rad[], uwmp_ik_result_t *out)
{
    if (!arm || !tool_in_b || !out)
        return UWMP_ERR_BAD_ARG;
    out->count = 0;
    out->flags = 0;
    out->num_outside_limits = 0;
    if (uwmp_ik_closed_form_check(arm, NULL) != UWMP_OK)
        return UWMP_ERR_BAD_ARG;
    if (uwmp_check_finite(NULL, "pose", -1, tool_in_b->r, 9) ||
        uwmp_check_finite(NULL, "pose", -1, tool_in_b->t_mm, 3) || !isfinite(theta3_rad) ||
        (hint_rad && (!isfinite(hint_rad[0]) || !isfinite(hint_rad[1]) || !isfinite(hint_rad[4]))))
        return UWMP_ERR_NOT_FINITE;
    if (!(theta3_rad >= arm->lower_rad[2] && theta3_rad <= arm->upper_rad[2]))
        return UWMP_ERR_RANGE;

    const double d1 = arm->dh[0].d_mm, d3 = arm->dh[2].d_mm, d5 = arm->dh[4].d_mm,
                 d7 = arm->dh[6].d_mm;
    const double eps_len = UWMP_IK_SINGULAR_REL * (d3 + d5); /* mm */

    /* Flange pose T_07 = T_tool_in_b * tool^-1, then R' = R_07 Rx(-alpha7). */
    uwmp_pose_t inv, f;
    uwmp_pose_inverse(&arm->tool, &inv);
    uwmp_pose_mul(tool_in_b, &inv, &f);
    const double ca7 = cos(arm->dh[6].alpha_rad), sa7 = sin(arm->dh[6].alpha_rad);
    double rp[9];
    for (int i = 0; i < 3; i++) {
        const double c1 = f.r[3 * i + 1], c2 = f.r[3 * i + 2];
        rp[3 * i] = f.r[3 * i];
        rp[3 * i + 1] = ca7 * c1 - sa7 * c2;
        rp[3 * i + 2] = sa7 * c1 + ca7 * c2;
    }
    /* Wrist centre: d7 back along z6 (= R' z). */
    const double w[3] = {f.t_mm[0] - d7 * rp[2], f.t_mm[1] - d7 * rp[5],
                         f.t_mm[2] - d7 * rp[8] - d1};

    /* theta4: law of cosines on |W - S|. */
    const double dist2 = w[0] * w[0] + w[1] * w[1] + w[2] * w[2];
    double c4 = (dist2 - d3 * d3 - d5 * d5) / (2.0 * d3 * d5);
    const double tol_c4 = eps_len * (d3 + d5) / (d3 * d5);
    if (c4 > 1.0 + tol_c4 || c4 < -1.0 - tol_c4) {
        out->flags |= UWMP_IK_OUT_OF_REACH;
        return UWMP_OK;
    }
    c4 = c4 > 1.0 ? 1.0 : c4 < -1.0 ? -1.0 : c4;
    /* s4^2 carries the rounding of |W - S|^2 (~1e-16 of it), so at full
     * extension s4 comes out ~1e-8, not 0: merge below s4^2 = 1e-12. Snapping
     * s4 to 0 there changes |p| by ~ d3 d5 / (d3 + d5) * 1e-12 < 1e-9 mm. */
    double s4_sq = (1.0 - c4) * (1.0 + c4);
    int num_elbow = 2;
    if (s4_sq <= UWMP_IK_SINGULAR_SIN2) {
        out->flags |= UWMP_IK_SINGULAR_ELBOW;
        num_elbow = 1;
        s4_sq = 0.0;
        c4 = c4 < 0 ? -1.0 : 1.0;
    }
    const double s4_abs = sqrt(s4_sq);
    /* Candidates by branch tag, emitted in tag order at the end. */
    double cand[UWMP_IK_NUM_BRANCHES][7];
    bool have[UWMP_IK_NUM_BRANCHES] = {false};
    const double c3 = cos(theta3_rad), s3 = sin(theta3_rad);
    const double r2 = w[0] * w[0] + w[1] * w[1], r = sqrt(r2);

    for (int e = 0; e < num_elbow; e++) {
        const double s4 = e ? -s4_abs : s4_abs;
        const double t4 = fast_atan2(s4, c4);
        const double px = d5 * c3 * s4, py = d5 * s3 * s4, pz = d3 + d5 * c4;

        /* Shoulder: -s1 wx + c1 wy = py (Ry keeps y), two roots +-h. */
        double h = 0.0;
        int num_shoulder = 2;
        bool on_axis = false;
        if (r <= eps_len) {
            if (fabs(py) > eps_len) {
                out->flags |= UWMP_IK_THETA3_UNREACHABLE;
                continue;
            }
            out->flags |= UWMP_IK_SINGULAR_AXIS;
            on_axis = true;
            num_shoulder = 1;
        } else {
            const double h2 = r2 - py * py;
            if (h2 < 0.0 && fabs(py) - r > eps_len) {
                out->flags |= UWMP_IK_THETA3_UNREACHABLE;
                continue;
            }
            /* Same reasoning: h^2 is a difference of squares; merge the two
             * roots below (h / r)^2 = 1e-12, where forcing h = 0 misses the
             * constraint by only h^2 / (2 |py|). */
            h = h2 > 0.0 ? sqrt(h2) : 0.0;
            if (h2 <= UWMP_IK_SINGULAR_SIN2 * r2) {
                out->flags |= UWMP_IK_SINGULAR_SHOULDER;
                num_shoulder = 1;
                h = 0.0;
            }
        }
        for (int s = 0; s < num_shoulder; s++) {
            double c1, s1;
            if (on_axis) {
                const double t1 = hint_rad ? wrap_pi(remainder(hint_rad[0], TWO_PI)) : 0.0;
                c1 = cos(t1), s1 = sin(t1);
            } else {
                const double sh = s ? -h : h;
                c1 = (py * w[1] + sh * w[0]) / r2;
                s1 = (-py * w[0] + sh * w[1]) / r2;
                const double n1 = 1.0 / sqrt(c1 * c1 + s1 * s1);
                c1 *= n1, s1 *= n1;
            }
            const double t1 = fast_atan2(s1, c1);

            /* theta2: Ry(t2) (px, pz) = (ux, uz), u = Rz(-t1) w. */
            const double ux = c1 * w[0] + s1 * w[1], uz = w[2];
            double c2, s2;
            const double n2 = px * px + pz * pz;
            if (n2 <= eps_len * eps_len) { /* W on the shoulder: folded, theta2 free */
                const double t2h = hint_rad ? hint_rad[1] : 0.0;
                c2 = cos(t2h), s2 = sin(t2h);
                out->flags |= UWMP_IK_SINGULAR_ELBOW;
            } else {
                c2 = ux * px + uz * pz;
                s2 = ux * pz - uz * px;
                const double nn = 1.0 / sqrt(c2 * c2 + s2 * s2);
                c2 *= nn, s2 *= nn;
            }
            const double t2 = fast_atan2(s2, c2);
            const uint32_t bse = (s ? UWMP_IK_BRANCH_SHOULDER : 0u) | (e ? UWMP_IK_BRANCH_ELBOW : 0u);
            if (!in_limits(arm, 0, t1) || !in_limits(arm, 1, t2) || !in_limits(arm, 3, t4)) {
                out->num_outside_limits += 2; /* both wrist branches of this pair */
                continue;
            }

            /* R_04 = Rz(t1) Ry(t2) Rz(t3) Ry(t4); M = R_04^T R' = Rz(t5) Ry(t6) Rz(t7). */
            const double a[9] = {c1 * c2, -s1, c1 * s2, s1 * c2, c1, s1 * s2, -s2, 0.0, c2};
            const double b[9] = {c3 * c4, -s3, c3 * s4, s3 * c4, c3, s3 * s4, -s4, 0.0, c4};
            double r04[9], m[9];
            for (int i = 0; i < 3; i++)
                for (int j = 0; j < 3; j++)
                    r04[3 * i + j] = a[3 * i] * b[j] + a[3 * i + 1] * b[3 + j] +
                                     a[3 * i + 2] * b[6 + j];
            for (int i = 0; i < 3; i++)
                for (int j = 0; j < 3; j++)
                    m[3 * i + j] = r04[i] * rp[j] + r04[3 + i] * rp[3 + j] + r04[6 + i] * rp[6 + j];

            /* Wrist, ZYZ: M02 = c5 s6, M12 = s5 s6, M22 = c6. */
            const double s6_abs = sqrt(m[2] * m[2] + m[5] * m[5]);
            double c5, s5, c6, s6, t5, t6;
            int num_wrist = 2;
            /* M02, M12 come straight from products, so s6 is accurate to
             * ~1e-16 here; but snapping theta5 is a first-order change, so
             * the threshold is tight. */
            if (s6_abs < UWMP_IK_SINGULAR_SIN) {
                /* Only t5 + t7 is defined: keep t5 at the hint. */
                out->flags |= UWMP_IK_SINGULAR_WRIST;
                num_wrist = 1;
                t5 = hint_rad ? wrap_pi(remainder(hint_rad[4], TWO_PI)) : 0.0;
                c5 = cos(t5), s5 = sin(t5);
                s6 = 0.0, c6 = m[8] < 0 ? -1.0 : 1.0;
                t6 = fast_atan2(0.0, c6);
            } else {
                c5 = m[2] / s6_abs, s5 = m[5] / s6_abs;
                s6 = s6_abs, c6 = m[8];
                t5 = fast_atan2(m[5], m[2]);
                t6 = fast_atan2(s6_abs, m[8]);
            }
            /* t7 from N = Ry(-t6) Rz(-t5) M = Rz(t7): consistent with t5, t6
             * (so the product reproduces M even when s6 is small). */
            const double n00 = c6 * (c5 * m[0] + s5 * m[3]) - s6 * m[6];
            const double n10 = -s5 * m[0] + c5 * m[3];
            const double t7 = fast_atan2(n10, n00);

            double *q = cand[bse];
            q[0] = t1, q[1] = t2, q[2] = theta3_rad, q[3] = t4, q[4] = t5, q[5] = t6, q[6] = t7;
            have[bse] = true;
            if (num_wrist == 2) {
                /* Rz(t5 + pi) Ry(-t6) Rz(t7 + pi) = Rz(t5) Ry(t6) Rz(t7). */
                double *qf = cand[bse | UWMP_IK_BRANCH_WRIST];
                for (int j = 0; j < 4; j++)
                    qf[j] = q[j];
                qf[4] = wrap_pi(t5 + PI);
                qf[5] = -t6;
                qf[6] = wrap_pi(t7 + PI);
                have[bse | UWMP_IK_BRANCH_WRIST] = true;
            }
        }
    }
    for (uint32_t b = 0; b < UWMP_IK_NUM_BRANCHES; b++)
        if (have[b])
            emit(arm, cand[b], b, out);
    return UWMP_OK;
}

uint32_t uwmp_ik_branch_of(const uwmp_arm_t *arm, const double q_rad[])
{
    const double d3 = arm->dh[2].d_mm, d5 = arm->dh[4].d_mm;
    const double s4 = sin(q_rad[3]), c4 = cos(q_rad[3]);
    const double px = d5 * cos(q_rad[2]) * s4, pz = d3 + d5 * c4;
    const double ux = cos(q_rad[1]) * px + sin(q_rad[1]) * pz;
    return (ux < 0 ? UWMP_IK_BRANCH_SHOULDER : 0u) | (s4 < 0 ? UWMP_IK_BRANCH_ELBOW : 0u) |
           (sin(q_rad[5]) < 0 ? UWMP_IK_BRANCH_WRIST : 0u);
}

/* ---- damped least squares ---- */

void uwmp_dls_options_default(uwmp_dls_options_t *opt, const uwmp_arm_t *arm)
{
    opt->max_iterations = UWMP_DEFAULT_DLS_MAX_ITERATIONS;
    opt->tol_mm = UWMP_DEFAULT_DLS_TOL_MM;
    opt->tol_rad = UWMP_DEFAULT_DLS_TOL_RAD;
    opt->length_mm = UWMP_DEFAULT_DLS_LENGTH_MM;
    opt->lambda = UWMP_DEFAULT_DLS_LAMBDA;
    opt->fixed_joint = arm ? arm->redundant_joint : -1;
}

/* w = log(R_target R_current^T) in B: the rotation still to go, rad. */
static void rotation_error(const double rt[9], const double rc[9], double w[3])
{
    double m[9];
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++)
            m[3 * i + j] = rt[3 * i] * rc[3 * j] + rt[3 * i + 1] * rc[3 * j + 1] +
                           rt[3 * i + 2] * rc[3 * j + 2];
    const double v[3] = {m[7] - m[5], m[2] - m[6], m[3] - m[1]}; /* 2 sin(angle) axis */
    const double s = 0.5 * sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
    const double c = 0.5 * (m[0] + m[4] + m[8] - 1.0);
    const double angle = atan2(s, c);
    if (angle < 1e-6) {
        for (int i = 0; i < 3; i++)
            w[i] = 0.5 * v[i] * (1.0 + angle * angle / 6.0); /* angle / sin(angle) */
        return;
    }
    if (angle < PI - 1e-6) {
        for (int i = 0; i < 3; i++)
            w[i] = v[i] * angle / (2.0 * s);
        return;
    }
    /* Near pi the skew part vanishes: the axis from the diagonal. */
    int k = 0;
    for (int i = 1; i < 3; i++)
        if (m[4 * i] > m[4 * k])
            k = i;
    double axis[3];
    axis[k] = sqrt(fmax(0.0, (m[4 * k] - c) / (1.0 - c)));
    for (int i = 0; i < 3; i++)
        if (i != k)
            axis[i] = (m[3 * i + k] + m[3 * k + i]) / (2.0 * (1.0 - c) * axis[k]);
    if (v[k] < 0)
        for (int i = 0; i < 3; i++)
            axis[i] = -axis[i];
    for (int i = 0; i < 3; i++)
        w[i] = angle * axis[i];
}

/* Weighted error e = [dp / L; w] and its parts. */
static double dls_error(const uwmp_arm_t *arm, const uwmp_pose_t *target, const double q[],
                        double length_mm, double e[6], double *err_mm, double *err_rad)
{
    uwmp_pose_t cur;
    uwmp_arm_fk_tool(arm, q, &cur);
    double dp[3], w[3];
    for (int i = 0; i < 3; i++)
        dp[i] = target->t_mm[i] - cur.t_mm[i];
    rotation_error(target->r, cur.r, w);
    *err_mm = sqrt(dp[0] * dp[0] + dp[1] * dp[1] + dp[2] * dp[2]);
    *err_rad = sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2]);
    for (int i = 0; i < 3; i++) {
        e[i] = dp[i] / length_mm;
        e[3 + i] = w[i];
    }
    double cost = 0.0;
    for (int i = 0; i < 6; i++)
        cost += e[i] * e[i];
    return cost;
}

uwmp_err_t uwmp_ik_dls(const uwmp_arm_t *arm, const uwmp_pose_t *tool_in_b, const double seed_rad[],
                       const uwmp_dls_options_t *opt, double q_out[], uwmp_dls_info_t *info)
{
    if (!arm || !tool_in_b || !seed_rad || !opt || !q_out)
        return UWMP_ERR_BAD_ARG;
    const int n = arm->num_joints;
    if (uwmp_check_finite(NULL, "seed", -1, seed_rad, n) ||
        uwmp_check_finite(NULL, "pose", -1, tool_in_b->r, 9) ||
        uwmp_check_finite(NULL, "pose", -1, tool_in_b->t_mm, 3))
        return UWMP_ERR_NOT_FINITE;
    if (opt->max_iterations < 0 || opt->max_iterations > 100000 || !(opt->length_mm > 0) ||
        !(opt->lambda >= 0) || opt->fixed_joint < -1 || opt->fixed_joint >= n ||
        !(opt->tol_mm >= 0) || !(opt->tol_rad >= 0))
        return UWMP_ERR_RANGE;

    double q[UWMP_MAX_JOINTS] = {0};
    for (int i = 0; i < n; i++)
        q[i] = fmin(fmax(seed_rad[i], arm->lower_rad[i]), arm->upper_rad[i]);
    if (opt->fixed_joint >= 0)
        q[opt->fixed_joint] = seed_rad[opt->fixed_joint];
    double e[6], err_mm, err_rad;
    double cost = dls_error(arm, tool_in_b, q, opt->length_mm, e, &err_mm, &err_rad);
    double lambda = opt->lambda;
    int it = 0;
    bool converged = err_mm <= opt->tol_mm && err_rad <= opt->tol_rad;
    for (; it < opt->max_iterations && !converged; it++) {
        double j[6 * UWMP_MAX_JOINTS];
        uwmp_arm_jacobian(arm, q, j);
        for (int c = 0; c < UWMP_MAX_JOINTS; c++) {
            for (int r = 0; r < 3; r++)
                j[UWMP_MAX_JOINTS * r + c] /= opt->length_mm;
            if (c == opt->fixed_joint)
                for (int r = 0; r < 6; r++)
                    j[UWMP_MAX_JOINTS * r + c] = 0.0;
        }
        double dq[UWMP_MAX_JOINTS];
        if (uwmp_la_dls67(j, e, lambda, dq) != 0) {
            lambda = lambda > 0 ? lambda * 10.0 : 1e-9;
            continue;
        }
        double q_try[UWMP_MAX_JOINTS] = {0};
        for (int i = 0; i < n; i++)
            q_try[i] = i == opt->fixed_joint
                           ? q[i]
                           : fmin(fmax(q[i] + dq[i], arm->lower_rad[i]), arm->upper_rad[i]);
        double e_try[6], mm_try, rad_try;
        const double cost_try = dls_error(arm, tool_in_b, q_try, opt->length_mm, e_try, &mm_try,
                                          &rad_try);
        if (cost_try < cost) {
            memcpy(q, q_try, sizeof q);
            memcpy(e, e_try, sizeof e);
            cost = cost_try, err_mm = mm_try, err_rad = rad_try;
            lambda *= 0.3; /* closer to Gauss-Newton near the solution */
            converged = err_mm <= opt->tol_mm && err_rad <= opt->tol_rad;
        } else {
            lambda = lambda > 0 ? lambda * 10.0 : 1e-9;
            if (lambda > 1e6)
                break; /* no descent left: a limit or a local minimum */
        }
    }
    for (int i = 0; i < n; i++)
        q_out[i] = q[i];
    if (info) {
        info->converged = converged;
        info->iterations = it;
        info->err_mm = err_mm;
        info->err_rad = err_rad;
    }
    return UWMP_OK;
}
