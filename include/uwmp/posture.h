/* Posture selection (paper §4, eq. (2)-(9), Fig. 10): for one point of the
 * tip path, the joint vector J that reaches the tool pose, avoids the
 * obstacles, changes least from the previous posture and meets the least
 * water drag.
 *
 * Candidates. The redundant joint theta3 is fixed at N = theta3_samples
 * values, theta3_k = lo + (k + 1/2) (hi - lo) / N over its limits, and the
 * closed-form IK gives every branch within the limits for each (ik.h).
 * Since g1 >= sqrt(w_3) |theta3 - theta3_prev|, samples that cannot pass
 * the g1 limit are skipped before any IK call: an exact pruning. The IK's
 * pose part is worked out once per tool pose, the samples' sines and
 * cosines once per plan, and a candidate's link points come from the IK's
 * own trigonometry (uwmp_ik_link_points), not from an FK.
 *
 * Score, eq. (3), smaller is better: E = k1 g1' + k2 g2' + k3 g3', the
 * terms made dimensionless so that the weights k mean what they say:
 *   g1 (eq. 4) = sqrt(sum_j w_j dtheta_j^2), rad, w_j = how many of the four
 *        link vectors joint j moves (computed from the model);
 *        g1' = g1 / max_joint_step_rad.
 *   g2 (eq. 5) = sum over the four links m of R (1 - c_m / R)^2 for
 *        c_m < R, else 0, mm, where c_m is the clearance of link m's capsule
 *        surface from the nearest obstacle cube (collide.h: exact below
 *        max(two cubes, the margin); above that, up to R, estimated from the
 *        distance field at UWMP_G2_SAMPLES points of the link) and
 *        R = UWMP_LINK_INFLUENCE_MM.
 *        Like f2 it falls with distance, so minimising E prefers clearance
 *        (the paper's "sum of distances" would be maximised).
 *        g2' = g2 / R: one link touching weighs 1, as much as the largest
 *        allowed joint step or the worst drag.
 *   g3 (eq. 6-9) by drag_model: paper, sum of A_m = a_m sin(phi_m), m^2,
 *        g3' = g3 / sum(a_m); morison, the cross-flow drag force, N,
 *        g3' = g3 / (the drag of every link broadside to the reference flow,
 *        |current| + tip speed); moment (issue 16), |M| about the arm's
 *        base of that drag, N m, g3' = g3 / (the moment of the same
 *        broadside drags with the arm stretched straight: each link's at
 *        the distance of its middle from the base).
 * Beyond the paper, E adds k_limit g4', g4' = sum_j (1 - m_j / mu)^2 over the
 * joints whose distance m_j to the nearer limit is below mu =
 * UWMP_LIMIT_MARGIN_RAD: one joint at its limit weighs 1. Without it the
 * greedy choice walks into joint limits (the drag term favours postures at
 * the edge of a +-255 degree wrist range, say) and the next point then has
 * no posture within max_joint_step_rad. k_limit = 0 gives the paper's E.
 * Exclusions (the paper's, plus two): a link nearer an obstacle cube than
 * link_clearance_min_mm (contact, Fig. 9 (iii), when the margin is 0; the
 * one clearance oracle of collide.h decides it exactly), g1 > max_joint_step_rad, outside the joint limits (the IK returns
 * none), E >= evaluation_max when that is set, and, beyond the paper, a
 * collision anywhere on the joint-space interpolation from the previous
 * posture (the motion the controller will execute). That check is
 * continuous, not sampled: over an interval of half-width h about a
 * posture, no link point k moves farther than h sum_j |dq_j| D(j, k),
 * D(j, k) a bound on its distance from joint j's axis, nor farther than
 * h |v_k| + h^2 A_k / 2, v_k its velocity in that posture and A_k a bound
 * on its acceleration (uwmp_motion_rates), and a link's segment no
 * farther than the larger of its end points' moves, so one posture in the
 * middle of an interval with each capsule grown by that much covers the
 * whole interval's swept volume; intervals that
 * do not clear are halved (only for the links that did not clear) until the
 * growth is below UWMP_MOTION_STEP_MM, and a grown capsule
 * nearer than link_clearance_min_mm then blocks the motion (conservative by
 * at most that growth): the whole executed motion keeps the margin.
 *
 * Search. Candidates are taken in order of the lower bound k1 g1' + k3 g3'
 * (g2' >= 0); the search stops when that bound reaches the best E found, so
 * most candidates never need a collision check. */
