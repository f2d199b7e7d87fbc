/* Faults against a running uwmpd (issue 9 §5), over udpm:// with the shared
 * harness (tests/support/lcm/harness.h: a private network namespace, a
 * channel prefix of its own), as tests/test_lcm_e2e.c:
 *   - a flood of garbage on PLAN_REQUEST (UWMP_FLOOD_HZ, default 2000, for
 *     UWMP_FLOOD_SECONDS, default 2; `make flood-long`: 10 kHz for 10 s)
 *     while a valid Table I request goes out every 100 ms: every valid
 *     request gets exactly one OK reply within its deadline plus a margin,
 *     and the garbage is counted in bad_messages;
 *   - SIGKILL, then a restart: the daemon reports NO_SCENE and answers
 *     STALE_SCENE until a scene arrives, then plans again; every request
 *     sent before the kill had been answered (nothing acknowledged is lost:
 *     the daemon keeps no state beyond the current scene).
 * UWMP_DAEMON_WRAPPER (e.g. valgrind ...) runs the daemon under a wrapper
 * (`make valgrind`); UWMP_REPLY_TIMEOUT_MS and UWMP_FLOOD_DEADLINE_MS widen
 * the waits for it. */
#define _GNU_SOURCE
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>

#include "support/uwmp_test.h"
#include "support/lcm/harness.h"

#define MARGIN_MS 200 /* transport + scheduling on a loaded 2-CPU machine */
#define MAX_VALID 4096

/* Valid requests of the flood: id base + i, sent and answered times. */
static int64_t valid_base = -1;
static int64_t sent_us[MAX_VALID], answered_us[MAX_VALID];
static int8_t answered_status[MAX_VALID];
static int answered_count[MAX_VALID];

static void on_reply(const uwmp_lcm_trajectory_t *m, const lcm_recv_buf_t *rb)
{
    (void)rb;
    if (valid_base >= 0 && m->request_id >= valid_base && m->request_id < valid_base + MAX_VALID) {
        const int i = (int)(m->request_id - valid_base);
        answered_count[i]++;
        answered_us[i] = uwmp_h_now_us();
        answered_status[i] = m->status;
    }
}

static int env_int(const char *name, int def)
{
    const char *v = getenv(name);
    return v && *v ? atoi(v) : def;
}

/* The daemon allows the flood's deadline (valgrind's is wide). */
static char max_deadline_ms[16];
static const char *const daemon_args[] = {"--max-deadline-ms", max_deadline_ms, NULL};

static int group_setup(void **state)
{
    (void)state;
    if (uwmp_h_init("UWMPF"))
        return -1;
    uwmp_h.on_reply = on_reply;
    /* Every request of these tests gets the flood's deadline (wide under valgrind). */
    uwmp_h.problem.request.deadline_us = (int64_t)env_int("UWMP_FLOOD_DEADLINE_MS", 500) * 1000;
    snprintf(max_deadline_ms, sizeof max_deadline_ms, "%d", env_int("UWMP_FLOOD_DEADLINE_MS", 500));
    return uwmp_h_start_daemon(daemon_args);
}

static int group_teardown(void **state)
{
    (void)state;
    uwmp_h_fini();
    return 0;
}

/* splitmix64: the garbage is the same on every run. */
static uint64_t rng_state = 0x9e3779b97f4a7c15ull;
static uint64_t next64(void)
{
    uint64_t z = (rng_state += 0x9e3779b97f4a7c15ull);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return z ^ (z >> 31);
}

