/* The coarse geodesic guide: free space against the straight line, a wall
 * with a window, a closed wall, the goal's cell, capacity, bad arguments,
 * the field-box shortcut, determinism. */
#include <stdlib.h>
#include <string.h>

#include "support/uwmp_test.h"
#include "support/scene_build.h"

#include "uwmp/guide.h"
#include "uwmp/problem_io.h"
#include "uwmp/rng.h"
#include "uwmp/workspace.h"

#define EXACT_TOL 1e-9      /* mm: the guide is the straight line here */
#define LATTICE_RATIO 1.128 /* a 26-connected path over the straight line, at most (guide.h) */
#define CLEARANCE 50.0      /* mm, the default clearance_min_mm */

static uwmp_scene_t scene;
static uwmp_workspace_t ws;
static uwmp_guide_t guide;
static uwmp_guide_queue_t queue;
static float excess_copy[UWMP_MAX_GUIDE_CELLS];
static uwmp_problem_t problem;

/* 10 mm cubes; x and z 0..800 mm (80 cubes), y 0..600 mm (60 cubes). */
static void box_scene(void)
{
    uwmp_scene_default(&scene);
    scene.cube_mm = 10.0;
    const double hi[3] = {800, 600, 800};
    for (int a = 0; a < 3; a++) {
        scene.bounds_min_mm[a] = 0;
        scene.bounds_max_mm[a] = hi[a];
    }
}

static void add_box(double x0, double y0, double z0, double x1, double y1, double z1)
{
    test_add_box(&scene, x0, y0, z0, x1, y1, z1);
}

/* A 20 mm wall across the X-Z plane at y 300..320 mm, with a square
 * window of edge w mm centred at (cx, cz) (w = 0: closed). */
static void add_wall(double cx, double cz, double w)
{
    const double y0 = 300, y1 = 320;
    if (w <= 0) {
        add_box(0, y0, 0, 800, y1, 800);
        return;
    }
    add_box(0, y0, 0, cx - w / 2, y1, 800);
    add_box(cx + w / 2, y0, 0, 800, y1, 800);
    add_box(cx - w / 2, y0, 0, cx + w / 2, y1, cz - w / 2);
    add_box(cx - w / 2, y0, cz + w / 2, cx + w / 2, y1, 800);
}

static void build_ws(void)
{
    uwmp_fault_t f;
    const uwmp_err_t e = uwmp_ws_build(&ws, &scene, NULL, &f);
    if (e != UWMP_OK)
        fail_msg("workspace: %s: %s", f.field, f.message);
}

static void build_guide(const int32_t s[3], const int32_t t[3], const uwmp_guide_options_t *o)
{
    uwmp_fault_t f;
    const uwmp_err_t e = uwmp_guide_build(&guide, &queue, &ws, 1, s, t, CLEARANCE, o, &f);
    if (e != UWMP_OK)
        fail_msg("guide: %s: %s", f.field, f.message);
}

static double euclid_mm(const int32_t a[3], const int32_t b[3])
{
    const double dx = a[0] - b[0], dy = a[1] - b[1], dz = a[2] - b[2];
    return sqrt(dx * dx + dy * dy + dz * dz) * ws.cube_mm;
}

/* Every cube of the slab: the guide is the straight line (the lattice's
 * own error is taken out, guide.h). */
static void test_free_space_is_straight(void **state)
{
    (void)state;
    box_scene();
    build_ws();
    const int32_t s[3] = {60, 3, 70}, t[3] = {17, 55, 9};
    build_guide(s, t, NULL);
    assert_int_equal(guide.factor, UWMP_GUIDE_DEFAULT_FACTOR);
    assert_int_equal(guide.num_free, guide.cells);
    assert_int_equal(guide.num_reached, guide.cells);
    for (int32_t i = 0; i < guide.cells; i++)
        assert_true(guide.excess_mm[i] == 0.0f);
    int32_t c[3];
    for (c[1] = s[1]; c[1] <= t[1]; c[1]++)
        for (c[2] = 0; c[2] < 80; c[2]++)
            for (c[0] = 0; c[0] < 80; c[0]++)
                assert_double_equal(uwmp_guide_distance_mm(&guide, c), euclid_mm(c, t), EXACT_TOL);
}

/* Obstacles away from every straight line to the goal change nothing:
 * a box in the corner beyond the goal. */
static void test_unused_obstacle_changes_nothing(void **state)
{
    (void)state;
    box_scene();
    add_box(700, 0, 700, 800, 600, 800);
    build_ws();
    const int32_t s[3] = {10, 3, 10}, t[3] = {30, 55, 30};
    build_guide(s, t, NULL);
    assert_true(guide.num_free < guide.cells);
    const int32_t c[3] = {12, 10, 15};
    assert_double_equal(uwmp_guide_distance_mm(&guide, c), euclid_mm(c, t), EXACT_TOL);
}

/* In the goal's coarse cell (and its neighbours) the guide is the
 * straight line exactly. */
static void test_goal_cell_is_euclidean(void **state)
{
    (void)state;
    box_scene();
    add_box(200, 400, 200, 300, 500, 300); /* something in the scene */
    build_ws();
    const int32_t s[3] = {10, 5, 10}, t[3] = {41, 50, 38};
    build_guide(s, t, NULL);
    const int32_t f = guide.factor;
    int32_t c[3], lo[3];
    for (int a = 0; a < 3; a++)
        lo[a] = guide.lo[a] + (t[a] - guide.lo[a]) / f * f;
    for (c[2] = lo[2]; c[2] < lo[2] + f; c[2]++)
        for (c[1] = lo[1]; c[1] < lo[1] + f; c[1]++)
            for (c[0] = lo[0]; c[0] < lo[0] + f; c[0]++)
                assert_double_equal(uwmp_guide_distance_mm(&guide, c), euclid_mm(c, t), EXACT_TOL);
    assert_double_equal(uwmp_guide_distance_mm(&guide, t), 0.0, 0.0);
}

