/* The tip path: Table I end to end with an independent clearance check,
 * determinism, dead ends, blocked ends, the deadline, the axis, fallbacks,
 * and the exact segment checks. */
#include <stdlib.h>
#include <string.h>

#include "support/uwmp_test.h"
#include "uwmp/path.h"
#include "uwmp/rng.h"
#include "uwmp/problem_io.h"

static uwmp_problem_t problem;
static uwmp_workspace_t ws;
static uwmp_path_t path, path2;
static uwmp_guide_queue_t queue; /* the guides' build scratch, shared (one build at a time) */

static void load_table1(void)
{
    uwmp_parse_error_t err;
    assert_int_equal(uwmp_problem_load("tools/scenes/table1.problem", &problem, &err), 0);
    uwmp_fault_t f;
    assert_int_equal(uwmp_ws_build(&ws, &problem.scene, NULL, &f), UWMP_OK);
}

/* Independent of path.c: squared distance from a segment to a box by
 * ternary search on the convex function of t. */
static double seg_box_d2_ternary(const double p0[3], const double p1[3], const double lo[3],
                                 const double hi[3])
{
    double a = 0, b = 1;
    for (int it = 0; it < 200; it++) {
        const double m1 = a + (b - a) / 3, m2 = b - (b - a) / 3;
        double f[2];
        for (int k = 0; k < 2; k++) {
            const double t = k ? m2 : m1;
            double s = 0;
            for (int ax = 0; ax < 3; ax++) {
                const double x = p0[ax] + t * (p1[ax] - p0[ax]);
                const double g = x < lo[ax] ? lo[ax] - x : (x > hi[ax] ? x - hi[ax] : 0);
                s += g * g;
            }
            f[k] = s;
        }
        if (f[0] < f[1])
            b = m2;
        else
            a = m1;
    }
    const double t = 0.5 * (a + b);
    double s = 0;
    for (int ax = 0; ax < 3; ax++) {
        const double x = p0[ax] + t * (p1[ax] - p0[ax]);
        const double g = x < lo[ax] ? lo[ax] - x : (x > hi[ax] ? x - hi[ax] : 0);
        s += g * g;
    }
    return s;
}

/* Smallest distance from segment p0-p1 to any obstacle cube, brute force
 * over every obstacle cube of the workspace. */
static double seg_obstacle_distance(const double p0[3], const double p1[3])
{
    double best = 1e300;
    for (int32_t k = 0; k < ws.num_cubes; k++) {
        int32_t o[3];
        uwmp_ws_field_cube(&ws, ws.cubes[k], o);
        const double lo[3] = {o[0] * ws.cube_mm, o[1] * ws.cube_mm, o[2] * ws.cube_mm};
        const double hi[3] = {lo[0] + ws.cube_mm, lo[1] + ws.cube_mm, lo[2] + ws.cube_mm};
        const double d2 = seg_box_d2_ternary(p0, p1, lo, hi);
        best = d2 < best ? d2 : best;
    }
    return sqrt(best);
}

static void check_path_clear(const uwmp_path_t *p, double clearance)
{
    for (int32_t i = 0; i + 1 < p->depth; i++) {
        double a[3], b[3];
        uwmp_ws_cube_centre_mm(&ws, p->cube[i], a);
        uwmp_ws_cube_centre_mm(&ws, p->cube[i + 1], b);
        const double d = seg_obstacle_distance(a, b);
        if (d < clearance - 1e-6)
            fail_msg("segment %d-%d comes within %.3f mm of an obstacle", i, i + 1, d);
    }
}

