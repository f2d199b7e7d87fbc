/* The whole plan: path and postures interleaved, Fig. 10 (planner.h). */
#include <math.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <string.h>

#include "uwmp/drag.h"
#include "uwmp/planner.h"

#define PI 3.14159265358979323846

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

/* Rotation matrix (row-major) to a unit quaternion (w, x, y, z). */
static void quat_of(const double r[9], double q[4])
{
    const double tr = r[0] + r[4] + r[8];
    if (tr > 0.0) {
        const double s = 2.0 * sqrt(tr + 1.0);
        q[0] = 0.25 * s;
        q[1] = (r[7] - r[5]) / s;
        q[2] = (r[2] - r[6]) / s;
        q[3] = (r[3] - r[1]) / s;
    } else if (r[0] > r[4] && r[0] > r[8]) {
        const double s = 2.0 * sqrt(1.0 + r[0] - r[4] - r[8]);
        q[0] = (r[7] - r[5]) / s;
        q[1] = 0.25 * s;
        q[2] = (r[1] + r[3]) / s;
        q[3] = (r[2] + r[6]) / s;
    } else if (r[4] > r[8]) {
        const double s = 2.0 * sqrt(1.0 + r[4] - r[0] - r[8]);
        q[0] = (r[2] - r[6]) / s;
        q[1] = (r[1] + r[3]) / s;
        q[2] = 0.25 * s;
        q[3] = (r[5] + r[7]) / s;
    } else {
        const double s = 2.0 * sqrt(1.0 + r[8] - r[0] - r[4]);
        q[0] = (r[3] - r[1]) / s;
        q[1] = (r[2] + r[6]) / s;
        q[2] = (r[5] + r[7]) / s;
        q[3] = 0.25 * s;
    }
}

static void rot_of(const double q[4], double r[9])
{
    const double w = q[0], x = q[1], y = q[2], z = q[3];
    r[0] = 1 - 2 * (y * y + z * z); r[1] = 2 * (x * y - w * z);     r[2] = 2 * (x * z + w * y);
    r[3] = 2 * (x * y + w * z);     r[4] = 1 - 2 * (x * x + z * z); r[5] = 2 * (y * z - w * x);
    r[6] = 2 * (x * z - w * y);     r[7] = 2 * (y * z + w * x);     r[8] = 1 - 2 * (x * x + y * y);
}

/* The tool posture at fraction s of the path: spherical linear
 * interpolation from the start rotation to the goal rotation (the
 * shortest way), so the tool turns at a constant rate per waypoint. */