/* Goal behind the solid part of the wall, at x = 10 cubes; the window at
 * x 300..500 mm. A start-side cube straight in front of the goal is
 * nearer in a straight line but farther around the wall than a cube
 * lined up with the window. */
static void test_wall_window_leads_through_the_window(void **state)
{
    (void)state;
    box_scene();
    add_wall(400, 400, 200);
    build_ws();
    const int32_t s[3] = {40, 5, 40}, t[3] = {10, 55, 40};
    build_guide(s, t, NULL);
    const int32_t in_front[3] = {10, 10, 40}, lined_up[3] = {40, 10, 40};
    const double e_front = euclid_mm(in_front, t), e_lined = euclid_mm(lined_up, t);
    const double g_front = uwmp_guide_distance_mm(&guide, in_front);
    const double g_lined = uwmp_guide_distance_mm(&guide, lined_up);
    assert_true(e_front < e_lined);
    assert_true(g_front > g_lined);
    assert_true(g_front >= e_front && g_lined >= e_lined);
    /* Around the wall: at least the way through the window's nearest
     * feasible cube (x 35..44, z 35..44 at 50 mm clearance; the coarse
     * cells open it by at most a cell more on each side). */
    const int32_t edge[3] = {35 - guide.factor, 31, 40};
    assert_true(g_front >= euclid_mm(in_front, edge) + euclid_mm(edge, t) - guide.cell_mm);
    /* The start's cell is reached; so is every start-side cube in line
     * with the window. */
    assert_true(isfinite(uwmp_guide_distance_mm(&guide, s)));
    assert_true(guide.num_reached == guide.num_free);
    /* The lattice may misjudge the detour, by at most its ratio. */
    const double around = euclid_mm(in_front, edge) + euclid_mm(edge, t);
    assert_true(g_front <= LATTICE_RATIO * around + guide.cell_mm);
}

/* A closed wall: nothing on the start side reaches the goal. */
static void test_closed_wall_is_infinite(void **state)
{
    (void)state;
    box_scene();
    add_wall(0, 0, 0);
    build_ws();
    const int32_t s[3] = {40, 5, 40}, t[3] = {10, 55, 40};
    build_guide(s, t, NULL);
    assert_true(isinf(uwmp_guide_distance_mm(&guide, s)));
    const int32_t before[3] = {70, 20, 3}, after[3] = {70, 40, 3};
    assert_true(isinf(uwmp_guide_distance_mm(&guide, before)));
    assert_true(isfinite(uwmp_guide_distance_mm(&guide, after)));
    assert_true(guide.num_reached < guide.num_free);
}

/* At clearance 0 an obstacle cube is still infeasible: a solid box that
 * fills one coarse cell blocks it. */
static void test_obstacle_cell_blocked_at_zero_clearance(void **state)
{
    (void)state;
    box_scene();
    add_box(200, 200, 200, 240, 240, 240); /* cubes 20..23: coarse cell (5, 5, 5) at factor 4 */
    build_ws();
    const int32_t s[3] = {40, 5, 40}, t[3] = {10, 55, 40}, inside[3] = {21, 22, 23};
    uwmp_fault_t f;
    assert_int_equal(uwmp_guide_build(&guide, &queue, &ws, 1, s, t, 0.0, NULL, &f), UWMP_OK);
    assert_int_equal(guide.factor, 4);
    assert_int_equal(guide.num_free, guide.cells - 1);
    assert_true(isinf(uwmp_guide_distance_mm(&guide, inside)));
}

/* A box hanging just above the goal: arriving from above costs a detour,
 * arriving from the side does not. */
static void test_box_over_goal_costs_a_detour(void **state)
{
    (void)state;
    box_scene();
    /* goal cube (40, 50, 20): centre (405, 505, 205); the box covers
     * x 300..500, y 400..600 (the goal's planes), z 290..400 */
    add_box(300, 400, 290, 500, 600, 400);
    build_ws();
    const int32_t s[3] = {40, 5, 60}, t[3] = {40, 50, 20};
    build_guide(s, t, NULL);
    const int32_t above[3] = {40, 45, 50}, side[3] = {60, 45, 20};
    const double excess_above = uwmp_guide_distance_mm(&guide, above) - euclid_mm(above, t);
    const double excess_side = uwmp_guide_distance_mm(&guide, side) - euclid_mm(side, t);
    assert_true(excess_above > 100.0);
    assert_double_equal(excess_side, 0.0, EXACT_TOL);
}

/* A wide grid: the default factor's slab exceeds the capacity, the
 * automatic factor grows, a fixed one fails naming guide_factor. */
static void test_capacity_grows_factor_or_fails(void **state)
{
    (void)state;
    uwmp_scene_default(&scene);
    scene.cube_mm = 10.0;
    const double hi[3] = {40960, 400, 8200}; /* 4096 x 40 x 820 cubes */
    for (int a = 0; a < 3; a++) {
        scene.bounds_min_mm[a] = 0;
        scene.bounds_max_mm[a] = hi[a];
    }
    build_ws();
    const int32_t s[3] = {100, 2, 100}, t[3] = {3000, 37, 700};
    /* factor 4: 1024 x 10 x 205 = 2,099,200 cells > 2^21 */
    uwmp_guide_options_t o;
    uwmp_guide_options_default(&o);
    o.factor = 4;
    uwmp_fault_t f;
    memset(&f, 0, sizeof f);
    assert_int_equal(uwmp_guide_build(&guide, &queue, &ws, 1, s, t, CLEARANCE, &o, &f),
                     UWMP_ERR_CAPACITY);
    assert_string_equal(f.field, "guide_factor");
    assert_non_null(strstr(f.message, "UWMP_MAX_GUIDE_CELLS"));
    assert_true(isinf(uwmp_guide_distance_mm(&guide, s)));
    o.factor = 0;
    build_guide(s, t, &o);
    assert_true(guide.factor > 4);
    assert_true(guide.cells <= UWMP_MAX_GUIDE_CELLS);
    assert_double_equal(uwmp_guide_distance_mm(&guide, s), euclid_mm(s, t), EXACT_TOL);
}

