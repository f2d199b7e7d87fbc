/* The per-plane GA: operators, selection, stop rule, feasibility, ranking,
 * determinism, deadline. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "support/uwmp_test.h"
#include "uwmp/ga.h"

static uwmp_workspace_t ws;
static uwmp_scene_t scene;
static uwmp_ga_work_t work;

/* A 2 m x 1.4 m plane (Table I's grid) with one obstacle box. */
static void table_grid(void)
{
    uwmp_scene_default(&scene);
    const double lo[3] = {-1000, -1000, -200}, hi[3] = {1000, 1000, 1200};
    memcpy(scene.bounds_min_mm, lo, sizeof lo);
    memcpy(scene.bounds_max_mm, hi, sizeof hi);
    scene.num_boxes = 1;
    const uwmp_box_t b = {{330, -480, 440}, {370, -450, 460}};
    scene.boxes[0] = b;
    uwmp_fault_t f;
    assert_int_equal(uwmp_ws_build(&ws, &scene, NULL, &f), UWMP_OK);
}

static void plane_at(uwmp_plane_t *pl, int32_t y)
{
    const int32_t prev[3] = {40, y + 1, 60};
    const double goal[3] = {255, -795, 155};
    const double alpha[3] = {1, 1, 1};
    uwmp_plane_init(pl, &ws, 1, y, prev, goal, alpha, 50.0);
}

static void test_crossover_keeps_bits_outside_the_cut(void **state)
{
    (void)state;
    uwmp_rng_t rng;
    uwmp_rng_seed(&rng, 1);
    for (int t = 0; t < 10000; t++) {
        const uint32_t a = (uint32_t)uwmp_rng_next(&rng), b = (uint32_t)uwmp_rng_next(&rng);
        int c1 = (int)uwmp_rng_below(&rng, 25), c2 = (int)uwmp_rng_below(&rng, 25);
        if (c1 > c2) {
            const int x = c1;
            c1 = c2;
            c2 = x;
        }
        uint32_t ca, cb;
        uwmp_ga_crossover(a, b, c1, c2, &ca, &cb);
        for (int bit = 0; bit < 32; bit++) {
            const uint32_t m = 1u << bit;
            const bool inside = bit >= c1 && bit < c2;
            assert_int_equal(ca & m, (inside ? b : a) & m);
            assert_int_equal(cb & m, (inside ? a : b) & m);
        }
    }
}

/* Flips per bit: binomial(N, pm); allow 5 sd, and every bit position gets
 * its share. */
static void test_mutation_rate(void **state)
{
    (void)state;
    enum { N = 20000, BITS = 15 };
    static uint32_t g[N];
    uwmp_rng_t rng;
    uwmp_rng_seed(&rng, 2);
    const double pm = 0.02;
    memset(g, 0, sizeof g);
    const int64_t flips = uwmp_ga_mutate(g, N, BITS, pm, &rng);
    const double n = (double)N * BITS, mean = n * pm, sd = sqrt(n * pm * (1 - pm));
    assert_true(fabs((double)flips - mean) < 5 * sd);
    long per_bit[BITS] = {0}, counted = 0;
    for (int i = 0; i < N; i++) {
        assert_true(g[i] < (1u << BITS)); /* only the genotype's bits */
        for (int b = 0; b < BITS; b++)
            if (g[i] >> b & 1u) {
                per_bit[b]++;
                counted++;
            }
    }
    assert_int_equal(counted, flips); /* each flip hit a distinct bit here */
    const double bm = N * pm, bsd = sqrt(N * pm * (1 - pm));
    for (int b = 0; b < BITS; b++)
        assert_true(fabs(per_bit[b] - bm) < 5 * bsd);
    memset(g, 0, sizeof g);
    assert_int_equal(uwmp_ga_mutate(g, N, BITS, 0.0, &rng), 0);
    assert_int_equal(uwmp_ga_mutate(g, 10, BITS, 1.0, &rng), 10 * BITS);
    assert_int_equal(g[3], (1u << BITS) - 1);
}

