/* The tip path: planes, segments, dead ends, deadline (see path.h). */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

#include "uwmp/path.h"

/* ---- exact segment clearance ---- */

double uwmp_segment_box_distance2(const double p0[3], const double d[3], const double lo[3],
                                  const double hi[3])
{
    double t[8];
    int n = 0;
    t[n++] = 0.0;
    t[n++] = 1.0;
    for (int a = 0; a < 3; a++)
        if (d[a] != 0.0) {
            const double b[2] = {(lo[a] - p0[a]) / d[a], (hi[a] - p0[a]) / d[a]};
            for (int k = 0; k < 2; k++)
                if (b[k] > 0.0 && b[k] < 1.0)
                    t[n++] = b[k];
        }
    for (int i = 1; i < n; i++) /* insertion sort, n <= 8 */
        for (int j = i; j > 0 && t[j - 1] > t[j]; j--) {
            const double x = t[j];
            t[j] = t[j - 1];
            t[j - 1] = x;
        }
    double best = INFINITY;
    for (int k = 0; k + 1 < n; k++) {
        /* On [t_k, t_k+1] each axis is below, inside or above its slab:
         * the squared distance is one quadratic A t^2 + B t + C. */
        const double mid = 0.5 * (t[k] + t[k + 1]);
        double A = 0.0, B = 0.0, C = 0.0;
        for (int a = 0; a < 3; a++) {
            const double x = p0[a] + d[a] * mid;
            double g0, g1;
            if (x < lo[a]) {
                g0 = lo[a] - p0[a];
                g1 = -d[a];
            } else if (x > hi[a]) {
                g0 = p0[a] - hi[a];
                g1 = d[a];
            } else {
                continue;
            }
            A += g1 * g1;
            B += 2.0 * g0 * g1;
            C += g0 * g0;
        }
        double ts = A > 0.0 ? -B / (2.0 * A) : t[k];
        ts = ts < t[k] ? t[k] : (ts > t[k + 1] ? t[k + 1] : ts);
        const double v = (A * ts + B) * ts + C;
        best = v < best ? v : best;
    }
    return best > 0.0 ? best : 0.0;
}

/* Exact check of the segment against every obstacle cube that could come
 * within clearance of the part of it inside cube q. */
static bool near_cube_clear(const uwmp_workspace_t *ws, const int32_t q[3], const double p0[3],
                            const double d[3], double clearance_mm)
{
    const double c = ws->cube_mm;
    const int32_t r = (int32_t)ceil(clearance_mm / c) + 1;
    const double limit2 = clearance_mm * clearance_mm;
    int32_t o[3];
    for (o[2] = q[2] - r; o[2] <= q[2] + r; o[2]++)
        for (o[1] = q[1] - r; o[1] <= q[1] + r; o[1]++)
            for (o[0] = q[0] - r; o[0] <= q[0] + r; o[0]++) {
                if (!uwmp_ws_is_obstacle(ws, o))
                    continue;
                const double lo[3] = {o[0] * c, o[1] * c, o[2] * c};
                const double hi[3] = {lo[0] + c, lo[1] + c, lo[2] + c};
                if (uwmp_segment_box_distance2(p0, d, lo, hi) < limit2)
                    return false;
            }
    return true;
}

bool uwmp_segment_clear(const uwmp_workspace_t *ws, const int32_t a[3], const int32_t b[3],
                        double clearance_mm)
{
    const double c = ws->cube_mm;
    const double half_diagonal = 0.5 * sqrt(3.0) * c;
    double p0[3], p1[3], d[3];
    uwmp_ws_cube_centre_mm(ws, a, p0);
    uwmp_ws_cube_centre_mm(ws, b, p1);
    /* Walk the cubes the segment passes through (Amanatides and Woo), in
     * cube units from a's centre; every point of the segment lies in the
     * box of a visited cube. */
    int32_t q[3] = {a[0], a[1], a[2]}, step[3];
    double t_max[3], t_delta[3];
    int32_t visits = 1;
    for (int k = 0; k < 3; k++) {
        d[k] = p1[k] - p0[k];
        const int32_t n = b[k] - a[k];
        step[k] = n > 0 ? 1 : (n < 0 ? -1 : 0);
        t_delta[k] = n ? 1.0 / fabs((double)n) : INFINITY;
        t_max[k] = n ? 0.5 * t_delta[k] : INFINITY; /* centres are half a cube from the faces */
        visits += n > 0 ? n : -n;
    }
    for (int32_t i = 0; i < visits; i++) {
        if (uwmp_ws_clearance_mm(ws, q) - half_diagonal < clearance_mm &&
            !near_cube_clear(ws, q, p0, d, clearance_mm))
            return false;
        const int k = t_max[0] <= t_max[1] ? (t_max[0] <= t_max[2] ? 0 : 2)
                                           : (t_max[1] <= t_max[2] ? 1 : 2);
        if (!(t_max[k] < 1.0))
            break;
        q[k] += step[k];
        t_max[k] += t_delta[k];
    }
    return true;
}

