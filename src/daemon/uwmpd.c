/* uwmpd: the planner daemon. It serves the planner core to the vehicle
 * controller over LCM (../shared/docs/protocol.md): scenes and plan
 * requests in, exactly one trajectory per request and a status heartbeat
 * out. The bridge (src/lcm/bridge.h) owns the wire and its rules; this file
 * owns the process: options, real-time setup, the heartbeat thread,
 * signals, and the one static planner. */
#define _GNU_SOURCE /* sched_setaffinity, CPU_SET */
#include <errno.h>
#include <getopt.h>
#include <math.h>
#include <pthread.h>
#include <sched.h>
#include <signal.h>
#include <stdbool.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <time.h>

#include "bridge.h"
#include "uwmp/uwmp.h"
#include "util.h"

/* LCM's default group, kept on the host (ttl=0), with a receive buffer that
 * holds a burst of requests (the kernel caps it at net.core.rmem_max). */
#define DEFAULT_URL "udpm://239.255.76.67:7667?ttl=0&recv_buf_size=4194304"
#define DEFAULT_STATUS_HZ 2.0

/* Large (the planner holds the workspace distance fields): static, one each. */
static uwmp_planner_t planner;
static uwmp_bridge_t bridge;

static volatile sig_atomic_t stop_flag;
static volatile int stop_seen; /* the bridge's view of stop_flag */

static void on_signal(int sig)
{
    (void)sig;
    stop_flag = 1;
    stop_seen = 1;
}

/* The planner's clock: monotonic, except that a stop request makes every
 * deadline pass at once, so the current plan ends (as DEADLINE) within one
 * deadline check. */
static int64_t daemon_now_ns(void *ctx)
{
    (void)ctx;
    return stop_flag ? INT64_MAX / 4 : uwmp_now_ns();
}

static void usage(FILE *out)
{
    fprintf(out,
            "usage: uwmpd [options]\n"
            "\n"
            "The uwmp planner daemon: subscribes to PREFIX SCENE, PLAN_REQUEST and\n"
            "JOINT_STATE, publishes exactly one PREFIX TRAJECTORY per request and a\n"
            "PREFIX STATUS heartbeat (protocol.md, daemon.md: docs/ of the source, share/doc/uwmp/ installed).\n"
            "\n"
            "  --lcm-url URL            LCM URL (default %s: this host only)\n"
            "  --channel-prefix P       prefix of every channel (default %s; [A-Za-z0-9_-])\n"
            "  --status-hz HZ           heartbeat rate, (0, 1000] (default %g)\n"
            "  --default-deadline-ms MS deadline of a request whose deadline_us is 0 (default %g)\n"
            "  --rt-priority N          run planning under SCHED_FIFO at priority N (1..99; off by default)\n"
            "  --cpu N                  pin the process to CPU N\n"
            "  --mlock                  lock all memory (mlockall current and future)\n"
            "  --quiet                  no per-request log lines\n"
            "  -h, --help               this text\n"
            "  --version                the version of uwmp\n"
            "\n"
            "Logs one line per request on stderr (request id, status, plan_us). SIGTERM or\n"
            "SIGINT ends the current plan, publishes a final status and exits 0.\n"
            "Exit status: 0 stopped by a signal, 2 bad option, 3 start-up failure.\n",
            DEFAULT_URL, UWMP_BRIDGE_DEFAULT_PREFIX, DEFAULT_STATUS_HZ, UWMP_DEFAULT_DEADLINE_US / 1000.0);
}

/* ---- the planner, as the bridge's callbacks -------------------------------------- */

static uwmp_err_t set_scene(void *ctx, const uwmp_scene_t *scene, uwmp_fault_t *fault)
{
    (void)ctx;
    return uwmp_planner_set_scene(&planner, scene, fault);
}

/* has_start_joints false: the last joint state is the start posture when it
 * is fresh and puts the tip at the start (the planner's own tolerance);
 * otherwise the planner solves for one (protocol.md, plan_request_t). */
static void start_from_joint_state(uwmp_request_t *r, const double *joints)
{
    if (r->has_start_joints || !joints)
        return;
    uwmp_pose_t base;
    uwmp_fk_t fk;
    uwmp_pose_from_xyz_rpy(&base, planner.scene.base_pose, planner.scene.base_pose + 3);
    uwmp_arm_fk(&planner.arm, joints, &base, &fk);
    double d2 = 0.0;
    for (int k = 0; k < 3; k++) {
        const double d = fk.point_mm[UWMP_ARM_POINTS - 1][k] - r->start_mm[k];
        d2 += d * d;
    }
    if (sqrt(d2) <= UWMP_START_TOLERANCE_MM && uwmp_arm_first_outside_limits(&planner.arm, joints) < 0) {
        r->has_start_joints = true;
        memcpy(r->start_joints, joints, sizeof r->start_joints);
    }
}

