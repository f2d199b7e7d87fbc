#include <math.h>
/* Workspace: cube marking, domains, outer cubes, and every distance query
 * against brute force over the obstacle cubes. */
#include <stdlib.h>
#include <string.h>

#include "support/uwmp_test.h"
#include "support/scene_build.h"

#include "support/check_plan.h"
#include "uwmp/planner.h"
#include "uwmp/rng.h"
#include "uwmp/penalty.h"
#include "uwmp/workspace.h"

#define MM_TOL 1e-9 /* distances computed two ways agree to this, mm */
/* The penalty field is fixed point: each domain's term is rounded to half
 * a unit (workspace.h), so a sum of n terms is within n / 2 units. */
#define PEN_TOL(n) ((double)(n)*0.5 * ws.penalty_unit_mm + 1e-9)

static uwmp_workspace_t ws;
static uwmp_scene_t scene, edited; /* edited: a scene changed from scene (updates) */

static void small_scene(double c, double lo, double hi)
{
    uwmp_scene_default(&scene);
    scene.cube_mm = c;
    for (int a = 0; a < 3; a++) {
        scene.bounds_min_mm[a] = lo;
        scene.bounds_max_mm[a] = hi;
    }
}

static void add_cube(int32_t i, int32_t j, int32_t k)
{
    scene.cubes[scene.num_cubes][0] = i;
    scene.cubes[scene.num_cubes][1] = j;
    scene.cubes[scene.num_cubes][2] = k;
    scene.num_cubes++;
}

static void add_box(double x0, double y0, double z0, double x1, double y1, double z1)
{
    test_add_box(&scene, x0, y0, z0, x1, y1, z1);
}

static void build(void)
{
    uwmp_fault_t f;
    const uwmp_err_t e = uwmp_ws_build(&ws, &scene, NULL, &f);
    if (e != UWMP_OK)
        fail_msg("build failed: %s: %s", f.field, f.message);
}

/* Distance from the centre of cube p to the box of cube q, mm. */
static double centre_to_cube_mm(const int32_t p[3], const int32_t q[3], double c)
{
    double s = 0.0;
    for (int a = 0; a < 3; a++) {
        const double g = fabs((double)p[a] - q[a]) - 0.5;
        if (p[a] != q[a])
            s += g * g;
    }
    return sqrt(s) * c;
}

static void test_empty_scene(void **state)
{
    (void)state;
    small_scene(10, -100, 100);
    build();
    assert_int_equal(ws.num_domains, 0);
    assert_int_equal(ws.num_cubes, 0);
    const int32_t c[3] = {0, 0, 0};
    assert_double_equal(uwmp_ws_clearance_mm(&ws, c), ws.options.range_mm, 0);
    assert_double_equal(uwmp_ws_penalty_mm(&ws, c), 0.0, 0);
    assert_false(uwmp_ws_is_obstacle(&ws, c));
}

/* Both ends of the definition: 0 at an obstacle cube, c/2 at its face
 * neighbour, c*sqrt(2)/2 at an edge neighbour, c*sqrt(3)/2 at a corner,
 * (n - 1/2) c along an axis, and range_mm from there on. */
