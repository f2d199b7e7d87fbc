/* f2 of eq. (1) on demand: see penalty.h. */
#include <math.h>
#include <string.h>

#include "uwmp/penalty.h"
#include "edt.h"

/* The constants of one domain's term of f2 (eq. 1). */
typedef struct {
    double R, half_c, reach_q; /* influence mm, half a cube mm, d2q at distance R */
    int32_t grow;              /* cubes beyond a domain's box that R reaches */
    const uint16_t *term;      /* term[q] for q < terms (ws->penalty_term), units */
    int32_t terms;
} penalty_consts_t;

static penalty_consts_t penalty_consts(const uwmp_workspace_t *ws)
{
    const double R = ws->options.influence_mm, half_c = 0.5 * ws->cube_mm;
    return (penalty_consts_t){R,
                              half_c,
                              (R / half_c) * (R / half_c),
                              (int32_t)ceil(R / ws->cube_mm) + 1,
                              ws->penalty_term,
                              ws->penalty_terms};
}

/* One domain's term R (1 - dist / R)^2 at squared distance q (quarter
 * units), in units of R / UWMP_WS_PENALTY_UNITS rounded to the nearest,
 * or nothing (false) from dist >= R on. */
static inline bool penalty_term(uint32_t q, const penalty_consts_t *k, uint32_t *units)
{
    if ((double)q >= k->reach_q)
        return false;
    const double dist = sqrt((double)q) * k->half_c;
    if (!(dist < k->R))
        return false;
    const double t = 1.0 - dist / k->R;
    *units = (uint32_t)floor((double)UWMP_WS_PENALTY_UNITS * t * t + 0.5);
    return true;
}

/* Add one domain's term for its squared distance q to the sum at one
 * cube, saturated: the one formula of every way f2 is computed. Small q
 * from the table (where "nothing" is 0). */
static inline void add_term(uint16_t *sum, uint32_t q, const penalty_consts_t *k)
{
    uint32_t term = 0;
    if (q < (uint32_t)k->terms)
        term = k->term[q];
    else if (!penalty_term(q, k, &term))
        return;
    const uint32_t v = (uint32_t)*sum + term;
    *sum = (uint16_t)(v < UWMP_WS_PENALTY_MAX ? v : UWMP_WS_PENALTY_MAX);
}

void uwmp_penalty_fill_terms(uwmp_workspace_t *ws)
{
    ws->penalty_terms = 0;
    const penalty_consts_t k = penalty_consts(ws);
    const double n = ceil(k.reach_q);
    const int32_t terms = n < UWMP_WS_PENALTY_TERMS ? (int32_t)n : UWMP_WS_PENALTY_TERMS;
    ws->penalty_unit_mm = k.R / UWMP_WS_PENALTY_UNITS;
    for (int32_t q = 0; q < terms; q++) {
        uint32_t units = 0;
        ws->penalty_term[q] = (uint16_t)(penalty_term((uint32_t)q, &k, &units) ? units : 0u);
    }
    ws->penalty_terms = terms;
}

/* The saturation of a domain's own transform: ceil(reach_q), at least 1
 * (the workspace build checks that it fits a stored d2q). */
static uint32_t penalty_cap(const penalty_consts_t *k)
{
    const double q = ceil(k->reach_q);
    return q < 1.0 ? 1u : (uint32_t)q;
}

/* ---- one cube ---- */

/* Squared distance from cube c to domain d, quarter units: the least over
 * its scene entries, or over its cubes when it has more than the table
 * holds (stopping at 0). */
static uint32_t domain_d2q(const uwmp_workspace_t *ws, int32_t d, const int32_t c[3])
{
    uint32_t best = UWMP_WS_FAR;
    if (ws->domain_entries[d] <= UWMP_WS_CLOSED_FORM_ENTRIES) {
        for (int32_t i = 0; i < ws->domain_entries[d]; i++) {
            const uwmp_ws_entry_t *e = &ws->domain_entry[d][i];
            const uint32_t q = uwmp_ws_axis_d2q(c[0], e->lo[0], e->hi[0]) +
                               uwmp_ws_axis_d2q(c[1], e->lo[1], e->hi[1]) +
                               uwmp_ws_axis_d2q(c[2], e->lo[2], e->hi[2]);
            best = q < best ? q : best;
        }
        return best;
    }
    const uwmp_domain_t *dom = &ws->domains[d];
    for (int32_t k = 0; k < dom->num_cubes && best > 0; k++) {
        int32_t q3[3];
        uwmp_ws_field_cube(ws, ws->cubes[dom->first_cube + k], q3);
        const uint32_t q = uwmp_ws_axis_d2q(c[0], q3[0], q3[0]) + uwmp_ws_axis_d2q(c[1], q3[1], q3[1]) +
                           uwmp_ws_axis_d2q(c[2], q3[2], q3[2]);
        best = q < best ? q : best;
    }
    return best;
}

