/* uwmpd's promises under pressure (issue 14), over udpm:// with the shared
 * harness (tests/support/lcm/harness.h: a private network namespace when
 * the machine allows it). One daemon, started with --settings FILE, runs
 * the tests in order:
 *   - the status carries the version, and requests = replies_ok +
 *     replies_failed + queued in every status received (the whole run);
 *   - a 60 s deadline is BAD_REQUEST naming deadline_us (--max-deadline-ms
 *     200, the default);
 *   - the heaviest allowed request (720 theta3 samples, a 2 pi joint step,
 *     the largest GA, and through the settings file the exact path search,
 *     the guide always on and every fallback) is answered within its
 *     200 ms deadline plus the transport margin;
 *   - SIGHUP re-reads the settings file (a clearance no path can keep makes
 *     the plan fail; a broken file is logged and the settings in use stay;
 *     the good file again plans OK), and SIGUSR1 only logs;
 *   - 6,000 requests published behind that heaviest plan are all answered
 *     exactly once: those the queue holds DEADLINE (they waited past their
 *     50 ms), the rest OVERLOADED at once, counted in `overloaded`;
 *   - SIGTERM right after a burst of 2,000: every one answered exactly
 *     once (planned, DEADLINE "the daemon is shutting down" or OVERLOADED),
 *     a final status with nothing queued, exit 0. */
#define _GNU_SOURCE
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <unistd.h>

#include "support/uwmp_test.h"
#include "support/lcm/harness.h"
#include "uwmp/version.h"

#define MAX_IDS 8192
#define OVERLOAD_COUNT 6000
#define SHUTDOWN_BURST 2000
#define TRANSPORT_MARGIN_US \
    100000 /* the reply arrives within deadline + this of the publish (loaded 2-CPU machine) */
#define PLAN_SLACK_US \
    50000 /* plan_us may pass the deadline by this (as test_lcm_e2e): read between steps, and a loaded 2-CPU machine preempts */

static char settings_path[96];
static const char *const daemon_args[] = {"--settings", settings_path, NULL};

/* Replies to ids base .. base + MAX_IDS - 1. */
static int64_t id_base = -1;
static int reply_count[MAX_IDS];
static int8_t reply_status[MAX_IDS];
static char reply_message[MAX_IDS][64];
static int32_t reply_plan_us[MAX_IDS];

static void on_reply(const uwmp_lcm_trajectory_t *m, const lcm_recv_buf_t *rb)
{
    (void)rb;
    if (id_base < 0 || m->request_id < id_base || m->request_id >= id_base + MAX_IDS)
        return;
    const int i = (int)(m->request_id - id_base);
    reply_count[i]++;
    reply_status[i] = m->status;
    reply_plan_us[i] = m->plan_us;
    snprintf(reply_message[i], sizeof reply_message[i], "%s", m->message);
}

static void track_ids(int64_t base)
{
    id_base = base;
    memset(reply_count, 0, sizeof reply_count);
}

static void write_settings(const char *text)
{
    FILE *f = fopen(settings_path, "w");
    assert_non_null(f);
    fputs(text, f);
    assert_int_equal(fclose(f), 0);
}

/* Send SIGHUP and wait for the daemon to say what it did with the file. */
static void sighup_and_wait(const char *log_needle)
{
    const int before = uwmp_h_log_count(log_needle);
    assert_int_equal(kill(uwmp_h.daemon_pid, SIGHUP), 0);
    if (!uwmp_h_wait_log(log_needle, before, uwmp_h.reply_timeout_ms)) {
        uwmp_h_print_daemon_log();
        fail_msg("no '%s' in the daemon's log after SIGHUP", log_needle);
    }
}

static int group_setup(void **state)
{
    (void)state;
    if (uwmp_h_init("UWMPD"))
        return -1;
    uwmp_h.on_reply = on_reply;
    snprintf(settings_path, sizeof settings_path, "/tmp/uwmpd-settings-%d", (int)getpid());
    FILE *f = fopen(settings_path, "w");
    if (!f)
        return -1;
    fputs("uwmp-settings 1\n", f);
    fclose(f);
    if (uwmp_h_start_daemon(daemon_args))
        return -1;
    uwmp_h_publish_scene(1);
    uwmp_h_drain(200);
    return 0;
}

static int group_teardown(void **state)
{
    (void)state;
    uwmp_h_fini();
    unlink(settings_path);
    return 0;
}