static void test_distance_definition(void **state)
{
    (void)state;
    small_scene(10, -1000, 1000);
    add_cube(0, 0, 0);
    build();
    const double c = 10.0;
    assert_double_equal(uwmp_ws_clearance_mm(&ws, (int32_t[3]){0, 0, 0}), 0.0, MM_TOL);
    assert_double_equal(uwmp_ws_clearance_mm(&ws, (int32_t[3]){1, 0, 0}), c / 2, MM_TOL);
    assert_double_equal(uwmp_ws_clearance_mm(&ws, (int32_t[3]){0, -1, 0}), c / 2, MM_TOL);
    assert_double_equal(uwmp_ws_clearance_mm(&ws, (int32_t[3]){1, 1, 0}), c * sqrt(2) / 2, MM_TOL);
    assert_double_equal(uwmp_ws_clearance_mm(&ws, (int32_t[3]){-1, 1, -1}), c * sqrt(3) / 2, MM_TOL);
    const int exact_n = (int)(ws.options.range_mm / c); /* (n - 1/2) c < range */
    for (int n = 1; n <= exact_n; n++)
        assert_double_equal(uwmp_ws_clearance_mm(&ws, (int32_t[3]){0, 0, n}), (n - 0.5) * c, MM_TOL);
    assert_double_equal(uwmp_ws_clearance_mm(&ws, (int32_t[3]){0, 0, exact_n + 1}), ws.options.range_mm,
                        0);
    assert_double_equal(uwmp_ws_clearance_mm(&ws, (int32_t[3]){90, 90, 90}), ws.options.range_mm, 0);
    /* Arbitrary points: exact reference and the O(1) lower bound. */
    assert_double_equal(uwmp_ws_point_distance_mm(&ws, (double[3]){5, 5, 5}), 0.0, MM_TOL);
    assert_double_equal(uwmp_ws_point_distance_mm(&ws, (double[3]){13, 5, 5}), 3.0, MM_TOL);
    assert_double_equal(uwmp_ws_point_distance_mm(&ws, (double[3]){13, 14, 5}), 5.0, MM_TOL);
}

/* problem-format.md: a box marks every cube whose interior it overlaps. */
static void test_box_marking_rules(void **state)
{
    (void)state;
    small_scene(10, -1000, 1000);
    add_box(330, -480, 440, 370, -450, 460); /* exactly cubes 33..36, -48..-46, 44..45 */
    build();
    assert_int_equal(ws.num_cubes, 24);
    assert_true(uwmp_ws_is_obstacle(&ws, (int32_t[3]){33, -48, 44}));
    assert_true(uwmp_ws_is_obstacle(&ws, (int32_t[3]){36, -46, 45}));
    assert_false(uwmp_ws_is_obstacle(&ws, (int32_t[3]){37, -46, 45}));
    assert_false(uwmp_ws_is_obstacle(&ws, (int32_t[3]){33, -45, 44}));

    small_scene(10, -1000, 1000);
    add_box(100, 100, 100, 100, 120, 120); /* zero thickness on the face x = 100 */
    build();
    assert_int_equal(ws.num_cubes, 0);

    small_scene(10, -1000, 1000);
    add_box(105, 100, 100, 105, 110, 110); /* a thin plate inside cube 10 */
    build();
    assert_int_equal(ws.num_cubes, 1);
    assert_true(uwmp_ws_is_obstacle(&ws, (int32_t[3]){10, 10, 10}));

    small_scene(10, -1000, 1000);
    add_box(990, 0, 0, 1200, 10, 10);  /* half outside: clipped to the grid */
    add_box(2000, 0, 0, 3000, 10, 10); /* wholly outside: counted, marks nothing */
    add_cube(99, 0, 0);                /* the same cube again: counted once */
    build();
    assert_int_equal(ws.num_cubes, 1);
    assert_int_equal(ws.num_boxes_outside, 1);
}

static void test_domains_are_26_connected(void **state)
{
    (void)state;
    small_scene(10, -500, 500);
    add_cube(0, 0, 0);
    add_cube(1, 1, 1); /* corner-touching: same domain */
    add_cube(3, 1, 1); /* one free cube between: a new domain */
    add_cube(-5, -5, -5);
    build();
    assert_int_equal(ws.num_domains, 3);
    assert_int_equal(uwmp_ws_domain_of(&ws, (int32_t[3]){0, 0, 0}),
                     uwmp_ws_domain_of(&ws, (int32_t[3]){1, 1, 1}));
    assert_int_not_equal(uwmp_ws_domain_of(&ws, (int32_t[3]){1, 1, 1}),
                         uwmp_ws_domain_of(&ws, (int32_t[3]){3, 1, 1}));
    assert_int_equal(uwmp_ws_domain_of(&ws, (int32_t[3]){2, 1, 1}), -1);
    int32_t total = 0;
    for (int32_t d = 0; d < ws.num_domains; d++)
        total += ws.domains[d].num_cubes;
    assert_int_equal(total, 4);
}