static void test_table1_avoids_both_domains(void **state)
{
    (void)state;
    load_table1();
    const uwmp_status_t st = uwmp_path_plan(&path, &ws, &problem.request, NULL);
    if (st != UWMP_STATUS_OK)
        fail_msg("%s: %s", uwmp_status_name(st), path.message);
    assert_int_equal(path.axis, 1);
    assert_int_equal(path.num_points, 51);
    assert_int_equal(path.depth, 51);
    const int32_t start[3] = {40, -30, 60}, goal[3] = {25, -80, 15};
    assert_memory_equal(path.cube[0], start, sizeof start);
    assert_memory_equal(path.cube[50], goal, sizeof goal);
    for (int32_t i = 0; i < path.depth; i++)
        assert_int_equal(path.cube[i][1], -30 - i); /* one plane per point, along Y */
    check_path_clear(&path, problem.request.settings.clearance_min_mm);
    assert_int_equal(ws.num_domains, 2);
    /* Without obstacles the path is a straight line; with them it bends:
     * some point must lie off the start-goal line by more than a cube. */
    double off = 0;
    for (int32_t i = 0; i < path.depth; i++) {
        const double t = i / 50.0;
        const double x = 40 + t * (25 - 40), z = 60 + t * (15 - 60);
        const double d = hypot(path.cube[i][0] - x, path.cube[i][2] - z);
        off = d > off ? d : off;
    }
    assert_true(off > 1.5);
}

static void test_same_seed_same_path(void **state)
{
    (void)state;
    load_table1();
    problem.request.deadline_us = 10000000; /* never cut */
    assert_int_equal(uwmp_path_plan(&path, &ws, &problem.request, NULL), UWMP_STATUS_OK);
    assert_int_equal(uwmp_path_plan(&path2, &ws, &problem.request, NULL), UWMP_STATUS_OK);
    assert_int_equal(path.planes_cut, 0);
    assert_int_equal(path.depth, path2.depth);
    assert_memory_equal(path.cube, path2.cube, (size_t)path.depth * sizeof path.cube[0]);
    assert_memory_equal(path.cost, path2.cost, (size_t)path.depth * sizeof path.cost[0]);
    assert_int_equal(path.evaluations_total, path2.evaluations_total);
}

static void test_exact_mode(void **state)
{
    (void)state;
    load_table1();
    problem.request.settings.path_mode = UWMP_PATH_EXACT;
    problem.request.deadline_us = 10000000;
    assert_int_equal(uwmp_path_plan(&path, &ws, &problem.request, NULL), UWMP_STATUS_OK);
    check_path_clear(&path, problem.request.settings.clearance_min_mm);
    assert_int_equal(path.generations_total, 0);
}

static void small_world(void)
{
    uwmp_scene_default(&problem.scene);
    const double lo[3] = {-500, -500, -500}, hi[3] = {500, 500, 500};
    memcpy(problem.scene.bounds_min_mm, lo, sizeof lo);
    memcpy(problem.scene.bounds_max_mm, hi, sizeof hi);
    uwmp_request_default(&problem.request);
    const double s[3] = {5, 305, 5}, g[3] = {5, -295, 5};
    memcpy(problem.request.start_mm, s, sizeof s);
    memcpy(problem.request.goal_mm, g, sizeof g);
    problem.request.deadline_us = 10000000;
}

static void build(void)
{
    uwmp_fault_t f;
    assert_int_equal(uwmp_ws_build(&ws, &problem.scene, NULL, &f), UWMP_OK);
}

static void test_wall_across_a_plane_is_no_path(void **state)
{
    (void)state;
    small_world();
    problem.scene.num_boxes = 1;
    const uwmp_box_t wall = {{-500, 0, -500}, {500, 10, 500}};
    problem.scene.boxes[0] = wall;
    build();
    const uwmp_status_t st = uwmp_path_plan(&path, &ws, &problem.request, NULL);
    assert_int_equal(st, UWMP_STATUS_NO_PATH);
    assert_true(strlen(path.message) > 0);
    /* The same wall with a wide window: a path, through the window. */
    problem.scene.num_boxes = 4;
    const uwmp_box_t parts[4] = {{{-500, 0, -500}, {-150, 10, 500}},
                                 {{150, 0, -500}, {500, 10, 500}},
                                 {{-150, 0, -500}, {150, 10, -150}},
                                 {{-150, 0, 150}, {150, 10, 500}}};
    memcpy(problem.scene.boxes, parts, sizeof parts);
    build();
    assert_int_equal(uwmp_path_plan(&path, &ws, &problem.request, NULL), UWMP_STATUS_OK);
    check_path_clear(&path, 50.0);
}

