/* The coarse geodesic guide (see guide.h). */
#include <float.h>
#include <math.h>
#include <string.h>

#include "fault.h"
#include "uwmp/guide.h"

#define BLOCKED UINT32_MAX         /* key of a cell with no feasible cube */
#define UNREACHED (UINT32_MAX - 1) /* key of a free cell not (yet) reached */

void uwmp_guide_options_default(uwmp_guide_options_t *o)
{
    o->factor = 0;
    o->margin_cells = UWMP_GUIDE_DEFAULT_MARGIN;
}

/* ---- the lattice ---- */

/* Coarse index range along each axis for a factor: the whole grid across
 * the sweep axis, the layers from start to goal (plus margin) along it. */
static int64_t lay_out(uwmp_guide_t *g, const uwmp_workspace_t *ws, int axis, const int32_t s[3],
                       const int32_t t[3], int32_t factor, int32_t margin)
{
    int64_t cells = 1;
    for (int a = 0; a < 3; a++) {
        const int32_t n = ws->grid_hi[a] - ws->grid_lo[a] + 1;
        const int32_t last = (n - 1) / factor; /* coarse index of the grid's last cube */
        int32_t first_layer = 0, last_layer = last;
        if (a == axis) {
            const int32_t cs = (s[a] - ws->grid_lo[a]) / factor, ct = (t[a] - ws->grid_lo[a]) / factor;
            first_layer = (cs < ct ? cs : ct) - margin;
            last_layer = (cs > ct ? cs : ct) + margin;
            first_layer = first_layer < 0 ? 0 : first_layer;
            last_layer = last_layer > last ? last : last_layer;
        }
        g->lo[a] = ws->grid_lo[a] + first_layer * factor;
        g->dims[a] = last_layer - first_layer + 1;
        cells *= g->dims[a];
    }
    return cells;
}

static int32_t cell_index(const uwmp_guide_t *g, int32_t i, int32_t j, int32_t k)
{
    return (k * g->dims[1] + j) * g->dims[0] + i;
}

static int32_t abs32(int32_t v)
{
    return v < 0 ? -v : v;
}

/* The shortest 26-connected path over an offset of (dx, dy, dz) cells
 * with no obstacles, in key units: with |offsets| sorted a >= b >= c,
 * c sqrt-3 steps, b - c sqrt-2 steps and a - b straight ones (a chamfer
 * distance; the weights meet its conditions: STEP2 <= 2 UNITS,
 * STEP3 <= UNITS + STEP2). This is exactly the key the bucket search gives
 * such a cell in free space. */
static uint32_t lattice_key(int32_t dx, int32_t dy, int32_t dz)
{
    int32_t a = abs32(dx), b = abs32(dy), c = abs32(dz), t;
    if (a < b) {
        t = a;
        a = b;
        b = t;
    }
    if (b < c) {
        t = b;
        b = c;
        c = t;
    }
    if (a < b) {
        t = a;
        a = b;
        b = t;
    }
    return (uint32_t)c * UWMP_GUIDE_STEP3 + (uint32_t)(b - c) * UWMP_GUIDE_STEP2 +
           (uint32_t)(a - b) * UWMP_GUIDE_UNITS;
}

/* ---- free cells ---- */

/* True when some fine cube of coarse cell c is feasible. Cubes outside
 * the field box are all feasible (they are at least range_mm from every
 * obstacle, and clearance < range_mm), so only a cell wholly inside the
 * field box is read, and the read stops at its first feasible cube. */
