/* The per-plane GA of paper §3; see ga.h for the exact cost and rules. */
#include <math.h>
#include <string.h>

#include "uwmp/ga.h"

/* ---- the plane ---- */

static int bits_for(int32_t n)
{
    int b = 0;
    while (b < 16 && (1L << b) < n)
        b++;
    return b;
}

void uwmp_plane_init(uwmp_plane_t *pl, const uwmp_workspace_t *ws, int axis, int32_t plane,
                     const int32_t prev[3], const double goal_mm[3], const double alpha[3],
                     double clearance_min_mm)
{
    memset(pl, 0, sizeof *pl);
    pl->ws = ws;
    pl->axis = axis;
    pl->au = axis == 0 ? 1 : 0;
    pl->av = axis == 2 ? 1 : 2;
    pl->plane = plane;
    pl->lo_u = ws->grid_lo[pl->au];
    pl->lo_v = ws->grid_lo[pl->av];
    pl->nu = ws->grid_hi[pl->au] - pl->lo_u + 1;
    pl->nv = ws->grid_hi[pl->av] - pl->lo_v + 1;
    pl->bits_u = bits_for(pl->nu);
    pl->bits_v = bits_for(pl->nv);
    for (int i = 0; i < 3; i++)
        pl->alpha[i] = alpha[i];
    pl->d2q_min = uwmp_ws_d2q_threshold(ws, clearance_min_mm);
    if (pl->d2q_min < 1)
        pl->d2q_min = 1; /* an obstacle cube itself is never feasible */
    const double c = ws->cube_mm;
    pl->cube_mm = c;
    const double w = ((double)plane + 0.5) * c;
    pl->goal_w = w - goal_mm[axis];
    pl->goal_u0 = ((double)pl->lo_u + 0.5) * c - goal_mm[pl->au];
    pl->goal_v0 = ((double)pl->lo_v + 0.5) * c - goal_mm[pl->av];
    pl->prev_w = (double)(plane - prev[axis]) * c;
    pl->prev_u0 = (double)(pl->lo_u - prev[pl->au]) * c;
    pl->prev_v0 = (double)(pl->lo_v - prev[pl->av]) * c;
    pl->prev_local_u = prev[pl->au] - pl->lo_u;
    pl->prev_local_v = prev[pl->av] - pl->lo_v;
}

void uwmp_plane_cube(const uwmp_plane_t *pl, uint32_t key, int32_t cube[3])
{
    cube[pl->axis] = pl->plane;
    cube[pl->au] = pl->lo_u + (int32_t)(key & ((1u << pl->bits_u) - 1u));
    cube[pl->av] = pl->lo_v + (int32_t)(key >> pl->bits_u);
}

/* eq. (1). */
double uwmp_plane_cost(const uwmp_plane_t *pl, int32_t u, int32_t v)
{
    if ((uint32_t)u >= (uint32_t)pl->nu || (uint32_t)v >= (uint32_t)pl->nv)
        return INFINITY; /* outside the plane */
    int32_t cube[3];
    cube[pl->axis] = pl->plane;
    cube[pl->au] = pl->lo_u + u;
    cube[pl->av] = pl->lo_v + v;
    const uwmp_workspace_t *ws = pl->ws;
    const int64_t i = uwmp_ws_field_index(ws, cube);
    double f2 = 0.0;
    if (i >= 0) {
        if (uwmp_ws_cell_d2q(ws->cell[i]) < pl->d2q_min)
            return INFINITY; /* on or too near an obstacle */
        const uint32_t units = pl->penalty ? uwmp_penalty_slice_units(pl->penalty, cube)
                                           : uwmp_penalty_units(ws, cube);
        f2 = (double)units * ws->penalty_unit_mm;
    }
    const double c = pl->cube_mm;
    const double gu = pl->goal_u0 + u * c, gv = pl->goal_v0 + v * c;
    const double pu = pl->prev_u0 + u * c, pv = pl->prev_v0 + v * c;
    double f1;
    if (pl->guide) {
        f1 = uwmp_guide_distance_mm(pl->guide, cube);
        if (!(f1 < INFINITY))
            f1 = sqrt(pl->goal_w * pl->goal_w + gu * gu + gv * gv) + 1e6;
    } else {
        f1 = sqrt(pl->goal_w * pl->goal_w + gu * gu + gv * gv);
    }
    const double f3 = sqrt(pl->prev_w * pl->prev_w + pu * pu + pv * pv);
    return pl->alpha[0] * f1 + pl->alpha[1] * f2 + pl->alpha[2] * f3;
}

