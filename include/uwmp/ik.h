/* Inverse kinematics with theta3 fixed (paper §4, eq. 2): for each of the N
 * values of the redundant joint, the other six joints follow from the tool
 * pose.
 *
 * Closed form. The PA-10 is an S-R-S arm: joints 1-2-3 meet at the
 * shoulder, 5-6-7 at the wrist. With theta3 fixed it is a 6R arm with a
 * spherical wrist:
 *   - the wrist centre W follows from the tool pose (flange minus d7 z7);
 *   - theta4 from |W - shoulder| (law of cosines): elbow branch, +-;
 *   - theta1, theta2 from the direction of W - shoulder given theta3 and
 *     theta4: shoulder branch, two roots;
 *   - theta5, theta6, theta7 from the wrist rotation R_47 = Rz Ry Rz (ZYZ):
 *     wrist branch, theta6 +-.
 * That is up to 8 branches; each solution is tagged with its 3-bit branch
 * so that posture selection can stay on one branch along a path. Joints
 * whose range exceeds 2 pi (the PA-10's joints 5 and 7, +-255 deg) may give
 * a second solution at +-2 pi of the first: both are returned with the same
 * branch tag, so up to 32 solutions (over random poses 13.9 on average,
 * at most 18).
 *
 * Singularities (thresholds below; what the solver does, and tested):
 *   - wrist flip, sin theta6 ~ 0: only theta5 + theta7 is defined. One
 *     solution per shoulder/elbow branch (wrist bit 0, the two wrist branches
 *     are the same family); theta5 = hint[4], theta7 takes the rest.
 *   - full extension (or fold), sin theta4 ~ 0: the two elbow branches are
 *     one; one solution (elbow bit 0), theta4 = 0 exactly (or pi).
 *   - shoulder merge, the two theta1 roots coincide (W at the edge of what
 *     this theta3 reaches): one solution, shoulder bit 0.
 *   - wrist centre on the axis of joint 1 with a free theta1: theta1 =
 *     hint[0], one solution, shoulder bit 0.
 * Each case sets its flag in the result. A pose beyond reach (or not
 * reachable with this theta3) gives zero solutions and a flag, not an
 * error: the planner then tries the next theta3 (Fig. 10).
 *
 * Beyond the paper: a damped-least-squares numerical IK on the Jacobian for
 * arms without a closed form; the tests use it as a cross-check. */
#ifndef UWMP_IK_H
#define UWMP_IK_H

#include <stdbool.h>
#include <stdint.h>

#include "uwmp/arm.h"
#include "uwmp/config.h"
#include "uwmp/error.h"

/* Branches: 3 bits. A solution's tag is the OR of these. */
#define UWMP_IK_BRANCH_SHOULDER \
    1u                          /* the second theta1 root: W behind the shoulder in the theta1 plane */
#define UWMP_IK_BRANCH_ELBOW 2u /* sin theta4 < 0 */
#define UWMP_IK_BRANCH_WRIST 4u /* sin theta6 < 0 */
#define UWMP_IK_NUM_BRANCHES 8

/* 8 branches x 2 turns of each of two wrist joints. */
#define UWMP_IK_MAX_SOLUTIONS 32

/* Result flags: what the solver met. */
#define UWMP_IK_OUT_OF_REACH 1u       /* |W - shoulder| beyond the elbow's range */
#define UWMP_IK_THETA3_UNREACHABLE 2u /* W's direction not reachable with this theta3 */
#define UWMP_IK_SINGULAR_WRIST 4u     /* sin theta6 ~ 0: branches merged, theta5 = hint */
#define UWMP_IK_SINGULAR_ELBOW 8u     /* sin theta4 ~ 0: elbow branches merged */
#define UWMP_IK_SINGULAR_SHOULDER 16u /* the two theta1 roots merged */
#define UWMP_IK_SINGULAR_AXIS 32u     /* W on the axis of joint 1: theta1 = hint */
#define UWMP_IK_TRUNCATED 64u         /* more than UWMP_IK_MAX_SOLUTIONS (not for the PA-10) */

