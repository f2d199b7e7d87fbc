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

/* For the fast paths' helpers, which gcc would otherwise call (8 % of
 * the all-branch call). */
#if defined(__GNUC__)
#define IK_ALWAYS_INLINE __attribute__((always_inline)) inline
#else
#define IK_ALWAYS_INLINE inline
#endif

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
                              "alpha = %.17g rad, the closed form needs %.17g", arm->dh[i].alpha_rad,
                              alpha[i]);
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
 * its time here. Zeros, infinities and NaN go to libm.
 *
 * In two parts, so that the solver can reuse the first for a mirrored
 * branch: the angle of (|y|, |x|) in [0, pi/2], then the quadrant. The
 * reduction picks its case by table lookup, not branches or selects (the
 * case is random from call to call, so a branch mispredicts half the time,
 * and compilers turn selects of doubles back into branches). */
static inline bool atan2_fast_path(double y, double x)
{
    const double ax = fabs(x), ay = fabs(y);
    return ax > 0.0 && ax < INFINITY && ay < INFINITY;
}

/* The constants of atan's rational approximation (Cephes' atan.c) and of
 * its reduction, one set for the scalar atan2 and its two-lane twin
 * below (the same constants and operations: the same bits). */
static const double atan_p0 = -8.750608600031904122785e-1, atan_p1 = -1.615753718733365076637e1,
                    atan_p2 = -7.500855792314704667340e1, atan_p3 = -1.228866684490136173410e2,
                    atan_p4 = -6.485021904942025371773e1;
static const double atan_q0 = 2.485846490142306297962e1, atan_q1 = 1.650270098316988542046e2,
                    atan_q2 = 4.328810604912902668951e2, atan_q3 = 4.853903996359136964868e2,
                    atan_q4 = 1.945506571482613964425e2;
#define ATAN_TAN_3PI_8 2.41421356237309504880
#define ATAN_MORE_BITS 6.123233995736765886130e-17 /* pi/2's bits beyond a double's */

static inline double atan2_first_quadrant(double ay, double ax)
{
    /* The case as an index: 0 plain, 1 mid (atan(t) = pi/4 + atan((t-1)/(t+1))),
     * 2 big (atan(t) = pi/2 - atan(1/t); big implies mid as ax > 0). The
     * numerator and denominator as ay A + ax B with A, B in {-1, 0, 1}: the
     * products are exact and so are the sums (x + 0 = x for x != -0, and
     * ay, ax >= +0), so they equal ay, ay - ax, -ax and ax, ay + ax, ay. */
    static const double num_y[3] = {1.0, 1.0, 0.0}, num_x[3] = {0.0, -1.0, -1.0};
    static const double den_y[3] = {0.0, 1.0, 1.0}, den_x[3] = {1.0, 1.0, 0.0};
    static const double base_of[3] = {0.0, PI / 4, PI / 2},
                        more_of[3] = {0.0, 0.5 * ATAN_MORE_BITS, ATAN_MORE_BITS};
    const int k = (ay > ATAN_TAN_3PI_8 * ax) + (ay > 0.66 * ax);
    const double num = ay * num_y[k] + ax * num_x[k];
    const double den = ay * den_y[k] + ax * den_x[k];
    const double t = num / den, z = t * t;
    const double p = (((atan_p0 * z + atan_p1) * z + atan_p2) * z + atan_p3) * z + atan_p4;
    const double q = ((((z + atan_q0) * z + atan_q1) * z + atan_q2) * z + atan_q3) * z + atan_q4;
    return base_of[k] + (t * (z * p / q) + t + more_of[k]);
}

/* atan2(y, x) from a = the first-quadrant angle of (|y|, |x|): a or pi - a
 * as PI c + a d with (c, d) = (0, 1) or (1, -1), exact, no branch. */
static inline double atan2_quadrant(double a, double y, double x)
{
    static const double pi_of[2] = {0.0, PI}, sign_of[2] = {1.0, -1.0};
    const int k = x < 0.0;
    return copysign(pi_of[k] + a * sign_of[k], y);
}

static inline double fast_atan2(double y, double x)
{
    if (!atan2_fast_path(y, x))
        return atan2(y, x);
    return atan2_quadrant(atan2_first_quadrant(fabs(y), fabs(x)), y, x);
}

double uwmp_ik_atan2(double y, double x)
{
    return fast_atan2(y, x);
}

/* a in (-2 pi, 2 pi] -> (-pi, pi]: a - 2 pi, a + 2 pi or a itself, bit for
 * bit, without a branch (the side is random from call to call; a - 0 is a,
 * -0 included). */
static const double turn_of[3] = {-TWO_PI, 0.0, TWO_PI}; /* (double)k * TWO_PI, k = -1, 0, 1 */

static inline double wrap_pi(double a)
{
    /* a - k 2 pi, the product from a table: an int-to-double conversion
     * is slow where the compilers emit it (cvtsi2sd's false dependency). */
    return a - turn_of[1 + (a > PI) - (a <= -PI)];
}

/* The values theta + 2 pi k (k = -1, 0, 1) within [lo, hi], ascending.
 * The tests are combined without branches (whether a turn more fits is
 * random from call to call). */
static inline int variants(double theta, double lo, double hi, double out[IK_VARIANTS])
{
    const double below = theta - TWO_PI, above = theta + TWO_PI;
    const int nb = (below >= lo) & (below <= hi);
    const int nt = (theta >= lo) & (theta <= hi);
    const int na = (above >= lo) & (above <= hi);
    out[0] = below; /* each value at the index of the ones before it that fit */
    out[nb] = theta;
    out[nb + nt] = above;
    return nb + nt + na;
}

/* Whether some theta + 2 pi k lies within joint j's limits. */
static inline bool in_limits(const uwmp_arm_t *arm, int j, double theta)
{
    double v[IK_VARIANTS];
    return variants(theta, arm->lower_rad[j], arm->upper_rad[j], v) > 0;
}

/* ---- the pose part ---- */

/* T_tool_in_b * tool^-1, with the arithmetic of uwmp_pose_inverse and
 * uwmp_pose_mul (the same bits), inline. */