/* ---- the path ---- */

#if defined(__GNUC__)
__attribute__((format(printf, 3, 4)))
#endif
static uwmp_status_t
fail(uwmp_path_t *p, uwmp_status_t st, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(p->message, sizeof p->message, fmt, ap);
    va_end(ap);
    return p->status = st;
}

static int choose_axis(uwmp_sweep_t sweep, const int32_t s[3], const int32_t g[3])
{
    if (sweep != UWMP_SWEEP_AUTO)
        return (int)sweep;
    static const int order[3] = {1, 0, 2}; /* ties: Y as in the paper, then X, then Z */
    int best = 1;
    int32_t span = -1;
    for (int i = 0; i < 3; i++) {
        const int a = order[i];
        const int32_t n = g[a] > s[a] ? g[a] - s[a] : s[a] - g[a];
        if (n > span) {
            span = n;
            best = a;
        }
    }
    return best;
}

uwmp_status_t uwmp_path_begin(uwmp_path_t *p, const uwmp_workspace_t *ws, const uwmp_request_t *r,
                              const uwmp_clock_t *clock)
{
    memset(p->have_ranked, 0, sizeof p->have_ranked);
    memset(p->ga_runs, 0, sizeof p->ga_runs);
    p->ws = ws;
    p->request = r;
    p->clock = clock;
    p->depth = 0;
    uwmp_penalty_cache_reset(&p->penalty, ws);
    p->backtracks = p->fallbacks = p->blocked_segments = p->planes_cut = p->planes_rescued = 0;
    p->generations_total = p->evaluations_total = 0;
    p->rank_ns = 0;
    p->message[0] = '\0';
    p->status = UWMP_STATUS_OK;
    p->num_points = 0;
    p->axis = r->settings.sweep_axis == UWMP_SWEEP_AUTO ? UWMP_SWEEP_Y : (int)r->settings.sweep_axis;
    const uwmp_settings_t *s = &r->settings;
    p->clearance_mm = s->clearance_min_mm;
    p->deadline_ns = uwmp_clock_now(clock) + r->deadline_us * 1000;
    if (p->clearance_mm > ws->options.range_mm - ws->cube_mm)
        return fail(p, UWMP_STATUS_BAD_REQUEST,
                    "clearance_min_mm %.1f must be below the distance range %.0f mm minus one cube",
                    p->clearance_mm, ws->options.range_mm);
    if (!uwmp_ws_cube_of_point(ws, r->start_mm, p->start_cube))
        return fail(p, UWMP_STATUS_BAD_REQUEST, "start is outside the workspace grid");
    if (!uwmp_ws_cube_of_point(ws, r->goal_mm, p->goal_cube))
        return fail(p, UWMP_STATUS_BAD_REQUEST, "goal is outside the workspace grid");
    p->axis = choose_axis(s->sweep_axis, p->start_cube, p->goal_cube); /* reported even on failure */
    const uint32_t need = uwmp_ws_d2q_threshold(ws, p->clearance_mm);
    if (uwmp_ws_d2q(ws, p->start_cube) < need)
        return fail(p, UWMP_STATUS_START_BLOCKED,
                    "start cube (%d, %d, %d) is %.1f mm from an obstacle; clearance_min_mm is %.1f",
                    p->start_cube[0], p->start_cube[1], p->start_cube[2],
                    uwmp_ws_clearance_mm(ws, p->start_cube), p->clearance_mm);
    if (uwmp_ws_d2q(ws, p->goal_cube) < need)
        return fail(p, UWMP_STATUS_GOAL_BLOCKED,
                    "goal cube (%d, %d, %d) is %.1f mm from an obstacle; clearance_min_mm is %.1f",
                    p->goal_cube[0], p->goal_cube[1], p->goal_cube[2],
                    uwmp_ws_clearance_mm(ws, p->goal_cube), p->clearance_mm);
    const int32_t span = p->goal_cube[p->axis] - p->start_cube[p->axis];
    p->first_plane = p->start_cube[p->axis];
    p->step = span >= 0 ? 1 : -1;
    const bool same_cube = !memcmp(p->start_cube, p->goal_cube, sizeof p->start_cube);
    p->num_points = span ? (span > 0 ? span : -span) + 1 : (same_cube ? 1 : 2);
    if (p->num_points > UWMP_MAX_PLANES)
        return fail(p, UWMP_STATUS_BAD_REQUEST, "%d planes exceed UWMP_MAX_PLANES (%d)", p->num_points,
                    UWMP_MAX_PLANES);
    memcpy(p->cube[0], p->start_cube, sizeof p->start_cube);
    p->cost[0] = 0.0;
    p->alt[0] = 0;
    p->depth = 1;
    p->lowest_changed = 0;
    p->use_guide = false;
    p->backtrack_limit = s->guide == UWMP_GUIDE_AUTO && s->max_backtracks > UWMP_AUTO_GUIDE_BACKTRACKS
                             ? UWMP_AUTO_GUIDE_BACKTRACKS
                             : s->max_backtracks;
    if (s->guide == UWMP_GUIDE_ON)
        return uwmp_path_use_guide(p);
    return UWMP_STATUS_OK;
}