static const uwmp_trajectory_t *plan(void *ctx, uwmp_request_t *r, const double *joints)
{
    (void)ctx;
    start_from_joint_state(r, joints);
    const uwmp_clock_t clock = {daemon_now_ns, NULL};
    const int64_t t0 = uwmp_now_ns();
    uwmp_planner_plan(&planner, r, &clock);
    if (stop_flag) {
        /* The clock jumped to stop the plan: report the real time spent. */
        planner.traj.plan_us = (uwmp_now_ns() - t0) / 1000;
        if (planner.traj.status == UWMP_STATUS_DEADLINE)
            snprintf(planner.traj.message, sizeof planner.traj.message, "the daemon is shutting down");
    }
    return &planner.traj;
}

/* ---- heartbeat -------------------------------------------------------------------- */

static pthread_mutex_t hb_lock = PTHREAD_MUTEX_INITIALIZER;
static pthread_cond_t hb_cond;
static bool hb_quit;
static int64_t hb_period_ns;
static int hb_rt_priority; /* 0: inherit */

static void *heartbeat(void *arg)
{
    (void)arg;
    if (hb_rt_priority > 0) {
        /* One above the planner: under SCHED_FIFO on one CPU it would otherwise
         * wait for the plan to end, and the rate would not be fixed. */
        const struct sched_param sp = {.sched_priority = hb_rt_priority};
        pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp);
    }
    struct timespec next;
    clock_gettime(CLOCK_MONOTONIC, &next);
    pthread_mutex_lock(&hb_lock);
    while (!hb_quit) {
        pthread_mutex_unlock(&hb_lock);
        uwmp_bridge_publish_status(&bridge);
        pthread_mutex_lock(&hb_lock);
        /* Fixed rate: absolute ticks, so publishing time does not drift it. */
        int64_t ns = (int64_t)next.tv_nsec + hb_period_ns;
        next.tv_sec += (time_t)(ns / 1000000000);
        next.tv_nsec = (long)(ns % 1000000000);
        while (!hb_quit && pthread_cond_timedwait(&hb_cond, &hb_lock, &next) != ETIMEDOUT)
            ;
    }
    pthread_mutex_unlock(&hb_lock);
    return NULL;
}

/* ---- options ---------------------------------------------------------------------- */

static double parse_number(const char *opt, const char *arg, double lo, double hi)
{
    char *end;
    errno = 0;
    const double v = strtod(arg, &end);
    if (end == arg || *end || errno || !(v >= lo && v <= hi)) {
        fprintf(stderr, "uwmpd: %s: expected a number in [%g, %g], got '%s'\n", opt, lo, hi, arg);
        exit(2);
    }
    return v;
}

static void log_start_failure(const char *what)
{
    fprintf(stderr, "uwmpd: %s: %s\n", what, strerror(errno));
}

