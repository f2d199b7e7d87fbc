/* f2 of eq. (1) on demand (penalty.h): a plane's slice equals the cube by
 * cube value to the bit, along every axis, for closed-form domains and
 * for domains that need a transform; the cache gives the same slice back
 * after it evicted it; planes without obstacles nearby are 0. (The cube
 * by cube value against eq. (1) in floating point: test_workspace.) */
#include <math.h>
#include <string.h>

#include "support/uwmp_test.h"
#include "support/scene_build.h"

#include "uwmp/penalty.h"
#include "uwmp/rng.h"
#include "uwmp/workspace.h"

static uwmp_workspace_t ws;
static uwmp_scene_t scene;
static uwmp_penalty_cache_t cache;

static void begin_scene(double cube_mm)
{
    uwmp_scene_default(&scene);
    scene.cube_mm = cube_mm;
    for (int a = 0; a < 3; a++) {
        scene.bounds_min_mm[a] = -300.0;
        scene.bounds_max_mm[a] = 300.0;
    }
    scene.bounds_max_mm[2] = 200.0; /* axes of different lengths */
}

static void build(const uwmp_ws_options_t *o)
{
    uwmp_fault_t f;
    if (uwmp_ws_build(&ws, &scene, o, &f) != UWMP_OK)
        fail_msg("build failed: %s: %s", f.field, f.message);
    uwmp_penalty_cache_reset(&cache, &ws);
}

/* A few random boxes, some overlapping (domains of several entries), and
 * a chain of touching boxes (one domain of more entries than the closed
 * form takes: a transform), and explicit cubes. */
static void random_scene(uwmp_rng_t *rng)
{
    const int nbox = 2 + (int)uwmp_rng_below(rng, 5);
    for (int b = 0; b < nbox; b++) {
        double lo[3], hi[3];
        for (int a = 0; a < 3; a++) {
            lo[a] = -250.0 + 400.0 * uwmp_rng_uniform(rng);
            hi[a] = lo[a] + 10.0 + 70.0 * uwmp_rng_uniform(rng);
        }
        test_add_box(&scene, lo[0], lo[1], lo[2], hi[0], hi[1], hi[2]);
    }
    double x = -200.0 + 100.0 * uwmp_rng_uniform(rng), z = -100.0 + 50.0 * uwmp_rng_uniform(rng);
    for (int k = 0; k < UWMP_WS_CLOSED_FORM_ENTRIES + 2;
         k++) { /* a staircase: each box touches the last */
        test_add_box(&scene, x, -50.0, z, x + 30.0, 20.0, z + 30.0);
        x += 25.0;
        z += 15.0;
    }
    int32_t lo[3], hi[3];
    assert_int_equal(uwmp_scene_grid_range(&scene, lo, hi), UWMP_OK);
    const int ncube = (int)uwmp_rng_below(rng, 10);
    for (int i = 0; i < ncube; i++) {
        for (int a = 0; a < 3; a++)
            scene.cubes[scene.num_cubes][a] = lo[a] + (int32_t)uwmp_rng_below(
                                                          rng, (uint64_t)(hi[a] - lo[a] + 1));
        scene.num_cubes++;
    }
}

static int32_t transform_domains(void)
{
    int32_t n = 0;
    for (int32_t d = 0; d < ws.num_domains; d++)
        n += ws.domain_entries[d] > UWMP_WS_CLOSED_FORM_ENTRIES;
    return n;
}

/* Every plane of the grid along axis, each slice cell against the cube's
 * own value; returns the cells compared with a term. */
static int64_t check_axis(int axis)
{
    int64_t nonzero = 0;
    for (int32_t plane = ws.grid_lo[axis]; plane <= ws.grid_hi[axis]; plane++) {
        const uwmp_penalty_slice_t *s = uwmp_penalty_slice(&cache, axis, plane);
        assert_int_equal(s->axis, axis);
        assert_int_equal(s->plane, plane);
        const int32_t local = plane - ws.field_lo[axis];
        if (local < 0 || local >= ws.field_dims[axis]) {
            assert_int_equal(s->nu, 0); /* outside the field box: f2 is 0 */
            continue;
        }
        for (int32_t v = 0; v < s->nv; v++)
            for (int32_t u = 0; u < s->nu; u++) {
                int32_t c[3];
                c[axis] = plane;
                c[s->au] = s->lo_u + u;
                c[s->av] = s->lo_v + v;
                const uint32_t want = uwmp_penalty_units(&ws, c);
                const uint32_t got = uwmp_penalty_slice_units(s, c);
                if (got != want)
                    fail_msg("axis %d cube (%d, %d, %d): slice %u units, cube %u", axis, c[0], c[1],
                             c[2], got, want);
                nonzero += got > 0;
            }
    }
    return nonzero;
}

