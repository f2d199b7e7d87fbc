/* The whole plan (planner.h): the request checked, the ends checked, the
 * strategy of posture_search run (plan_chain.c, plan_greedy.c), the
 * status made honest, the waypoints written. */
#include <math.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <string.h>

#include "plan_internal.h"
#include "uwmp/drag.h"
#include "uwmp/timing.h"
#include "uwmp/tool_pose.h"

uwmp_err_t uwmp_planner_init(uwmp_planner_t *pl, const uwmp_arm_t *arm, uwmp_fault_t *fault)
{
    if (arm)
        pl->arm = *arm;
    else
        uwmp_arm_default_pa10(&pl->arm);
    pl->have_scene = false;
    pl->path.guide_queue = &pl->guide_queue; /* the arena (planner.h) */
    pl->posture.candidate = pl->candidates;
    pl->traj.status = UWMP_STATUS_STALE_SCENE;
    pl->traj.num_waypoints = 0;
    return uwmp_arm_validate(&pl->arm, fault);
}

/* A scene that differs from the current one by a few boxes updates the
 * workspace in place (uwmp_ws_update: bit for bit a full build, which it
 * falls back to otherwise); so pl->scene keeps the whole current scene. */
uwmp_err_t uwmp_planner_set_scene(uwmp_planner_t *pl, const uwmp_scene_t *scene, uwmp_fault_t *fault)
{
    const bool had_scene = pl->have_scene;
    pl->have_scene = false;
    const uwmp_err_t e = had_scene ? uwmp_ws_update(&pl->ws, &pl->scene, scene, NULL, NULL, fault)
                                   : uwmp_ws_build(&pl->ws, scene, NULL, fault);
    if (e != UWMP_OK)
        return e;
    if (scene != &pl->scene) {
        pl->scene.cube_mm = scene->cube_mm;
        memcpy(pl->scene.bounds_min_mm, scene->bounds_min_mm, sizeof scene->bounds_min_mm);
        memcpy(pl->scene.bounds_max_mm, scene->bounds_max_mm, sizeof scene->bounds_max_mm);
        memcpy(pl->scene.base_pose, scene->base_pose, sizeof scene->base_pose);
        memcpy(pl->scene.current_mps, scene->current_mps, sizeof scene->current_mps);
        pl->scene.fluid_density = scene->fluid_density;
        pl->scene.num_boxes = scene->num_boxes; /* only the entries in use are copied */
        pl->scene.num_cubes = scene->num_cubes;
        memcpy(pl->scene.boxes, scene->boxes, (size_t)scene->num_boxes * sizeof scene->boxes[0]);
        memcpy(pl->scene.cubes, scene->cubes, (size_t)scene->num_cubes * sizeof scene->cubes[0]);
    }
    pl->have_scene = true;
    return UWMP_OK;
}

/* ---- small pieces ---- */

uwmp_status_t uwmp_plan_finish(uwmp_planner_t *pl, uwmp_status_t st, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(pl->traj.message, sizeof pl->traj.message, fmt, ap);
    va_end(ap);
    return pl->traj.status = st;
}

void uwmp_plan_point_pose(const uwmp_planner_t *pl, int32_t i, uwmp_pose_t *tool_in_w)
{
    uwmp_chain_point_pose(&pl->path, &pl->request, i, pl->path.cube[i], tool_in_w); /* one definition */
}

/* The tip's velocity arriving at point i (constant speed along the
 * path), m/s; returns the time of that segment, s. Zero at the start. */
double uwmp_plan_tip_motion(const uwmp_planner_t *pl, int32_t i, double v_mps[3])
{
    if (i == 0) {
        v_mps[0] = v_mps[1] = v_mps[2] = 0.0;
        return 1.0;
    }
    uwmp_pose_t a, b;
    double dt_s;
    uwmp_plan_point_pose(pl, i - 1, &a);
    uwmp_plan_point_pose(pl, i, &b);
    uwmp_drag_tip_motion(a.t_mm, b.t_mm, pl->request.settings.tip_speed_mps, v_mps, &dt_s);
    return dt_s > 0.0 ? dt_s : 1e-3; /* a repeated point: no motion, any positive time */
}

void uwmp_plan_count(uwmp_trajectory_t *t, const uwmp_posture_stats_t *s)
{
    t->ik_calls += s->ik_calls;
    t->collision_checks += s->collision_checks;
}

/* ---- the ends ---- */

/* start_joints, if given, must be within the limits, put the tip on the
 * start and touch nothing; either way the start and the goal must be
 * reachable at all (some IK solution within the limits), or the whole
 * path would be planned for nothing. */
