/* Request and settings: defaults validate, each field is checked by name. */
#include <stdlib.h>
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
    valid();
    r.start_mm[0] = 101;
    expect_fault(UWMP_ERR_OUTSIDE, "start");
    valid();
    r.goal_mm[2] = NAN;
    expect_fault(UWMP_ERR_NOT_FINITE, "goal");
    valid();
    r.goal_rpy[0] = INFINITY;
    expect_fault(UWMP_ERR_NOT_FINITE, "goal_rpy");
    valid();
    r.has_start_joints = true;
    r.start_joints[6] = NAN;
    expect_fault(UWMP_ERR_NOT_FINITE, "start_joints");
    valid();
    r.deadline_us = 0;
    expect_fault(UWMP_ERR_RANGE, "deadline_ms");
    valid();
    r.settings.population = UWMP_MAX_POPULATION + 1;
    expect_fault(UWMP_ERR_CAPACITY, "population");
    valid();
    r.settings.generations = 0;
    expect_fault(UWMP_ERR_RANGE, "generations");
    valid();
    r.settings.mutation_p = -0.1;
    expect_fault(UWMP_ERR_RANGE, "mutation_p");
    valid();
    r.settings.k[2] = NAN;
    expect_fault(UWMP_ERR_NOT_FINITE, "k");
    valid();
    r.settings.fitness_stop = INFINITY;
    expect_fault(UWMP_ERR_NOT_FINITE, "fitness_stop");
    valid();
    r.settings.clearance_min_mm = -1;
    expect_fault(UWMP_ERR_RANGE, "clearance_min_mm");
    valid();
    r.settings.max_joint_step_rad = NAN;
    expect_fault(UWMP_ERR_NOT_FINITE, "max_joint_step_rad");
    valid();
    r.settings.theta3_samples = 0;
    expect_fault(UWMP_ERR_RANGE, "theta3_samples");
}

/* The deadline: (0, UWMP_MAX_DEADLINE_US] us. Out of range, the fault
 * names deadline_ms and states the range in ms: the value given, then the
 * upper bound, which must be the real limit (UWMP_MAX_DEADLINE_US in ms).
 * Fails if the bound printed is not the limit the check applies. */
static void test_deadline_bound_in_the_message(void **state)
{
    (void)state;
    uwmp_fault_t f;
    valid();
    r.deadline_us = UWMP_MAX_DEADLINE_US;
    assert_int_equal(uwmp_request_validate(&r, &s, &f), UWMP_OK);
    r.deadline_us = 1;
    assert_int_equal(uwmp_request_validate(&r, &s, &f), UWMP_OK);
    const int64_t bad[3] = {UWMP_MAX_DEADLINE_US + 1, 0, -5000};
    const double given_ms[3] = {(UWMP_MAX_DEADLINE_US + 1) / 1000.0, 0.0, -5.0};
    for (int i = 0; i < 3; i++) {
        valid();
        r.deadline_us = bad[i];
        memset(&f, 0, sizeof f);
        assert_int_equal(uwmp_request_validate(&r, &s, &f), UWMP_ERR_RANGE);
        assert_string_equal(f.field, "deadline_ms");
        /* "<given> ms, expected a value in (0, <bound>]" */
        char *end;
        const double given = strtod(f.message, &end);
        assert_double_equal(given, given_ms[i], 5e-4);
        assert_true(strncmp(end, " ms", 3) == 0);
        const char *range = strstr(f.message, "(0, ");
        if (!range)
            fail_msg("no range in '%s'", f.message);
        const double bound_ms = strtod(range + 4, &end);
        assert_true(*end == ']');
        if (bound_ms * 1000.0 != (double)UWMP_MAX_DEADLINE_US)
            fail_msg("'%s': the bound %.17g ms is not UWMP_MAX_DEADLINE_US = %lld us", f.message,
                     bound_ms, (long long)UWMP_MAX_DEADLINE_US);
    }
}

/* The one table of settings (request.h, UWMP_SETTINGS): every row's
 * default is what uwmp_settings_default gives and validates; each bound
 * is valid and just beyond it is a fault naming the row's key (lo itself
 * not, for an open bound); keys are unique and found; the GA defaults are
 * the tuned preset. Fails if a row's range, default or key drifts from
 * what validation does. */
static void test_settings_table(void **state)
{
    (void)state;
    uwmp_settings_t d;
    uwmp_settings_default(&d);
    assert_int_equal(uwmp_settings_validate(&d, NULL), UWMP_OK);
    uwmp_ga_options_t tuned;
    uwmp_ga_options_tuned(&tuned);
    assert_true(d.ga.elitism == tuned.elitism && d.ga.refine == tuned.refine &&
                d.ga.rescue_scan == tuned.rescue_scan);
    assert_double_equal(d.ga.seed_near_fraction, tuned.seed_near_fraction, 0.0);
    assert_int_equal(d.ga.stall_generations, tuned.stall_generations);
    for (int i = 0; i < UWMP_SETTINGS_COUNT; i++) {
        const uwmp_setting_t *row = &uwmp_settings_table[i];
        assert_ptr_equal(uwmp_setting_find(row->key), row);
        for (int v = 0; v < uwmp_setting_count(row); v++)
            assert_double_equal(uwmp_setting_get(&d, row, v), row->def, 0.0);
        const bool integral = row->kind != UWMP_SETTING_REAL && row->kind != UWMP_SETTING_VEC3;
        const double step_lo = integral ? 1.0 : fmax(fabs(row->lo) * 1e-9, 1e-12);
        const double step_hi = integral ? 1.0 : fmax(fabs(row->hi) * 1e-9, 1e-12);
        const double probes[4][2] = {{row->lo, !row->lo_open},
                                     {row->hi, 1},
                                     {row->lo - step_lo, 0},
                                     {row->hi + step_hi, 0}};
        for (int p = 0; p < 4; p++) {
            if (row->kind == UWMP_SETTING_FLAG && p >= 2)
                continue; /* a bool holds 0 or 1 only */
            uwmp_settings_t t = d;
            uwmp_setting_set(&t, row, uwmp_setting_count(row) - 1, probes[p][0]);
            uwmp_fault_t f;
            const uwmp_err_t e = uwmp_settings_validate(&t, &f);
            if (probes[p][1] && e != UWMP_OK)
                fail_msg("%s = %.17g: refused (%s), expected valid", row->key, probes[p][0], f.message);
            if (!probes[p][1]) {
                if (e == UWMP_OK)
                    fail_msg("%s = %.17g: accepted, expected a fault", row->key, probes[p][0]);
                assert_string_equal(f.field, row->key);
            }
        }
    }
    assert_null(uwmp_setting_find("no_such_setting"));
    const uwmp_setting_t *search = uwmp_setting_find("posture_search");
    assert_int_equal(uwmp_setting_word(search, "dp"), UWMP_SEARCH_CHAIN);
    assert_int_equal(uwmp_setting_word(search, "greedy"), UWMP_SEARCH_GREEDY);
    assert_int_equal(uwmp_setting_word(search, "beam"), -1);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_defaults),
        cmocka_unit_test(test_fields),
        cmocka_unit_test(test_deadline_bound_in_the_message),
        cmocka_unit_test(test_settings_table),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