static void test_bad_arguments(void **state)
{
    (void)state;
    box_scene();
    build_ws();
    const int32_t s[3] = {40, 5, 40}, t[3] = {10, 55, 40}, out[3] = {40, 60, 40};
    uwmp_guide_options_t o;
    uwmp_guide_options_default(&o);
    uwmp_fault_t f;
    assert_int_equal(uwmp_guide_build(&guide, &queue, &ws, 3, s, t, CLEARANCE, NULL, &f),
                     UWMP_ERR_BAD_ARG);
    assert_string_equal(f.field, "sweep_axis");
    assert_int_equal(uwmp_guide_build(&guide, &queue, &ws, 1, s, out, CLEARANCE, NULL, &f),
                     UWMP_ERR_BAD_ARG);
    assert_string_equal(f.field, "goal");
    assert_int_equal(uwmp_guide_build(&guide, &queue, &ws, 1, s, t, 295.0, NULL, &f), UWMP_ERR_RANGE);
    assert_string_equal(f.field, "clearance_min_mm");
    assert_int_equal(uwmp_guide_build(&guide, &queue, &ws, 1, s, t, NAN, NULL, &f), UWMP_ERR_RANGE);
    o.factor = 1;
    assert_int_equal(uwmp_guide_build(&guide, &queue, &ws, 1, s, t, CLEARANCE, &o, &f), UWMP_ERR_RANGE);
    assert_string_equal(f.field, "guide_factor");
    o.factor = 0;
    o.margin_cells = -1;
    assert_int_equal(uwmp_guide_build(&guide, &queue, &ws, 1, s, t, CLEARANCE, &o, &f), UWMP_ERR_RANGE);
    assert_string_equal(f.field, "guide_margin");
    assert_true(isinf(uwmp_guide_distance_mm(&guide, s)));
    /* Outside the slab and outside the grid. */
    const int32_t near[3] = {10, 30, 40}; /* layers 1..7, margin 1: cubes y 0..35 */
    build_guide(s, near, NULL);
    const int32_t beyond[3] = {40, 36, 40}, inside[3] = {40, 35, 40}, off_grid[3] = {-1, 20, 40};
    assert_true(isfinite(uwmp_guide_distance_mm(&guide, inside)));
    assert_true(isinf(uwmp_guide_distance_mm(&guide, beyond)));
    assert_true(isinf(uwmp_guide_distance_mm(&guide, off_grid)));
}

/* Table I's workspace in ws, and its start and goal cubes. */
static void load_table1(int32_t s[3], int32_t t[3])
{
    uwmp_parse_error_t err;
    assert_int_equal(uwmp_problem_load("tools/scenes/table1.problem", &problem, &err), 0);
    uwmp_fault_t f;
    assert_int_equal(uwmp_ws_build(&ws, &problem.scene, NULL, &f), UWMP_OK);
    assert_true(uwmp_ws_cube_of_point(&ws, problem.request.start_mm, s));
    assert_true(uwmp_ws_cube_of_point(&ws, problem.request.goal_mm, t));
}

/* Table I: only cells wholly inside the field box are read, and the
 * start is reached. */
static void test_table1_reads_only_the_field_box(void **state)
{
    (void)state;
    int32_t s[3], t[3];
    load_table1(s, t);
    build_guide(s, t, NULL);
    assert_true(guide.fine_checked < ws.field_cells);
    assert_true(guide.fine_checked < (int64_t)guide.cells * 8); /* most cells: one read or none */
    /* The two boxes lie on the start-goal line: the start pays a detour. */
    const double d = uwmp_guide_distance_mm(&guide, s), e = euclid_mm(s, t);
    assert_true(d > e && d <= LATTICE_RATIO * e);
}

/* Same inputs, same bytes. */
static void test_deterministic(void **state)
{
    (void)state;
    box_scene();
    add_wall(400, 400, 200);
    add_box(100, 100, 100, 250, 200, 300);
    build_ws();
    const int32_t s[3] = {60, 3, 70}, t[3] = {17, 55, 9};
    build_guide(s, t, NULL);
    const int32_t cells = guide.cells;
    memcpy(excess_copy, guide.excess_mm, (size_t)cells * sizeof excess_copy[0]);
    const double d0 = uwmp_guide_distance_mm(&guide, s);
    memset(guide.excess_mm, 0x5a, (size_t)cells * sizeof guide.excess_mm[0]);
    build_guide(s, t, NULL);
    assert_int_equal(guide.cells, cells);
    assert_memory_equal(guide.excess_mm, excess_copy, (size_t)cells * sizeof excess_copy[0]);
    const double d1 = uwmp_guide_distance_mm(&guide, s);
    assert_memory_equal(&d0, &d1, sizeof d0);
}

/* ---- brute-force references: free cells, coarse geodesic, interpolation ---- */

/* Cube c feasible: not an obstacle and at least `clearance` mm from every
 * obstacle (workspace.h's d2q, beyond the field box UWMP_WS_FAR). */
static bool feasible(const int32_t c[3], double clearance)
{
    return !uwmp_ws_is_obstacle(&ws, c) && uwmp_ws_d2q(&ws, c) >= uwmp_ws_d2q_threshold(&ws, clearance);
}

/* Coarse cell (i, j, k) is free when any fine cube in it (clipped to the
 * grid) is feasible: every fine cube read, in every row. */
static bool brute_free(const int32_t cell[3], double clearance)
{
    int32_t lo[3], hi[3], c[3];
    for (int a = 0; a < 3; a++) {
        lo[a] = guide.lo[a] + cell[a] * guide.factor;
        hi[a] = lo[a] + guide.factor - 1 < ws.grid_hi[a] ? lo[a] + guide.factor - 1 : ws.grid_hi[a];
    }
    for (c[2] = lo[2]; c[2] <= hi[2]; c[2]++)
        for (c[1] = lo[1]; c[1] <= hi[1]; c[1]++)
            for (c[0] = lo[0]; c[0] <= hi[0]; c[0]++)
                if (feasible(c, clearance))
                    return true;
    return false;
}