static void test_blocked_ends(void **state)
{
    (void)state;
    small_world();
    problem.scene.num_cubes = 1;
    problem.scene.cubes[0][0] = 0;
    problem.scene.cubes[0][1] = 30; /* the start cube itself */
    problem.scene.cubes[0][2] = 0;
    build();
    assert_int_equal(uwmp_path_plan(&path, &ws, &problem.request, NULL), UWMP_STATUS_START_BLOCKED);
    problem.scene.cubes[0][1] = -27; /* 25 mm from the goal cube's centre */
    build();
    assert_int_equal(uwmp_path_plan(&path, &ws, &problem.request, NULL), UWMP_STATUS_GOAL_BLOCKED);
    assert_non_null(strstr(path.message, "clearance_min_mm"));
    problem.scene.cubes[0][1] = -22; /* 65 mm: free */
    build();
    assert_int_equal(uwmp_path_plan(&path, &ws, &problem.request, NULL), UWMP_STATUS_OK);
}

static int64_t fake_now(void *ctx)
{
    int64_t *t = ctx;
    return *t += 1000000; /* 1 ms a reading */
}

static void test_deadline_with_fake_clock(void **state)
{
    (void)state;
    load_table1();
    problem.request.deadline_us = 20000; /* 20 readings */
    int64_t t = 0;
    const uwmp_clock_t clock = {fake_now, &t};
    assert_int_equal(uwmp_path_plan(&path, &ws, &problem.request, &clock), UWMP_STATUS_DEADLINE);
    assert_true(path.depth < path.num_points);
    assert_true(path.planes_cut > 0);
    /* A generous deadline on the same fake clock completes. */
    t = 0;
    problem.request.deadline_us = 100000000;
    assert_int_equal(uwmp_path_plan(&path, &ws, &problem.request, &clock), UWMP_STATUS_OK);
}

static void test_auto_axis_and_same_plane(void **state)
{
    (void)state;
    small_world();
    const double s[3] = {-405, 5, 5}, g[3] = {395, 55, -45};
    memcpy(problem.request.start_mm, s, sizeof s);
    memcpy(problem.request.goal_mm, g, sizeof g);
    problem.request.settings.sweep_axis = UWMP_SWEEP_AUTO;
    build();
    assert_int_equal(uwmp_path_plan(&path, &ws, &problem.request, NULL), UWMP_STATUS_OK);
    assert_int_equal(path.axis, 0);
    assert_int_equal(path.num_points, 81);
    /* Start and goal in one Y plane: two points. */
    problem.request.settings.sweep_axis = UWMP_SWEEP_Y;
    problem.request.goal_mm[1] = 5;
    assert_int_equal(uwmp_path_plan(&path, &ws, &problem.request, NULL), UWMP_STATUS_OK);
    assert_int_equal(path.num_points, 2);
}

/* Fig. 10: the posture stage rejects a cube; the plane's next-best follows. */
static void test_reject_takes_the_next_best(void **state)
{
    (void)state;
    load_table1();
    problem.request.deadline_us = 10000000;
    assert_int_equal(uwmp_path_begin(&path, &ws, &problem.request, NULL), UWMP_STATUS_OK);
    for (int k = 0; k < 5; k++)
        assert_int_equal(uwmp_path_advance(&path), UWMP_STATUS_OK);
    const int32_t i = path.depth - 1;
    int32_t first[3];
    memcpy(first, path.cube[i], sizeof first);
    assert_int_equal(path.alt[i], 0);
    assert_int_equal(uwmp_path_reject_last(&path), UWMP_STATUS_OK);
    assert_int_equal(path.fallbacks, 1);
    assert_int_equal(uwmp_path_advance(&path), UWMP_STATUS_OK);
    assert_int_equal(path.depth - 1, i);
    assert_true(path.alt[i] >= 1);
    assert_memory_not_equal(path.cube[i], first, sizeof first);
    assert_true(path.cost[i] >= path.ranked[i].ranked[0].cost);
}

/* The exact segment-to-box distance against ternary search, and the
 * segment check against brute force. */