/* Singularity thresholds, chosen so that a merged solution still
 * reproduces the pose within 1e-9 mm:
 *   wrist:    |sin theta6| < UWMP_IK_SINGULAR_SIN (snapping theta5 is a
 *             first-order change, so tight);
 *   elbow:    sin^2 theta4 <= UWMP_IK_SINGULAR_SIN2 (|theta4| <~ 1e-6 rad;
 *             snapping theta4 to 0 is second order in it);
 *   shoulder: (h / r)^2 <= UWMP_IK_SINGULAR_SIN2, h the root's half-gap;
 *   axis:     W within UWMP_IK_SINGULAR_REL * (d3 + d5) mm of axis 1. */
#define UWMP_IK_SINGULAR_SIN 1e-12
#define UWMP_IK_SINGULAR_SIN2 1e-12
#define UWMP_IK_SINGULAR_REL 1e-13

typedef struct {
    double joints_rad[UWMP_MAX_JOINTS];
    uint32_t branch; /* UWMP_IK_BRANCH_* bits */
} uwmp_ik_solution_t;

typedef struct {
    int count;              /* solutions within the limits, 0..UWMP_IK_MAX_SOLUTIONS */
    uint32_t flags;         /* UWMP_IK_* flags above */
    int num_outside_limits; /* branch candidates dropped: some joint outside its limits */
    uwmp_ik_solution_t solution[UWMP_IK_MAX_SOLUTIONS]; /* ordered by branch tag */
    /* The elbow (origin of DH frames 3 and 4) in B of each shoulder/elbow
     * pair, index branch & 3, from the solver's own sines and cosines; set
     * for the pairs that have a solution (uwmp_ik_link_points reads it). */
    double elbow_mm[4][3];
} uwmp_ik_result_t;

/* The part of the solution that depends on the tool pose alone (wrist
 * centre, theta4, flange): worked out once per pose by uwmp_ik_prepare and
 * reused for every theta3 sample. It belongs to the arm it was prepared
 * with (its geometry, tool and joint limits). */
typedef struct {
    double rp[9];        /* R_07 Rx(-alpha7): the flange rotation with the last twist undone */
    double w_mm[3];      /* wrist centre W minus shoulder S, in B */
    double flange_mm[3]; /* flange origin (DH frame 7) in B */
    double tool_mm[3];   /* tool point in B */
    double c4, s4_abs;   /* cos theta4, |sin theta4| */
    double t4_rad;       /* theta4 of the first elbow branch (the other: -theta4) */
    double r2, r;        /* squared and plain distance of W from the axis of joint 1, mm^2, mm */
    int num_elbow;       /* elbow branches: 2, 1 (singular), 0 (out of reach) */
    uint32_t flags;      /* UWMP_IK_OUT_OF_REACH, UWMP_IK_SINGULAR_ELBOW */
    bool usual;          /* two elbow branches, W off axis 1, the PA-10's pattern of
                            limits: the solvers' fast paths may apply */
} uwmp_ik_pose_t;

/* A theta3 value with its cosine and sine (c = cos(rad), s = sin(rad)
 * exactly as libm gives them): a table of these is built once per plan. */
typedef struct {
    double rad, c, s;
} uwmp_ik_theta3_t;

/* Whether the closed form applies to this arm: 7 joints, the redundant joint
 * is joint 3, a_i = 0, d2 = d4 = d6 = 0, d3 > 0, d5 > 0, alpha1..6 =
 * -pi/2, pi/2, -pi/2, pi/2, -pi/2, pi/2 (alpha7 and the tool are free).
 * On UWMP_ERR_RANGE the fault names the first parameter that breaks it. */
uwmp_err_t uwmp_ik_closed_form_check(const uwmp_arm_t *arm, uwmp_fault_t *fault);

/* All solutions within the limits for the tool pose tool_in_b (in B) with
 * joint 3 at theta3_rad. hint_rad (may be NULL = all zero) gives the value of
 * a joint left free by a singularity (theta1, theta5), e.g. the previous
 * posture's. Returns UWMP_ERR_BAD_ARG (NULLs, no closed form: see
 * uwmp_ik_closed_form_check; the arm is assumed validated),
 * UWMP_ERR_NOT_FINITE, UWMP_ERR_RANGE (theta3 outside its limits), else
 * UWMP_OK with out filled (possibly 0 solutions). */
uwmp_err_t uwmp_ik_solve(const uwmp_arm_t *arm, const uwmp_pose_t *tool_in_b, double theta3_rad,
                         const double hint_rad[], uwmp_ik_result_t *out);

