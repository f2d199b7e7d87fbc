#include <math.h>
#include <string.h>

#include "edt.h"
#include "fault.h"
#include "uwmp/penalty.h"
#include "uwmp/workspace.h"

#define MARKED ((uwmp_d2q_t)UWMP_WS_STORED_MAX) /* an obstacle cube not yet given a domain */

void uwmp_ws_options_default(uwmp_ws_options_t *o)
{
    o->range_mm = UWMP_DEFAULT_RANGE_MM;
    o->influence_mm = UWMP_DEFAULT_INFLUENCE_MM;
}

/* ---- small helpers ---- */

static int64_t field_index_local(const int32_t dims[3], int32_t x, int32_t y, int32_t z)
{
    return ((int64_t)z * dims[1] + y) * dims[0] + x;
}

void uwmp_ws_field_cube(const uwmp_workspace_t *ws, int32_t i, int32_t cube[3])
{
    const int32_t nx = ws->field_dims[0], ny = ws->field_dims[1];
    cube[0] = ws->field_lo[0] + i % nx;
    cube[1] = ws->field_lo[1] + (i / nx) % ny;
    cube[2] = ws->field_lo[2] + i / (nx * ny);
}

bool uwmp_ws_in_grid(const uwmp_workspace_t *ws, const int32_t cube[3])
{
    for (int a = 0; a < 3; a++)
        if (cube[a] < ws->grid_lo[a] || cube[a] > ws->grid_hi[a])
            return false;
    return true;
}

void uwmp_ws_cube_centre_mm(const uwmp_workspace_t *ws, const int32_t cube[3], double p_mm[3])
{
    for (int a = 0; a < 3; a++)
        p_mm[a] = ((double)cube[a] + 0.5) * ws->cube_mm;
}

bool uwmp_ws_cube_of_point(const uwmp_workspace_t *ws, const double p_mm[3], int32_t cube[3])
{
    bool inside = true;
    for (int a = 0; a < 3; a++) {
        const double i = floor(p_mm[a] / ws->cube_mm);
        if (!(i >= ws->grid_lo[a] && i <= ws->grid_hi[a])) {
            inside = false;
            cube[a] = i < ws->grid_lo[a] ? ws->grid_lo[a] : ws->grid_hi[a];
        } else {
            cube[a] = (int32_t)i;
        }
    }
    return inside;
}

/* The index range [lo, hi] of the cubes whose interior box b overlaps,
 * clipped to the grid; false when empty. */
static bool box_cube_range(const uwmp_workspace_t *ws, const uwmp_box_t *b, int32_t lo[3], int32_t hi[3])
{
    for (int a = 0; a < 3; a++) {
        double first = floor(b->min_mm[a] / ws->cube_mm);
        double last = ceil(b->max_mm[a] / ws->cube_mm) - 1.0;
        if (first < ws->grid_lo[a])
            first = ws->grid_lo[a];
        if (last > ws->grid_hi[a])
            last = ws->grid_hi[a];
        if (last < first)
            return false;
        lo[a] = (int32_t)first;
        hi[a] = (int32_t)last;
    }
    return true;
}

static void grow_bbox(int32_t lo[3], int32_t hi[3], const int32_t clo[3], const int32_t chi[3])
{
    for (int a = 0; a < 3; a++) {
        if (clo[a] < lo[a])
            lo[a] = clo[a];
        if (chi[a] > hi[a])
            hi[a] = chi[a];
    }
}

static void reset(uwmp_workspace_t *ws)
{
    for (int a = 0; a < 3; a++)
        ws->field_lo[a] = ws->field_dims[a] = 0;
    ws->field_cells = 0;
    ws->num_cubes = ws->num_surface = ws->num_domains = 0;
    ws->num_boxes_outside = 0;
}

/* ---- build steps ---- */

/* The bounding box of every obstacle cube; false when there is none.
 * *outside counts the boxes that lie wholly outside the grid. */
static bool obstacle_bbox(const uwmp_workspace_t *ws, const uwmp_scene_t *scene, int32_t lo[3],
                          int32_t hi[3], int32_t *outside)
{
    bool any = false;
    *outside = 0;
    for (int a = 0; a < 3; a++) {
        lo[a] = INT32_MAX;
        hi[a] = INT32_MIN;
    }
    for (int32_t i = 0; i < scene->num_boxes; i++) {
        int32_t blo[3], bhi[3];
        if (!box_cube_range(ws, &scene->boxes[i], blo, bhi)) {
            (*outside)++;
            continue;
        }
        grow_bbox(lo, hi, blo, bhi);
        any = true;
    }
    for (int32_t i = 0; i < scene->num_cubes; i++) {
        grow_bbox(lo, hi, scene->cubes[i], scene->cubes[i]);
        any = true;
    }
    return any;
}

/* Cubes the fields reach beyond the obstacles: every cube farther is at
 * least range_mm from all of them. */
static int32_t range_grow(const uwmp_workspace_t *ws)
{
    return (int32_t)ceil(ws->options.range_mm / ws->cube_mm) + 1;
}

static int64_t floor_to_block(int64_t v)
{
    const int64_t b = UWMP_WS_FIELD_BLOCK;
    return (v >= 0 ? v / b : -((-v + b - 1) / b)) * b;
}

/* The field box of obstacles [lo, hi]: grown by the range, its faces
 * rounded out to UWMP_WS_FIELD_BLOCK when that still fits (round) and
 * clipped to the grid. Returns its cells; dims[a] > UWMP_MAX_FIELD_AXIS
 * when an axis does not fit. */
static int64_t field_box(const uwmp_workspace_t *ws, const int32_t lo[3], const int32_t hi[3],
                         bool round, int32_t field_lo[3], int32_t dims[3])
{
    const int32_t grow = range_grow(ws);
    int64_t cells = 1;
    for (int a = 0; a < 3; a++) {
        int64_t flo = (int64_t)lo[a] - grow, fhi = (int64_t)hi[a] + grow;
        if (round) {
            flo = floor_to_block(flo);
            fhi = floor_to_block(fhi) + UWMP_WS_FIELD_BLOCK - 1;
        }
        flo = flo < ws->grid_lo[a] ? ws->grid_lo[a] : flo;
        fhi = fhi > ws->grid_hi[a] ? ws->grid_hi[a] : fhi;
        const int64_t n = fhi - flo + 1;
        field_lo[a] = (int32_t)flo;
        dims[a] = (int32_t)n; /* <= UWMP_MAX_GRID_AXIS: clipped to the grid */
        cells *= n;
    }
    return cells;
}