static uwmp_status_t check_ends(uwmp_planner_t *pl)
{
    const uwmp_request_t *r = &pl->request;
    uwmp_posture_stats_t stats = {0};
    uwmp_status_t st = UWMP_STATUS_OK;
    uwmp_pose_t pose;
    if (r->has_start_joints) {
        const int bad = uwmp_arm_first_outside_limits(&pl->arm, r->start_joints);
        if (bad >= 0)
            return uwmp_plan_finish(pl, UWMP_STATUS_BAD_REQUEST,
                                    "start_joints: joint %d is outside its limits", bad + 1);
        uwmp_fk_t fk;
        uwmp_arm_fk(&pl->arm, r->start_joints, &pl->posture.base_in_w, &fk);
        double d2 = 0.0;
        for (int k = 0; k < 3; k++)
            d2 += (fk.point_mm[UWMP_ARM_POINTS - 1][k] - r->start_mm[k]) *
                  (fk.point_mm[UWMP_ARM_POINTS - 1][k] - r->start_mm[k]);
        if (sqrt(d2) > UWMP_START_TOLERANCE_MM)
            return uwmp_plan_finish(pl, UWMP_STATUS_BAD_REQUEST,
                                    "start_joints put the tip %.1f mm from start; expected within %.1f "
                                    "mm",
                                    sqrt(d2), UWMP_START_TOLERANCE_MM);
        if (!uwmp_posture_evaluate(&pl->posture, r->start_joints, &pl->starts[0], &stats))
            st = uwmp_plan_finish(pl, UWMP_STATUS_START_BLOCKED,
                                  "the arm at start_joints comes within link_clearance_min_mm (%.1f mm) "
                                  "of an obstacle",
                                  r->settings.link_clearance_min_mm);
    } else {
        uwmp_plan_point_pose(pl, 0, &pose);
        if (!uwmp_posture_reachable(&pl->posture, &pose, &stats))
            st = uwmp_plan_finish(pl, UWMP_STATUS_UNREACHABLE,
                                  "the start pose is outside the arm's reach or joint limits");
    }
    if (st == UWMP_STATUS_OK) {
        uwmp_plan_point_pose(pl, pl->path.num_points - 1, &pose);
        if (!uwmp_posture_reachable(&pl->posture, &pose, &stats))
            st = uwmp_plan_finish(pl, UWMP_STATUS_UNREACHABLE,
                                  "the goal pose is outside the arm's reach or joint limits");
    }
    uwmp_plan_count(&pl->traj, &stats);
    return st;
}

/* A plan that time cut short answers DEADLINE, whatever stage was
 * running: a search stopped by the budget has not shown that no posture,
 * path or start exists. */
static uwmp_status_t honest_status(uwmp_planner_t *pl, uwmp_status_t st)
{
    const bool time_ran_out = pl->budget.spent || pl->posture.late ||
                              pl->path.status == UWMP_STATUS_DEADLINE;
    if (st == UWMP_STATUS_OK || st == UWMP_STATUS_DEADLINE || st == UWMP_STATUS_BAD_REQUEST ||
        st == UWMP_STATUS_STALE_SCENE || !time_ran_out)
        return st;
    char why[sizeof pl->traj.message];
    memcpy(why, pl->traj.message, sizeof why);
    return uwmp_plan_finish(pl, UWMP_STATUS_DEADLINE,
                            "deadline of %.3f ms reached before the search ended (%.120s)",
                            (double)pl->request.deadline_us / 1000.0, why);
}

/* The waypoints, with exact clearances; false when the budget ran out
 * first (the plan then answers DEADLINE: it is not complete in time). */
static bool write_trajectory(uwmp_planner_t *pl)
{
    uwmp_trajectory_t *t = &pl->traj;
    t->num_waypoints = pl->path.depth;
    for (int32_t i = 0; i < pl->path.depth; i++) {
        if (uwmp_budget_spent(&pl->budget)) {
            t->num_waypoints = 0;
            return false;
        }
        uwmp_waypoint_t *w = &t->waypoint[i];
        const uwmp_posture_t *q = &pl->postures[i];
        uwmp_pose_t pose;
        uwmp_plan_point_pose(pl, i, &pose);
        memcpy(w->cube, pl->path.cube[i], sizeof w->cube);
        memcpy(w->tip_mm, pose.t_mm, sizeof w->tip_mm);
        const int32_t n = pl->path.num_points;
        uwmp_tool_rpy_near(&pose, pl->request.start_rpy, pl->request.goal_rpy,
                           n > 1 ? (double)i / (n - 1) : 0.0, w->rpy);
        memcpy(w->joints_rad, q->joints_rad, sizeof w->joints_rad);
        w->branch = q->branch;
        memcpy(w->link_points_mm, q->link_points_mm, sizeof w->link_points_mm);
        w->clearance_mm = uwmp_posture_exact_clearance_mm(&pl->posture, q->joints_rad);
        w->drag_area_m2 = q->drag_area_m2;
        w->drag_n = q->drag_n;
        w->evaluation = q->evaluation;
    }
    return true;
}