static inline double dot3(const double a[3], const double b[3])
{
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

/* Row i of a . column j of b, and row i of a . row j of b. */
static IK_ALWAYS_INLINE double row_col(const double a[9], const double b[9], int i, int j)
{
    return a[3 * i] * b[j] + a[3 * i + 1] * b[3 + j] + a[3 * i + 2] * b[6 + j];
}

static inline void flange_pose(const uwmp_pose_t *tool_in_b, const uwmp_pose_t *tool, uwmp_pose_t *f)
{
    /* tool^-1 = (R^T, -R^T t); then T_tool_in_b tool^-1, written out
     * (the compilers leave these loops rolled). */
    const double *r = tool->r, *t = tool->t_mm, *a = tool_in_b->r;
    const double it[3] = {-(r[0] * t[0] + r[3] * t[1] + r[6] * t[2]),
                          -(r[1] * t[0] + r[4] * t[1] + r[7] * t[2]),
                          -(r[2] * t[0] + r[5] * t[1] + r[8] * t[2])};
    f->r[0] = dot3(a, r), f->r[1] = dot3(a, r + 3), f->r[2] = dot3(a, r + 6);
    f->r[3] = dot3(a + 3, r), f->r[4] = dot3(a + 3, r + 3), f->r[5] = dot3(a + 3, r + 6);
    f->r[6] = dot3(a + 6, r), f->r[7] = dot3(a + 6, r + 3), f->r[8] = dot3(a + 6, r + 6);
    f->t_mm[0] = dot3(a, it) + tool_in_b->t_mm[0];
    f->t_mm[1] = dot3(a + 3, it) + tool_in_b->t_mm[1];
    f->t_mm[2] = dot3(a + 6, it) + tool_in_b->t_mm[2];
}

/* uwmp_ik_closed_form_check() == UWMP_OK, without its early returns. */
static inline bool closed_form_ok(const uwmp_arm_t *arm)
{
    static const double alpha[6] = {-PI / 2, PI / 2, -PI / 2, PI / 2, -PI / 2, PI / 2};
    const uwmp_dh_t *dh = arm->dh;
    int ok = (arm->num_joints == 7) & (arm->redundant_joint == 2);
    for (int i = 0; i < 7; i++)
        ok &= !(fabs(dh[i].a_mm) > IK_STRUCT_TOL);
    for (int i = 0; i < 6; i++)
        ok &= !(fabs(dh[i].alpha_rad - alpha[i]) > IK_STRUCT_TOL);
    ok &= !(fabs(dh[1].d_mm) > IK_STRUCT_TOL) & !(fabs(dh[3].d_mm) > IK_STRUCT_TOL) &
          !(fabs(dh[5].d_mm) > IK_STRUCT_TOL);
    ok &= (dh[2].d_mm > 0) & (dh[4].d_mm > 0);
    return ok;
}

/* Joints 1, 2, 4, 6 narrow, joints 5 and 7 wide (fits(), emit_two_wide()). */
static inline bool fast_limits(const uwmp_arm_t *arm)
{
    const double *lo = arm->lower_rad, *hi = arm->upper_rad;
    const int narrow = (lo[0] > -PI) & (hi[0] < PI) & (lo[1] > -PI) & (hi[1] < PI) & (lo[3] > -PI) &
                       (hi[3] < PI) & (lo[5] > -PI) & (hi[5] < PI);
    const int wide = (lo[4] <= -PI) & (hi[4] >= PI) & (lo[6] <= -PI) & (hi[6] >= PI);
    return narrow & wide;
}

uwmp_err_t uwmp_ik_prepare(const uwmp_arm_t *arm, const uwmp_pose_t *tool_in_b, uwmp_ik_pose_t *pose)
{
    if (!arm || !tool_in_b || !pose)
        return UWMP_ERR_BAD_ARG;
    pose->num_elbow = 0;
    pose->flags = 0;
    pose->usual = false;
    if (!closed_form_ok(arm))
        return UWMP_ERR_BAD_ARG;
    /* 0 for finite numbers, NaN once one is not. */
    const double *r = tool_in_b->r, *t = tool_in_b->t_mm;
    const double zero = ((r[0] * 0.0 + r[1] * 0.0) + (r[2] * 0.0 + r[3] * 0.0)) +
                        ((r[4] * 0.0 + r[5] * 0.0) + (r[6] * 0.0 + r[7] * 0.0)) +
                        ((r[8] * 0.0 + t[0] * 0.0) + (t[1] * 0.0 + t[2] * 0.0));
    if (zero != 0.0)
        return UWMP_ERR_NOT_FINITE;

    const double d1 = arm->dh[0].d_mm, d3 = arm->dh[2].d_mm, d5 = arm->dh[4].d_mm, d7 = arm->dh[6].d_mm;
    const double eps_len = UWMP_IK_SINGULAR_REL * (d3 + d5); /* mm */

    /* Flange pose T_07 = T_tool_in_b * tool^-1, then R' = R_07 Rx(-alpha7). */
    uwmp_pose_t f;
    flange_pose(tool_in_b, &arm->tool, &f);
    const double alpha7 = arm->dh[6].alpha_rad;
    const bool no_twist = alpha7 == 0.0 && !signbit(alpha7); /* cos, sin give exactly 1, 0 */
    const double ca7 = no_twist ? 1.0 : cos(alpha7), sa7 = no_twist ? 0.0 : sin(alpha7);
    double *rp = pose->rp;
    rp[0] = f.r[0], rp[1] = ca7 * f.r[1] - sa7 * f.r[2], rp[2] = sa7 * f.r[1] + ca7 * f.r[2];
    rp[3] = f.r[3], rp[4] = ca7 * f.r[4] - sa7 * f.r[5], rp[5] = sa7 * f.r[4] + ca7 * f.r[5];
    rp[6] = f.r[6], rp[7] = ca7 * f.r[7] - sa7 * f.r[8], rp[8] = sa7 * f.r[7] + ca7 * f.r[8];
    /* Wrist centre: d7 back along z6 (= R' z). */
    double *w = pose->w_mm;
    w[0] = f.t_mm[0] - d7 * rp[2];
    w[1] = f.t_mm[1] - d7 * rp[5];
    w[2] = f.t_mm[2] - d7 * rp[8] - d1;
    pose->flange_mm[0] = f.t_mm[0], pose->flange_mm[1] = f.t_mm[1], pose->flange_mm[2] = f.t_mm[2];
    pose->tool_mm[0] = t[0], pose->tool_mm[1] = t[1], pose->tool_mm[2] = t[2];

    /* theta4: law of cosines on |W - S|. */
    const double dist2 = w[0] * w[0] + w[1] * w[1] + w[2] * w[2];
    double c4 = (dist2 - d3 * d3 - d5 * d5) / (2.0 * d3 * d5);
    const double tol_c4 = eps_len * (d3 + d5) / (d3 * d5);
    if (c4 > 1.0 + tol_c4 || c4 < -1.0 - tol_c4) {
        pose->flags |= UWMP_IK_OUT_OF_REACH;
        return UWMP_OK;
    }
    c4 = c4 > 1.0 ? 1.0 : c4 < -1.0 ? -1.0 : c4;
    /* s4^2 carries the rounding of |W - S|^2 (~1e-16 of it), so at full
     * extension s4 comes out ~1e-8, not 0: merge below s4^2 = 1e-12. Snapping
     * s4 to 0 there changes |p| by ~ d3 d5 / (d3 + d5) * 1e-12 < 1e-9 mm. */
    double s4_sq = (1.0 - c4) * (1.0 + c4);
    pose->num_elbow = 2;
    if (s4_sq <= UWMP_IK_SINGULAR_SIN2) {
        pose->flags |= UWMP_IK_SINGULAR_ELBOW;
        pose->num_elbow = 1;
        s4_sq = 0.0;
        c4 = c4 < 0 ? -1.0 : 1.0;
    }
    pose->c4 = c4;
    pose->s4_abs = sqrt(s4_sq);
    /* The second elbow branch is -theta4 exactly: fast_atan2 is odd in y. */
    pose->t4_rad = fast_atan2(pose->s4_abs, c4);
    pose->r2 = w[0] * w[0] + w[1] * w[1];
    pose->r = sqrt(pose->r2);
    pose->usual = pose->num_elbow == 2 && !(pose->r <= eps_len) && fast_limits(arm);
    return UWMP_OK;
}

void uwmp_ik_theta3(double theta3_rad, uwmp_ik_theta3_t *theta3)
{
    theta3->rad = theta3_rad;
    theta3->c = cos(theta3_rad);
    theta3->s = sin(theta3_rad);
}

/* ---- one theta3: the shoulder/elbow pairs and their wrists ---- */

/* The solved angles lie in [-pi, pi]. A joint whose limits lie within
 * (-pi, pi) is narrow: an angle fits or not, no other turn can. One whose
 * limits reach -pi and pi is wide: the angle always fits, and a turn
 * below or above may fit too. Any other is one-sided (the general case,
 * variants()). */
enum { JOINT_NARROW, JOINT_WIDE, JOINT_ONE_SIDED };

/* What one theta3 and one elbow branch share. */
typedef struct {
    double s4, t4, px, py, pz;
    double h;         /* half-gap of the two theta1 roots */
    int num_shoulder; /* 2, 1 (merged or on the axis), 0 (unreachable) */
    bool on_axis;
} elbow_t;

/* One shoulder/elbow pair: its sines and cosines, its joints, and what a
 * mirror needs. */
typedef struct {
    double c1, s1, c2, s2;
    double a1, a5; /* first-quadrant angles of (s1, c1) and (M12, M02) */
    double m2, m5; /* M02, M12 */
    double q[7];
    bool mirrorable; /* the mirror of this pair may be derived from it (see mirror_pair) */
} pair_t;

/* Everything solve_pair needs besides the pair. */
typedef struct {
    const uwmp_arm_t *arm;
    const uwmp_ik_pose_t *pose;
    double theta3, c3, s3;
    double eps_len;
    const double *hint;
    uwmp_ik_result_t *out;
    double cand[UWMP_IK_NUM_BRANCHES][7]; /* candidates by branch tag, emitted in tag order */
    bool have[UWMP_IK_NUM_BRANCHES];
    int kind[7];                /* JOINT_* of each solved joint */
    int wide[IK_SOLVED_JOINTS]; /* the JOINT_WIDE ones */
    int num_wide;
    bool all_plain;      /* no JOINT_ONE_SIDED */
    int wrist_narrow[3]; /* the narrow ones of joints 5, 6, 7 */
    int num_wrist_narrow;
    const double *lo, *hi; /* the arm's limits */
} solver_t;

static void solver_begin(solver_t *sv, const uwmp_arm_t *arm, const uwmp_ik_pose_t *pose,
                         const uwmp_ik_theta3_t *theta3, const double hint_rad[], uwmp_ik_result_t *out)
{
    sv->arm = arm;
    sv->pose = pose;
    sv->theta3 = theta3->rad;
    sv->c3 = theta3->c;
    sv->s3 = theta3->s;
    sv->eps_len = UWMP_IK_SINGULAR_REL * (arm->dh[2].d_mm + arm->dh[4].d_mm);
    sv->hint = hint_rad;
    sv->out = out;
    for (int b = 0; b < UWMP_IK_NUM_BRANCHES; b++)
        sv->have[b] = false;
    static const int solved[IK_SOLVED_JOINTS] = {0, 1, 3, 4, 5, 6};
    sv->num_wide = 0;
    sv->all_plain = true;
    sv->lo = arm->lower_rad;
    sv->hi = arm->upper_rad;
    sv->num_wrist_narrow = 0;
    for (int k = 0; k < IK_SOLVED_JOINTS; k++) {
        const int j = solved[k];
        const bool below = arm->lower_rad[j] <= -PI, above = arm->upper_rad[j] >= PI;
        sv->kind[j] = below && above ? JOINT_WIDE : !below && !above ? JOINT_NARROW : JOINT_ONE_SIDED;
        if (sv->kind[j] == JOINT_WIDE)
            sv->wide[sv->num_wide++] = j;
        else if (sv->kind[j] == JOINT_NARROW && j >= 4)
            sv->wrist_narrow[sv->num_wrist_narrow++] = j;
        sv->all_plain = sv->all_plain && sv->kind[j] != JOINT_ONE_SIDED;
    }
}

/* Elbow branch e: p and the shoulder's two roots (-s1 wx + c1 wy = py,
 * Ry keeps y); num_shoulder 0 when this theta3 cannot reach W. */
static void elbow_branch(solver_t *sv, int e, elbow_t *el)
{
    const uwmp_ik_pose_t *pose = sv->pose;
    const double d3 = sv->arm->dh[2].d_mm, d5 = sv->arm->dh[4].d_mm, eps_len = sv->eps_len;
    el->s4 = e ? -pose->s4_abs : pose->s4_abs;
    el->t4 = e ? -pose->t4_rad : pose->t4_rad;
    el->px = d5 * sv->c3 * el->s4, el->py = d5 * sv->s3 * el->s4, el->pz = d3 + d5 * pose->c4;
    const double py = el->py, r2 = pose->r2;
    el->h = 0.0;
    el->num_shoulder = 2;
    el->on_axis = false;
    if (pose->r <= eps_len) {
        if (fabs(py) > eps_len) {
            sv->out->flags |= UWMP_IK_THETA3_UNREACHABLE;
            el->num_shoulder = 0;
            return;
        }
        sv->out->flags |= UWMP_IK_SINGULAR_AXIS;
        el->on_axis = true;
        el->num_shoulder = 1;
        return;
    }
    const double h2 = r2 - py * py;
    if (h2 < 0.0 && fabs(py) - pose->r > eps_len) {
        sv->out->flags |= UWMP_IK_THETA3_UNREACHABLE;
        el->num_shoulder = 0;
        return;
    }
    /* Same reasoning: h^2 is a difference of squares; merge the two
     * roots below (h / r)^2 = 1e-12, where forcing h = 0 misses the
     * constraint by only h^2 / (2 |py|). */
    el->h = h2 > 0.0 ? sqrt(h2) : 0.0;
    if (h2 <= UWMP_IK_SINGULAR_SIN2 * r2) {
        sv->out->flags |= UWMP_IK_SINGULAR_SHOULDER;
        el->num_shoulder = 1;
        el->h = 0.0;
    }
}

/* Whether some turn of angle theta (in [-pi, pi]) fits joint j's limits. */
static inline bool fits(const solver_t *sv, int j, double theta)
{
    if (sv->kind[j] == JOINT_NARROW)
        return theta >= sv->lo[j] && theta <= sv->hi[j];
    return sv->kind[j] == JOINT_WIDE || in_limits(sv->arm, j, theta);
}

/* Joints 1, 2, 4 of a pair. */
static inline bool pair_in_limits(const solver_t *sv, double t1, double t2, double t4)
{
    return fits(sv, 0, t1) && fits(sv, 1, t2) && fits(sv, 3, t4);
}

static inline uint32_t pair_tag(int e, int s)
{
    return (s ? UWMP_IK_BRANCH_SHOULDER : 0u) | (e ? UWMP_IK_BRANCH_ELBOW : 0u);
}

static void set_elbow_point(solver_t *sv, uint32_t tag, double c1, double s1, double c2, double s2)
{
    const double d1 = sv->arm->dh[0].d_mm, d3 = sv->arm->dh[2].d_mm;
    double *p = sv->out->elbow_mm[tag & 3u];
    p[0] = d3 * (c1 * s2); /* S + d3 z2, z2 = Rz(t1) Ry(t2) z */
    p[1] = d3 * (s1 * s2);
    p[2] = d1 + d3 * c2;
}

/* The candidate(s) of pair tag from joints q: wrist branch 0, and its flip
 * unless the wrist is singular. */
static void put_candidates(solver_t *sv, uint32_t tag, const double q[7], bool wrist_flip)
{
    double *c = sv->cand[tag];
    c[0] = q[0], c[1] = q[1], c[2] = q[2], c[3] = q[3], c[4] = q[4], c[5] = q[5], c[6] = q[6];
    sv->have[tag] = true;
    if (wrist_flip) {
        /* Rz(t5 + pi) Ry(-t6) Rz(t7 + pi) = Rz(t5) Ry(t6) Rz(t7). */
        double *qf = sv->cand[tag | UWMP_IK_BRANCH_WRIST];
        qf[0] = q[0], qf[1] = q[1], qf[2] = q[2], qf[3] = q[3];
        qf[4] = wrap_pi(q[4] + PI);
        qf[5] = -q[5];
        qf[6] = wrap_pi(q[6] + PI);
        sv->have[tag | UWMP_IK_BRANCH_WRIST] = true;
    }
}

/* Pair (e, s) in full: theta1, theta2, then the wrist from
 * M = R_04^T R' = Rz(t5) Ry(t6) Rz(t7). */
static void solve_pair(solver_t *sv, int e, int s, const elbow_t *el, pair_t *pr)
{
    const double *w = sv->pose->w_mm, *rp = sv->pose->rp;
    const double r2 = sv->pose->r2, eps_len = sv->eps_len, c3 = sv->c3, s3 = sv->s3;
    const double px = el->px, py = el->py, pz = el->pz, s4 = el->s4, c4 = sv->pose->c4, t4 = el->t4;
    pr->mirrorable = false;
    double c1, s1;
    if (el->on_axis) {
        const double t1 = sv->hint ? wrap_pi(remainder(sv->hint[0], TWO_PI)) : 0.0;
        c1 = cos(t1), s1 = sin(t1);
    } else {
        const double sh = s ? -el->h : el->h;
        c1 = (py * w[1] + sh * w[0]) / r2;
        s1 = (-py * w[0] + sh * w[1]) / r2;
        const double n1 = 1.0 / sqrt(c1 * c1 + s1 * s1);
        c1 *= n1, s1 *= n1;
    }
    const bool t1_fast = atan2_fast_path(s1, c1);
    pr->a1 = t1_fast ? atan2_first_quadrant(fabs(s1), fabs(c1)) : 0.0;
    const double t1 = t1_fast ? atan2_quadrant(pr->a1, s1, c1) : atan2(s1, c1);

    /* theta2: Ry(t2) (px, pz) = (ux, uz), u = Rz(-t1) w. */
    const double ux = c1 * w[0] + s1 * w[1], uz = w[2];
    double c2, s2;
    const double n2 = px * px + pz * pz;
    const bool folded = n2 <= eps_len * eps_len;
    if (folded) { /* W on the shoulder: folded, theta2 free */
        const double t2h = sv->hint ? sv->hint[1] : 0.0;
        c2 = cos(t2h), s2 = sin(t2h);
        sv->out->flags |= UWMP_IK_SINGULAR_ELBOW;
    } else {
        c2 = ux * px + uz * pz;
        s2 = ux * pz - uz * px;
        const double nn = 1.0 / sqrt(c2 * c2 + s2 * s2);
        c2 *= nn, s2 *= nn;
    }
    const double t2 = fast_atan2(s2, c2);
    const uint32_t tag = pair_tag(e, s);
    pr->c1 = c1, pr->s1 = s1, pr->c2 = c2, pr->s2 = s2;
    if (!pair_in_limits(sv, t1, t2, t4)) {
        sv->out->num_outside_limits += 2; /* both wrist branches of this pair */
        return;
    }
    set_elbow_point(sv, tag, c1, s1, c2, s2);

    /* R_04 = Rz(t1) Ry(t2) Rz(t3) Ry(t4); M = R_04^T R' = Rz(t5) Ry(t6) Rz(t7). */
    const double a[9] = {c1 * c2, -s1, c1 * s2, s1 * c2, c1, s1 * s2, -s2, 0.0, c2};
    const double b[9] = {c3 * c4, -s3, c3 * s4, s3 * c4, c3, s3 * s4, -s4, 0.0, c4};
    double r04[9], m[9];
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++)
            r04[3 * i + j] = a[3 * i] * b[j] + a[3 * i + 1] * b[3 + j] + a[3 * i + 2] * b[6 + j];
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++)
            m[3 * i + j] = r04[i] * rp[j] + r04[3 + i] * rp[3 + j] + r04[6 + i] * rp[6 + j];

    /* Wrist, ZYZ: M02 = c5 s6, M12 = s5 s6, M22 = c6. */
    const double s6_abs = sqrt(m[2] * m[2] + m[5] * m[5]);
    double c5, s5, c6, s6, t5, t6;
    /* M02, M12 come straight from products, so s6 is accurate to
     * ~1e-16 here; but snapping theta5 is a first-order change, so
     * the threshold is tight. */
    const bool wrist_singular = s6_abs < UWMP_IK_SINGULAR_SIN;
    if (wrist_singular) {
        /* Only t5 + t7 is defined: keep t5 at the hint. */
        sv->out->flags |= UWMP_IK_SINGULAR_WRIST;
        t5 = sv->hint ? wrap_pi(remainder(sv->hint[4], TWO_PI)) : 0.0;
        c5 = cos(t5), s5 = sin(t5);
        s6 = 0.0, c6 = m[8] < 0 ? -1.0 : 1.0;
        t6 = fast_atan2(0.0, c6);
    } else {
        c5 = m[2] / s6_abs, s5 = m[5] / s6_abs;
        s6 = s6_abs, c6 = m[8];
        const bool t5_fast = atan2_fast_path(m[5], m[2]);
        pr->a5 = t5_fast ? atan2_first_quadrant(fabs(m[5]), fabs(m[2])) : 0.0;
        t5 = t5_fast ? atan2_quadrant(pr->a5, m[5], m[2]) : atan2(m[5], m[2]);
        t6 = fast_atan2(s6_abs, m[8]);
    }
    /* t7 from N = Ry(-t6) Rz(-t5) M = Rz(t7): consistent with t5, t6
     * (so the product reproduces M even when s6 is small). */
    const double n00 = c6 * (c5 * m[0] + s5 * m[3]) - s6 * m[6];
    const double n10 = -s5 * m[0] + c5 * m[3];
    const double t7 = fast_atan2(n10, n00);
    double *q = pr->q;
    q[0] = t1, q[1] = t2, q[2] = sv->theta3, q[3] = t4, q[4] = t5, q[5] = t6, q[6] = t7;
    put_candidates(sv, tag, q, !wrist_singular);
    pr->m2 = m[2], pr->m5 = m[5];
    /* The mirror is exact only away from every special case, and where
     * no sum it relies on is an exact zero (whose sign could differ). */
    pr->mirrorable = !el->on_axis && !folded && !wrist_singular && c1 != 0.0 && s1 != 0.0 && s2 != 0.0 &&
                     m[2] != 0.0 && m[5] != 0.0 && n00 != 0.0 && n10 != 0.0;
}