/* A 3x3x3 block has 26 outer cubes; its centre is not outer. */
static void test_outer_cubes(void **state)
{
    (void)state;
    small_scene(10, -500, 500);
    add_box(0, 0, 0, 30, 30, 30);
    build();
    assert_int_equal(ws.num_domains, 1);
    assert_int_equal(ws.domains[0].num_cubes, 27);
    assert_int_equal(ws.domains[0].num_surface, 26);
    for (int32_t k = 0; k < ws.num_surface; k++) {
        int32_t c[3];
        uwmp_ws_field_cube(&ws, ws.surface[k], c);
        assert_false(c[0] == 1 && c[1] == 1 && c[2] == 1);
    }
}

/* A random scene: every field cell's distance equals brute force over all
 * obstacle cubes, and the penalty equals eq. (1)'s f2 from brute-force
 * per-domain distances. */
static void random_scene(uwmp_rng_t *rng, double c)
{
    small_scene(c, -300, 300);
    scene.bounds_max_mm[2] = 200; /* not a cube: different axis lengths */
    const int nbox = 1 + (int)uwmp_rng_below(rng, 4);
    for (int b = 0; b < nbox; b++) {
        double lo[3], hi[3];
        for (int a = 0; a < 3; a++) {
            lo[a] = -250 + 450 * uwmp_rng_uniform(rng);
            hi[a] = lo[a] + 60 * uwmp_rng_uniform(rng);
        }
        add_box(lo[0], lo[1], lo[2], hi[0], hi[1], hi[2]);
    }
    int32_t lo[3], hi[3];
    assert_int_equal(uwmp_scene_grid_range(&scene, lo, hi), UWMP_OK);
    const int ncube = (int)uwmp_rng_below(rng, 12);
    for (int i = 0; i < ncube; i++) {
        int32_t q[3];
        for (int a = 0; a < 3; a++)
            q[a] = lo[a] + (int32_t)uwmp_rng_below(rng, (uint64_t)(hi[a] - lo[a] + 1));
        add_cube(q[0], q[1], q[2]);
    }
}

static void test_fields_match_brute_force(void **state)
{
    (void)state;
    uwmp_rng_t rng;
    uwmp_rng_seed(&rng, 2026);
    long checked = 0;
    for (int trial = 0; trial < 12; trial++) {
        const double c = trial % 3 == 0 ? 10.0 : trial % 3 == 1 ? 7.5 : 20.0;
        random_scene(&rng, c);
        build();
        assert_true(ws.num_cubes > 0);
        const double R = ws.options.influence_mm, range = ws.options.range_mm;
        for (int64_t i = 0; i < ws.field_cells; i += 7) { /* every 7th cell */
            int32_t p[3];
            uwmp_ws_field_cube(&ws, (int32_t)i, p);
            double best = 1e300, f2 = 0.0;
            int terms = 0;
            for (int32_t d = 0; d < ws.num_domains; d++) {
                double dd = 1e300;
                const uwmp_domain_t *dom = &ws.domains[d];
                for (int32_t k = 0; k < dom->num_cubes; k++) {
                    int32_t q[3];
                    uwmp_ws_field_cube(&ws, ws.cubes[dom->first_cube + k], q);
                    const double v = centre_to_cube_mm(p, q, c);
                    dd = v < dd ? v : dd;
                }
                assert_double_equal(uwmp_ws_domain_distance_mm(&ws, p, d), dd, MM_TOL);
                best = dd < best ? dd : best;
                if (dd < R) {
                    f2 += R * (1 - dd / R) * (1 - dd / R);
                    terms++;
                }
            }
            const double expect = best < range ? best : range;
            assert_double_equal(uwmp_ws_clearance_mm(&ws, p), expect, MM_TOL);
            assert_double_equal(uwmp_ws_penalty_mm(&ws, p), f2, PEN_TOL(terms));
            checked++;
        }
    }
    assert_true(checked > 10000);
}