static void test_segment_checks(void **state)
{
    (void)state;
    uwmp_rng_t rng;
    uwmp_rng_seed(&rng, 4);
    for (int t = 0; t < 3000; t++) {
        double p0[3], p1[3], d[3], lo[3], hi[3];
        for (int a = 0; a < 3; a++) {
            p0[a] = -100 + 200 * uwmp_rng_uniform(&rng);
            p1[a] = uwmp_rng_below(&rng, 4) == 0 ? p0[a] : -100 + 200 * uwmp_rng_uniform(&rng);
            d[a] = p1[a] - p0[a];
            lo[a] = -50 + 80 * uwmp_rng_uniform(&rng);
            hi[a] = lo[a] + 40 * uwmp_rng_uniform(&rng);
        }
        assert_double_equal(uwmp_segment_box_distance2(p0, d, lo, hi),
                            seg_box_d2_ternary(p0, p1, lo, hi), 1e-6);
    }
    load_table1();
    long clear = 0, blocked = 0;
    for (int t = 0; t < 400; t++) {
        int32_t a[3], b[3];
        for (int k = 0; k < 3; k++) {
            const int32_t lo = k == 0 ? 20 : (k == 1 ? -70 : 20), n = k == 1 ? 35 : 30;
            a[k] = lo + (int32_t)uwmp_rng_below(&rng, (uint64_t)n);
            b[k] = a[k] + (int32_t)uwmp_rng_below(&rng, 9) - 4;
        }
        double pa[3], pb[3];
        uwmp_ws_cube_centre_mm(&ws, a, pa);
        uwmp_ws_cube_centre_mm(&ws, b, pb);
        const double dist = seg_obstacle_distance(pa, pb);
        if (fabs(dist - 50.0) < 1e-6)
            continue; /* on the threshold either answer is right */
        const bool ok = uwmp_segment_clear(&ws, a, b, 50.0);
        assert_int_equal(ok, dist >= 50.0);
        clear += ok;
        blocked += !ok;
    }
    assert_true(clear > 20 && blocked > 20); /* both outcomes exercised */
}

/* The ranking the arm-aware search uses (uwmp_path_rank_after): in exact
 * mode its first cube is the plane's exact minimum of F after the given
 * cube (checked against a scan of every cube of the plane here) with no GA
 * generation spent; in GA mode the GA runs (generations > 0), its first
 * cube is within 2 % of that minimum on 90 % of Table I's planes, and the same
 * (plane, previous cube) always gets the same ranking. Fails if the modes
 * are swapped or the per-pair seed is not a function of the pair. */
static void test_rank_after(void **state)
{
    (void)state;
    load_table1();
    problem.request.deadline_us = 10000000;
    for (int mode = 0; mode < 2; mode++) {
        problem.request.settings.path_mode = mode ? UWMP_PATH_EXACT : UWMP_PATH_GA;
        assert_int_equal(uwmp_path_begin(&path, &ws, &problem.request, NULL), UWMP_STATUS_OK);
        int32_t prev[3] = {40, -30, 60};
        int32_t planes = 0, within = 0;
        for (int32_t i = 1; i < path.num_points - 1; i++) {
            int32_t cubes[UWMP_MAX_ALTERNATIVES][3], again[UWMP_MAX_ALTERNATIVES][3];
            double costs[UWMP_MAX_ALTERNATIVES], costs2[UWMP_MAX_ALTERNATIVES];
            const int64_t g0 = path.generations_total;
            const int32_t n = uwmp_path_rank_after(&path, i, prev, cubes, costs, UWMP_MAX_ALTERNATIVES);
            assert_true(n >= 1);
            if (mode)
                assert_int_equal(path.generations_total, g0);
            else
                assert_true(path.generations_total > g0);
            /* the exact minimum of F over the plane after prev */
            uwmp_plane_t pl;
            uwmp_plane_init(&pl, &ws, path.axis, path.first_plane + i * path.step, prev,
                            problem.request.goal_mm, problem.request.settings.alpha, path.clearance_mm);
            double best = INFINITY;
            for (int32_t u = 0; u < pl.nu; u++)
                for (int32_t v = 0; v < pl.nv; v++)
                    best = fmin(best, uwmp_plane_cost(&pl, u, v));
            if (mode)
                assert_double_equal(costs[0], best, 1e-9);
            planes++;
            within += costs[0] <= best * 1.02 + 1e-9;
            for (int32_t a = 1; a < n; a++)
                assert_true(costs[a] >= costs[a - 1]);
            const int32_t n2 = uwmp_path_rank_after(&path, i, prev, again, costs2,
                                                    UWMP_MAX_ALTERNATIVES);
            assert_int_equal(n2, n);
            assert_memory_equal(again, cubes, sizeof cubes[0] * (size_t)n);
            memcpy(prev, cubes[0], sizeof prev);
        }
        assert_true(within >= 0.9 * planes); /* the tuned GA: 100 % measured (README) */
    }
}