/* Both theta1 roots of elbow branch e at once, in the general case: the
 * arithmetic of solve_pair, written as loops over the two roots so that
 * their chains of divisions and square roots overlap (and may run as one
 * vector operation each). Every value is computed exactly as solve_pair
 * computes it. Returns false, having changed nothing, when some root
 * meets a special case (W on the axis, merged roots, folded, wrist
 * singular, an exact zero where atan2 or a mirror needs a sign): the
 * caller then solves each root with solve_pair. */
static bool solve_roots(solver_t *sv, int e, const elbow_t *el, pair_t pr[2])
{
    const double *w = sv->pose->w_mm, *rp = sv->pose->rp;
    const double r2 = sv->pose->r2, c3 = sv->c3, s3 = sv->s3, c4 = sv->pose->c4;
    const double px = el->px, py = el->py, pz = el->pz, s4 = el->s4, t4 = el->t4;
    if (el->on_axis || el->num_shoulder != 2 || px * px + pz * pz <= sv->eps_len * sv->eps_len)
        return false;
    double c1[2], s1[2], c2[2], s2[2], a1[2], t1[2], t2[2];
    for (int i = 0; i < 2; i++) {
        const double sh = i ? -el->h : el->h;
        c1[i] = (py * w[1] + sh * w[0]) / r2;
        s1[i] = (-py * w[0] + sh * w[1]) / r2;
    }
    for (int i = 0; i < 2; i++) {
        const double n1 = 1.0 / sqrt(c1[i] * c1[i] + s1[i] * s1[i]);
        c1[i] *= n1, s1[i] *= n1;
    }
    for (int i = 0; i < 2; i++) {
        const double ux = c1[i] * w[0] + s1[i] * w[1], uz = w[2];
        c2[i] = ux * px + uz * pz;
        s2[i] = ux * pz - uz * px;
    }
    for (int i = 0; i < 2; i++) {
        const double nn = 1.0 / sqrt(c2[i] * c2[i] + s2[i] * s2[i]);
        c2[i] *= nn, s2[i] *= nn;
    }
    for (int i = 0; i < 2; i++)
        if (!(c1[i] != 0.0 && s1[i] != 0.0 && c2[i] != 0.0 && s2[i] != 0.0))
            return false;

    /* R_04 = Rz(t1) Ry(t2) Rz(t3) Ry(t4); M = R_04^T R' = Rz(t5) Ry(t6) Rz(t7). */
    const double b[9] = {c3 * c4, -s3, c3 * s4, s3 * c4, c3, s3 * s4, -s4, 0.0, c4};
    double m[2][9], s6[2];
    for (int i = 0; i < 2; i++) {
        const double a[9] = {c1[i] * c2[i], -s1[i], c1[i] * s2[i], s1[i] * c2[i], c1[i],
                             s1[i] * s2[i], -s2[i], 0.0,           c2[i]};
        double r04[9];
        for (int r = 0; r < 3; r++)
            for (int c = 0; c < 3; c++)
                r04[3 * r + c] = a[3 * r] * b[c] + a[3 * r + 1] * b[3 + c] + a[3 * r + 2] * b[6 + c];
        for (int r = 0; r < 3; r++)
            for (int c = 0; c < 3; c++)
                m[i][3 * r + c] = r04[r] * rp[c] + r04[3 + r] * rp[3 + c] + r04[6 + r] * rp[6 + c];
    }
    for (int i = 0; i < 2; i++)
        s6[i] = sqrt(m[i][2] * m[i][2] + m[i][5] * m[i][5]);
    for (int i = 0; i < 2; i++)
        if (!(s6[i] >= UWMP_IK_SINGULAR_SIN && m[i][2] != 0.0 && m[i][5] != 0.0 && m[i][8] != 0.0))
            return false;
    double c5[2], s5[2], n00[2], n10[2], a5[2], t6[2], t7[2];
    for (int i = 0; i < 2; i++) {
        c5[i] = m[i][2] / s6[i], s5[i] = m[i][5] / s6[i];
        n00[i] = m[i][8] * (c5[i] * m[i][0] + s5[i] * m[i][3]) - s6[i] * m[i][6];
        n10[i] = -s5[i] * m[i][0] + c5[i] * m[i][3];
    }
    for (int i = 0; i < 2; i++)
        if (!(n00[i] != 0.0 && n10[i] != 0.0))
            return false;
    /* The angles last: no value above waits for them. */
    for (int i = 0; i < 2; i++)
        a1[i] = atan2_first_quadrant(fabs(s1[i]), fabs(c1[i]));
    for (int i = 0; i < 2; i++)
        t2[i] = atan2_first_quadrant(fabs(s2[i]), fabs(c2[i]));
    for (int i = 0; i < 2; i++) {
        t1[i] = atan2_quadrant(a1[i], s1[i], c1[i]);
        t2[i] = atan2_quadrant(t2[i], s2[i], c2[i]);
    }
    for (int i = 0; i < 2; i++)
        a5[i] = atan2_first_quadrant(fabs(m[i][5]), fabs(m[i][2]));
    for (int i = 0; i < 2; i++)
        t6[i] = atan2_first_quadrant(s6[i], fabs(m[i][8]));
    for (int i = 0; i < 2; i++)
        t7[i] = atan2_first_quadrant(fabs(n10[i]), fabs(n00[i]));

    /* Commit: what solve_pair would have done for each root. */
    for (int i = 0; i < 2; i++) {
        pair_t *p = &pr[i];
        p->c1 = c1[i], p->s1 = s1[i], p->c2 = c2[i], p->s2 = s2[i];
        p->a1 = a1[i], p->a5 = a5[i], p->m2 = m[i][2], p->m5 = m[i][5];
        double *q = p->q;
        q[0] = t1[i], q[1] = t2[i], q[2] = sv->theta3, q[3] = t4;
        q[4] = atan2_quadrant(a5[i], m[i][5], m[i][2]);
        q[5] = atan2_quadrant(t6[i], s6[i], m[i][8]);
        q[6] = atan2_quadrant(t7[i], n10[i], n00[i]);
        p->mirrorable = true; /* every zero test above passed; the mirror has its own limits */
        if (!pair_in_limits(sv, t1[i], t2[i], t4)) {
            sv->out->num_outside_limits += 2;
            continue;
        }
        const uint32_t tag = pair_tag(e, i);
        set_elbow_point(sv, tag, c1[i], s1[i], c2[i], s2[i]);
        put_candidates(sv, tag, q, true);
    }
    return true;
}

