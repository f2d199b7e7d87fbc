/* The LCM test harness (harness.h). */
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
#include "support/lcm/harness.h"

uwmp_h_t uwmp_h = {.daemon_pid = -1, .reply_timeout_ms = 5000};

static uwmp_lcm_box_t boxes[UWMP_MAX_SCENE_BOXES];
static int32_t *rows[UWMP_MAX_SCENE_CUBES];
static uint8_t buf[4 << 20];
static uwmp_lcm_trajectory_t_subscription_t *traj_sub;
static uwmp_lcm_planner_status_t_subscription_t *status_sub;

void uwmp_h_enter_netns(int argc, char **argv)
{
    const char *in = getenv("UWMP_IN_NETNS");
    if (!in) {
        char **args = calloc((size_t)argc + 2, sizeof *args);
        if (args) {
            args[0] = "tools/netns.sh";
            for (int i = 0; i < argc; i++)
                args[i + 1] = argv[i];
            execv(args[0], args);
            free(args);
        }
        fprintf(stderr, "%s: cannot run tools/netns.sh (%s): on the host, LCM with ttl=0\n", argv[0], strerror(errno));
        return;
    }
    printf("%s: udpm %s\n", argv[0],
           strcmp(in, "1") == 0 ? "in a private network namespace (tools/netns.sh)"
                                : "on the host's loopback, ttl=0 (no private network namespace here)");
    fflush(stdout);
}

static void on_traj(const lcm_recv_buf_t *rb, const char *c, const uwmp_lcm_trajectory_t *m, void *u)
{
    (void)c;
    (void)u;
    uwmp_h_reply_t *l = &uwmp_h.last;
    uwmp_h.replies++;
    l->request_id = m->request_id;
    l->scene_id = m->scene_id;
    l->status = m->status;
    snprintf(l->message, sizeof l->message, "%s", m->message);
    l->num_waypoints = m->num_waypoints;
    if (m->num_waypoints)
        memcpy(l->last_tip, m->waypoints[m->num_waypoints - 1].tip_mm, sizeof l->last_tip);
    l->plan_us = m->plan_us;
    l->recv_utime = rb->recv_utime;
    if (uwmp_h.on_reply)
        uwmp_h.on_reply(m, rb);
}

static void on_status(const lcm_recv_buf_t *rb, const char *c, const uwmp_lcm_planner_status_t *m, void *u)
{
    (void)rb;
    (void)c;
    (void)u;
    uwmp_h.status = *m;
    snprintf(uwmp_h.version, sizeof uwmp_h.version, "%s", m->version ? m->version : "");
    uwmp_h.status.version = uwmp_h.version; /* LCM frees its copy after the handler */
    if (m->requests != m->replies_ok + m->replies_failed + m->queued)
        uwmp_h.invariant_violations++;
    uwmp_h.statuses++;
}

int64_t uwmp_h_now_us(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (int64_t)ts.tv_sec * 1000000 + ts.tv_nsec / 1000;
}

bool uwmp_h_wait_for(const int64_t *counter, int64_t want, int timeout_ms)
{
    const int64_t end = uwmp_h_now_us() + (int64_t)timeout_ms * 1000;
    while (*counter < want) {
        const int64_t left = (end - uwmp_h_now_us()) / 1000;
        if (left <= 0)
            return false;
        lcm_handle_timeout(uwmp_h.lcm, (int)(left < 50 ? left : 50));
    }
    return true;
}

void uwmp_h_drain(int ms)
{
    const int64_t end = uwmp_h_now_us() + (int64_t)ms * 1000;
    for (int64_t left; (left = (end - uwmp_h_now_us()) / 1000) > 0;)
        lcm_handle_timeout(uwmp_h.lcm, (int)left);
}

int uwmp_h_log_count(const char *needle)
{
    FILE *f = fopen(uwmp_h.log_path, "r");
    if (!f)
        return 0;
    char line[1024];
    int n = 0;
    while (fgets(line, sizeof line, f))
        n += strstr(line, needle) != NULL;
    fclose(f);
    return n;
}

