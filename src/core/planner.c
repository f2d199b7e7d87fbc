/* The whole plan: path and postures interleaved, Fig. 10 (planner.h). */
#include <math.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <string.h>

#include "uwmp/drag.h"
#include "uwmp/planner.h"
#include "uwmp/tool_pose.h"

uwmp_err_t uwmp_planner_init(uwmp_planner_t *pl, const uwmp_arm_t *arm, uwmp_fault_t *fault)
{
    if (arm)
        pl->arm = *arm;
    else
        uwmp_arm_default_pa10(&pl->arm);
    pl->have_scene = false;
    pl->traj.status = UWMP_STATUS_STALE_SCENE;
    pl->traj.num_waypoints = 0;
    return uwmp_arm_validate(&pl->arm, fault);
}

uwmp_err_t uwmp_planner_set_scene(uwmp_planner_t *pl, const uwmp_scene_t *scene, uwmp_fault_t *fault)
{
    pl->have_scene = false;
    const uwmp_err_t e = uwmp_ws_build(&pl->ws, scene, NULL, fault);
    if (e != UWMP_OK)
        return e;
    pl->scene.cube_mm = scene->cube_mm; /* the non-array part is what the planner reads */
    memcpy(pl->scene.bounds_min_mm, scene->bounds_min_mm, sizeof scene->bounds_min_mm);
    memcpy(pl->scene.bounds_max_mm, scene->bounds_max_mm, sizeof scene->bounds_max_mm);
    memcpy(pl->scene.base_pose, scene->base_pose, sizeof scene->base_pose);
    memcpy(pl->scene.current_mps, scene->current_mps, sizeof scene->current_mps);
    pl->scene.fluid_density = scene->fluid_density;
    pl->scene.num_boxes = pl->scene.num_cubes = 0;
    pl->have_scene = true;
    return UWMP_OK;
}

/* ---- small pieces ---- */

#if defined(__GNUC__)
__attribute__((format(printf, 3, 4)))
#endif
static uwmp_status_t finish(uwmp_planner_t *pl, uwmp_status_t st, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(pl->traj.message, sizeof pl->traj.message, fmt, ap);
    va_end(ap);
    return pl->traj.status = st;
}

/* The tip of point i: the exact start and goal at the ends, cube centres
 * between (the paper's path). */
static void point_tip(const uwmp_planner_t *pl, int32_t i, double tip[3])
{
    const uwmp_path_t *p = &pl->path;
    if (i == 0)
        memcpy(tip, pl->request.start_mm, 3 * sizeof tip[0]);
    else if (i == p->num_points - 1)
        memcpy(tip, pl->request.goal_mm, 3 * sizeof tip[0]);
    else
        uwmp_ws_cube_centre_mm(&pl->ws, p->cube[i], tip);
}

static double path_fraction(const uwmp_planner_t *pl, int32_t i)
{
    const int32_t n = pl->path.num_points;
    return n > 1 ? (double)i / (n - 1) : 0.0;
}

static void point_pose(const uwmp_planner_t *pl, int32_t i, uwmp_pose_t *tool_in_w)
{
    uwmp_tool_rotation(pl->request.start_rpy, pl->request.goal_rpy, path_fraction(pl, i), tool_in_w->r);
    point_tip(pl, i, tool_in_w->t_mm);
}

/* The tip's velocity arriving at point i (constant speed along the
 * path), m/s; returns the time of that segment, s. Zero at the start. */
static double tip_motion(const uwmp_planner_t *pl, int32_t i, double v_mps[3])
{
    if (i == 0) {
        v_mps[0] = v_mps[1] = v_mps[2] = 0.0;
        return 1.0;
    }
    double a[3], b[3], dt_s;
    point_tip(pl, i - 1, a);
    point_tip(pl, i, b);
    uwmp_drag_tip_motion(a, b, pl->request.settings.tip_speed_mps, v_mps, &dt_s);
    return dt_s > 0.0 ? dt_s : 1e-3; /* a repeated point: no motion, any positive time */
}

