/* The paper's posture choice, point by point (Fig. 10): at each point the
 * posture of least E given the previous one; when none fits, the plane's
 * next-best cube and the path re-joined (at most max_fallbacks per start
 * posture); then the next start posture. posture_search greedy. */
#include <math.h>
#include <string.h>

#include "plan_internal.h"
#include "uwmp/drag.h"

/* ---- strategies: how the postures of points [from, to] are found ---- */

typedef enum { EXTEND_OK, EXTEND_FAILED, EXTEND_LATE, EXTEND_FULL } extend_t;

/* The greedy strategy's steps (the chain search has its own loop). */
typedef struct {
    int32_t (*attempts)(uwmp_planner_t *pl); /* start alternatives to try in turn */
    bool (*begin)(uwmp_planner_t *pl, int32_t attempt);
    extend_t (*extend)(uwmp_planner_t *pl, int32_t from, int32_t to, int32_t *failed);
    void (*take)(uwmp_planner_t *pl); /* the chain into pl->postures */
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
    double v[3], dt_s; /* the drag of the motion toward the goal, as the paper's g3 assumes */
    uwmp_drag_tip_motion(pl->request.start_mm, pl->request.goal_mm, pl->request.settings.tip_speed_mps,
                         v, &dt_s);
    uwmp_plan_point_pose(pl, 0, &pose);
    const int32_t pool = uwmp_posture_rank(&pl->posture, &pose, NULL, v, 1.0, pl->start_pool,
                                           UWMP_START_POOL, &stats);
    uwmp_plan_count(&pl->traj, &stats);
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
        uwmp_plan_point_pose(pl, i, &pose);
        const double dt = uwmp_plan_tip_motion(pl, i, v);
        const bool ok = uwmp_posture_select(&pl->posture, &pose, &pl->postures[i - 1], v, dt,
                                            &pl->postures[i], &stats);
        uwmp_plan_count(&pl->traj, &stats);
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
    return uwmp_plan_finish(pl, UWMP_STATUS_NO_POSTURE,
                            "no posture at plane %d (%c) after %d fallbacks (greedy search: other "
                            "posture chains "
                            "were not tried; posture_search chain tries them)",
                            plane, "xyz"[pl->path.axis], pl -> path.fallbacks);
}

/* A failed point: the start itself, or a goal no posture of which keeps the
 * margin, say so; otherwise its plane's next-best cube (a fallback). */
static uwmp_status_t after_failure(uwmp_planner_t *pl, int32_t failed, bool *retry)
{
    uwmp_path_t *p = &pl->path;
    *retry = false;
    if (failed <= 0)
        return uwmp_plan_finish(pl, UWMP_STATUS_START_BLOCKED,
                                "no posture at the start keeps link_clearance_min_mm (%.1f mm) from "
                                "every obstacle",
                                pl->request.settings.link_clearance_min_mm);
    if (p->fallbacks >= pl->request.settings.max_fallbacks)
        return no_posture(pl, failed);
    uwmp_path_truncate(p, failed + 1);                 /* drop the points from the failed one on ... */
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
            return uwmp_plan_finish(pl, st, "%s", p->message);
        }
        int32_t failed = -1;
        const extend_t e = sg->extend(pl, p->lowest_changed, p->depth - 1, &failed);
        pl->traj.posture_us += (uwmp_clock_now(clock) - t_posture) / 1000;
        if (e == EXTEND_OK)
            continue;
        if (e == EXTEND_LATE)
            return uwmp_plan_finish(pl, UWMP_STATUS_DEADLINE,
                                    "deadline reached with postures for %d of %d points", p->depth - 1,
                                    p->num_points);
        bool retry;
        last_failed = failed;
        const uwmp_status_t fst = after_failure(pl, failed, &retry);
        if (!retry)
            return fst;
    }
    if (p->depth < p->num_points)
        return uwmp_plan_finish(pl, UWMP_STATUS_NO_POSTURE, "no posture within the fallback budget");
    return UWMP_STATUS_OK;
}

/* Fig. 10 for each start alternative of the strategy in turn, until one
 * leads through; a straight-line f1 that walks into a dead end is retried
 * once with the obstacle-aware one (guide auto). */
static uwmp_status_t run_steps(uwmp_planner_t *pl, const steps_t *sg, const uwmp_clock_t *clock)
{
    uwmp_trajectory_t *t = &pl->traj;
    const int32_t attempts = sg->attempts(pl);
    uwmp_status_t st = attempts > 0 ? UWMP_STATUS_OK
                                    : uwmp_plan_finish(pl, UWMP_STATUS_START_BLOCKED,
                                                       "no posture at the start keeps "
                                                       "link_clearance_min_mm (%.1f mm)",
                                                       pl->request.settings.link_clearance_min_mm);
    for (int32_t a = 0; st == UWMP_STATUS_OK && a < attempts; a++) {
        if (uwmp_budget_spent(&pl->budget))
            return uwmp_plan_finish(pl, UWMP_STATUS_DEADLINE, "deadline reached after %d start postures",
                                    a);
        if (a > 0) {
            t->start_retries++;
            uwmp_path_restart(&pl->path);
        }
        sg->begin(pl, a);
        st = fig10(pl, sg, clock);
        t->fallbacks += pl->path.fallbacks;
        t->backtracks += pl->path.backtracks;
        if (st == UWMP_STATUS_NO_PATH && !pl->path.use_guide &&
            pl->request.settings.guide == UWMP_GUIDE_AUTO) {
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

uwmp_status_t uwmp_plan_greedy(uwmp_planner_t *pl, const uwmp_clock_t *clock)
{
    static const steps_t greedy = {greedy_attempts, greedy_begin, greedy_extend, greedy_take};
    return run_steps(pl, &greedy, clock);
}