bool uwmp_h_wait_log(const char *needle, int than, int timeout_ms)
{
    const int64_t end = uwmp_h_now_us() + (int64_t)timeout_ms * 1000;
    while (uwmp_h_log_count(needle) <= than) {
        if (uwmp_h_now_us() >= end)
            return false;
        lcm_handle_timeout(uwmp_h.lcm, 10);
    }
    return true;
}

void uwmp_h_print_daemon_log(void)
{
    FILE *f = fopen(uwmp_h.log_path, "r");
    if (!f)
        return;
    char line[512];
    int n = 0;
    fprintf(stderr, "---- %s (first lines)\n", uwmp_h.log_path);
    while (fgets(line, sizeof line, f) && n++ < 40)
        fputs(line, stderr);
    fclose(f);
}

long uwmp_h_daemon_rss_kib(void)
{
    char path[64], line[256];
    snprintf(path, sizeof path, "/proc/%d/status", (int)uwmp_h.daemon_pid);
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

int uwmp_h_init(const char *tag)
{
    const char *t = getenv("UWMP_REPLY_TIMEOUT_MS");
    if (t && *t)
        uwmp_h.reply_timeout_ms = atoi(t);
    uwmp_parse_error_t perr;
    if (uwmp_problem_load(UWMP_H_TABLE1, &uwmp_h.problem, &perr)) {
        char msg[600];
        uwmp_parse_error_format(&perr, msg, sizeof msg);
        fprintf(stderr, "%s\n", msg);
        return -1;
    }
    snprintf(uwmp_h.prefix, sizeof uwmp_h.prefix, "%s%d_", tag, (int)getpid());
    for (int c = 0; c < UWMP_CH_COUNT_; c++)
        if (uwmp_bridge_channel_name(uwmp_h.ch[c], sizeof uwmp_h.ch[c], uwmp_h.prefix, (uwmp_channel_t)c))
            return -1;
    uwmp_h.lcm = lcm_create(UWMP_H_URL);
    if (!uwmp_h.lcm) {
        fprintf(stderr, "%s: cannot open %s\n", tag, UWMP_H_URL);
        return -1;
    }
    traj_sub = uwmp_lcm_trajectory_t_subscribe(uwmp_h.lcm, uwmp_h.ch[UWMP_CH_TRAJECTORY], on_traj, NULL);
    uwmp_lcm_trajectory_t_subscription_set_queue_capacity(traj_sub, 100000);
    status_sub = uwmp_lcm_planner_status_t_subscribe(uwmp_h.lcm, uwmp_h.ch[UWMP_CH_STATUS], on_status, NULL);
    uwmp_lcm_planner_status_t_subscription_set_queue_capacity(status_sub, 100000);
    snprintf(uwmp_h.log_path, sizeof uwmp_h.log_path, "/tmp/uwmpd-%s%d.log", tag, (int)getpid());
    unlink(uwmp_h.log_path);
    return 0;
}

void uwmp_h_fini(void)
{
    if (uwmp_h.daemon_pid > 0 && WIFSIGNALED(uwmp_h_stop_daemon(SIGTERM)))
        uwmp_h_print_daemon_log();
    if (uwmp_h.lcm) {
        uwmp_lcm_trajectory_t_unsubscribe(uwmp_h.lcm, traj_sub);
        uwmp_lcm_planner_status_t_unsubscribe(uwmp_h.lcm, status_sub);
        lcm_destroy(uwmp_h.lcm);
        uwmp_h.lcm = NULL;
    }
    if (getenv("UWMP_KEEP_LOG"))
        fprintf(stderr, "daemon log %s\n", uwmp_h.log_path);
    else
        unlink(uwmp_h.log_path);
}

static void exec_daemon(const char *const *extra)
{
    const char *argv[64];
    int n = 0;
    argv[n++] = "uwmpd";
    argv[n++] = "--lcm-url";
    argv[n++] = UWMP_H_URL;
    argv[n++] = "--channel-prefix";
    argv[n++] = uwmp_h.prefix;
    argv[n++] = "--status-hz";
    argv[n++] = "20";
    for (int i = 0; extra && extra[i] && n < 62; i++)
        argv[n++] = extra[i];
    argv[n] = NULL;
    const char *wrap = getenv("UWMP_DAEMON_WRAPPER");
    if (wrap && *wrap) {
        char cmd[2048];
        size_t at = (size_t)snprintf(cmd, sizeof cmd, "exec %s %s", wrap, UWMP_TEST_UWMPD);
        for (int i = 1; argv[i] && at < sizeof cmd; i++)
            at += (size_t)snprintf(cmd + at, sizeof cmd - at, " '%s'", argv[i]);
        execl("/bin/sh", "sh", "-c", cmd, (char *)NULL);
    } else {
        execv(UWMP_TEST_UWMPD, (char *const *)argv);
    }
    perror("exec " UWMP_TEST_UWMPD);
    _exit(127);
}

int uwmp_h_start_daemon(const char *const *extra)
{
    const pid_t parent = getpid();
    const int64_t before = uwmp_h.statuses;
    fflush(stdout);
    fflush(stderr);
    uwmp_h.daemon_pid = fork();
    if (uwmp_h.daemon_pid < 0)
        return -1;
    if (uwmp_h.daemon_pid == 0) {
        prctl(PR_SET_PDEATHSIG, SIGKILL);
        if (getppid() != parent)
            _exit(127);
        const int fd = open(uwmp_h.log_path, O_WRONLY | O_CREAT | O_APPEND, 0644);
        if (fd >= 0)
            dup2(fd, 2);
        exec_daemon(extra);
    }
    /* Up when its heartbeat arrives (it subscribes before the heartbeat starts). */
    if (!uwmp_h_wait_for(&uwmp_h.statuses, before + 1, uwmp_h.reply_timeout_ms)) {
        fprintf(stderr, "no status from uwmpd on %sSTATUS within %d ms\n", uwmp_h.prefix, uwmp_h.reply_timeout_ms);
        uwmp_h_print_daemon_log();
        return -1;
    }
    return 0;
}

int uwmp_h_stop_daemon(int sig)
{
    int wst = 0;
    if (uwmp_h.daemon_pid <= 0)
        return -1;
    kill(uwmp_h.daemon_pid, sig);
    const int64_t end = uwmp_h_now_us() + (int64_t)uwmp_h.reply_timeout_ms * 1000;
    pid_t got;
    while ((got = waitpid(uwmp_h.daemon_pid, &wst, WNOHANG)) == 0 && uwmp_h_now_us() < end)
        lcm_handle_timeout(uwmp_h.lcm, 20);
    if (got != uwmp_h.daemon_pid) {
        kill(uwmp_h.daemon_pid, SIGKILL);
        waitpid(uwmp_h.daemon_pid, &wst, 0);
    }
    uwmp_h.daemon_pid = -1;
    return wst;
}

void uwmp_h_publish_scene(int32_t id)
{
    uwmp_lcm_scene_t m;
    uwmp_bridge_scene_to_msg(&uwmp_h.problem.scene, id, uwmp_bridge_wall_us(), boxes, rows, &m);
    const int n = uwmp_lcm_scene_t_encode(buf, 0, (int)sizeof buf, &m);
    assert_true(n > 0);
    assert_int_equal(lcm_publish(uwmp_h.lcm, uwmp_h.ch[UWMP_CH_SCENE], buf, (unsigned)n), 0);
}

void uwmp_h_publish_request(const uwmp_request_t *r, int64_t id, int32_t scene_id)
{
    uwmp_lcm_plan_request_t m;
    const uwmp_bridge_ids_t ids = {uwmp_bridge_wall_us(), id, scene_id};
    uwmp_bridge_request_to_msg(r, &ids, &m);
    uint8_t one[1024];
    const int n = uwmp_lcm_plan_request_t_encode(one, 0, (int)sizeof one, &m);
    assert_true(n > 0);
    assert_int_equal(lcm_publish(uwmp_h.lcm, uwmp_h.ch[UWMP_CH_PLAN_REQUEST], one, (unsigned)n), 0);
}

void uwmp_h_ask(const uwmp_request_t *r, int64_t id, int32_t scene_id)
{
    const int64_t before = uwmp_h.replies;
    uwmp_h_publish_request(r, id, scene_id);
    if (!uwmp_h_wait_for(&uwmp_h.replies, before + 1, uwmp_h.reply_timeout_ms))
        fail_msg("no reply to request %lld within %d ms", (long long)id, uwmp_h.reply_timeout_ms);
    assert_int_equal(uwmp_h.last.request_id, id);
}