static void accumulate(uwmp_trajectory_t *t, const uwmp_posture_stats_t *s)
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
            return finish(pl, UWMP_STATUS_BAD_REQUEST, "start_joints: joint %d is outside its limits", bad + 1);
        uwmp_fk_t fk;
        uwmp_arm_fk(&pl->arm, r->start_joints, &pl->posture.base_in_w, &fk);
        double d2 = 0.0;
        for (int k = 0; k < 3; k++)
            d2 += (fk.point_mm[UWMP_ARM_POINTS - 1][k] - r->start_mm[k]) *
                  (fk.point_mm[UWMP_ARM_POINTS - 1][k] - r->start_mm[k]);
        if (sqrt(d2) > UWMP_START_TOLERANCE_MM)
            return finish(pl, UWMP_STATUS_BAD_REQUEST,
                          "start_joints put the tip %.1f mm from start; expected within %.1f mm",
                          sqrt(d2), UWMP_START_TOLERANCE_MM);
        if (!uwmp_posture_evaluate(&pl->posture, r->start_joints, &pl->starts[0], &stats))
            st = finish(pl, UWMP_STATUS_START_BLOCKED,
                        "the arm at start_joints comes within link_clearance_min_mm (%.1f mm) of an obstacle",
                        r->settings.link_clearance_min_mm);
    } else {
        point_pose(pl, 0, &pose);
        if (!uwmp_posture_reachable(&pl->posture, &pose, &stats))
            st = finish(pl, UWMP_STATUS_UNREACHABLE, "the start pose is outside the arm's reach or joint limits");
    }
    if (st == UWMP_STATUS_OK) {
        point_pose(pl, pl->path.num_points - 1, &pose);
        if (!uwmp_posture_reachable(&pl->posture, &pose, &stats))
            st = finish(pl, UWMP_STATUS_UNREACHABLE, "the goal pose is outside the arm's reach or joint limits");
    }
    accumulate(&pl->traj, &stats);
    return st;
}

/* ---- strategies: how the postures of points [from, to] are found ---- */

typedef enum { EXTEND_OK, EXTEND_FAILED, EXTEND_LATE, EXTEND_FULL } extend_t;

/* The greedy strategy's steps (the chain search has its own loop). */
typedef struct {
    int32_t (*attempts)(uwmp_planner_t *pl);                 /* start alternatives to try in turn */
    bool (*begin)(uwmp_planner_t *pl, int32_t attempt);
    extend_t (*extend)(uwmp_planner_t *pl, int32_t from, int32_t to, int32_t *failed);
    void (*take)(uwmp_planner_t *pl);                        /* the chain into pl->postures */
} steps_t;

/* greedy: the paper's choice, point by point. */

/* The alternatives, in order of E, at most UWMP_START_PER_THETA3 for any
 * theta3 value (the IK branches of one theta3 give one arm shape). */
static int32_t greedy_attempts(uwmp_planner_t *pl)
{
    if (pl->request.has_start_joints)
        return pl->num_starts = 1; /* starts[0] was filled by check_ends */
    uwmp_posture_stats_t stats = {0};
    uwmp_pose_t pose;
    static const double still[3] = {0, 0, 0};
    point_pose(pl, 0, &pose);
    const int32_t pool = uwmp_posture_rank(&pl->posture, &pose, NULL, still, 1.0, pl->start_pool,
                                           UWMP_START_POOL, &stats);
    accumulate(&pl->traj, &stats);
    const int r = pl->arm.redundant_joint;
    pl->num_starts = 0;
    for (int32_t i = 0; i < pool && pl->num_starts < UWMP_START_ALTERNATIVES; i++) {
        int32_t same = 0;
        for (int32_t k = 0; k < pl->num_starts; k++)
            same += fabs(pl->starts[k].joints_rad[r] - pl->start_pool[i].joints_rad[r]) < 1e-9;
        if (same < UWMP_START_PER_THETA3)
            pl->starts[pl->num_starts++] = pl->start_pool[i];
    }
    return pl->num_starts;
}