static inline double genome_cost(const uwmp_plane_t *pl, uint32_t g)
{
    return uwmp_plane_cost(pl, (int32_t)(g & ((1u << pl->bits_u) - 1u)), (int32_t)(g >> pl->bits_u));
}

/* ---- the ranked list ---- */

static void result_reset(uwmp_plane_result_t *r)
{
    memset(r, 0, sizeof *r);
}

/* Keep the UWMP_MAX_ALTERNATIVES best distinct feasible keys. */
static inline void offer(uwmp_plane_result_t *r, uint32_t key, double cost)
{
    if (!(cost < INFINITY))
        return;
    if (r->num == UWMP_MAX_ALTERNATIVES && cost >= r->ranked[UWMP_MAX_ALTERNATIVES - 1].cost)
        return;
    int32_t at = r->num;
    for (int32_t i = 0; i < r->num; i++) {
        if (r->ranked[i].key == key)
            return; /* the same cube has the same cost: already ranked */
        if (at == r->num && cost < r->ranked[i].cost)
            at = i;
    }
    if (at == UWMP_MAX_ALTERNATIVES)
        return;
    const int32_t last = r->num < UWMP_MAX_ALTERNATIVES ? r->num : UWMP_MAX_ALTERNATIVES - 1;
    for (int32_t i = last; i > at; i--)
        r->ranked[i] = r->ranked[i - 1];
    r->ranked[at] = (uwmp_candidate_t){key, cost};
    if (r->num < UWMP_MAX_ALTERNATIVES)
        r->num++;
}

/* ---- operators ---- */

void uwmp_ga_crossover(uint32_t a, uint32_t b, int cut1, int cut2, uint32_t *child_a, uint32_t *child_b)
{
    const uint32_t hi = cut2 >= 32 ? 0xffffffffu : (1u << cut2) - 1u;
    const uint32_t lo = cut1 >= 32 ? 0xffffffffu : (1u << cut1) - 1u;
    const uint32_t mask = hi & ~lo;
    *child_a = (a & ~mask) | (b & mask);
    *child_b = (b & ~mask) | (a & mask);
}

/* Bits to skip before the next flip: Geometric(pm), by inversion. */
static int64_t skip(uwmp_rng_t *rng, double log_keep)
{
    const double u = 1.0 - uwmp_rng_uniform(rng); /* (0, 1] */
    const double k = floor(log(u) / log_keep);
    return k < 1e15 ? (int64_t)k : (int64_t)1e15;
}

int64_t uwmp_ga_mutate(uint32_t *genome, int32_t n, int bits, double pm, uwmp_rng_t *rng)
{
    if (!(pm > 0.0) || bits <= 0 || n <= 0)
        return 0;
    const int64_t total = (int64_t)n * bits;
    int64_t flips = 0;
    if (pm >= 1.0) {
        const uint32_t all = bits >= 32 ? 0xffffffffu : (1u << bits) - 1u;
        for (int32_t i = 0; i < n; i++)
            genome[i] ^= all;
        return total;
    }
    const double log_keep = log1p(-pm);
    /* pos strictly increases, so at most `total` flips: a static bound. */
    for (int64_t pos = skip(rng, log_keep); pos < total; pos += 1 + skip(rng, log_keep)) {
        genome[pos / bits] ^= 1u << (pos % bits);
        flips++;
    }
    return flips;
}

double uwmp_ga_weights(const double *cost, int32_t n, double *weight)
{
    double fmin = INFINITY, fmax = -INFINITY;
    for (int32_t i = 0; i < n; i++)
        if (cost[i] < INFINITY) {
            fmin = cost[i] < fmin ? cost[i] : fmin;
            fmax = cost[i] > fmax ? cost[i] : fmax;
        }
    double total = 0.0;
    if (!(fmin < INFINITY)) { /* nothing feasible: uniform */
        for (int32_t i = 0; i < n; i++)
            total += weight[i] = 1.0;
        return total;
    }
    const double spread = fmax - fmin;
    const double floor_w = spread > 0.0 ? spread / n : 1.0;
    for (int32_t i = 0; i < n; i++)
        total += weight[i] = cost[i] < INFINITY ? (fmax - cost[i]) + floor_w : 0.0;
    return total;
}

void uwmp_roulette_build(uwmp_roulette_t *w, const double *weight, int32_t n, double total)
{
    double sum = 0.0;
    for (int32_t i = 0; i < n; i++)
        w->cum[i] = sum += weight[i];
    w->total = sum > 0.0 ? sum : total;
    int32_t i = 0;
    for (int32_t k = 0; k < n; k++) { /* i only moves forward: O(n) in all */
        const double start = w->total * k / n;
        while (i < n - 1 && w->cum[i] <= start)
            i++;
        w->guide[k] = i;
    }
}

