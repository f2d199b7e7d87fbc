/* uwmpd end to end over udpm:// on loopback (ttl=0), with a channel prefix of
 * its own (pid), so that parallel runs and other planners do not interfere:
 * the Table I scene and request get exactly one OK trajectory; a NaN field
 * gets BAD_REQUEST naming it; an old scene gets STALE_SCENE; garbage on each
 * channel is counted and the daemon keeps serving; a burst of requests gets
 * one reply each; RSS stays flat; SIGTERM gives a final status and exit 0.
 *
 * Every wait has a timeout, the daemon dies with this process
 * (PR_SET_PDEATHSIG) and the group teardown kills it if a test failed. */
#define _GNU_SOURCE
#include <errno.h>
#include <fcntl.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include "support/uwmp_test.h"
#include "bridge.h"
#include "uwmp/problem_io.h"

#ifndef UWMP_TEST_UWMPD
#define UWMP_TEST_UWMPD "build/bin/uwmpd"
#endif
#define TABLE1 "tools/scenes/table1.problem"
#define URL "udpm://239.255.76.67:7667?ttl=0&recv_buf_size=4194304"
#define REPLY_TIMEOUT_MS 5000
#define DEADLINE_US 2000000 /* generous: the sanitizer build plans several times slower */
#ifndef UWMP_E2E_BURST
#define UWMP_E2E_BURST 1000
#endif
#define LATENCY_RUNS 200

static uwmp_problem_t problem;
static uwmp_lcm_box_t boxes[UWMP_MAX_SCENE_BOXES];
static int32_t *rows[UWMP_MAX_SCENE_CUBES];
static uint8_t buf[4 << 20];
static lcm_t *lcm;
static uwmp_lcm_trajectory_t_subscription_t *traj_sub;
static uwmp_lcm_planner_status_t_subscription_t *status_sub;
static pid_t daemon_pid = -1;
static char prefix[32], ch[UWMP_CH_COUNT_][UWMP_BRIDGE_MAX_CHANNEL];
static char log_path[64];

/* What came back. */
static int64_t replies, statuses;
static int64_t seen_id[UWMP_E2E_BURST + 16];
static struct {
    int64_t request_id;
    int8_t status;
    char message[256];
    int32_t num_waypoints;
    double last_tip[3];
    int32_t plan_us;
    int64_t recv_utime;
} last;
static uwmp_lcm_planner_status_t status;
static int64_t burst_base = -1;
static int64_t burst_dupes;

static void on_traj(const lcm_recv_buf_t *rb, const char *c, const uwmp_lcm_trajectory_t *m, void *u)
{
    (void)c;
    (void)u;
    replies++;
    last.request_id = m->request_id;
    last.status = m->status;
    snprintf(last.message, sizeof last.message, "%s", m->message);
    last.num_waypoints = m->num_waypoints;
    if (m->num_waypoints)
        memcpy(last.last_tip, m->waypoints[m->num_waypoints - 1].tip_mm, sizeof last.last_tip);
    last.plan_us = m->plan_us;
    last.recv_utime = rb->recv_utime;
    if (burst_base >= 0 && m->request_id >= burst_base && m->request_id < burst_base + UWMP_E2E_BURST) {
        if (seen_id[m->request_id - burst_base]++)
            burst_dupes++;
    }
}

static void on_status(const lcm_recv_buf_t *rb, const char *c, const uwmp_lcm_planner_status_t *m, void *u)
{
    (void)rb;
    (void)c;
    (void)u;
    status = *m;
    statuses++;
}

static int64_t now_ms(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (int64_t)ts.tv_sec * 1000 + ts.tv_nsec / 1000000;
}

/* Handle messages until *counter reaches want or the timeout passes. */
static bool wait_for(const int64_t *counter, int64_t want, int timeout_ms)
{
    const int64_t end = now_ms() + timeout_ms;
    while (*counter < want) {
        const int64_t left = end - now_ms();
        if (left <= 0)
            return false;
        lcm_handle_timeout(lcm, (int)(left < 50 ? left : 50));
    }
    return true;
}