/* The mirror of a pair: the other elbow branch and the other theta1 root,
 * (t1 + pi, -t2, t3, -t4). Its s4 and the root's sign flip, so c1, s1, s2
 * flip exactly and c2 is the same: A' = A D, B' = D B D with D = Rz(pi),
 * so R_04' = R_04 D and M' = D M: M02, M12, M00, M10 flip, the rest stays.
 * Hence t5' = atan2(-M12, -M02), t6' = t6 and (N being the same) t7' = t7,
 * and the elbow point is the same. IEEE arithmetic is symmetric under
 * negation, so every value equals what solve_pair would compute for the
 * mirror, bit for bit, provided no sum on the way is an exact zero (then
 * its sign could differ): pr->mirrorable says so. Two of the four pairs
 * thus cost no atan2 of theta1, theta2, theta6, theta7 and no matrix. */
static void mirror_pair(solver_t *sv, int e, int s, const elbow_t *el, const pair_t *src, pair_t *pr)
{
    const double c1 = -src->c1, s1 = -src->s1, c2 = src->c2, s2 = -src->s2;
    const double t1 = atan2_quadrant(src->a1, s1, c1);
    const double t2 = -src->q[1], t4 = el->t4;
    const uint32_t tag = pair_tag(e, s);
    pr->c1 = c1, pr->s1 = s1, pr->c2 = c2, pr->s2 = s2;
    pr->mirrorable = false;
    if (!pair_in_limits(sv, t1, t2, t4)) {
        sv->out->num_outside_limits += 2;
        return;
    }
    set_elbow_point(sv, tag, c1, s1, c2, s2);
    const double t5 = atan2_quadrant(src->a5, -src->m5, -src->m2);
    double *q = pr->q;
    q[0] = t1, q[1] = t2, q[2] = sv->theta3, q[3] = t4, q[4] = t5, q[5] = src->q[5], q[6] = src->q[6];
    put_candidates(sv, tag, q, true);
}