static void tool_rotation(const uwmp_request_t *r, double s, double rot[9])
{
    uwmp_pose_t a, b;
    static const double origin[3] = {0, 0, 0};
    uwmp_pose_from_xyz_rpy(&a, origin, r->start_rpy);
    uwmp_pose_from_xyz_rpy(&b, origin, r->goal_rpy);
    double qa[4], qb[4], q[4];
    quat_of(a.r, qa);
    quat_of(b.r, qb);
    double dot = qa[0] * qb[0] + qa[1] * qb[1] + qa[2] * qb[2] + qa[3] * qb[3];
    if (dot < 0.0) {
        dot = -dot;
        for (int k = 0; k < 4; k++)
            qb[k] = -qb[k];
    }
    double wa = 1.0 - s, wb = s;
    if (dot < 0.9995) {
        const double th = acos(dot);
        wa = sin((1.0 - s) * th) / sin(th);
        wb = sin(s * th) / sin(th);
    }
    double n = 0.0;
    for (int k = 0; k < 4; k++) {
        q[k] = wa * qa[k] + wb * qb[k];
        n += q[k] * q[k];
    }
    for (int k = 0; k < 4; k++)
        q[k] /= sqrt(n);
    rot_of(q, rot);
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

static void point_pose(const uwmp_planner_t *pl, int32_t i, uwmp_pose_t *tool_in_w)
{
    const int32_t n = pl->path.num_points;
    tool_rotation(&pl->request, n > 1 ? (double)i / (n - 1) : 0.0, tool_in_w->r);
    point_tip(pl, i, tool_in_w->t_mm);
}

/* The tip's velocity arriving at point i (constant speed along the
 * path), m/s; returns the time of that segment, s. */
static double tip_motion(const uwmp_planner_t *pl, int32_t i, double v_mps[3])
{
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

/* ---- the start posture ---- */

/* A look ahead the paper does not make: the start posture fixes the IK
 * branch and roughly theta3 for the whole path, and on some branches the
 * path runs into a joint limit half way (the arm would have to swing
 * round, a step far beyond max_joint_step_rad). So each start alternative
 * is followed along the straight start-goal line in UWMP_START_PROBES
 * steps, each taking the IK solution nearest the last (theta3 samples
 * pruned as in the posture search); the alternatives that get furthest
 * before a step exceeds the allowance (max_joint_step_rad times the path
 * points per probe step) are tried first, ties in order of E. Obstacles
 * are ignored here: this only orders the attempts. */
static int32_t probe_reach(uwmp_planner_t *pl, const uwmp_posture_t *start, uwmp_posture_stats_t *stats)
{
    const uwmp_settings_t *s = &pl->request.settings;
    const uwmp_arm_t *arm = &pl->arm;
    const int r = arm->redundant_joint;
    const int32_t n = pl->path.num_points > 1 ? pl->path.num_points - 1 : 1;
    const double allowance = s->max_joint_step_rad * n / UWMP_START_PROBES;
    const double reach = pl->posture.weight[r] > 0.0 ? allowance / sqrt(pl->posture.weight[r]) : INFINITY;
    double q[UWMP_MAX_JOINTS];
    memcpy(q, start->joints_rad, sizeof q);
    for (int32_t step = 1; step <= UWMP_START_PROBES; step++) {
        if (uwmp_budget_spent(&pl->budget))
            return step - 1; /* the plan reports DEADLINE */
        const double f = (double)step / UWMP_START_PROBES;
        uwmp_pose_t w, b;
        tool_rotation(&pl->request, f, w.r);
        for (int k = 0; k < 3; k++)
            w.t_mm[k] = pl->request.start_mm[k] + f * (pl->request.goal_mm[k] - pl->request.start_mm[k]);
        uwmp_pose_mul(&pl->posture.w_in_base, &w, &b);
        double best = INFINITY, best_q[UWMP_MAX_JOINTS];
        for (int32_t k = 0; k < s->theta3_samples; k++) {
            const double theta3 = arm->lower_rad[r] + (k + 0.5) * (arm->upper_rad[r] - arm->lower_rad[r]) / s->theta3_samples;
            if (fabs(theta3 - q[r]) > reach)
                continue;
            uwmp_ik_result_t ik;
            stats->ik_calls++;
            if (uwmp_ik_solve(arm, &b, theta3, q, &ik) != UWMP_OK)
                continue;
            for (int i = 0; i < ik.count; i++) {
                const double g1 = uwmp_posture_g1(&pl->posture, ik.solution[i].joints_rad, q);
                if (g1 < best) {
                    best = g1;
                    memcpy(best_q, ik.solution[i].joints_rad, sizeof best_q);
                }
            }
        }
        if (!(best <= allowance))
            return step - 1;
        memcpy(q, best_q, sizeof q);
    }
    return UWMP_START_PROBES;
}

/* The alternatives, in order of E, at most UWMP_START_PER_THETA3 for any
 * theta3 value: the IK branches of one theta3 give the same arm shape
 * (and the same E), and a shape that meets a singularity or a joint limit
 * on the way meets it on every branch. */
static void pick_starts(uwmp_planner_t *pl, int32_t pool)
{
    const int r = pl->arm.redundant_joint;
    pl->num_starts = 0;
    for (int32_t i = 0; i < pool && pl->num_starts < UWMP_START_ALTERNATIVES; i++) {
        int32_t same = 0;
        for (int32_t k = 0; k < pl->num_starts; k++)
            same += fabs(pl->starts[k].joints_rad[r] - pl->start_pool[i].joints_rad[r]) < 1e-9;
        if (same < UWMP_START_PER_THETA3)
            pl->starts[pl->num_starts++] = pl->start_pool[i];
    }
}

static void order_starts(uwmp_planner_t *pl, uwmp_posture_stats_t *stats)
{
    int32_t reach[UWMP_START_ALTERNATIVES];
    for (int32_t a = 0; a < pl->num_starts; a++)
        reach[a] = probe_reach(pl, &pl->starts[a], stats);
    for (int32_t i = 1; i < pl->num_starts; i++) /* insertion sort, stable: E order within a reach */
        for (int32_t j = i; j > 0 && reach[j - 1] < reach[j]; j--) {
            const int32_t rt = reach[j];
            reach[j] = reach[j - 1];
            reach[j - 1] = rt;
            const uwmp_posture_t pt = pl->starts[j];
            pl->starts[j] = pl->starts[j - 1];
            pl->starts[j - 1] = pt;
        }
}

static uwmp_status_t start_postures(uwmp_planner_t *pl)
{
    const uwmp_request_t *r = &pl->request;
    uwmp_posture_stats_t stats = {0};
    uwmp_status_t st = UWMP_STATUS_OK;
    pl->num_starts = 0;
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
        if (uwmp_posture_evaluate(&pl->posture, r->start_joints, &pl->starts[0], &stats))
            pl->num_starts = 1;
        else
            st = finish(pl, UWMP_STATUS_START_BLOCKED, "the arm at start_joints touches an obstacle");
    } else {
        uwmp_pose_t pose;
        double v[3], dt_s;
        uwmp_drag_tip_motion(r->start_mm, r->goal_mm, r->settings.tip_speed_mps, v, &dt_s);
        point_pose(pl, 0, &pose);
        const int32_t pool = uwmp_posture_rank(&pl->posture, &pose, NULL, v, 1.0, pl->start_pool,
                                               UWMP_START_POOL, &stats);
        pick_starts(pl, pool);
        order_starts(pl, &stats);
        if (pl->num_starts == 0)
            st = stats.candidates == 0
                     ? finish(pl, UWMP_STATUS_UNREACHABLE, "the start pose is outside the arm's reach or joint limits")
                     : finish(pl, UWMP_STATUS_START_BLOCKED,
                              "no posture reaches the start without touching an obstacle (%d candidates)",
                              stats.candidates);
    }
    if (st == UWMP_STATUS_OK) {
        /* The goal must be reachable at all (some IK solution within the
         * limits), or the whole path would be planned for nothing. */
        uwmp_pose_t goal;
        static const double still[3] = {0, 0, 0};
        point_pose(pl, pl->path.num_points - 1, &goal);
        if (uwmp_posture_candidates(&pl->posture, &goal, still, &stats) == 0)
            st = finish(pl, UWMP_STATUS_UNREACHABLE, "the goal pose is outside the arm's reach or joint limits");
    }
    accumulate(&pl->traj, &stats);
    return st;
}

/* ---- Fig. 10 ---- */

/* Same theta3 and branch: one arm shape, kept once in the beam. */
static bool same_state(const uwmp_planner_t *pl, const uwmp_posture_t *a, const uwmp_posture_t *b)
{
    const int r = pl->arm.redundant_joint;
    return a->branch == b->branch && fabs(a->joints_rad[r] - b->joints_rad[r]) < 1e-9;
}

/* Offer chain (parent, posture, total) to the beam of point i. */
static void beam_offer(uwmp_planner_t *pl, int32_t i, int32_t width, int32_t parent,
                       const uwmp_posture_t *q, double total)
{
    int32_t *n = &pl->beam_count[i];
    for (int32_t k = 0; k < *n; k++)
        if (same_state(pl, &pl->beam[i][k], q)) {
            if (total < pl->beam_total[i][k]) {
                pl->beam[i][k] = *q;
                pl->beam_total[i][k] = total;
                pl->beam_parent[i][k] = parent;
            }
            return;
        }
    int32_t at = *n;
    if (*n == width) { /* replace the worst, if this is better */
        at = 0;
        for (int32_t k = 1; k < *n; k++)
            if (pl->beam_total[i][k] > pl->beam_total[i][at])
                at = k;
        if (total >= pl->beam_total[i][at])
            return;
    } else {
        (*n)++;
    }
    pl->beam[i][at] = *q;
    pl->beam_total[i][at] = total;
    pl->beam_parent[i][at] = parent;
}

/* The beam of point i from the beam of point i - 1; false when empty. */
static bool beam_step(uwmp_planner_t *pl, int32_t i, uwmp_posture_stats_t *stats)
{
    const int32_t width = pl->request.settings.posture_beam;
    uwmp_pose_t pose;
    double v[3];
    point_pose(pl, i, &pose);
    const double dt = tip_motion(pl, i, v);
    pl->beam_count[i] = 0;
    for (int32_t b = 0; b < pl->beam_count[i - 1]; b++) {
        const int32_t n = uwmp_posture_rank(&pl->posture, &pose, &pl->beam[i - 1][b], v, dt,
                                            pl->ranked, width, stats);
        for (int32_t k = 0; k < n; k++)
            beam_offer(pl, i, width, b, &pl->ranked[k],
                       pl->beam_total[i - 1][b] + pl->ranked[k].evaluation);
    }
    return pl->beam_count[i] > 0;
}

/* The chain of least total E through the beams, into postures[]. */
static void take_best_chain(uwmp_planner_t *pl)
{
    const int32_t last = pl->path.depth - 1;
    int32_t b = 0;
    for (int32_t k = 1; k < pl->beam_count[last]; k++)
        if (pl->beam_total[last][k] < pl->beam_total[last][b])
            b = k;
    for (int32_t i = last; i >= 0; i--) {
        pl->postures[i] = pl->beam[i][b];
        b = i > 0 ? pl->beam_parent[i][b] : 0;
    }
}

/* ---- the dynamic programme ---- */

static void dp_from_starts(uwmp_planner_t *pl)
{
    pl->dp_count[0] = pl->num_starts;
    for (int32_t k = 0; k < pl->num_starts; k++) {
        uwmp_dp_state_t *d = &pl->dp_state[0][k];
        memcpy(d->joints_rad, pl->starts[k].joints_rad, sizeof d->joints_rad);
        d->branch = pl->starts[k].branch;
        d->node = d->value = pl->starts[k].evaluation;
        d->parent = 0;
    }
}

/* The best parent of q at point i - 1 whose motion to q is clear; -1 if none. */
static int32_t dp_parent(uwmp_planner_t *pl, int32_t i, const double q[], double *value,
                         uwmp_posture_stats_t *stats)
{
    const uwmp_settings_t *s = &pl->request.settings;
    bool tried[UWMP_DP_STATES] = {false};
    for (int32_t attempt = 0; attempt < UWMP_DP_PARENT_TRIES; attempt++) {
        int32_t best = -1;
        double best_v = INFINITY;
        for (int32_t a = 0; a < pl->dp_count[i - 1]; a++) {
            if (tried[a])
                continue;
            const uwmp_dp_state_t *p = &pl->dp_state[i - 1][a];
            const double g1 = uwmp_posture_g1(&pl->posture, q, p->joints_rad);
            if (g1 > s->max_joint_step_rad)
                continue;
            const double v = p->value + s->k[0] * g1 / s->max_joint_step_rad;
            if (v < best_v) {
                best_v = v;
                best = a;
            }
        }
        if (best < 0)
            return -1;
        if (uwmp_motion_clear(&pl->posture, pl->dp_state[i - 1][best].joints_rad, q, stats)) {
            *value = best_v;
            return best;
        }
        stats->motion_blocked++;
        tried[best] = true;
    }
    return -1;
}

/* Least value of a chain reaching q from point i - 1 within the step limit
 * (motions not checked); INFINITY when none. */
static double dp_reach(const uwmp_planner_t *pl, int32_t i, const double q[])
{
    const uwmp_settings_t *s = &pl->request.settings;
    double best = INFINITY;
    for (int32_t a = 0; a < pl->dp_count[i - 1]; a++) {
        const uwmp_dp_state_t *p = &pl->dp_state[i - 1][a];
        const double g1 = uwmp_posture_g1(&pl->posture, q, p->joints_rad);
        if (g1 <= s->max_joint_step_rad)
            best = fmin(best, p->value + s->k[0] * g1 / s->max_joint_step_rad);
    }
    return best;
}

/* The states of point i: of every posture within reach of a state of
 * point i - 1 (the step limit, on joints alone), the UWMP_DP_STATES that end
 * the cheapest chains, contact-free and each with a clear motion from its
 * parent. Collision checks are made in order of that cost, only until the
 * states are full. False when none can be reached. */
static bool dp_step(uwmp_planner_t *pl, int32_t i, uwmp_posture_stats_t *stats)
{
    uwmp_pose_t pose;
    double v[3];
    point_pose(pl, i, &pose);
    tip_motion(pl, i, v);
    const int32_t n = uwmp_posture_candidates(&pl->posture, &pose, v, stats);
    const int32_t m = n < UWMP_DP_SCRATCH ? n : UWMP_DP_SCRATCH;
    for (int32_t k = 0; k < m; k++) {
        const uwmp_posture_candidate_t *c = &pl->posture.candidate[k];
        pl->dp_reach[k] = dp_reach(pl, i, c->joints_rad) + c->bound; /* g2' >= 0 not yet added */
        stats->over_step += !(pl->dp_reach[k] < INFINITY);
    }
    pl->dp_count[i] = 0;
    /* Cheapest first; each pass retires one candidate. */
    for (int32_t pass = 0; pass < m && pl->dp_count[i] < UWMP_DP_STATES; pass++) {
        if (pl->posture.late || uwmp_budget_spent(&pl->budget)) {
            pl->posture.late = true;
            break;
        }
        int32_t k = -1;
        for (int32_t j = 0; j < m; j++)
            if (pl->dp_reach[j] < INFINITY && (k < 0 || pl->dp_reach[j] < pl->dp_reach[k]))
                k = j;
        if (k < 0)
            break;
        pl->dp_reach[k] = INFINITY;
        uwmp_posture_t *q = &pl->dp_posture;
        if (!uwmp_posture_score_candidate(&pl->posture, k, q, stats))
            continue;
        double value;
        const int32_t parent = dp_parent(pl, i, q->joints_rad, &value, stats);
        if (parent < 0)
            continue;
        uwmp_dp_state_t *d = &pl->dp_state[i][pl->dp_count[i]++];
        memcpy(d->joints_rad, q->joints_rad, sizeof d->joints_rad);
        d->branch = q->branch;
        d->node = q->evaluation;
        d->value = value + d->node;
        d->parent = parent;
    }
    stats->candidates += m;
    return pl->dp_count[i] > 0;
}

/* The chain of least total E, scored as the greedy choice scores one. */
static void take_dp_chain(uwmp_planner_t *pl)
{
    const int32_t last = pl->path.depth - 1;
    int32_t b = 0;
    for (int32_t k = 1; k < pl->dp_count[last]; k++)
        if (pl->dp_state[last][k].value < pl->dp_state[last][b].value)
            b = k;
    int32_t chain[UWMP_MAX_PLANES];
    for (int32_t i = last; i >= 0; i--) {
        chain[i] = b;
        b = pl->dp_state[i][b].parent;
    }
    const uwmp_settings_t *s = &pl->request.settings;
    for (int32_t i = 0; i <= last; i++) {
        const uwmp_dp_state_t *d = &pl->dp_state[i][chain[i]];
        uwmp_posture_stats_t stats = {0};
        uwmp_posture_t *q = &pl->postures[i];
        uwmp_posture_evaluate(&pl->posture, d->joints_rad, q, &stats);
        q->branch = d->branch;
        if (i > 0) {
            double v[3];
            const double dt = tip_motion(pl, i, v);
            q->g1_rad = uwmp_posture_g1(&pl->posture, d->joints_rad, pl->postures[i - 1].joints_rad);
            q->evaluation = d->node + s->k[0] * q->g1_rad / s->max_joint_step_rad;
            q->drag_n = uwmp_drag_morison_n(&pl->arm, (const double (*)[3])pl->postures[i - 1].link_points_mm,
                                            (const double (*)[3])q->link_points_mm, dt,
                                            pl->posture.current_mps, pl->posture.fluid_density, NULL);
        } else {
            q->evaluation = d->node;
        }
    }
}

/* Postures for points [from, depth): false (with the point) when one has none. */
static bool postures_from(uwmp_planner_t *pl, int32_t from, int32_t *failed, uwmp_posture_stats_t *why,
                          const uwmp_clock_t *clock, bool *late)
{
    for (int32_t i = from < 1 ? 1 : from; i < pl->path.depth; i++) {
        (void)clock;
        if (uwmp_budget_spent(&pl->budget)) {
            *late = true;
            *failed = i;
            return false;
        }
        uwmp_posture_stats_t stats = {0};
        const bool ok = pl->dp ? dp_step(pl, i, &stats) : beam_step(pl, i, &stats);
        accumulate(&pl->traj, &stats);
        if (pl->posture.late) {
            *late = true;
            *failed = i;
            return false;
        }
        if (!ok) {
            *failed = i;
            *why = stats;
            return false;
        }
    }
    return true;
}

static uwmp_status_t no_posture(uwmp_planner_t *pl, int32_t i, const uwmp_posture_stats_t *why)
{
    const int32_t plane = pl->path.first_plane + i * pl->path.step;
    return finish(pl, UWMP_STATUS_NO_POSTURE,
                  "no posture at plane %d (%c), after %d fallbacks: %d candidates, %d over "
                  "max_joint_step_rad, %d in contact, %d with a blocked motion",
                  plane, "xyz"[pl->path.axis], pl->path.fallbacks, why->candidates, why->over_step,
                  why->contact, why->motion_blocked);
}

static uwmp_status_t plan_points(uwmp_planner_t *pl, const uwmp_clock_t *clock)
{
    uwmp_path_t *p = &pl->path;
    const uwmp_settings_t *s = &pl->request.settings;
    uwmp_posture_stats_t why = {0};
    int32_t failed = -1;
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
            if (st == UWMP_STATUS_NO_PATH && failed >= 0)
                return no_posture(pl, failed, &why);
            return finish(pl, st, "%s", p->message);
        }
        bool late = false;
        const bool all_posed = postures_from(pl, p->lowest_changed, &failed, &why, clock, &late);
        pl->traj.posture_us += (uwmp_clock_now(clock) - t_posture) / 1000;
        if (all_posed)
            continue;
        if (late)
            return finish(pl, UWMP_STATUS_DEADLINE, "deadline reached with %d of %d postures",
                          failed, p->num_points);
        /* Every candidate needed a larger joint step than allowed: the arm
         * has run into a joint limit or a singularity on this branch, and a
         * neighbouring cube needs the same jump. Give up on this start
         * posture rather than spend the fallbacks. */
        const bool continuity_lost = why.candidates > 0 && why.over_step == why.candidates;
        if (p->fallbacks >= s->max_fallbacks || continuity_lost)
            return no_posture(pl, failed, &why);
        /* Drop the points from the failed one on; its plane's next-best follows. */
        uwmp_path_truncate(p, failed + 1);
        uwmp_path_reject_last(p);
        if (uwmp_budget_spent(&pl->budget))
            return finish(pl, UWMP_STATUS_DEADLINE, "deadline reached with %d of %d postures",
                          failed, p->num_points);
    }
    if (p->depth < p->num_points)
        return finish(pl, UWMP_STATUS_NO_POSTURE, "no posture within the fallback budget");
    return UWMP_STATUS_OK;
}