/* The same in parts, with bit-identical results: the pose part once per
 * tool pose (UWMP_ERR_BAD_ARG, UWMP_ERR_NOT_FINITE as above), then every
 * branch for one theta3 (UWMP_ERR_NOT_FINITE: theta3 or the hint;
 * UWMP_ERR_RANGE: theta3 outside its limits). uwmp_ik_solve is
 * uwmp_ik_prepare + uwmp_ik_theta3 + uwmp_ik_solve_prepared. */
uwmp_err_t uwmp_ik_prepare(const uwmp_arm_t *arm, const uwmp_pose_t *tool_in_b, uwmp_ik_pose_t *pose);
void uwmp_ik_theta3(double theta3_rad, uwmp_ik_theta3_t *theta3);
uwmp_err_t uwmp_ik_solve_prepared(const uwmp_arm_t *arm, const uwmp_ik_pose_t *pose,
                                  const uwmp_ik_theta3_t *theta3, const double hint_rad[],
                                  uwmp_ik_result_t *out);

/* One branch only (tag `branch`, 0..7; else UWMP_ERR_RANGE): the
 * solutions of the all-branch call that carry this tag, in the same order
 * and bit for bit (unless that call was UWMP_IK_TRUNCATED), and its
 * elbow_mm; flags and num_outside_limits are what this branch met. For the
 * posture stage, which knows the branch it wants. */
uwmp_err_t uwmp_ik_solve_branch(const uwmp_arm_t *arm, const uwmp_ik_pose_t *pose,
                                const uwmp_ik_theta3_t *theta3, uint32_t branch, const double hint_rad[],
                                uwmp_ik_result_t *out);

/* The link points (arm.h: base, shoulder, elbow, wrist, tip) of solution
 * branch `branch` of `res`, from the solver's own trigonometry instead of
 * a second FK: the same points as uwmp_arm_fk within 1e-9 mm. In W when
 * base_in_w is given (as uwmp_arm_fk), else in B. */
void uwmp_ik_link_points(const uwmp_arm_t *arm, const uwmp_ik_pose_t *pose, const uwmp_ik_result_t *res,
                         uint32_t branch, const uwmp_pose_t *base_in_w,
                         double points_mm[UWMP_ARM_POINTS][3]);

/* The branch tag of a joint vector (what uwmp_ik_solve tags it with, away
 * from the singularities). */
uint32_t uwmp_ik_branch_of(const uwmp_arm_t *arm, const double q_rad[]);

/* The atan2 the closed form uses: a Cephes-style rational approximation,
 * within 1e-15 rad of libm's and about twice as fast (exposed for its test). */
double uwmp_ik_atan2(double y, double x);

/* ---- damped least squares ---- */
typedef struct {
    int max_iterations; /* bound on iterations (one FK + one 6x7 DLS each) */
    double tol_mm;      /* converged when the position error is below this, mm */
    double tol_rad;     /* ... and the rotation error below this, rad */
    double length_mm;   /* length that weighs mm against rad in the error */
    double lambda;      /* initial damping (Levenberg-Marquardt: adapted per step) */
    int fixed_joint;    /* joint held at its seed value (theta3 -> 2), or -1 */
} uwmp_dls_options_t;

#define UWMP_DEFAULT_DLS_MAX_ITERATIONS 200
#define UWMP_DEFAULT_DLS_TOL_MM 1e-9
#define UWMP_DEFAULT_DLS_TOL_RAD 1e-12
#define UWMP_DEFAULT_DLS_LENGTH_MM 1000.0
#define UWMP_DEFAULT_DLS_LAMBDA 1e-2

/* Defaults above; fixed_joint = arm->redundant_joint. */
void uwmp_dls_options_default(uwmp_dls_options_t *opt, const uwmp_arm_t *arm);

typedef struct {
    bool converged;
    int iterations;
    double err_mm, err_rad; /* final errors */
} uwmp_dls_info_t;

/* Numerical IK from seed_rad towards tool_in_b; joints stay within their
 * limits (each step is clamped). q_out holds the best iterate whether or
 * not it converged (see info). Works for any validated arm. */
uwmp_err_t uwmp_ik_dls(const uwmp_arm_t *arm, const uwmp_pose_t *tool_in_b, const double seed_rad[],
                       const uwmp_dls_options_t *opt, double q_out[], uwmp_dls_info_t *info);

#endif /* UWMP_IK_H */
