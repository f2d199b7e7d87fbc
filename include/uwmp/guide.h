/* Guidance beyond the paper: an obstacle-aware (geodesic) distance to the
 * goal, to replace f1 of eq. (1) (the straight-line distance) as an option.
 *
 * Why. The per-plane GA (§3) is greedy: with f1 = |p - goal| it walks into
 * dead ends, e.g. it arrives over a box that hangs above the goal, or it
 * meets a wall away from the wall's one window. The guide measures the
 * distance around the obstacles instead, so each plane's best cube already
 * heads for the way through.
 *
 * What. A coarse grid over the slab of planes the path crosses: coarse
 * cell edge = factor fine cubes. Along the sweep axis the slab holds the
 * coarse layers from the start's to the goal's, plus margin_cells on each
 * side; across it, the whole grid. A coarse cell is free when at least one
 * fine cube inside it is feasible (not an obstacle cube, and d2q >=
 * uwmp_ws_d2q_threshold of the clearance): optimistic, so narrow windows stay open and every fine path
 * in the slab maps onto a coarse path (the start's cell is finite whenever
 * a fine path exists). Only cubes in the workspace's field box can be
 * infeasible, so a cell reaching outside it is free without a look.
 *
 * Shortest paths from the goal's cell over 26-connected free cells:
 * Dijkstra with integer keys and buckets of width W = UWMP_GUIDE_UNITS,
 * the smallest step, kept as one list of cells (uwmp_guide_queue_t; no
 * links, no heap, O(cells + longest key / W) time). Steps are 1, sqrt 2,
 * sqrt 3 coarse edges, in 1/1024 of an edge, rounded up (+0, +0.06 %,
 * +0.02 %). Why it is exact, with bucket b = the keys bW .. (b+1)W - 1,
 * processed in increasing b:
 *   - a cell whose distance d lies in bucket b has it as its key when
 *     bucket b begins: its predecessor on a shortest path is at d - step
 *     <= d - W < bW, so it was processed, with its final key, in an
 *     earlier bucket. Processing bucket b relaxes neighbours to keys >=
 *     bW + W, so it never changes a key of bucket b; its cells may be
 *     processed in any order;
 *   - a relaxation from bucket b gives a key < (b+1)W + STEP3 < (b+3)W
 *     (STEP3 < 2W), so it lands in bucket b+1 or b+2;
 *   - so when bucket b begins, every cell reached but not yet processed
 *     lies in bucket b or b+1: those reached from bucket b-1 got keys in
 *     b or b+1, those left over from bucket b-1 were in b, and no later
 *     key falls below bW. The list, order[], takes each cell once, the
 *     first time its key is set (the goal first, alone, before bucket 0),
 *     and keeps the processed cells in front of the waiting ones: bucket b
 *     moves its own cells, found by key, to the front of the waiting part,
 *     processes them (their neighbours join at the end, in bucket b+1 or
 *     b+2), and leaves the rest, now in bucket b+1, to wait;
 *   - when nothing waits, the search is over. A bucket with nothing to
 *     process is never followed by another while cells wait (they are in
 *     the next bucket), so there are at most 2 x cells buckets.
 * Each cell is looked at in two buckets at most and processed once. The
 * distances are unique, so the keys do not depend on the order of
 * processing within a bucket (nor does anything else: num_reached and the
 * excess come from the final keys).
 *
 * Excess, not distance. A 26-connected path is longer than the straight
 * line by up to 12.8 % (direction (1, 0.414, 0.318), where
 * |x| + 0.414 |y| + 0.318 |z| over |(x, y, z)| peaks at sqrt(1.2726));
 * 8.2 % within a coordinate plane, 0 along an axis or a diagonal. Used
 * as f1 that error would bend free-space paths onto the lattice's
 * directions (a GA plane step then moves sideways at a fixed 0.45 cube
 * per plane, then straight). So each cell stores only what the obstacles
 * add: X = key - key of the same cell with no obstacles (that one is
 * closed-form, the lattice's chamfer distance), and
 *     guide(p) = |p - goal| + X(p),
 * with X interpolated trilinearly between the 8 coarse centres around p,
 * skipping the unreachable ones (their weight is shared out among the
 * rest). Hence:
 *   - guide == |p - goal| exactly in free space, and wherever the
 *     obstacles do not lengthen the lattice path (so the option changes
 *     nothing where the paper's f1 already works);
 *   - guide >= |p - goal| everywhere (X >= 0), equal in the goal's cell
 *     and its 26 neighbours (one lattice step, never lengthened);
 *   - behind an obstacle X is the detour measured on the lattice, off the
 *     true Euclidean detour by at most 12.8 % of the path's legs (a few %
 *     in practice);
 *   - X is continuous, linear along each axis within a cell wherever the
 *     8 centres are reachable, so a GA sees a slope inside a coarse cell,
 *     not steps; near unreachable cells the renormalised weights may jump;
 *   - INFINITY when p's own cell is unreachable or not free, and for
 *     cubes outside the slab or the grid.
 *
 * Limits. The coarse test is optimistic: an infeasible band thinner than
 * 2 factor - 1 cubes (a thin wall at a small clearance) need not block a
 * coarse cell, so the guide may lead through it; the fine feasibility and
 * segment checks still refuse it. Diagonal steps may cut the corner
 * between two blocked cells. The path between a cube and the goal's
 * neighbourhood is taken as straight. The guide ignores that the planner
 * moves monotonically along the sweep axis.
 *
 * Memory. 4 bytes x UWMP_MAX_GUIDE_CELLS (8 MiB at the default) in the
 * guide, and 4 bytes a cell (8 MiB) of build scratch, the list of reached
 * cells (uwmp_guide_queue_t), meaningful only inside uwmp_guide_build:
 * both caller owned (the planner keeps the queue in the arena it shares
 * with the chain search's state, planner.h). Nothing allocates. */