static void test_weights_favour_small_cost(void **state)
{
    (void)state;
    const double cost[6] = {300, 100, INFINITY, 200, 100, 400};
    double w[6];
    const double total = uwmp_ga_weights(cost, 6, w);
    assert_double_equal(w[2], 0.0, 0);
    assert_true(w[1] > w[3] && w[3] > w[0] && w[0] > w[5] && w[5] > 0.0);
    assert_double_equal(w[1], w[4], 0);
    assert_double_equal(total, w[0] + w[1] + w[3] + w[4] + w[5], 1e-9);
    const double none[3] = {INFINITY, INFINITY, INFINITY};
    assert_double_equal(uwmp_ga_weights(none, 3, w), 3.0, 0);
    assert_double_equal(w[0], 1.0, 0);
}

/* Spins land in each sector in proportion to its weight (4 sd). */
static void test_roulette_proportions(void **state)
{
    (void)state;
    static uwmp_roulette_t wheel;
    uwmp_rng_t rng;
    uwmp_rng_seed(&rng, 3);
    enum { N = 60 };
    double w[N], total = 0;
    for (int i = 0; i < N; i++)
        total += w[i] = i % 7 == 3 ? 0.0 : (i % 5 == 0 ? 10.0 : 1.0 + i);
    uwmp_roulette_build(&wheel, w, N, total);
    static long count[N];
    memset(count, 0, sizeof count);
    const long spins = 600000;
    for (long s = 0; s < spins; s++)
        count[uwmp_roulette_spin(&wheel, N, &rng)]++;
    for (int i = 0; i < N; i++) {
        const double p = w[i] / total, e = spins * p, sd = sqrt(spins * p * (1 - p));
        if (w[i] == 0.0)
            assert_int_equal(count[i], 0);
        else if (fabs(count[i] - e) > 4 * sd + 1)
            fail_msg("sector %d: %ld spins, expected %.0f +- %.0f", i, count[i], e, 4 * sd);
    }
}

static void test_infeasible_genotypes(void **state)
{
    (void)state;
    table_grid();
    uwmp_plane_t pl;
    plane_at(&pl, -47); /* through the obstacle */
    assert_int_equal(pl.nu, 200);
    assert_int_equal(pl.nv, 140);
    assert_int_equal(pl.bits_u, 8);
    assert_int_equal(pl.bits_v, 8);
    /* Beyond the plane (u 200..255 decode but are outside). */
    assert_true(isinf(uwmp_plane_cost(&pl, 200, 10)));
    assert_true(isinf(uwmp_plane_cost(&pl, 10, 140)));
    /* On the obstacle: cube (34, -47, 44) is local (134, 64). */
    assert_true(isinf(uwmp_plane_cost(&pl, 134, 64)));
    /* 45 mm above it: too near for 50 mm; 55 mm: feasible. */
    assert_true(isinf(uwmp_plane_cost(&pl, 134, 70)));    /* z 50 (v 70): 4.5 cubes = 45 mm */
    assert_true(isfinite(uwmp_plane_cost(&pl, 134, 71))); /* z 51: 55 mm */
    /* The value itself is eq. (1) with f2 = 0 far from obstacles. */
    const double f = uwmp_plane_cost(&pl, 0, 0); /* cube (-100, -47, -20) */
    const double c[3] = {-995, -465, -195}, g[3] = {255, -795, 155}, p[3] = {405, -455, 605};
    const double f1 = sqrt(pow(c[0] - g[0], 2) + pow(c[1] - g[1], 2) + pow(c[2] - g[2], 2));
    const double f3 = sqrt(pow(c[0] - p[0], 2) + pow(c[1] - p[1], 2) + pow(c[2] - p[2], 2));
    assert_double_equal(f, f1 + f3, 1e-9);
}

static void check_ranking(const uwmp_plane_t *pl, const uwmp_plane_result_t *r)
{
    assert_true(r->num > 0 && r->num <= UWMP_MAX_ALTERNATIVES);
    for (int32_t i = 0; i < r->num; i++) {
        const uint32_t mask = (1u << pl->bits_u) - 1u;
        const double f = uwmp_plane_cost(pl, (int32_t)(r->ranked[i].key & mask),
                                         (int32_t)(r->ranked[i].key >> pl->bits_u));
        assert_true(isfinite(f));
        assert_double_equal(f, r->ranked[i].cost, 0);
        if (i > 0)
            assert_true(r->ranked[i - 1].cost <= r->ranked[i].cost);
        for (int32_t j = 0; j < i; j++)
            assert_int_not_equal(r->ranked[i].key, r->ranked[j].key);
    }
}