static bool cell_free(uwmp_guide_t *g, const uwmp_workspace_t *ws, const int32_t c[3], uint32_t need)
{
    int32_t lo[3], hi[3];
    for (int a = 0; a < 3; a++) {
        lo[a] = g->lo[a] + c[a] * g->factor;
        hi[a] = lo[a] + g->factor - 1;
        hi[a] = hi[a] > g->grid_hi[a] ? g->grid_hi[a] : hi[a];
        const int32_t flo = ws->field_lo[a], fhi = ws->field_lo[a] + ws->field_dims[a] - 1;
        if (lo[a] < flo || hi[a] > fhi)
            return true;
        lo[a] -= flo; /* field-local from here on */
        hi[a] -= flo;
    }
    const int32_t nx = ws->field_dims[0], ny = ws->field_dims[1];
    for (int32_t z = lo[2]; z <= hi[2]; z++)
        for (int32_t y = lo[1]; y <= hi[1]; y++) {
            const uwmp_d2q_t *row = &ws->cell[((int64_t)z * ny + y) * nx];
            for (int32_t x = lo[0]; x <= hi[0]; x++) {
                g->fine_checked++;
                if (uwmp_ws_cell_d2q(row[x]) >= need)
                    return true;
            }
        }
    return false;
}

/* ---- Dijkstra in buckets of one straight step (guide.h) ---- */

/* Lower the key of free cell i if key is smaller; a cell reached for the
 * first time joins the list. A processed cell never qualifies (its key is
 * final and below every key still to come); most neighbours are processed,
 * so that test comes first. */
static inline void relax(uwmp_guide_t *g, uwmp_guide_queue_t *q, int32_t *count, int32_t i, uint32_t key)
{
    const uint32_t old = g->key[i];
    if (key >= old || old == BLOCKED)
        return;
    if (old == UNREACHED)
        q->order[(*count)++] = i;
    g->key[i] = key;
}

/* From the goal's cell, already keyed 0 and first in the list (count 1). */
static void run_buckets(uwmp_guide_t *g, uwmp_guide_queue_t *q, int32_t count)
{
    const int32_t nx = g->dims[0], ny = g->dims[1], nz = g->dims[2];
    /* The 26 neighbours: offsets, index steps, step keys. */
    int32_t off[26][3], step[26];
    uint32_t w[26];
    int n = 0;
    for (int32_t dz = -1; dz <= 1; dz++)
        for (int32_t dy = -1; dy <= 1; dy++)
            for (int32_t dx = -1; dx <= 1; dx++) {
                const int kind = (dx != 0) + (dy != 0) + (dz != 0);
                if (!kind)
                    continue;
                off[n][0] = dx;
                off[n][1] = dy;
                off[n][2] = dz;
                step[n] = (dz * ny + dy) * nx + dx;
                w[n] = kind == 1 ? UWMP_GUIDE_UNITS : (kind == 2 ? UWMP_GUIDE_STEP2 : UWMP_GUIDE_STEP3);
                n++;
            }
    /* order[0 .. lo) holds the processed cells, order[lo .. count) the
     * reached ones still to process, all in bucket b or b + 1 when pass b
     * begins (guide.h). Pass b moves those of bucket b to the front,
     * order[lo .. mid) (a branch-free partition: swap, then advance when
     * in bucket b), then processes them; the rest, and the cells they
     * reach, wait for pass b + 1. A pass with nothing to process is never
     * followed by another (what waits is in bucket b + 1), and each pass
     * processes at least one cell or precedes one that does, so 2 cells
     * passes suffice. */
    int32_t lo = 0;
    for (int32_t b = 0; b <= 2 * g->cells && lo < count; b++) {
        const int32_t end = count;
        int32_t mid = lo;
        for (int32_t s = lo; s < end; s++) {
            const int32_t i = q->order[s];
            q->order[s] = q->order[mid];
            q->order[mid] = i;
            mid += g->key[i] / UWMP_GUIDE_UNITS == (uint32_t)b;
        }
        for (int32_t s = lo; s < mid; s++) {
            const int32_t i = q->order[s];
            const uint32_t k = g->key[i];
            const int32_t x = i % nx, y = (i / nx) % ny, z = i / nx / ny;
            if (x > 0 && x < nx - 1 && y > 0 && y < ny - 1 && z > 0 && z < nz - 1) {
                for (int m = 0; m < 26; m++)
                    relax(g, q, &count, i + step[m], k + w[m]);
            } else {
                for (int m = 0; m < 26; m++) {
                    const int32_t qx = x + off[m][0], qy = y + off[m][1], qz = z + off[m][2];
                    if (qx >= 0 && qx < nx && qy >= 0 && qy < ny && qz >= 0 && qz < nz)
                        relax(g, q, &count, i + step[m], k + w[m]);
                }
            }
        }
        lo = mid;
    }
}