static void test_slices_equal_cubes(void **state)
{
    (void)state;
    uwmp_rng_t rng;
    uwmp_rng_seed(&rng, 13);
    int64_t nonzero = 0;
    int32_t transforms = 0;
    for (int trial = 0; trial < 6; trial++) {
        begin_scene(trial % 2 ? 10.0 : 12.5);
        random_scene(&rng);
        build(NULL);
        transforms += transform_domains();
        for (int axis = 0; axis < 3; axis++)
            nonzero += check_axis(axis);
    }
    assert_true(transforms >= 6); /* the staircases took the transform */
    assert_true(nonzero > 100000);
}

/* A domain that needs a transform and has no other near it takes its
 * terms from the distance field: the same bits as cube by cube; and one
 * with another domain near it does not. */
static void test_isolated_domain_from_field(void **state)
{
    (void)state;
    begin_scene(10.0);
    double x = -250.0, z = -150.0;
    for (int k = 0; k < UWMP_WS_CLOSED_FORM_ENTRIES + 3; k++) { /* a staircase far from the rest */
        test_add_box(&scene, x, -250.0, z, x + 30.0, -220.0, z + 30.0);
        x += 25.0;
        z += 15.0;
    }
    for (int i = 0; i < 6; i++) { /* a lump of explicit cubes, near a box: not isolated */
        scene.cubes[scene.num_cubes][0] = 15 + i % 3;
        scene.cubes[scene.num_cubes][1] = 15 + i / 3;
        scene.cubes[scene.num_cubes][2] = 10;
        scene.num_cubes++;
    }
    test_add_box(&scene, 190.0, 150.0, 100.0, 230.0, 190.0, 140.0);
    build(NULL);
    int32_t isolated = 0, transforms = 0;
    for (int32_t d = 0; d < ws.num_domains; d++) {
        transforms += ws.domain_entries[d] > UWMP_WS_CLOSED_FORM_ENTRIES;
        isolated += cache.isolated[d];
    }
    assert_int_equal(transforms, 2);
    assert_int_equal(isolated, 1);
    int64_t nonzero = 0;
    for (int axis = 0; axis < 3; axis++)
        nonzero += check_axis(axis);
    assert_true(nonzero > 1000);
}

/* A plane asked for again after the cache evicted it: the same values. */
static void test_cache_evicts_and_recomputes(void **state)
{
    (void)state;
    uwmp_rng_t rng;
    uwmp_rng_seed(&rng, 7);
    begin_scene(10.0);
    random_scene(&rng);
    build(NULL);
    const int axis = 1;
    const int32_t plane = ws.field_lo[axis] + ws.field_dims[axis] / 2;
    static uint16_t first[UWMP_PENALTY_SLICE_CELLS];
    const uwmp_penalty_slice_t *s = uwmp_penalty_slice(&cache, axis, plane);
    const size_t bytes = (size_t)s->nu * (size_t)s->nv * sizeof first[0];
    memcpy(first, s->units, bytes);
    assert_int_equal(cache.built, 1);
    assert_ptr_equal(uwmp_penalty_slice(&cache, axis, plane), s); /* found, not computed */
    assert_int_equal(cache.built, 1);
    for (int32_t k = 1; k <= UWMP_PENALTY_MAX_SLICES; k++) /* enough to evict it */
        uwmp_penalty_slice(&cache, axis,
                           ws.field_lo[axis] + (ws.field_dims[axis] / 2 + k) % ws.field_dims[axis]);
    const int64_t before = cache.built;
    s = uwmp_penalty_slice(&cache, axis, plane);
    assert_int_equal(cache.built, before + 1);
    assert_memory_equal(s->units, first, bytes);
}

/* A field box of the largest kind: its z planes fill the pool alone (one
 * slot), so every other plane evicts the last, and values come back. */