#ifndef UWMP_POSTURE_H
#define UWMP_POSTURE_H

#include <stdbool.h>
#include <stdint.h>

#include "uwmp/arm.h"
#include "uwmp/budget.h"
#include "uwmp/ik.h"
#include "uwmp/request.h"
#include "uwmp/scene.h"
#include "uwmp/workspace.h"

#define UWMP_LINK_INFLUENCE_MM 100.0 /* R of g2 */
#define UWMP_G2_SAMPLES 5            /* field samples per link for g2 beyond the exact range */
#define UWMP_LIMIT_MARGIN_RAD 0.25   /* mu of the joint-limit term */
#define UWMP_EXACT_BELOW_CUBES 2.0  /* link clearances are exact below this many cubes (or the margin) */
#define UWMP_MOTION_STEP_MM 1.0     /* finest capsule growth of the motion check */
#define UWMP_MOTION_MAX_DEPTH 24    /* static bound on the halvings */
#define UWMP_MOTION_MAX_CHECKS 4096 /* and on the postures checked per motion */
#define UWMP_POSTURE_MAX_CANDIDATES (UWMP_MAX_THETA3_SAMPLES * UWMP_IK_MAX_SOLUTIONS)

typedef struct {
    double joints_rad[UWMP_MAX_JOINTS];
    uint32_t branch;
    double g1_rad, g2_mm, g3;                  /* raw terms; g3 in m^2 (paper) or N (morison) */
    double evaluation;                         /* E, eq. (3) */
    double clearance_mm;                       /* smallest link-surface clearance: exact below
                                      UWMP_EXACT_BELOW_CUBES cubes, else a lower bound at most
                                      (sqrt 3 + 1/2) cubes low, capped at the field range */
    double drag_area_m2;                       /* the paper's g3 for this posture */
    double drag_n;                             /* the cross-flow drag force of this motion */
    double link_points_mm[UWMP_ARM_POINTS][3]; /* base, shoulder, elbow, wrist, tip; W */
} uwmp_posture_t;

/* Why no posture was found (for the messages). */
typedef struct {
    int32_t ik_calls;
    int32_t candidates;       /* IK solutions within the limits */
    int32_t over_step;        /* excluded by g1 > max_joint_step_rad */
    int32_t contact;          /* excluded: a link nearer than link_clearance_min_mm (or in contact) */
    int32_t motion_blocked;   /* excluded by the interpolated motion */
    int32_t over_threshold;   /* excluded by evaluation_max */
    int32_t collision_checks; /* capsule checks made */
} uwmp_posture_stats_t;

typedef struct {
    double joints_rad[UWMP_MAX_JOINTS];
    uint32_t branch;
    double g1_rad, g3, drag_area_m2, drag_n;
    double bound; /* k1 g1' + k3 g3' + k_limit g4' */
    bool done;
    double points_mm[UWMP_ARM_POINTS][3];
} uwmp_posture_candidate_t;