int32_t uwmp_roulette_spin(const uwmp_roulette_t *w, int32_t n, uwmp_rng_t *rng)
{
    const double u = uwmp_rng_uniform(rng);
    const double x = u * w->total;
    int32_t k = (int32_t)(u * n);
    k = k < n ? k : n - 1;
    int32_t i = w->guide[k]; /* the sector of x starts at or after guide[k] */
    while (i < n - 1 && w->cum[i] <= x)
        i++;
    return i;
}

/* ---- one GA ---- */

static uint32_t random_genome(const uwmp_plane_t *pl, uwmp_rng_t *rng)
{
    const int bits = pl->bits_u + pl->bits_v;
    return bits == 0 ? 0u : (uint32_t)(uwmp_rng_next(rng) >> (64 - bits));
}

static uint32_t genome_near_previous(const uwmp_plane_t *pl, uwmp_rng_t *rng)
{
    const int32_t r = UWMP_GA_SEED_RADIUS;
    int32_t u = pl->prev_local_u + (int32_t)uwmp_rng_below(rng, 2 * r + 1) - r;
    int32_t v = pl->prev_local_v + (int32_t)uwmp_rng_below(rng, 2 * r + 1) - r;
    u = u < 0 ? 0 : (u >= pl->nu ? pl->nu - 1 : u);
    v = v < 0 ? 0 : (v >= pl->nv ? pl->nv - 1 : v);
    return (uint32_t)u | ((uint32_t)v << pl->bits_u);
}

/* F of every individual. A child that is still bit for bit the parent
 * it was copied from (no crossover or mutation changed it) keeps the
 * parent's F: the same genome has the same cost, so nothing is lost, and
 * a converged population costs almost no evaluations. */
static void evaluate(const uwmp_plane_t *pl, const uint32_t *g, double *cost, int32_t n,
                     const uint32_t *parent_genome, const double *parent_cost, const int32_t *parent,
                     uwmp_plane_result_t *out, int32_t *best)
{
    int64_t evaluated = 0;
    for (int32_t i = 0; i < n; i++) {
        if (parent && g[i] == parent_genome[parent[i]]) {
            cost[i] = parent_cost[parent[i]];
        } else {
            cost[i] = genome_cost(pl, g[i]);
            offer(out, g[i], cost[i]);
            evaluated++;
        }
        if (cost[i] < cost[*best])
            *best = i;
    }
    out->evaluations += evaluated;
}

static double feasible_mean(const double *cost, int32_t n)
{
    double sum = 0.0;
    int32_t k = 0;
    for (int32_t i = 0; i < n; i++)
        if (cost[i] < INFINITY) {
            sum += cost[i];
            k++;
        }
    return k ? sum / k : INFINITY;
}

static void next_generation(const uwmp_plane_t *pl, const uwmp_settings_t *s, uwmp_rng_t *rng,
                            uwmp_ga_work_t *w, const uint32_t *cur, const double *cost, uint32_t *next)
{
    const int32_t P = s->population;
    const int bits = pl->bits_u + pl->bits_v;
    const double total = uwmp_ga_weights(cost, P, w->weight);
    uwmp_roulette_build(&w->wheel, w->weight, P, total);
    for (int32_t i = 0; i < P; i++) { /* selection and multiplication */
        w->parent[i] = uwmp_roulette_spin(&w->wheel, P, rng);
        next[i] = cur[w->parent[i]];
    }
    /* Two-point crossover of consecutive pairs. One 64-bit draw per pair:
     * 32 bits for the coin, 16 + 16 for the two cut points in 1..bits-1
     * (multiply-shift, bias below bits / 2^16, immaterial for a cut). */
    const uint64_t coin_limit = (uint64_t)(s->crossover_p * 4294967296.0);
    for (int32_t i = 0; i + 1 < P; i += 2) {
        const uint64_t x = uwmp_rng_next(rng);
        if ((x >> 32) < coin_limit || s->crossover_p >= 1.0) {
            int c1 = 1 + (int)((((x >> 16) & 0xffffu) * (uint64_t)(bits - 1)) >> 16);
            int c2 = 1 + (int)(((x & 0xffffu) * (uint64_t)(bits - 1)) >> 16);
            if (c1 > c2) {
                const int t = c1;
                c1 = c2;
                c2 = t;
            }
            uwmp_ga_crossover(next[i], next[i + 1], c1, c2, &next[i], &next[i + 1]);
        }
    }
    uwmp_ga_mutate(next, P, bits, s->mutation_p, rng);
}