/* Append every combination of in-limit variants of one branch candidate
 * (joints 1, 2, 4, 5, 6, 7 solved, joint 3 given), in the order of a
 * mixed-radix count with the earlier joint's variant changing fastest;
 * beyond UWMP_IK_MAX_SOLUTIONS the rest is dropped and flagged. The
 * general case (emit_two_wide has the usual one). */
static void emit(const solver_t *sv, const double q[7], uint32_t branch)
{
    static const int joint[IK_SOLVED_JOINTS] = {0, 1, 3, 4, 5, 6};
    uwmp_ik_result_t *out = sv->out;
    double v[IK_SOLVED_JOINTS][IK_VARIANTS];
    int nv[IK_SOLVED_JOINTS], digit[IK_SOLVED_JOINTS];
    int total = 1;
    for (int k = 0; k < IK_SOLVED_JOINTS; k++) {
        const int j = joint[k];
        nv[k] = variants(q[j], sv->lo[j], sv->hi[j], v[k]);
        digit[k] = 0;
        total *= nv[k];
    }
    if (total == 0) {
        out->num_outside_limits++;
        return;
    }
    const int room = UWMP_IK_MAX_SOLUTIONS - out->count;
    if (total > room) {
        out->flags |= UWMP_IK_TRUNCATED;
        total = room;
    }
    uwmp_ik_solution_t *s = &out->solution[out->count];
    out->count += total;
    for (int i = 0; i < total; i++) {
        s[i].branch = branch;
        s[i].joints_rad[2] = q[2];
        for (int k = 0; k < IK_SOLVED_JOINTS; k++)
            s[i].joints_rad[joint[k]] = v[k][digit[k]];
        for (int k = 0; k < IK_SOLVED_JOINTS && ++digit[k] == nv[k]; k++)
            digit[k] = 0; /* the odometer: carry into the next joint */
    }
}

/* emit() for the usual case, without a data-dependent branch (how many
 * turns fit is random from call to call, and mispredicted branches were
 * most of the emission's time): two wide joints with at most two
 * variants each, and room for four. Two slots are written whatever the
 * count; those beyond it are not part of the result. False when the case
 * does not apply (nothing written). */
static bool emit_two_wide(const solver_t *sv, const double q[7], uint32_t branch)
{
    uwmp_ik_result_t *out = sv->out;
    if (!sv->all_plain || sv->num_wide != 2 || out->count > UWMP_IK_MAX_SOLUTIONS - 4)
        return false;
    /* Everything read first: the stores below could alias it otherwise. */
    const int j0 = sv->wide[0], j1 = sv->wide[1];
    const double q0 = q[0], q1 = q[1], q2 = q[2], q3 = q[3], q4 = q[4], q5 = q[5], q6 = q[6];
    const double a0 = q[j0], a1 = q[j1];
    /* A wide joint: the angle fits; a turn below or above may too (both:
     * limits of 2 pi each way, left to emit()). Ascending: what variants() gives. */
    const int below0 = a0 - TWO_PI >= sv->lo[j0], above0 = a0 + TWO_PI <= sv->hi[j0];
    const int below1 = a1 - TWO_PI >= sv->lo[j1], above1 = a1 + TWO_PI <= sv->hi[j1];
    /* Joints 1, 2, 4 passed pair_in_limits, the wide ones always fit: only
     * the wrist's narrow joints are left to test. */
    int ok = 1;
    for (int k = 0; k < sv->num_wrist_narrow; k++) {
        const int j = sv->wrist_narrow[k];
        ok &= (q[j] >= sv->lo[j]) & (q[j] <= sv->hi[j]);
    }
    if ((below0 & above0) | (below1 & above1))
        return false;
    const int n0 = 1 + below0 + above0, n1 = 1 + below1 + above1;
    const double v0[2] = {below0 ? a0 - TWO_PI : a0, below0 ? a0 : a0 + TWO_PI};
    const double v1[2] = {below1 ? a1 - TWO_PI : a1, below1 ? a1 : a1 + TWO_PI};
    const int total = ok * n0 * n1;
    const int n0_two = n0 == 2; /* slot i = d0 + n0 d1 */
    uwmp_ik_solution_t *restrict s = &out->solution[out->count];
    /* Stores only, unrolled (the emission is bound by its stores): two
     * slots always, four when both joints have two variants. */
    const int slots = total > 2 ? 4 : 2;
    for (int i = 0; i < slots; i++) {
        double *x = s[i].joints_rad;
        s[i].branch = branch;
        x[0] = q0, x[1] = q1, x[2] = q2, x[3] = q3, x[4] = q4, x[5] = q5, x[6] = q6;
        x[j0] = v0[i & n0_two];
        x[j1] = v1[(i >> n0_two) & 1];
    }
    out->count += total;
    out->num_outside_limits += total == 0;
    return true;
}

static void emit_candidates(solver_t *sv, uint32_t only, bool one)
{
    for (uint32_t b = 0; b < UWMP_IK_NUM_BRANCHES; b++)
        if (sv->have[b] && (!one || b == only))
            if (!emit_two_wide(sv, sv->cand[b], b))
                emit(sv, sv->cand[b], b);
}

/* ---- the usual case, straight through ----
 *
 * The PA-10's own case, away from every singularity, in one pass without
 * data-dependent branches and without the candidate table: the same
 * arithmetic as solve_roots, mirror_pair, put_candidates and emit_two_wide
 * (every value bit for bit), the candidates written straight into the
 * result. Any other case (a special case on the way, other limits) makes
 * the fast paths give up, and the general code above solves the call from
 * the start (uwmp_ik_prepare classifies the pose and the arm's limits once:
 * uwmp_ik_pose_t.usual). Mispredicted branches on random poses (which pair
 * is within the limits, how many turns fit) were a quarter of the call's
 * time. With gcc or clang the two theta1 roots run as the two lanes of
 * vector operations; other compilers take the general code. */