static bool field_fits(const int32_t dims[3], int64_t cells)
{
    return dims[0] <= UWMP_MAX_FIELD_AXIS && dims[1] <= UWMP_MAX_FIELD_AXIS &&
           dims[2] <= UWMP_MAX_FIELD_AXIS && cells <= UWMP_MAX_FIELD_CELLS;
}

/* The field box that uwmp_ws_build chooses: rounded if that fits, else
 * the exact one; false when neither fits. */
static bool choose_field(const uwmp_workspace_t *ws, const int32_t lo[3], const int32_t hi[3],
                         int32_t field_lo[3], int32_t dims[3], int64_t *cells)
{
    *cells = field_box(ws, lo, hi, true, field_lo, dims);
    if (field_fits(dims, *cells))
        return true;
    *cells = field_box(ws, lo, hi, false, field_lo, dims);
    return field_fits(dims, *cells);
}

static uwmp_err_t place_field(uwmp_workspace_t *ws, const int32_t lo[3], const int32_t hi[3],
                              const char *field, uwmp_fault_t *fault)
{
    int64_t cells;
    if (!choose_field(ws, lo, hi, ws->field_lo, ws->field_dims, &cells)) {
        for (int a = 0; a < 3; a++)
            if (ws->field_dims[a] > UWMP_MAX_FIELD_AXIS)
                return uwmp_fault(fault, UWMP_ERR_CAPACITY, field, -1,
                                  "obstacles plus the %.0f mm distance range span %lld cubes on %c; "
                                  "capacity is %d (UWMP_MAX_FIELD_AXIS)",
                                  ws->options.range_mm, (long long)ws->field_dims[a], "xyz"[a],
                                  UWMP_MAX_FIELD_AXIS);
        return uwmp_fault(fault, UWMP_ERR_CAPACITY, field, -1,
                          "obstacles plus the %.0f mm distance range span %lld cubes; capacity "
                          "is %ld (UWMP_MAX_FIELD_CELLS)",
                          ws->options.range_mm, (long long)cells, (long)UWMP_MAX_FIELD_CELLS);
    }
    ws->field_cells = cells;
    for (int a = 0; a < 3; a++) {
        ws->obstacle_lo[a] = lo[a];
        ws->obstacle_hi[a] = hi[a];
    }
    return UWMP_OK;
}

/* Mark one cube; counts it once however many entries cover it. */
static bool mark(uwmp_workspace_t *ws, const int32_t cube[3])
{
    const int64_t i = uwmp_ws_field_index(ws, cube);
    if (ws->cell[i] == MARKED)
        return true;
    if (ws->num_cubes >= UWMP_MAX_OBSTACLE_CUBES)
        return false;
    ws->cell[i] = MARKED;
    ws->num_cubes++;
    return true;
}

static bool local_box(const uwmp_workspace_t *ws, const int32_t lo[3], const int32_t hi[3], int32_t grow,
                      int32_t llo[3], int32_t lhi[3]);

/* Every cell is made free first (fresh: a full build), or (an update)
 * the caller has made the old obstacle cubes free: cells hold no label
 * then, only (old) distances, which mark overwrites where it marks. */
static uwmp_err_t mark_obstacles(uwmp_workspace_t *ws, const uwmp_scene_t *scene, bool fresh,
                                 uwmp_fault_t *fault)
{
    if (fresh)
        memset(ws->cell, 0, (size_t)ws->field_cells * sizeof ws->cell[0]);
    for (int32_t i = 0; i < scene->num_boxes; i++) {
        int32_t lo[3], hi[3], c[3];
        if (!box_cube_range(ws, &scene->boxes[i], lo, hi))
            continue;
        for (c[2] = lo[2]; c[2] <= hi[2]; c[2]++)
            for (c[1] = lo[1]; c[1] <= hi[1]; c[1]++)
                for (c[0] = lo[0]; c[0] <= hi[0]; c[0]++)
                    if (!mark(ws, c))
                        return uwmp_fault(fault, UWMP_ERR_CAPACITY, "box_mm", i,
                                          "boxes mark more than %ld obstacle cubes "
                                          "(UWMP_MAX_OBSTACLE_CUBES)",
                                          (long)UWMP_MAX_OBSTACLE_CUBES);
    }
    for (int32_t i = 0; i < scene->num_cubes; i++)
        if (!mark(ws, scene->cubes[i]))
            return uwmp_fault(fault, UWMP_ERR_CAPACITY, "cube", i,
                              "more than %ld obstacle cubes (UWMP_MAX_OBSTACLE_CUBES)",
                              (long)UWMP_MAX_OBSTACLE_CUBES);
    return UWMP_OK;
}

/* Breadth-first flood of one 26-connected component from field cell seed,
 * using ws->cubes[] itself as the queue (every cube enters it once). */
static void flood_domain(uwmp_workspace_t *ws, int32_t seed, int32_t d, int32_t *tail)
{
    uwmp_domain_t *dom = &ws->domains[d];
    const uwmp_d2q_t tag = (uwmp_d2q_t)(UWMP_WS_LABEL_BASE + (uint32_t)d);
    dom->first_cube = *tail;
    ws->cell[seed] = tag;
    ws->cubes[(*tail)++] = seed;
    for (int a = 0; a < 3; a++) {
        dom->lo[a] = INT32_MAX;
        dom->hi[a] = INT32_MIN;
    }
    for (int32_t head = dom->first_cube; head < *tail; head++) {
        int32_t c[3];
        uwmp_ws_field_cube(ws, ws->cubes[head], c);
        grow_bbox(dom->lo, dom->hi, c, c);
        for (int dz = -1; dz <= 1; dz++)
            for (int dy = -1; dy <= 1; dy++)
                for (int dx = -1; dx <= 1; dx++) {
                    const int32_t n[3] = {c[0] + dx, c[1] + dy, c[2] + dz};
                    const int64_t i = uwmp_ws_field_index(ws, n);
                    if (i >= 0 && ws->cell[i] == MARKED) {
                        ws->cell[i] = tag;
                        ws->cubes[(*tail)++] = (int32_t)i;
                    }
                }
    }
    dom->num_cubes = *tail - dom->first_cube;
}

