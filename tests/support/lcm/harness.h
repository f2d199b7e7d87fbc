/* The one LCM test harness for the tests that run uwmpd over udpm://
 * (test_lcm_e2e, test_lcm_daemon, test_faults_daemon): a private network
 * namespace (tools/netns.sh; the ttl=0 fallback says so), Table I, a
 * channel prefix of the test's own (tag + pid), the daemon as a child
 * (dies with the test: PR_SET_PDEATHSIG; UWMP_DAEMON_WRAPPER runs it under
 * e.g. valgrind), replies and statuses counted, every wait with a timeout. */
#ifndef UWMP_TEST_LCM_HARNESS_H
#define UWMP_TEST_LCM_HARNESS_H

#include <stdbool.h>
#include <stdint.h>
#include <sys/types.h>

#include "bridge.h"
#include "uwmp/problem_io.h"

#ifndef UWMP_TEST_UWMPD
#define UWMP_TEST_UWMPD "build/bin/uwmpd"
#endif
#define UWMP_H_TABLE1 "tools/scenes/table1.problem"
#define UWMP_H_URL "udpm://239.255.76.67:7667?ttl=0&recv_buf_size=4194304"

typedef struct {
    int64_t request_id;
    int32_t scene_id;
    int8_t status;
    char message[256];
    int32_t num_waypoints;
    double last_tip[3];
    int32_t plan_us;
    int64_t recv_utime;
} uwmp_h_reply_t;

typedef struct {
    uwmp_problem_t problem;       /* Table I */
    lcm_t *lcm;
    char prefix[32];
    char ch[UWMP_CH_COUNT_][UWMP_BRIDGE_MAX_CHANNEL];
    char log_path[96];
    pid_t daemon_pid;
    int reply_timeout_ms;         /* UWMP_REPLY_TIMEOUT_MS, default 5000 */
    int64_t replies, statuses;    /* counted as they arrive */
    uwmp_h_reply_t last;
    uwmp_lcm_planner_status_t status; /* the last one (version: points to version below) */
    char version[64];
    /* Statuses seen with requests != replies_ok + replies_failed + queued. */
    int64_t invariant_violations;
    /* Called for every reply, after the counters (may be NULL). */
    void (*on_reply)(const uwmp_lcm_trajectory_t *m, const lcm_recv_buf_t *rb);
} uwmp_h_t;

extern uwmp_h_t uwmp_h;

/* First thing in main: re-run this program through tools/netns.sh unless
 * that was done; prints one line saying where the test runs. */
void uwmp_h_enter_netns(int argc, char **argv);

/* Load Table I, make the prefix (tag + pid) and channels, open LCM and
 * subscribe. 0 or -1 (said why on stderr). */
int uwmp_h_init(const char *tag);
void uwmp_h_fini(void);

/* Start uwmpd with --lcm-url, --channel-prefix, --status-hz 20 and the
 * extra arguments (NULL-terminated, may be NULL); up when its first status
 * arrives. 0 or -1. */
int uwmp_h_start_daemon(const char *const *extra);
/* Send sig, wait up to the reply timeout for the exit (handling LCM
 * meanwhile), SIGKILL after it; returns the wait status. */
int uwmp_h_stop_daemon(int sig);
void uwmp_h_print_daemon_log(void);
long uwmp_h_daemon_rss_kib(void);

int64_t uwmp_h_now_us(void); /* monotonic */
/* How many lines of the daemon's log contain needle; wait (handling LCM)
 * until more than `than` do. */
int uwmp_h_log_count(const char *needle);
bool uwmp_h_wait_log(const char *needle, int than, int timeout_ms);
/* Handle messages until *counter reaches want or timeout_ms passes. */
bool uwmp_h_wait_for(const int64_t *counter, int64_t want, int timeout_ms);
/* Handle whatever arrives for ms milliseconds. */
void uwmp_h_drain(int ms);

void uwmp_h_publish_scene(int32_t id);
void uwmp_h_publish_request(const uwmp_request_t *r, int64_t id, int32_t scene_id);
/* Publish, then expect exactly one reply with this id within the timeout. */
void uwmp_h_ask(const uwmp_request_t *r, int64_t id, int32_t scene_id);

#endif