/* Handle whatever arrives for ms milliseconds. */
static void drain(int ms)
{
    const int64_t end = now_ms() + ms;
    for (int64_t left; (left = end - now_ms()) > 0;)
        lcm_handle_timeout(lcm, (int)left);
}

static void print_daemon_log(void)
{
    FILE *f = fopen(log_path, "r");
    if (!f)
        return;
    char line[512];
    int n = 0;
    fprintf(stderr, "---- %s (first lines)\n", log_path);
    while (fgets(line, sizeof line, f) && n++ < 40)
        fputs(line, stderr);
    fclose(f);
}

static void publish_scene(int32_t id)
{
    uwmp_lcm_scene_t m;
    uwmp_bridge_scene_to_msg(&problem.scene, id, uwmp_bridge_wall_us(), boxes, rows, &m);
    const int n = uwmp_lcm_scene_t_encode(buf, 0, (int)sizeof buf, &m);
    assert_true(n > 0);
    assert_int_equal(lcm_publish(lcm, ch[UWMP_CH_SCENE], buf, (unsigned)n), 0);
}

static void publish_request(const uwmp_request_t *r, int64_t id, int32_t scene_id)
{
    uwmp_lcm_plan_request_t m;
    const uwmp_bridge_ids_t ids = {uwmp_bridge_wall_us(), id, scene_id};
    uwmp_bridge_request_to_msg(r, &ids, &m);
    const int n = uwmp_lcm_plan_request_t_encode(buf, 0, (int)sizeof buf, &m);
    assert_true(n > 0);
    assert_int_equal(lcm_publish(lcm, ch[UWMP_CH_PLAN_REQUEST], buf, (unsigned)n), 0);
}

/* Publish, then expect exactly one reply with this id. */
static void ask(const uwmp_request_t *r, int64_t id, int32_t scene_id)
{
    const int64_t before = replies;
    publish_request(r, id, scene_id);
    if (!wait_for(&replies, before + 1, REPLY_TIMEOUT_MS))
        fail_msg("no reply to request %lld within %d ms", (long long)id, REPLY_TIMEOUT_MS);
    assert_int_equal(last.request_id, id);
}

static long daemon_rss_kib(void)
{
    char path[64], line[256];
    snprintf(path, sizeof path, "/proc/%d/status", (int)daemon_pid);
    FILE *f = fopen(path, "r");
    long kib = -1;
    if (!f)
        return -1;
    while (fgets(line, sizeof line, f))
        if (sscanf(line, "VmRSS: %ld kB", &kib) == 1)
            break;
    fclose(f);
    return kib;
}