static bool greedy_begin(uwmp_planner_t *pl, int32_t attempt)
{
    pl->postures[0] = pl->starts[attempt];
    return true;
}

static extend_t greedy_extend(uwmp_planner_t *pl, int32_t from, int32_t to, int32_t *failed)
{
    for (int32_t i = from < 1 ? 1 : from; i <= to; i++) {
        uwmp_posture_stats_t stats = {0};
        uwmp_pose_t pose;
        double v[3];
        point_pose(pl, i, &pose);
        const double dt = tip_motion(pl, i, v);
        const bool ok = uwmp_posture_select(&pl->posture, &pose, &pl->postures[i - 1], v, dt,
                                            &pl->postures[i], &stats);
        accumulate(&pl->traj, &stats);
        if (pl->posture.late)
            return EXTEND_LATE;
        if (!ok) {
            *failed = i;
            return EXTEND_FAILED;
        }
    }
    return EXTEND_OK;
}

static void greedy_take(uwmp_planner_t *pl)
{
    (void)pl; /* postures[] is the chain already */
}

/* ---- Fig. 10 ---- */

static uwmp_status_t no_posture(uwmp_planner_t *pl, int32_t i)
{
    const int32_t plane = pl->path.first_plane + i * pl->path.step;
    return finish(pl, UWMP_STATUS_NO_POSTURE,
                  "no posture at plane %d (%c) after %d fallbacks (greedy search: other posture chains "
                  "were not tried; posture_search chain tries them)", plane, "xyz"[pl->path.axis],
                  pl->path.fallbacks);
}

/* A failed point: the start itself, or a goal no posture of which keeps the
 * margin, say so; otherwise its plane's next-best cube (a fallback). */
static uwmp_status_t after_failure(uwmp_planner_t *pl, int32_t failed, bool *retry)
{
    uwmp_path_t *p = &pl->path;
    *retry = false;
    if (failed <= 0)
        return finish(pl, UWMP_STATUS_START_BLOCKED,
                      "no posture at the start keeps link_clearance_min_mm (%.1f mm) from every obstacle",
                      pl->request.settings.link_clearance_min_mm);
    if (p->fallbacks >= pl->request.settings.max_fallbacks)
        return no_posture(pl, failed);
    uwmp_path_truncate(p, failed + 1); /* drop the points from the failed one on ... */
    const uwmp_status_t st = uwmp_path_reject_last(p); /* ... its plane's next-best follows */
    if (st != UWMP_STATUS_OK)
        return no_posture(pl, failed);
    *retry = true;
    return UWMP_STATUS_OK;
}

static uwmp_status_t fig10(uwmp_planner_t *pl, const steps_t *sg, const uwmp_clock_t *clock)
{
    uwmp_path_t *p = &pl->path;
    const uwmp_settings_t *s = &pl->request.settings;
    int32_t last_failed = -1;
    /* Each pass adds a point, or rejects one (fallbacks are capped), or
     * the path fails: bounded. */
    const int64_t passes = 2 * ((int64_t)p->num_points + s->max_backtracks + s->max_fallbacks) + 2;
    for (int64_t pass = 0; pass < passes && p->depth < p->num_points; pass++) {
        p->lowest_changed = p->depth;
        const int64_t t_path = uwmp_clock_now(clock);
        const uwmp_status_t st = uwmp_path_advance(p);
        const int64_t t_posture = uwmp_clock_now(clock);
        pl->traj.path_us += (t_posture - t_path) / 1000;
        if (st != UWMP_STATUS_OK) {
            if (st == UWMP_STATUS_NO_PATH && last_failed >= 0)
                return no_posture(pl, last_failed);
            return finish(pl, st, "%s", p->message);
        }
        int32_t failed = -1;
        const extend_t e = sg->extend(pl, p->lowest_changed, p->depth - 1, &failed);
        pl->traj.posture_us += (uwmp_clock_now(clock) - t_posture) / 1000;
        if (e == EXTEND_OK)
            continue;
        if (e == EXTEND_LATE)
            return finish(pl, UWMP_STATUS_DEADLINE, "deadline reached with postures for %d of %d points",
                          p->depth - 1, p->num_points);
        bool retry;
        last_failed = failed;
        const uwmp_status_t fst = after_failure(pl, failed, &retry);
        if (!retry)
            return fst;
    }
    if (p->depth < p->num_points)
        return finish(pl, UWMP_STATUS_NO_POSTURE, "no posture within the fallback budget");
    return UWMP_STATUS_OK;
}

