/* The problem file: Table I, the round trip, and every class of error. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "support/uwmp_test.h"
#include "uwmp/problem_io.h"

static uwmp_problem_t p, q;
static uwmp_parse_error_t err;

#define HEAD "uwmp-problem 1\ncube_mm 10\nbounds_mm -1000 -1000 -200 1000 1000 1200\n"
#define ENDS "start_cube 40 -30 60\ngoal_cube 25 -80 15\n"

static int parse(const char *text)
{
    FILE *f = fmemopen((void *)text, strlen(text), "r");
    assert_non_null(f);
    const int rc = uwmp_problem_read(f, "t.problem", &p, &err);
    fclose(f);
    return rc;
}

/* The error is on `line`, names `key`, and its message contains `words`. */
static void expect_error(const char *text, long line, const char *key, const char *words)
{
    if (parse(text) == 0)
        fail_msg("accepted, expected an error on line %ld about %s", line, key);
    char msg[600];
    uwmp_parse_error_format(&err, msg, sizeof msg);
    if (err.line != line || strcmp(err.key, key) != 0 || !strstr(err.message, words))
        fail_msg("got '%s', expected line %ld, key %s, words '%s'", msg, line, key, words);
    char prefix[96];
    if (line > 0)
        snprintf(prefix, sizeof prefix, "t.problem:%ld: %s: ", line, key);
    else
        snprintf(prefix, sizeof prefix, "t.problem: %s: ", key);
    assert_true(strncmp(msg, prefix, strlen(prefix)) == 0);
}

static void test_table1_loads(void **state)
{
    (void)state;
    if (uwmp_problem_load("tools/scenes/table1.problem", &p, &err) != 0)
        fail_msg("%s:%ld: %s: %s", err.file, err.line, err.key, err.message);
    assert_double_equal(p.scene.cube_mm, 10.0, 0);
    assert_int_equal(p.scene.num_boxes, 2);
    assert_true(p.start_as_cube && p.goal_as_cube);
    /* The paper's X/Y/Z as cube indices; the tip passes through centres. */
    assert_double_equal(p.request.start_mm[0], 405.0, 1e-12);
    assert_double_equal(p.request.start_mm[1], -295.0, 1e-12);
    assert_double_equal(p.request.start_mm[2], 605.0, 1e-12);
    assert_double_equal(p.request.goal_mm[1], -795.0, 1e-12);
    assert_int_equal(p.request.settings.population, 60);
    assert_int_equal(p.request.settings.generations, 60);
    assert_int_equal(p.request.settings.theta3_samples, 36);
    assert_int_equal(p.request.deadline_us, 50000);
}

static void assert_same_problem(const uwmp_problem_t *a, const uwmp_problem_t *b)
{
    const uwmp_scene_t *s = &a->scene, *t = &b->scene;
    assert_memory_equal(&s->cube_mm, &t->cube_mm, sizeof s->cube_mm);
    assert_memory_equal(s->bounds_min_mm, t->bounds_min_mm, sizeof s->bounds_min_mm);
    assert_memory_equal(s->bounds_max_mm, t->bounds_max_mm, sizeof s->bounds_max_mm);
    assert_memory_equal(s->base_pose, t->base_pose, sizeof s->base_pose);
    assert_memory_equal(s->current_mps, t->current_mps, sizeof s->current_mps);
    assert_memory_equal(&s->fluid_density, &t->fluid_density, sizeof s->fluid_density);
    assert_int_equal(s->num_boxes, t->num_boxes);
    assert_memory_equal(s->boxes, t->boxes, (size_t)s->num_boxes * sizeof s->boxes[0]);
    assert_int_equal(s->num_cubes, t->num_cubes);
    assert_memory_equal(s->cubes, t->cubes, (size_t)s->num_cubes * sizeof s->cubes[0]);
    const uwmp_request_t *r = &a->request, *u = &b->request;
    assert_memory_equal(r->start_mm, u->start_mm, sizeof r->start_mm);
    assert_memory_equal(r->goal_mm, u->goal_mm, sizeof r->goal_mm);
    assert_memory_equal(r->start_rpy, u->start_rpy, sizeof r->start_rpy);
    assert_memory_equal(r->goal_rpy, u->goal_rpy, sizeof r->goal_rpy);
    assert_int_equal(r->has_start_joints, u->has_start_joints);
    assert_memory_equal(r->start_joints, u->start_joints, sizeof r->start_joints);
    assert_int_equal(r->seed, u->seed);
    assert_int_equal(r->deadline_us, u->deadline_us);
    assert_memory_equal(&r->settings, &u->settings, sizeof r->settings);
    assert_int_equal(a->start_as_cube, b->start_as_cube);
    assert_int_equal(a->goal_as_cube, b->goal_as_cube);
}