/* The point query is a lower bound within cube_mm*sqrt(3) of the truth. */
static void test_point_clearance_bound(void **state)
{
    (void)state;
    uwmp_rng_t rng;
    uwmp_rng_seed(&rng, 99);
    random_scene(&rng, 10.0);
    build();
    for (int i = 0; i < 5000; i++) {
        double p[3];
        for (int a = 0; a < 3; a++)
            p[a] = -350 + 700 * uwmp_rng_uniform(&rng); /* some outside the grid */
        const double exact = uwmp_ws_point_distance_mm(&ws, p);
        const double bound = uwmp_ws_point_clearance_mm(&ws, p);
        const double capped = exact < ws.options.range_mm ? exact : ws.options.range_mm;
        assert_true(bound <= capped + MM_TOL);
        if (exact < ws.options.range_mm - 20 && uwmp_ws_cube_of_point(&ws, p, (int32_t[3]){0}))
            assert_true(bound >= exact - 10.0 * sqrt(3) - MM_TOL);
    }
}

/* d2q >= threshold(mm) exactly when clearance_mm >= mm. */
/* The tabled d2q-to-mm conversion is the formula's value to the bit,
 * inside the table and beyond it, at several cube sizes. */
static void test_d2q_mm_table(void **state)
{
    (void)state;
    const double sizes[] = {10.0, 7.5, 2.0, 0.7};
    for (int k = 0; k < 4; k++) {
        small_scene(sizes[k], -100, 100);
        build();
        for (uint32_t q = 0; q < 3u * UWMP_WS_DIST_TABLE; q += q < UWMP_WS_DIST_TABLE + 8 ? 1u : 97u) {
            const double want = sqrt((double)q) * 0.5 * ws.cube_mm, got = uwmp_ws_d2q_mm(&ws, q);
            if (memcmp(&want, &got, sizeof want) != 0)
                fail_msg("cube %g mm, d2q %u: %.17g, want %.17g", ws.cube_mm, q, got, want);
        }
    }
}

static void test_threshold_agrees_with_clearance(void **state)
{
    (void)state;
    small_scene(10, -1000, 1000);
    add_cube(0, 0, 0);
    build();
    const double mms[] = {0.0, 4.9, 5.0, 5.1, 49.999, 50.0, 50.001, 70.71, 120.0, 199.0};
    for (size_t m = 0; m < sizeof mms / sizeof mms[0]; m++) {
        const uint32_t t = uwmp_ws_d2q_threshold(&ws, mms[m]);
        for (int32_t x = 0; x < 25; x++)
            for (int32_t y = 0; y < 25; y += 3) {
                const int32_t cube[3] = {x, y, 1};
                assert_int_equal(uwmp_ws_d2q(&ws, cube) >= t, uwmp_ws_clearance_mm(&ws, cube) >= mms[m]);
            }
    }
}