/* The exact scan's ranking is the K smallest F of the plane, by brute force. */
static void test_exact_ranking_is_the_true_minimum(void **state)
{
    (void)state;
    table_grid();
    uwmp_plane_t pl;
    plane_at(&pl, -47);
    uwmp_plane_result_t r;
    uwmp_plane_exact(&pl, &r);
    check_ranking(&pl, &r);
    assert_int_equal(r.num, UWMP_MAX_ALTERNATIVES);
    long below = 0;
    for (int32_t v = 0; v < pl.nv; v++)
        for (int32_t u = 0; u < pl.nu; u++) {
            const double f = uwmp_plane_cost(&pl, u, v);
            assert_true(f >= r.ranked[0].cost);
            below += f < r.ranked[UWMP_MAX_ALTERNATIVES - 1].cost;
        }
    assert_true(below <= UWMP_MAX_ALTERNATIVES - 1);
}

static void run(uwmp_plane_t *pl, uwmp_settings_t *s, uint64_t seed, uwmp_plane_result_t *r)
{
    uwmp_rng_t rng;
    uwmp_rng_seed(&rng, seed);
    uwmp_ga_run(pl, s, &rng, NULL, 0, &work, r);
}

static void test_ga_ranking_determinism_and_quality(void **state)
{
    (void)state;
    table_grid();
    uwmp_plane_t pl;
    plane_at(&pl, -47);
    uwmp_settings_t s;
    uwmp_settings_default(&s);
    uwmp_plane_result_t a, b, ex;
    run(&pl, &s, 7, &a);
    run(&pl, &s, 7, &b);
    assert_memory_equal(&a, &b, sizeof a);
    check_ranking(&pl, &a);
    uwmp_plane_exact(&pl, &ex);
    assert_true(a.ranked[0].cost <= ex.ranked[0].cost * 1.02); /* tuned: within 2 % */
    /* The paper's GA also ranks only feasible, distinct cubes. */
    uwmp_ga_options_paper(&s.ga);
    run(&pl, &s, 7, &a);
    check_ranking(&pl, &a);
    assert_int_equal(a.generations, s.generations); /* no early stop in paper mode */
}

static void test_stop_rule(void **state)
{
    (void)state;
    table_grid();
    uwmp_plane_t pl;
    plane_at(&pl, -60);
    uwmp_settings_t s;
    uwmp_settings_default(&s);
    uwmp_ga_options_paper(&s.ga);
    uwmp_plane_result_t r;
    s.generations = 17;
    run(&pl, &s, 1, &r);
    assert_int_equal(r.generations, 17); /* the cap */
    s.fitness_stop = 1e9;                /* any feasible mean is below it */
    run(&pl, &s, 1, &r);
    assert_int_equal(r.generations, 0);
    s.fitness_stop = 0;
    s.ga.stall_generations = 3;
    s.generations = 1000;
    run(&pl, &s, 1, &r);
    assert_true(r.generations < 1000);
}

/* A fake clock: each reading advances one millisecond. */
static int64_t fake_now(void *ctx)
{
    int64_t *t = ctx;
    return *t += 1000000;
}

static void test_deadline_cuts_generations(void **state)
{
    (void)state;
    table_grid();
    uwmp_plane_t pl;
    plane_at(&pl, -60);
    uwmp_settings_t s;
    uwmp_settings_default(&s);
    uwmp_ga_options_paper(&s.ga);
    int64_t t = 0;
    const uwmp_clock_t clock = {fake_now, &t};
    uwmp_rng_t rng;
    uwmp_rng_seed(&rng, 1);
    uwmp_plane_result_t r;
    uwmp_ga_run(&pl, &s, &rng, &clock, 5500000, &work, &r); /* 5.5 ms */
    assert_true(r.cut_by_deadline);
    assert_int_equal(r.generations, 5); /* readings at 1..5 ms pass, the 6 ms one stops */
    assert_true(r.num > 0);             /* it still returns what it found */
}

/* A plane with nothing feasible: the paper's GA finds nothing; the rescue
 * scan confirms there is nothing. */