static void round_trip(void)
{
    char *text = NULL;
    size_t len = 0;
    FILE *out = open_memstream(&text, &len);
    assert_int_equal(uwmp_problem_write(out, &p), 0);
    fclose(out);
    FILE *in = fmemopen(text, len, "r");
    const int rc = uwmp_problem_read(in, "written", &q, &err);
    fclose(in);
    if (rc != 0)
        fail_msg("re-read failed: line %ld: %s: %s\n%s", err.line, err.key, err.message, text);
    free(text);
    assert_same_problem(&p, &q);
}

static void test_write_then_read_is_identical(void **state)
{
    (void)state;
    assert_int_equal(uwmp_problem_load("tools/scenes/table1.problem", &p, &err), 0);
    round_trip();
    /* Awkward values: every form survives exactly. */
    assert_int_equal(parse(HEAD "start_mm 0.1 -0.30000000000000004 1e-7\ngoal_mm 123.456 -999.999 "
                                "1199.5\n"
                                "box_mm -1 -2 -3 1 2 3\ncube -100 -100 -20\ncube 99 99 119\n"
                                "start_joints 0 0.1 -0.2 0.3 -0.4 0.5 3.14159265358979\n"
                                "base_pose 1 2 3 0.1 0.2 0.3\ncurrent_mps 0.5 -0.25 0\n"
                                "seed 9223372036854775807\ndeadline_ms 12.345\nalpha 1 2.5 0\n"
                                "k 0 0 1e-3\nfitness_stop 0.5\nmutation_p 0.001\n"
                                "sweep_axis auto\npath_mode exact\nga_stall 0\nga_seed_near 0.125\n"
                                "ga_refine 0\nmax_backtracks 7\nlink_clearance_min_mm "
                                "12.300000000000001\n"),
                     0);
    assert_int_equal(p.request.settings.sweep_axis, UWMP_SWEEP_AUTO);
    assert_int_equal(p.request.settings.path_mode, UWMP_PATH_EXACT);
    assert_double_equal(p.request.settings.link_clearance_min_mm, 12.300000000000001, 0);
    round_trip();
}

/* link_clearance_min_mm: default 10, both ends of 0..100 kept exactly
 * through the writer, outside them an error naming the key and its line. */
static void test_link_clearance(void **state)
{
    (void)state;
    assert_int_equal(parse(HEAD ENDS), 0);
    assert_double_equal(p.request.settings.link_clearance_min_mm, UWMP_DEFAULT_LINK_CLEARANCE_MIN_MM, 0);
    round_trip();
    assert_int_equal(parse(HEAD ENDS "link_clearance_min_mm 0\n"), 0); /* contact only */
    assert_double_equal(p.request.settings.link_clearance_min_mm, 0.0, 0);
    round_trip();
    assert_double_equal(q.request.settings.link_clearance_min_mm, 0.0, 0);
    assert_int_equal(parse(HEAD ENDS "link_clearance_min_mm 100\n"), 0);
    round_trip();
    assert_double_equal(q.request.settings.link_clearance_min_mm, UWMP_MAX_LINK_CLEARANCE_MM, 0);
    expect_error(HEAD ENDS "link_clearance_min_mm 100.5\n", 6, "link_clearance_min_mm",
                 "100.5 is outside [0, 100]");
    expect_error(HEAD ENDS "# a comment line\nlink_clearance_min_mm -1\nseed 3\n", 7,
                 "link_clearance_min_mm", "-1 is outside [0, 100]");
    expect_error(HEAD ENDS "link_clearance_min_mm nan\n", 6, "link_clearance_min_mm",
                 "not a finite decimal");
    expect_error(HEAD ENDS "link_clearance_min_mm 5\nlink_clearance_min_mm 6\n", 7,
                 "link_clearance_min_mm", "given twice (first on line 6)");
}