/* Table I with a deadline the daemon allows. */
static uwmp_request_t table1(int64_t deadline_us)
{
    uwmp_request_t r = uwmp_h.problem.request;
    r.deadline_us = deadline_us;
    return r;
}

static void test_status_has_version_and_table1_plans(void **state)
{
    (void)state;
    const uwmp_request_t r = table1(UWMP_BRIDGE_DEFAULT_MAX_DEADLINE_US);
    uwmp_h_ask(&r, 1, 1);
    if (uwmp_h.last.status != UWMP_LCM_TRAJECTORY_T_OK)
        fail_msg("Table I: status %d: %s", uwmp_h.last.status, uwmp_h.last.message);
    uwmp_h_drain(100);
    assert_string_equal(uwmp_h.version, uwmp_version());
    assert_int_equal(uwmp_h.status.queued, 0);
    assert_int_equal(uwmp_h.invariant_violations, 0);
}

static void test_sixty_second_deadline_refused(void **state)
{
    (void)state;
    const uwmp_request_t r = table1(60000000);
    const int64_t t0 = uwmp_h_now_us();
    uwmp_h_ask(&r, 2, 1);
    const int64_t took = uwmp_h_now_us() - t0;
    assert_int_equal(uwmp_h.last.status, UWMP_LCM_TRAJECTORY_T_BAD_REQUEST);
    if (strncmp(uwmp_h.last.message, "deadline_us:", 12) != 0)
        fail_msg("the reply names '%s', expected deadline_us", uwmp_h.last.message);
    assert_true(took < 1000000); /* refused, not planned */
}

/* The heaviest request the daemon takes; through the settings file the
 * settings the wire lacks at their heaviest too. */
#define HEAVY_SETTINGS                                                                          \
    "uwmp-settings 1\npath_mode exact\nguide on\nmax_fallbacks 100000\nmax_backtracks 100000\n" \
    "posture_search chain\nga_stall 0\n"

static uwmp_request_t heaviest(void)
{
    uwmp_request_t r = table1(UWMP_BRIDGE_DEFAULT_MAX_DEADLINE_US);
    r.settings.theta3_samples = UWMP_MAX_THETA3_SAMPLES;
    r.settings.max_joint_step_rad = 2.0 * M_PI;
    r.settings.population = UWMP_MAX_POPULATION;
    r.settings.generations = UWMP_MAX_GENERATIONS;
    return r;
}

static void test_heaviest_request_within_deadline(void **state)
{
    (void)state;
    write_settings(HEAVY_SETTINGS);
    sighup_and_wait("settings re-read");
    const uwmp_request_t r = heaviest();
    const int64_t t0 = uwmp_h_now_us();
    uwmp_h_ask(&r, 3, 1);
    const int64_t took = uwmp_h_now_us() - t0;
    printf("daemon: heaviest allowed request (theta3_samples %d, max_joint_step 2 pi, population %d, "
           "generations %d, "
           "exact path, guide on): %s after %.1f ms (plan_us %.1f ms), deadline %.0f ms\n",
           UWMP_MAX_THETA3_SAMPLES, UWMP_MAX_POPULATION, UWMP_MAX_GENERATIONS,
           uwmp_status_name((uwmp_status_t)uwmp_h.last.status), took / 1000.0,
           uwmp_h.last.plan_us / 1000.0, r.deadline_us / 1000.0);
    if (uwmp_h.last.plan_us > r.deadline_us + PLAN_SLACK_US)
        fail_msg("plan_us %ld past the deadline %lld + %d us", (long)uwmp_h.last.plan_us,
                 (long long)r.deadline_us, PLAN_SLACK_US);
    if (took > r.deadline_us + TRANSPORT_MARGIN_US)
        fail_msg("reply after %.1f ms, deadline %.0f ms + margin %.0f ms", took / 1000.0,
                 r.deadline_us / 1000.0, TRANSPORT_MARGIN_US / 1000.0);
}

/* A request whose clearance_min_mm is 0 on the wire: the settings file's. */
static int8_t ask_with_file_clearance(int64_t id)
{
    uwmp_request_t r = table1(UWMP_BRIDGE_DEFAULT_MAX_DEADLINE_US);
    r.settings.clearance_min_mm = 0.0; /* 0 on the wire: the daemon's default */
    uwmp_h_ask(&r, id, 1);
    return uwmp_h.last.status;
}