static bool within_grown_box(const uwmp_domain_t *dom, const int32_t c[3], int32_t grow)
{
    for (int a = 0; a < 3; a++)
        if (c[a] < dom->lo[a] - grow || c[a] > dom->hi[a] + grow)
            return false;
    return true;
}

uint32_t uwmp_penalty_units(const uwmp_workspace_t *ws, const int32_t cube[3])
{
    const penalty_consts_t k = penalty_consts(ws);
    if (uwmp_ws_field_index(ws, cube) < 0 || !(k.R > 0.0))
        return 0;
    uint16_t sum = 0;
    for (int32_t d = 0; d < ws->num_domains; d++)
        if (within_grown_box(&ws->domains[d], cube, k.grow))
            add_term(&sum, domain_d2q(ws, d, cube), &k);
    return sum;
}

double uwmp_ws_penalty_mm(const uwmp_workspace_t *ws, const int32_t cube[3])
{
    return (double)uwmp_penalty_units(ws, cube) * ws->penalty_unit_mm;
}

/* ---- one plane ---- */

/* A domain's part of a slice: the cells of its box grown by the reach,
 * clipped to the slice (inclusive, grid indices along au and av). */
typedef struct {
    int32_t u0, u1, v0, v1;
} window_t;

static bool domain_window(const uwmp_penalty_slice_t *s, const uwmp_domain_t *dom, int32_t grow,
                          window_t *w)
{
    if (s->plane < dom->lo[s->axis] - grow || s->plane > dom->hi[s->axis] + grow)
        return false;
    const int32_t u0 = dom->lo[s->au] - grow, u1 = dom->hi[s->au] + grow;
    const int32_t v0 = dom->lo[s->av] - grow, v1 = dom->hi[s->av] + grow;
    w->u0 = u0 > s->lo_u ? u0 : s->lo_u;
    w->u1 = u1 < s->lo_u + s->nu - 1 ? u1 : s->lo_u + s->nu - 1;
    w->v0 = v0 > s->lo_v ? v0 : s->lo_v;
    w->v1 = v1 < s->lo_v + s->nv - 1 ? v1 : s->lo_v + s->nv - 1;
    return w->u0 <= w->u1 && w->v0 <= w->v1;
}

/* Lower row[] (cells u0 .. of the window's row v) with the squared
 * distances to entry e, over the cells within the reach; widens span
 * (grid u) to the cells visited. */
static void row_min_entry(uint32_t *row, const uwmp_penalty_slice_t *s, const uwmp_ws_entry_t *e,
                          const window_t *w, int32_t v, double reach_q, int32_t span[2])
{
    const uint32_t base = uwmp_ws_axis_d2q(s->plane, e->lo[s->axis], e->hi[s->axis]) +
                          uwmp_ws_axis_d2q(v, e->lo[s->av], e->hi[s->av]);
    if ((double)base >= reach_q)
        return;
    /* Beyond n cubes along u, (2n - 1)^2 alone reaches the limit. */
    const int32_t reach = (int32_t)((sqrt(reach_q - (double)base) + 1.0) * 0.5) + 1;
    const int32_t first = e->lo[s->au] - reach > w->u0 ? e->lo[s->au] - reach : w->u0;
    const int32_t last = e->hi[s->au] + reach < w->u1 ? e->hi[s->au] + reach : w->u1;
    uwmp_ws_row_min_range(row, w->u0, first, last, e->lo[s->au], e->hi[s->au], base);
    span[0] = first < span[0] ? first : span[0];
    span[1] = last > span[1] ? last : span[1];
}

/* One domain's terms over window w in closed form from its entries. */
static void add_domain_rows(uwmp_penalty_cache_t *c, uint16_t *units, const uwmp_penalty_slice_t *s,
                            int32_t d, const window_t *w, const penalty_consts_t *k)
{
    const uwmp_workspace_t *ws = c->ws;
    uint32_t *row = c->row;
    for (int32_t u = w->u0; u <= w->u1; u++)
        row[u - w->u0] = UWMP_WS_FAR;
    for (int32_t v = w->v0; v <= w->v1; v++) {
        int32_t span[2] = {INT32_MAX, INT32_MIN};
        for (int32_t i = 0; i < ws->domain_entries[d]; i++)
            row_min_entry(row, s, &ws->domain_entry[d][i], w, v, k->reach_q, span);
        uint16_t *out = &units[(int64_t)(v - s->lo_v) * s->nu];
        for (int32_t u = span[0]; u <= span[1]; u++) {
            add_term(&out[u - s->lo_u], row[u - w->u0], k);
            row[u - w->u0] = UWMP_WS_FAR; /* ready for the next row */
        }
    }
}