/* ga_mode sets the preset; ga_* keys given explicitly win, in any order. */
static void test_ga_mode_preset(void **state)
{
    (void)state;
    assert_int_equal(parse(HEAD ENDS "ga_elitism 1\nga_mode paper\n"), 0);
    assert_true(p.request.settings.ga.elitism);
    assert_false(p.request.settings.ga.refine);
    assert_int_equal(p.request.settings.ga.stall_generations, 0);
    assert_double_equal(p.request.settings.ga.seed_near_fraction, 0.0, 0);
    assert_int_equal(parse(HEAD ENDS), 0); /* default: tuned */
    assert_true(p.request.settings.ga.refine);
    expect_error(HEAD ENDS "ga_mode fast\n", 6, "ga_mode", "'fast', expected paper or tuned");
    expect_error(HEAD ENDS "sweep_axis w\n", 6, "sweep_axis", "expected x, y, z or auto");
    expect_error(HEAD ENDS "ga_refine yes\n", 6, "ga_refine", "expected 0 or 1");
    expect_error(HEAD ENDS "ga_seed_near 2\n", 6, "ga_seed_near", "outside [0, 1]");
}

static void test_keys_in_any_order_and_comments(void **state)
{
    (void)state;
    assert_int_equal(parse("# comment first\n\nuwmp-problem 1   # version\n"
                           "goal_cube 25 -80 15\r\n  start_cube 40 -30 60\n\t\n"
                           "bounds_mm -1000 -1000 -200 1000 1000 1200\n"),
                     0);
    assert_double_equal(p.scene.cube_mm, 10.0, 0); /* default */
    assert_double_equal(p.scene.fluid_density, 1025.0, 0);
}

static void test_version_line(void **state)
{
    (void)state;
    expect_error("cube_mm 10\n", 1, "cube_mm", "first line must be 'uwmp-problem 1'");
    expect_error("uwmp-problem 2\n", 1, "uwmp-problem", "unsupported version '2'");
    expect_error("# nothing\n\n", 0, "uwmp-problem", "empty file");
}

static void test_unknown_and_duplicate_keys(void **state)
{
    (void)state;
    expect_error(HEAD ENDS "populaton 60\n", 6, "populaton", "unknown key");
    expect_error(HEAD ENDS "cube_mm 5\n", 6, "cube_mm", "given twice (first on line 2)");
    expect_error(HEAD ENDS "start_mm 1 2 3\n", 6, "start_mm", "conflicts with start_cube on line 4");
    /* Repeatable keys may repeat. */
    assert_int_equal(parse(HEAD ENDS "cube 0 0 0\ncube 0 0 0\nbox_mm 0 0 0 1 1 1\nbox_mm 0 0 0 1 1 1\n"),
                     0);
}

static void test_counts_and_number_forms(void **state)
{
    (void)state;
    expect_error(HEAD ENDS "box_mm 330 -480 440 370 -450\n", 6, "box_mm", "expected 6 numbers");
    expect_error(HEAD ENDS "cube 1 2\n", 6, "cube", "expected 3 numbers");
    expect_error(HEAD ENDS "cube 1 2 3.5\n", 6, "cube", "'3.5' is not an integer");
    expect_error(HEAD ENDS "fluid_density\n", 6, "fluid_density", "expected 1 number");
    expect_error(HEAD ENDS "fluid_density 10x25\n", 6, "fluid_density", "not a finite decimal");
    expect_error(HEAD ENDS "fluid_density 0x400\n", 6, "fluid_density", "not a finite decimal");
    expect_error(HEAD ENDS "population 60.0\n", 6, "population", "not an integer");
    expect_error(HEAD ENDS "population 99999999999\n", 6, "population", "outside 0..2147483647");
    expect_error(HEAD ENDS "seed -1\n", 6, "seed", "outside 0..9223372036854775807");
}

