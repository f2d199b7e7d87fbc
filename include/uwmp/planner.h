/* The whole plan (paper Fig. 10): the tip path plane by plane (path.h),
 * and for each new point the posture (posture.h); when a point has no
 * posture, its plane's next-best cube is tried and the path re-joined.
 *
 * Postures (beyond the paper's greedy choice, posture_beam > 1): a beam
 * search keeps, at every point, the posture_beam best posture chains
 * (distinct theta3 and branch), each extended by the best postures that
 * follow it; the start alternatives all enter the beam at point 0. A chain
 * that runs into a joint limit or a singularity is then replaced by
 * another instead of stopping the plan; the plan takes the chain of least
 * total E. posture_beam = 1 is the paper's greedy choice, with the start
 * alternatives tried one after the other.
 *
 * posture_search dp (beyond the paper): a dynamic programme over every
 * contact-free posture of every point (all theta3 samples and branches, at
 * most UWMP_DP_STATES per point): each keeps the chain of least total E
 * that reaches it within max_joint_step_rad and with a clear motion, so a
 * family of postures that runs into a joint limit simply ends while the
 * others go on. posture_search auto (the default) runs the greedy choice
 * first and the programme only when the greedy choice finds no posture.
 *
 * One caller-owned struct holds everything (the daemon keeps one static
 * instance): the arm model, the workspace of the current scene, the path
 * and posture state, and the trajectory buffer. Nothing allocates; both
 * stages share the request's deadline on the injected clock. */
#ifndef UWMP_PLANNER_H
#define UWMP_PLANNER_H

#include <stdbool.h>
#include <stdint.h>

#include "uwmp/arm.h"
#include "uwmp/budget.h"
#include "uwmp/clock.h"
#include "uwmp/path.h"
#include "uwmp/posture.h"
#include "uwmp/request.h"
#include "uwmp/scene.h"
#include "uwmp/workspace.h"

#define UWMP_START_TOLERANCE_MM 1.0 /* start_joints must put the tip this near the start */
#define UWMP_START_ALTERNATIVES 8   /* start postures tried when one leads to no posture */
#define UWMP_START_PROBES 16        /* steps of the look-ahead that orders them */
#define UWMP_START_POOL 64          /* ranked start postures they are picked from */
#define UWMP_START_PER_THETA3 2     /* at most this many alternatives share a theta3 value */
#define UWMP_DP_STATES 64           /* postures kept per point by the dynamic programme */
#define UWMP_DP_PARENT_TRIES 4      /* parents tried per state when a motion is blocked */
#define UWMP_DP_SCRATCH 1024        /* candidates considered per point */

/* One state of the dynamic programme: a posture of one point and the best
 * chain that ends in it. */
typedef struct {
    double joints_rad[UWMP_MAX_JOINTS];
    uint32_t branch;
    double node;    /* its own terms: k2 g2' + k3 g3' + k_limit g4' */
    double value;   /* least total E of a chain from the start to here */
    int32_t parent; /* in the states of the point before */
} uwmp_dp_state_t;

/* One point of the trajectory (waypoint_t of protocol.md). */
typedef struct {
    int32_t cube[3];
    double tip_mm[3];      /* W */
    double rpy[3];         /* tool posture, URDF roll pitch yaw, rad */
    double joints_rad[UWMP_MAX_JOINTS];
    uint32_t branch;       /* IK branch tag (ik.h) */
    double link_points_mm[UWMP_ARM_POINTS][3];
    double clearance_mm;   /* smallest link-surface clearance (posture.h: exact near contact) */
    double drag_area_m2;   /* the paper's g3 */
    double drag_n;         /* cross-flow drag of the motion into this posture */
    double evaluation;     /* E, eq. (3) */
} uwmp_waypoint_t;

typedef struct {
    uwmp_status_t status;
    char message[192];
    int axis;                /* sweep axis used: 0 x, 1 y, 2 z */
    int32_t num_waypoints;
    uwmp_waypoint_t waypoint[UWMP_MAX_PLANES];
    int64_t plan_us;         /* on the injected clock, the whole call */
    int64_t path_us;         /* of it, choosing tip-path points (GA, segments, guide) */
    int64_t posture_us;      /* of it, choosing postures */
    int64_t generations_total;
    int32_t fallbacks;       /* cubes replaced by their plane's next-best for want of a posture */
    int32_t backtracks;      /* path dead ends */
    int64_t ik_calls;
    int64_t collision_checks;
    int32_t planes_cut;      /* planes whose GA the deadline stopped early */
    int32_t start_retries;   /* start postures abandoned because they led to no posture */
} uwmp_trajectory_t;

typedef struct {
    uwmp_arm_t arm;
    uwmp_scene_t scene;      /* the current scene (a copy) */
    bool have_scene;
    uwmp_workspace_t ws;
    uwmp_request_t request;  /* the request being planned (a copy) */
    uwmp_budget_t budget;    /* this plan's deadline, carried through every stage */
    uwmp_path_t path;
    uwmp_posture_ctx_t posture;
    uwmp_posture_t postures[UWMP_MAX_PLANES]; /* the chosen chain, once complete */
    /* The beam: per point, up to posture_beam postures (the starts at point
     * 0), each with the total E of its chain and its parent at the point
     * before. */
    uwmp_posture_t beam[UWMP_MAX_PLANES][UWMP_MAX_POSTURE_BEAM];
    int32_t beam_parent[UWMP_MAX_PLANES][UWMP_MAX_POSTURE_BEAM];
    double beam_total[UWMP_MAX_PLANES][UWMP_MAX_POSTURE_BEAM];
    int32_t beam_count[UWMP_MAX_PLANES];
    uwmp_posture_t ranked[UWMP_MAX_POSTURE_BEAM]; /* scratch of one expansion */
    bool dp;                 /* this attempt runs the dynamic programme */
    uwmp_dp_state_t dp_state[UWMP_MAX_PLANES][UWMP_DP_STATES];
    int32_t dp_count[UWMP_MAX_PLANES];
    uwmp_posture_t dp_posture;        /* scratch: the candidate being scored */
    double dp_reach[UWMP_DP_SCRATCH]; /* best chain value reaching each candidate, before g2 */
    uwmp_posture_t starts[UWMP_START_ALTERNATIVES];
    uwmp_posture_t start_pool[UWMP_START_POOL];
    int32_t num_starts;
    uwmp_trajectory_t traj;
} uwmp_planner_t;

/* Set the arm (NULL: the PA-10 7C default); no scene yet. */
uwmp_err_t uwmp_planner_init(uwmp_planner_t *pl, const uwmp_arm_t *arm, uwmp_fault_t *fault);

/* Replace the scene whole (protocol: a scene replaces the previous one). */
uwmp_err_t uwmp_planner_set_scene(uwmp_planner_t *pl, const uwmp_scene_t *scene, uwmp_fault_t *fault);

/* Plan one request against the current scene into pl->traj; returns its
 * status. Deterministic: same scene, request and seed give the same
 * trajectory, unless the deadline cut a GA short (traj.planes_cut). */
uwmp_status_t uwmp_planner_plan(uwmp_planner_t *pl, const uwmp_request_t *request,
                                const uwmp_clock_t *clock);

#endif /* UWMP_PLANNER_H */