#define BRUTE_CELLS 1200
static double geo[BRUTE_CELLS];
/* The guide cell holding a fine cube: its coordinates gc and index. */
static int32_t guide_cell_of(const int32_t cube[3], int32_t gc[3])
{
    for (int a = 0; a < 3; a++)
        gc[a] = (cube[a] - guide.lo[a]) / guide.factor;
    return (gc[2] * guide.dims[1] + gc[1]) * guide.dims[0] + gc[0];
}

/* The 26-connected neighbours of guide cell i inside the lattice: their
 * indices, and how many axes each step changes (1, 2 or 3); their count. */
static int lattice_neighbours(int32_t i, int32_t q[26], int axes[26])
{
    const int32_t nx = guide.dims[0], ny = guide.dims[1], nz = guide.dims[2];
    const int32_t x = i % nx, y = i / nx % ny, z = i / nx / ny;
    int m = 0;
    for (int dz = -1; dz <= 1; dz++)
        for (int dy = -1; dy <= 1; dy++)
            for (int dx = -1; dx <= 1; dx++) {
                const int32_t qx = x + dx, qy = y + dy, qz = z + dz;
                if ((!dx && !dy && !dz) || qx < 0 || qy < 0 || qz < 0 || qx >= nx || qy >= ny ||
                    qz >= nz)
                    continue;
                q[m] = (qz * ny + qy) * nx + qx;
                axes[m++] = (dx != 0) + (dy != 0) + (dz != 0);
            }
    return m;
}

/* Every coarse cell of the guide marked free or not by reading its fine
 * cubes (brute_free); returns how many are free. */
static int32_t mark_free_cells(bool *is_free_out, double clearance)
{
    const int32_t nx = guide.dims[0], ny = guide.dims[1];
    int32_t count = 0;
    for (int32_t i = 0; i < guide.cells; i++) {
        const int32_t c[3] = {i % nx, i / nx % ny, i / nx / ny};
        is_free_out[i] = brute_free(c, clearance);
        count += is_free_out[i];
    }
    return count;
}

static bool is_free[BRUTE_CELLS], done[BRUTE_CELLS];

/* The guide's promises over every coarse cell, against brute force: free
 * cells are those with a feasible fine cube; the reachable ones are those
 * a 26-connected path of free cells joins to the goal's cell; and the
 * stored excess is that path's length (steps 1, sqrt 2, sqrt 3 cell
 * edges; plain O(n^2) Dijkstra in doubles) minus the obstacle-free lattice
 * length (the chamfer distance), in mm, within the rounding-up of the
 * guide's integer steps (0.06 % a step). */
static void check_against_brute_force(const int32_t goal[3], double clearance)
{
    const int32_t nx = guide.dims[0], ny = guide.dims[1], n = guide.cells;
    assert_true(n > 0 && n <= BRUTE_CELLS);
    int32_t c[3];
    assert_int_equal(guide.num_free, mark_free_cells(is_free, clearance));
    for (int32_t i = 0; i < n; i++) {
        geo[i] = INFINITY;
        done[i] = false;
    }
    int32_t gc[3];
    const int32_t src = guide_cell_of(goal, gc);
    if (is_free[src])
        geo[src] = 0.0;
    for (;;) {
        int32_t best = -1;
        for (int32_t i = 0; i < n; i++)
            if (!done[i] && geo[i] < INFINITY && (best < 0 || geo[i] < geo[best]))
                best = i;
        if (best < 0)
            break;
        done[best] = true;
        int32_t q[26];
        int axes[26];
        const int m = lattice_neighbours(best, q, axes);
        for (int k = 0; k < m; k++) {
            const double step = sqrt((double)axes[k]);
            if (is_free[q[k]] && geo[best] + step < geo[q[k]])
                geo[q[k]] = geo[best] + step;
        }
    }
    int32_t reached = 0;
    for (int32_t i = 0; i < n; i++) {
        c[0] = i % nx, c[1] = i / nx % ny, c[2] = i / nx / ny;
        if (!(geo[i] < INFINITY)) {
            if (!isinf(guide.excess_mm[i]))
                fail_msg("cell (%d, %d, %d): free %d, unreachable by brute force, excess %g", (int)c[0],
                         (int)c[1], (int)c[2], (int)is_free[i], (double)guide.excess_mm[i]);
            continue;
        }
        reached++;
        if (!(guide.excess_mm[i] <= 1e30f))
            fail_msg("cell (%d, %d, %d): reachable by brute force (%.3f edges), not by the guide",
                     (int)c[0], (int)c[1], (int)c[2], geo[i]);
        int32_t d[3];
        for (int a = 0; a < 3; a++)
            d[a] = abs(c[a] - gc[a]);
        /* the lattice (chamfer) length with no obstacles: sorted a >= b >= c */
        for (int a = 0; a < 2; a++)
            for (int b = a + 1; b < 3; b++)
                if (d[b] > d[a]) {
                    const int32_t t = d[a];
                    d[a] = d[b];
                    d[b] = t;
                }
        const double free_len = d[2] * sqrt(3.0) + (d[1] - d[2]) * sqrt(2.0) + (d[0] - d[1]);
        const double want = (geo[i] - free_len) * guide.cell_mm;
        const double tol = 1e-3 * (geo[i] + 1.0) * guide.cell_mm;
        if (fabs((double)guide.excess_mm[i] - want) > tol)
            fail_msg("cell (%d, %d, %d): excess %.4f mm, brute force %.4f mm (+- %.4f)", (int)c[0],
                     (int)c[1], (int)c[2], (double)guide.excess_mm[i], want, tol);
    }
    assert_int_equal(guide.num_reached, reached);
}

/* 10 mm cubes, 0..200 mm on every axis (20 x 20 x 20), obstacle cubes
 * drawn at random with probability p in the box [lo, hi) (cube indices). */