static void test_nan_and_infinity(void **state)
{
    (void)state;
    expect_error(HEAD ENDS "fluid_density nan\n", 6, "fluid_density", "'nan' is not a finite decimal");
    expect_error(HEAD ENDS "current_mps 0 inf 0\n", 6, "current_mps", "value 2: 'inf'");
    expect_error(HEAD ENDS "current_mps 0 0 -Infinity\n", 6, "current_mps", "value 3");
    expect_error(HEAD ENDS "box_mm 0 0 0 1 1 NAN\n", 6, "box_mm", "value 6");
    expect_error(HEAD ENDS "fluid_density 1e999\n", 6, "fluid_density", "out of the range of a double");
}

static void test_capacities(void **state)
{
    (void)state;
    static char text[UWMP_MAX_SCENE_BOXES * 32 + 1024];
    size_t n = (size_t)snprintf(text, sizeof text, HEAD ENDS);
    for (int i = 0; i <= UWMP_MAX_SCENE_BOXES; i++)
        n += (size_t)snprintf(text + n, sizeof text - n, "box_mm 0 0 0 10 10 10\n");
    char words[64];
    snprintf(words, sizeof words, "more than %d boxes", UWMP_MAX_SCENE_BOXES);
    expect_error(text, 5 + UWMP_MAX_SCENE_BOXES + 1, "box_mm", words);
    expect_error(HEAD ENDS "population 5000\n", 6, "population", "UWMP_MAX_POPULATION");
    expect_error(HEAD ENDS "theta3_samples 100000\n", 6, "theta3_samples", "UWMP_MAX_THETA3_SAMPLES");
    /* A grid over UWMP_MAX_GRID_AXIS cubes on an axis. */
    expect_error("uwmp-problem 1\ncube_mm 0.1\nbounds_mm -1000 -1000 -200 1000 1000 1200\n" ENDS, 2,
                 "cube_mm", "UWMP_MAX_GRID_AXIS");
}

static void test_geometry_errors(void **state)
{
    (void)state;
    expect_error(HEAD ENDS "box_mm 0 0 0 10 -10 10\n", 6, "box_mm", "min y (0) > max y (-10)");
    expect_error(HEAD ENDS "cube 0 0 0\ncube 100 0 0\n", 7, "cube",
                 "outside the bounds: x index must be in -100..99");
    expect_error("uwmp-problem 1\nbounds_mm 0 0 0 100 -100 100\n" ENDS, 2, "bounds_mm",
                 "min y (0) must be below max y (-100)");
    expect_error("uwmp-problem 1\nbounds_mm 0 0 0 1000 1000 1000\nstart_mm -1 0 0\ngoal_mm 5 5 5\n", 3,
                 "start_mm", "outside bounds_mm on x");
    expect_error(HEAD "start_cube 40 -30 60\ngoal_cube 25 -80 150\n", 5, "goal_cube",
                 "outside bounds_mm on z");
}

static void test_degenerate_cube_mm(void **state)
{
    (void)state;
    expect_error("uwmp-problem 1\ncube_mm 0\nbounds_mm 0 0 0 100 100 100\nstart_mm 1 1 1\ngoal_mm 2 2 "
                 "2\n",
                 2, "cube_mm", "outside [0.1, 100000]");
    expect_error("uwmp-problem 1\ncube_mm -10\nbounds_mm 0 0 0 100 100 100\nstart_mm 1 1 1\ngoal_mm 2 2 "
                 "2\n",
                 2, "cube_mm", "-10 is outside");
}

static void test_settings_errors(void **state)
{
    (void)state;
    expect_error(HEAD ENDS "population 1\n", 6, "population", "1 is outside 2..");
    expect_error(HEAD ENDS "crossover_p 1.5\n", 6, "crossover_p", "1.5 is outside [0, 1]");
    expect_error(HEAD ENDS "alpha 1 -1 1\n", 6, "alpha", "-1 is outside");
    expect_error(HEAD ENDS "max_joint_step_rad 0\n", 6, "max_joint_step_rad", "is outside (0, 6.28");
    expect_error(HEAD ENDS "deadline_ms 0\n", 6, "deadline_ms", "expected a value in (0, 60000]");
    expect_error(HEAD ENDS "start_rpy 0 100 0\n", 6, "start_rpy", "outside");
}