static void test_flood_of_garbage(void **state)
{
    (void)state;
    const int seconds = env_int("UWMP_FLOOD_SECONDS", 2), hz = env_int("UWMP_FLOOD_HZ", 2000);
    const int deadline_ms = env_int("UWMP_FLOOD_DEADLINE_MS", 500);
    uwmp_h_publish_scene(1);
    uwmp_h_drain(200);
    uwmp_h_ask(&uwmp_h.problem.request, 1, 1); /* warm: the scene is built */
    if (uwmp_h.last.status != UWMP_LCM_TRAJECTORY_T_OK)
        fail_msg("warm-up request: status %d: %s", uwmp_h.last.status, uwmp_h.last.message);
    uwmp_h_drain(100);
    const int64_t bad0 = uwmp_h.status.bad_messages;

    uwmp_request_t r = uwmp_h.problem.request;
    r.deadline_us = (int64_t)deadline_ms * 1000;
    valid_base = 5000;
    memset(answered_count, 0, sizeof answered_count);
    /* A request-sized prefix of a real request: the fingerprint but fewer
     * than the 28 bytes that would carry its ids (counted, no reply). */
    uwmp_lcm_plan_request_t m;
    const uwmp_bridge_ids_t ids = {1, 1, 1};
    uwmp_bridge_request_to_msg(&r, &ids, &m);
    static uint8_t real[1024];
    const int real_n = uwmp_lcm_plan_request_t_encode(real, 0, (int)sizeof real, &m);
    assert_true(real_n > 28 && real_n <= 1024);

    const int64_t t0 = uwmp_h_now_us(), period_us = 1000000 / hz, total = (int64_t)seconds * hz;
    int64_t garbage = 0;
    int valid = 0;
    uint8_t junk[1024]; /* larger than any plan_request_t (real_n, 308 bytes now) */
    for (int64_t i = 0; i < total; i++) {
        const int64_t due = t0 + i * period_us;
        while (uwmp_h_now_us() < due)
            lcm_handle_timeout(uwmp_h.lcm, 0);
        size_t n = 1 + next64() % 300; /* random garbage up to 300 bytes, as before */
        for (size_t k = 0; k < n; k++)
            junk[k] = (uint8_t)next64();
        if (i % 5 == 1) {
            n = 8 + next64() % 20; /* the fingerprint, then too few bytes */
            memcpy(junk, real, n);
        } else if (i % 5 == 2) {
            n = (size_t)real_n; /* the fingerprint, the ids, then garbage: BAD_REQUEST, id 0 */
            memcpy(junk, real, 28);
            memset(junk + 8, 0, 8); /* request_id 0 */
            junk[12 + 8] = junk[13 + 8] = junk[14 + 8] = junk[15 + 8] = 0x7f;
            for (size_t k = 28; k < n; k++)
                junk[k] = 0xff; /* NaN everywhere */
        }
        assert_int_equal(lcm_publish(uwmp_h.lcm, uwmp_h.ch[UWMP_CH_PLAN_REQUEST], junk, (unsigned)n), 0);
        garbage++;
        if (i % (hz / 10 > 0 ? hz / 10 : 1) == 0 && valid < MAX_VALID) {
            sent_us[valid] = uwmp_h_now_us();
            uwmp_h_publish_request(&r, valid_base + valid, 1);
            valid++;
        }
        if (i % 16 == 0)
            lcm_handle_timeout(uwmp_h.lcm, 0);
    }
    const int64_t flood_us = uwmp_h_now_us() - t0;
    /* Every valid request answered exactly once, OK, within its deadline plus the margin. */
    const int64_t end = uwmp_h_now_us() + (int64_t)uwmp_h.reply_timeout_ms * 1000;
    for (int i = 0; i < valid; i++)
        while (answered_count[i] == 0 && uwmp_h_now_us() < end)
            lcm_handle_timeout(uwmp_h.lcm, 20);
    uwmp_h_drain(300);
    int64_t worst_us = 0;
    for (int i = 0; i < valid; i++) {
        if (answered_count[i] != 1)
            fail_msg("valid request %d of %d: %d replies", i, valid, answered_count[i]);
        if (answered_status[i] != UWMP_LCM_TRAJECTORY_T_OK)
            fail_msg("valid request %d: status %d", i, answered_status[i]);
        const int64_t took = answered_us[i] - sent_us[i];
        worst_us = took > worst_us ? took : worst_us;
    }
    const int64_t counted = uwmp_h.status.bad_messages - bad0;
    printf("faults: %lld garbage messages on PLAN_REQUEST in %.2f s (%.0f Hz), %d valid requests: all "
           "OK, "
           "slowest reply %.1f ms (deadline %d ms); the daemon counted %lld bad messages, %lld "
           "requests\n",
           (long long)garbage, flood_us / 1e6, garbage / (flood_us / 1e6), valid, worst_us / 1000.0,
           deadline_ms, (long long)counted, (long long)uwmp_h.status.requests);
    assert_true(worst_us <= (int64_t)(deadline_ms + MARGIN_MS) * 1000);
    /* Loopback UDP may drop some of a flood, but not most of it. */
    assert_true(counted >= garbage / 2);
    valid_base = -1;
}

static void test_sigkill_and_restart(void **state)
{
    (void)state;
    uwmp_h_ask(&uwmp_h.problem.request, 20, 1);
    if (uwmp_h.last.status != UWMP_LCM_TRAJECTORY_T_OK)
        fail_msg("before the kill: status %d: %s", uwmp_h.last.status, uwmp_h.last.message);
    const int64_t answered = uwmp_h.replies;
    const int wst = uwmp_h_stop_daemon(SIGKILL);
    assert_true(WIFSIGNALED(wst) && WTERMSIG(wst) == SIGKILL);
    uwmp_h_drain(100);
    assert_int_equal(uwmp_h.replies, answered); /* nothing was pending */
    uwmp_h.statuses = 0;
    memset(&uwmp_h.status, 0, sizeof uwmp_h.status);
    assert_int_equal(uwmp_h_start_daemon(daemon_args), 0);
    assert_int_equal(uwmp_h.status.state, UWMP_LCM_PLANNER_STATUS_T_NO_SCENE);
    assert_int_equal(uwmp_h.status.scene_id, -1);
    assert_int_equal(uwmp_h.status.requests, 0);
    uwmp_h_ask(&uwmp_h.problem.request, 21, 1);
    assert_int_equal(uwmp_h.last.status, UWMP_LCM_TRAJECTORY_T_STALE_SCENE);
    uwmp_h_drain(100);
    assert_int_equal(uwmp_h.status.state, UWMP_LCM_PLANNER_STATUS_T_NO_SCENE);
    uwmp_h_publish_scene(2);
    uwmp_h_drain(200);
    assert_int_equal(uwmp_h.status.scene_id, 2);
    uwmp_h_ask(&uwmp_h.problem.request, 22, 2);
    if (uwmp_h.last.status != UWMP_LCM_TRAJECTORY_T_OK)
        fail_msg("after restart: status %d: %s", uwmp_h.last.status, uwmp_h.last.message);
    /* And a clean SIGTERM at the end (valgrind's leak check runs then). */
    const int t = uwmp_h_stop_daemon(SIGTERM);
    assert_true(WIFEXITED(t));
    if (WEXITSTATUS(t) != 0) {
        uwmp_h_print_daemon_log();
        fail_msg("uwmpd exited %d after SIGTERM", WEXITSTATUS(t));
    }
}

int main(int argc, char **argv)
{
    uwmp_h_enter_netns(argc, argv);
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_flood_of_garbage),
        cmocka_unit_test(test_sigkill_and_restart),
    };
    return cmocka_run_group_tests(tests, group_setup, group_teardown);
}