#ifndef UWMP_GUIDE_H
#define UWMP_GUIDE_H

#include <stdint.h>

#include "uwmp/config.h"
#include "uwmp/error.h"
#include "uwmp/workspace.h"

/* Coarse cells of one guide (the slab's x*y*z). 2^21 = 2,097,152. */
#ifndef UWMP_MAX_GUIDE_CELLS
#define UWMP_MAX_GUIDE_CELLS (1L << 21)
#endif

#define UWMP_GUIDE_DEFAULT_FACTOR 4 /* fine cubes per coarse edge */
#define UWMP_GUIDE_MIN_FACTOR 2
#define UWMP_GUIDE_MAX_FACTOR 64
#define UWMP_GUIDE_DEFAULT_MARGIN 1 /* coarse layers beyond start and goal */

/* Key units per coarse edge, also the width of a bucket; the three step
 * lengths 1, sqrt 2, sqrt 3 in those units, rounded up. */
#define UWMP_GUIDE_UNITS 1024
#define UWMP_GUIDE_STEP2 1449 /* ceil(1024 sqrt 2) */
#define UWMP_GUIDE_STEP3 1774 /* ceil(1024 sqrt 3) */

_Static_assert(UWMP_MAX_GUIDE_CELLS >= 1024 &&
                   (long long)UWMP_MAX_GUIDE_CELLS * UWMP_GUIDE_STEP3 < (long long)UINT32_MAX - 1,
               "guide keys are uint32: the longest path (cells x a sqrt 3 step) must fit");
_Static_assert(((UWMP_MAX_GRID_AXIS + UWMP_GUIDE_MAX_FACTOR - 1) / UWMP_GUIDE_MAX_FACTOR + 2) *
                       ((UWMP_MAX_GRID_AXIS + UWMP_GUIDE_MAX_FACTOR - 1) / UWMP_GUIDE_MAX_FACTOR + 2) *
                       ((UWMP_MAX_GRID_AXIS + UWMP_GUIDE_MAX_FACTOR - 1) / UWMP_GUIDE_MAX_FACTOR + 2) <=
                   UWMP_MAX_GUIDE_CELLS,
               "the automatic factor must always find a slab that fits");