static void test_missing_required_keys(void **state)
{
    (void)state;
    expect_error("uwmp-problem 1\n" ENDS, 0, "bounds_mm", "missing");
    expect_error(HEAD "goal_cube 25 -80 15\n", 0, "start_cube", "give start_cube or start_mm");
    expect_error(HEAD "start_cube 40 -30 60\n", 0, "goal_cube", "give goal_cube or goal_mm");
}

static void test_bad_lines(void **state)
{
    (void)state;
    static char text[2048];
    char longline[UWMP_MAX_LINE + 10];
    memset(longline, ' ', sizeof longline);
    memcpy(longline, "box_mm 0 0 0 1 1 1", 18);
    longline[sizeof longline - 1] = '\0';
    snprintf(text, sizeof text, HEAD ENDS "%s\n", longline);
    char words[64];
    snprintf(words, sizeof words, "line longer than %d characters", UWMP_MAX_LINE);
    expect_error(text, 6, "box_mm", words);
    /* A NUL byte: fmemopen with an explicit length keeps it. */
    const char nul[] = "uwmp-problem 1\ncube_mm 1\0 0\n";
    FILE *f = fmemopen((void *)nul, sizeof nul - 1, "r");
    assert_int_equal(uwmp_problem_read(f, "t.problem", &p, &err), -1);
    fclose(f);
    assert_int_equal(err.line, 2);
    assert_non_null(strstr(err.message, "NUL byte"));
    expect_error(HEAD ENDS "k 1 1 1 1 1 1 1 1 1 1 1 1 1 1 1 1 1\n", 6, "k", "more than 15 values");
}

static void test_missing_file(void **state)
{
    (void)state;
    assert_int_equal(uwmp_problem_load("no/such/file.problem", &p, &err), -1);
    assert_string_equal(err.key, "file");
    assert_non_null(strstr(err.message, "cannot open"));
}

/* The keys of the format (problem-format.md and the README's additions),
 * each written by uwmp_problem_write exactly once, except: box_mm and cube
 * once per entry; start_cube or start_mm, goal_cube or goal_mm, one of
 * each pair, as given; start_joints only when given; ga_mode never (a
 * preset: the ga_* keys it sets are written instead). */
static const char *const singular_keys[] = {
    "cube_mm",
    "bounds_mm",
    "base_pose",
    "current_mps",
    "fluid_density",
    "start_rpy",
    "goal_rpy",
    "seed",
    "deadline_ms",
    "population",
    "generations",
    "crossover_p",
    "mutation_p",
    "alpha",
    "fitness_stop",
    "theta3_samples",
    "k",
    "clearance_min_mm",
    "link_clearance_min_mm",
    "max_joint_step_rad",
    "sweep_axis",
    "path_mode",
    "ga_elitism",
    "ga_seed_near",
    "ga_refine",
    "ga_stall",
    "ga_rescue",
    "max_backtracks",
    "drag_model",
    "tip_speed_mps",
    "evaluation_max",
    "max_fallbacks",
    "k_limit",
    "guide",
    "posture_beam",
    "posture_search",
};

/* How many lines of text start with key (as the whole first token). */
static int lines_with_key(const char *text, const char *key)
{
    int n = 0;
    const size_t k = strlen(key);
    for (const char *l = text; *l; l = strchr(l, '\n') ? strchr(l, '\n') + 1 : l + strlen(l))
        if (strncmp(l, key, k) == 0 && (l[k] == ' ' || l[k] == '\n'))
            n++;
    return n;
}

