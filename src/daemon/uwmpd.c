/* uwmpd: the planner daemon. It serves the planner core to the vehicle
 * controller over LCM (../shared/docs/protocol.md): scenes and plan
 * requests in, exactly one trajectory per request and a status heartbeat
 * out. The bridge (src/lcm/bridge.h) owns the wire and its rules; this file
 * owns the process: options, the settings file, real-time setup, its
 * three threads (receive: LCM into the bridge's queue; planner: the queue
 * through the one static planner; heartbeat), signals and shutdown. */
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
#include <stdatomic.h>
#include <time.h>

#include "bridge.h"
#include "uwmp/uwmp.h"
#include "util.h"

/* LCM's default group, kept on the host (ttl=0), with a receive buffer that
 * holds a burst of requests (the kernel caps it at net.core.rmem_max). */
#define DEFAULT_URL "udpm://239.255.76.67:7667?ttl=0&recv_buf_size=4194304"
#define DEFAULT_STATUS_HZ 2.0
#define LCM_ERRORS_MAX 100                 /* lcm_handle failures tolerated ... */
#define LCM_ERRORS_WINDOW_NS 10000000000LL /* ... within 10 s */
#define DRAIN_QUIET_MS 100 /* at shutdown: LCM is drained until this long without a message ... */
#define DRAIN_MAX_MS 2000  /* ... or this long in all */

/* Large (the planner holds the workspace distance fields): static, one each. */
static uwmp_planner_t planner;
static uwmp_bridge_t bridge;

/* Set by the main thread when it stops the daemon: the planner's clock
 * then jumps past every deadline. */
static atomic_int stop_flag;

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
            "PREFIX STATUS heartbeat (protocol.md, daemon.md: docs/ of the source, share/doc/uwmp/ "
            "installed).\n"
            "\n"
            "  --lcm-url URL            LCM URL (default %s: this host only)\n"
            "  --channel-prefix P       prefix of every channel (default %s; [A-Za-z0-9_-])\n"
            "  --status-hz HZ           heartbeat rate, (0, 1000] (default %g)\n"
            "  --default-deadline-ms MS deadline of a request whose deadline_us is 0 (default %g)\n"
            "  --max-deadline-ms MS     a larger deadline_us is BAD_REQUEST (default %g, at most %g)\n"
            "  --settings FILE          planner settings: the setting keys of a problem file, after a\n"
            "                           first line 'uwmp-settings 1'; they replace the built-in "
            "defaults\n"
            "                           (what a zero on the wire means, and every setting the wire "
            "lacks);\n"
            "                           re-read on SIGHUP\n"
            "  --rt-priority N          run planning under SCHED_FIFO at priority N (1..98; off by "
            "default)\n"
            "  --cpu N                  pin the process to CPU N\n"
            "  --mlock                  lock all memory (mlockall current and future)\n"
            "  --quiet                  no per-request log lines\n"
            "  --version                print the version\n"
            "  -h, --help               this text\n"
            "\n"
            "Requests wait in a queue of %d; one that finds it full is answered OVERLOADED.\n"
            "Logs one line per request on stderr (request id, status, plan_us).\n"
            "Signals: SIGTERM, SIGINT, SIGQUIT: stop taking requests, answer every queued one\n"
            "DEADLINE \"the daemon is shutting down\", publish a final status, exit 0. SIGHUP:\n"
            "re-read --settings (a bad file is logged and the old settings kept). SIGUSR1: log\n"
            "the counters. Any other fatal signal ends the process without a final status.\n"
            "Exit status: 0 stopped by a signal, 2 bad option or settings file, 3 start-up\n"
            "failure or repeated LCM failures (more than %d in %d s).\n",
            DEFAULT_URL, UWMP_BRIDGE_DEFAULT_PREFIX, DEFAULT_STATUS_HZ,
            UWMP_DEFAULT_DEADLINE_US / 1000.0, UWMP_BRIDGE_DEFAULT_MAX_DEADLINE_US / 1000.0,
            UWMP_MAX_DEADLINE_US / 1000.0, UWMP_BRIDGE_QUEUE_CAPACITY, LCM_ERRORS_MAX,
            (int)(LCM_ERRORS_WINDOW_NS / 1000000000));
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

static void raise_priority(int priority)
{
    if (priority > 0) {
        const struct sched_param sp = {.sched_priority = priority};
        pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp);
    }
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
    raise_priority(hb_rt_priority);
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

/* ---- the receive and planner threads ------------------------------------------------ */

static atomic_int recv_quit, plan_quit, lcm_failed;
static _Atomic int64_t last_message_ns; /* monotonic, of the last message LCM handed over */
static int thread_rt_priority;          /* the receive thread's (0: inherit) */