/* Everything one selection needs that does not change along a plan. */
typedef struct {
    const uwmp_arm_t *arm;
    const uwmp_workspace_t *ws;
    const uwmp_settings_t *settings;
    uwmp_pose_t base_in_w, w_in_base;
    double current_mps[3];
    double fluid_density;           /* kg/m^3 */
    double weight[UWMP_MAX_JOINTS]; /* w_j of eq. (4) */
    double point_reach_mm[UWMP_MAX_JOINTS]
                         [UWMP_ARM_POINTS]; /* D(j, k): link point k from joint j's axis, bound */
    double point_span_mm[UWMP_MAX_JOINTS]
                        [UWMP_ARM_POINTS]; /* E(j, k): link point k from joint j's frame origin, bound */
    double drag_area_sum_m2;               /* sum a_m: the scale of the paper's g3 */
    double drag_ref_n;                     /* the scale of the Morison g3 */
    double
        drag_ref_nm; /* the scale of the moment g3: drag_ref_n's links at the stretched arm's lever arms */
    uwmp_budget_t *budget; /* the plan's time budget (NULL: never runs out) */
    bool late;             /* a search was stopped because the budget ran out */
    /* The IK's per-plan and per-pose parts: theta3 sample k with its sine
     * and cosine (built once per plan), and the pose part of the last
     * tool pose solved (ik_pose_of: that pose in B; ik_pose_err: what
     * uwmp_ik_prepare said), reused while the pose stays the same. */
    uwmp_ik_theta3_t theta3[UWMP_MAX_THETA3_SAMPLES];
    int32_t num_theta3; /* the table's theta3_samples */
    uwmp_pose_t ik_pose_of;
    uwmp_ik_pose_t ik_pose;
    uwmp_err_t ik_pose_err;
    bool ik_pose_known;
    /* The candidates of one uwmp_posture_rank call: UWMP_POSTURE_MAX_CANDIDATES
     * records, the caller's (the planner points it into its arena after
     * uwmp_posture_init, planner.h), written and read only inside that call;
     * rank_calls counts the calls, for the arena's check. NULL: rank finds
     * no posture. */
    int32_t num_candidates;
    uwmp_posture_candidate_t *candidate;
    int64_t rank_calls;
} uwmp_posture_ctx_t;

/* w_j of eq. (4): how many of the four link vectors joint j moves, found by
 * perturbing each joint at a generic posture of the model. */
void uwmp_joint_weights(const uwmp_arm_t *arm, double weight[UWMP_MAX_JOINTS]);

void uwmp_posture_init(uwmp_posture_ctx_t *ctx, const uwmp_arm_t *arm, const uwmp_workspace_t *ws,
                       const uwmp_scene_t *scene, const uwmp_settings_t *settings);

/* eq. (4). */
double uwmp_posture_g1(const uwmp_posture_ctx_t *ctx, const double q[], const double prev[]);

/* The joint-limit term g4' (dimensionless, see above). */
double uwmp_posture_limit_term(const uwmp_arm_t *arm, const double q[]);

/* eq. (5) as shaped above, from the four link clearances, mm. */
double uwmp_posture_g2(const double clearance_mm[UWMP_ARM_LINKS]);

/* Choose the posture for tool pose tool_in_w. prev: the previous posture,
 * or NULL for the start (then g1 = 0 and no motion check).
 * tip_velocity_mps: the tip's velocity along the path (W); segment_s: the
 * time of the motion from prev (Morison drag). False when no candidate is
 * left; stats say why. */
bool uwmp_posture_select(uwmp_posture_ctx_t *ctx, const uwmp_pose_t *tool_in_w,
                         const uwmp_posture_t *prev, const double tip_velocity_mps[3], double segment_s,
                         uwmp_posture_t *out, uwmp_posture_stats_t *stats);

/* The max best postures (fewer when fewer fit), best first: the start of a
 * plan keeps alternatives in case its first choice leads nowhere. */
int32_t uwmp_posture_rank(uwmp_posture_ctx_t *ctx, const uwmp_pose_t *tool_in_w,
                          const uwmp_posture_t *prev, const double tip_velocity_mps[3], double segment_s,
                          uwmp_posture_t *out, int32_t max, uwmp_posture_stats_t *stats);

/* Score a given posture (the start joints of a request) with g1 = 0:
 * false on contact. */
bool uwmp_posture_evaluate(uwmp_posture_ctx_t *ctx, const double q[], uwmp_posture_t *out,
                           uwmp_posture_stats_t *stats);

/* Every figure of posture q reached from prev (NULL: none, g1 = 0) with
 * the tip at tip_velocity_mps over segment_s: g1, g2, g3, E, the drag
 * figures; false when a link keeps less than link_clearance_min_mm. */