/* One domain's terms over window w from the transform of its cubes: the
 * distance along the sweep axis to each column's nearest cube, then the
 * two in-plane passes (uwmp_edt2), saturated at the reach. */
static void add_domain_transform(uwmp_penalty_cache_t *c, uint16_t *units, const uwmp_penalty_slice_t *s,
                                 int32_t d, const window_t *w, const penalty_consts_t *k)
{
    const uwmp_workspace_t *ws = c->ws;
    const uwmp_domain_t *dom = &ws->domains[d];
    const uwmp_edt_buf_t buf = uwmp_edt_buf(&c->edt, penalty_cap(k));
    const int32_t nx = w->u1 - w->u0 + 1, ny = w->v1 - w->v0 + 1;
    uwmp_d2q_t *f = c->scratch;
    for (int64_t i = 0; i < (int64_t)nx * ny; i++)
        f[i] = (uwmp_d2q_t)buf.cap;
    for (int32_t q = 0; q < dom->num_cubes; q++) {
        int32_t g[3];
        uwmp_ws_field_cube(ws, ws->cubes[dom->first_cube + q], g);
        const uint32_t h = uwmp_ws_axis_d2q(s->plane, g[s->axis], g[s->axis]);
        uwmp_d2q_t *cell = &f[(int64_t)(g[s->av] - w->v0) * nx + (g[s->au] - w->u0)];
        if (h < *cell)
            *cell = (uwmp_d2q_t)h; /* below the cap, so it fits */
    }
    /* Sources lie only in the rows of the domain's box (the others stay
     * at the cap after the first pass, which then skips them). */
    uwmp_edt2(f, nx, ny, dom->lo[s->av] - w->v0, dom->hi[s->av] - w->v0, &buf);
    for (int32_t v = w->v0; v <= w->v1; v++) {
        uint16_t *out = &units[(int64_t)(v - s->lo_v) * s->nu + (w->u0 - s->lo_u)];
        const uwmp_d2q_t *in = &f[(int64_t)(v - w->v0) * nx];
        for (int32_t x = 0; x < nx; x++)
            add_term(&out[x], in[x], k);
    }
}

/* One isolated domain's terms over window w straight from the distance
 * field: no other domain lies within the reach of any cell of the window
 * (c->isolated), so where the field is below the reach it is this
 * domain's distance, and where it is not, neither is this domain's. */
static void add_domain_field(uwmp_penalty_cache_t *c, uint16_t *units, const uwmp_penalty_slice_t *s,
                             const window_t *w, const penalty_consts_t *k)
{
    const uwmp_workspace_t *ws = c->ws;
    for (int32_t v = w->v0; v <= w->v1; v++) {
        uint16_t *out = &units[(int64_t)(v - s->lo_v) * s->nu + (w->u0 - s->lo_u)];
        int32_t cube[3];
        cube[s->axis] = s->plane;
        cube[s->av] = v;
        for (int32_t u = w->u0; u <= w->u1; u++) {
            cube[s->au] = u;
            add_term(&out[u - w->u0], uwmp_ws_d2q(ws, cube), k);
        }
    }
}

/* f2 over the whole slice, into units (s->nu * s->nv). */
static void compute_slice(uwmp_penalty_cache_t *c, const uwmp_penalty_slice_t *s, uint16_t *units)
{
    const uwmp_workspace_t *ws = c->ws;
    const penalty_consts_t k = penalty_consts(ws);
    memset(units, 0, (size_t)s->nu * (size_t)s->nv * sizeof units[0]);
    if (!(k.R > 0.0))
        return;
    for (int32_t d = 0; d < ws->num_domains; d++) {
        window_t w;
        if (!domain_window(s, &ws->domains[d], k.grow, &w))
            continue;
        if (ws->domain_entries[d] <= UWMP_WS_CLOSED_FORM_ENTRIES)
            add_domain_rows(c, units, s, d, &w, &k);
        else if (c->isolated[d])
            add_domain_field(c, units, s, &w, &k);
        else
            add_domain_transform(c, units, s, d, &w, &k);
    }
}

/* ---- the cache ---- */

/* Whether no other domain's box comes within 2 grow cubes of domain d's
 * box along every axis: then every cube within the reach of d (grow cubes
 * from its box) is beyond the reach of every other domain (more than grow
 * cubes from it along some axis: (2 grow - 1)^2 > reach_q). */