/* Drains LCM as fast as it delivers: the handlers only decode and enqueue. */
static void *receive_thread(void *arg)
{
    (void)arg;
    raise_priority(thread_rt_priority);
    uwmp_bridge_error_rate_t errors;
    uwmp_bridge_error_rate_init(&errors, LCM_ERRORS_WINDOW_NS, LCM_ERRORS_MAX);
    while (!recv_quit) {
        const int r = uwmp_bridge_handle(&bridge, 50);
        if (r > 0) {
            last_message_ns = uwmp_now_ns();
        } else if (r < 0 && errno != EINTR) {
            if (uwmp_bridge_error_rate_exceeded(&errors, uwmp_now_ns())) {
                fprintf(stderr, "uwmpd: lcm_handle failed more than %d times in %d s; stopping\n",
                        LCM_ERRORS_MAX, (int)(LCM_ERRORS_WINDOW_NS / 1000000000));
                lcm_failed = 1;
                break;
            }
            const struct timespec pause = {0, 10000000}; /* 10 ms: no busy loop on a broken socket */
            nanosleep(&pause, NULL);
        }
    }
    return NULL;
}

static void *planner_thread(void *arg)
{
    (void)arg;
    while (!plan_quit)
        uwmp_bridge_serve(&bridge, 100);
    return NULL;
}

/* ---- settings ---------------------------------------------------------------------- */

static const char *settings_path;

/* Read --settings into *out; print "file:line: key: message" and return -1 on error. */
static int read_settings(uwmp_settings_t *out)
{
    uwmp_parse_error_t err;
    if (uwmp_settings_load(settings_path, out, &err) == 0)
        return 0;
    char msg[600];
    uwmp_parse_error_format(&err, msg, sizeof msg);
    fprintf(stderr, "uwmpd: %s\n", msg);
    return -1;
}

static void reload_settings(void)
{
    if (!settings_path) {
        fprintf(stderr, "uwmpd: SIGHUP: no --settings file to re-read; going on\n");
        return;
    }
    uwmp_settings_t s;
    uwmp_fault_t fault;
    if (read_settings(&s) == 0 && uwmp_bridge_set_defaults(&bridge, &s, &fault) == UWMP_OK)
        fprintf(stderr, "uwmpd: SIGHUP: settings re-read from %s\n", settings_path);
    else
        fprintf(stderr, "uwmpd: SIGHUP: %s not taken; the settings in use stay\n", settings_path);
}

static void log_counters(const char *when)
{
    uwmp_bridge_stats_t st;
    uwmp_bridge_stats(&bridge, &st);
    fprintf(stderr,
            "uwmpd: %s: %lld requests, %lld ok, %lld failed, %lld queued, %lld overloaded, %lld bad "
            "messages, "
            "%lld deadline misses, %lld scenes (%lld superseded)\n",
            when, (long long)st.requests, (long long)st.replies_ok, (long long)st.replies_failed,
            (long long)st.queued, (long long)st.overloaded, (long long)st.bad_messages,
            (long long)st.deadline_misses, (long long)st.scenes, (long long)st.scenes_superseded);
}

/* ---- signals and shutdown ------------------------------------------------------------- */

/* The signals the main thread takes with sigtimedwait (blocked in every thread). */
static void handled_signals(sigset_t *set)
{
    sigemptyset(set);
    sigaddset(set, SIGTERM);
    sigaddset(set, SIGINT);
    sigaddset(set, SIGQUIT);
    sigaddset(set, SIGHUP);
    sigaddset(set, SIGUSR1);
    sigaddset(set, SIGUSR2);
}

/* Until a stop signal or a receive-side failure; SIGHUP and SIGUSR1 on the way. */
static void wait_for_stop(const sigset_t *set)
{
    const struct timespec tick = {0, 100000000};
    while (!lcm_failed) {
        const int sig = sigtimedwait(set, NULL, &tick);
        if (sig == SIGTERM || sig == SIGINT || sig == SIGQUIT) {
            fprintf(stderr, "uwmpd: %s: stopping\n", strsignal(sig));
            return;
        }
        if (sig == SIGHUP)
            reload_settings();
        else if (sig == SIGUSR1)
            log_counters("SIGUSR1");
        else if (sig == SIGUSR2)
            fprintf(stderr, "uwmpd: SIGUSR2 ignored\n");
    }
}

/* Stop taking requests; answer every one queued or still arriving
 * DEADLINE "the daemon is shutting down"; then stop the threads. */