/* c = a b and c = a^T b, 3 x 3, as solve_pair() computes them, written out. */
static IK_ALWAYS_INLINE void mat_mul(const double a[9], const double b[9], double c[9])
{
    c[0] = row_col(a, b, 0, 0), c[1] = row_col(a, b, 0, 1), c[2] = row_col(a, b, 0, 2);
    c[3] = row_col(a, b, 1, 0), c[4] = row_col(a, b, 1, 1), c[5] = row_col(a, b, 1, 2);
    c[6] = row_col(a, b, 2, 0), c[7] = row_col(a, b, 2, 1), c[8] = row_col(a, b, 2, 2);
}

static IK_ALWAYS_INLINE double col_col(const double a[9], const double b[9], int i, int j)
{
    return a[i] * b[j] + a[3 + i] * b[3 + j] + a[6 + i] * b[6 + j];
}

static IK_ALWAYS_INLINE void mat_tmul(const double a[9], const double b[9], double c[9])
{
    c[0] = col_col(a, b, 0, 0), c[1] = col_col(a, b, 0, 1), c[2] = col_col(a, b, 0, 2);
    c[3] = col_col(a, b, 1, 0), c[4] = col_col(a, b, 1, 1), c[5] = col_col(a, b, 1, 2);
    c[6] = col_col(a, b, 2, 0), c[7] = col_col(a, b, 2, 1), c[8] = col_col(a, b, 2, 2);
}

/* Joints 1, 2, 4 of a pair within their (narrow) limits: pair_in_limits(). */
static IK_ALWAYS_INLINE int fast_pair_ok(const uwmp_arm_t *arm, double t1, double t2, double t4)
{
    const double *lo = arm->lower_rad, *hi = arm->upper_rad;
    return (t1 >= lo[0]) & (t1 <= hi[0]) & (t2 >= lo[1]) & (t2 <= hi[1]) & (t4 >= lo[3]) & (t4 <= hi[3]);
}

/* The wrist flip of put_candidates(). */
static IK_ALWAYS_INLINE void fast_flip(const double q[7], double qf[7])
{
    qf[0] = q[0], qf[1] = q[1], qf[2] = q[2], qf[3] = q[3];
    qf[4] = wrap_pi(q[4] + PI);
    qf[5] = -q[5];
    qf[6] = wrap_pi(q[6] + PI);
}

static IK_ALWAYS_INLINE void put_slot(uwmp_ik_solution_t *restrict s, const double q[7], double x4,
                                      double x5, double x6, uint32_t branch)
{
    double *x = s->joints_rad;
    x[0] = q[0], x[1] = q[1], x[2] = q[2], x[3] = q[3], x[4] = x4, x[5] = x5, x[6] = x6;
    s->branch = branch;
}

/* emit_two_wide() for joints 5 and 7 with room for four, the pair's own
 * limit test given (ok): four slots written whatever the count (those
 * beyond it are not part of the result, and the next candidate's overwrite
 * them). *both is set when a wide joint has a turn below and one above
 * (emit(): the caller gives up). */
static IK_ALWAYS_INLINE void fast_emit(const uwmp_arm_t *arm, const double q[7], int ok, uint32_t branch,
                                       uwmp_ik_result_t *out, int *both)
{
    const double *lo = arm->lower_rad, *hi = arm->upper_rad;
    const double a0 = q[4], q5 = q[5], a1 = q[6];
    const int below0 = a0 - TWO_PI >= lo[4], above0 = a0 + TWO_PI <= hi[4];
    const int below1 = a1 - TWO_PI >= lo[6], above1 = a1 + TWO_PI <= hi[6];
    *both |= (below0 & above0) | (below1 & above1);
    ok &= (q5 >= lo[5]) & (q5 <= hi[5]);
    const int n0_two = below0 | above0, n1_two = below1 | above1;
    /* The variants ascending, a - k 2 pi: k = 1, 0 (a turn below fits) or
     * 0, -1 (above) or 0; turn_of[1] is +0 and a - +0 = a, -0 included,
     * a - -2 pi = a + 2 pi: what emit_two_wide computes. */
    const double v00 = a0 - turn_of[1 + below0], v01 = a0 - turn_of[below0];
    const double v10 = a1 - turn_of[1 + below1], v11 = a1 - turn_of[below1];
    const int total = ok << (n0_two + n1_two);
    /* Slot i = d0 + n0 d1 (joint 5's variant changing fastest): slot 1 is
     * (v01, v10) when joint 5 has two variants, else (v00, v11); slots 2
     * and 3 count only when both have two. Written out, from registers. */
    const double x4 = a0 - turn_of[1 + below0 - n0_two]; /* d0 = n0_two: v01 or v00 */
    const double x6 = a1 - turn_of[below1 + n0_two];     /* d1 = 1 - n0_two: v10 or v11 */
    uwmp_ik_solution_t *restrict s = &out->solution[out->count];
    put_slot(&s[0], q, v00, q5, v10, branch);
    put_slot(&s[1], q, x4, q5, x6, branch);
    put_slot(&s[2], q, v00, q5, v11, branch);
    put_slot(&s[3], q, v01, q5, v11, branch);
    out->count += total;
    out->num_outside_limits += total == 0;
}

static IK_ALWAYS_INLINE void fast_elbow_point(const uwmp_arm_t *arm, double c1, double s1, double c2,
                                              double s2, double p[3])
{
    const double d1 = arm->dh[0].d_mm, d3 = arm->dh[2].d_mm;
    p[0] = d3 * (c1 * s2);
    p[1] = d3 * (s1 * s2);
    p[2] = d1 + d3 * c2;
}

/* 1, -1: the branch bits' signs without a branch (the bits are random
 * from call to call in the posture stage). */
static const double sign_of[2] = {1.0, -1.0};

/* What elbow_branch() finds for elbow e, when it is the usual case: two
 * theta1 roots, W off the axis, not folded. */
static IK_ALWAYS_INLINE bool fast_elbow(const uwmp_arm_t *arm, const uwmp_ik_pose_t *pose,
                                        const uwmp_ik_theta3_t *th, int e, double *px, double *py,
                                        double *pz, double *h)
{
    const double d3 = arm->dh[2].d_mm, d5 = arm->dh[4].d_mm;
    const double eps_len = UWMP_IK_SINGULAR_REL * (d3 + d5);
    const double s4 = pose->s4_abs * sign_of[e]; /* -x = x * -1 exactly */
    *px = d5 * th->c * s4, *py = d5 * th->s * s4, *pz = d3 + d5 * pose->c4;
    if (!pose->usual ||
        !fast_limits(arm)) /* num_elbow == 2, pose->r > eps_len; and this arm's limits too */
        return false;
    const double h2 = pose->r2 - *py * *py;
    if (h2 <= UWMP_IK_SINGULAR_SIN2 * pose->r2 || *px * *px + *pz * *pz <= eps_len * eps_len)
        return false;
    *h = sqrt(h2);
    return true;
}

#if defined(__GNUC__) /* gcc, clang: vector extensions */
/* Two lanes, one per theta1 root: the lockstep of solve_roots() as vector
 * operations (GNU C vector extensions, which gcc and clang both have;
 * SSE2 on x86-64). Each lane's IEEE operations are the scalar ones, so
 * every value is bit for bit what solve_roots() computes; neither
 * compiler vectorises the scalar form well. */
typedef double v2d __attribute__((vector_size(16)));
typedef long long v2i __attribute__((vector_size(16)));

static IK_ALWAYS_INLINE v2d v2_bits(v2i m, double x)
{
    const v2d xv = {x, x};
    return (v2d)(m & (v2i)xv);
}

static IK_ALWAYS_INLINE v2d v2_abs(v2d x)
{
    const v2d sign = {-0.0, -0.0};
    return (v2d)((v2i)x & ~(v2i)sign);
}

static IK_ALWAYS_INLINE v2d v2_copysign(v2d x, v2d y)
{
    const v2d sign = {-0.0, -0.0};
    return (v2d)(((v2i)x & ~(v2i)sign) | ((v2i)y & (v2i)sign));
}

static IK_ALWAYS_INLINE v2d v2_sqrt(v2d x)
{
    const v2d r = {sqrt(x[0]), sqrt(x[1])};
    return r;
}

/* atan2_first_quadrant() in each lane: the case's constants by masks
 * (a lane's 0.0 is +0, as the tables have it). */
static IK_ALWAYS_INLINE v2d v2_atan2_first_quadrant(v2d ay, v2d ax)
{
    const v2i big = ay > ATAN_TAN_3PI_8 * ax, mid = ay > 0.66 * ax, not_big = ~big;
    const v2d num = ay * v2_bits(not_big, 1.0) + ax * v2_bits(mid, -1.0);
    const v2d den = ay * v2_bits(mid, 1.0) + ax * v2_bits(not_big, 1.0);
    const v2d base = v2_bits(big, PI / 2) + v2_bits(mid & not_big, PI / 4);
    const v2d more = v2_bits(big, ATAN_MORE_BITS) + v2_bits(mid & not_big, 0.5 * ATAN_MORE_BITS);
    const v2d t = num / den, z = t * t;
    const v2d p = (((atan_p0 * z + atan_p1) * z + atan_p2) * z + atan_p3) * z + atan_p4;
    const v2d q = ((((z + atan_q0) * z + atan_q1) * z + atan_q2) * z + atan_q3) * z + atan_q4;
    return base + (t * (z * p / q) + t + more);
}

