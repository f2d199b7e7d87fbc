/* Scene validation: the one check every entry point calls. */
#include <string.h>

#include "support/uwmp_test.h"
#include "uwmp/scene.h"

static uwmp_scene_t s;

static void valid_scene(void)
{
    uwmp_scene_default(&s);
    for (int a = 0; a < 3; a++) {
        s.bounds_min_mm[a] = -100;
        s.bounds_max_mm[a] = 100;
    }
}

static void expect_fault(uwmp_err_t err, const char *field, long index)
{
    uwmp_fault_t f;
    memset(&f, 0, sizeof f);
    assert_int_equal(uwmp_scene_validate(&s, &f), err);
    assert_string_equal(f.field, field);
    assert_int_equal(f.index, index);
    assert_true(strlen(f.message) > 0);
}

static void test_default_needs_bounds(void **state)
{
    (void)state;
    uwmp_scene_default(&s);
    expect_fault(UWMP_ERR_EMPTY_BOX, "bounds_mm", -1);
    valid_scene();
    assert_int_equal(uwmp_scene_validate(&s, NULL), UWMP_OK);
}

static void test_each_field_is_named(void **state)
{
    (void)state;
    valid_scene();
    s.cube_mm = 0;
    expect_fault(UWMP_ERR_RANGE, "cube_mm", -1);
    valid_scene();
    s.cube_mm = NAN;
    expect_fault(UWMP_ERR_NOT_FINITE, "cube_mm", -1);
    valid_scene();
    s.bounds_max_mm[2] = INFINITY;
    expect_fault(UWMP_ERR_NOT_FINITE, "bounds_mm", -1);
    valid_scene();
    s.base_pose[4] = NAN;
    expect_fault(UWMP_ERR_NOT_FINITE, "base_pose", -1);
    valid_scene();
    s.current_mps[0] = 1e6;
    expect_fault(UWMP_ERR_RANGE, "current_mps", -1);
    valid_scene();
    s.fluid_density = -1;
    expect_fault(UWMP_ERR_RANGE, "fluid_density", -1);
    valid_scene();
    s.num_boxes = UWMP_MAX_SCENE_BOXES + 1;
    expect_fault(UWMP_ERR_CAPACITY, "box_mm", -1);
    valid_scene();
    s.num_boxes = -3;
    expect_fault(UWMP_ERR_CAPACITY, "box_mm", -1);
    valid_scene();
    s.num_cubes = INT32_MAX;
    expect_fault(UWMP_ERR_CAPACITY, "cube", -1);
    valid_scene();
    s.num_boxes = 2;
    s.boxes[1].min_mm[0] = NAN;
    expect_fault(UWMP_ERR_NOT_FINITE, "box_mm", 1);
    valid_scene();
    s.num_cubes = 3;
    s.cubes[2][1] = 10; /* grid is -10..9 */
    expect_fault(UWMP_ERR_OUTSIDE, "cube", 2);
}

static void test_grid_range(void **state)
{
    (void)state;
    valid_scene();
    s.bounds_min_mm[0] = -95; /* cube -10 spans [-100, -90): its interior overlaps */
    s.bounds_max_mm[0] = 90;  /* cube 9 spans [90, 100): only touches at 90 */
    int32_t lo[3], hi[3];
    assert_int_equal(uwmp_scene_grid_range(&s, lo, hi), UWMP_OK);
    assert_int_equal(lo[0], -10);
    assert_int_equal(hi[0], 8);
    assert_int_equal(lo[1], -10);
    assert_int_equal(hi[1], 9);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_default_needs_bounds),
        cmocka_unit_test(test_each_field_is_named),
        cmocka_unit_test(test_grid_range),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