/* Write p, check the text's keys, read it back into q. */
static void write_and_check_keys(void)
{
    char *text = NULL;
    size_t len = 0;
    FILE *out = open_memstream(&text, &len);
    assert_int_equal(uwmp_problem_write(out, &p), 0);
    fclose(out);
    for (size_t i = 0; i < sizeof singular_keys / sizeof singular_keys[0]; i++)
        if (lines_with_key(text, singular_keys[i]) != 1)
            fail_msg("%s written %d times, expected once:\n%s", singular_keys[i],
                     lines_with_key(text, singular_keys[i]), text);
    assert_int_equal(lines_with_key(text, "uwmp-problem"), 1);
    assert_true(strncmp(text, "uwmp-problem 1\n", 15) == 0);
    assert_int_equal(lines_with_key(text, "box_mm"), p.scene.num_boxes);
    assert_int_equal(lines_with_key(text, "cube"), p.scene.num_cubes);
    assert_int_equal(lines_with_key(text, "start_cube"), p.start_as_cube);
    assert_int_equal(lines_with_key(text, "start_mm"), !p.start_as_cube);
    assert_int_equal(lines_with_key(text, "goal_cube"), p.goal_as_cube);
    assert_int_equal(lines_with_key(text, "goal_mm"), !p.goal_as_cube);
    assert_int_equal(lines_with_key(text, "start_joints"), p.request.has_start_joints);
    assert_int_equal(lines_with_key(text, "ga_mode"), 0);
    FILE *in = fmemopen(text, len, "r");
    const int rc = uwmp_problem_read(in, "written", &q, &err);
    fclose(in);
    if (rc != 0)
        fail_msg("re-read failed: line %ld: %s: %s\n%s", err.line, err.key, err.message, text);
    free(text);
}

/* Every key given, every setting away from its default (posture_beam
 * excepted: 1 is its only valid value): the written file has each key
 * once and reads back bit for bit (settings compared as memory). Fails if
 * the writer leaves a key out (the default would come back), writes one
 * twice, or writes a value the reader refuses or reads differently (e.g.
 * a flag 0 as anything but 0). Then the same with the other form of start
 * and goal and no start_joints. */