static void test_capacity_faults_name_the_field(void **state)
{
    (void)state;
    /* Obstacles at opposite corners of a large grid: the field box exceeds
     * UWMP_MAX_FIELD_AXIS cubes along x. */
    small_scene(2, -800, 800);
    add_cube(-400, 0, 0);
    add_cube(399, 0, 0);
    uwmp_fault_t f;
    assert_int_equal(uwmp_ws_build(&ws, &scene, NULL, &f), UWMP_ERR_CAPACITY);
    assert_string_equal(f.field, "cube");
    assert_int_equal(ws.num_cubes, 0); /* empty but usable */
    assert_double_equal(uwmp_ws_clearance_mm(&ws, (int32_t[3]){0, 0, 0}), ws.options.range_mm, 0);

    /* Cubes so small that the 200 mm range is beyond what a stored
     * distance holds: refused, naming cube_mm and the build option (the
     * smallest cube that fits is 200 / (sqrt(61438) / 2) = 1.61 mm at 16
     * bits). */
    small_scene(1, -100, 100); /* no obstacles, no field: any cube size */
    assert_int_equal(uwmp_ws_build(&ws, &scene, NULL, &f), UWMP_OK);
    edited = scene;
    add_cube(0, 0, 0);
    if (UWMP_D2Q_BITS == 16) { /* the update to a scene with an obstacle says so too */
        bool incremental = true;
        assert_int_equal(uwmp_ws_update(&ws, &edited, &scene, NULL, &incremental, &f),
                         UWMP_ERR_CAPACITY);
        assert_false(incremental);
        assert_string_equal(f.field, "cube_mm");
        assert_int_equal(uwmp_ws_build(&ws, &scene, NULL, &f), UWMP_ERR_CAPACITY);
        assert_string_equal(f.field, "cube_mm");
        assert_non_null(strstr(f.message, "UWMP_D2Q_BITS=32"));
        const double smallest = 200.0 / (0.5 * sqrt((double)UWMP_WS_D2Q_STORE_MAX));
        small_scene(smallest * 0.9999, -100, 100);
        add_cube(0, 0, 0);
        assert_int_equal(uwmp_ws_build(&ws, &scene, NULL, &f), UWMP_ERR_CAPACITY);
        small_scene(smallest * 1.0001, -100, 100);
        add_cube(0, 0, 0);
    }
    assert_int_equal(uwmp_ws_build(&ws, &scene, NULL, &f), UWMP_OK);
    assert_true(ws.d2q_cap <= UWMP_WS_D2Q_STORE_MAX);

    /* An invalid scene is refused by the one validation. */
    small_scene(10, -100, 100);
    add_box(0, 0, 0, -10, 10, 10);
    assert_int_equal(uwmp_ws_build(&ws, &scene, NULL, &f), UWMP_ERR_EMPTY_BOX);
    assert_string_equal(f.field, "box_mm");
    assert_int_equal(f.index, 0);
}

/* ---- incremental updates (uwmp_ws_update) ---- */

static uwmp_workspace_t full_ws; /* the reference: a full build of the edited scene */
static uwmp_planner_t planner;
static uwmp_trajectory_t traj_incremental;

/* f2 of eq. (1) (penalty.h) in every plane of the field box, along every
 * axis, compared to the bit. */
static void assert_same_penalty(const uwmp_workspace_t *a, const uwmp_workspace_t *b)
{
    static uwmp_penalty_cache_t ca, cb;
    uwmp_penalty_cache_reset(&ca, a);
    uwmp_penalty_cache_reset(&cb, b);
    for (int axis = 0; axis < 3; axis++)
        for (int32_t k = 0; k < a->field_dims[axis]; k++) {
            const uwmp_penalty_slice_t *sa = uwmp_penalty_slice(&ca, axis, a->field_lo[axis] + k);
            const uwmp_penalty_slice_t *sb = uwmp_penalty_slice(&cb, axis, b->field_lo[axis] + k);
            assert_int_equal(sa->nu, sb->nu);
            assert_int_equal(sa->nv, sb->nv);
            for (int64_t i = 0; i < (int64_t)sa->nu * sa->nv; i++)
                if (sa->units[i] != sb->units[i])
                    fail_msg("f2 axis %d plane %d cell %lld: %u/%u units", axis, (int)sa->plane,
                             (long long)i, (unsigned)sa->units[i], (unsigned)sb->units[i]);
        }
}

/* Every field a full build sets, compared to the bit. */
static void assert_same_workspace(const uwmp_workspace_t *a, const uwmp_workspace_t *b)
{
    assert_int_equal(a->field_cells, b->field_cells);
    assert_memory_equal(a->field_lo, b->field_lo, sizeof a->field_lo);
    assert_memory_equal(a->field_dims, b->field_dims, sizeof a->field_dims);
    assert_memory_equal(a->grid_lo, b->grid_lo, sizeof a->grid_lo);
    assert_memory_equal(a->grid_hi, b->grid_hi, sizeof a->grid_hi);
    assert_int_equal(a->d2q_cap, b->d2q_cap);
    assert_int_equal(a->num_boxes_outside, b->num_boxes_outside);
    assert_int_equal(a->num_cubes, b->num_cubes);
    assert_int_equal(a->num_surface, b->num_surface);
    assert_int_equal(a->num_domains, b->num_domains);
    assert_memory_equal(a->domains, b->domains, (size_t)a->num_domains * sizeof a->domains[0]);
    assert_memory_equal(a->cubes, b->cubes, (size_t)a->num_cubes * sizeof a->cubes[0]);
    assert_memory_equal(a->surface, b->surface, (size_t)a->num_surface * sizeof a->surface[0]);
    if (a->field_cells == 0)
        return;
    assert_memory_equal(a->obstacle_lo, b->obstacle_lo, sizeof a->obstacle_lo);
    assert_memory_equal(a->obstacle_hi, b->obstacle_hi, sizeof a->obstacle_hi);
    for (int64_t i = 0; i < a->field_cells; i++) /* every cell, with its index on failure */
        if (a->cell[i] != b->cell[i])
            fail_msg("field cell %lld: cell (d2q or label) %u/%u", (long long)i, (unsigned)a->cell[i],
                     (unsigned)b->cell[i]);
    assert_memory_equal(a->domain_entries, b->domain_entries,
                        (size_t)a->num_domains * sizeof a->domain_entries[0]);
    assert_same_penalty(a, b);
}