/* ---- build ---- */

static uwmp_err_t fail(uwmp_guide_t *g, uwmp_err_t err)
{
    g->cells = 0;
    g->dims[0] = g->dims[1] = g->dims[2] = 0;
    return err;
}

static uwmp_err_t validate(const uwmp_workspace_t *ws, int axis, const int32_t s[3], const int32_t t[3],
                           double clearance, const uwmp_guide_options_t *o, uwmp_fault_t *fault)
{
    if (!ws || !s || !t)
        return uwmp_fault(fault, UWMP_ERR_BAD_ARG, "guide", -1, "no workspace, start or goal given");
    if (axis < 0 || axis > 2)
        return uwmp_fault(fault, UWMP_ERR_BAD_ARG, "sweep_axis", -1,
                          "axis %d is not 0 (x), 1 (y) or 2 (z)", axis);
    if (!uwmp_ws_in_grid(ws, s))
        return uwmp_fault(fault, UWMP_ERR_BAD_ARG, "start", -1, "start cube is outside the grid");
    if (!uwmp_ws_in_grid(ws, t))
        return uwmp_fault(fault, UWMP_ERR_BAD_ARG, "goal", -1, "goal cube is outside the grid");
    if (!(clearance >= 0.0 && clearance <= ws->options.range_mm - ws->cube_mm))
        return uwmp_fault(fault, UWMP_ERR_RANGE, "clearance_min_mm", -1,
                          "clearance_min_mm %.1f must be in [0, %.1f] (the distance range %.0f "
                          "mm minus one cube)",
                          clearance, ws->options.range_mm - ws->cube_mm, ws->options.range_mm);
    if (o->factor != 0 && (o->factor < UWMP_GUIDE_MIN_FACTOR || o->factor > UWMP_GUIDE_MAX_FACTOR))
        return uwmp_fault(fault, UWMP_ERR_RANGE, "guide_factor", -1,
                          "guide_factor %d must be 0 (automatic) or %d..%d", (int)o->factor,
                          UWMP_GUIDE_MIN_FACTOR, UWMP_GUIDE_MAX_FACTOR);
    if (o->margin_cells < 0 || o->margin_cells > UWMP_MAX_GRID_AXIS)
        return uwmp_fault(fault, UWMP_ERR_RANGE, "guide_margin", -1, "guide_margin %d must be in 0..%d",
                          (int)o->margin_cells, UWMP_MAX_GRID_AXIS);
    return UWMP_OK;
}

