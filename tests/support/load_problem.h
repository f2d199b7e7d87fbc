/* Shared by the tests: a problem file loaded and its scene set on a
 * planner, failing the test with the file's own error (file:line: key). */
#ifndef UWMP_TEST_LOAD_PROBLEM_H
#define UWMP_TEST_LOAD_PROBLEM_H

#include "support/uwmp_test.h"

#include "uwmp/planner.h"
#include "uwmp/problem_io.h"

/* Load path into *problem, initialise *planner (the default arm) and set
 * the problem's scene on it. */
static inline void test_load_problem(const char *path, uwmp_problem_t *problem, uwmp_planner_t *planner)
{
    uwmp_parse_error_t err;
    if (uwmp_problem_load(path, problem, &err) != 0)
        fail_msg("%s:%ld: %s: %s", err.file, err.line, err.key, err.message);
    uwmp_fault_t f;
    assert_int_equal(uwmp_planner_init(planner, NULL, &f), UWMP_OK);
    assert_int_equal(uwmp_planner_set_scene(planner, &problem->scene, &f), UWMP_OK);
}

#endif