static void test_nothing_feasible(void **state)
{
    (void)state;
    uwmp_scene_default(&scene);
    const double lo[3] = {-500, -500, -500}, hi[3] = {500, 500, 500};
    memcpy(scene.bounds_min_mm, lo, sizeof lo);
    memcpy(scene.bounds_max_mm, hi, sizeof hi);
    scene.num_boxes = 1;
    const uwmp_box_t wall = {{-500, 0, -500}, {500, 10, 500}};
    scene.boxes[0] = wall;
    uwmp_fault_t f;
    assert_int_equal(uwmp_ws_build(&ws, &scene, NULL, &f), UWMP_OK);
    uwmp_plane_t pl;
    const int32_t prev[3] = {0, 5, 0};
    const double goal[3] = {0, -400, 0}, alpha[3] = {1, 1, 1};
    uwmp_plane_init(&pl, &ws, 1, 2, prev, goal, alpha, 50.0); /* y 20..30 mm: 15 mm from the wall */
    uwmp_settings_t s;
    uwmp_settings_default(&s);
    uwmp_plane_result_t r;
    run(&pl, &s, 1, &r);
    assert_int_equal(r.num, 0);
    assert_false(r.rescued);
}

/* The run's two-point crossover, seen from outside: with crossover_p 1 and
 * mutation_p 0, one generation turns each consecutive pair of selected
 * parents (work.parent, into the first population work.genome[0]) into the
 * children work.genome[1]. Both cut points are drawn uniformly from
 * 1..bits-1 (ga.c: 16 bits of one draw each) and bits [lower cut, upper
 * cut) are exchanged (uwmp_ga_crossover, ga.h), so
 *   - every child bit comes from one of its two parents, the pair swapping
 *     the same positions, and between identical parents nothing changes;
 *   - the exchanged bits lie in one contiguous run;
 *   - the lowest and the highest bit of the genotype (0 and bits-1) are
 *     never exchanged: no cut point lies outside 1..bits-1;
 *   - bit j is exchanged, where the parents differ, with probability
 *     1 - ((n-j)/n)^2 - (j/n)^2, n = bits - 1 (both cuts on one side of j
 *     leave it).
 * Fails if a cut point can reach bits or beyond (bit bits-1 then moves), if
 * the cuts are not uniform over 1..bits-1, or if crossover mixes in bits
 * of neither parent. */
static void test_run_crossover_cuts_lie_inside_the_genotype(void **state)
{
    (void)state;
    /* A 2560 mm square plane of 256 x 256 cubes, no obstacle: every
     * genotype is feasible, so selected parents vary in every bit. */
    uwmp_scene_default(&scene);
    const double lo[3] = {0, 0, 0}, hi[3] = {2560, 100, 2560};
    memcpy(scene.bounds_min_mm, lo, sizeof lo);
    memcpy(scene.bounds_max_mm, hi, sizeof hi);
    scene.num_boxes = 0;
    uwmp_fault_t f;
    assert_int_equal(uwmp_ws_build(&ws, &scene, NULL, &f), UWMP_OK);
    uwmp_plane_t pl;
    const int32_t prev[3] = {128, 4, 128};
    const double goal[3] = {1280, 95, 1280}, alpha[3] = {1, 1, 1};
    uwmp_plane_init(&pl, &ws, 1, 5, prev, goal, alpha, 50.0);
    const int bits = pl.bits_u + pl.bits_v;
    assert_int_equal(bits, 16);
    uwmp_settings_t s;
    uwmp_settings_default(&s);
    uwmp_ga_options_paper(&s.ga);
    s.population = 600;
    s.generations = 1;
    s.crossover_p = 1.0;
    s.mutation_p = 0.0;
    s.fitness_stop = 0.0;
    long differ[32] = {0}, swapped[32] = {0}, pairs = 0;
    for (uint64_t seed = 1; seed <= 10; seed++) {
        uwmp_plane_result_t r;
        run(&pl, &s, seed, &r);
        assert_int_equal(r.generations, 1);
        for (int32_t i = 0; i + 1 < s.population; i += 2) {
            const int32_t ia = work.parent[i], ib = work.parent[i + 1];
            assert_true(ia >= 0 && ia < s.population && ib >= 0 && ib < s.population);
            const uint32_t pa = work.genome[0][ia], pb = work.genome[0][ib];
            const uint32_t ca = work.genome[1][i], cb = work.genome[1][i + 1];
            const uint32_t x = ca ^ pa, d = pa ^ pb;
            assert_int_equal(x, cb ^ pb); /* the pair exchanged the same bits */
            assert_int_equal(x & ~d, 0);  /* only where the parents differ */
            if (pa == pb)
                assert_true(ca == pa && cb == pb);
            if (x & 1u)
                fail_msg("seed %llu pair %d: bit 0 exchanged (%#x, %#x -> %#x)",
                         (unsigned long long)seed, (int)i, (unsigned)pa, (unsigned)pb, (unsigned)ca);
            if (x >> (bits - 1))
                fail_msg("seed %llu pair %d: bit %d exchanged (%#x, %#x -> %#x): a cut point beyond "
                         "bits-1",
                         (unsigned long long)seed, (int)i, bits - 1, (unsigned)pa, (unsigned)pb,
                         (unsigned)ca);
            if (x) { /* one contiguous run: every differing bit between its ends moved */
                int first = 0, last = 31;
                while (!(x >> first & 1u))
                    first++;
                while (!(x >> last & 1u))
                    last--;
                const uint32_t run_mask = (last == 31 ? 0xffffffffu : (1u << (last + 1)) - 1u) &
                                          ~((1u << first) - 1u);
                assert_int_equal(x, d & run_mask);
            }
            for (int j = 0; j < bits; j++)
                if (d >> j & 1u) {
                    differ[j]++;
                    swapped[j] += x >> j & 1u;
                }
            pairs++;
        }
    }
    assert_int_equal(pairs, 10 * 300);
    const double n = bits - 1;
    for (int j = 0; j < bits; j++) {
        const double p = 1.0 - pow((n - j) / n, 2) - pow(j / n, 2);
        const double e = differ[j] * p, sd = sqrt(differ[j] * p * (1 - p));
        assert_true(differ[j] > 500); /* every position was put to the test */
        if (fabs(swapped[j] - e) > 5 * sd + 1)
            fail_msg("bit %d: exchanged %ld of %ld times, expected %.0f +- %.0f", j, swapped[j],
                     differ[j], e, 5 * sd);
    }
}