uwmp_err_t uwmp_guide_build(uwmp_guide_t *g, uwmp_guide_queue_t *queue, const uwmp_workspace_t *ws,
                            int axis, const int32_t start_cube[3], const int32_t goal_cube[3],
                            double clearance_min_mm, const uwmp_guide_options_t *options,
                            uwmp_fault_t *fault)
{
    if (!g)
        return uwmp_fault(fault, UWMP_ERR_BAD_ARG, "guide", -1, "no guide given");
    g->builds++;
    g->cells = 0;
    g->dims[0] = g->dims[1] = g->dims[2] = 0;
    g->num_free = g->num_reached = 0;
    g->fine_checked = 0;
    uwmp_guide_options_t o;
    if (options)
        o = *options;
    else
        uwmp_guide_options_default(&o);
    if (!queue)
        return fail(g, uwmp_fault(fault, UWMP_ERR_BAD_ARG, "guide", -1, "no build queue given"));
    uwmp_err_t e = validate(ws, axis, start_cube, goal_cube, clearance_min_mm, &o, fault);
    if (e != UWMP_OK)
        return fail(g, e);

    /* The factor: fixed, or the default raised until the slab fits. The
     * static assertion of guide.h makes the largest factor always fit. */
    int32_t factor = o.factor ? o.factor : UWMP_GUIDE_DEFAULT_FACTOR;
    int64_t cells = lay_out(g, ws, axis, start_cube, goal_cube, factor, o.margin_cells);
    while (o.factor == 0 && cells > UWMP_MAX_GUIDE_CELLS && factor < UWMP_GUIDE_MAX_FACTOR)
        cells = lay_out(g, ws, axis, start_cube, goal_cube, ++factor, o.margin_cells);
    if (cells > UWMP_MAX_GUIDE_CELLS) {
        e = uwmp_fault(fault, UWMP_ERR_CAPACITY, "guide_factor", -1,
                       "guide_factor %d gives a slab of %lld coarse cells; capacity is %ld "
                       "(UWMP_MAX_GUIDE_CELLS); use a larger factor or 0 (automatic)",
                       (int)factor, (long long)cells, (long)UWMP_MAX_GUIDE_CELLS);
        return fail(g, e);
    }
    g->axis = axis;
    g->factor = factor;
    g->cells = (int32_t)cells;
    g->cube_mm = ws->cube_mm;
    g->cell_mm = ws->cube_mm * factor;
    g->inv_two_factor = 0.5 / factor;
    memcpy(g->grid_lo, ws->grid_lo, sizeof g->grid_lo);
    memcpy(g->grid_hi, ws->grid_hi, sizeof g->grid_hi);
    memcpy(g->goal_cube, goal_cube, sizeof g->goal_cube);

    /* Free cells. An obstacle cube (d2q 0) is never feasible, even at
     * clearance 0 (whose threshold is 0). */
    const uint32_t threshold = uwmp_ws_d2q_threshold(ws, clearance_min_mm);
    const uint32_t need = threshold > 1u ? threshold : 1u;
    int32_t c[3], i = 0;
    for (c[2] = 0; c[2] < g->dims[2]; c[2]++)
        for (c[1] = 0; c[1] < g->dims[1]; c[1]++)
            for (c[0] = 0; c[0] < g->dims[0]; c[0]++, i++) {
                const bool free = cell_free(g, ws, c, need);
                g->key[i] = free ? UNREACHED : BLOCKED;
                g->num_free += free;
            }

    /* The source: the goal's cell, key 0. */
    int32_t gc[3];
    for (int a = 0; a < 3; a++)
        gc[a] = (goal_cube[a] - g->lo[a]) / factor;
    const int32_t goal_cell = cell_index(g, gc[0], gc[1], gc[2]);
    if (g->key[goal_cell] != BLOCKED) {
        g->key[goal_cell] = 0;
        queue->order[0] = goal_cell;
        run_buckets(g, queue, 1);
    }

    /* Keys to excess: minus the key the same cell has without obstacles
     * (lattice_key), so the excess is what the obstacles add, 0 in free
     * space and on the goal's 26 neighbours (each one step away). */
    const double unit_mm = g->cell_mm / UWMP_GUIDE_UNITS;
    i = 0;
    for (c[2] = 0; c[2] < g->dims[2]; c[2]++)
        for (c[1] = 0; c[1] < g->dims[1]; c[1]++)
            for (c[0] = 0; c[0] < g->dims[0]; c[0]++, i++) {
                if (g->key[i] >= UNREACHED) {
                    g->excess_mm[i] = INFINITY;
                    continue;
                }
                g->num_reached++;
                const uint32_t free_key = lattice_key(c[0] - gc[0], c[1] - gc[1], c[2] - gc[2]);
                const uint32_t extra = g->key[i] > free_key ? g->key[i] - free_key
                                                            : 0u; /* never below */
                g->excess_mm[i] = (float)((double)extra * unit_mm);
            }
    return UWMP_OK;
}