static void random_cube_scene(uwmp_rng_t *rng, double p, int32_t lo, int32_t hi)
{
    uwmp_scene_default(&scene);
    scene.cube_mm = 10.0;
    for (int a = 0; a < 3; a++) {
        scene.bounds_min_mm[a] = 0;
        scene.bounds_max_mm[a] = 200;
    }
    scene.num_boxes = 0;
    scene.num_cubes = 0;
    for (int32_t z = lo; z < hi; z++)
        for (int32_t y = lo; y < hi; y++)
            for (int32_t x = lo; x < hi; x++)
                if (uwmp_rng_uniform(rng) < p) {
                    int32_t *c = scene.cubes[scene.num_cubes++];
                    c[0] = x, c[1] = y, c[2] = z;
                }
}

/* Random clutter, factors 2 and 3 (3 clips the last cell of each axis),
 * clearance 0 and one cube: the free cells, the reachable cells and the
 * excess of every cell are those of the brute force, over every fine cube
 * of every cell (the first and the last row and layer included). Fails if
 * the guide skips part of a cell when deciding it is free (e.g. its last
 * row), or gets a distance wrong. */
static void test_cells_and_distances_match_brute_force(void **state)
{
    (void)state;
    uwmp_rng_t rng;
    uwmp_rng_seed(&rng, 5);
    /* obstacle density; one cube of clearance wants no obstacle among the
     * 26 neighbours, hence the sparse scenes there */
    const double density[8] = {0.7, 0.05, 0.8, 0.1, 0.85, 0.1, 0.9, 0.15};
    for (int k = 0; k < 8; k++) {
        random_cube_scene(&rng, density[k], 3, 17); /* start and goal cells kept clear */
        build_ws();
        const int32_t s[3] = {1, 0, 2}, t[3] = {18, 19, 17};
        uwmp_guide_options_t o;
        uwmp_guide_options_default(&o);
        o.factor = k < 4 ? 2 : 3;
        const double clearance = k % 2 ? 10.0 : 0.0;
        uwmp_fault_t f;
        if (uwmp_guide_build(&guide, &queue, &ws, 1, s, t, clearance, &o, &f) != UWMP_OK)
            fail_msg("guide: %s: %s", f.field, f.message);
        assert_true(guide.num_free > 0 && guide.num_free < guide.cells); /* the scene blocks cells */
        check_against_brute_force(t, clearance);
    }
}

/* A cell whose only feasible cubes lie in one row, the last along y: it
 * is free, and it is the only way through a wall of blocked cells. 20 x 20
 * x 20 cubes, factor 2; a solid wall at y 8..9 (cell layer 4) except the
 * cell x 10..11, z 10..11, whose cubes at y 8 are obstacles and at y 9
 * free. Fails if the last row of a cell is not read (the wall is closed,
 * the start unreachable). */
static void test_cell_free_by_its_last_row_only(void **state)
{
    (void)state;
    uwmp_scene_default(&scene);
    scene.cube_mm = 10.0;
    for (int a = 0; a < 3; a++) {
        scene.bounds_min_mm[a] = 0;
        scene.bounds_max_mm[a] = 200;
    }
    scene.num_boxes = 0;
    add_box(0, 80, 0, 200, 100, 100);   /* z 0..9 */
    add_box(0, 80, 120, 200, 100, 200); /* z 12..19 */
    add_box(0, 80, 100, 100, 100, 120); /* x 0..9 */
    add_box(120, 80, 100, 200, 100, 120);
    add_box(100, 80, 100, 120, 90, 120); /* the window cell's first row, y 8 */
    build_ws();
    const int32_t s[3] = {10, 1, 10}, t[3] = {10, 18, 10}, window[3] = {10, 9, 11};
    uwmp_guide_options_t o;
    uwmp_guide_options_default(&o);
    o.factor = 2;
    uwmp_fault_t f;
    assert_int_equal(uwmp_guide_build(&guide, &queue, &ws, 1, s, t, 0.0, &o, &f), UWMP_OK);
    assert_true(feasible(window, 0.0));
    assert_true(isfinite(uwmp_guide_distance_mm(&guide, window)));
    assert_true(isfinite(uwmp_guide_distance_mm(&guide, s)));
    assert_int_equal(guide.num_reached, guide.num_free);
    check_against_brute_force(t, 0.0);
    /* The same wall with that row filled too: closed. */
    add_box(100, 90, 100, 120, 100, 120);
    build_ws();
    assert_int_equal(uwmp_guide_build(&guide, &queue, &ws, 1, s, t, 0.0, &o, &f), UWMP_OK);
    assert_true(isinf(uwmp_guide_distance_mm(&guide, s)));
}

/* guide(p) = |p - goal| + X(p), X trilinear between the 8 coarse cell
 * centres around p's centre (guide.h), reachable ones only, their weights
 * renormalised; INFINITY when p's own cell is not reached. The reference
 * puts p's centre at (cube + 1/2) fine units and cell i's centre at
 * lo + factor (i + 1/2), so along each axis p lies t = s - floor(s) past
 * corner floor(s), s = (cube + 1/2 - lo) / factor - 1/2. Checked at every
 * cube of the slab, factors 4 and 3, on scenes where X varies (a wall
 * with a window, a box over the goal). Fails if a cube's offset inside
 * its cell, its corners or its weights are wrong. */
