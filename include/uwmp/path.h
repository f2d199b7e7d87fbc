/* The tip path (paper §3, Fig. 6): one GA per plane along the sweep axis,
 * from the start plane to the goal plane; the chosen cubes, joined up, are
 * the path, and the tip moves through their centres.
 *
 * Beyond the paper:
 *  - every straight segment between consecutive cube centres keeps at
 *    least clearance_min_mm from every obstacle cube, checked exactly
 *    (a cube walk with O(1) lower bounds, then exact segment-to-box
 *    distances where a bound is not enough);
 *  - when a plane has no usable cube (none feasible, or every candidate's
 *    segment blocked), the path steps back and re-chooses in earlier
 *    planes, at most max_backtracks times, before it gives up (NO_PATH);
 *  - time is bounded: the GAs stop at the plan's deadline, and a path not
 *    complete by then is DEADLINE. A GA is never cut to a share of the
 *    time (that made the chosen cubes depend on the machine's load).
 *
 * The path is built incrementally so that the posture stage (§4, Fig. 10)
 * can reject the cube just chosen and take the plane's next-best one. */
#ifndef UWMP_PATH_H
#define UWMP_PATH_H

#include <stdbool.h>
#include <stdint.h>

#include "uwmp/clock.h"
#include "uwmp/config.h"
#include "uwmp/error.h"
#include "uwmp/ga.h"
#include "uwmp/request.h"
#include "uwmp/workspace.h"

#define UWMP_AUTO_GUIDE_BACKTRACKS 16

typedef struct {
    /* Set by uwmp_path_begin. */
    const uwmp_workspace_t *ws;
    const uwmp_request_t *request;
    const uwmp_clock_t *clock;
    int axis;                  /* the sweep axis used (auto resolved) */
    int32_t first_plane, step; /* plane of point i = first_plane + i * step */
    int32_t num_points;        /* start and goal included */
    int32_t start_cube[3], goal_cube[3];
    double clearance_mm;
    int64_t deadline_ns; /* absolute, on the injected clock */

    /* The path so far: points [0, depth). */
    int32_t depth;
    int32_t lowest_changed; /* lowest point (re)chosen since the caller last reset it */
    int32_t cube[UWMP_MAX_PLANES][3];
    double cost[UWMP_MAX_PLANES]; /* F of each chosen cube, eq. (1); 0 at the start */
    int32_t alt[UWMP_MAX_PLANES]; /* rank of the chosen cube in its plane's list */
    bool have_ranked[UWMP_MAX_PLANES];
    int32_t ga_runs[UWMP_MAX_PLANES];
    uwmp_plane_result_t ranked[UWMP_MAX_PLANES];
    uwmp_plane_result_t scratch; /* uwmp_path_rank_after's */
    uwmp_ga_work_t ga;
    bool use_guide;          /* f1 from the guide below */
    int32_t backtrack_limit; /* max_backtracks, or fewer before an automatic guide */
    uwmp_guide_t guide;
    /* The guide's build scratch, the caller's (uwmp_planner_init points it
     * into the planner's arena); set before a guide is built. Not touched
     * by uwmp_path_begin. NULL: a guide cannot be built (BAD_REQUEST). */
    uwmp_guide_queue_t *guide_queue;
    uwmp_penalty_cache_t penalty; /* f2 plane by plane (reset by uwmp_path_begin) */

    /* Counters. */
    int32_t backtracks;       /* re-choices in an earlier plane */
    int32_t fallbacks;        /* rejected cubes replaced by their plane's next-best */
    int32_t blocked_segments; /* candidates refused because their segment came too near */
    int32_t planes_cut;       /* planes whose GA the deadline stopped early */
    int32_t planes_rescued;   /* planes whose cube came from the rescue scan */
    int64_t generations_total;
    int64_t evaluations_total;
    int64_t rank_ns; /* time in uwmp_path_rank_after (the chain search's path share) */
    uwmp_status_t status;
    char message[160];
} uwmp_path_t;

/* Check the ends, choose the axis, set up the planes. Returns OK,
 * BAD_REQUEST, START_BLOCKED or GOAL_BLOCKED (with a message). The
 * workspace, request and clock must outlive the path. */
uwmp_status_t uwmp_path_begin(uwmp_path_t *path, const uwmp_workspace_t *ws,
                              const uwmp_request_t *request, const uwmp_clock_t *clock);

/* Choose the next point. OK when one more point was chosen (the path is
 * complete when depth == num_points), else NO_PATH or DEADLINE. */
uwmp_status_t uwmp_path_advance(uwmp_path_t *path);

/* The last chosen point is unusable (the posture stage found no posture):
 * drop it; the next advance takes its plane's next-best cube. Counts a
 * fallback. The start cannot be rejected (NO_PATH). */
uwmp_status_t uwmp_path_reject_last(uwmp_path_t *path);

/* Back to the start point only, as after begin, to plan again from a
 * different start posture: the backtrack and fallback budgets start over;
 * the deadline and the search counters carry on. */
void uwmp_path_restart(uwmp_path_t *path);

/* Build the geodesic guide for this path's planes and restart with it
 * (the request's guide = auto does this after a NO_PATH; until then the
 * path gives up after UWMP_AUTO_GUIDE_BACKTRACKS backtracks, so that the
 * deadline is not spent on a dead end the straight f1 cannot leave). OK, or the
 * guide's capacity fault as BAD_REQUEST. */
uwmp_status_t uwmp_path_use_guide(uwmp_path_t *path);

/* Keep only points [0, depth) (depth >= 1); the next advance re-chooses
 * point depth, from its current rank on. */
void uwmp_path_truncate(uwmp_path_t *path, int32_t depth);

/* For the arm-aware search (chain.h), which keeps its own tree of cubes:
 * the ranked cubes of point i's plane after cube prev of point i - 1 (one
 * GA run, seeded by the request seed, the plane and prev, so the same pair
 * always gets the same ranking); for the goal point, the goal cube. Their
 * segments from prev are not checked here (uwmp_path_segment_ok, when the
 * search gets to each). Up to max into cubes (F into costs); returns how
 * many. */
int32_t uwmp_path_rank_after(uwmp_path_t *path, int32_t i, const int32_t prev[3], int32_t cubes[][3],
                             double costs[], int32_t max);

/* True when the tip segment between the centres of cubes a and b keeps
 * clearance_min_mm (counts the blocked ones). */
bool uwmp_path_segment_ok(uwmp_path_t *path, const int32_t a[3], const int32_t b[3]);

/* The whole path: begin, then advance until complete or failed. */
uwmp_status_t uwmp_path_plan(uwmp_path_t *path, const uwmp_workspace_t *ws,
                             const uwmp_request_t *request, const uwmp_clock_t *clock);

static inline bool uwmp_path_complete(const uwmp_path_t *path)
{
    return path->status == UWMP_STATUS_OK && path->depth == path->num_points;
}

/* True when the segment between the centres of cubes a and b keeps at
 * least clearance_mm from every obstacle cube (exact). */
bool uwmp_segment_clear(const uwmp_workspace_t *ws, const int32_t a[3], const int32_t b[3],
                        double clearance_mm);

/* Squared distance from the segment p0 + t d, t in [0, 1], to the box
 * [lo, hi], mm^2 (exact: piecewise quadratic, minimised piece by piece). */
double uwmp_segment_box_distance2(const double p0[3], const double d[3], const double lo[3],
                                  const double hi[3]);

#endif /* UWMP_PATH_H */
