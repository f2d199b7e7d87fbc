/* Deadlines under fake clocks (issue 17, part 2).
 *
 * For every strategy (posture_search greedy / dp (chain) / auto, a greedy beam
 * while the core has one (UWMP_MAX_POSTURE_BEAM >= 4),
 * path_mode ga / exact, ga_mode paper / tuned, theta3_samples 720) on
 * scenes that plan OK without a deadline (Table I at a 5 mm link margin,
 * and generated solvable scenes), the plan is run under
 *   - a clock that stands still and jumps far past the deadline at its
 *     N-th read, and from then on moves a whole deadline a read (so the
 *     read after whatever the plan took as its start is late), for
 *     N = 1..24 (1..4 for slow plans), then spread over every read the plan
 *     makes, and the last few; about 1 s of runs per scene and strategy;
 *   - clocks that advance a fixed step per read (1, 4, 16, 64 us) with
 *     deadlines that fall at 1/8 .. 7/8 of the plan's reads.
 * "Time ran out" means a read at or past (the call's first read + the
 * request's deadline). Checked on every run:
 *   (a) time never ran out: the status and the waypoints are those of the
 *       plan without a clock (memcmp): a clock that never expires changes
 *       nothing;
 *   (b) time ran out: the status is DEADLINE, or OK with exactly the
 *       unhurried waypoints (it finished; nothing was cut short). Never
 *       START_BLOCKED, NO_POSTURE, NO_PATH, UNREACHABLE, or anything else;
 *   (c) DEADLINE only when time ran out;
 *   (d) slack: at most DEADLINE_MAX_READS_AFTER clock reads after the first
 *       late one (the budget is sticky: a stage that sees it spent must stop
 *       without asking again), and on the stepping clocks the last read at
 *       most 1 ms (fake) past the deadline;
 *   (e) the work (this thread's CPU time, so that preemption on a shared
 *       machine does not count) from the first late read to the return: its
 *       median per scene and strategy at most 1 ms (the largest is printed);
 *   (f) the most work without a clock read in an unhurried plan (between
 *       two reads, or from the last one to the return; the least of three
 *       runs) at most 1 ms: work the deadline cannot stop, invisible to any
 *       fake clock, by which a real deadline is overrun.
 * What makes it fail: any of (a)-(f) on any run, or fewer than 8 of the
 * strategy x scene pairs planning OK without a deadline (nothing would be
 * tested). The first few failures are printed in full. */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "support/check_plan.h"
#include "support/uwmp_test.h"
#include "uwmp/planner.h"
#include "uwmp/problem_io.h"

#define DEADLINE_MAX_READS_AFTER 8
#define FAKE_OVERRUN_MAX_NS 1000000 /* 1 ms */
#define WORK_TAIL_MEDIAN_MAX_NS 1000000
#define JUMP_NS 1000000000000000LL /* 11.6 days past the start */
#define MAX_RUNS_PER_PAIR 120
#define PAIR_BUDGET_NS 600000000LL /* about 0.6 s of runs per scene x strategy */
#define SLOW_PLAN_NS 400000000LL   /* pairs whose plan takes longer are left out (printed) */
#define WORK_GAP_MAX_NS 1000000    /* the most work (CPU time) without a clock read */

typedef struct {
    const char *name;
    uwmp_posture_search_t search;
    uwmp_path_mode_t path;
    bool ga_paper;
    int32_t theta3;
    int32_t beam;
} strategy_t;

/* posture_search 1: "dp" (the dynamic programme) in the committed core,
 * UWMP_SEARCH_CHAIN (the chain search) in the rewrite; by number, so the
 * test builds against both. */
#define SEARCH_DP_OR_CHAIN ((uwmp_posture_search_t)1)