static void shut_down(pthread_t recv, pthread_t plan)
{
    stop_flag = 1; /* the plan in progress ends at its next deadline check */
    uwmp_bridge_stop(&bridge);
    const int64_t t0 = uwmp_now_ns();
    last_message_ns = t0;
    for (;;) { /* what LCM and the socket still hold is answered too */
        const int64_t now = uwmp_now_ns();
        if (lcm_failed || now - last_message_ns >= (int64_t)DRAIN_QUIET_MS * 1000000 ||
            now - t0 >= (int64_t)DRAIN_MAX_MS * 1000000)
            break;
        const struct timespec pause = {0, 5000000};
        nanosleep(&pause, NULL);
    }
    recv_quit = 1;
    pthread_join(recv, NULL);
    plan_quit = 1;
    pthread_join(plan, NULL);
    while (uwmp_bridge_serve(&bridge, 0)) /* anything left in the queue */
        ;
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

typedef struct {
    const char *url, *prefix;
    double status_hz, deadline_ms, max_deadline_ms;
    int rt_priority, cpu;
    bool lock_memory, quiet;
} options_t;

/* Returns -1 to go on, else the exit status. */
static int parse_options(int argc, char **argv, options_t *o)
{
    static const struct option opts[] = {{"lcm-url", required_argument, NULL, 'u'},
                                         {"channel-prefix", required_argument, NULL, 'p'},
                                         {"status-hz", required_argument, NULL, 's'},
                                         {"default-deadline-ms", required_argument, NULL, 'd'},
                                         {"max-deadline-ms", required_argument, NULL, 'M'},
                                         {"settings", required_argument, NULL, 'S'},
                                         {"rt-priority", required_argument, NULL, 'r'},
                                         {"cpu", required_argument, NULL, 'c'},
                                         {"mlock", no_argument, NULL, 'm'},
                                         {"quiet", no_argument, NULL, 'q'},
                                         {"version", no_argument, NULL, 'V'},
                                         {"help", no_argument, NULL, 'h'},
                                         {NULL, 0, NULL, 0}};
    int c;
    while ((c = getopt_long(argc, argv, "h", opts, NULL)) != -1) {
        switch (c) {
        case 'u': o->url = optarg; break;
        case 'p': o->prefix = optarg; break;
        case 's': o->status_hz = parse_number("--status-hz", optarg, 1e-3, 1000.0); break;
        case 'd':
            o->deadline_ms = parse_number("--default-deadline-ms", optarg, 1e-3,
                                          UWMP_MAX_DEADLINE_US / 1000.0);
            break;
        case 'M':
            o->max_deadline_ms = parse_number("--max-deadline-ms", optarg, 1e-3,
                                              UWMP_MAX_DEADLINE_US / 1000.0);
            break;
        case 'S': settings_path = optarg; break;
        case 'r': o->rt_priority = (int)parse_number("--rt-priority", optarg, 1, 98); break;
        case 'c': o->cpu = (int)parse_number("--cpu", optarg, 0, CPU_SETSIZE - 1); break;
        case 'm': o->lock_memory = true; break;
        case 'q': o->quiet = true; break;
        case 'V': printf("uwmpd %s\n", uwmp_version()); return 0;
        case 'h': usage(stdout); return 0;
        default: usage(stderr); return 2;
        }
    }
    if (optind != argc) {
        fprintf(stderr, "uwmpd: unexpected argument '%s'\n", argv[optind]);
        usage(stderr);
        return 2;
    }
    if (o->deadline_ms > o->max_deadline_ms) {
        fprintf(stderr, "uwmpd: --default-deadline-ms %g is over --max-deadline-ms %g\n", o->deadline_ms,
                o->max_deadline_ms);
        return 2;
    }
    char probe[UWMP_BRIDGE_MAX_CHANNEL];
    if (uwmp_bridge_channel_name(probe, sizeof probe, o->prefix, UWMP_CH_PLAN_REQUEST)) {
        fprintf(stderr,
                "uwmpd: --channel-prefix: '%s': expected at most %d characters of [A-Za-z0-9_-]\n",
                o->prefix, UWMP_BRIDGE_MAX_CHANNEL - 14);
        return 2;
    }
    return -1;
}

/* CPU, scheduler, planner, memory lock. Returns 0 or the exit status. */
static int set_up_process(const options_t *o)
{
    if (o->cpu >= 0) {
        cpu_set_t set;
        CPU_ZERO(&set);
        CPU_SET(o->cpu, &set);
        if (sched_setaffinity(0, sizeof set, &set)) {
            log_start_failure("--cpu: sched_setaffinity");
            return 3;
        }
    }
    if (o->rt_priority > 0) {
        const struct sched_param sp = {.sched_priority = o->rt_priority};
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
    /* After the statics exist: MCL_CURRENT faults them all in now, so the planning path never takes a page fault. */
    if (o->lock_memory && mlockall(MCL_CURRENT | MCL_FUTURE)) {
        log_start_failure("--mlock: mlockall");
        return 3;
    }
    return 0;
}

int main(int argc, char **argv)
{
    options_t o = {DEFAULT_URL,
                   UWMP_BRIDGE_DEFAULT_PREFIX,
                   DEFAULT_STATUS_HZ,
                   UWMP_DEFAULT_DEADLINE_US / 1000.0,
                   UWMP_BRIDGE_DEFAULT_MAX_DEADLINE_US / 1000.0,
                   0,
                   -1,
                   false,
                   false};
    const int rc = parse_options(argc, argv, &o);
    if (rc >= 0)
        return rc;
    uwmp_settings_t settings;
    uwmp_settings_default(&settings);
    if (settings_path && read_settings(&settings))
        return 2;
    const int setup = set_up_process(&o);
    if (setup)
        return setup;

    /* Every thread inherits the mask: the handled signals reach the main
     * thread's sigtimedwait only. */
    signal(SIGPIPE, SIG_IGN);
    sigset_t handled;
    handled_signals(&handled);
    pthread_sigmask(SIG_BLOCK, &handled, NULL);

    lcm_t *lcm = lcm_create(o.url);
    if (!lcm) {
        fprintf(stderr, "uwmpd: --lcm-url: cannot open '%s'\n", o.url);
        return 3;
    }
    size_t reply_bytes = 0;
    unsigned char *reply_buf = uwmp_planner_idle_arena(&planner, &reply_bytes); /* idle between plans */
    const uwmp_bridge_planner_t callbacks = {set_scene,      plan,      NULL,
                                             &planner.scene, reply_buf, reply_bytes};
    uwmp_fault_t fault;
    if (uwmp_bridge_init(&bridge, lcm, o.prefix, (int64_t)(o.deadline_ms * 1000.0 + 0.5), &callbacks)) {
        fprintf(stderr, "uwmpd: cannot subscribe on '%s'\n", o.url);
        lcm_destroy(lcm);
        return 3;
    }
    bridge.max_deadline_us = (int64_t)(o.max_deadline_ms * 1000.0 + 0.5);
    bridge.log = o.quiet ? NULL : stderr;
    if (uwmp_bridge_set_defaults(&bridge, &settings, &fault)) {
        fprintf(stderr, "uwmpd: %s: %s: %s\n", settings_path, fault.field, fault.message);
        return 2;
    }

    pthread_condattr_t ca;
    pthread_condattr_init(&ca);
    pthread_condattr_setclock(&ca, CLOCK_MONOTONIC);
    pthread_cond_init(&hb_cond, &ca);
    hb_period_ns = (int64_t)(1e9 / o.status_hz);
    /* One above the planner: under SCHED_FIFO on one CPU they would
     * otherwise wait for the plan to end. */
    hb_rt_priority = thread_rt_priority = o.rt_priority > 0 ? o.rt_priority + 1 : 0;
    pthread_t hb, recv, plan_th;
    if (pthread_create(&hb, NULL, heartbeat, NULL) ||
        pthread_create(&recv, NULL, receive_thread, NULL) ||
        pthread_create(&plan_th, NULL, planner_thread, NULL)) {
        fprintf(stderr, "uwmpd: cannot start its threads\n");
        return 3;
    }
    if (!o.quiet)
        fprintf(stderr,
                "uwmpd %s: serving %sSCENE, %sPLAN_REQUEST, %sJOINT_STATE on %s; status at %g Hz; "
                "queue %d; deadlines up to %g ms%s%s\n",
                uwmp_version(), o.prefix, o.prefix, o.prefix, o.url, o.status_hz,
                UWMP_BRIDGE_QUEUE_CAPACITY, o.max_deadline_ms, settings_path ? "; settings " : "",
                settings_path ? settings_path : "");

    wait_for_stop(&handled);
    shut_down(recv, plan_th);

    pthread_mutex_lock(&hb_lock);
    hb_quit = true;
    pthread_cond_signal(&hb_cond);
    pthread_mutex_unlock(&hb_lock);
    pthread_join(hb, NULL);
    uwmp_bridge_publish_status(&bridge); /* the final status */
    if (!o.quiet)
        log_counters("stopped");
    uwmp_bridge_fini(&bridge);
    lcm_destroy(lcm);
    return lcm_failed ? 3 : 0;
}