/* A plan that time cut short answers DEADLINE, whatever stage was
 * running: a search stopped by the budget has not shown that no posture,
 * path or start exists. */
static uwmp_status_t honest_status(uwmp_planner_t *pl, uwmp_status_t st)
{
    const bool time_ran_out = pl->budget.spent || pl->posture.late || pl->path.status == UWMP_STATUS_DEADLINE;
    if (st == UWMP_STATUS_OK || st == UWMP_STATUS_DEADLINE || st == UWMP_STATUS_BAD_REQUEST ||
        st == UWMP_STATUS_STALE_SCENE || !time_ran_out)
        return st;
    char why[sizeof pl->traj.message];
    memcpy(why, pl->traj.message, sizeof why);
    return finish(pl, UWMP_STATUS_DEADLINE, "deadline of %.3f ms reached before the search ended (%.120s)",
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
        point_pose(pl, i, &pose);
        memcpy(w->cube, pl->path.cube[i], sizeof w->cube);
        memcpy(w->tip_mm, pose.t_mm, sizeof w->tip_mm);
        uwmp_tool_rpy_near(&pose, pl->request.start_rpy, pl->request.goal_rpy, path_fraction(pl, i), w->rpy);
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

static void reset_trajectory(uwmp_trajectory_t *t)
{
    memset(t, 0, offsetof(uwmp_trajectory_t, waypoint));
    t->num_waypoints = 0;
    t->ik_calls = t->collision_checks = 0;
    t->fallbacks = t->backtracks = t->planes_cut = t->start_retries = 0;
    t->generations_total = 0;
    t->plan_us = t->path_us = t->posture_us = 0;
    t->nodes_entered = t->nodes_scored = t->motions_blocked = 0;
}

/* Fig. 10 for each start alternative of the strategy in turn, until one
 * leads through; a straight-line f1 that walks into a dead end is retried
 * once with the obstacle-aware one (guide auto). */
static uwmp_status_t run_steps(uwmp_planner_t *pl, const steps_t *sg, const uwmp_clock_t *clock)
{
    uwmp_trajectory_t *t = &pl->traj;
    const int32_t attempts = sg->attempts(pl);
    uwmp_status_t st = attempts > 0 ? UWMP_STATUS_OK
                                    : finish(pl, UWMP_STATUS_START_BLOCKED,
                                             "no posture at the start keeps link_clearance_min_mm (%.1f mm)",
                                             pl->request.settings.link_clearance_min_mm);
    for (int32_t a = 0; st == UWMP_STATUS_OK && a < attempts; a++) {
        if (uwmp_budget_spent(&pl->budget))
            return finish(pl, UWMP_STATUS_DEADLINE, "deadline reached after %d start postures", a);
        if (a > 0) {
            t->start_retries++;
            uwmp_path_restart(&pl->path);
        }
        sg->begin(pl, a);
        st = fig10(pl, sg, clock);
        t->fallbacks += pl->path.fallbacks;
        t->backtracks += pl->path.backtracks;
        if (st == UWMP_STATUS_NO_PATH && !pl->path.use_guide && pl->request.settings.guide == UWMP_GUIDE_AUTO) {
            st = uwmp_path_use_guide(&pl->path);
            if (st == UWMP_STATUS_OK) {
                sg->begin(pl, a);
                st = fig10(pl, sg, clock);
            }
            t->fallbacks += pl->path.fallbacks;
            t->backtracks += pl->path.backtracks;
        }
        if (st != UWMP_STATUS_NO_POSTURE || a + 1 == attempts)
            break;
        st = UWMP_STATUS_OK;
    }
    if (st == UWMP_STATUS_OK)
        sg->take(pl);
    return st;
}

static uwmp_status_t plan_greedy(uwmp_planner_t *pl, const uwmp_clock_t *clock)
{
    static const steps_t greedy = {greedy_attempts, greedy_begin, greedy_extend, greedy_take};
    return run_steps(pl, &greedy, clock);
}

/* The chain search's chain into postures[] and the path's cubes, with
 * every figure as the greedy choice reports it. */
static void take_chain(uwmp_planner_t *pl)
{
    int32_t nodes[UWMP_MAX_PLANES];
    const int32_t n = uwmp_chain_best(&pl->chain, nodes);
    for (int32_t i = 0; i < n; i++)
        memcpy(pl->path.cube[i], pl->chain.site[pl->chain.node[nodes[i]].site].cube, sizeof pl->path.cube[i]);
    pl->path.depth = n;
    for (int32_t i = 0; i < n; i++) {
        uwmp_posture_stats_t stats = {0};
        double v[3];
        (void)uwmp_budget_spent(&pl->budget); /* read the clock as the work goes (write_trajectory stops) */
        const double dt = tip_motion(pl, i, v);
        const uwmp_chain_node_t *d = &pl->chain.node[nodes[i]];
        uwmp_posture_describe(&pl->posture, d->joints_rad, i > 0 ? &pl->postures[i - 1] : NULL, v, dt,
                              &pl->postures[i], &stats);
        pl->postures[i].branch = d->branch;
    }
}

static void count_chain(uwmp_planner_t *pl)
{
    const uwmp_chain_stats_t *c = &pl->chain.stats;
    uwmp_trajectory_t *t = &pl->traj;
    t->nodes_entered += c->entered;
    t->nodes_scored += c->scored;
    t->motions_blocked += c->motion_blocked;
    t->ik_calls += c->ik_calls;
    t->collision_checks += c->collision_checks;
    t->fallbacks += (int32_t)c->fallbacks;
    t->backtracks += (int32_t)c->dead_ends;
}

/* The complete search (chain.h), with the straight-line f1 first and, when
 * the guide is auto and that search is exhausted, once more with the
 * obstacle-aware one. */
static uwmp_status_t plan_chain(uwmp_planner_t *pl, const uwmp_clock_t *clock)
{
    const uwmp_settings_t *s = &pl->request.settings;
    for (int pass = 0; pass < 2; pass++) {
        uwmp_chain_begin(&pl->chain, &pl->posture, &pl->path, &pl->request);
        const int64_t t0 = uwmp_clock_now(clock), ranked0 = pl->path.rank_ns;
        const uwmp_chain_result_t r = uwmp_chain_search(&pl->chain);
        const int64_t ranked_ns = pl->path.rank_ns - ranked0;
        pl->traj.path_us += ranked_ns / 1000;
        pl->traj.posture_us += (uwmp_clock_now(clock) - t0 - ranked_ns) / 1000;
        count_chain(pl);
        const uwmp_chain_stats_t *c = &pl->chain.stats;
        if (r == UWMP_CHAIN_REACHED) {
            take_chain(pl);
            return UWMP_STATUS_OK;
        }
        if (r == UWMP_CHAIN_LATE)
            return finish(pl, UWMP_STATUS_DEADLINE, "deadline reached after %lld postures of the search",
                          (long long)c->entered);
        if (r == UWMP_CHAIN_FULL)
            return finish(pl, UWMP_STATUS_NO_POSTURE,
                          "the search ran out of room (UWMP_CHAIN_MAX_NODES %ld, UWMP_CHAIN_MAX_SITES %d, "
                          "UWMP_CHAIN_MAX_SAMPLE_REFS %ld) after %lld postures: not proven; fewer "
                          "theta3_samples need less", (long)UWMP_CHAIN_MAX_NODES, UWMP_CHAIN_MAX_SITES,
                          (long)UWMP_CHAIN_MAX_SAMPLE_REFS, (long long)c->entered);
        if (c->entered == 0)
            return finish(pl, UWMP_STATUS_START_BLOCKED,
                          "no posture at the start keeps link_clearance_min_mm (%.1f mm) from every obstacle",
                          s->link_clearance_min_mm);
        if (pl->chain.goal_known && pl->chain.num_goal == 0)
            return finish(pl, UWMP_STATUS_GOAL_BLOCKED,
                          "no posture at the goal keeps link_clearance_min_mm (%.1f mm) from every obstacle",
                          s->link_clearance_min_mm);
        if (pass == 0 && !pl->path.use_guide && s->guide == UWMP_GUIDE_AUTO &&
            uwmp_path_use_guide(&pl->path) == UWMP_STATUS_OK)
            continue;
        break;
    }
    const uwmp_chain_stats_t *c = &pl->chain.stats;
    return finish(pl, UWMP_STATUS_NO_POSTURE,
                  "no chain of postures reaches the goal: searched to the end (%lld postures entered, %lld "
                  "scored, %lld within link_clearance_min_mm, %lld motions blocked, %lld out of the goal's "
                  "reach, %lld cubes without a next cube)%s",
                  (long long)c->entered, (long long)c->scored, (long long)c->invalid,
                  (long long)c->motion_blocked, (long long)c->pruned, (long long)c->dead_ends,
                  c->capped ? "; next-best cubes were left untried: max_fallbacks reached" : "");
}

typedef struct {
    const char *name;
    uwmp_status_t (*plan)(uwmp_planner_t *pl, const uwmp_clock_t *clock);
} strategy_t;

/* posture_search -> strategy (planner.h). */
static const strategy_t strategies[] = {
    [UWMP_SEARCH_GREEDY] = {"greedy", plan_greedy},
    [UWMP_SEARCH_CHAIN] = {"chain", plan_chain},
    [UWMP_SEARCH_AUTO] = {"chain", plan_chain},
};

uwmp_status_t uwmp_planner_plan(uwmp_planner_t *pl, const uwmp_request_t *request,
                                const uwmp_clock_t *clock)
{
    uwmp_trajectory_t *t = &pl->traj;
    const int64_t t0 = uwmp_clock_now(clock);
    reset_trajectory(t);
    if (!pl->have_scene)
        return finish(pl, UWMP_STATUS_STALE_SCENE, "no scene yet");
    uwmp_fault_t fault;
    if (uwmp_request_validate(request, &pl->scene, &fault) != UWMP_OK)
        return finish(pl, UWMP_STATUS_BAD_REQUEST, "%s: %s", fault.field, fault.message);
    pl->request = *request;
    uwmp_budget_begin(&pl->budget, clock, request->deadline_us);
    uwmp_posture_init(&pl->posture, &pl->arm, &pl->ws, &pl->scene, &pl->request.settings);
    pl->posture.budget = &pl->budget;
    uwmp_status_t st = uwmp_path_begin(&pl->path, &pl->ws, &pl->request, clock);
    pl->path.deadline_ns = pl->budget.deadline_ns; /* one deadline for every stage */
    if (st != UWMP_STATUS_OK)
        finish(pl, st, "%s", pl->path.message);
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
        if (write_trajectory(pl))
            t->message[0] = '\0';
        else
            st = t->status = finish(pl, UWMP_STATUS_DEADLINE,
                                    "deadline of %.3f ms reached while the waypoints were written",
                                    (double)pl->request.deadline_us / 1000.0);
    }
    t->plan_us = (uwmp_clock_now(clock) - t0) / 1000;
    return st;
}