static void random_box(uwmp_rng_t *rng, uwmp_box_t *b, double lo_mm, double span_mm, double size_mm)
{
    for (int a = 0; a < 3; a++) {
        b->min_mm[a] = lo_mm + span_mm * uwmp_rng_uniform(rng);
        b->max_mm[a] = b->min_mm[a] + 5.0 + size_mm * uwmp_rng_uniform(rng);
    }
}

/* One to three edits of scene into edited: a box moved (by up to 40 mm,
 * along one axis or all three), a box added, a box removed. */
static int random_edit(uwmp_rng_t *rng, const uwmp_scene_t *from, uwmp_scene_t *to, double lo_mm,
                       double span_mm)
{
    *to = *from;
    const int edits = 1 + (int)uwmp_rng_below(rng, 3);
    for (int k = 0; k < edits; k++) {
        const uint64_t what = uwmp_rng_below(rng, 4);
        if ((what <= 1 && to->num_boxes > 0) || to->num_boxes >= UWMP_MAX_SCENE_BOXES) { /* move */
            uwmp_box_t *b = &to->boxes[uwmp_rng_below(rng, (uint64_t)to->num_boxes)];
            const int axis = (int)uwmp_rng_below(rng, 4); /* 3: every axis */
            for (int a = 0; a < 3; a++)
                if (axis == 3 || axis == a) {
                    const double d = -40.0 + 80.0 * uwmp_rng_uniform(rng);
                    b->min_mm[a] += d;
                    b->max_mm[a] += d;
                }
        } else if (what == 2 || to->num_boxes <= 1) { /* add, at a random place in the list */
            const int32_t at = (int32_t)uwmp_rng_below(rng, (uint64_t)to->num_boxes + 1);
            memmove(&to->boxes[at + 1], &to->boxes[at],
                    (size_t)(to->num_boxes - at) * sizeof to->boxes[0]);
            random_box(rng, &to->boxes[at], lo_mm, span_mm, 50.0);
            to->num_boxes++;
        } else { /* remove */
            const int32_t at = (int32_t)uwmp_rng_below(rng, (uint64_t)to->num_boxes);
            memmove(&to->boxes[at], &to->boxes[at + 1],
                    (size_t)(to->num_boxes - at - 1) * sizeof to->boxes[0]);
            to->num_boxes--;
        }
    }
    return edits;
}

/* Random scenes, random move/add/remove edits: the update gives the full
 * build's workspace to the bit, and it did work in place for most edits
 * (the rest fell back: field box changed, or nothing in the grid). */
static void test_update_equals_full_build(void **state)
{
    (void)state;
    uwmp_rng_t rng;
    uwmp_rng_seed(&rng, 4242);
    int in_place = 0, trials = 0;
    for (int trial = 0; trial < 60; trial++) {
        const double c = trial % 3 == 0 ? 10.0 : trial % 3 == 1 ? 7.5 : 20.0;
        random_scene(&rng, c);
        uwmp_fault_t f;
        assert_int_equal(uwmp_ws_build(&ws, &scene, NULL, &f), UWMP_OK);
        for (int step = 0; step < 4; step++) { /* a chain of edits, each from the last */
            random_edit(&rng, &scene, &edited, -250, 450);
            bool incremental = false;
            assert_int_equal(uwmp_ws_update(&ws, &scene, &edited, NULL, &incremental, &f), UWMP_OK);
            assert_int_equal(uwmp_ws_build(&full_ws, &edited, NULL, &f), UWMP_OK);
            assert_same_workspace(&ws, &full_ws);
            in_place += incremental;
            trials++;
            scene = edited;
        }
    }
    printf("workspace update: %d of %d random edits in place, every one identical to a full build\n",
           in_place, trials);
    assert_true(in_place * 2 > trials);
}