static uint64_t plane_seed(uint64_t seed, int32_t point, int32_t run)
{
    uint64_t s = seed ^ (0x632be59bd9b4e019ULL * (uint64_t)(point + 1)) ^ ((uint64_t)run << 40);
    return uwmp_splitmix64(&s);
}

/* Rank the cubes of point i's plane after the cube of point i - 1. */
static void rank_plane(uwmp_path_t *p, int32_t i)
{
    const uwmp_settings_t *s = &p->request->settings;
    uwmp_plane_t pl;
    const int32_t plane = p->first_plane + i * p->step;
    uwmp_plane_init(&pl, p->ws, p->axis, plane, p->cube[i - 1], p->request->goal_mm, s->alpha,
                    p->clearance_mm);
    pl.guide = p->use_guide ? &p->guide : NULL;
    pl.penalty = uwmp_penalty_slice(&p->penalty, p->axis, plane);
    uwmp_plane_result_t *res = &p->ranked[i];
    if (s->path_mode == UWMP_PATH_EXACT) {
        uwmp_plane_exact_until(&pl, p->clock, p->deadline_ns, res);
        p->planes_cut += res->cut_by_deadline;
    } else {
        /* Every GA runs its generations in full (the same cube whatever
         * the machine's load); only the plan's own deadline cuts one
         * short, and then the plan as a whole answers DEADLINE. */
        uwmp_rng_t rng;
        uwmp_rng_seed(&rng, plane_seed(p->request->seed, i, p->ga_runs[i]));
        uwmp_ga_run(&pl, s, &rng, p->clock, p->deadline_ns, &p->ga, res);
        p->planes_cut += res->cut_by_deadline;
        p->planes_rescued += res->rescued;
        p->generations_total += res->generations;
    }
    p->ga_runs[i]++;
    p->evaluations_total += res->evaluations;
    p->have_ranked[i] = true;
    p->alt[i] = 0;
}

/* F of the goal as point i (for the record; the goal is forced last). */
static double goal_cost(const uwmp_path_t *p, int32_t i)
{
    uwmp_plane_t pl;
    uwmp_plane_init(&pl, p->ws, p->axis, p->goal_cube[p->axis], p->cube[i - 1], p->request->goal_mm,
                    p->request->settings.alpha, p->clearance_mm);
    pl.guide = p->use_guide ? &p->guide : NULL;
    return uwmp_plane_cost(&pl, p->goal_cube[pl.au] - pl.lo_u, p->goal_cube[pl.av] - pl.lo_v);
}

/* Try the candidates of point i from rank alt[i] on; true when one's
 * segment from point i - 1 is clear (it becomes point i). */