static void check_interpolation(const int32_t goal[3])
{
    const int32_t f = guide.factor;
    int32_t c[3], hi[3];
    for (int a = 0; a < 3; a++)
        hi[a] = guide.lo[a] + guide.dims[a] * f - 1 < ws.grid_hi[a] ? guide.lo[a] + guide.dims[a] * f - 1
                                                                    : ws.grid_hi[a];
    long varied = 0;
    for (c[2] = guide.lo[2]; c[2] <= hi[2]; c[2]++)
        for (c[1] = guide.lo[1]; c[1] <= hi[1]; c[1]++)
            for (c[0] = guide.lo[0]; c[0] <= hi[0]; c[0]++) {
                int32_t base[3], own = 0;
                double t[3];
                const int32_t stride[3] = {1, guide.dims[0], guide.dims[0] * guide.dims[1]};
                for (int a = 0; a < 3; a++) {
                    const double s = ((double)c[a] + 0.5 - guide.lo[a]) / f - 0.5;
                    base[a] = (int32_t)floor(s);
                    t[a] = s - base[a];
                    own += (c[a] - guide.lo[a]) / f * stride[a];
                }
                const double got = uwmp_guide_distance_mm(&guide, c);
                if (!(guide.excess_mm[own] <= 1e30f)) {
                    assert_true(isinf(got));
                    continue;
                }
                double sw = 0.0, sx = 0.0, xmin = INFINITY, xmax = 0.0;
                for (int corner = 0; corner < 8; corner++) {
                    double w = 1.0;
                    int32_t i = 0;
                    bool inside = true;
                    for (int a = 0; a < 3; a++) {
                        const int bit = corner >> a & 1;
                        const int32_t k = base[a] + bit;
                        inside = inside && k >= 0 && k < guide.dims[a];
                        i += k * stride[a];
                        w *= bit ? t[a] : 1.0 - t[a];
                    }
                    if (!inside || !(guide.excess_mm[i] <= 1e30f))
                        continue;
                    sw += w;
                    sx += w * (double)guide.excess_mm[i];
                    xmin = fmin(xmin, guide.excess_mm[i]);
                    xmax = fmax(xmax, guide.excess_mm[i]);
                }
                const double want = euclid_mm(c, goal) + sx / sw;
                varied += xmax > xmin;
                if (fabs(got - want) > 1e-6 * (1.0 + want))
                    fail_msg("cube (%d, %d, %d): guide %.9f mm, trilinear reference %.9f mm", (int)c[0],
                             (int)c[1], (int)c[2], got, want);
            }
    assert_true(varied > 1000); /* most of it where X is not constant */
}

static void test_interpolation_between_cell_centres(void **state)
{
    (void)state;
    for (int k = 0; k < 4; k++) {
        box_scene();
        if (k < 2)
            add_wall(400, 400, 200);
        else
            add_box(300, 400, 290, 500, 600, 400);
        build_ws();
        const int32_t s[3] = {40, 5, 60}, t[3] = {k < 2 ? 10 : 40, 55, k < 2 ? 40 : 20};
        uwmp_guide_options_t o;
        uwmp_guide_options_default(&o);
        o.factor = k % 2 ? 3 : 4;
        build_guide(s, t, &o);
        check_interpolation(t);
    }
}

/* ---- the keys against an independent Dijkstra (binary heap, integer steps) ---- */

#define REF_CELLS (1L << 17)
static uint32_t ref_key[REF_CELLS];
static int32_t heap[REF_CELLS], heap_pos[REF_CELLS];
static int32_t heap_size;
static bool ref_free[REF_CELLS];

static void heap_swap(int32_t a, int32_t b)
{
    const int32_t t = heap[a];
    heap[a] = heap[b];
    heap[b] = t;
    heap_pos[heap[a]] = a;
    heap_pos[heap[b]] = b;
}

static void heap_up(int32_t at)
{
    while (at > 0 && ref_key[heap[(at - 1) / 2]] > ref_key[heap[at]]) {
        heap_swap(at, (at - 1) / 2);
        at = (at - 1) / 2;
    }
}

static int32_t heap_pop(void)
{
    const int32_t top = heap[0];
    heap_pos[top] = -2; /* settled */
    heap_size--;
    if (heap_size > 0) {
        heap[0] = heap[heap_size];
        heap_pos[heap[0]] = 0;
        int32_t at = 0;
        for (;;) {
            const int32_t l = 2 * at + 1, r = l + 1;
            int32_t m = at;
            if (l < heap_size && ref_key[heap[l]] < ref_key[heap[m]])
                m = l;
            if (r < heap_size && ref_key[heap[r]] < ref_key[heap[m]])
                m = r;
            if (m == at)
                break;
            heap_swap(at, m);
            at = m;
        }
    }
    return top;
}

/* The obstacle-free lattice key, |offsets| sorted a >= b >= c. */
static uint32_t ref_lattice_key(const int32_t d0[3])
{
    int32_t d[3] = {abs(d0[0]), abs(d0[1]), abs(d0[2])};
    for (int a = 0; a < 2; a++)
        for (int b = a + 1; b < 3; b++)
            if (d[b] > d[a]) {
                const int32_t t = d[a];
                d[a] = d[b];
                d[b] = t;
            }
    return (uint32_t)d[2] * UWMP_GUIDE_STEP3 + (uint32_t)(d[1] - d[2]) * UWMP_GUIDE_STEP2 +
           (uint32_t)(d[0] - d[1]) * UWMP_GUIDE_UNITS;
}

/* Every cell's excess, bit for bit, and the counts: free cells by reading
 * every fine cube (brute_free), keys by textbook Dijkstra over a binary
 * heap with the guide's integer steps (1024, 1449, 1774), excess = key -
 * lattice key in mm, as guide.h defines it. The guide must agree exactly
 * whatever order it settles cells in (shortest distances are unique). */