static void test_every_key_non_default_round_trips(void **state)
{
    (void)state;
    assert_int_equal(parse("uwmp-problem 1\n"
                           "cube_mm 12.5\n"
                           "bounds_mm -1000 -900 -200 1000 1100 1200\n"
                           "base_pose 10 -20 30 0.1 -0.2 0.3\n"
                           "current_mps 0.25 -0.5 0.125\n"
                           "fluid_density 1000.5\n"
                           "box_mm 330 -480 440 370 -450 460\n"
                           "box_mm 280 -650 290 320 -620 310\n"
                           "cube 1 2 3\n"
                           "start_mm 405.25 -295 605\n"
                           "goal_cube 20 -64 12\n"
                           "start_rpy 0.1 3 -0.2\n"
                           "goal_rpy -0.1 2.9 0.2\n"
                           "start_joints 0.1 0.2 0.3 0.4 0.5 0.6 0.7\n"
                           "seed 123456789\n"
                           "deadline_ms 12.5\n"
                           "population 40\n"
                           "generations 33\n"
                           "crossover_p 0.65\n"
                           "mutation_p 0.03\n"
                           "alpha 1.5 2 0.5\n"
                           "fitness_stop 7.5\n"
                           "theta3_samples 48\n"
                           "k 0.5 2 3\n"
                           "clearance_min_mm 40\n"
                           "link_clearance_min_mm 7.5\n"
                           "max_joint_step_rad 0.75\n"
                           "sweep_axis z\n"
                           "path_mode exact\n"
                           "ga_mode paper\n"
                           "ga_elitism 0\n"
                           "ga_seed_near 0.5\n"
                           "ga_refine 0\n"
                           "ga_stall 9\n"
                           "ga_rescue 0\n"
                           "max_backtracks 77\n"
                           "drag_model moment\n"
                           "tip_speed_mps 0.2\n"
                           "evaluation_max 1000\n"
                           "max_fallbacks 55\n"
                           "k_limit 2.5\n"
                           "guide on\n"
                           "posture_beam 1\n"
                           "posture_search greedy\n"),
                     0);
    /* The premise: nothing here is a default. */
    uwmp_scene_t ds;
    uwmp_request_t dr;
    uwmp_scene_default(&ds);
    uwmp_request_default(&dr);
    const uwmp_settings_t *st = &p.request.settings, *d = &dr.settings;
    assert_true(p.scene.cube_mm != ds.cube_mm && p.scene.fluid_density != ds.fluid_density);
    for (int i = 0; i < 3; i++) {
        assert_true(p.scene.base_pose[i] != ds.base_pose[i] &&
                    p.scene.base_pose[3 + i] != ds.base_pose[3 + i]);
        assert_true(p.scene.current_mps[i] != ds.current_mps[i]);
        assert_true(p.request.start_rpy[i] != dr.start_rpy[i] &&
                    p.request.goal_rpy[i] != dr.goal_rpy[i]);
        assert_true(st->alpha[i] != d->alpha[i] && st->k[i] != d->k[i]);
    }
    assert_true(p.request.has_start_joints && p.request.seed != dr.seed &&
                p.request.deadline_us != dr.deadline_us);
    assert_true(st->population != d->population && st->generations != d->generations);
    assert_true(st->crossover_p != d->crossover_p && st->mutation_p != d->mutation_p);
    assert_true(st->fitness_stop != d->fitness_stop && st->theta3_samples != d->theta3_samples);
    assert_true(st->clearance_min_mm != d->clearance_min_mm);
    assert_true(st->link_clearance_min_mm != d->link_clearance_min_mm);
    assert_true(st->max_joint_step_rad != d->max_joint_step_rad);
    assert_true(st->sweep_axis != d->sweep_axis && st->path_mode != d->path_mode);
    assert_true(st->ga.elitism != d->ga.elitism &&
                st->ga.seed_near_fraction != d->ga.seed_near_fraction);
    assert_true(st->ga.refine != d->ga.refine && st->ga.stall_generations != d->ga.stall_generations);
    assert_true(st->ga.rescue_scan != d->ga.rescue_scan && st->max_backtracks != d->max_backtracks);
    assert_true(st->drag_model != d->drag_model && st->tip_speed_mps != d->tip_speed_mps);
    assert_true(st->evaluation_max != d->evaluation_max && st->max_fallbacks != d->max_fallbacks);
    assert_true(st->k_limit != d->k_limit && st->guide != d->guide);
    assert_true(st->posture_search != d->posture_search);
    assert_int_equal(st->posture_beam, 1);
    write_and_check_keys();
    assert_same_problem(&p, &q);
    assert_memory_equal(p.start_cube, q.start_cube, sizeof p.start_cube);
    assert_memory_equal(p.goal_cube, q.goal_cube, sizeof p.goal_cube);
    /* The flags the other way round, start and goal in the other form. */
    p.request.settings.ga.elitism = true;
    p.request.settings.ga.refine = true;
    p.request.settings.ga.rescue_scan = true;
    p.request.has_start_joints = false;
    memset(p.request.start_joints, 0, sizeof p.request.start_joints);
    p.start_as_cube = true;
    p.start_cube[0] = 32, p.start_cube[1] = -24, p.start_cube[2] = 48;
    p.request.start_mm[0] = 406.25, p.request.start_mm[1] = -293.75, p.request.start_mm[2] = 606.25;
    p.goal_as_cube = false;
    write_and_check_keys();
    assert_same_problem(&p, &q);
    assert_memory_equal(p.start_cube, q.start_cube, sizeof p.start_cube);
}

/* The version line is exactly two tokens, `uwmp-problem 1`: anything after
 * the version, or no version at all, is an error on line 1 under the key
 * uwmp-problem. Fails if an extra token or a missing version is let through. */
static void test_version_line_has_exactly_two_tokens(void **state)
{
    (void)state;
    expect_error("uwmp-problem 1 extra\n"
                 "cube_mm 10\nbounds_mm -1000 -1000 -200 1000 1000 1200\n" ENDS,
                 1, "uwmp-problem", "");
    expect_error("uwmp-problem 1 1\n"
                 "bounds_mm -1000 -1000 -200 1000 1000 1200\n" ENDS,
                 1, "uwmp-problem", "");
    expect_error("uwmp-problem\n"
                 "bounds_mm -1000 -1000 -200 1000 1000 1200\n" ENDS,
                 1, "uwmp-problem", "expected 1");
    assert_int_equal(parse("uwmp-problem 1 # a comment is not a token\n"
                           "bounds_mm -1000 -1000 -200 1000 1000 1200\n" ENDS),
                     0);
}