static bool take_candidate(uwmp_path_t *p, int32_t i)
{
    const bool last = i == p->num_points - 1;
    if (last) {
        if (p->alt[i] > 0)
            return false; /* the goal is the only candidate */
        if (!uwmp_segment_clear(p->ws, p->cube[i - 1], p->goal_cube, p->clearance_mm)) {
            p->blocked_segments++;
            return false;
        }
        memcpy(p->cube[i], p->goal_cube, sizeof p->goal_cube);
        p->cost[i] = goal_cost(p, i);
        p->depth = i + 1;
        p->lowest_changed = i < p->lowest_changed ? i : p->lowest_changed;
        return true;
    }
    if (!p->have_ranked[i])
        rank_plane(p, i);
    const uwmp_plane_result_t *res = &p->ranked[i];
    uwmp_plane_t pl;
    uwmp_plane_init(&pl, p->ws, p->axis, p->first_plane + i * p->step, p->cube[i - 1],
                    p->request->goal_mm, p->request->settings.alpha, p->clearance_mm);
    for (; p->alt[i] < res->num; p->alt[i]++) {
        int32_t cube[3];
        uwmp_plane_cube(&pl, res->ranked[p->alt[i]].key, cube);
        if (uwmp_segment_clear(p->ws, p->cube[i - 1], cube, p->clearance_mm)) {
            memcpy(p->cube[i], cube, sizeof cube);
            p->cost[i] = res->ranked[p->alt[i]].cost;
            p->depth = i + 1;
            p->lowest_changed = i < p->lowest_changed ? i : p->lowest_changed;
            return true;
        }
        p->blocked_segments++;
    }
    return false;
}

uwmp_status_t uwmp_path_advance(uwmp_path_t *p)
{
    if (p->status != UWMP_STATUS_OK || p->depth >= p->num_points)
        return p->status;
    const int32_t max_backtracks = p->backtrack_limit;
    /* Each pass either takes a candidate or steps back once, and steps
     * back are capped: the loop is bounded. */
    for (int32_t pass = 0; pass <= max_backtracks + 1; pass++) {
        if (p->clock && uwmp_clock_now(p->clock) >= p->deadline_ns)
            return fail(p, UWMP_STATUS_DEADLINE,
                        "deadline of %.3f ms reached with %d of %d path points chosen",
                        (double)p->request->deadline_us / 1000.0, p->depth, p->num_points);
        const int32_t i = p->depth;
        if (take_candidate(p, i))
            return UWMP_STATUS_OK;
        /* Dead end at point i: re-choose point i - 1. */
        p->have_ranked[i] = false;
        p->alt[i] = 0;
        if (i - 1 == 0)
            return fail(p, UWMP_STATUS_NO_PATH,
                        "no usable cube in plane %d%s: every candidate is infeasible or its "
                        "segment from the start comes within %.1f mm of an obstacle",
                        p->first_plane + p->step, p->axis == 1 ? " (Y)" : "", p->clearance_mm);
        if (p->backtracks >= max_backtracks)
            return fail(p, UWMP_STATUS_NO_PATH,
                        "no path after %d backtracks; stuck at plane %d (point %d of %d)", p->backtracks,
                        p->first_plane + i * p->step, i, p->num_points);
        p->backtracks++;
        p->depth = i - 1;
        p->alt[i - 1]++;
    }
    return fail(p, UWMP_STATUS_NO_PATH, "no path within %d backtracks", max_backtracks);
}

void uwmp_path_restart(uwmp_path_t *p)
{
    memset(p->have_ranked, 0, sizeof p->have_ranked);
    memset(p->alt, 0, sizeof p->alt);
    p->depth = 1;
    p->lowest_changed = 0;
    p->status = UWMP_STATUS_OK;
    p->message[0] = '\0';
    p->backtracks = p->fallbacks = 0; /* each attempt has the whole budget */
}

uwmp_status_t uwmp_path_use_guide(uwmp_path_t *p)
{
    uwmp_fault_t fault;
    if (uwmp_guide_build(&p->guide, p->guide_queue, p->ws, p->axis, p->start_cube, p->goal_cube,
                         p->clearance_mm, NULL, &fault) != UWMP_OK)
        return fail(p, UWMP_STATUS_BAD_REQUEST, "guide: %s", fault.message);
    p->use_guide = true;
    p->backtrack_limit = p->request->settings.max_backtracks;
    uwmp_path_restart(p);
    return UWMP_STATUS_OK;
}

void uwmp_path_truncate(uwmp_path_t *p, int32_t depth)
{
    if (depth < 1 || depth >= p->depth)
        return;
    /* Point depth's ranking (after point depth - 1) stays valid; those of
     * later points were made after points that are now gone. */
    for (int32_t i = depth + 1; i < p->num_points; i++)
        p->have_ranked[i] = false;
    p->depth = depth;
}