static const strategy_t strategies[] = {
    {"auto, ga tuned", UWMP_SEARCH_AUTO, UWMP_PATH_GA, false, 36, 1},
    {"greedy, ga tuned", UWMP_SEARCH_GREEDY, UWMP_PATH_GA, false, 36, 1},
    {"dp/chain, ga tuned", SEARCH_DP_OR_CHAIN, UWMP_PATH_GA, false, 36, 1},
#if UWMP_MAX_POSTURE_BEAM >= 4
    {"greedy beam 4, ga tuned", UWMP_SEARCH_GREEDY, UWMP_PATH_GA, false, 36, 4},
#endif
    {"auto, exact", UWMP_SEARCH_AUTO, UWMP_PATH_EXACT, false, 36, 1},
    {"dp/chain, exact", SEARCH_DP_OR_CHAIN, UWMP_PATH_EXACT, false, 36, 1},
    {"auto, ga paper", UWMP_SEARCH_AUTO, UWMP_PATH_GA, true, 36, 1},
    {"greedy, ga paper", UWMP_SEARCH_GREEDY, UWMP_PATH_GA, true, 36, 1},
    {"auto, ga tuned, theta3 720", UWMP_SEARCH_AUTO, UWMP_PATH_GA, false, 720, 1},
    {"dp/chain, ga paper, theta3 720", SEARCH_DP_OR_CHAIN, UWMP_PATH_GA, true, 720, 1},
};
#define NUM_STRATEGIES ((int)(sizeof strategies / sizeof strategies[0]))

static uwmp_planner_t planner;
static uwmp_problem_t problem;
static uwmp_scene_t scenes[3];
static uwmp_request_t scene_request[3];
static const char *scene_name[3];
static int num_scenes;
static uwmp_trajectory_t reference;

/* Failures are counted and the first few said in full. */
static int64_t failures;
static void say(const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 1, 2)))
#endif
    ;
static void say(const char *fmt, ...)
{
    failures++;
    if (failures > 12)
        return;
    va_list ap;
    va_start(ap, fmt);
    fprintf(stderr, "  FAIL ");
    vfprintf(stderr, fmt, ap);
    fputc('\n', stderr);
    va_end(ap);
}

static bool same_waypoints(const uwmp_trajectory_t *a, const uwmp_trajectory_t *b)
{
    return a->num_waypoints == b->num_waypoints &&
           !memcmp(a->waypoint, b->waypoint, (size_t)a->num_waypoints * sizeof a->waypoint[0]);
}

static void apply(const strategy_t *s, uwmp_request_t *r)
{
    r->settings.posture_search = s->search;
    r->settings.path_mode = s->path;
    if (s->ga_paper)
        uwmp_ga_options_paper(&r->settings.ga);
    else
        uwmp_ga_options_tuned(&r->settings.ga);
    r->settings.theta3_samples = s->theta3;
    r->settings.posture_beam = s->beam;
}

typedef struct {
    int64_t runs, late_runs, deadline_runs, ok_after_late;
    int64_t max_reads_after;
    int64_t max_fake_overrun_ns;
    int64_t tails[MAX_RUNS_PER_PAIR * 2];
    int32_t num_tails;
    int64_t max_tail_ns;
} tally_t;

static int cmp64(const void *a, const void *b)
{
    const int64_t x = *(const int64_t *)a, y = *(const int64_t *)b;
    return (x > y) - (x < y);
}

