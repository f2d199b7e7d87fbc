/* The per-plane GA: operators, selection, stop rule, feasibility, ranking,
 * determinism, deadline. */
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
    assert_true(isinf(uwmp_plane_cost(&pl, 134, 70))); /* z 50 (v 70): 4.5 cubes = 45 mm */
    assert_true(isfinite(uwmp_plane_cost(&pl, 134, 71)));      /* z 51: 55 mm */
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
        const double f = uwmp_plane_cost(pl, (int32_t)(r->ranked[i].key & mask), (int32_t)(r->ranked[i].key >> pl->bits_u));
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
    s.fitness_stop = 1e9; /* any feasible mean is below it */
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
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