static double wrap_near(double a, double ref)
{
    while (a - ref > PI)
        a -= 2.0 * PI;
    while (a - ref < -PI)
        a += 2.0 * PI;
    return a;
}

/* The rpy of a rotation, as the one of its two equivalent triples, each
 * angle wrapped, that lies nearest the straight blend of start_rpy and
 * goal_rpy: a constant posture comes back exactly as it was given. */
static void waypoint_rpy(const uwmp_request_t *r, const uwmp_pose_t *pose, double s, double rpy[3])
{
    double ref[3], a[3], b[3];
    for (int k = 0; k < 3; k++)
        ref[k] = r->start_rpy[k] + s * (r->goal_rpy[k] - r->start_rpy[k]);
    uwmp_pose_rpy(pose, a);
    b[0] = a[0] + PI;
    b[1] = PI - a[1];
    b[2] = a[2] + PI;
    double da = 0.0, db = 0.0;
    for (int k = 0; k < 3; k++) {
        a[k] = wrap_near(a[k], ref[k]);
        b[k] = wrap_near(b[k], ref[k]);
        da += fabs(a[k] - ref[k]);
        db += fabs(b[k] - ref[k]);
    }
    for (int k = 0; k < 3; k++) {
        const double v = da <= db ? a[k] : b[k];
        rpy[k] = fabs(v - ref[k]) < 1e-9 ? ref[k] : v;
    }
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
    return finish(pl, UWMP_STATUS_DEADLINE, "deadline of %.3f ms reached (the search had not ended: %s)",
                  (double)pl->request.deadline_us / 1000.0, pl->traj.message);
}