static void check_against_heap_dijkstra(const int32_t goal[3], double clearance)
{
    const int32_t nx = guide.dims[0], ny = guide.dims[1], nz = guide.dims[2], n = guide.cells;
    assert_true(n > 0 && n <= REF_CELLS);
    int32_t c[3];
    assert_int_equal(guide.num_free, mark_free_cells(ref_free, clearance));
    for (int32_t i = 0; i < n; i++) {
        ref_key[i] = UINT32_MAX;
        heap_pos[i] = -1; /* not queued */
    }
    int32_t gc[3];
    const int32_t src = guide_cell_of(goal, gc);
    heap_size = 0;
    if (ref_free[src]) {
        ref_key[src] = 0;
        heap[0] = src;
        heap_pos[src] = 0;
        heap_size = 1;
    }
    while (heap_size > 0) {
        const int32_t best = heap_pop();
        int32_t nb[26];
        int axes[26];
        const int m = lattice_neighbours(best, nb, axes);
        for (int k = 0; k < m; k++) {
            const int32_t q = nb[k];
            const uint32_t w = axes[k] == 1   ? UWMP_GUIDE_UNITS
                               : axes[k] == 2 ? UWMP_GUIDE_STEP2
                                              : UWMP_GUIDE_STEP3;
            if (!ref_free[q] || heap_pos[q] == -2 || ref_key[best] + w >= ref_key[q])
                continue;
            ref_key[q] = ref_key[best] + w;
            if (heap_pos[q] == -1) {
                heap[heap_size] = q;
                heap_pos[q] = heap_size++;
            }
            heap_up(heap_pos[q]);
        }
    }
    const double unit_mm = guide.cell_mm / UWMP_GUIDE_UNITS;
    int32_t reached = 0;
    for (int32_t i = 0; i < n; i++) {
        c[0] = i % nx, c[1] = i / nx % ny, c[2] = i / nx / ny;
        float want = INFINITY;
        if (ref_key[i] != UINT32_MAX) {
            reached++;
            const int32_t d[3] = {c[0] - gc[0], c[1] - gc[1], c[2] - gc[2]};
            const uint32_t free_key = ref_lattice_key(d);
            assert_true(ref_key[i] >= free_key); /* obstacles never shorten a path */
            want = (float)((double)(ref_key[i] - free_key) * unit_mm);
        }
        if (memcmp(&want, &guide.excess_mm[i], sizeof want) != 0)
            fail_msg("cell (%d, %d, %d) of %d x %d x %d: excess %.9g mm, reference %.9g mm (key %u)",
                     (int)c[0], (int)c[1], (int)c[2], (int)nx, (int)ny, (int)nz,
                     (double)guide.excess_mm[i], (double)want, (unsigned)ref_key[i]);
    }
    assert_int_equal(guide.num_reached, reached);
}

/* A random box of edge 1..max_edge cubes inside n[] cubes (10 mm cubes). */
static void add_random_box(uwmp_rng_t *rng, const int32_t n[3], int32_t max_edge)
{
    double lo[3], hi[3];
    for (int a = 0; a < 3; a++) {
        const int32_t e = 1 + (int32_t)uwmp_rng_below(rng, (uint64_t)max_edge);
        const int32_t at = (int32_t)uwmp_rng_below(rng, (uint64_t)(n[a] - (e < n[a] ? e : n[a] - 1)));
        lo[a] = 10.0 * at;
        hi[a] = 10.0 * (at + e);
    }
    add_box(lo[0], lo[1], lo[2], hi[0], hi[1], hi[2]);
}

/* Random clutter (small boxes) and walls across a random axis with one
 * random window each, on grids of 12..60 cubes an axis. */
static void clutter_scene(uwmp_rng_t *rng, int k, int32_t n[3])
{
    uwmp_scene_default(&scene);
    scene.cube_mm = 10.0;
    scene.num_boxes = 0;
    scene.num_cubes = 0;
    for (int a = 0; a < 3; a++) {
        n[a] = 12 + (int32_t)uwmp_rng_below(rng, 49);
        scene.bounds_min_mm[a] = 0;
        scene.bounds_max_mm[a] = 10.0 * n[a];
    }
    const int32_t clutter = (int32_t)uwmp_rng_below(rng, 200);
    for (int32_t b = 0; b < clutter; b++)
        add_random_box(rng, n, 1 + k % 6);
    const int32_t walls = k % 3 == 0 ? 0 : 1 + (int32_t)uwmp_rng_below(rng, 6);
    for (int32_t wl = 0; wl < walls; wl++) {
        /* a wall of 1..2 cubes across axis a, one window of 1..6 cubes square */
        const int a = (int)uwmp_rng_below(rng, 3), u = (a + 1) % 3, v = (a + 2) % 3;
        const int32_t at = (int32_t)uwmp_rng_below(rng, (uint64_t)(n[a] - 2));
        const int32_t thick = 1 + (int32_t)uwmp_rng_below(rng, 2);
        const int32_t win = 1 + (int32_t)uwmp_rng_below(rng, 6);
        const int32_t wu = (int32_t)uwmp_rng_below(rng, (uint64_t)(n[u] - win));
        const int32_t wv = (int32_t)uwmp_rng_below(rng, (uint64_t)(n[v] - win));
        /* four pieces around the window, (u, v) cube ranges */
        const int32_t piece[4][4] = {{0, wu, 0, n[v]},
                                     {wu + win, n[u], 0, n[v]},
                                     {wu, wu + win, 0, wv},
                                     {wu, wu + win, wv + win, n[v]}};
        for (int p = 0; p < 4; p++) {
            if (piece[p][0] >= piece[p][1] || piece[p][2] >= piece[p][3])
                continue;
            double lo[3], hi[3];
            lo[a] = 10.0 * at;
            hi[a] = 10.0 * (at + thick);
            lo[u] = 10.0 * piece[p][0];
            hi[u] = 10.0 * piece[p][1];
            lo[v] = 10.0 * piece[p][2];
            hi[v] = 10.0 * piece[p][3];
            add_box(lo[0], lo[1], lo[2], hi[0], hi[1], hi[2]);
        }
    }
}

/* A coarse maze: m[a] = 5..12 coarse cells an axis of factor cubes each,
 * each cell filled whole with probability p (one box a run along x), so
 * the free cells form winding corridors at clearance 0. */
static void maze_scene(uwmp_rng_t *rng, int32_t factor, double p, int32_t n[3])
{
    uwmp_scene_default(&scene);
    scene.cube_mm = 10.0;
    scene.num_boxes = 0;
    scene.num_cubes = 0;
    int32_t m[3];
    for (int a = 0; a < 3; a++) {
        m[a] = 5 + (int32_t)uwmp_rng_below(rng, 8);
        n[a] = m[a] * factor;
        scene.bounds_min_mm[a] = 0;
        scene.bounds_max_mm[a] = 10.0 * n[a];
    }
    const double f = 10.0 * factor;
    for (int32_t z = 0; z < m[2]; z++)
        for (int32_t y = 0; y < m[1]; y++)
            for (int32_t x = 0; x < m[0];) {
                if (uwmp_rng_uniform(rng) >= p) {
                    x++;
                    continue;
                }
                int32_t x1 = x + 1;
                while (x1 < m[0] && uwmp_rng_uniform(rng) < p)
                    x1++;
                if (scene.num_boxes < UWMP_MAX_SCENE_BOXES)
                    add_box(f * x, f * y, f * z, f * x1, f * (y + 1), f * (z + 1));
                x = x1 + 1; /* the cell after a run is free */
            }
}