static void test_sighup_rereads_settings(void **state)
{
    (void)state;
    write_settings("uwmp-settings 1\n");
    sighup_and_wait("settings re-read");
    assert_int_equal(ask_with_file_clearance(10), UWMP_LCM_TRAJECTORY_T_OK);
    /* 10 m from every obstacle: no cube of Table I is that far. */
    write_settings("uwmp-settings 1\nclearance_min_mm 10000\n");
    sighup_and_wait("settings re-read");
    const int8_t blocked = ask_with_file_clearance(11);
    assert_int_not_equal(blocked, UWMP_LCM_TRAJECTORY_T_OK);
    /* A broken file: logged with its line, the settings in use stay. */
    write_settings("uwmp-settings 1\nclearance_min_mm -3\n");
    sighup_and_wait("not taken");
    assert_true(uwmp_h_log_count("clearance_min_mm") > 0);
    assert_int_equal(ask_with_file_clearance(12), blocked);
    write_settings("uwmp-settings 1\n");
    sighup_and_wait("settings re-read");
    assert_int_equal(ask_with_file_clearance(13), UWMP_LCM_TRAJECTORY_T_OK);
    /* SIGUSR1 logs the counters and changes nothing. */
    const int before = uwmp_h_log_count("SIGUSR1:");
    assert_int_equal(kill(uwmp_h.daemon_pid, SIGUSR1), 0);
    assert_true(uwmp_h_wait_log("SIGUSR1:", before, uwmp_h.reply_timeout_ms));
    assert_int_equal(ask_with_file_clearance(14), UWMP_LCM_TRAJECTORY_T_OK);
    assert_int_equal(waitpid(uwmp_h.daemon_pid, NULL, WNOHANG), 0); /* alive */
}

/* Publish n requests (ids base..), handling our own receive queue between them. */
static void burst(const uwmp_request_t *r, int64_t base, int n)
{
    for (int i = 0; i < n; i++) {
        uwmp_h_publish_request(r, base + i, 1);
        if (i % 32 == 31)
            lcm_handle_timeout(uwmp_h.lcm, 0);
    }
}

/* Every id of base..base+n-1 answered exactly once; counts per status. */
static void expect_each_answered_once(int n, int counts[UWMP_STATUS_COUNT_])
{
    const int64_t end = uwmp_h_now_us() + 30000000;
    for (int i = 0; i < n; i++)
        while (reply_count[i] == 0 && uwmp_h_now_us() < end)
            lcm_handle_timeout(uwmp_h.lcm, 20);
    uwmp_h_drain(300); /* a duplicate would arrive now */
    memset(counts, 0, sizeof(int) * UWMP_STATUS_COUNT_);
    int missing = 0, twice = 0;
    for (int i = 0; i < n; i++) {
        missing += reply_count[i] == 0;
        twice += reply_count[i] > 1;
        if (reply_count[i] && reply_status[i] >= 0 && reply_status[i] < UWMP_STATUS_COUNT_)
            counts[reply_status[i]]++;
    }
    if (missing || twice)
        fail_msg("%d requests: %d never answered, %d answered more than once (daemon: %lld requests, "
                 "%lld queued)",
                 n, missing, twice, (long long)uwmp_h.status.requests, (long long)uwmp_h.status.queued);
}