/* Domains are numbered in the order of their first cube in field-index
 * order; only the obstacles' bounding box can hold one, and scanning it
 * row by row keeps that order. */
static uwmp_err_t find_domains(uwmp_workspace_t *ws, uwmp_fault_t *fault)
{
    int32_t tail = 0, lo[3], hi[3];
    for (int a = 0; a < 3; a++) {
        lo[a] = ws->obstacle_lo[a] - ws->field_lo[a];
        hi[a] = ws->obstacle_hi[a] - ws->field_lo[a];
    }
    for (int32_t z = lo[2]; z <= hi[2]; z++)
        for (int32_t y = lo[1]; y <= hi[1]; y++) {
            const int64_t row = field_index_local(ws->field_dims, 0, y, z);
            for (int32_t x = lo[0]; x <= hi[0]; x++) {
                if (ws->cell[row + x] != MARKED)
                    continue;
                if (ws->num_domains >= UWMP_MAX_DOMAINS)
                    return uwmp_fault(fault, UWMP_ERR_CAPACITY, "cube", -1,
                                      "more than %d obstacle domains (UWMP_MAX_DOMAINS)",
                                      UWMP_MAX_DOMAINS);
                flood_domain(ws, (int32_t)(row + x), ws->num_domains, &tail);
                ws->num_domains++;
            }
        }
    return UWMP_OK;
}

/* An outer cube has a 6-neighbour that is not an obstacle (outside the grid
 * counts as free): the nearest point of a domain to any point outside it
 * lies on one of its outer cubes. */
static bool is_outer(const uwmp_workspace_t *ws, const int32_t c[3])
{
    static const int32_t step[6][3] = {{1, 0, 0},  {-1, 0, 0}, {0, 1, 0},
                                       {0, -1, 0}, {0, 0, 1},  {0, 0, -1}};
    for (int s = 0; s < 6; s++) {
        const int32_t n[3] = {c[0] + step[s][0], c[1] + step[s][1], c[2] + step[s][2]};
        if (!uwmp_ws_in_grid(ws, n) || !uwmp_ws_is_obstacle(ws, n))
            return true;
    }
    return false;
}

static void find_surfaces(uwmp_workspace_t *ws)
{
    for (int32_t d = 0; d < ws->num_domains; d++) {
        uwmp_domain_t *dom = &ws->domains[d];
        dom->first_surface = ws->num_surface;
        for (int32_t k = 0; k < dom->num_cubes; k++) {
            int32_t c[3];
            const int32_t i = ws->cubes[dom->first_cube + k];
            uwmp_ws_field_cube(ws, i, c);
            if (is_outer(ws, c))
                ws->surface[ws->num_surface++] = i;
        }
        dom->num_surface = ws->num_surface - dom->first_surface;
    }
}

/* Box [lo, hi] (grid indices) as local field indices, clipped to the
 * field box after growing it by grow cubes; false when empty. */
static bool local_box(const uwmp_workspace_t *ws, const int32_t lo[3], const int32_t hi[3], int32_t grow,
                      int32_t llo[3], int32_t lhi[3])
{
    bool nonempty = true; /* every axis is filled in, empty or not */
    for (int a = 0; a < 3; a++) {
        llo[a] = lo[a] - grow - ws->field_lo[a];
        lhi[a] = hi[a] + grow - ws->field_lo[a];
        llo[a] = llo[a] < 0 ? 0 : llo[a];
        lhi[a] = lhi[a] > ws->field_dims[a] - 1 ? ws->field_dims[a] - 1 : lhi[a];
        nonempty = nonempty && lhi[a] >= llo[a];
    }
    return nonempty;
}

/* The global field: one transform over the obstacles' box grown by the
 * range (every cube beyond is at least range_mm away), sources the
 * obstacle cubes, saturated at d2q_cap; then every obstacle cube gets its
 * label back (the cells were the domain search's scratch). */
static void distance_field(uwmp_workspace_t *ws)
{
    const uint32_t cap = ws->d2q_cap;
    const int32_t *dims = ws->field_dims;
    int32_t lo[3], hi[3], src_lo[3], src_hi[3];
    local_box(ws, ws->obstacle_lo, ws->obstacle_hi, range_grow(ws), lo, hi);
    local_box(ws, ws->obstacle_lo, ws->obstacle_hi, 0, src_lo, src_hi);
    for (int64_t i = 0; i < ws->field_cells; i++)
        ws->cell[i] = (uwmp_d2q_t)cap; /* the transform's input: cap, and 0 at the sources */
    for (int32_t k = 0; k < ws->num_cubes; k++)
        ws->cell[ws->cubes[k]] = 0;
    const uwmp_edt_buf_t buf = uwmp_edt_buf(&ws->edt, cap);
    uwmp_edt3_sources(ws->cell, dims, lo, hi, src_lo, src_hi, &buf); /* saturated: at most cap */
    for (int32_t d = 0; d < ws->num_domains; d++) {
        const uwmp_domain_t *dom = &ws->domains[d];
        for (int32_t k = 0; k < dom->num_cubes; k++)
            ws->cell[ws->cubes[dom->first_cube + k]] = (uwmp_d2q_t)(UWMP_WS_LABEL_BASE + (uint32_t)d);
    }
}

typedef uwmp_ws_entry_t entry_t;

typedef struct {
    int32_t lo[3], hi[3]; /* local field indices, inclusive */
} region_t;

/* Entry e's part of row (y, z) (local) below limit: its y and z part of
 * d2q (*base) and the cells [*first, *last] (local, within [x0, x1]) that
 * may be below the limit; false when the whole row is at or beyond it. */
static bool entry_row_window(const uwmp_workspace_t *ws, const entry_t *e, int32_t x0, int32_t x1,
                             int32_t y, int32_t z, double limit, uint32_t *base, int32_t *first,
                             int32_t *last)
{
    const int32_t *o = ws->field_lo;
    *base = uwmp_ws_axis_d2q(y + o[1], e->lo[1], e->hi[1]) +
            uwmp_ws_axis_d2q(z + o[2], e->lo[2], e->hi[2]);
    if ((double)*base >= limit)
        return false;
    /* Beyond n cubes along x, (2n - 1)^2 alone reaches the limit: a window
     * a cube wider than that (values above the limit are harmless). */
    const int32_t reach = (int32_t)((sqrt(limit - (double)*base) + 1.0) * 0.5) + 1;
    const int32_t from = e->lo[0] - o[0] - reach, to = e->hi[0] - o[0] + reach;
    *first = from > x0 ? from : x0;
    *last = to < x1 ? to : x1;
    return *first <= *last;
}