static bool domain_isolated(const uwmp_workspace_t *ws, int32_t d, int32_t grow)
{
    const uwmp_domain_t *a = &ws->domains[d];
    for (int32_t e = 0; e < ws->num_domains; e++) {
        if (e == d)
            continue;
        const uwmp_domain_t *b = &ws->domains[e];
        bool apart = false;
        for (int k = 0; k < 3 && !apart; k++)
            apart = b->hi[k] < a->lo[k] - 2 * grow || b->lo[k] > a->hi[k] + 2 * grow;
        if (!apart)
            return false;
    }
    return true;
}

/* Mark the isolated domains among those that need a transform; with more
 * pairs to test than UWMP_PENALTY_MAX_ISOLATION_PAIRS, none (a bound on
 * the time, never on the result: either way the bits are the same). */
static void find_isolated(uwmp_penalty_cache_t *c, const uwmp_workspace_t *ws)
{
    int64_t transforms = 0;
    for (int32_t d = 0; d < ws->num_domains; d++) {
        c->isolated[d] = false;
        transforms += ws->domain_entries[d] > UWMP_WS_CLOSED_FORM_ENTRIES;
    }
    if (transforms * ws->num_domains > UWMP_PENALTY_MAX_ISOLATION_PAIRS)
        return;
    const int32_t grow = penalty_consts(ws).grow;
    for (int32_t d = 0; d < ws->num_domains; d++)
        if (ws->domain_entries[d] > UWMP_WS_CLOSED_FORM_ENTRIES)
            c->isolated[d] = domain_isolated(ws, d, grow);
}

void uwmp_penalty_cache_reset(uwmp_penalty_cache_t *c, const uwmp_workspace_t *ws)
{
    find_isolated(c, ws);
    c->ws = ws;
    c->num_used = 0;
    c->uses = 0;
    c->built = 0;
    const int32_t *n = ws->field_dims;
    int64_t most = (int64_t)n[0] * n[1];
    most = (int64_t)n[0] * n[2] > most ? (int64_t)n[0] * n[2] : most;
    most = (int64_t)n[1] * n[2] > most ? (int64_t)n[1] * n[2] : most;
    c->slot_cells = (int32_t)(most > 0 ? most : 1); /* at most UWMP_PENALTY_SLICE_CELLS: axes <= 512 */
    const int64_t slots = UWMP_PENALTY_POOL_CELLS / c->slot_cells;
    c->num_slots = (int32_t)(slots < UWMP_PENALTY_MAX_SLICES ? slots : UWMP_PENALTY_MAX_SLICES);
}

static void slice_frame(const uwmp_workspace_t *ws, int axis, int32_t plane, uwmp_penalty_slice_t *s)
{
    memset(s, 0, sizeof *s);
    s->axis = axis;
    s->plane = plane;
    s->au = axis == 0 ? 1 : 0;
    s->av = axis == 2 ? 1 : 2;
    const int32_t local = plane - ws->field_lo[axis];
    if (ws->field_cells <= 0 || local < 0 || local >= ws->field_dims[axis])
        return; /* nu = nv = 0: f2 is 0 in this plane */
    s->lo_u = ws->field_lo[s->au];
    s->lo_v = ws->field_lo[s->av];
    s->nu = ws->field_dims[s->au];
    s->nv = ws->field_dims[s->av];
}

/* A slot for a new slice: a free one, else the least recently used. */
static int32_t take_slot(uwmp_penalty_cache_t *c)
{
    if (c->num_used < c->num_slots)
        return c->num_used++;
    int32_t oldest = 0;
    for (int32_t i = 1; i < c->num_used; i++)
        if (c->last_use[i] < c->last_use[oldest])
            oldest = i;
    return oldest;
}

const uwmp_penalty_slice_t *uwmp_penalty_slice(uwmp_penalty_cache_t *c, int axis, int32_t plane)
{
    c->uses++;
    for (int32_t i = 0; i < c->num_used; i++)
        if (c->slice[i].axis == axis && c->slice[i].plane == plane) {
            c->last_use[i] = c->uses;
            return &c->slice[i];
        }
    const int32_t i = take_slot(c);
    uwmp_penalty_slice_t *s = &c->slice[i];
    slice_frame(c->ws, axis, plane, s);
    uint16_t *units = &c->pool[(int64_t)i * c->slot_cells];
    s->units = units;
    if (s->nu > 0)
        compute_slice(c, s, units);
    c->last_use[i] = c->uses;
    c->built++;
    return s;
}