static void test_6000_behind_a_long_plan(void **state)
{
    (void)state;
    write_settings(HEAVY_SETTINGS);
    sighup_and_wait("settings re-read");
    uwmp_h_drain(100);
    const uwmp_lcm_planner_status_t before = uwmp_h.status;
    track_ids(100000);
    const uwmp_request_t long_one = heaviest();
    uwmp_h_publish_request(&long_one, id_base, 1);
    const uwmp_request_t r = table1(50000);
    const int64_t t0 = uwmp_h_now_us();
    burst(&r, id_base + 1, OVERLOAD_COUNT);
    const int64_t published_us = uwmp_h_now_us() - t0;
    int counts[UWMP_STATUS_COUNT_];
    expect_each_answered_once(OVERLOAD_COUNT + 1, counts);
    uwmp_h_drain(200);
    const uwmp_lcm_planner_status_t *after = &uwmp_h.status;
    printf("daemon: %d requests in %.1f ms behind one %s plan of %.1f ms: all answered once: %d ok, %d "
           "deadline, "
           "%d overloaded, %d other; the daemon counted %lld requests, %lld overloaded, %lld queued at "
           "the end\n",
           OVERLOAD_COUNT, published_us / 1000.0, uwmp_status_name((uwmp_status_t)reply_status[0]),
           reply_plan_us[0] / 1000.0, counts[UWMP_STATUS_OK], counts[UWMP_STATUS_DEADLINE],
           counts[UWMP_STATUS_OVERLOADED],
           OVERLOAD_COUNT + 1 - counts[UWMP_STATUS_OK] - counts[UWMP_STATUS_DEADLINE] -
               counts[UWMP_STATUS_OVERLOADED],
           (long long)(after->requests - before.requests),
           (long long)(after->overloaded - before.overloaded), (long long)after->queued);
    assert_int_equal(after->requests - before.requests, OVERLOAD_COUNT + 1);
    assert_int_equal(after->overloaded - before.overloaded, counts[UWMP_STATUS_OVERLOADED]);
    assert_int_equal(after->queued, 0);
    assert_int_equal(after->requests, after->replies_ok + after->replies_failed + after->queued);
    /* More than the queue holds arrived during the long plan: some were refused at once. */
    assert_true(counts[UWMP_STATUS_OVERLOADED] > 0);
    for (int i = 1; i <= OVERLOAD_COUNT; i++)
        if (reply_status[i] == UWMP_STATUS_OVERLOADED &&
            strstr(reply_message[i], "queue is full") == NULL)
            fail_msg("OVERLOADED with '%s'", reply_message[i]);
    assert_int_equal(uwmp_h.invariant_violations, 0);
    write_settings("uwmp-settings 1\n");
    sighup_and_wait("settings re-read");
    id_base = -1;
}

static void test_sigterm_after_a_burst_answers_all(void **state)
{
    (void)state;
    track_ids(200000);
    const uwmp_request_t r = table1(UWMP_BRIDGE_DEFAULT_MAX_DEADLINE_US);
    burst(&r, id_base, SHUTDOWN_BURST);
    const int64_t statuses = uwmp_h.statuses;
    assert_int_equal(kill(uwmp_h.daemon_pid, SIGTERM), 0);
    int wst = 0;
    pid_t got = 0;
    const int64_t end = uwmp_h_now_us() + (int64_t)uwmp_h.reply_timeout_ms * 1000;
    while ((got = waitpid(uwmp_h.daemon_pid, &wst, WNOHANG)) == 0 && uwmp_h_now_us() < end)
        lcm_handle_timeout(uwmp_h.lcm, 10);
    if (got != uwmp_h.daemon_pid)
        fail_msg("uwmpd did not exit within %d ms of SIGTERM", uwmp_h.reply_timeout_ms);
    uwmp_h.daemon_pid = -1;
    int counts[UWMP_STATUS_COUNT_];
    expect_each_answered_once(SHUTDOWN_BURST, counts);
    int shutting = 0;
    for (int i = 0; i < SHUTDOWN_BURST; i++)
        shutting += reply_status[i] == UWMP_STATUS_DEADLINE && strstr(reply_message[i], "shutting "
                                                                                        "down") != NULL;
    printf("daemon: SIGTERM right after %d requests: all answered once: %d ok, %d DEADLINE 'shutting "
           "down', "
           "%d other deadline, %d overloaded; exit %d\n",
           SHUTDOWN_BURST, counts[UWMP_STATUS_OK], shutting, counts[UWMP_STATUS_DEADLINE] - shutting,
           counts[UWMP_STATUS_OVERLOADED], WIFEXITED(wst) ? WEXITSTATUS(wst) : -1);
    assert_true(WIFEXITED(wst));
    assert_int_equal(WEXITSTATUS(wst), 0);
    assert_true(shutting > 0);
    assert_true(uwmp_h.statuses > statuses); /* the final status */
    assert_int_equal(uwmp_h.status.queued, 0);
    assert_int_equal(uwmp_h.status.requests, uwmp_h.status.replies_ok + uwmp_h.status.replies_failed);
    assert_int_equal(uwmp_h.invariant_violations, 0);
    id_base = -1;
}

int main(int argc, char **argv)
{
    uwmp_h_enter_netns(argc, argv);
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_status_has_version_and_table1_plans),
        cmocka_unit_test(test_sixty_second_deadline_refused),
        cmocka_unit_test(test_heaviest_request_within_deadline),
        cmocka_unit_test(test_sighup_rereads_settings),
        cmocka_unit_test(test_6000_behind_a_long_plan),
        cmocka_unit_test(test_sigterm_after_a_burst_answers_all),
    };
    return cmocka_run_group_tests(tests, group_setup, group_teardown);
}