static void widen_span(int32_t span[2], int32_t x0, int32_t first, int32_t last)
{
    span[0] = first - x0 < span[0] ? first - x0 : span[0];
    span[1] = last - x0 > span[1] ? last - x0 : span[1];
}

/* Lower row[] over x in [x0, x1] (local) with the squared distance to
 * entry e from the cubes of row (y, z) (local), skipping values >= limit;
 * false when the whole row is at or beyond the limit, else span (offsets
 * from x0) is widened to hold the cells visited. */
static bool row_min_entry_span(uint32_t *row, const uwmp_workspace_t *ws, const entry_t *e, int32_t x0,
                               int32_t x1, int32_t y, int32_t z, double limit, int32_t span[2])
{
    uint32_t base;
    int32_t first, last;
    if (!entry_row_window(ws, e, x0, x1, y, z, limit, &base, &first, &last))
        return false;
    uwmp_ws_row_min_range(row, x0, first, last, e->lo[0] - ws->field_lo[0], e->hi[0] - ws->field_lo[0],
                          base);
    widen_span(span, x0, first, last);
    return true;
}

/* Each domain's scene entries, for the domains that have at most
 * UWMP_WS_CLOSED_FORM_ENTRIES (the others: a count above it). */
static void index_domain_entries(uwmp_workspace_t *ws, const uwmp_scene_t *scene)
{
    for (int32_t d = 0; d < ws->num_domains; d++)
        ws->domain_entries[d] = 0;
    for (int32_t i = 0; i < scene->num_boxes + scene->num_cubes; i++) {
        entry_t e;
        if (i < scene->num_boxes) {
            if (!box_cube_range(ws, &scene->boxes[i], e.lo, e.hi))
                continue;
        } else {
            memcpy(e.lo, scene->cubes[i - scene->num_boxes], sizeof e.lo);
            memcpy(e.hi, e.lo, sizeof e.hi);
        }
        const int32_t d = uwmp_ws_domain_of(ws, e.lo);
        e.domain = d;
        if (ws->domain_entries[d] < UWMP_WS_CLOSED_FORM_ENTRIES)
            ws->domain_entry[d][ws->domain_entries[d]] = e;
        if (ws->domain_entries[d] <= UWMP_WS_CLOSED_FORM_ENTRIES)
            ws->domain_entries[d]++;
    }
}

static uwmp_err_t check_options(const uwmp_ws_options_t *o, uwmp_fault_t *fault)
{
    uwmp_err_t e;
    if ((e = uwmp_check_range(fault, "range_mm", -1, o->range_mm, 1.0e-3, 1.0e5)))
        return e;
    return uwmp_check_range(fault, "influence_mm", -1, o->influence_mm, 0.0, o->range_mm);
}

/* The distances a field would store fit uwmp_d2q_t (checked only when
 * there is a field, i.e. obstacles in the grid). */
static uwmp_err_t check_distance_bits(const uwmp_workspace_t *ws, uwmp_fault_t *fault)
{
    const double half_c = 0.5 * ws->cube_mm; /* the penalty's transforms saturate at its reach */
    const double reach_q = (ws->options.influence_mm / half_c) * (ws->options.influence_mm / half_c);
    if (ws->d2q_cap > UWMP_WS_D2Q_STORE_MAX || !(ceil(reach_q) <= (double)UWMP_WS_D2Q_STORE_MAX))
        return uwmp_fault(
            fault, UWMP_ERR_CAPACITY, "cube_mm", -1,
            "cube_mm %g puts the %g mm distance range %.0f cubes away; %d-bit distances "
            "hold at most %.0f (cube_mm >= %.4g; or build with -DUWMP_D2Q_BITS=32)",
            ws->cube_mm, ws->options.range_mm, ws->options.range_mm / ws->cube_mm, UWMP_D2Q_BITS,
            0.5 * sqrt((double)UWMP_WS_D2Q_STORE_MAX),
            ceil(1000.0 * ws->options.range_mm / (0.5 * sqrt((double)UWMP_WS_D2Q_STORE_MAX))) / 1000.0);
    return UWMP_OK;
}

/* The frame part of a build: options, grid, cap; the fields empty. */
static uwmp_err_t begin_build(uwmp_workspace_t *ws, const uwmp_scene_t *scene,
                              const uwmp_ws_options_t *options, uwmp_fault_t *fault)
{
    reset(ws);
    if (options)
        ws->options = *options;
    else
        uwmp_ws_options_default(&ws->options);
    uwmp_err_t e;
    if ((e = check_options(&ws->options, fault)) || (e = uwmp_scene_validate(scene, fault)))
        return e;
    ws->cube_mm = scene->cube_mm;
    uwmp_scene_grid_range(scene, ws->grid_lo, ws->grid_hi);
    ws->d2q_cap = uwmp_ws_d2q_threshold(ws, ws->options.range_mm);
    uwmp_penalty_fill_terms(ws);
    for (uint32_t q = 0; q < UWMP_WS_DIST_TABLE; q++)
        ws->dist_mm[q] = sqrt((double)q) * 0.5 * ws->cube_mm;
    return UWMP_OK;
}

/* Empty but usable after a capacity fault: the grid is kept. */
static uwmp_err_t fail_empty(uwmp_workspace_t *ws, uwmp_err_t e)
{
    int32_t keep_lo[3], keep_hi[3];
    memcpy(keep_lo, ws->grid_lo, sizeof keep_lo);
    memcpy(keep_hi, ws->grid_hi, sizeof keep_hi);
    reset(ws);
    memcpy(ws->grid_lo, keep_lo, sizeof keep_lo);
    memcpy(ws->grid_hi, keep_hi, sizeof keep_hi);
    return e;
}

/* Obstacle cubes, domains, outer cubes: from the scene, whole (fresh: as
 * mark_obstacles). */
static uwmp_err_t build_domains(uwmp_workspace_t *ws, const uwmp_scene_t *scene, bool fresh,
                                uwmp_fault_t *fault)
{
    ws->num_cubes = ws->num_surface = ws->num_domains = 0;
    uwmp_err_t e;
    if ((e = mark_obstacles(ws, scene, fresh, fault)) || (e = find_domains(ws, fault)))
        return e;
    find_surfaces(ws);
    return UWMP_OK;
}

