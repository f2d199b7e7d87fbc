/* Faults against a running uwmpd (issue 9 §5), over udpm:// loopback with a
 * channel prefix of its own (pid), as tests/test_lcm_e2e.c:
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
#define MARGIN_MS 200 /* transport + scheduling on a loaded 2-CPU machine */
#define MAX_VALID 4096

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
static int reply_timeout_ms = 5000;

static int64_t replies, statuses;
static struct {
    int64_t request_id;
    int8_t status;
    char message[256];
} last;
static uwmp_lcm_planner_status_t status;
/* Valid requests of the flood: id base + i, sent and answered times. */
static int64_t valid_base = -1;
static int64_t sent_us[MAX_VALID], answered_us[MAX_VALID];
static int8_t answered_status[MAX_VALID];
static int answered_count[MAX_VALID];

static int64_t now_us(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (int64_t)ts.tv_sec * 1000000 + ts.tv_nsec / 1000;
}

static void on_traj(const lcm_recv_buf_t *rb, const char *c, const uwmp_lcm_trajectory_t *m, void *u)
{
    (void)rb;
    (void)c;
    (void)u;
    replies++;
    last.request_id = m->request_id;
    last.status = m->status;
    snprintf(last.message, sizeof last.message, "%s", m->message);
    if (valid_base >= 0 && m->request_id >= valid_base && m->request_id < valid_base + MAX_VALID) {
        const int i = (int)(m->request_id - valid_base);
        answered_count[i]++;
        answered_us[i] = now_us();
        answered_status[i] = m->status;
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

static bool wait_for(const int64_t *counter, int64_t want, int timeout_ms)
{
    const int64_t end = now_us() + (int64_t)timeout_ms * 1000;
    while (*counter < want) {
        const int64_t left = (end - now_us()) / 1000;
        if (left <= 0)
            return false;
        lcm_handle_timeout(lcm, (int)(left < 50 ? left : 50));
    }
    return true;
}

static void drain(int ms)
{
    const int64_t end = now_us() + (int64_t)ms * 1000;
    for (int64_t left; (left = (end - now_us()) / 1000) > 0;)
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

static void ask(const uwmp_request_t *r, int64_t id, int32_t scene_id)
{
    const int64_t before = replies;
    publish_request(r, id, scene_id);
    if (!wait_for(&replies, before + 1, reply_timeout_ms))
        fail_msg("no reply to request %lld within %d ms", (long long)id, reply_timeout_ms);
    assert_int_equal(last.request_id, id);
}

static int start_daemon(void)
{
    const pid_t parent = getpid();
    const int64_t before = statuses;
    daemon_pid = fork();
    if (daemon_pid < 0)
        return -1;
    if (daemon_pid == 0) {
        prctl(PR_SET_PDEATHSIG, SIGKILL);
        if (getppid() != parent)
            _exit(127);
        const int fd = open(log_path, O_WRONLY | O_CREAT | O_APPEND, 0644);
        if (fd >= 0)
            dup2(fd, 2);
        const char *wrap = getenv("UWMP_DAEMON_WRAPPER");
        if (wrap && *wrap) {
            char cmd[1024];
            snprintf(cmd, sizeof cmd, "exec %s %s --lcm-url '%s' --channel-prefix %s --status-hz 20", wrap,
                     UWMP_TEST_UWMPD, URL, prefix);
            execl("/bin/sh", "sh", "-c", cmd, (char *)NULL);
        } else {
            execl(UWMP_TEST_UWMPD, "uwmpd", "--lcm-url", URL, "--channel-prefix", prefix, "--status-hz", "20",
                  (char *)NULL);
        }
        perror("exec " UWMP_TEST_UWMPD);
        _exit(127);
    }
    if (!wait_for(&statuses, before + 1, reply_timeout_ms)) {
        fprintf(stderr, "test_faults_daemon: no status from uwmpd on %sSTATUS within %d ms\n", prefix,
                reply_timeout_ms);
        print_daemon_log();
        return -1;
    }
    return 0;
}

static int env_int(const char *name, int def)
{
    const char *v = getenv(name);
    return v && *v ? atoi(v) : def;
}

static int group_setup(void **state)
{
    (void)state;
    reply_timeout_ms = env_int("UWMP_REPLY_TIMEOUT_MS", 5000);
    uwmp_parse_error_t perr;
    if (uwmp_problem_load(TABLE1, &problem, &perr)) {
        fprintf(stderr, "%s:%ld: %s\n", perr.file, perr.line, perr.message);
        return -1;
    }
    /* Every request of these tests gets the flood's deadline (wide under valgrind). */
    problem.request.deadline_us = (int64_t)env_int("UWMP_FLOOD_DEADLINE_MS", 500) * 1000;
    snprintf(prefix, sizeof prefix, "UWMPF%d_", (int)getpid());
    for (int c = 0; c < UWMP_CH_COUNT_; c++)
        if (uwmp_bridge_channel_name(ch[c], sizeof ch[c], prefix, (uwmp_channel_t)c))
            return -1;
    lcm = lcm_create(URL);
    if (!lcm) {
        fprintf(stderr, "test_faults_daemon: cannot open %s\n", URL);
        return -1;
    }
    traj_sub = uwmp_lcm_trajectory_t_subscribe(lcm, ch[UWMP_CH_TRAJECTORY], on_traj, NULL);
    uwmp_lcm_trajectory_t_subscription_set_queue_capacity(traj_sub, 10000);
    status_sub = uwmp_lcm_planner_status_t_subscribe(lcm, ch[UWMP_CH_STATUS], on_status, NULL);
    uwmp_lcm_planner_status_t_subscription_set_queue_capacity(status_sub, 10000);
    snprintf(log_path, sizeof log_path, "/tmp/uwmpd-faults-%d.log", (int)getpid());
    unlink(log_path);
    return start_daemon();
}

static int stop_daemon(int sig)
{
    int wst = 0;
    if (daemon_pid <= 0)
        return -1;
    kill(daemon_pid, sig);
    const int64_t end = now_us() + (int64_t)reply_timeout_ms * 1000;
    pid_t got;
    while ((got = waitpid(daemon_pid, &wst, WNOHANG)) == 0 && now_us() < end)
        lcm_handle_timeout(lcm, 20);
    if (got != daemon_pid) {
        kill(daemon_pid, SIGKILL);
        waitpid(daemon_pid, &wst, 0);
    }
    daemon_pid = -1;
    return wst;
}

static int group_teardown(void **state)
{
    (void)state;
    if (daemon_pid > 0) {
        stop_daemon(SIGTERM);
    }
    if (lcm) {
        uwmp_lcm_trajectory_t_unsubscribe(lcm, traj_sub);
        uwmp_lcm_planner_status_t_unsubscribe(lcm, status_sub);
        lcm_destroy(lcm);
    }
    if (getenv("UWMP_KEEP_LOG"))
        fprintf(stderr, "test_faults_daemon: daemon log %s\n", log_path);
    else
        unlink(log_path);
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
    publish_scene(1);
    drain(200);
    ask(&problem.request, 1, 1); /* warm: the scene is built */
    if (last.status != UWMP_LCM_TRAJECTORY_T_OK)
        fail_msg("warm-up request: status %d: %s", last.status, last.message);
    drain(100);
    const int64_t bad0 = status.bad_messages;

    uwmp_request_t r = problem.request;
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

    const int64_t t0 = now_us(), period_us = 1000000 / hz, total = (int64_t)seconds * hz;
    int64_t garbage = 0;
    int valid = 0;
    uint8_t junk[1024]; /* larger than any plan_request_t (real_n, 308 bytes now) */
    for (int64_t i = 0; i < total; i++) {
        const int64_t due = t0 + i * period_us;
        while (now_us() < due)
            lcm_handle_timeout(lcm, 0);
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
        assert_int_equal(lcm_publish(lcm, ch[UWMP_CH_PLAN_REQUEST], junk, (unsigned)n), 0);
        garbage++;
        if (i % (hz / 10 > 0 ? hz / 10 : 1) == 0 && valid < MAX_VALID) {
            sent_us[valid] = now_us();
            publish_request(&r, valid_base + valid, 1);
            valid++;
        }
        if (i % 16 == 0)
            lcm_handle_timeout(lcm, 0);
    }
    const int64_t flood_us = now_us() - t0;
    /* Every valid request answered exactly once, OK, within its deadline plus the margin. */
    const int64_t end = now_us() + (int64_t)reply_timeout_ms * 1000;
    for (int i = 0; i < valid; i++)
        while (answered_count[i] == 0 && now_us() < end)
            lcm_handle_timeout(lcm, 20);
    drain(300);
    int64_t worst_us = 0;
    for (int i = 0; i < valid; i++) {
        if (answered_count[i] != 1)
            fail_msg("valid request %d of %d: %d replies", i, valid, answered_count[i]);
        if (answered_status[i] != UWMP_LCM_TRAJECTORY_T_OK)
            fail_msg("valid request %d: status %d", i, answered_status[i]);
        const int64_t took = answered_us[i] - sent_us[i];
        worst_us = took > worst_us ? took : worst_us;
    }
    const int64_t counted = status.bad_messages - bad0;
    printf("faults: %lld garbage messages on PLAN_REQUEST in %.2f s (%.0f Hz), %d valid requests: all OK, "
           "slowest reply %.1f ms (deadline %d ms); the daemon counted %lld bad messages, %lld requests\n",
           (long long)garbage, flood_us / 1e6, garbage / (flood_us / 1e6), valid, worst_us / 1000.0, deadline_ms,
           (long long)counted, (long long)status.requests);
    assert_true(worst_us <= (int64_t)(deadline_ms + MARGIN_MS) * 1000);
    /* Loopback UDP may drop some of a flood, but not most of it. */
    assert_true(counted >= garbage / 2);
    valid_base = -1;
}

static void test_sigkill_and_restart(void **state)
{
    (void)state;
    ask(&problem.request, 20, 1);
    if (last.status != UWMP_LCM_TRAJECTORY_T_OK)
        fail_msg("before the kill: status %d: %s", last.status, last.message);
    const int64_t answered = replies;
    const int wst = stop_daemon(SIGKILL);
    assert_true(WIFSIGNALED(wst) && WTERMSIG(wst) == SIGKILL);
    drain(100);
    assert_int_equal(replies, answered); /* nothing was pending */
    statuses = 0;
    memset(&status, 0, sizeof status);
    assert_int_equal(start_daemon(), 0);
    assert_int_equal(status.state, UWMP_LCM_PLANNER_STATUS_T_NO_SCENE);
    assert_int_equal(status.scene_id, -1);
    assert_int_equal(status.requests, 0);
    ask(&problem.request, 21, 1);
    assert_int_equal(last.status, UWMP_LCM_TRAJECTORY_T_STALE_SCENE);
    drain(100);
    assert_int_equal(status.state, UWMP_LCM_PLANNER_STATUS_T_NO_SCENE);
    publish_scene(2);
    drain(200);
    assert_int_equal(status.scene_id, 2);
    ask(&problem.request, 22, 2);
    if (last.status != UWMP_LCM_TRAJECTORY_T_OK)
        fail_msg("after restart: status %d: %s", last.status, last.message);
    /* And a clean SIGTERM at the end (valgrind's leak check runs then). */
    const int t = stop_daemon(SIGTERM);
    assert_true(WIFEXITED(t));
    if (WEXITSTATUS(t) != 0) {
        print_daemon_log();
        fail_msg("uwmpd exited %d after SIGTERM", WEXITSTATUS(t));
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_flood_of_garbage),
        cmocka_unit_test(test_sigkill_and_restart),
    };
    return cmocka_run_group_tests(tests, group_setup, group_teardown);
}