/* One run under fake clock f (already set up); judge it. */
static void run_once(const char *what, const uwmp_request_t *r, chk_fake_clock_t *f,
                     const uwmp_clock_t *clock, bool stepping, tally_t *t)
{
    f->budget_ns = r->deadline_us * 1000;
    const uwmp_status_t st = uwmp_planner_plan(&planner, r, clock);
    const int64_t work_end = chk_work_ns();
    const bool late = f->first_late_call != 0;
    t->runs++;
    if (!late) {
        if (st != reference.status || !same_waypoints(&planner.traj, &reference))
            say("%s: time never ran out (%lld reads), yet %s with %d waypoints differs from the plan "
                "without a clock "
                "(%s, %d): %s",
                what, (long long)f->calls, uwmp_status_name(st), (int)planner.traj.num_waypoints,
                uwmp_status_name(reference.status), (int)reference.num_waypoints, planner.traj.message);
        return;
    }
    t->late_runs++;
    const int64_t after = f->calls - f->first_late_call;
    if (after > t->max_reads_after)
        t->max_reads_after = after;
    if (after > DEADLINE_MAX_READS_AFTER)
        say("%s: %lld clock reads after the first late one (read %lld of %lld); at most %d", what,
            (long long)after, (long long)f->first_late_call, (long long)f->calls,
            DEADLINE_MAX_READS_AFTER);
    if (stepping) {
        const int64_t over = f->t_ns - f->late_ns;
        if (over > t->max_fake_overrun_ns)
            t->max_fake_overrun_ns = over;
        if (over > FAKE_OVERRUN_MAX_NS)
            say("%s: returned %.3f ms (fake) past the deadline", what, (double)over * 1e-6);
    }
    if (t->num_tails < (int32_t)(sizeof t->tails / sizeof t->tails[0]))
        t->tails[t->num_tails++] = work_end - f->work_first_late_ns;
    if (work_end - f->work_first_late_ns > t->max_tail_ns)
        t->max_tail_ns = work_end - f->work_first_late_ns;
    if (st == UWMP_STATUS_DEADLINE) {
        t->deadline_runs++;
        return;
    }
    if (st == UWMP_STATUS_OK) {
        t->ok_after_late++;
        if (!same_waypoints(&planner.traj, &reference))
            say("%s: time ran out at read %lld of %lld, yet OK with %d waypoints unlike the unhurried "
                "plan's %d "
                "(planes_cut %d): a plan cut short must say DEADLINE",
                what, (long long)f->first_late_call, (long long)f->calls,
                (int)planner.traj.num_waypoints, (int)reference.num_waypoints,
                (int)planner.traj.planes_cut);
        return;
    }
    say("%s: time ran out at read %lld of %lld and the plan says %s (\"%s\"), not DEADLINE", what,
        (long long)f->first_late_call, (long long)f->calls, uwmp_status_name(st), planner.traj.message);
}

static void load_scenes(void)
{
    uwmp_parse_error_t err;
    if (uwmp_problem_load("tools/scenes/table1.problem", &problem, &err) != 0)
        fail_msg("%s:%ld: %s", err.file, err.line, err.message);
    uwmp_fault_t f;
    assert_int_equal(uwmp_planner_init(&planner, NULL, &f), UWMP_OK);
    memcpy(&scenes[0], &problem.scene, sizeof scenes[0]);
    scene_request[0] = problem.request;
    scene_request[0].settings.link_clearance_min_mm = 0.0; /* Table I has little room for a margin */
    scene_name[0] = "table1";
    num_scenes = 1;
    /* two generated solvable scenes (sparse, wall) */
    static const chk_family_t fams[2] = {CHK_SPARSE, CHK_WALL};
    static const char *names[2] = {"sparse", "wall"};
    for (int k = 0; k < 2; k++) {
        chk_gen_info_t info;
        if (chk_generate(&planner, NULL, 99, k, fams[k], 30.0, false, 50000, &scenes[num_scenes],
                         &scene_request[num_scenes], NULL, &info)) {
            scene_request[num_scenes].settings.theta3_samples = 36;
            scene_name[num_scenes++] = names[k];
        }
    }
}

