/* The whole plan (paper Fig. 10): the tip path plane by plane (path.h),
 * and for each new point its posture; when a point has no posture, its
 * plane's next-best cube is tried and the path re-joined.
 *
 * How the postures are chosen is a strategy (posture_search):
 *   greedy  the paper's choice: at each point the posture of least E
 *           (posture.h) given the previous one, from the best start
 *           posture, then the next start posture when the fallbacks run
 *           out; fast, and blind to dead ends further on;
 *   chain   the complete search of chain.h (default; `auto` and the old
 *           `dp` mean it too): the same greedy choice first, then, at a dead
 *           end, every other posture chain before a cube is given up, so a
 *           point is declared to have no posture only when no chain through
 *           the points before reaches it.
 * The beam search and the dynamic programme of earlier versions are gone:
 * the beam measured no gain, and the chain search is complete where the
 * programme kept 64 states a point.
 *
 * One caller-owned struct holds everything (the daemon keeps one static
 * instance): the arm model, the workspace of the current scene, the path
 * and posture state, and the trajectory buffer. Nothing allocates; one
 * budget (budget.h) carries the request's deadline through every stage, and
 * a plan that time cut short answers DEADLINE. */
#ifndef UWMP_PLANNER_H
#define UWMP_PLANNER_H

#include <stdbool.h>
#include <stdint.h>

#include "uwmp/arm.h"
#include "uwmp/budget.h"
#include "uwmp/chain.h"
#include "uwmp/clock.h"
#include "uwmp/path.h"
#include "uwmp/posture.h"
#include "uwmp/request.h"
#include "uwmp/scene.h"
#include "uwmp/workspace.h"

#define UWMP_START_TOLERANCE_MM 1.0 /* start_joints must put the tip this near the start */
#define UWMP_START_ALTERNATIVES 8   /* greedy: start postures tried in turn */
#define UWMP_START_POOL 64          /* greedy: ranked start postures they are picked from */
#define UWMP_START_PER_THETA3 2     /* greedy: at most this many alternatives share a theta3 value */

/* One point of the trajectory (waypoint_t of protocol.md). */
typedef struct {
    int32_t cube[3];
    double tip_mm[3]; /* W */
    double rpy[3];    /* tool posture, URDF roll pitch yaw, rad */
    double joints_rad[UWMP_MAX_JOINTS];
    uint32_t branch; /* IK branch tag (ik.h) */
    double link_points_mm[UWMP_ARM_POINTS][3];
    double clearance_mm; /* smallest link-surface clearance (posture.h: exact near contact) */
    double drag_area_m2; /* the paper's g3 */
    double drag_n;       /* cross-flow drag of the motion into this posture (timed, timing.h) */
    double evaluation;   /* E, eq. (3) */
    double time_s;       /* from the start of the motion (timing.h) */
    double joint_velocities_rad_s[UWMP_MAX_JOINTS]; /* at this waypoint */
    double base_force_n[3];   /* drag on the vehicle at the arm's base, W axes (timing.h) */
    double base_moment_nm[3]; /* about the arm's base, W axes */
} uwmp_waypoint_t;

typedef struct {
    uwmp_status_t status;
    char message[192];
    int axis; /* sweep axis used: 0 x, 1 y, 2 z */
    int32_t num_waypoints;
    uwmp_waypoint_t waypoint[UWMP_MAX_PLANES];
    int64_t plan_us;    /* on the injected clock, the whole call */
    int64_t path_us;    /* of it, choosing tip-path points (GA, segments, guide) */
    int64_t posture_us; /* of it, choosing postures */
    int64_t generations_total;
    int32_t fallbacks;  /* cubes replaced by their plane's next-best for want of a posture */
    int32_t backtracks; /* path dead ends */
    int64_t ik_calls;
    int64_t collision_checks;
    int32_t planes_cut;      /* planes whose GA the deadline stopped early */
    int32_t start_retries;   /* start postures abandoned because they led to no posture (greedy) */
    int64_t nodes_entered;   /* chain search: postures entered (chain.h) */
    int64_t nodes_scored;    /* chain search: postures collision-checked */
    int64_t motions_blocked; /* chain search: motions refused */
    /* The timed motion (timing.h), and what it was timed against. */
    double tip_speed_mps;
    double max_velocity_rad_s[UWMP_MAX_JOINTS];
    double max_acceleration_rad_s2[UWMP_MAX_JOINTS];
    double duration_s;
    double peak_velocity_ratio;                      /* max over joints and time of |q_j'| / vmax_j */
    double peak_acceleration_ratio;                  /* max over joints and time of |q_j''| / amax_j */
    double peak_base_force_n, mean_base_force_n;     /* |F| on the vehicle: peak, time mean */
    double peak_base_moment_nm, mean_base_moment_nm; /* |M| about the arm's base */
} uwmp_trajectory_t;