_Static_assert(UWMP_GUIDE_UNITS > 0 && UWMP_GUIDE_UNITS <= UWMP_GUIDE_STEP2 &&
                   UWMP_GUIDE_STEP2 <= UWMP_GUIDE_STEP3 && UWMP_GUIDE_STEP3 < 2 * UWMP_GUIDE_UNITS,
               "buckets of one straight step: it must be the smallest step, and every step must "
               "land in one of the next two buckets");

typedef struct {
    int32_t factor; /* fine cubes per coarse edge, 2..64; 0 = automatic: 4, raised until the slab fits */
    int32_t
        margin_cells; /* coarse layers added beyond the start's and the goal's, 0..UWMP_MAX_GRID_AXIS */
} uwmp_guide_options_t;

typedef struct {
    /* The coarse lattice: cell (i, j, k) holds the fine cubes
     * lo[a] + factor * index .. + factor - 1 on each axis a (clipped to the
     * grid), cell index (k * dims[1] + j) * dims[0] + i. */
    int axis;
    int32_t factor;
    int32_t lo[3];
    int32_t dims[3]; /* 0 when not built */
    int32_t cells;
    int32_t grid_lo[3], grid_hi[3]; /* the fine grid, inclusive */
    double cube_mm, cell_mm;
    double inv_two_factor; /* 1 / (2 factor) */
    int32_t goal_cube[3];
    int32_t num_free;     /* free coarse cells */
    int32_t num_reached;  /* of which reachable from the goal */
    int64_t fine_checked; /* fine cubes read to decide free cells */

    /* Per coarse cell: during the build its key (the distance
     * to the goal's cell, UWMP_GUIDE_UNITS an edge); then,
     * converted in place cell by cell, the geodesic minus straight-line
     * distance to the goal from its centre, mm, >= 0; INFINITY when not
     * free or unreachable. (One array for both: 8 MiB less.) */
    union {
        uint32_t key[UWMP_MAX_GUIDE_CELLS];
        float excess_mm[UWMP_MAX_GUIDE_CELLS];
    };

    uint32_t builds; /* calls of uwmp_guide_build so far (its queue's users check it) */
} uwmp_guide_t;

/* Scratch of one build: the reached cells, each once, the processed ones
 * first (order[], above). Not meaningful between calls, so its storage
 * may serve other state between builds (planner.h). */
typedef struct {
    int32_t order[UWMP_MAX_GUIDE_CELLS];
} uwmp_guide_queue_t;

/* factor 0 (automatic), margin 1. */
void uwmp_guide_options_default(uwmp_guide_options_t *options);

/* Build the guide towards goal_cube over the slab from start_cube along
 * axis (0 x, 1 y, 2 z), for cubes feasible at clearance_min_mm, with queue
 * as scratch (written during the call only). options may be NULL for the
 * defaults. Fails with UWMP_ERR_BAD_ARG (null pointer,
 * axis, a cube outside the grid), UWMP_ERR_RANGE (clearance, as the path
 * requires: 0 <= clearance < range_mm - cube_mm; options) or
 * UWMP_ERR_CAPACITY (a fixed factor whose slab exceeds
 * UWMP_MAX_GUIDE_CELLS; field "guide_factor"); the guide is then empty and
 * every query INFINITY. The workspace is read during the build only. */
uwmp_err_t uwmp_guide_build(uwmp_guide_t *g, uwmp_guide_queue_t *queue, const uwmp_workspace_t *ws,
                            int axis, const int32_t start_cube[3], const int32_t goal_cube[3],
                            double clearance_min_mm, const uwmp_guide_options_t *options,
                            uwmp_fault_t *fault);

/* Geodesic distance estimate from the centre of fine cube `cube` to the
 * goal cube's centre, mm: |p - goal| + X(p) (see above); INFINITY when
 * unreachable. O(1): one square root and 8 reads. */
double uwmp_guide_distance_mm(const uwmp_guide_t *g, const int32_t cube[3]);

#endif /* UWMP_GUIDE_H */