/* Elitism (ga.h): the best individual survives each generation, in slot
 * 0, copied from the best of the population before. After one generation
 * the work holds both populations: work.cost[0] the first one's F, and
 * child 0 must be a copy (work.parent[0]) of a minimum of it. Fails if
 * slot 0 is taken from anything but a best individual. */
static void test_elitism_keeps_the_best_in_slot_0(void **state)
{
    (void)state;
    table_grid();
    uwmp_plane_t pl;
    plane_at(&pl, -47);
    uwmp_settings_t s;
    uwmp_settings_default(&s);
    s.generations = 1;
    s.population = 60;
    assert_true(s.ga.elitism);
    for (uint64_t seed = 1; seed <= 20; seed++) {
        uwmp_plane_result_t r;
        run(&pl, &s, seed, &r);
        assert_int_equal(r.generations, 1);
        double best = INFINITY;
        for (int32_t i = 0; i < s.population; i++)
            best = work.cost[0][i] < best ? work.cost[0][i] : best;
        const int32_t e = work.parent[0];
        assert_true(e >= 0 && e < s.population);
        assert_double_equal(work.cost[0][e], best, 0);
        assert_int_equal(work.genome[1][0], work.genome[0][e]);
    }
}

/* A 300 mm cube of 10 mm cubes (30 x 30 planes, within the refine's 64
 * steps of any cube), with one obstacle box when `box`. */
static void small_grid(bool box)
{
    uwmp_scene_default(&scene);
    for (int a = 0; a < 3; a++) {
        scene.bounds_min_mm[a] = 0;
        scene.bounds_max_mm[a] = 300;
    }
    scene.num_boxes = 0;
    if (box)
        scene.boxes[scene.num_boxes++] = (uwmp_box_t){{120, 0, 140}, {170, 300, 190}};
    uwmp_fault_t f;
    assert_int_equal(uwmp_ws_build(&ws, &scene, NULL, &f), UWMP_OK);
}

/* True when no in-plane neighbour of the result's best cube has a smaller F. */
static bool best_is_local_minimum(const uwmp_plane_t *pl, const uwmp_plane_result_t *r, char *why,
                                  size_t size)
{
    const uint32_t mask = (1u << pl->bits_u) - 1u;
    const int32_t u = (int32_t)(r->ranked[0].key & mask), v = (int32_t)(r->ranked[0].key >> pl->bits_u);
    for (int dv = -1; dv <= 1; dv++)
        for (int du = -1; du <= 1; du++) {
            const double f = uwmp_plane_cost(pl, u + du, v + dv);
            if ((du || dv) && f < r->ranked[0].cost) {
                snprintf(why, size, "best (%d, %d) F %.6f, neighbour (%d, %d) F %.6f", (int)u, (int)v,
                         r->ranked[0].cost, (int)(u + du), (int)(v + dv), f);
                return false;
            }
        }
    return true;
}