uwmp_status_t uwmp_path_reject_last(uwmp_path_t *p)
{
    if (p->status != UWMP_STATUS_OK)
        return p->status;
    if (p->depth <= 1)
        return fail(p, UWMP_STATUS_NO_PATH, "the start point itself was rejected");
    uwmp_path_truncate(p, p->depth - 1);
    p->alt[p->depth]++;
    p->fallbacks++;
    return UWMP_STATUS_OK;
}

uwmp_status_t uwmp_path_plan(uwmp_path_t *p, const uwmp_workspace_t *ws, const uwmp_request_t *request,
                             const uwmp_clock_t *clock)
{
    uwmp_status_t st = uwmp_path_begin(p, ws, request, clock);
    /* Each advance nets one point minus the backtracks it made, and those
     * are capped, so this many calls always suffice; with guide = auto a
     * NO_PATH is tried once more with the geodesic f1. */
    const int64_t calls = (int64_t)p->num_points + request->settings.max_backtracks + 1;
    for (int attempt = 0; attempt < 2 && st == UWMP_STATUS_OK; attempt++) {
        for (int64_t k = 0; st == UWMP_STATUS_OK && k < calls && p->depth < p->num_points; k++)
            st = uwmp_path_advance(p);
        if (st != UWMP_STATUS_NO_PATH || p->use_guide || request->settings.guide != UWMP_GUIDE_AUTO)
            break;
        st = uwmp_path_use_guide(p);
    }
    return st;
}

int32_t uwmp_path_rank_after(uwmp_path_t *p, int32_t i, const int32_t prev[3], int32_t cubes[][3],
                             double costs[], int32_t max)
{
    if (i <= 0 || i >= p->num_points || max <= 0)
        return 0;
    if (i == p->num_points - 1) { /* the goal is the only candidate */
        memcpy(cubes[0], p->goal_cube, sizeof p->goal_cube);
        costs[0] = 0.0;
        return 1;
    }
    const uwmp_settings_t *s = &p->request->settings;
    const int64_t t0 = uwmp_clock_now(p->clock);
    uwmp_plane_t pl;
    const int32_t plane = p->first_plane + i * p->step;
    uwmp_plane_init(&pl, p->ws, p->axis, plane, prev, p->request->goal_mm, s->alpha, p->clearance_mm);
    pl.guide = p->use_guide ? &p->guide : NULL;
    pl.penalty = uwmp_penalty_slice(&p->penalty, p->axis, plane);
    uwmp_plane_result_t *res = &p->scratch;
    if (s->path_mode == UWMP_PATH_EXACT) {
        uwmp_plane_exact_until(&pl, p->clock, p->deadline_ns, res);
        p->planes_cut += res->cut_by_deadline;
    } else {
        /* Seeded by the plane and the cube before it: the same ranking
         * whenever the search comes back to this pair. */
        const uint64_t where = ((uint64_t)(uint32_t)prev[0] * 0x9e3779b97f4a7c15ULL) ^
                               ((uint64_t)(uint32_t)prev[1] << 21) ^ ((uint64_t)(uint32_t)prev[2] << 42);
        uwmp_rng_t rng;
        uwmp_rng_seed(&rng, plane_seed(p->request->seed ^ where, i, 0));
        uwmp_ga_run(&pl, s, &rng, p->clock, p->deadline_ns, &p->ga, res);
        p->planes_cut += res->cut_by_deadline;
        p->planes_rescued += res->rescued;
        p->generations_total += res->generations;
    }
    p->evaluations_total += res->evaluations;
    int32_t n = 0;
    for (int32_t a = 0; a < res->num && n < max; a++) {
        int32_t cube[3];
        uwmp_plane_cube(&pl, res->ranked[a].key, cube);
        memcpy(cubes[n], cube, sizeof cube);
        costs[n++] = res->ranked[a].cost;
    }
    p->rank_ns += uwmp_clock_now(p->clock) - t0;
    return n;
}

bool uwmp_path_segment_ok(uwmp_path_t *p, const int32_t a[3], const int32_t b[3])
{
    const bool ok = uwmp_segment_clear(p->ws, a, b, p->clearance_mm);
    p->blocked_segments += !ok;
    return ok;
}
