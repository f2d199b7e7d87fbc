/* uwmpd end to end over udpm:// (tests/support/lcm/harness.h: a private
 * network namespace when the machine allows it, else loopback with ttl=0;
 * a channel prefix of its own): the Table I scene and request get exactly
 * one OK trajectory; a NaN field gets BAD_REQUEST naming it; an old scene
 * gets STALE_SCENE; garbage on each channel is counted and the daemon keeps
 * serving; a burst of requests gets one reply each; RSS stays flat; SIGTERM
 * gives a final status and exit 0.
 *
 * Every wait has a timeout, the daemon dies with this process
 * (PR_SET_PDEATHSIG) and the group teardown kills it if a test failed. */
#define _GNU_SOURCE
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <time.h>

#include "support/uwmp_test.h"
#include "support/lcm/harness.h"

#define REPLY_TIMEOUT_MS 5000
#define DEADLINE_US \
    UWMP_BRIDGE_DEFAULT_MAX_DEADLINE_US /* the most the daemon allows: the sanitizer build plans several times slower */
#ifndef UWMP_E2E_BURST
#define UWMP_E2E_BURST 1000
#endif
#define LATENCY_RUNS 200

static int64_t seen_id[UWMP_E2E_BURST + 16];
static int64_t burst_base = -1;
static int64_t burst_dupes;

static void on_reply(const uwmp_lcm_trajectory_t *m, const lcm_recv_buf_t *rb)
{
    (void)rb;
    if (burst_base >= 0 && m->request_id >= burst_base && m->request_id < burst_base + UWMP_E2E_BURST) {
        if (seen_id[m->request_id - burst_base]++)
            burst_dupes++;
    }
}

static int64_t now_ms(void)
{
    return uwmp_h_now_us() / 1000;
}

static int group_setup(void **state)
{
    (void)state;
    if (uwmp_h_init("UWMPT"))
        return -1;
    uwmp_h.problem.request.deadline_us = DEADLINE_US;
    uwmp_h.on_reply = on_reply;
    return uwmp_h_start_daemon(NULL);
}

static int group_teardown(void **state)
{
    (void)state;
    uwmp_h_fini();
    return 0;
}

/* ---- the tests, in order (they share one daemon) ---------------------------------- */

static void test_no_scene(void **state)
{
    (void)state;
    assert_int_equal(uwmp_h.status.state, UWMP_LCM_PLANNER_STATUS_T_NO_SCENE);
    uwmp_h_ask(&uwmp_h.problem.request, 1, 1);
    assert_int_equal(uwmp_h.last.status, UWMP_LCM_TRAJECTORY_T_STALE_SCENE);
}

static void test_table1_gets_one_ok_trajectory(void **state)
{
    (void)state;
    uwmp_h_publish_scene(1);
    uwmp_h_drain(
        100); /* the scene is built before the request is read either way; this keeps the order obvious */
    const int64_t before = uwmp_h.replies;
    uwmp_h_ask(&uwmp_h.problem.request, 2, 1);
    if (uwmp_h.last.status != UWMP_LCM_TRAJECTORY_T_OK)
        fail_msg("status %d: %s", uwmp_h.last.status, uwmp_h.last.message);
    assert_true(uwmp_h.last.num_waypoints >= 2);
    for (int a = 0; a < 3; a++)
        assert_double_equal(uwmp_h.last.last_tip[a], uwmp_h.problem.request.goal_mm[a],
                            uwmp_h.problem.scene.cube_mm);
    uwmp_h_drain(300); /* and no second reply */
    assert_int_equal(uwmp_h.replies, before + 1);
    assert_int_equal(uwmp_h.status.state, UWMP_LCM_PLANNER_STATUS_T_IDLE);
    assert_int_equal(uwmp_h.status.scene_id, 1);
    assert_int_equal(uwmp_h.status.replies_ok, 1);
}

static void test_nan_is_bad_request(void **state)
{
    (void)state;
    uwmp_request_t r = uwmp_h.problem.request;
    r.goal_mm[1] = NAN;
    uwmp_h_ask(&r, 3, 1);
    assert_int_equal(uwmp_h.last.status, UWMP_LCM_TRAJECTORY_T_BAD_REQUEST);
    assert_int_equal(strncmp(uwmp_h.last.message, "goal_mm", 7), 0);
}

static void test_stale_scene(void **state)
{
    (void)state;
    uwmp_h_publish_scene(2);
    uwmp_h_drain(100);
    uwmp_h_ask(&uwmp_h.problem.request, 4, 1);
    assert_int_equal(uwmp_h.last.status, UWMP_LCM_TRAJECTORY_T_STALE_SCENE);
    uwmp_h_ask(&uwmp_h.problem.request, 5, 2);
    assert_int_equal(uwmp_h.last.status, UWMP_LCM_TRAJECTORY_T_OK);
}

