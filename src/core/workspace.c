#include <math.h>
#include <string.h>

#include "edt.h"
#include "fault.h"
#include "uwmp/workspace.h"

#define MARKED 0xffffu /* an obstacle cube not yet given a domain */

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
static bool box_cube_range(const uwmp_workspace_t *ws, const uwmp_box_t *b, int32_t lo[3],
                           int32_t hi[3])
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

/* The bounding box of every obstacle cube; false when there is none. */
static bool obstacle_bbox(uwmp_workspace_t *ws, const uwmp_scene_t *scene, int32_t lo[3],
                          int32_t hi[3])
{
    bool any = false;
    for (int a = 0; a < 3; a++) {
        lo[a] = INT32_MAX;
        hi[a] = INT32_MIN;
    }
    for (int32_t i = 0; i < scene->num_boxes; i++) {
        int32_t blo[3], bhi[3];
        if (!box_cube_range(ws, &scene->boxes[i], blo, bhi)) {
            ws->num_boxes_outside++;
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

static uwmp_err_t place_field(uwmp_workspace_t *ws, const int32_t lo[3], const int32_t hi[3],
                              const char *field, uwmp_fault_t *fault)
{
    const int32_t grow = (int32_t)ceil(ws->options.range_mm / ws->cube_mm) + 1;
    int64_t cells = 1;
    for (int a = 0; a < 3; a++) {
        int64_t flo = (int64_t)lo[a] - grow, fhi = (int64_t)hi[a] + grow;
        if (flo < ws->grid_lo[a])
            flo = ws->grid_lo[a];
        if (fhi > ws->grid_hi[a])
            fhi = ws->grid_hi[a];
        const int64_t n = fhi - flo + 1;
        if (n > UWMP_MAX_FIELD_AXIS)
            return uwmp_fault(fault, UWMP_ERR_CAPACITY, field, -1,
                              "obstacles plus the %.0f mm distance range span %lld cubes on %c; "
                              "capacity is %d (UWMP_MAX_FIELD_AXIS)",
                              ws->options.range_mm, (long long)n, "xyz"[a], UWMP_MAX_FIELD_AXIS);
        ws->field_lo[a] = (int32_t)flo;
        ws->field_dims[a] = (int32_t)n;
        cells *= n;
    }
    if (cells > UWMP_MAX_FIELD_CELLS)
        return uwmp_fault(fault, UWMP_ERR_CAPACITY, field, -1,
                          "obstacles plus the %.0f mm distance range span %lld cubes; capacity "
                          "is %ld (UWMP_MAX_FIELD_CELLS)",
                          ws->options.range_mm, (long long)cells, (long)UWMP_MAX_FIELD_CELLS);
    ws->field_cells = cells;
    return UWMP_OK;
}

/* Mark one cube; counts it once however many entries cover it. */
static bool mark(uwmp_workspace_t *ws, const int32_t cube[3])
{
    const int64_t i = uwmp_ws_field_index(ws, cube);
    if (ws->label[i] == MARKED)
        return true;
    if (ws->num_cubes >= UWMP_MAX_OBSTACLE_CUBES)
        return false;
    ws->label[i] = MARKED;
    ws->num_cubes++;
    return true;
}

static uwmp_err_t mark_obstacles(uwmp_workspace_t *ws, const uwmp_scene_t *scene,
                                 uwmp_fault_t *fault)
{
    memset(ws->label, 0, (size_t)ws->field_cells * sizeof ws->label[0]);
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
    const uint16_t tag = (uint16_t)(d + 1);
    dom->first_cube = *tail;
    ws->label[seed] = tag;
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
                    if (i >= 0 && ws->label[i] == MARKED) {
                        ws->label[i] = tag;
                        ws->cubes[(*tail)++] = (int32_t)i;
                    }
                }
    }
    dom->num_cubes = *tail - dom->first_cube;
}

static uwmp_err_t find_domains(uwmp_workspace_t *ws, uwmp_fault_t *fault)
{
    int32_t tail = 0;
    for (int64_t i = 0; i < ws->field_cells; i++) {
        if (ws->label[i] != MARKED)
            continue;
        if (ws->num_domains >= UWMP_MAX_DOMAINS)
            return uwmp_fault(fault, UWMP_ERR_CAPACITY, "cube", -1,
                              "more than %d obstacle domains (UWMP_MAX_DOMAINS)", UWMP_MAX_DOMAINS);
        flood_domain(ws, (int32_t)i, ws->num_domains, &tail);
        ws->num_domains++;
    }
    return UWMP_OK;
}

/* An outer cube has a 6-neighbour that is not an obstacle (outside the grid
 * counts as free): the nearest point of a domain to any point outside it
 * lies on one of its outer cubes. */
static bool is_outer(const uwmp_workspace_t *ws, const int32_t c[3])
{
    static const int32_t step[6][3] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0},
                                       {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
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

static uwmp_edt_buf_t edt_buffers(uwmp_workspace_t *ws)
{
    return (uwmp_edt_buf_t){ws->line_in, ws->env_pos, ws->env_val, ws->env_from_num, ws->env_from_den};
}

static void distance_field(uwmp_workspace_t *ws)
{
    for (int64_t i = 0; i < ws->field_cells; i++)
        ws->d2q[i] = ws->label[i] ? 0u : UWMP_WS_FAR;
    const int32_t lo[3] = {0, 0, 0};
    const int32_t hi[3] = {ws->field_dims[0] - 1, ws->field_dims[1] - 1, ws->field_dims[2] - 1};
    const uwmp_edt_buf_t buf = edt_buffers(ws);
    uwmp_edt3(ws->d2q, ws->field_dims, lo, hi, &buf);
}

/* f2 of eq. (1): for each domain, its own distance field over its bounding
 * box grown by the influence radius, folded into the penalty sum. */
static void penalty_field(uwmp_workspace_t *ws)
{
    const int32_t *dims = ws->field_dims;
    const double R = ws->options.influence_mm;
    const double half_c = 0.5 * ws->cube_mm;
    const int32_t grow = (int32_t)ceil(R / ws->cube_mm) + 1;
    const double reach_q = (R / half_c) * (R / half_c); /* d2q at distance R */
    const uwmp_edt_buf_t buf = edt_buffers(ws);
    for (int64_t i = 0; i < ws->field_cells; i++)
        ws->penalty[i] = 0.0f;
    for (int32_t d = 0; d < ws->num_domains && R > 0.0; d++) {
        const uwmp_domain_t *dom = &ws->domains[d];
        const uint16_t tag = (uint16_t)(d + 1);
        int32_t lo[3], hi[3];
        for (int a = 0; a < 3; a++) {
            lo[a] = dom->lo[a] - ws->field_lo[a] - grow;
            hi[a] = dom->hi[a] - ws->field_lo[a] + grow;
            if (lo[a] < 0)
                lo[a] = 0;
            if (hi[a] > dims[a] - 1)
                hi[a] = dims[a] - 1;
        }
        for (int32_t z = lo[2]; z <= hi[2]; z++)
            for (int32_t y = lo[1]; y <= hi[1]; y++) {
                const int64_t row = field_index_local(dims, 0, y, z);
                for (int32_t x = lo[0]; x <= hi[0]; x++)
                    ws->scratch[row + x] = ws->label[row + x] == tag ? 0u : UWMP_WS_FAR;
            }
        uwmp_edt3(ws->scratch, dims, lo, hi, &buf);
        for (int32_t z = lo[2]; z <= hi[2]; z++)
            for (int32_t y = lo[1]; y <= hi[1]; y++) {
                const int64_t row = field_index_local(dims, 0, y, z);
                for (int32_t x = lo[0]; x <= hi[0]; x++) {
                    if ((double)ws->scratch[row + x] >= reach_q)
                        continue;
                    const double dist = sqrt((double)ws->scratch[row + x]) * half_c;
                    if (dist < R) {
                        const double t = 1.0 - dist / R;
                        ws->penalty[row + x] += (float)(R * t * t);
                    }
                }
            }
    }
}

static uwmp_err_t check_options(const uwmp_ws_options_t *o, uwmp_fault_t *fault)
{
    uwmp_err_t e;
    if ((e = uwmp_check_range(fault, "range_mm", -1, o->range_mm, 1.0e-3, 1.0e5)))
        return e;
    return uwmp_check_range(fault, "influence_mm", -1, o->influence_mm, 0.0, o->range_mm);
}

uwmp_err_t uwmp_ws_build(uwmp_workspace_t *ws, const uwmp_scene_t *scene,
                         const uwmp_ws_options_t *options, uwmp_fault_t *fault)
{
    if (!ws)
        return uwmp_fault(fault, UWMP_ERR_BAD_ARG, "workspace", -1, "no workspace given");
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

    int32_t lo[3], hi[3];
    if (!obstacle_bbox(ws, scene, lo, hi))
        return UWMP_OK;
    const char *field = scene->num_boxes > 0 ? "box_mm" : "cube";
    if ((e = place_field(ws, lo, hi, field, fault)) || (e = mark_obstacles(ws, scene, fault)) ||
        (e = find_domains(ws, fault))) {
        int32_t keep_lo[3], keep_hi[3];
        memcpy(keep_lo, ws->grid_lo, sizeof keep_lo);
        memcpy(keep_hi, ws->grid_hi, sizeof keep_hi);
        reset(ws); /* empty but usable */
        memcpy(ws->grid_lo, keep_lo, sizeof keep_lo);
        memcpy(ws->grid_hi, keep_hi, sizeof keep_hi);
        return e;
    }
    find_surfaces(ws);
    distance_field(ws);
    penalty_field(ws);
    return UWMP_OK;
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
    return i >= 0 && ws->label[i] != 0;
}

int32_t uwmp_ws_domain_of(const uwmp_workspace_t *ws, const int32_t cube[3])
{
    const int64_t i = uwmp_ws_field_index(ws, cube);
    return i < 0 ? -1 : (int32_t)ws->label[i] - 1;
}

static double d2q_to_mm(const uwmp_workspace_t *ws, uint32_t d2q)
{
    if (d2q >= UWMP_WS_FAR)
        return ws->options.range_mm;
    const double d = sqrt((double)d2q) * 0.5 * ws->cube_mm;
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