/* Clutter: many small boxes near each other (domains merging and
 * splitting as boxes move), one box moved at a time, 30 mm. */
static void test_update_clutter_moves(void **state)
{
    (void)state;
    uwmp_rng_t rng;
    uwmp_rng_seed(&rng, 77);
    int in_place = 0;
    for (int trial = 0; trial < 6; trial++) {
        small_scene(10, -600, 600);
        for (int b = 0; b < 40; b++)
            random_box(&rng, &scene.boxes[scene.num_boxes++], -200, 250, 40.0);
        uwmp_fault_t f;
        assert_int_equal(uwmp_ws_build(&ws, &scene, NULL, &f), UWMP_OK);
        for (int step = 0; step < 10; step++) {
            edited = scene;
            uwmp_box_t *b = &edited.boxes[uwmp_rng_below(&rng, (uint64_t)edited.num_boxes)];
            const int axis = (int)uwmp_rng_below(&rng, 3);
            const double d = uwmp_rng_below(&rng, 2) ? 30.0 : -30.0;
            b->min_mm[axis] += d;
            b->max_mm[axis] += d;
            bool incremental = false;
            assert_int_equal(uwmp_ws_update(&ws, &scene, &edited, NULL, &incremental, &f), UWMP_OK);
            assert_int_equal(uwmp_ws_build(&full_ws, &edited, NULL, &f), UWMP_OK);
            assert_same_workspace(&ws, &full_ws);
            in_place += incremental;
            scene = edited;
        }
    }
    assert_true(in_place >= 40); /* of 60 */
}

/* Changes the update must refuse (and then build whole): another cube
 * size, other explicit cubes, more changed boxes than it takes. */
static void test_update_falls_back(void **state)
{
    (void)state;
    uwmp_fault_t f;
    bool incremental = true;
    small_scene(10, -500, 500);
    add_box(0, 0, 0, 50, 50, 50);
    build();
    edited = scene;
    edited.cube_mm = 12.5;
    assert_int_equal(uwmp_ws_update(&ws, &scene, &edited, NULL, &incremental, &f), UWMP_OK);
    assert_false(incremental);
    assert_double_equal(ws.cube_mm, 12.5, 0);
    build();
    edited = scene;
    edited.cubes[edited.num_cubes][0] = edited.cubes[edited.num_cubes][1] =
        edited.cubes[edited.num_cubes][2] = 1;
    edited.num_cubes++;
    assert_int_equal(uwmp_ws_update(&ws, &scene, &edited, NULL, &incremental, &f), UWMP_OK);
    assert_false(incremental);
    assert_int_equal(uwmp_ws_build(&full_ws, &edited, NULL, &f), UWMP_OK);
    assert_same_workspace(&ws, &full_ws);
    build();
    edited = scene;
    for (int i = 0; i <= UWMP_WS_UPDATE_MAX_CHANGES; i++) { /* one more than it takes */
        uwmp_box_t *b = &edited.boxes[edited.num_boxes++];
        *b = edited.boxes[0];
        b->min_mm[0] += 10.0 * (i + 1);
        b->max_mm[0] += 10.0 * (i + 1);
    }
    assert_int_equal(uwmp_ws_update(&ws, &scene, &edited, NULL, &incremental, &f), UWMP_OK);
    assert_false(incremental);
    assert_int_equal(uwmp_ws_build(&full_ws, &edited, NULL, &f), UWMP_OK);
    assert_same_workspace(&ws, &full_ws);
    /* An invalid scene: the full build's error, the workspace empty. */
    build();
    edited = scene;
    edited.boxes[0].max_mm[0] = -100;
    assert_int_equal(uwmp_ws_update(&ws, &scene, &edited, NULL, &incremental, &f), UWMP_ERR_EMPTY_BOX);
    assert_false(incremental);
    assert_int_equal(ws.num_cubes, 0);
}