/* Random scenes, every cell's excess against the reference bit for bit:
 * clutter and walls (random factor 2..6, margin 0..2, sweep axis,
 * clearance 0, 10 or 20 mm, start and goal anywhere, also in an obstacle:
 * a blocked goal cell reaches nothing), and coarse mazes (clearance 0,
 * the whole grid, start and goal anywhere), where paths wind and keys
 * run over many buckets. */
static void test_keys_match_heap_dijkstra(void **state)
{
    (void)state;
    uwmp_rng_t rng;
    uwmp_rng_seed(&rng, 13);
    long winding = 0, blocked_goals = 0, unreached = 0;
    for (int k = 0; k < 80; k++) {
        const bool maze = k >= 40;
        uwmp_guide_options_t o;
        uwmp_guide_options_default(&o);
        o.factor = 2 + (int32_t)uwmp_rng_below(&rng, 5);
        int32_t n[3];
        double clearance = 0.0;
        if (maze) {
            maze_scene(&rng, o.factor, 0.5 + 0.3 * uwmp_rng_uniform(&rng), n);
            o.margin_cells = UWMP_MAX_GRID_AXIS;
        } else {
            clutter_scene(&rng, k, n);
            o.margin_cells = (int32_t)uwmp_rng_below(&rng, 3);
            clearance = 10.0 * (double)uwmp_rng_below(&rng, 3);
        }
        build_ws();
        int32_t s[3], t[3];
        /* in a maze, a goal in a free cell (most of the time) */
        for (int tries = 0; tries < (maze ? 20 : 1); tries++) {
            for (int a = 0; a < 3; a++) {
                s[a] = (int32_t)uwmp_rng_below(&rng, (uint64_t)n[a]);
                t[a] = (int32_t)uwmp_rng_below(&rng, (uint64_t)n[a]);
            }
            if (!uwmp_ws_is_obstacle(&ws, t))
                break;
        }
        const int axis = (int)uwmp_rng_below(&rng, 3);
        uwmp_fault_t f;
        if (uwmp_guide_build(&guide, &queue, &ws, axis, s, t, clearance, &o, &f) != UWMP_OK)
            fail_msg("scene %d: guide: %s: %s", k, f.field, f.message);
        check_against_heap_dijkstra(t, clearance);
        blocked_goals += guide.num_reached == 0;
        unreached += guide.num_reached > 0 && guide.num_reached < guide.num_free;
        /* a path that winds: some cell 3 edges or more beyond its lattice distance */
        for (int32_t i = 0; i < guide.cells; i++)
            if (guide.excess_mm[i] >= 3.0f * (float)guide.cell_mm && guide.excess_mm[i] <= 1e30f) {
                winding++;
                break;
            }
    }
    /* the scenes cover each case */
    assert_true(winding >= 20);
    assert_true(blocked_goals >= 2);
    assert_true(unreached >= 10);
}

/* Larger slabs against the same reference: Table I at factors 4 and 8
 * (26,250 and 4,050 cells), and a wall with a window and a box at factor
 * 2 from corner to corner (48,000 cells, keys over about a hundred
 * buckets). */
static void test_large_slabs_match_heap_dijkstra(void **state)
{
    (void)state;
    int32_t s[3], t[3];
    load_table1(s, t);
    uwmp_fault_t f;
    uwmp_guide_options_t o;
    uwmp_guide_options_default(&o);
    int checked = 0;
    for (o.factor = 4; o.factor <= 8; o.factor += 4) {
        if (uwmp_guide_build(&guide, &queue, &ws, 1, s, t, CLEARANCE, &o, &f) != UWMP_OK)
            fail_msg("table1: guide: %s: %s", f.field, f.message);
        if (guide.cells > REF_CELLS)
            continue;
        check_against_heap_dijkstra(t, CLEARANCE);
        checked++;
    }
    assert_true(checked > 0);
    box_scene();
    add_wall(400, 400, 200);
    add_box(100, 100, 100, 250, 200, 300);
    build_ws();
    const int32_t s2[3] = {79, 0, 79}, t2[3] = {0, 59, 0};
    o.factor = 2;
    o.margin_cells = 0;
    if (uwmp_guide_build(&guide, &queue, &ws, 1, s2, t2, CLEARANCE, &o, &f) != UWMP_OK)
        fail_msg("box scene: guide: %s: %s", f.field, f.message);
    assert_true(guide.cells >= 40 * 30 * 40);
    check_against_heap_dijkstra(t2, CLEARANCE);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_free_space_is_straight),
        cmocka_unit_test(test_unused_obstacle_changes_nothing),
        cmocka_unit_test(test_goal_cell_is_euclidean),
        cmocka_unit_test(test_wall_window_leads_through_the_window),
        cmocka_unit_test(test_closed_wall_is_infinite),
        cmocka_unit_test(test_obstacle_cell_blocked_at_zero_clearance),
        cmocka_unit_test(test_box_over_goal_costs_a_detour),
        cmocka_unit_test(test_capacity_grows_factor_or_fails),
        cmocka_unit_test(test_bad_arguments),
        cmocka_unit_test(test_table1_reads_only_the_field_box),
        cmocka_unit_test(test_deterministic),
        cmocka_unit_test(test_cells_and_distances_match_brute_force),
        cmocka_unit_test(test_cell_free_by_its_last_row_only),
        cmocka_unit_test(test_interpolation_between_cell_centres),
        cmocka_unit_test(test_keys_match_heap_dijkstra),
        cmocka_unit_test(test_large_slabs_match_heap_dijkstra),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