uwmp_err_t uwmp_ws_build(uwmp_workspace_t *ws, const uwmp_scene_t *scene,
                         const uwmp_ws_options_t *options, uwmp_fault_t *fault)
{
    if (!ws || !scene) {
        uwmp_fault(fault, UWMP_ERR_BAD_ARG, ws ? "scene" : "workspace", -1, "no %s given",
                   ws ? "scene" : "workspace");
        return UWMP_ERR_BAD_ARG;
    }
    uwmp_err_t e;
    if ((e = begin_build(ws, scene, options, fault)))
        return e;
    int32_t lo[3], hi[3];
    if (!obstacle_bbox(ws, scene, lo, hi, &ws->num_boxes_outside))
        return UWMP_OK;
    const char *field = scene->num_boxes > 0 ? "box_mm" : "cube";
    if ((e = check_distance_bits(ws, fault)) || (e = place_field(ws, lo, hi, field, fault)) ||
        (e = build_domains(ws, scene, true, fault)))
        return fail_empty(ws, e);
    index_domain_entries(ws, scene);
    distance_field(ws);
    return UWMP_OK;
}

/* ---- incremental update ---- */

typedef struct {
    entry_t changed[UWMP_WS_UPDATE_MAX_CHANGES]; /* cube ranges of removed and added boxes */
    bool added[UWMP_WS_UPDATE_MAX_CHANGES];      /* in the new scene (else: in the old one) */
    int32_t num_changed;
    region_t distance[UWMP_WS_UPDATE_MAX_CHANGES]; /* where d2q may change */
    int32_t num_distance;
    entry_t near[UWMP_WS_UPDATE_MAX_NEAR]; /* entries near the region being redone */
    int32_t num_near;
    int32_t row_entry[UWMP_WS_UPDATE_MAX_NEAR]; /* of them, those within the cap of one row */
    uint32_t row_base[UWMP_WS_UPDATE_MAX_NEAR]; /* and their y and z parts there */
    uint32_t row[UWMP_MAX_FIELD_AXIS];          /* one row of per-entry distances */
} update_t;

/* The same box (equal values give the same fields; NaN never reaches
 * here: uwmp_scene_validate). */
static bool same_box(const uwmp_box_t *a, const uwmp_box_t *b)
{
    for (int i = 0; i < 3; i++)
        if (a->min_mm[i] != b->min_mm[i] || a->max_mm[i] != b->max_mm[i])
            return false;
    return true;
}

/* Record the cube range of a changed box (nothing when it lies outside the
 * grid); false when there are too many. */
static bool note_change(update_t *u, const uwmp_workspace_t *ws, const uwmp_box_t *b, bool added)
{
    entry_t e;
    if (!box_cube_range(ws, b, e.lo, e.hi))
        return true;
    if (u->num_changed >= UWMP_WS_UPDATE_MAX_CHANGES)
        return false;
    e.domain = -1;
    u->added[u->num_changed] = added;
    u->changed[u->num_changed++] = e;
    return true;
}

static bool regions_overlap(const region_t *a, const region_t *b)
{
    for (int k = 0; k < 3; k++)
        if (a->hi[k] < b->lo[k] || b->hi[k] < a->lo[k])
            return false;
    return true;
}

/* Add region r to the list, merged into the first one it overlaps (the
 * work is per cell, and a moved box's old and new regions mostly
 * coincide); false when the list is full. */
static bool add_region(region_t *list, int32_t *n, int32_t max, const region_t *r)
{
    for (int32_t i = 0; i < *n; i++)
        if (regions_overlap(&list[i], r)) {
            for (int k = 0; k < 3; k++) {
                list[i].lo[k] = r->lo[k] < list[i].lo[k] ? r->lo[k] : list[i].lo[k];
                list[i].hi[k] = r->hi[k] > list[i].hi[k] ? r->hi[k] : list[i].hi[k];
            }
            return true;
        }
    if (*n >= max)
        return false;
    list[(*n)++] = *r;
    return true;
}

/* The boxes that differ: after the common prefix and suffix, the rest of
 * each list (position by position when the counts are equal). False when
 * more than UWMP_WS_UPDATE_MAX_CHANGES differ. */
static bool diff_boxes(update_t *u, const uwmp_workspace_t *ws, const uwmp_scene_t *a,
                       const uwmp_scene_t *b)
{
    const int32_t na = a->num_boxes, nb = b->num_boxes, n = na < nb ? na : nb;
    int32_t pre = 0, suf = 0;
    while (pre < n && same_box(&a->boxes[pre], &b->boxes[pre]))
        pre++;
    while (suf < n - pre && same_box(&a->boxes[na - 1 - suf], &b->boxes[nb - 1 - suf]))
        suf++;
    if ((na - pre - suf) + (nb - pre - suf) > UWMP_WS_UPDATE_MAX_CHANGES)
        return false;
    for (int32_t i = pre; i < na - suf; i++)
        if ((na != nb || !same_box(&a->boxes[i], &b->boxes[i])) &&
            !note_change(u, ws, &a->boxes[i], false))
            return false;
    for (int32_t i = pre; i < nb - suf; i++)
        if ((na != nb || !same_box(&a->boxes[i], &b->boxes[i])) &&
            !note_change(u, ws, &b->boxes[i], true))
            return false;
    return true;
}

static bool same_frame(const uwmp_workspace_t *ws, const uwmp_scene_t *old_scene,
                       const uwmp_scene_t *scene, const uwmp_ws_options_t *o)
{
    int32_t lo[3], hi[3];
    if (ws->field_cells == 0 || scene->cube_mm != ws->cube_mm || old_scene->cube_mm != ws->cube_mm ||
        o->range_mm != ws->options.range_mm || o->influence_mm != ws->options.influence_mm ||
        uwmp_scene_grid_range(scene, lo, hi) != UWMP_OK)
        return false;
    for (int a = 0; a < 3; a++)
        if (lo[a] != ws->grid_lo[a] || hi[a] != ws->grid_hi[a])
            return false;
    return scene->num_cubes == old_scene->num_cubes &&
           memcmp(scene->cubes, old_scene->cubes, (size_t)scene->num_cubes * sizeof scene->cubes[0]) ==
               0;
}