static void write_trajectory(uwmp_planner_t *pl)
{
    uwmp_trajectory_t *t = &pl->traj;
    t->num_waypoints = pl->path.depth;
    for (int32_t i = 0; i < pl->path.depth; i++) {
        uwmp_waypoint_t *w = &t->waypoint[i];
        const uwmp_posture_t *q = &pl->postures[i];
        uwmp_pose_t pose;
        point_pose(pl, i, &pose);
        memcpy(w->cube, pl->path.cube[i], sizeof w->cube);
        memcpy(w->tip_mm, pose.t_mm, sizeof w->tip_mm);
        const int32_t n = pl->path.depth;
        waypoint_rpy(&pl->request, &pose, n > 1 ? (double)i / (n - 1) : 0.0, w->rpy);
        memcpy(w->joints_rad, q->joints_rad, sizeof w->joints_rad);
        w->branch = q->branch;
        memcpy(w->link_points_mm, q->link_points_mm, sizeof w->link_points_mm);
        w->clearance_mm = uwmp_posture_exact_clearance_mm(&pl->posture, q->joints_rad);
        w->drag_area_m2 = q->drag_area_m2;
        w->drag_n = q->drag_n;
        w->evaluation = q->evaluation;
    }
}

uwmp_status_t uwmp_planner_plan(uwmp_planner_t *pl, const uwmp_request_t *request,
                                const uwmp_clock_t *clock)
{
    uwmp_trajectory_t *t = &pl->traj;
    const int64_t t0 = uwmp_clock_now(clock);
    memset(t, 0, offsetof(uwmp_trajectory_t, waypoint));
    t->num_waypoints = 0;
    t->ik_calls = t->collision_checks = 0;
    t->fallbacks = t->backtracks = t->planes_cut = t->start_retries = 0;
    t->generations_total = 0;
    t->plan_us = t->path_us = t->posture_us = 0;
    if (!pl->have_scene)
        return finish(pl, UWMP_STATUS_STALE_SCENE, "no scene yet");
    uwmp_fault_t fault;
    if (uwmp_request_validate(request, &pl->scene, &fault) != UWMP_OK)
        return finish(pl, UWMP_STATUS_BAD_REQUEST, "%s: %s", fault.field, fault.message);
    pl->request = *request;
    uwmp_budget_begin(&pl->budget, clock, request->deadline_us);
    uwmp_posture_init(&pl->posture, &pl->arm, &pl->ws, &pl->scene, &pl->request.settings);
    uwmp_status_t st = uwmp_path_begin(&pl->path, &pl->ws, &pl->request, clock);
    pl->path.deadline_ns = pl->budget.deadline_ns; /* one deadline for every stage */
    pl->posture.budget = &pl->budget;
    if (st == UWMP_STATUS_OK)
        st = start_postures(pl);
    else
        finish(pl, st, "%s", pl->path.message);
    /* Fig. 10 from each start posture in turn, until one leads through;
     * with a beam, from all of them at once. */
    pl->dp = pl->request.settings.posture_search == UWMP_SEARCH_DP;
    const bool beam = pl->request.settings.posture_beam > 1 || pl->dp;
    for (int32_t a = 0; st == UWMP_STATUS_OK && a < pl->num_starts; a++) {
        if (uwmp_budget_spent(&pl->budget)) {
            st = finish(pl, UWMP_STATUS_DEADLINE, "deadline reached after %d start postures", a);
            break;
        }
        if (a > 0) {
            t->start_retries++;
            uwmp_path_restart(&pl->path);
        }
        if (pl->dp)
            dp_from_starts(pl);
        const int32_t first = beam ? 0 : a, count = beam ? pl->num_starts : 1;
        pl->beam_count[0] = count;
        for (int32_t k = 0; k < count; k++) {
            pl->beam[0][k] = pl->starts[first + k];
            pl->beam_total[0][k] = pl->starts[first + k].evaluation;
            pl->beam_parent[0][k] = 0;
        }
        st = plan_points(pl, clock);
        t->fallbacks += pl->path.fallbacks;
        t->backtracks += pl->path.backtracks;
        if (st == UWMP_STATUS_NO_PATH && !pl->path.use_guide &&
            pl->request.settings.guide == UWMP_GUIDE_AUTO) {
            /* The straight-line f1 walked into a dead end: once more with
             * the obstacle-aware one, from the same start posture. */
            st = uwmp_path_use_guide(&pl->path);
            if (st == UWMP_STATUS_OK)
                st = plan_points(pl, clock);
            t->fallbacks += pl->path.fallbacks;
            t->backtracks += pl->path.backtracks;
        }
        if (st == UWMP_STATUS_NO_POSTURE && !pl->dp &&
            pl->request.settings.posture_search == UWMP_SEARCH_AUTO) {
            /* The greedy choice found no posture: the programme, from every
             * start posture at once. */
            pl->dp = true;
            t->start_retries++;
            uwmp_path_restart(&pl->path);
            dp_from_starts(pl);
            st = plan_points(pl, clock);
            t->fallbacks += pl->path.fallbacks;
            t->backtracks += pl->path.backtracks;
            break;
        }
        if (st != UWMP_STATUS_NO_POSTURE || a + 1 == pl->num_starts || beam)
            break;
        st = UWMP_STATUS_OK;
    }
    st = honest_status(pl, st);
    t->status = st;
    t->axis = pl->path.axis;
    t->generations_total = pl->path.generations_total;
    t->planes_cut = pl->path.planes_cut;
    if (st == UWMP_STATUS_OK) {
        if (pl->dp)
            take_dp_chain(pl);
        else
            take_best_chain(pl);
        write_trajectory(pl);
        t->message[0] = '\0';
    }
    t->plan_us = (uwmp_clock_now(clock) - t0) / 1000;
    return st;
}