static void test_deadlines_every_strategy(void **state)
{
    (void)state;
    load_scenes();
    const long only = getenv("UWMP_DEADLINE_ONLY") ? strtol(getenv("UWMP_DEADLINE_ONLY"), NULL, 10) : -1;
    int pairs_ok = 0, pairs = 0;
    const int64_t t_start = chk_real_ns();
    for (int sc = 0; sc < num_scenes; sc++) {
        uwmp_fault_t fault;
        assert_int_equal(uwmp_planner_set_scene(&planner, &scenes[sc], &fault), UWMP_OK);
        for (int si = 0; si < NUM_STRATEGIES; si++) {
            if (only >= 0 && si != only)
                continue;
            const strategy_t *s = &strategies[si];
            uwmp_request_t r = scene_request[sc];
            apply(s, &r);
            r.deadline_us = 50000;
            pairs++;
            const int64_t t_pair = chk_real_ns();
            /* the plan without a clock */
            const uwmp_status_t st0 = uwmp_planner_plan(&planner, &r, NULL);
            const int64_t plan_ns = chk_real_ns() - t_pair;
            memcpy(&reference, &planner.traj, offsetof(uwmp_trajectory_t, waypoint));
            memcpy(reference.waypoint, planner.traj.waypoint,
                   (size_t)planner.traj.num_waypoints * sizeof reference.waypoint[0]);
            if (st0 != UWMP_STATUS_OK) {
                printf("deadlines: %s / %s: %s without a deadline (%s); not a scene for this test\n",
                       scene_name[sc], s->name, uwmp_status_name(st0), planner.traj.message);
                continue;
            }
            if (plan_ns > SLOW_PLAN_NS) {
                printf("deadlines: %s / %s: the plan takes %.0f ms; left out (too slow for this test)\n",
                       scene_name[sc], s->name, (double)plan_ns * 1e-6);
                continue;
            }
            pairs_ok++;
            /* How many reads the whole plan makes, on a clock that stands
             * still; three times, for the most work (CPU time) without a
             * read (the least of the three: a preemption hits one run). */
            chk_fake_clock_t f;
            uwmp_clock_t clock;
            tally_t t;
            memset(&t, 0, sizeof t);
            char what[160];
            snprintf(what, sizeof what, "%s / %s, still clock", scene_name[sc], s->name);
            int64_t gap_ns = INT64_MAX, reads = 0;
            for (int k = 0; k < 3; k++) {
                chk_fake_clock(&f, &clock, 0, 0, 0);
                run_once(what, &r, &f, &clock, false, &t);
                const int64_t tail = chk_work_ns() - f.work_last_ns; /* after the last read */
                const int64_t g = f.work_max_gap_ns > tail ? f.work_max_gap_ns : tail;
                gap_ns = g < gap_ns ? g : gap_ns;
                reads = f.calls;
            }
            if (gap_ns > WORK_GAP_MAX_NS)
                say("%s / %s: %.3f ms of work (CPU time) without a clock read in an unhurried plan (the "
                    "least of 3 "
                    "runs; at most %.1f ms): a deadline can be overrun by that much",
                    scene_name[sc], s->name, (double)gap_ns * 1e-6, WORK_GAP_MAX_NS * 1e-6);
            /* Runs within about PAIR_BUDGET_NS of real time (a cut plan
             * takes half a full one on average). */
            int64_t fit = 2 * PAIR_BUDGET_NS / (plan_ns > 1 ? plan_ns : 1);
            fit = fit < 6 ? 6 : (fit > MAX_RUNS_PER_PAIR - 40 ? MAX_RUNS_PER_PAIR - 40 : fit);
            const bool heavy = fit < 40;
            /* the N at which the clock jumps: 1..24, spread, the last few */
            int64_t ns[MAX_RUNS_PER_PAIR];
            int num = 0;
            const int64_t first = heavy ? 4 : 24, spread = heavy ? fit - 8 : fit - 24 - 5;
            for (int64_t n = 1; n <= first && n <= reads + 1; n++)
                ns[num++] = n;
            for (int64_t k = 1; k <= spread; k++) {
                const int64_t n = first + (reads - first) * k / (spread + 1);
                if (n > ns[num - 1] && n < reads - 3)
                    ns[num++] = n;
            }
            for (int64_t n = reads - 3; n <= reads + 1; n++)
                if (n > ns[num - 1])
                    ns[num++] = n;
            for (int k = 0; k < num; k++) {
                chk_fake_clock(&f, &clock, 0, ns[k], JUMP_NS);
                /* and from the jump on, every read a whole deadline later:
                 * whatever read the plan takes as its start, the next one is late */
                f.after_jump_step_ns = r.deadline_us * 1000 + 1000;
                snprintf(what, sizeof what, "%s / %s, clock jumps at read %lld of %lld", scene_name[sc],
                         s->name, (long long)ns[k], (long long)reads);
                run_once(what, &r, &f, &clock, false, &t);
            }
            /* stepping clocks, deadlines at 1/8 .. 7/8 of the reads */
            static const int64_t steps_ns[4] = {1000, 4000, 16000, 64000};
            for (int k = 0; k < 4; k += heavy ? 3 : 1)
                for (int e = 1; e <= 7; e += heavy ? 3 : 1) {
                    uwmp_request_t rs = r;
                    int64_t us = steps_ns[k] * reads * e / 8 / 1000;
                    rs.deadline_us = us < 1 ? 1 : us;
                    chk_fake_clock(&f, &clock, steps_ns[k], 0, 0);
                    snprintf(what, sizeof what,
                             "%s / %s, %lld us a read, deadline %lld us (%d/8 of %lld reads)",
                             scene_name[sc], s->name, (long long)steps_ns[k] / 1000,
                             (long long)rs.deadline_us, e, (long long)reads);
                    run_once(what, &rs, &f, &clock, true, &t);
                }
            qsort(t.tails, (size_t)t.num_tails, sizeof t.tails[0], cmp64);
            const int64_t median = t.num_tails ? t.tails[t.num_tails / 2] : 0;
            if (median > WORK_TAIL_MEDIAN_MAX_NS)
                say("%s / %s: median work (CPU time) from the first late read to the return %.3f ms (> "
                    "1 ms)",
                    scene_name[sc], s->name, (double)median * 1e-6);
            printf("deadlines: %-7s / %-27s %6lld reads, %3lld runs (%3lld late: %3lld DEADLINE, %2lld "
                   "OK at the end); "
                   "reads after late <= %lld, fake overrun <= %.3f ms, work after late: median %.3f ms, "
                   "max %.3f ms; "
                   "plan %.1f ms, most work between reads %.3f ms; %.2f s\n",
                   scene_name[sc], s->name, (long long)reads, (long long)t.runs, (long long)t.late_runs,
                   (long long)t.deadline_runs, (long long)t.ok_after_late, (long long)t.max_reads_after,
                   (double)t.max_fake_overrun_ns * 1e-6, (double)median * 1e-6,
                   (double)t.max_tail_ns * 1e-6, (double)plan_ns * 1e-6, (double)gap_ns * 1e-6,
                   (double)(chk_real_ns() - t_pair) * 1e-9);
            fflush(stdout);
        }
    }
    printf("deadlines: %d of %d scene x strategy pairs plan OK without a deadline; %lld failures; %.1f "
           "s\n",
           pairs_ok, pairs, (long long)failures, (double)(chk_real_ns() - t_start) * 1e-9);
    fflush(stdout);
    if (only < 0)
        assert_true(pairs_ok >= 8);
    if (failures)
        fail_msg("%lld deadline failures (the first are listed above)", (long long)failures);
}