/* ---- moving the fields to another field box, in place ---- */

/* One step of a relayout: along axis a, the index range [lo, lo + n)
 * becomes [lo2, lo2 + n2) with one face kept (lo2 == lo or the high ends
 * equal), the other axes as dims. Every block of the axes above a moves as
 * one piece; the new cells take fill. Blocks go up in memory when the
 * axis grows and down when it shrinks, so visiting them from the far end
 * never overwrites what is still to be read. */
/* Move a field (cells of `cell` bytes) along axis a
 * from [lo, lo + n) to [lo2, lo2 + n2), new cells filled with *fill. */
static void relayout_axis(void *field, size_t cell, const int32_t dims[3], int a, int32_t lo, int32_t n,
                          int32_t lo2, int32_t n2, const void *fill)
{
    unsigned char *f = field; /* moved as bytes */
    int64_t inner = 1, outer = 1;
    for (int k = 0; k < a; k++)
        inner *= dims[k];
    for (int k = a + 1; k < 3; k++)
        outer *= dims[k];
    const int32_t k0 = lo > lo2 ? lo : lo2, k1 = (lo + n < lo2 + n2 ? lo + n : lo2 + n2) - 1;
    const bool grows = n2 > n;
    for (int64_t step = 0; step < outer; step++) {
        const int64_t o = grows ? outer - 1 - step : step;
        unsigned char *dst = f + (size_t)(o * n2 * inner) * cell,
                      *src = f + (size_t)(o * n * inner) * cell;
        if (k1 >= k0)
            memmove(dst + (size_t)((k0 - lo2) * inner) * cell, src + (size_t)((k0 - lo) * inner) * cell,
                    (size_t)((k1 - k0 + 1) * inner) * cell);
        for (int64_t i = 0; i < (k0 - lo2) * inner; i++)
            memcpy(dst + (size_t)i * cell, fill, cell);
        for (int64_t i = (k1 - lo2 + 1) * inner; i < n2 * inner; i++)
            memcpy(dst + (size_t)i * cell, fill, cell);
    }
}

/* Move d2q from the current field box to [lo, lo + dims) (grid indices),
 * one face at a time; cells new to the field are at least range_mm from
 * the old obstacles: d2q_cap. False, before
 * anything changed, when an intermediate box exceeds the capacity. */
static bool relayout_fields(uwmp_workspace_t *ws, const int32_t lo[3], const int32_t dims[3])
{
    int32_t cur_lo[3], cur_dims[3];
    for (int pass = 0; pass < 2; pass++) { /* 0: check the capacity, 1: move */
        memcpy(cur_lo, ws->field_lo, sizeof cur_lo);
        memcpy(cur_dims, ws->field_dims, sizeof cur_dims);
        for (int a = 0; a < 3; a++)
            for (int face = 0; face < 2; face++) {
                const int32_t hi = cur_lo[a] + cur_dims[a] - 1;
                const int32_t lo2 = face == 0 ? lo[a] : cur_lo[a];
                const int32_t hi2 = face == 0 ? hi : lo[a] + dims[a] - 1;
                const int32_t n2 = hi2 - lo2 + 1;
                if (n2 == cur_dims[a] && lo2 == cur_lo[a])
                    continue;
                int32_t next[3];
                memcpy(next, cur_dims, sizeof next);
                next[a] = n2;
                if (n2 < 1 || (int64_t)next[0] * next[1] * next[2] > UWMP_MAX_FIELD_CELLS)
                    return false; /* only in pass 0 */
                if (pass == 1) {
                    const uwmp_d2q_t cap = (uwmp_d2q_t)ws->d2q_cap;
                    relayout_axis(ws->cell, sizeof ws->cell[0], cur_dims, a, cur_lo[a], cur_dims[a], lo2,
                                  n2, &cap);
                }
                cur_lo[a] = lo2;
                cur_dims[a] = n2;
            }
    }
    memcpy(ws->field_lo, lo, sizeof ws->field_lo);
    memcpy(ws->field_dims, dims, sizeof ws->field_dims);
    ws->field_cells = (int64_t)dims[0] * dims[1] * dims[2];
    return true;
}

static bool ranges_overlap(const int32_t alo[3], const int32_t ahi[3], const int32_t blo[3],
                           const int32_t bhi[3])
{
    for (int a = 0; a < 3; a++)
        if (ahi[a] < blo[a] || bhi[a] < alo[a])
            return false;
    return true;
}

static bool add_near(update_t *u, const uwmp_workspace_t *ws, const int32_t lo[3], const int32_t hi[3],
                     const int32_t rlo[3], const int32_t rhi[3])
{
    if (!ranges_overlap(lo, hi, rlo, rhi))
        return true;
    if (u->num_near >= UWMP_WS_UPDATE_MAX_NEAR)
        return false;
    entry_t *e = &u->near[u->num_near++];
    memcpy(e->lo, lo, sizeof e->lo);
    memcpy(e->hi, hi, sizeof e->hi);
    e->domain = uwmp_ws_domain_of(ws, lo);
    return true;
}

/* The scene's entries within grow cubes of region r, sorted by domain
 * (stable); false when more than UWMP_WS_UPDATE_MAX_NEAR. */
static bool gather_near(update_t *u, const uwmp_workspace_t *ws, const uwmp_scene_t *scene,
                        const region_t *r, int32_t grow)
{
    int32_t rlo[3], rhi[3];
    for (int a = 0; a < 3; a++) {
        rlo[a] = r->lo[a] + ws->field_lo[a] - grow;
        rhi[a] = r->hi[a] + ws->field_lo[a] + grow;
    }
    u->num_near = 0;
    for (int32_t i = 0; i < scene->num_boxes; i++) {
        int32_t lo[3], hi[3];
        if (box_cube_range(ws, &scene->boxes[i], lo, hi) && !add_near(u, ws, lo, hi, rlo, rhi))
            return false;
    }
    for (int32_t i = 0; i < scene->num_cubes; i++)
        if (!add_near(u, ws, scene->cubes[i], scene->cubes[i], rlo, rhi))
            return false;
    for (int32_t i = 1; i < u->num_near; i++) { /* insertion sort: stable, short list */
        const entry_t e = u->near[i];
        int32_t j = i;
        for (; j > 0 && u->near[j - 1].domain > e.domain; j--)
            u->near[j] = u->near[j - 1];
        u->near[j] = e;
    }
    return true;
}