static void test_garbage_is_counted(void **state)
{
    (void)state;
    uwmp_h_drain(100);
    const int64_t bad = uwmp_h.status.bad_messages;
    static const char junk[] = "definitely not an LCM message";
    assert_int_equal(lcm_publish(uwmp_h.lcm, uwmp_h.ch[UWMP_CH_SCENE], junk, sizeof junk), 0);
    assert_int_equal(lcm_publish(uwmp_h.lcm, uwmp_h.ch[UWMP_CH_PLAN_REQUEST], junk, sizeof junk), 0);
    assert_int_equal(lcm_publish(uwmp_h.lcm, uwmp_h.ch[UWMP_CH_JOINT_STATE], junk, sizeof junk), 0);
    uwmp_h_ask(&uwmp_h.problem.request, 6, 2); /* still serving, and the scene survived */
    assert_int_equal(uwmp_h.last.status, UWMP_LCM_TRAJECTORY_T_OK);
    uwmp_h_drain(100);
    assert_int_equal(uwmp_h.status.bad_messages, bad + 3);
}

/* Request to reply over loopback, one at a time. */
static int cmp_i64(const void *a, const void *b)
{
    const int64_t x = *(const int64_t *)a, y = *(const int64_t *)b;
    return (x > y) - (x < y);
}

/* Bounds of the latency test: generous on purpose, so that only a broken
 * daemon fails them, never a loaded machine. A latency figure belongs to a
 * benchmark (it is printed here, not asserted). */
#define PLAN_SLACK_US \
    50000 /* plan_us may pass deadline_us by this much: the deadline is read between steps */
#define REPLY_MARGIN_US 1000000 /* the reply arrives within deadline_us + this of the publish */

/* LATENCY_RUNS Table I requests, each published after the previous reply.
 * Asserts only what is deterministic: exactly one reply per request (none
 * missing, none twice, none late: the count after a final uwmp_h_drain), carrying
 * the request's request_id, uwmp_h.status OK, at least two waypoints (start and
 * goal), 0 < plan_us <= deadline_us + PLAN_SLACK_US, and the reply handled
 * here within deadline_us + REPLY_MARGIN_US of the publish (monotonic
 * clock). Fails if a request gets no reply, a second one or another
 * request's, any uwmp_h.status but OK, fewer than two waypoints, a plan_us of 0 or
 * past its bound, or a reply later than deadline + 1 s. Prints the measured
 * request-to-reply time (LCM's receive time less the publish time) and its
 * share beyond plan_us, with the bound, on the line starting "e2e:". */
static void test_latency(void **state)
{
    (void)state;
    static int64_t rtt[LATENCY_RUNS], over[LATENCY_RUNS];
    const int64_t deadline_us = uwmp_h.problem.request.deadline_us;
    const int64_t bound_us = deadline_us + REPLY_MARGIN_US;
    int64_t worst_us = 0;
    for (int i = 0; i < LATENCY_RUNS; i++) {
        const int64_t id = 1000 + i, before = uwmp_h.replies;
        struct timespec m0, m1;
        clock_gettime(CLOCK_MONOTONIC, &m0);
        const int64_t t0 = uwmp_bridge_wall_us();
        uwmp_h_ask(&uwmp_h.problem.request, id, 2); /* waits for a reply and checks its request_id */
        clock_gettime(CLOCK_MONOTONIC, &m1);
        const int64_t elapsed_us = (int64_t)(m1.tv_sec - m0.tv_sec) * 1000000 +
                                   (m1.tv_nsec - m0.tv_nsec) / 1000;
        if (uwmp_h.replies != before + 1)
            fail_msg("request %lld: %lld replies, expected exactly one", (long long)id,
                     (long long)(uwmp_h.replies - before));
        assert_int_equal(uwmp_h.last.request_id, id);
        if (uwmp_h.last.status != UWMP_LCM_TRAJECTORY_T_OK)
            fail_msg("request %lld: status %d: %s", (long long)id, uwmp_h.last.status,
                     uwmp_h.last.message);
        if (uwmp_h.last.num_waypoints < 2)
            fail_msg("request %lld: OK with %d waypoints", (long long)id,
                     (int)uwmp_h.last.num_waypoints);
        if (!(uwmp_h.last.plan_us > 0 && uwmp_h.last.plan_us <= deadline_us + PLAN_SLACK_US))
            fail_msg("request %lld: plan_us %ld, expected 0 < plan_us <= deadline %lld + slack %d us",
                     (long long)id, (long)uwmp_h.last.plan_us, (long long)deadline_us, PLAN_SLACK_US);
        if (elapsed_us > bound_us)
            fail_msg("request %lld: reply after %.3f ms, bound deadline %.0f ms + margin %.0f ms",
                     (long long)id, elapsed_us / 1000.0, deadline_us / 1000.0, REPLY_MARGIN_US / 1000.0);
        if (elapsed_us > worst_us)
            worst_us = elapsed_us;
        rtt[i] = uwmp_h.last.recv_utime - t0;
        over[i] = rtt[i] - uwmp_h.last.plan_us;
    }
    const int64_t total = uwmp_h.replies;
    uwmp_h_drain(300); /* a duplicate of the uwmp_h.last request's reply would arrive now */
    if (uwmp_h.replies != total)
        fail_msg("%lld replies after the last request's", (long long)(uwmp_h.replies - total));
    qsort(rtt, LATENCY_RUNS, sizeof rtt[0], cmp_i64);
    qsort(over, LATENCY_RUNS, sizeof over[0], cmp_i64);
    printf("e2e: Table I request to reply over udpm loopback, %d runs: median %.3f ms, p99 %.3f ms, max "
           "%.3f ms; "
           "less plan_us: median %.3f ms, max %.3f ms; bound (asserted) deadline %.0f ms + %.0f ms "
           "margin, "
           "worst seen %.3f ms\n",
           LATENCY_RUNS, rtt[LATENCY_RUNS / 2] / 1000.0, rtt[LATENCY_RUNS * 99 / 100] / 1000.0,
           rtt[LATENCY_RUNS - 1] / 1000.0, over[LATENCY_RUNS / 2] / 1000.0,
           over[LATENCY_RUNS - 1] / 1000.0, deadline_us / 1000.0, REPLY_MARGIN_US / 1000.0,
           worst_us / 1000.0);
}