static int group_setup(void **state)
{
    (void)state;
    uwmp_parse_error_t perr;
    if (uwmp_problem_load(TABLE1, &problem, &perr)) {
        char msg[600];
        uwmp_parse_error_format(&perr, msg, sizeof msg);
        fprintf(stderr, "%s\n", msg);
        return -1;
    }
    problem.request.deadline_us = DEADLINE_US;
    snprintf(prefix, sizeof prefix, "UWMPT%d_", (int)getpid());
    for (int c = 0; c < UWMP_CH_COUNT_; c++)
        if (uwmp_bridge_channel_name(ch[c], sizeof ch[c], prefix, (uwmp_channel_t)c))
            return -1;
    lcm = lcm_create(URL);
    if (!lcm) {
        fprintf(stderr, "test_lcm_e2e: cannot open %s\n", URL);
        return -1;
    }
    traj_sub = uwmp_lcm_trajectory_t_subscribe(lcm, ch[UWMP_CH_TRAJECTORY], on_traj, NULL);
    uwmp_lcm_trajectory_t_subscription_set_queue_capacity(traj_sub, UWMP_E2E_BURST + 100);
    status_sub = uwmp_lcm_planner_status_t_subscribe(lcm, ch[UWMP_CH_STATUS], on_status, NULL);
    uwmp_lcm_planner_status_t_subscription_set_queue_capacity(status_sub, UWMP_E2E_BURST + 100);

    snprintf(log_path, sizeof log_path, "/tmp/uwmpd-e2e-%d.log", (int)getpid());
    const pid_t parent = getpid();
    daemon_pid = fork();
    if (daemon_pid < 0)
        return -1;
    if (daemon_pid == 0) {
        prctl(PR_SET_PDEATHSIG, SIGKILL);
        if (getppid() != parent)
            _exit(127);
        const int fd = open(log_path, O_WRONLY | O_CREAT | O_TRUNC, 0644);
        if (fd >= 0)
            dup2(fd, 2);
        execl(UWMP_TEST_UWMPD, "uwmpd", "--lcm-url", URL, "--channel-prefix", prefix, "--status-hz", "20",
              (char *)NULL);
        perror("exec " UWMP_TEST_UWMPD);
        _exit(127);
    }
    /* Up when its heartbeat arrives (it subscribes before the heartbeat starts). */
    if (!wait_for(&statuses, 1, REPLY_TIMEOUT_MS)) {
        fprintf(stderr, "test_lcm_e2e: no status from uwmpd on %sSTATUS within %d ms\n", prefix, REPLY_TIMEOUT_MS);
        print_daemon_log();
        return -1;
    }
    return 0;
}

static int group_teardown(void **state)
{
    (void)state;
    if (daemon_pid > 0) {
        kill(daemon_pid, SIGKILL);
        waitpid(daemon_pid, NULL, 0);
        print_daemon_log();
    }
    if (lcm) {
        uwmp_lcm_trajectory_t_unsubscribe(lcm, traj_sub);
        uwmp_lcm_planner_status_t_unsubscribe(lcm, status_sub);
        lcm_destroy(lcm);
    }
    unlink(log_path);
    return 0;
}

/* ---- the tests, in order (they share one daemon) ---------------------------------- */

static void test_no_scene(void **state)
{
    (void)state;
    assert_int_equal(status.state, UWMP_LCM_PLANNER_STATUS_T_NO_SCENE);
    ask(&problem.request, 1, 1);
    assert_int_equal(last.status, UWMP_LCM_TRAJECTORY_T_STALE_SCENE);
}

static void test_table1_gets_one_ok_trajectory(void **state)
{
    (void)state;
    publish_scene(1);
    drain(100); /* the scene is built before the request is read either way; this keeps the order obvious */
    const int64_t before = replies;
    ask(&problem.request, 2, 1);
    if (last.status != UWMP_LCM_TRAJECTORY_T_OK)
        fail_msg("status %d: %s", last.status, last.message);
    assert_true(last.num_waypoints >= 2);
    for (int a = 0; a < 3; a++)
        assert_double_equal(last.last_tip[a], problem.request.goal_mm[a], problem.scene.cube_mm);
    drain(300); /* and no second reply */
    assert_int_equal(replies, before + 1);
    assert_int_equal(status.state, UWMP_LCM_PLANNER_STATUS_T_IDLE);
    assert_int_equal(status.scene_id, 1);
    assert_int_equal(status.replies_ok, 1);
}

static void test_nan_is_bad_request(void **state)
{
    (void)state;
    uwmp_request_t r = problem.request;
    r.goal_mm[1] = NAN;
    ask(&r, 3, 1);
    assert_int_equal(last.status, UWMP_LCM_TRAJECTORY_T_BAD_REQUEST);
    assert_int_equal(strncmp(last.message, "goal_mm", 7), 0);
}

static void test_stale_scene(void **state)
{
    (void)state;
    publish_scene(2);
    drain(100);
    ask(&problem.request, 4, 1);
    assert_int_equal(last.status, UWMP_LCM_TRAJECTORY_T_STALE_SCENE);
    ask(&problem.request, 5, 2);
    assert_int_equal(last.status, UWMP_LCM_TRAJECTORY_T_OK);
}