/* d2q over region r: old d2q(p) is the least over the old entries, so
 * where no removed box attains it, new d2q(p) = min(old, the added boxes),
 * and so it is where an added box is as near as the old value; where a
 * removed box attains it and no added one, it is recomputed from every
 * entry near r (u->near).
 * Both in closed form, saturated at the cap: exactly what the transform
 * of a full build gives (the distance to a union of ranges of cubes is
 * the least over the ranges). Doing a cell twice changes nothing. */
static void redo_distance(update_t *u, uwmp_workspace_t *ws, const region_t *r)
{
    const uint32_t cap = ws->d2q_cap;
    const int32_t x0 = r->lo[0], x1 = r->hi[0], n = x1 - x0 + 1;
    uint32_t removed[UWMP_MAX_FIELD_AXIS], added[UWMP_MAX_FIELD_AXIS];
    for (int32_t x = 0; x < UWMP_MAX_FIELD_AXIS;
         x++) /* all of it: a few us a region, and no cell unset */
        removed[x] = added[x] = cap;
    (void)n;
    bool is_added[UWMP_WS_UPDATE_MAX_NEAR]; /* near entries that are added boxes: already in added[] */
    for (int32_t k = 0; k < u->num_near; k++) {
        is_added[k] = false;
        for (int32_t c = 0; c < u->num_changed && !is_added[k]; c++)
            is_added[k] = u->added[c] &&
                          memcmp(u->near[k].lo, u->changed[c].lo, sizeof u->near[k].lo) == 0 &&
                          memcmp(u->near[k].hi, u->changed[c].hi, sizeof u->near[k].hi) == 0;
    }
    const int32_t *o = ws->field_lo;
    for (int32_t z = r->lo[2]; z <= r->hi[2]; z++)
        for (int32_t y = r->lo[1]; y <= r->hi[1]; y++) {
            uwmp_d2q_t *d2q = &ws->cell[field_index_local(ws->field_dims, x0, y, z)];
            /* The other entries near r (not added boxes) within the cap
             * of this row, with their y and z parts. */
            int32_t active = 0; /* u->row_entry[0 .. active) */
            for (int32_t k = 0; k < u->num_near; k++) {
                const entry_t *e = &u->near[k];
                const uint32_t base = uwmp_ws_axis_d2q(y + o[1], e->lo[1], e->hi[1]) +
                                      uwmp_ws_axis_d2q(z + o[2], e->lo[2], e->hi[2]);
                if (!is_added[k] && base < cap) {
                    u->row_entry[active] = k;
                    u->row_base[active++] = base;
                }
            }
            int32_t span[2] = {INT32_MAX, -1}; /* cells some changed box is within the cap of */
            if (active == 0) {
                /* No entry but the added boxes is within the cap of this
                 * row in the new scene: new d2q is their least (cap where
                 * none reaches), over every changed box's cells; the old
                 * value and the removed boxes do not matter. */
                for (int32_t c = 0; c < u->num_changed; c++) {
                    uint32_t base;
                    int32_t first, last;
                    if (u->added[c])
                        row_min_entry_span(added, ws, &u->changed[c], x0, x1, y, z, (double)cap, span);
                    else if (entry_row_window(ws, &u->changed[c], x0, x1, y, z, (double)cap, &base,
                                              &first, &last))
                        widen_span(span, x0, first, last); /* where the removed box was: cells to redo */
                }
                for (int32_t x = span[0]; x <= span[1]; x++) {
                    const uint32_t stored = d2q[x];
                    d2q[x] = (uwmp_d2q_t)(stored >= UWMP_WS_LABEL_BASE ? stored
                                                                       : added[x]); /* labels stay */
                    added[x] = cap; /* ready for the next row */
                }
                continue;
            }
            for (int32_t c = 0; c < u->num_changed; c++)
                row_min_entry_span(u->added[c] ? added : removed, ws, &u->changed[c], x0, x1, y, z,
                                   (double)cap, span);
            /* A cell a removed box was nearest to, and no added one as
             * near, takes the least over the other entries; any other cell
             * min(old, added). */
            for (int32_t x = span[0]; x <= span[1]; x++) {
                if (uwmp_ws_cell_is_obstacle(d2q[x])) { /* in the new scene: its label stays */
                    removed[x] = added[x] = cap;
                    continue;
                }
                const uint32_t old = d2q[x];
                if (removed[x] < cap && removed[x] == old && added[x] > old) {
                    uint32_t v = added[x];
                    for (int32_t i = 0; i < active; i++) {
                        const entry_t *e = &u->near[u->row_entry[i]];
                        const uint32_t w = u->row_base[i] +
                                           uwmp_ws_axis_d2q(x0 + x + o[0], e->lo[0], e->hi[0]);
                        v = w < v ? w : v;
                    }
                    d2q[x] = (uwmp_d2q_t)v; /* recomputed (at most cap: added[x] is) */
                } else if (added[x] < old) {
                    d2q[x] = (uwmp_d2q_t)added[x];
                }
                removed[x] = added[x] = cap; /* ready for the next row */
            }
        }
}

/* The update proper; false to fall back to a full build (anything it
 * changed is then rebuilt). */
static bool update_in_place(uwmp_workspace_t *ws, const uwmp_scene_t *old_scene,
                            const uwmp_scene_t *scene)
{
    update_t work; /* about 10 KiB */
    update_t *u = &work;
    u->num_changed = u->num_distance = 0;
    if (check_distance_bits(ws, NULL) != UWMP_OK)
        return false; /* the full build says why */
    if (!diff_boxes(u, ws, old_scene, scene))
        return false;
    int32_t lo[3], hi[3], field_lo[3], dims[3], outside;
    int64_t cells;
    if (!obstacle_bbox(ws, scene, lo, hi, &outside) || !choose_field(ws, lo, hi, field_lo, dims, &cells))
        return false;
    const int32_t grow = range_grow(ws);
    /* The old obstacle cubes become free cells at distance 0 (what their
     * d2q was), so that the cells hold distances only; build_domains then
     * labels the new ones. */
    for (int32_t k = 0; k < ws->num_cubes; k++)
        ws->cell[ws->cubes[k]] = 0;
    const bool moves = memcmp(field_lo, ws->field_lo, sizeof field_lo) != 0 ||
                       memcmp(dims, ws->field_dims, sizeof dims) != 0;
    if (moves && !relayout_fields(ws, field_lo, dims))
        return false;
    ws->num_boxes_outside = outside;
    memcpy(ws->obstacle_lo, lo, sizeof lo);
    memcpy(ws->obstacle_hi, hi, sizeof hi);
    if (build_domains(ws, scene, false, NULL) != UWMP_OK)
        return false;
    index_domain_entries(ws, scene); /* f2's closed forms (penalty.h) */
    for (int32_t c = 0; c < u->num_changed; c++) {
        region_t r = {{0}, {0}};
        if (local_box(ws, u->changed[c].lo, u->changed[c].hi, grow, r.lo, r.hi))
            add_region(u->distance, &u->num_distance, UWMP_WS_UPDATE_MAX_CHANGES, &r); /* never full */
    }
    for (int32_t i = 0; i < u->num_distance; i++) {
        if (!gather_near(u, ws, scene, &u->distance[i], grow))
            return false;
        redo_distance(u, ws, &u->distance[i]);
    }
    return true;
}