/* Hill-climb from the best over the 8 in-plane neighbours (option). */
static void refine(const uwmp_plane_t *pl, uwmp_plane_result_t *out)
{
    if (out->num == 0)
        return;
    const uint32_t mask_u = (1u << pl->bits_u) - 1u;
    int32_t u = (int32_t)(out->ranked[0].key & mask_u), v = (int32_t)(out->ranked[0].key >> pl->bits_u);
    double best = out->ranked[0].cost;
    for (int step = 0; step < UWMP_GA_REFINE_STEPS; step++) {
        int32_t bu = u, bv = v;
        for (int dv = -1; dv <= 1; dv++)
            for (int du = -1; du <= 1; du++) {
                if (!du && !dv)
                    continue;
                const double f = uwmp_plane_cost(pl, u + du, v + dv);
                out->evaluations++;
                if (f < INFINITY)
                    offer(out, (uint32_t)(u + du) | ((uint32_t)(v + dv) << pl->bits_u), f);
                if (f < best) {
                    best = f;
                    bu = u + du;
                    bv = v + dv;
                }
            }
        if (bu == u && bv == v)
            break;
        u = bu;
        v = bv;
    }
}

void uwmp_ga_run(const uwmp_plane_t *pl, const uwmp_settings_t *s, uwmp_rng_t *rng,
                 const uwmp_clock_t *clock, int64_t deadline_ns, uwmp_ga_work_t *w,
                 uwmp_plane_result_t *out)
{
    result_reset(out);
    const int32_t P = s->population;
    uint32_t *cur = w->genome[0], *next = w->genome[1];
    double *cost = w->cost[0], *next_cost = w->cost[1];
    const int32_t near = (int32_t)floor(s->ga.seed_near_fraction * P + 0.5);
    for (int32_t i = 0; i < P; i++)
        cur[i] = i < near ? genome_near_previous(pl, rng) : random_genome(pl, rng);
    int32_t best = 0;
    evaluate(pl, cur, cost, P, NULL, NULL, NULL, out, &best);
    double best_cost = cost[best];
    int32_t since_better = 0;
    for (int32_t gen = 1; gen <= s->generations; gen++) {
        if (feasible_mean(cost, P) < s->fitness_stop)
            break;
        if (s->ga.stall_generations > 0 && since_better >= s->ga.stall_generations)
            break;
        if (clock && uwmp_clock_now(clock) >= deadline_ns) {
            out->cut_by_deadline = true;
            break;
        }
        next_generation(pl, s, rng, w, cur, cost, next);
        if (s->ga.elitism) {
            next[0] = cur[best];
            w->parent[0] = best;
        }
        int32_t next_best = 0;
        evaluate(pl, next, next_cost, P, cur, cost, w->parent, out, &next_best);
        best = next_best;
        uint32_t *tg = cur;
        cur = next;
        next = tg;
        double *tc = cost;
        cost = next_cost;
        next_cost = tc;
        out->generations = gen;
        if (out->num > 0 && out->ranked[0].cost < best_cost) {
            best_cost = out->ranked[0].cost;
            since_better = 0;
        } else {
            since_better++;
        }
    }
    if (s->ga.refine)
        refine(pl, out);
    if (out->num == 0 && s->ga.rescue_scan) {
        const int64_t evals = out->evaluations;
        const int32_t gens = out->generations;
        const bool cut = out->cut_by_deadline;
        uwmp_plane_exact(pl, out);
        out->evaluations += evals;
        out->generations = gens;
        out->cut_by_deadline = cut;
        out->rescued = out->num > 0;
    }
}

void uwmp_plane_exact_until(const uwmp_plane_t *pl, const uwmp_clock_t *clock, int64_t deadline_ns,
                            uwmp_plane_result_t *out)
{
    result_reset(out);
    int64_t evaluations = 0;
    for (int32_t v = 0; v < pl->nv; v++) {
        if (clock && uwmp_clock_now(clock) >= deadline_ns) { /* one read a row */
            out->cut_by_deadline = true;
            break;
        }
        for (int32_t u = 0; u < pl->nu; u++) {
            const double f = uwmp_plane_cost(pl, u, v);
            if (f < INFINITY)
                offer(out, (uint32_t)u | ((uint32_t)v << pl->bits_u), f);
        }
        evaluations += pl->nu;
    }
    out->evaluations = evaluations;
}

void uwmp_plane_exact(const uwmp_plane_t *pl, uwmp_plane_result_t *out)
{
    uwmp_plane_exact_until(pl, NULL, 0, out);
}