static void test_garbage_is_counted(void **state)
{
    (void)state;
    drain(100);
    const int64_t bad = status.bad_messages;
    static const char junk[] = "definitely not an LCM message";
    assert_int_equal(lcm_publish(lcm, ch[UWMP_CH_SCENE], junk, sizeof junk), 0);
    assert_int_equal(lcm_publish(lcm, ch[UWMP_CH_PLAN_REQUEST], junk, sizeof junk), 0);
    assert_int_equal(lcm_publish(lcm, ch[UWMP_CH_JOINT_STATE], junk, sizeof junk), 0);
    ask(&problem.request, 6, 2); /* still serving, and the scene survived */
    assert_int_equal(last.status, UWMP_LCM_TRAJECTORY_T_OK);
    drain(100);
    assert_int_equal(status.bad_messages, bad + 3);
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
#define PLAN_SLACK_US 50000      /* plan_us may pass deadline_us by this much: the deadline is read between steps */
#define REPLY_MARGIN_US 1000000  /* the reply arrives within deadline_us + this of the publish */

/* LATENCY_RUNS Table I requests, each published after the previous reply.
 * Asserts only what is deterministic: exactly one reply per request (none
 * missing, none twice, none late: the count after a final drain), carrying
 * the request's request_id, status OK, at least two waypoints (start and
 * goal), 0 < plan_us <= deadline_us + PLAN_SLACK_US, and the reply handled
 * here within deadline_us + REPLY_MARGIN_US of the publish (monotonic
 * clock). Fails if a request gets no reply, a second one or another
 * request's, any status but OK, fewer than two waypoints, a plan_us of 0 or
 * past its bound, or a reply later than deadline + 1 s. Prints the measured
 * request-to-reply time (LCM's receive time less the publish time) and its
 * share beyond plan_us, with the bound, on the line starting "e2e:". */
static void test_latency(void **state)
{
    (void)state;
    static int64_t rtt[LATENCY_RUNS], over[LATENCY_RUNS];
    const int64_t deadline_us = problem.request.deadline_us;
    const int64_t bound_us = deadline_us + REPLY_MARGIN_US;
    int64_t worst_us = 0;
    for (int i = 0; i < LATENCY_RUNS; i++) {
        const int64_t id = 1000 + i, before = replies;
        struct timespec m0, m1;
        clock_gettime(CLOCK_MONOTONIC, &m0);
        const int64_t t0 = uwmp_bridge_wall_us();
        ask(&problem.request, id, 2); /* waits for a reply and checks its request_id */
        clock_gettime(CLOCK_MONOTONIC, &m1);
        const int64_t elapsed_us = (int64_t)(m1.tv_sec - m0.tv_sec) * 1000000 + (m1.tv_nsec - m0.tv_nsec) / 1000;
        if (replies != before + 1)
            fail_msg("request %lld: %lld replies, expected exactly one", (long long)id, (long long)(replies - before));
        assert_int_equal(last.request_id, id);
        if (last.status != UWMP_LCM_TRAJECTORY_T_OK)
            fail_msg("request %lld: status %d: %s", (long long)id, last.status, last.message);
        if (last.num_waypoints < 2)
            fail_msg("request %lld: OK with %d waypoints", (long long)id, (int)last.num_waypoints);
        if (!(last.plan_us > 0 && last.plan_us <= deadline_us + PLAN_SLACK_US))
            fail_msg("request %lld: plan_us %ld, expected 0 < plan_us <= deadline %lld + slack %d us", (long long)id,
                     (long)last.plan_us, (long long)deadline_us, PLAN_SLACK_US);
        if (elapsed_us > bound_us)
            fail_msg("request %lld: reply after %.3f ms, bound deadline %.0f ms + margin %.0f ms", (long long)id,
                     elapsed_us / 1000.0, deadline_us / 1000.0, REPLY_MARGIN_US / 1000.0);
        if (elapsed_us > worst_us)
            worst_us = elapsed_us;
        rtt[i] = last.recv_utime - t0;
        over[i] = rtt[i] - last.plan_us;
    }
    const int64_t total = replies;
    drain(300); /* a duplicate of the last request's reply would arrive now */
    if (replies != total)
        fail_msg("%lld replies after the last request's", (long long)(replies - total));
    qsort(rtt, LATENCY_RUNS, sizeof rtt[0], cmp_i64);
    qsort(over, LATENCY_RUNS, sizeof over[0], cmp_i64);
    printf("e2e: Table I request to reply over udpm loopback, %d runs: median %.3f ms, p99 %.3f ms, max %.3f ms; "
           "less plan_us: median %.3f ms, max %.3f ms; bound (asserted) deadline %.0f ms + %.0f ms margin, "
           "worst seen %.3f ms\n",
           LATENCY_RUNS, rtt[LATENCY_RUNS / 2] / 1000.0, rtt[LATENCY_RUNS * 99 / 100] / 1000.0,
           rtt[LATENCY_RUNS - 1] / 1000.0, over[LATENCY_RUNS / 2] / 1000.0, over[LATENCY_RUNS - 1] / 1000.0,
           deadline_us / 1000.0, REPLY_MARGIN_US / 1000.0, worst_us / 1000.0);
}

static void test_burst_gets_every_reply(void **state)
{
    (void)state;
    const long rss0 = daemon_rss_kib();
    burst_base = 100000;
    memset(seen_id, 0, sizeof seen_id);
    const int64_t before = replies;
    uwmp_request_t r = problem.request;
    r.deadline_us = 50000; /* queued ones may run out of it: answered DEADLINE, still answered */
    for (int i = 0; i < UWMP_E2E_BURST; i++) {
        publish_request(&r, burst_base + i, 2);
        if (i % 64 == 63)
            lcm_handle_timeout(lcm, 0); /* keep our own receive queue moving */
    }
    if (!wait_for(&replies, before + UWMP_E2E_BURST, 15000))
        fail_msg("%lld of %d replies; the daemon saw %lld requests", (long long)(replies - before), UWMP_E2E_BURST, (long long)status.requests);
    drain(200);
    assert_int_equal(replies - before, UWMP_E2E_BURST);
    assert_int_equal(burst_dupes, 0);
    for (int i = 0; i < UWMP_E2E_BURST; i++)
        assert_int_equal(seen_id[i], 1);
    const long rss1 = daemon_rss_kib();
    printf("e2e: %d requests back to back: %d replies (%lld ok), daemon RSS %ld -> %ld KiB\n", UWMP_E2E_BURST,
           UWMP_E2E_BURST, (long long)status.replies_ok, rss0, rss1);
    /* Flat after warm-up: the latency runs warmed it; LCM's queues and glib's
     * slices may settle a little. */
    assert_true(rss1 - rss0 < 4096);
    burst_base = -1;
}

static void test_sigterm_exits_zero(void **state)
{
    (void)state;
    const int64_t before = statuses;
    assert_int_equal(kill(daemon_pid, SIGTERM), 0);
    int wst = 0;
    pid_t got = 0;
    const int64_t end = now_ms() + REPLY_TIMEOUT_MS;
    while ((got = waitpid(daemon_pid, &wst, WNOHANG)) == 0 && now_ms() < end)
        lcm_handle_timeout(lcm, 20);
    if (got != daemon_pid)
        fail_msg("uwmpd did not exit within %d ms of SIGTERM", REPLY_TIMEOUT_MS);
    daemon_pid = -1;
    assert_true(WIFEXITED(wst));
    assert_int_equal(WEXITSTATUS(wst), 0);
    drain(100);
    assert_true(statuses > before); /* the final status */
}

int main(void)
{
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