/* The arena's size (below): its largest member. */
#define UWMP_PLANNER_MAX3(a, b, c) ((a) > (b) ? ((a) > (c) ? (a) : (c)) : ((b) > (c) ? (b) : (c)))
#define UWMP_PLANNER_ARENA_BYTES                                        \
    UWMP_PLANNER_MAX3(sizeof(uwmp_chain_t), sizeof(uwmp_guide_queue_t), \
                      sizeof(uwmp_posture_candidate_t) * UWMP_POSTURE_MAX_CANDIDATES)

typedef struct {
    uwmp_arm_t arm;
    uwmp_scene_t scene; /* the current scene (a copy) */
    bool have_scene;
    uwmp_workspace_t ws;
    uwmp_request_t request; /* the request being planned (a copy) */
    uwmp_budget_t budget;   /* this plan's deadline, carried through every stage */
    uwmp_path_t path;
    uwmp_posture_ctx_t posture;
    uwmp_posture_t postures[UWMP_MAX_PLANES]; /* the chosen chain, once complete */
    /* The arena: three states whose lifetimes never overlap share one
     * storage (13 MiB less than three):
     *   chain        the chain search's state, from uwmp_chain_begin to the
     *                end of the plan (plan_chain.c reads it back into
     *                postures[] and traj);
     *   guide_queue  the guide's build scratch, inside uwmp_guide_build
     *                only (path.guide_queue points here): the guide is
     *                built in uwmp_path_begin (guide on), between two chain
     *                searches (guide auto; the second begins after it), or
     *                by the greedy strategy, which has no chain;
     *   candidates   uwmp_posture_rank's, inside that call only
     *                (posture.candidate points here): the greedy strategy
     *                calls it, the chain search never does.
     * plan_chain.c proves the chain's part at run time: no guide build and
     * no rank call happens between uwmp_chain_begin and the end of the plan
     * (the guide's and the posture context's counters, outside the arena,
     * are unchanged), or the plan answers INTERNAL. Between plans the
     * arena is idle: uwmp_planner_idle_arena lends it out as bytes. */
    union {
        uwmp_chain_t chain;
        uwmp_guide_queue_t guide_queue;
        uwmp_posture_candidate_t candidates[UWMP_POSTURE_MAX_CANDIDATES];
        unsigned char arena[UWMP_PLANNER_ARENA_BYTES]; /* all of it, as bytes */
    };
    uwmp_posture_t starts[UWMP_START_ALTERNATIVES]; /* greedy */
    uwmp_posture_t start_pool[UWMP_START_POOL];
    int32_t num_starts;
    uwmp_trajectory_t traj;
} uwmp_planner_t;

/* The arena (see uwmp_planner_t) as *bytes of scratch for the caller:
 * from the return of uwmp_planner_plan (its result is in traj by then)
 * to the next call of uwmp_planner_plan, the planner reads nothing from
 * it. uwmpd encodes its LCM replies there. */
static inline unsigned char *uwmp_planner_idle_arena(uwmp_planner_t *pl, size_t *bytes)
{
    *bytes = sizeof pl->arena;
    return pl->arena;
}

/* Set the arm (NULL: the PA-10 7C default); no scene yet. */
uwmp_err_t uwmp_planner_init(uwmp_planner_t *pl, const uwmp_arm_t *arm, uwmp_fault_t *fault);

/* Replace the scene whole (protocol: a scene replaces the previous one). */
uwmp_err_t uwmp_planner_set_scene(uwmp_planner_t *pl, const uwmp_scene_t *scene, uwmp_fault_t *fault);

/* Plan one request against the current scene into pl->traj; returns its
 * status. Deterministic: same scene, request and seed give the same
 * trajectory bytes; the clock only decides whether the answer is DEADLINE. */
uwmp_status_t uwmp_planner_plan(uwmp_planner_t *pl, const uwmp_request_t *request,
                                const uwmp_clock_t *clock);

#endif /* UWMP_PLANNER_H */