/* The refine option hill-climbs the GA's best over its 8 in-plane
 * neighbours until none is better (ga.h): the result's best cube is then a
 * local minimum of F. A tiny GA (population 2, one generation) leaves that
 * climb most of the way to go. Planes: the minimum pulled against the low-u
 * edge (goal beyond it, previous cube on it), against the high-u edge, and
 * random goals and previous cubes, with and without an obstacle. Fails if
 * the climb stops while a neighbour is still better (e.g. as soon as it
 * reaches u = 1, or after a step towards +u). Without refine the
 * same runs mostly end off a local minimum: the climb is what is tested. */
static void test_refine_ends_at_a_local_minimum(void **state)
{
    (void)state;
    uwmp_settings_t s;
    uwmp_settings_default(&s);
    s.population = 2;
    s.generations = 1;
    s.ga.seed_near_fraction = 0.0;
    const double alpha[3] = {1, 1, 1};
    uwmp_rng_t pick;
    uwmp_rng_seed(&pick, 99);
    int runs = 0, off_minimum_without_refine = 0;
    for (int k = 0; k < 240; k++) {
        small_grid(k % 2 == 1);
        int32_t prev[3];
        double goal[3];
        const int32_t y = 3 + (int32_t)uwmp_rng_below(&pick, 24);
        prev[1] = y - 1;
        if (k < 40) { /* the low-u (x) edge: goal beyond it, previous cube on it */
            prev[0] = 0;
            goal[0] = -100.0 - 3.7 * (k % 5);
        } else if (k < 80) { /* the high-u edge */
            prev[0] = 29;
            goal[0] = 400.0 + 3.7 * (k % 5);
        } else {
            prev[0] = (int32_t)uwmp_rng_below(&pick, 30);
            goal[0] = -150.0 + 600.0 * uwmp_rng_uniform(&pick);
        }
        prev[2] = (int32_t)uwmp_rng_below(&pick, 30);
        goal[1] = 300.0 * uwmp_rng_uniform(&pick);
        goal[2] = -150.0 + 600.0 * uwmp_rng_uniform(&pick);
        if (k % 2 == 1 && prev[0] >= 12 && prev[0] <= 16 && prev[2] >= 14 && prev[2] <= 18)
            prev[2] = 25; /* the previous cube off the box */
        uwmp_plane_t pl;
        uwmp_plane_init(&pl, &ws, 1, y, prev, goal, alpha, 10.0);
        assert_int_equal(pl.nu, 30);
        assert_int_equal(pl.nv, 30);
        uwmp_plane_result_t r;
        char why[160];
        s.ga.refine = true;
        run(&pl, &s, 1000 + (uint64_t)k, &r);
        assert_true(r.num > 0);
        if (!best_is_local_minimum(&pl, &r, why, sizeof why))
            fail_msg("plane %d (y %d, prev %d %d, goal %.1f %.1f): %s", k, (int)y, (int)prev[0],
                     (int)prev[2], goal[0], goal[2], why);
        runs++;
        s.ga.refine = false;
        run(&pl, &s, 1000 + (uint64_t)k, &r);
        if (r.num > 0 && !best_is_local_minimum(&pl, &r, why, sizeof why))
            off_minimum_without_refine++;
    }
    assert_int_equal(runs, 240);
    assert_true(off_minimum_without_refine > runs / 2);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_crossover_keeps_bits_outside_the_cut),
        cmocka_unit_test(test_mutation_rate),
        cmocka_unit_test(test_weights_favour_small_cost),
        cmocka_unit_test(test_roulette_proportions),
        cmocka_unit_test(test_infeasible_genotypes),
        cmocka_unit_test(test_exact_ranking_is_the_true_minimum),
        cmocka_unit_test(test_ga_ranking_determinism_and_quality),
        cmocka_unit_test(test_stop_rule),
        cmocka_unit_test(test_deadline_cuts_generations),
        cmocka_unit_test(test_nothing_feasible),
        cmocka_unit_test(test_run_crossover_cuts_lie_inside_the_genotype),
        cmocka_unit_test(test_elitism_keeps_the_best_in_slot_0),
        cmocka_unit_test(test_refine_ends_at_a_local_minimum),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