/* Read a settings file from text. */
static int read_settings_text(const char *text, uwmp_settings_t *st, uwmp_parse_error_t *err)
{
    FILE *in = fmemopen((void *)text, strlen(text), "r");
    assert_non_null(in);
    const int rc = uwmp_settings_read(in, "s.settings", st, err);
    fclose(in);
    return rc;
}

static void expect_settings_error(const char *text, long line, const char *key, const char *words)
{
    uwmp_settings_t st;
    uwmp_parse_error_t err;
    assert_int_equal(read_settings_text(text, &st, &err), -1);
    if (err.line != line || strcmp(err.key, key) != 0 || !strstr(err.message, words))
        fail_msg("got 's.settings:%ld: %s: %s', expected line %ld, key %s, words '%s'", err.line,
                 err.key, err.message, line, key, words);
}

/* uwmpd --settings: the setting keys of a problem file after 'uwmp-settings
 * 1'; keys not given keep their defaults; ga_mode's preset under explicit
 * ga_* keys; a problem key, an unknown key, a duplicate, a bad value or a
 * missing first line is an error naming the line and the key. */
static void test_settings_file(void **state)
{
    (void)state;
    uwmp_settings_t st, d;
    uwmp_parse_error_t err;
    uwmp_settings_default(&d);
    assert_int_equal(read_settings_text("uwmp-settings 1\n# margins\nlink_clearance_min_mm "
                                        "20\ndrag_model morison\n"
                                        "k 1 2 0.5\nga_mode paper\nga_refine 1\nposture_search dp\n",
                                        &st, &err),
                     0);
    assert_double_equal(st.link_clearance_min_mm, 20.0, 0.0);
    assert_int_equal(st.drag_model, UWMP_DRAG_MORISON);
    assert_double_equal(st.k[1], 2.0, 0.0);
    assert_false(st.ga.elitism); /* the paper preset */
    assert_true(st.ga.refine);   /* explicit wins */
    assert_int_equal(st.posture_search, UWMP_SEARCH_CHAIN);
    assert_int_equal(st.population, d.population);
    assert_double_equal(st.clearance_min_mm, d.clearance_min_mm, 0.0);
    expect_settings_error("uwmp-problem 1\n", 1, "uwmp-problem", "uwmp-settings 1");
    expect_settings_error("uwmp-settings 2\n", 1, "uwmp-settings", "unsupported version");
    expect_settings_error("uwmp-settings 1\nbounds_mm 0 0 0 1 1 1\n", 2, "bounds_mm",
                          "not a setting key");
    expect_settings_error("uwmp-settings 1\nfoo 1\n", 2, "foo", "not a setting key");
    expect_settings_error("uwmp-settings 1\npopulation 10\n\npopulation 20\n", 4, "population",
                          "given twice");
    expect_settings_error("uwmp-settings 1\nguide sometimes\n", 2, "guide", "off, on or auto");
    expect_settings_error("uwmp-settings 1\n\nlink_clearance_min_mm 500\n", 3, "link_clearance_min_mm",
                          "outside");
    expect_settings_error("", 0, "uwmp-settings", "empty file");
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_table1_loads),
        cmocka_unit_test(test_write_then_read_is_identical),
        cmocka_unit_test(test_link_clearance),
        cmocka_unit_test(test_keys_in_any_order_and_comments),
        cmocka_unit_test(test_ga_mode_preset),
        cmocka_unit_test(test_version_line),
        cmocka_unit_test(test_unknown_and_duplicate_keys),
        cmocka_unit_test(test_counts_and_number_forms),
        cmocka_unit_test(test_nan_and_infinity),
        cmocka_unit_test(test_capacities),
        cmocka_unit_test(test_geometry_errors),
        cmocka_unit_test(test_degenerate_cube_mm),
        cmocka_unit_test(test_settings_errors),
        cmocka_unit_test(test_missing_required_keys),
        cmocka_unit_test(test_bad_lines),
        cmocka_unit_test(test_missing_file),
        cmocka_unit_test(test_every_key_non_default_round_trips),
        cmocka_unit_test(test_settings_file),
        cmocka_unit_test(test_version_line_has_exactly_two_tokens),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