bool uwmp_posture_describe(uwmp_posture_ctx_t *ctx, const double q[], const uwmp_posture_t *prev,
                           const double tip_velocity_mps[3], double segment_s, uwmp_posture_t *out,
                           uwmp_posture_stats_t *stats);

/* The exact smallest link clearance of posture q (below the distance
 * field's range, 200 mm by default; beyond it the range, meaning "at
 * least"): what a waypoint reports as clearance_mm. */
double uwmp_posture_exact_clearance_mm(const uwmp_posture_ctx_t *ctx, const double q[]);

/* The rates of the motion q0 + t (q1 - q0), t in [0, 1] (the
 * derivation is in posture.c): dq, and for each link point k bounds S_k on its speed and
 * A_k on its acceleration, mm per unit t (squared), in every posture of it. */
typedef struct {
    double dq_rad[UWMP_MAX_JOINTS];
    double speed_mm[UWMP_ARM_POINTS];
    double accel_mm[UWMP_ARM_POINTS];
} uwmp_motion_rates_t;

void uwmp_motion_rates(const uwmp_posture_ctx_t *ctx, const double q0[], const double q1[],
                       uwmp_motion_rates_t *out);

/* How far link point k can be from where it is in the posture of fk (in W,
 * at t = m of the motion of `rates`) anywhere in [m - half, m + half]:
 * min(half S_k, half |dp_k/dt (m)| + half^2 A_k / 2), mm. */
double uwmp_motion_point_reach_mm(const uwmp_posture_ctx_t *ctx, const uwmp_motion_rates_t *rates,
                                  const uwmp_fk_t *fk, int k, double half);

/* True when the joint-space interpolation q0 -> q1 is free of contact
 * (continuous check, see above; the end postures are checked as well). */
bool uwmp_motion_clear(const uwmp_posture_ctx_t *ctx, const double q0[], const double q1[],
                       uwmp_posture_stats_t *stats);

/* Node primitives of the chain search (chain.h). */
double uwmp_posture_theta3(const uwmp_posture_ctx_t *ctx, int32_t k); /* sample k, rad */
double uwmp_posture_theta3_reach(const uwmp_posture_ctx_t *ctx);      /* |d theta3| any step allows */
/* The IK solutions within the limits of sample k (hint: all zero). */
int32_t uwmp_posture_solve_sample(uwmp_posture_ctx_t *ctx, const uwmp_pose_t *tool_in_b, int32_t k,
                                  uwmp_ik_result_t *ik);
/* False when a link of posture q keeps less than link_clearance_min_mm;
 * else *terms = k2 g2' + k3 g3' (g3 as the start of a motion, for the
 * Morison model: the current alone). With k_limit g4' and k1 g1' that
 * makes E. q is a solution of uwmp_posture_solve_sample for tool_in_b,
 * of IK branch `branch`: its link points come from the one-branch IK
 * (uwmp_ik_solve_branch), not from an FK. tool_in_b NULL: q is any
 * posture (the given start joints), and the FK gives them. */
bool uwmp_posture_node_score(uwmp_posture_ctx_t *ctx, const uwmp_pose_t *tool_in_b, const double q[],
                             uint32_t branch, const double tip_velocity_mps[3], double *terms,
                             uwmp_posture_stats_t *stats);

/* Whether node posture q (as uwmp_posture_node_score takes it) keeps
 * link_clearance_min_mm from every obstacle: the same decision as
 * uwmp_posture_node_score's (the one clearance oracle decides it exactly),
 * without g2's and g3's figures. */
bool uwmp_posture_node_valid(uwmp_posture_ctx_t *ctx, const uwmp_pose_t *tool_in_b, const double q[],
                             uint32_t branch, uwmp_posture_stats_t *stats);

/* Whether any theta3 sample reaches tool pose tool_in_w within the joint
 * limits (obstacles aside); stops at the first that does. */
bool uwmp_posture_reachable(const uwmp_posture_ctx_t *ctx, const uwmp_pose_t *tool_in_w,
                            uwmp_posture_stats_t *stats);

#endif /* UWMP_POSTURE_H */