static IK_ALWAYS_INLINE v2d v2_atan2_quadrant(v2d a, v2d y, v2d x)
{
    const v2i neg = x < 0.0;
    return v2_copysign(v2_bits(neg, PI) + a * (v2_bits(neg, -1.0) + v2_bits(~neg, 1.0)), y);
}

/* All branches: solve_roots() for elbow 0 (its two roots as two lanes),
 * its mirrors for elbow 1. */
static bool fast_all(const uwmp_arm_t *arm, const uwmp_ik_pose_t *pose, const uwmp_ik_theta3_t *th,
                     uwmp_ik_result_t *out)
{
    double px, py, pz, h;
    if (!fast_elbow(arm, pose, th, 0, &px, &py, &pz, &h))
        return false;
    const double *w = pose->w_mm, *rp = pose->rp;
    const double r2 = pose->r2, c3 = th->c, s3 = th->s, c4 = pose->c4, s4 = pose->s4_abs,
                 t4 = pose->t4_rad;
    const v2d sh = {h, -h};
    v2d c1 = (py * w[1] + sh * w[0]) / r2;
    v2d s1 = (-py * w[0] + sh * w[1]) / r2;
    const v2d n1 = 1.0 / v2_sqrt(c1 * c1 + s1 * s1);
    c1 *= n1, s1 *= n1;
    const v2d ux = c1 * w[0] + s1 * w[1];
    const double uz = w[2];
    v2d c2 = ux * px + uz * pz;
    v2d s2 = ux * pz - uz * px;
    const v2d nn = 1.0 / v2_sqrt(c2 * c2 + s2 * s2);
    c2 *= nn, s2 *= nn;
    v2i special = (c1 == 0.0) | (s1 == 0.0) | (c2 == 0.0) | (s2 == 0.0);

    /* R_04 = A B, M = R_04^T R' (mat_mul, mat_tmul), lane by lane. */
    const double b[9] = {c3 * c4, -s3, c3 * s4, s3 * c4, c3, s3 * s4, -s4, 0.0, c4};
    const v2d zero = {0.0, 0.0};
    const v2d a[9] = {c1 * c2, -s1, c1 * s2, s1 * c2, c1, s1 * s2, -s2, zero, c2};
    v2d r04[9], m[9];
    for (int r = 0; r < 3; r++)
        for (int c = 0; c < 3; c++)
            r04[3 * r + c] = a[3 * r] * b[c] + a[3 * r + 1] * b[3 + c] + a[3 * r + 2] * b[6 + c];
    for (int r = 0; r < 3; r++)
        for (int c = 0; c < 3; c++)
            m[3 * r + c] = r04[r] * rp[c] + r04[3 + r] * rp[3 + c] + r04[6 + r] * rp[6 + c];
    const v2d s6 = v2_sqrt(m[2] * m[2] + m[5] * m[5]);
    special |= ~(s6 >= UWMP_IK_SINGULAR_SIN) | (m[2] == 0.0) | (m[5] == 0.0) | (m[8] == 0.0);
    const v2d c5 = m[2] / s6, s5 = m[5] / s6;
    const v2d n00 = m[8] * (c5 * m[0] + s5 * m[3]) - s6 * m[6];
    const v2d n10 = -s5 * m[0] + c5 * m[3];
    special |= (n00 == 0.0) | (n10 == 0.0);
    if (special[0] | special[1])
        return false;
    const v2d a1 = v2_atan2_first_quadrant(v2_abs(s1), v2_abs(c1));
    const v2d a2 = v2_atan2_first_quadrant(v2_abs(s2), v2_abs(c2));
    const v2d a5 = v2_atan2_first_quadrant(v2_abs(m[5]), v2_abs(m[2]));
    const v2d a6 = v2_atan2_first_quadrant(s6, v2_abs(m[8]));
    const v2d a7 = v2_atan2_first_quadrant(v2_abs(n10), v2_abs(n00));
    const v2d t1 = v2_atan2_quadrant(a1, s1, c1), t1m = v2_atan2_quadrant(a1, -s1, -c1);
    const v2d t2 = v2_atan2_quadrant(a2, s2, c2);
    const v2d t5 = v2_atan2_quadrant(a5, m[5], m[2]), t5m = v2_atan2_quadrant(a5, -m[5], -m[2]);
    const v2d t6 = v2_atan2_quadrant(a6, s6, m[8]);
    const v2d t7 = v2_atan2_quadrant(a7, n10, n00);

    /* The candidates by tag: 0, 1 the roots; 2, 3 the mirrors of roots 1, 0
     * (mirror_pair: t1 + pi, -t2, -t4, t5 from the flipped M02, M12); 4..7
     * their wrist flips. */
    double q[UWMP_IK_NUM_BRANCHES][7];
    int ok[4];
    for (int i = 0; i < 2; i++) {
        double *p = q[i], *pm = q[3 - i];
        p[0] = t1[i], p[1] = t2[i], p[2] = th->rad, p[3] = t4;
        p[4] = t5[i], p[5] = t6[i], p[6] = t7[i];
        pm[0] = t1m[i], pm[1] = -t2[i], pm[2] = th->rad, pm[3] = -t4;
        pm[4] = t5m[i], pm[5] = t6[i], pm[6] = t7[i];
        ok[i] = fast_pair_ok(arm, p[0], p[1], p[3]);
        ok[3 - i] = fast_pair_ok(arm, pm[0], pm[1], pm[3]);
        fast_elbow_point(arm, c1[i], s1[i], c2[i], s2[i], out->elbow_mm[i]);
        fast_elbow_point(arm, -c1[i], -s1[i], c2[i], -s2[i], out->elbow_mm[3 - i]);
    }
    for (int t = 0; t < 4; t++)
        fast_flip(q[t], q[t | UWMP_IK_BRANCH_WRIST]);
    int both = 0;
    for (uint32_t t = 0; t < UWMP_IK_NUM_BRANCHES; t++)
        fast_emit(arm, q[t], ok[t & 3u], t, out, &both);
    if (both) { /* emit()'s case: start again */
        out->count = 0;
        out->num_outside_limits = 0;
        return false;
    }
    return true;
}

/* One branch: solve_pair() for its pair, then its candidate. */
static bool fast_branch(const uwmp_arm_t *arm, const uwmp_ik_pose_t *pose, const uwmp_ik_theta3_t *th,
                        uint32_t branch, uwmp_ik_result_t *out)
{
    const int e = (branch & UWMP_IK_BRANCH_ELBOW) != 0, s = (branch & UWMP_IK_BRANCH_SHOULDER) != 0;
    double px, py, pz, h;
    if (!fast_elbow(arm, pose, th, e, &px, &py, &pz, &h))
        return false;
    const double *w = pose->w_mm, *rp = pose->rp;
    const double r2 = pose->r2, c3 = th->c, s3 = th->s, c4 = pose->c4;
    const double s4 = pose->s4_abs * sign_of[e], t4 = pose->t4_rad * sign_of[e];
    const double sh = h * sign_of[s];
    double c1 = (py * w[1] + sh * w[0]) / r2;
    double s1 = (-py * w[0] + sh * w[1]) / r2;
    const double n1 = 1.0 / sqrt(c1 * c1 + s1 * s1);
    c1 *= n1, s1 *= n1;
    const double ux = c1 * w[0] + s1 * w[1], uz = w[2];
    double c2 = ux * px + uz * pz;
    double s2 = ux * pz - uz * px;
    const double nn = 1.0 / sqrt(c2 * c2 + s2 * s2);
    c2 *= nn, s2 *= nn;
    const double a[9] = {c1 * c2, -s1, c1 * s2, s1 * c2, c1, s1 * s2, -s2, 0.0, c2};
    const double b[9] = {c3 * c4, -s3, c3 * s4, s3 * c4, c3, s3 * s4, -s4, 0.0, c4};
    double r04[9], m[9];
    mat_mul(a, b, r04);
    mat_tmul(r04, rp, m);
    const double s6 = sqrt(m[2] * m[2] + m[5] * m[5]);
    if (s6 < UWMP_IK_SINGULAR_SIN)
        return false;
    const double c5 = m[2] / s6, s5 = m[5] / s6, c6 = m[8];
    const double n00 = c6 * (c5 * m[0] + s5 * m[3]) - s6 * m[6];
    const double n10 = -s5 * m[0] + c5 * m[3];
    if (c1 * c2 * m[2] * m[8] * n00 == 0.0)
        return false; /* a zero: fast_atan2() would call libm (or an underflow: no matter) */
    /* theta1 with theta2, theta5 with theta6 as lanes: fewer instructions,
     * so that calls overlap more (theta7 is the end of the longest chain). */
    const v2d y12 = {s1, s2}, x12 = {c1, c2}, y56 = {m[5], s6}, x56 = {m[2], m[8]};
    const v2d t12 = v2_atan2_quadrant(v2_atan2_first_quadrant(v2_abs(y12), v2_abs(x12)), y12, x12);
    const v2d t56 = v2_atan2_quadrant(v2_atan2_first_quadrant(v2_abs(y56), v2_abs(x56)), y56, x56);
    double q[7];
    q[0] = t12[0], q[1] = t12[1], q[2] = th->rad, q[3] = t4;
    q[4] = t56[0], q[5] = t56[1];
    q[6] = atan2_quadrant(atan2_first_quadrant(fabs(n10), fabs(n00)), n10, n00);
    const int ok = fast_pair_ok(arm, q[0], q[1], q[3]);
    fast_elbow_point(arm, c1, s1, c2, s2, out->elbow_mm[branch & 3u]);
    double qf[7];
    fast_flip(q, qf);
    const double *cand[2] = {q, qf}; /* by the wrist bit, without a branch */
    int both = 0;
    fast_emit(arm, cand[(branch & UWMP_IK_BRANCH_WRIST) != 0], ok, branch, out, &both);
    if (both) {
        out->count = 0;
        out->num_outside_limits = 0;
        return false;
    }
    return true;
}