/* The planner's scene load uses the update: a moving obstacle on Table I's
 * frame, replanned after every move, gives the bytes of a plan after a
 * full load (times aside; a clock that never advances, so no deadline). */
static void test_planner_plans_equal_after_update(void **state)
{
    (void)state;
    uwmp_fault_t f;
    assert_int_equal(uwmp_planner_init(&planner, NULL, &f), UWMP_OK);
    chk_fake_clock_t fc;
    uwmp_clock_t clock;
    chk_fake_clock(&fc, &clock, 0, 0, 0);
    uwmp_request_t req;
    uwmp_request_default(&req);
    const double start[3] = {405, -295, 605}, goal[3] = {255, -795, 155};
    memcpy(req.start_mm, start, sizeof start);
    memcpy(req.goal_mm, goal, sizeof goal);
    req.settings.population = 60;
    req.settings.generations = 60;
    req.settings.theta3_samples = 36;
    uwmp_scene_default(&scene);
    const double lo[3] = {-1000, -1000, -200}, hi[3] = {1000, 1000, 1200};
    memcpy(scene.bounds_min_mm, lo, sizeof lo);
    memcpy(scene.bounds_max_mm, hi, sizeof hi);
    add_box(330, -480, 440, 370, -450, 460); /* Table I's two boxes */
    add_box(280, -650, 290, 320, -620, 310);
    assert_int_equal(uwmp_planner_set_scene(&planner, &scene, &f), UWMP_OK);
    uwmp_rng_t rng;
    uwmp_rng_seed(&rng, 5);
    int ok = 0;
    for (int step = 0; step < 12; step++) {
        random_edit(&rng, &scene, &edited, 150, 300);
        assert_int_equal(uwmp_planner_set_scene(&planner, &edited, &f),
                         UWMP_OK); /* in place when it can */
        const uwmp_status_t st = uwmp_planner_plan(&planner, &req, &clock);
        traj_incremental = planner.traj;
        planner.have_scene = false; /* the next load is whole */
        assert_int_equal(uwmp_planner_set_scene(&planner, &edited, &f), UWMP_OK);
        assert_int_equal(uwmp_planner_plan(&planner, &req, &clock), st);
        ok += st == UWMP_STATUS_OK;
        traj_incremental.plan_us = traj_incremental.path_us = traj_incremental.posture_us = 0;
        planner.traj.plan_us = planner.traj.path_us = planner.traj.posture_us = 0;
        assert_memory_equal(&traj_incremental, &planner.traj,
                            offsetof(uwmp_trajectory_t, waypoint) +
                                (size_t)planner.traj.num_waypoints * sizeof planner.traj.waypoint[0]);
        assert_memory_equal(&traj_incremental.plan_us, &planner.traj.plan_us,
                            sizeof planner.traj - offsetof(uwmp_trajectory_t, plan_us));
        scene = edited;
    }
    assert_true(ok >= 3); /* the comparison covered real plans, not only refusals */
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_empty_scene),
        cmocka_unit_test(test_distance_definition),
        cmocka_unit_test(test_box_marking_rules),
        cmocka_unit_test(test_domains_are_26_connected),
        cmocka_unit_test(test_outer_cubes),
        cmocka_unit_test(test_fields_match_brute_force),
        cmocka_unit_test(test_point_clearance_bound),
        cmocka_unit_test(test_d2q_mm_table),
        cmocka_unit_test(test_threshold_agrees_with_clearance),
        cmocka_unit_test(test_capacity_faults_name_the_field),
        cmocka_unit_test(test_update_equals_full_build),
        cmocka_unit_test(test_update_clutter_moves),
        cmocka_unit_test(test_update_falls_back),
        cmocka_unit_test(test_planner_plans_equal_after_update),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