/* ---- query ---- */

static inline double max2(double a, double b)
{
    return a > b ? a : b; /* excess values are >= 0 or +INFINITY, never NaN */
}

double uwmp_guide_distance_mm(const uwmp_guide_t *g, const int32_t cube[3])
{
    if (g->cells == 0)
        return INFINITY;
    const int32_t f = g->factor;
    const int32_t stride[3] = {1, g->dims[0], g->dims[0] * g->dims[1]};
    int32_t own = 0, base[3];
    double t[3], d2 = 0.0;
    bool low[3], high[3];
    for (int a = 0; a < 3; a++) {
        if (cube[a] < g->grid_lo[a] || cube[a] > g->grid_hi[a])
            return INFINITY;
        const int32_t rel = cube[a] - g->lo[a];
        const int32_t cell = rel / f;
        if (rel < 0 || cell >= g->dims[a])
            return INFINITY;
        own += cell * stride[a];
        /* The cube's centre lies (2m + 1 - f) / 2f coarse edges from its
         * cell's centre, m = rel - cell f: the 8 centres around it start
         * at base (this cell or the one below), t the fraction past it. */
        const int32_t r = 2 * (rel - cell * f) + 1 - f;
        base[a] = r >= 0 ? cell : cell - 1;
        t[a] = (double)(r >= 0 ? r : r + 2 * f) * g->inv_two_factor;
        low[a] = base[a] >= 0;              /* corner base[a] exists */
        high[a] = base[a] + 1 < g->dims[a]; /* corner base[a] + 1 exists */
        const double d = (double)(cube[a] - g->goal_cube[a]);
        d2 += d * d;
    }
    const float *x = g->excess_mm;
    if (!(x[own] <= FLT_MAX))
        return INFINITY;
    const double e = sqrt(d2) * g->cube_mm;
    const int32_t i0 = base[0] * stride[0] + base[1] * stride[1] + base[2] * stride[2];
    if (low[0] && high[0] && low[1] && high[1] && low[2] && high[2]) {
        /* The common case: all 8 centres exist; if all are reachable,
         * plain trilinear interpolation. */
        const float *p = x + i0;
        const int32_t sy = stride[1], sz = stride[2];
        const double c000 = p[0], c100 = p[1], c010 = p[sy], c110 = p[sy + 1];
        const double c001 = p[sz], c101 = p[sz + 1], c011 = p[sz + sy], c111 = p[sz + sy + 1];
        const double hi = max2(max2(max2(c000, c100), max2(c010, c110)),
                               max2(max2(c001, c101), max2(c011, c111)));
        if (hi <= FLT_MAX) {
            if (hi == 0.0)
                return e; /* nothing in the way: the straight line */
            const double c00 = c000 + t[0] * (c100 - c000), c10 = c010 + t[0] * (c110 - c010);
            const double c01 = c001 + t[0] * (c101 - c001), c11 = c011 + t[0] * (c111 - c011);
            const double c0 = c00 + t[1] * (c10 - c00), c1 = c01 + t[1] * (c11 - c01);
            return e + c0 + t[2] * (c1 - c0);
        }
    }
    /* Next to the slab's faces or to unreachable cells: the same over the
     * centres that exist and are reachable, with the weights renormalised;
     * the own cell is one of them with weight >= 1/8, so they sum to > 0. */
    double sw = 0.0, sx = 0.0;
    for (int corner = 0; corner < 8; corner++) {
        int32_t i = i0;
        double w = 1.0;
        bool inside = true;
        for (int a = 0; a < 3; a++) {
            const int bit = (corner >> a) & 1;
            inside = inside && (bit ? high[a] : low[a]);
            i += bit * stride[a];
            w *= bit ? t[a] : 1.0 - t[a];
        }
        if (!inside || !(x[i] <= FLT_MAX))
            continue;
        sw += w;
        sx += w * (double)x[i];
    }
    return e + sx / sw;
}