#else /* no vector extensions: the general code for every call */
static bool fast_all(const uwmp_arm_t *arm, const uwmp_ik_pose_t *pose, const uwmp_ik_theta3_t *th,
                     uwmp_ik_result_t *out)
{
    (void)arm, (void)pose, (void)th, (void)out;
    return false;
}

static bool fast_branch(const uwmp_arm_t *arm, const uwmp_ik_pose_t *pose, const uwmp_ik_theta3_t *th,
                        uint32_t branch, uwmp_ik_result_t *out)
{
    (void)arm, (void)pose, (void)th, (void)branch, (void)out;
    return false;
}
#endif

static uwmp_err_t begin_result(const uwmp_arm_t *arm, const uwmp_ik_pose_t *pose,
                               const uwmp_ik_theta3_t *theta3, const double hint_rad[],
                               uwmp_ik_result_t *out)
{
    if (!arm || !pose || !theta3 || !out)
        return UWMP_ERR_BAD_ARG;
    out->count = 0;
    out->flags = 0;
    out->num_outside_limits = 0;
    if (!isfinite(theta3->rad) ||
        (hint_rad && (!isfinite(hint_rad[0]) || !isfinite(hint_rad[1]) || !isfinite(hint_rad[4]))))
        return UWMP_ERR_NOT_FINITE;
    if (!(theta3->rad >= arm->lower_rad[2] && theta3->rad <= arm->upper_rad[2]))
        return UWMP_ERR_RANGE;
    out->flags = pose->flags;
    return UWMP_OK;
}

uwmp_err_t uwmp_ik_solve_prepared(const uwmp_arm_t *arm, const uwmp_ik_pose_t *pose,
                                  const uwmp_ik_theta3_t *theta3, const double hint_rad[],
                                  uwmp_ik_result_t *out)
{
    const uwmp_err_t err = begin_result(arm, pose, theta3, hint_rad, out);
    if (err != UWMP_OK || fast_all(arm, pose, theta3, out))
        return err;
    solver_t sv;
    solver_begin(&sv, arm, pose, theta3, hint_rad, out);
    pair_t pair[2][2];
    for (int e = 0; e < pose->num_elbow; e++) {
        elbow_t el;
        elbow_branch(&sv, e, &el);
        if (e == 0 && solve_roots(&sv, e, &el, pair[0]))
            continue;
        for (int s = 0; s < el.num_shoulder; s++) {
            /* The mirror of (1, s) is (0, 1 - s), or (0, 0) when the roots merged. */
            const pair_t *src = e == 1 ? &pair[0][el.num_shoulder == 2 ? 1 - s : 0] : NULL;
            if (src && src->mirrorable)
                mirror_pair(&sv, e, s, &el, src, &pair[e][s]);
            else
                solve_pair(&sv, e, s, &el, &pair[e][s]);
        }
        if (el.num_shoulder < 2)
            for (int s = el.num_shoulder; s < 2; s++)
                pair[e][s].mirrorable = false;
    }
    emit_candidates(&sv, 0, false);
    return UWMP_OK;
}

uwmp_err_t uwmp_ik_solve_branch(const uwmp_arm_t *arm, const uwmp_ik_pose_t *pose,
                                const uwmp_ik_theta3_t *theta3, uint32_t branch, const double hint_rad[],
                                uwmp_ik_result_t *out)
{
    if (branch >= UWMP_IK_NUM_BRANCHES)
        return UWMP_ERR_RANGE;
    const uwmp_err_t err = begin_result(arm, pose, theta3, hint_rad, out);
    if (err != UWMP_OK)
        return err;
    const int e = (branch & UWMP_IK_BRANCH_ELBOW) != 0, s = (branch & UWMP_IK_BRANCH_SHOULDER) != 0;
    if (e >= pose->num_elbow || fast_branch(arm, pose, theta3, branch, out))
        return UWMP_OK;
    solver_t sv;
    solver_begin(&sv, arm, pose, theta3, hint_rad, out);
    elbow_t el;
    elbow_branch(&sv, e, &el);
    if (s >= el.num_shoulder)
        return UWMP_OK;
    pair_t pr;
    const int outside = out->num_outside_limits;
    solve_pair(&sv, e, s, &el, &pr);
    if (out->num_outside_limits > outside)
        out->num_outside_limits = outside + 1; /* this branch only, not its wrist twin */
    emit_candidates(&sv, branch, true);
    return UWMP_OK;
}

uwmp_err_t uwmp_ik_solve(const uwmp_arm_t *arm, const uwmp_pose_t *tool_in_b, double theta3_rad,
                         const double hint_rad[], uwmp_ik_result_t *out)
{
    if (!arm || !tool_in_b || !out)
        return UWMP_ERR_BAD_ARG;
    out->count = 0;
    out->flags = 0;
    out->num_outside_limits = 0;
    uwmp_ik_pose_t pose;
    const uwmp_err_t err = uwmp_ik_prepare(arm, tool_in_b, &pose);
    if (err != UWMP_OK)
        return err;
    uwmp_ik_theta3_t theta3;
    uwmp_ik_theta3(theta3_rad, &theta3);
    return uwmp_ik_solve_prepared(arm, &pose, &theta3, hint_rad, out);
}

void uwmp_ik_link_points(const uwmp_arm_t *arm, const uwmp_ik_pose_t *pose, const uwmp_ik_result_t *res,
                         uint32_t branch, const uwmp_pose_t *base_in_w,
                         double points_mm[UWMP_ARM_POINTS][3])
{
    const double d1 = arm->dh[0].d_mm;
    for (int k = 0; k < UWMP_ARM_POINTS; k++) {
        /* The origins of the frames: 0 base; 1, 2 shoulder; 3, 4 elbow;
         * 5, 6 wrist centre; 7 flange; 8 tool (a = 0, d2 = d4 = d6 = 0). */
        const int f = arm->point_frame[k];
        double p[3] = {0.0, 0.0, 0.0};
        if (f == 1 || f == 2) {
            p[2] = d1;
        } else if (f == 3 || f == 4) {
            for (int i = 0; i < 3; i++)
                p[i] = res->elbow_mm[branch & 3u][i];
        } else if (f == 5 || f == 6) {
            p[0] = pose->w_mm[0], p[1] = pose->w_mm[1], p[2] = pose->w_mm[2] + d1;
        } else if (f == 7) {
            for (int i = 0; i < 3; i++)
                p[i] = pose->flange_mm[i];
        } else if (f == 8) {
            for (int i = 0; i < 3; i++)
                p[i] = pose->tool_mm[i];
        }
        if (base_in_w)
            uwmp_pose_apply(base_in_w, p, points_mm[k]);
        else
            for (int i = 0; i < 3; i++)
                points_mm[k][i] = p[i];
    }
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
        !(opt->lambda >= 0) || opt->fixed_joint < -1 || opt->fixed_joint >= n || !(opt->tol_mm >= 0) ||
        !(opt->tol_rad >= 0))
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