/* A tip segment passing an obstacle cube's corner just inside the
 * clearance is blocked: many segments between cube centres around one
 * obstacle cube, the nearest point of the cube often a corner, each
 * compared with an independent exact distance. Fails if the prefilter that
 * skips far cubes uses too small a half-diagonal (the corners would be
 * missed). */
static void test_segment_corner_cases(void **state)
{
    (void)state;
    small_world();
    problem.scene.num_cubes = 1;
    problem.scene.cubes[0][0] = problem.scene.cubes[0][1] = problem.scene.cubes[0][2] = 0;
    build();
    uwmp_rng_t rng;
    uwmp_rng_seed(&rng, 33);
    int near = 0;
    for (int t = 0; t < 20000; t++) {
        int32_t a[3], b[3];
        for (int k = 0; k < 3; k++) {
            a[k] = -8 + (int32_t)uwmp_rng_below(&rng, 17);
            b[k] = -8 + (int32_t)uwmp_rng_below(&rng, 17);
        }
        if ((abs(a[0]) < 2 && abs(a[1]) < 2 && abs(a[2]) < 2) ||
            (abs(b[0]) < 2 && abs(b[1]) < 2 && abs(b[2]) < 2))
            continue;
        double pa[3], pb[3];
        uwmp_ws_cube_centre_mm(&ws, a, pa);
        uwmp_ws_cube_centre_mm(&ws, b, pb);
        const double dist = seg_obstacle_distance(pa, pb);
        const double clearance = 30.0;
        if (fabs(dist - clearance) < 1e-6)
            continue;
        near += dist < clearance && dist > clearance - 3.0;
        assert_int_equal(uwmp_segment_clear(&ws, a, b, clearance), dist >= clearance);
    }
    assert_true(near > 50);
    /* Segments along the cube diagonals pass exactly through grid corners,
     * where a point of a visited cube is a full half-diagonal from its
     * centre; obstacle cubes put so that such a corner is the nearest point,
     * just inside the clearance. */
    int corner = 0;
    for (int t = 0; t < 20000; t++) {
        problem.scene.num_cubes = 1;
        for (int k = 0; k < 3; k++)
            problem.scene.cubes[0][k] = -7 + (int32_t)uwmp_rng_below(&rng, 15);
        if (t % 400 == 0 || t == 0)
            build();
        else
            continue;
        for (int u = 0; u < 400; u++) {
            int32_t a[3], b[3];
            const int32_t n = 1 + (int32_t)uwmp_rng_below(&rng, 4);
            for (int k = 0; k < 3; k++) {
                a[k] = -4 + (int32_t)uwmp_rng_below(&rng, 9);
                b[k] = a[k] + (uwmp_rng_below(&rng, 2) ? n : -n);
            }
            double pa[3], pb[3];
            uwmp_ws_cube_centre_mm(&ws, a, pa);
            uwmp_ws_cube_centre_mm(&ws, b, pb);
            const double dist = seg_obstacle_distance(pa, pb);
            if (fabs(dist - 30.0) < 1e-6 || dist < 1e-9)
                continue;
            corner += dist < 30.0 && dist > 28.0;
            assert_int_equal(uwmp_segment_clear(&ws, a, b, 30.0), dist >= 30.0);
        }
    }
    assert_true(corner > 20);
}

int main(void)
{
    path.guide_queue = path2.guide_queue = &queue;
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_table1_avoids_both_domains),
        cmocka_unit_test(test_same_seed_same_path),
        cmocka_unit_test(test_exact_mode),
        cmocka_unit_test(test_wall_across_a_plane_is_no_path),
        cmocka_unit_test(test_blocked_ends),
        cmocka_unit_test(test_deadline_with_fake_clock),
        cmocka_unit_test(test_auto_axis_and_same_plane),
        cmocka_unit_test(test_reject_takes_the_next_best),
        cmocka_unit_test(test_segment_checks),
        cmocka_unit_test(test_rank_after),
        cmocka_unit_test(test_segment_corner_cases),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