static void test_burst_gets_every_reply(void **state)
{
    (void)state;
    const long rss0 = uwmp_h_daemon_rss_kib();
    burst_base = 100000;
    memset(seen_id, 0, sizeof seen_id);
    const int64_t before = uwmp_h.replies;
    uwmp_request_t r = uwmp_h.problem.request;
    r.deadline_us = 50000; /* queued ones may run out of it: answered DEADLINE, still answered */
    for (int i = 0; i < UWMP_E2E_BURST; i++) {
        uwmp_h_publish_request(&r, burst_base + i, 2);
        if (i % 64 == 63)
            lcm_handle_timeout(uwmp_h.lcm, 0); /* keep our own receive queue moving */
    }
    if (!uwmp_h_wait_for(&uwmp_h.replies, before + UWMP_E2E_BURST, 15000))
        fail_msg("%lld of %d replies; the daemon saw %lld requests",
                 (long long)(uwmp_h.replies - before), UWMP_E2E_BURST,
                 (long long)uwmp_h.status.requests);
    uwmp_h_drain(200);
    assert_int_equal(uwmp_h.replies - before, UWMP_E2E_BURST);
    assert_int_equal(burst_dupes, 0);
    for (int i = 0; i < UWMP_E2E_BURST; i++)
        assert_int_equal(seen_id[i], 1);
    const long rss1 = uwmp_h_daemon_rss_kib();
    printf("e2e: %d requests back to back: %d replies (%lld ok), daemon RSS %ld -> %ld KiB\n",
           UWMP_E2E_BURST, UWMP_E2E_BURST, (long long)uwmp_h.status.replies_ok, rss0, rss1);
    /* Flat after warm-up: the latency runs warmed it; LCM's queues and glib's
     * slices may settle a little. */
    assert_true(rss1 - rss0 < 4096);
    burst_base = -1;
}

static void test_sigterm_exits_zero(void **state)
{
    (void)state;
    const int64_t before = uwmp_h.statuses;
    assert_int_equal(kill(uwmp_h.daemon_pid, SIGTERM), 0);
    int wst = 0;
    pid_t got = 0;
    const int64_t end = now_ms() + REPLY_TIMEOUT_MS;
    while ((got = waitpid(uwmp_h.daemon_pid, &wst, WNOHANG)) == 0 && now_ms() < end)
        lcm_handle_timeout(uwmp_h.lcm, 20);
    if (got != uwmp_h.daemon_pid)
        fail_msg("uwmpd did not exit within %d ms of SIGTERM", REPLY_TIMEOUT_MS);
    uwmp_h.daemon_pid = -1;
    assert_true(WIFEXITED(wst));
    assert_int_equal(WEXITSTATUS(wst), 0);
    uwmp_h_drain(100);
    assert_true(uwmp_h.statuses > before); /* the final uwmp_h.status */
}

int main(int argc, char **argv)
{
    uwmp_h_enter_netns(argc, argv);
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_no_scene),
        cmocka_unit_test(test_table1_gets_one_ok_trajectory),
        cmocka_unit_test(test_nan_is_bad_request),
        cmocka_unit_test(test_stale_scene),
        cmocka_unit_test(test_garbage_is_counted),
        cmocka_unit_test(test_latency),
        cmocka_unit_test(test_burst_gets_every_reply),
        cmocka_unit_test(test_sigterm_exits_zero),
    };
    return cmocka_run_group_tests(tests, group_setup, group_teardown);
}
