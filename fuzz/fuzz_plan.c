/* libFuzzer: the planner. The input is a problem file; one that parses and
 * validates is made small (at most UWMP_FUZZ_MAX_AXIS cubes per axis, a few
 * boxes and cubes, small GA and posture settings) so that one input plans
 * in milliseconds, then planned on a fake clock (FAKE_STEP_NS per read, so
 * runs are deterministic and the deadline bounds the work). The status must
 * be one of the protocol's, and an OK trajectory must pass the independent
 * collision check of fuzz_check.h against the scene's own boxes and cubes. */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fuzz_check.h"
#include "uwmp/problem_io.h"

#ifndef UWMP_FUZZ_MAX_AXIS
#define UWMP_FUZZ_MAX_AXIS 240 /* cubes per grid axis (Table I: 200 x 200 x 140) */
#endif
#define FUZZ_MAX_BOXES 8
#define FUZZ_MAX_CUBES 64
#define FUZZ_MAX_DEADLINE_US 50000
#define FAKE_STEP_NS 20000 /* 20 us per clock read: at most 2500 reads in 50 ms */
#define MOTION_STEPS 10

static uwmp_problem_t problem;
static uwmp_planner_t planner;
static bool planner_ready;
static int64_t fake_ns;

static int64_t fake_now(void *ctx)
{
    (void)ctx;
    return fake_ns += FAKE_STEP_NS;
}

static int32_t clampi(int32_t v, int32_t hi)
{
    return v > hi ? hi : v;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size == 0 || size > 8192)
        return 0;
    FILE *in = fmemopen((void *)data, size, "r");
    if (!in)
        return 0;
    uwmp_parse_error_t err;
    const int rc = uwmp_problem_read(in, "fuzz", &problem, &err);
    fclose(in);
    if (rc != 0)
        return 0;
    uwmp_scene_t *s = &problem.scene;
    int32_t lo[3], hi[3];
    if (uwmp_scene_grid_range(s, lo, hi) != UWMP_OK)
        return 0;
    for (int a = 0; a < 3; a++)
        if (hi[a] - lo[a] + 1 > UWMP_FUZZ_MAX_AXIS)
            return 0;
    if (s->num_boxes > FUZZ_MAX_BOXES || s->num_cubes > FUZZ_MAX_CUBES)
        return 0;
    uwmp_request_t *r = &problem.request;
    uwmp_settings_t *st = &r->settings;
    st->population = clampi(st->population, 60);
    st->generations = clampi(st->generations, 60);
    st->theta3_samples = clampi(st->theta3_samples, 36);
    st->max_backtracks = clampi(st->max_backtracks, 32);
    st->max_fallbacks = clampi(st->max_fallbacks, 16);
    st->posture_beam = clampi(st->posture_beam, 1);
    if (st->ga.stall_generations == 0 || st->ga.stall_generations > 10)
        st->ga.stall_generations = 10;
    if (r->deadline_us > FUZZ_MAX_DEADLINE_US)
        r->deadline_us = FUZZ_MAX_DEADLINE_US;
    uwmp_fault_t f;
    if (uwmp_request_validate(r, s, &f) != UWMP_OK)
        return 0;

    if (!planner_ready) {
        if (uwmp_planner_init(&planner, NULL, &f) != UWMP_OK)
            abort();
        planner_ready = true;
    }
    const uwmp_err_t se = uwmp_planner_set_scene(&planner, s, &f);
    if (se != UWMP_OK) {
        if (se >= UWMP_ERR_COUNT_ || f.field[0] == 0)
            FZ_FAIL("set_scene failed without naming a field (err %d)", (int)se);
        return 0; /* e.g. the field box over capacity: a named refusal */
    }
    fake_ns = 0;
    const uwmp_clock_t clock = {fake_now, NULL};
    const uwmp_status_t status = uwmp_planner_plan(&planner, r, &clock);
    if (getenv("FUZZ_PLAN_VERBOSE"))
        fprintf(stderr, "fuzz_plan: %s, %d waypoints, %lld clock reads\n", uwmp_status_name(status),
                (int)planner.traj.num_waypoints, (long long)(fake_ns / FAKE_STEP_NS));
    if ((int)status < 0 || status >= UWMP_STATUS_COUNT_ || planner.traj.status != status)
        FZ_FAIL("status %d (traj.status %d)", (int)status, (int)planner.traj.status);
    if (status != UWMP_STATUS_OK) {
        if (planner.traj.message[0] == 0)
            FZ_FAIL("status %s without a message", uwmp_status_name(status));
        return 0;
    }
    fz_check_trajectory(&planner, s, &planner.traj, MOTION_STEPS);
    return 0;
}