static void test_one_slot_pool(void **state)
{
    (void)state;
    begin_scene(10.0);
    for (int a = 0; a < 3; a++) {
        scene.bounds_min_mm[a] = -2500.0;
        scene.bounds_max_mm[a] = 2500.0;
    }
    test_add_box(&scene, -1700.0, -1700.0, 0.0, -1680.0, -1680.0, 20.0);
    test_add_box(&scene, 1680.0, 1680.0, 0.0, 1700.0, 1700.0, 20.0);
    test_add_box(&scene, -1700.0, 1680.0, 0.0, -1680.0, 1700.0, 20.0);
    build(NULL);
    assert_int_equal(cache.num_slots, 1);
    const int32_t a[3] = {-171, -171, 1}, b[3] = {-171, 170, 1};
    const uint32_t ua = uwmp_penalty_units(&ws, a), ub = uwmp_penalty_units(&ws, b);
    assert_true(ua > 0 && ub > 0);
    assert_int_equal(uwmp_penalty_slice_units(uwmp_penalty_slice(&cache, 2, 1), a), ua);
    assert_int_equal(uwmp_penalty_slice_units(uwmp_penalty_slice(&cache, 2, 2), b),
                     uwmp_penalty_units(&ws, (int32_t[3]){-171, 170, 2}));
    assert_int_equal(uwmp_penalty_slice_units(uwmp_penalty_slice(&cache, 2, 1), b), ub);
    assert_int_equal(cache.built, 3);
}

/* No influence radius: f2 is 0 everywhere; no obstacles: no field at all. */
static void test_zero_cases(void **state)
{
    (void)state;
    begin_scene(10.0);
    test_add_box(&scene, -50.0, -50.0, -50.0, 50.0, 50.0, 50.0);
    uwmp_ws_options_t o;
    uwmp_ws_options_default(&o);
    o.influence_mm = 0.0;
    build(&o);
    const uwmp_penalty_slice_t *s = uwmp_penalty_slice(&cache, 2, 0);
    assert_true(s->nu > 0);
    for (int64_t i = 0; i < (int64_t)s->nu * s->nv; i++)
        assert_int_equal(s->units[i], 0);
    const int32_t inside[3] = {0, 0, 0};
    assert_double_equal(uwmp_ws_penalty_mm(&ws, inside), 0.0, 0.0);

    begin_scene(10.0);
    build(NULL);
    s = uwmp_penalty_slice(&cache, 1, 0);
    assert_int_equal(s->nu, 0);
    assert_int_equal(uwmp_penalty_units(&ws, inside), 0);
}

/* A lone box: its term is R (UWMP_WS_PENALTY_UNITS units) in its own
 * cubes, eq. (1)'s R (1 - d / R)^2 outside, 0 from R on. */
static void test_lone_box_terms(void **state)
{
    (void)state;
    begin_scene(10.0);
    test_add_box(&scene, 1.0, 1.0, 1.0, 29.0, 29.0, 29.0); /* cubes 0 .. 2 */
    build(NULL);
    const double R = ws.options.influence_mm;
    const int32_t in[3] = {1, 1, 1};
    assert_int_equal(uwmp_penalty_slice_units(uwmp_penalty_slice(&cache, 0, 1), in),
                     UWMP_WS_PENALTY_UNITS);
    for (int32_t x = 3; x < 16; x++) {
        const int32_t c[3] = {x, 1, 1};
        const double d = uwmp_ws_domain_distance_mm(&ws, c, 0);
        assert_double_equal(d, (x - 2.5) * 10.0, 1e-9);
        const double want = d < R ? R * (1.0 - d / R) * (1.0 - d / R) : 0.0;
        assert_double_equal(uwmp_ws_penalty_mm(&ws, c), want, 0.5 * ws.penalty_unit_mm + 1e-9);
        const uwmp_penalty_slice_t *s = uwmp_penalty_slice(&cache, 0, x);
        assert_int_equal(uwmp_penalty_slice_units(s, c), uwmp_penalty_units(&ws, c));
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_slices_equal_cubes),
        cmocka_unit_test(test_isolated_domain_from_field),
        cmocka_unit_test(test_cache_evicts_and_recomputes),
        cmocka_unit_test(test_one_slot_pool),
        cmocka_unit_test(test_zero_cases),
        cmocka_unit_test(test_lone_box_terms),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