/* Times, velocities and the drag wrench of the waypoints (timing.h). */
static bool time_trajectory(uwmp_planner_t *pl)
{
    uwmp_timing_env_t env;
    env.base_in_w = pl->posture.base_in_w;
    memcpy(env.current_mps, pl->scene.current_mps, sizeof env.current_mps);
    env.fluid_density = pl->scene.fluid_density;
    env.tip_speed_mps = pl->request.settings.tip_speed_mps;
    if (uwmp_timing_apply(&pl->arm, &env, &pl->traj, &pl->budget))
        return true;
    pl->traj.num_waypoints = 0;
    return false;
}

static void reset_trajectory(uwmp_trajectory_t *t)
{
    memset(t, 0, offsetof(uwmp_trajectory_t, waypoint));
    t->num_waypoints = 0;
    t->ik_calls = t->collision_checks = 0;
    t->fallbacks = t->backtracks = t->planes_cut = t->start_retries = 0;
    t->generations_total = 0;
    t->plan_us = t->path_us = t->posture_us = 0;
    t->nodes_entered = t->nodes_scored = t->motions_blocked = 0;
    t->duration_s = t->peak_velocity_ratio = t->peak_acceleration_ratio = t->tip_speed_mps = 0.0;
    memset(t->max_velocity_rad_s, 0, sizeof t->max_velocity_rad_s);
    memset(t->max_acceleration_rad_s2, 0, sizeof t->max_acceleration_rad_s2);
    t->peak_base_force_n = t->mean_base_force_n = t->peak_base_moment_nm = t->mean_base_moment_nm = 0.0;
}

typedef struct {
    const char *name;
    uwmp_status_t (*plan)(uwmp_planner_t *pl, const uwmp_clock_t *clock);
} strategy_t;

/* posture_search -> strategy (planner.h). */
static const strategy_t strategies[] = {
    [UWMP_SEARCH_GREEDY] = {"greedy", uwmp_plan_greedy},
    [UWMP_SEARCH_CHAIN] = {"chain", uwmp_plan_chain},
    [UWMP_SEARCH_AUTO] = {"chain", uwmp_plan_chain},
};

uwmp_status_t uwmp_planner_plan(uwmp_planner_t *pl, const uwmp_request_t *request,
                                const uwmp_clock_t *clock)
{
    uwmp_trajectory_t *t = &pl->traj;
    const int64_t t0 = uwmp_clock_now(clock);
    reset_trajectory(t);
    if (!pl->have_scene)
        return uwmp_plan_finish(pl, UWMP_STATUS_STALE_SCENE, "no scene yet");
    uwmp_fault_t fault;
    if (uwmp_request_validate(request, &pl->scene, &fault) != UWMP_OK)
        return uwmp_plan_finish(pl, UWMP_STATUS_BAD_REQUEST, "%s: %s", fault.field, fault.message);
    pl->request = *request;
    uwmp_budget_begin(&pl->budget, clock, request->deadline_us);
    uwmp_posture_init(&pl->posture, &pl->arm, &pl->ws, &pl->scene, &pl->request.settings);
    pl->posture.budget = &pl->budget;
    pl->posture.candidate = pl->candidates; /* the arena (planner.h) */
    pl->path.guide_queue = &pl->guide_queue;
    uwmp_status_t st = uwmp_path_begin(&pl->path, &pl->ws, &pl->request, clock);
    pl->path.deadline_ns = pl->budget.deadline_ns; /* one deadline for every stage */
    if (st != UWMP_STATUS_OK)
        uwmp_plan_finish(pl, st, "%s", pl->path.message);
    else
        st = check_ends(pl);
    if (st == UWMP_STATUS_OK)
        st = strategies[pl->request.settings.posture_search].plan(pl, clock);
    st = honest_status(pl, st);
    t->status = st;
    t->axis = pl->path.axis;
    t->generations_total = pl->path.generations_total;
    t->planes_cut = pl->path.planes_cut;
    if (st == UWMP_STATUS_OK) {
        if (write_trajectory(pl) && time_trajectory(pl))
            t->message[0] = '\0';
        else
            st = t->status = uwmp_plan_finish(pl, UWMP_STATUS_DEADLINE,
                                              "deadline of %.3f ms reached while the waypoints were "
                                              "written and timed",
                                              (double)pl->request.deadline_us / 1000.0);
    }
    t->plan_us = (uwmp_clock_now(clock) - t0) / 1000;
    return st;
}