/* A deadline shorter than anything the planner can do (1 us with a clock
 * that moves 1 us a read), for every strategy and every scene, whatever
 * the plan would have said: DEADLINE, never a status that blames the
 * scene. Fails on any other status (OK included: no plan is done in one read). */
static void test_deadline_at_once(void **state)
{
    (void)state;
    if (!num_scenes)
        load_scenes();
    int64_t bad = 0;
    for (int sc = 0; sc < num_scenes; sc++) {
        uwmp_fault_t fault;
        assert_int_equal(uwmp_planner_set_scene(&planner, &scenes[sc], &fault), UWMP_OK);
        for (int si = 0; si < NUM_STRATEGIES; si++) {
            uwmp_request_t r = scene_request[sc];
            apply(&strategies[si], &r);
            r.deadline_us = 1;
            chk_fake_clock_t f;
            uwmp_clock_t clock;
            chk_fake_clock(&f, &clock, 1000, 0, 0);
            const uwmp_status_t st = uwmp_planner_plan(&planner, &r, &clock);
            if (st != UWMP_STATUS_DEADLINE) {
                bad++;
                fprintf(stderr, "  FAIL %s / %s, 1 us deadline: %s (%s) after %lld reads\n",
                        scene_name[sc], strategies[si].name, uwmp_status_name(st), planner.traj.message,
                        (long long)f.calls);
            }
        }
    }
    assert_int_equal(bad, 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_deadlines_every_strategy),
        cmocka_unit_test(test_deadline_at_once),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
