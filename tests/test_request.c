/* Request and settings: defaults validate, each field is checked by name. */
#include <string.h>

#include "support/uwmp_test.h"
#include "uwmp/request.h"

static uwmp_scene_t s;
static uwmp_request_t r;

static void valid(void)
{
    uwmp_scene_default(&s);
    for (int a = 0; a < 3; a++) {
        s.bounds_min_mm[a] = -100;
        s.bounds_max_mm[a] = 100;
    }
    uwmp_request_default(&r);
}

static void expect_fault(uwmp_err_t err, const char *field)
{
    uwmp_fault_t f;
    assert_int_equal(uwmp_request_validate(&r, &s, &f), err);
    assert_string_equal(f.field, field);
}

static void test_defaults(void **state)
{
    (void)state;
    valid();
    assert_int_equal(uwmp_request_validate(&r, &s, NULL), UWMP_OK);
    assert_int_equal(r.settings.population, UWMP_DEFAULT_POPULATION);
    assert_double_equal(r.settings.clearance_min_mm, 50.0, 0);
    assert_double_equal(r.start_rpy[1], 3.14159265358979323846, 1e-15);
}

static void test_fields(void **state)
{
    (void)state;
    valid(); r.start_mm[0] = 101;                 expect_fault(UWMP_ERR_OUTSIDE, "start");
    valid(); r.goal_mm[2] = NAN;                  expect_fault(UWMP_ERR_NOT_FINITE, "goal");
    valid(); r.goal_rpy[0] = INFINITY;            expect_fault(UWMP_ERR_NOT_FINITE, "goal_rpy");
    valid(); r.has_start_joints = true; r.start_joints[6] = NAN;
                                                  expect_fault(UWMP_ERR_NOT_FINITE, "start_joints");
    valid(); r.deadline_us = 0;                   expect_fault(UWMP_ERR_RANGE, "deadline_ms");
    valid(); r.settings.population = UWMP_MAX_POPULATION + 1;
                                                  expect_fault(UWMP_ERR_CAPACITY, "population");
    valid(); r.settings.generations = 0;          expect_fault(UWMP_ERR_RANGE, "generations");
    valid(); r.settings.mutation_p = -0.1;        expect_fault(UWMP_ERR_RANGE, "mutation_p");
    valid(); r.settings.k[2] = NAN;               expect_fault(UWMP_ERR_NOT_FINITE, "k");
    valid(); r.settings.fitness_stop = INFINITY;  expect_fault(UWMP_ERR_NOT_FINITE, "fitness_stop");
    valid(); r.settings.clearance_min_mm = -1;    expect_fault(UWMP_ERR_RANGE, "clearance_min_mm");
    valid(); r.settings.max_joint_step_rad = NAN; expect_fault(UWMP_ERR_NOT_FINITE, "max_joint_step_rad");
    valid(); r.settings.theta3_samples = 0;       expect_fault(UWMP_ERR_RANGE, "theta3_samples");
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_defaults),
        cmocka_unit_test(test_fields),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