int main(int argc, char **argv)
{
    const char *url = DEFAULT_URL, *prefix = UWMP_BRIDGE_DEFAULT_PREFIX;
    double status_hz = DEFAULT_STATUS_HZ;
    double deadline_ms = UWMP_DEFAULT_DEADLINE_US / 1000.0;
    int rt_priority = 0, cpu = -1;
    bool lock_memory = false, quiet = false;
    static const struct option opts[] = {{"lcm-url", required_argument, NULL, 'u'},
                                         {"channel-prefix", required_argument, NULL, 'p'},
                                         {"status-hz", required_argument, NULL, 's'},
                                         {"default-deadline-ms", required_argument, NULL, 'd'},
                                         {"rt-priority", required_argument, NULL, 'r'},
                                         {"cpu", required_argument, NULL, 'c'},
                                         {"mlock", no_argument, NULL, 'm'},
                                         {"quiet", no_argument, NULL, 'q'},
                                         {"help", no_argument, NULL, 'h'},
                                         {"version", no_argument, NULL, 'V'},
                                         {NULL, 0, NULL, 0}};
    int c;
    while ((c = getopt_long(argc, argv, "h", opts, NULL)) != -1) {
        switch (c) {
        case 'u': url = optarg; break;
        case 'p': prefix = optarg; break;
        case 's': status_hz = parse_number("--status-hz", optarg, 1e-3, 1000.0); break;
        case 'd': deadline_ms = parse_number("--default-deadline-ms", optarg, 1e-3, UWMP_MAX_DEADLINE_US / 1000.0); break;
        case 'r': rt_priority = (int)parse_number("--rt-priority", optarg, 1, 99); break;
        case 'c': cpu = (int)parse_number("--cpu", optarg, 0, CPU_SETSIZE - 1); break;
        case 'm': lock_memory = true; break;
        case 'q': quiet = true; break;
        case 'h': usage(stdout); return 0;
        case 'V': printf("uwmpd %s\n", uwmp_version()); return 0;
        default: usage(stderr); return 2;
        }
    }
    if (optind != argc) {
        fprintf(stderr, "uwmpd: unexpected argument '%s'\n", argv[optind]);
        usage(stderr);
        return 2;
    }
    char probe[UWMP_BRIDGE_MAX_CHANNEL];
    if (uwmp_bridge_channel_name(probe, sizeof probe, prefix, UWMP_CH_PLAN_REQUEST)) {
        fprintf(stderr, "uwmpd: --channel-prefix: '%s': expected at most %d characters of [A-Za-z0-9_-]\n",
                prefix, UWMP_BRIDGE_MAX_CHANNEL - 14);
        return 2;
    }

    /* Real-time set-up first, so that everything after runs as configured. */
    if (cpu >= 0) {
        cpu_set_t set;
        CPU_ZERO(&set);
        CPU_SET(cpu, &set);
        if (sched_setaffinity(0, sizeof set, &set)) {
            log_start_failure("--cpu: sched_setaffinity");
            return 3;
        }
    }
    if (rt_priority > 0) {
        const struct sched_param sp = {.sched_priority = rt_priority};
        if (sched_setscheduler(0, SCHED_FIFO, &sp)) {
            log_start_failure("--rt-priority: sched_setscheduler(SCHED_FIFO) (needs CAP_SYS_NICE)");
            return 3;
        }
    }

    uwmp_fault_t fault;
    if (uwmp_planner_init(&planner, NULL, &fault) != UWMP_OK) {
        fprintf(stderr, "uwmpd: arm model: %s: %s\n", fault.field, fault.message);
        return 3;
    }
    if (lock_memory) {
        /* After the statics exist: MCL_CURRENT faults them all in now, so the planning path never takes a page fault. */
        if (mlockall(MCL_CURRENT | MCL_FUTURE)) {
            log_start_failure("--mlock: mlockall");
            return 3;
        }
    }

    /* Signals go to the main thread: blocked while LCM's receive thread and
     * the heartbeat thread are created (they inherit the mask), then let in. */
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_signal;
    sigemptyset(&sa.sa_mask);
    sigaction(SIGTERM, &sa, NULL);
    sigaction(SIGINT, &sa, NULL);
    signal(SIGPIPE, SIG_IGN);
    sigset_t block, old;
    sigemptyset(&block);
    sigaddset(&block, SIGTERM);
    sigaddset(&block, SIGINT);
    pthread_sigmask(SIG_BLOCK, &block, &old);

    lcm_t *lcm = lcm_create(url);
    if (!lcm) {
        fprintf(stderr, "uwmpd: --lcm-url: cannot open '%s'\n", url);
        return 3;
    }
    const uwmp_bridge_planner_t callbacks = {set_scene, plan, NULL};
    if (uwmp_bridge_init(&bridge, lcm, prefix, (int64_t)(deadline_ms * 1000.0 + 0.5), &callbacks)) {
        fprintf(stderr, "uwmpd: cannot subscribe on '%s'\n", url);
        lcm_destroy(lcm);
        return 3;
    }
    bridge.log = quiet ? NULL : stderr;
    bridge.stop = &stop_seen;

    pthread_condattr_t ca;
    pthread_condattr_init(&ca);
    pthread_condattr_setclock(&ca, CLOCK_MONOTONIC);
    pthread_cond_init(&hb_cond, &ca);
    hb_period_ns = (int64_t)(1e9 / status_hz);
    hb_rt_priority = rt_priority > 0 ? (rt_priority < 99 ? rt_priority + 1 : 99) : 0;
    pthread_t hb;
    if (pthread_create(&hb, NULL, heartbeat, NULL)) {
        fprintf(stderr, "uwmpd: cannot start the heartbeat thread\n");
        return 3;
    }
    if (!quiet)
        fprintf(stderr, "uwmpd: serving %sSCENE, %sPLAN_REQUEST, %sJOINT_STATE on %s; status at %g Hz\n",
                prefix, prefix, prefix, url, status_hz);
    pthread_sigmask(SIG_SETMASK, &old, NULL);

    int failures = 0;
    while (!stop_flag) {
        const int r = lcm_handle_timeout(lcm, 100);
        if (r < 0 && errno != EINTR && !stop_flag && ++failures > 100) {
            fprintf(stderr, "uwmpd: lcm_handle failed repeatedly; stopping\n");
            break;
        }
    }

    pthread_mutex_lock(&hb_lock);
    hb_quit = true;
    pthread_cond_signal(&hb_cond);
    pthread_mutex_unlock(&hb_lock);
    pthread_join(hb, NULL);
    uwmp_bridge_publish_status(&bridge); /* the final status */
    uwmp_bridge_stats_t st;
    uwmp_bridge_stats(&bridge, &st);
    if (!quiet)
        fprintf(stderr,
                "uwmpd: stopping: %lld requests, %lld ok, %lld failed, %lld bad messages, %lld deadline misses\n",
                (long long)st.requests, (long long)st.replies_ok, (long long)st.replies_failed,
                (long long)st.bad_messages, (long long)st.deadline_misses);
    uwmp_bridge_fini(&bridge);
    lcm_destroy(lcm);
    return stop_flag ? 0 : 3;
}