uwmp_err_t uwmp_ws_update(uwmp_workspace_t *ws, const uwmp_scene_t *old_scene, const uwmp_scene_t *scene,
                          const uwmp_ws_options_t *options, bool *incremental, uwmp_fault_t *fault)
{
    if (incremental)
        *incremental = false;
    uwmp_ws_options_t o;
    if (options)
        o = *options;
    else
        uwmp_ws_options_default(&o);
    if (ws && old_scene && scene && check_options(&o, NULL) == UWMP_OK &&
        uwmp_scene_validate(scene, NULL) == UWMP_OK && same_frame(ws, old_scene, scene, &o) &&
        update_in_place(ws, old_scene, scene)) {
        if (incremental)
            *incremental = true;
        return UWMP_OK;
    }
    return uwmp_ws_build(ws, scene, options, fault);
}

/* ---- queries ---- */

uint32_t uwmp_ws_d2q_threshold(const uwmp_workspace_t *ws, double mm)
{
    if (!(mm > 0.0))
        return 0;
    const double half_c = 0.5 * ws->cube_mm;
    const double t = (mm / half_c) * (mm / half_c);
    if (t >= (double)UWMP_WS_FAR)
        return UWMP_WS_FAR;
    /* The smallest q with sqrt(q) * c/2 >= mm, by the same formula as
     * uwmp_ws_clearance_mm, so the two always agree. */
    uint32_t q = t > 2.0 ? (uint32_t)t - 2u : 0u;
    for (int i = 0; i < 8 && sqrt((double)q) * half_c < mm; i++)
        q++;
    return q;
}

bool uwmp_ws_is_obstacle(const uwmp_workspace_t *ws, const int32_t cube[3])
{
    const int64_t i = uwmp_ws_field_index(ws, cube);
    return i >= 0 && uwmp_ws_cell_is_obstacle(ws->cell[i]);
}

int32_t uwmp_ws_domain_of(const uwmp_workspace_t *ws, const int32_t cube[3])
{
    const int64_t i = uwmp_ws_field_index(ws, cube);
    return i >= 0 && uwmp_ws_cell_is_obstacle(ws->cell[i]) ? (int32_t)(ws->cell[i] - UWMP_WS_LABEL_BASE)
                                                           : -1;
}

static double d2q_to_mm(const uwmp_workspace_t *ws, uint32_t d2q)
{
    if (d2q >= UWMP_WS_FAR)
        return ws->options.range_mm;
    const double d = uwmp_ws_d2q_mm(ws, d2q);
    return d < ws->options.range_mm ? d : ws->options.range_mm;
}

double uwmp_ws_clearance_mm(const uwmp_workspace_t *ws, const int32_t cube[3])
{
    return d2q_to_mm(ws, uwmp_ws_d2q(ws, cube));
}

double uwmp_ws_point_clearance_mm(const uwmp_workspace_t *ws, const double p_mm[3])
{
    int32_t c[3];
    double centre[3], off2 = 0.0;
    uwmp_ws_cube_of_point(ws, p_mm, c); /* the nearest grid cube when outside */
    uwmp_ws_cube_centre_mm(ws, c, centre);
    for (int a = 0; a < 3; a++)
        off2 += (p_mm[a] - centre[a]) * (p_mm[a] - centre[a]);
    const double bound = uwmp_ws_clearance_mm(ws, c) - sqrt(off2);
    return bound > 0.0 ? bound : 0.0;
}

/* Distance from p to the closed box of cube c, mm. */
static double point_cube_distance2(const uwmp_workspace_t *ws, const double p[3], const int32_t c[3])
{
    double s = 0.0;
    for (int a = 0; a < 3; a++) {
        const double lo = c[a] * ws->cube_mm, hi = lo + ws->cube_mm;
        const double g = p[a] < lo ? lo - p[a] : (p[a] > hi ? p[a] - hi : 0.0);
        s += g * g;
    }
    return s;
}

double uwmp_ws_point_domain_distance_mm(const uwmp_workspace_t *ws, const double p_mm[3], int32_t d)
{
    if (d < 0 || d >= ws->num_domains)
        return 1e300;
    int32_t c[3];
    if (uwmp_ws_cube_of_point(ws, p_mm, c) && uwmp_ws_domain_of(ws, c) == d)
        return 0.0;
    const uwmp_domain_t *dom = &ws->domains[d];
    double best = 1e300;
    for (int32_t k = 0; k < dom->num_surface; k++) {
        int32_t s[3];
        uwmp_ws_field_cube(ws, ws->surface[dom->first_surface + k], s);
        const double d2 = point_cube_distance2(ws, p_mm, s);
        if (d2 < best)
            best = d2;
    }
    return best < 1e300 ? sqrt(best) : best;
}

double uwmp_ws_point_distance_mm(const uwmp_workspace_t *ws, const double p_mm[3])
{
    double best = 1e300;
    for (int32_t d = 0; d < ws->num_domains; d++) {
        const double v = uwmp_ws_point_domain_distance_mm(ws, p_mm, d);
        if (v < best)
            best = v;
    }
    return best;
}

double uwmp_ws_domain_distance_mm(const uwmp_workspace_t *ws, const int32_t cube[3], int32_t d)
{
    double p[3];
    uwmp_ws_cube_centre_mm(ws, cube, p);
    return uwmp_ws_point_domain_distance_mm(ws, p, d);
}
