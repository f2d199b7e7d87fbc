/* The LCM bridge: the one adapter between the wire (../shared/docs/protocol.md,
 * the types of lcm_types/uwmp/) and the core's structs. It decodes, checks
 * the protocol's rules (counts against the capacities, the core's one
 * validation, zero = default, stale scenes), answers every request exactly
 * once, counts bad messages and publishes the status. It holds no planning
 * logic: planning is the program's callback.
 *
 * The C bindings are generated from the lcm_types/uwmp/ files under the package
 * name uwmp_lcm (build/lcmgen/c/uwmp_lcm_*.h), so that the generated
 * uwmp_lcm_scene_t does not collide with the core's uwmp_scene_t. LCM's
 * fingerprint does not include the package or type name, so the bytes on
 * the wire are those of package uwmp (the Python and Java bindings). */
#ifndef UWMP_LCM_BRIDGE_H
#define UWMP_LCM_BRIDGE_H

#include <pthread.h>
#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

#include <lcm/lcm.h>

#include "uwmp/planner.h"
#include "uwmp/request.h"
#include "uwmp/scene.h"

#include "uwmp_lcm_box_t.h"
#include "uwmp_lcm_joint_state_t.h"
#include "uwmp_lcm_plan_request_t.h"
#include "uwmp_lcm_planner_status_t.h"
#include "uwmp_lcm_scene_t.h"
#include "uwmp_lcm_trajectory_t.h"
#include "uwmp_lcm_waypoint_t.h"

#define UWMP_BRIDGE_DEFAULT_PREFIX "UWMP_"
#define UWMP_BRIDGE_MAX_CHANNEL 64 /* bytes of a channel name, prefix included */
/* The receive side (issue 14): a thread of its own drains LCM into the
 * bridge's queue of UWMP_BRIDGE_QUEUE_CAPACITY requests; a request that
 * finds it full is answered OVERLOADED at once. LCM's own per-subscription
 * queue (default 64) sits before it and drops silently when full: it is
 * sized far beyond what the receive side lets accumulate. */
#define UWMP_BRIDGE_QUEUE_CAPACITY 1024            /* requests received and waiting for the planner */
#define UWMP_BRIDGE_LCM_QUEUE 65536                /* LCM's queue per subscription (messages) */
#define UWMP_BRIDGE_DEFAULT_MAX_DEADLINE_US 200000 /* --max-deadline-ms 200 */
#define UWMP_BRIDGE_LCM_HOLD_MAX_US 1000000 /* longer between LCM's receipt and ours: a clock step */
#define UWMP_BRIDGE_JOINT_STATE_MAX_AGE_US 1000000 /* older joint states are not used as a start */
#define UWMP_BRIDGE_MESSAGE_BYTES 256              /* trajectory_t.message, NUL included */

/* Encoded sizes: trajectory_t with every waypoint and the longest message. */
#define UWMP_BRIDGE_WAYPOINT_BYTES (3 * 4 + 31 * 8) /* + time_s, 7 velocities, 3 + 3 wrench (issue 16) */
#define UWMP_BRIDGE_TX_BYTES \
    (64 + UWMP_BRIDGE_MESSAGE_BYTES + (size_t)UWMP_MAX_PLANES * UWMP_BRIDGE_WAYPOINT_BYTES)

typedef enum {
    UWMP_CH_SCENE = 0,
    UWMP_CH_PLAN_REQUEST,
    UWMP_CH_TRAJECTORY,
    UWMP_CH_JOINT_STATE,
    UWMP_CH_STATUS,
    UWMP_CH_COUNT_
} uwmp_channel_t;

/* "SCENE", "PLAN_REQUEST", ... (the channel without its prefix). */
const char *uwmp_bridge_channel_suffix(uwmp_channel_t ch);

/* prefix + suffix into out; -1 when it does not fit or the prefix is bad
 * (empty prefixes are allowed; a prefix holds [A-Za-z0-9_-] only). */
int uwmp_bridge_channel_name(char *out, size_t size, const char *prefix, uwmp_channel_t ch);

/* ---- conversion and validation, usable without an lcm_t ---------------- */

/* Identifiers of a request, recovered even from a request that fails to
 * validate (and, when at least the first 28 bytes carry the right
 * fingerprint, from one that fails to decode). */
typedef struct {
    int64_t utime;
    int64_t request_id;
    int32_t scene_id;
} uwmp_bridge_ids_t;

/* Check the encoded bytes of a scene_t before LCM's decode allocates:
 * fingerprint, counts within 0..capacity, and the exact length those counts
 * imply (which also makes LCM's decode unable to fail half-way, where its
 * cleanup would free uninitialised pointers). */
uwmp_err_t uwmp_bridge_scene_precheck(const void *data, size_t size, uwmp_fault_t *fault);

/* Generated message -> core scene, then the core's uwmp_scene_validate.
 * Fault fields carry the wire names (boxes, cubes, bounds_min_mm/bounds_max_mm). */
uwmp_err_t uwmp_bridge_scene_from_msg(const uwmp_lcm_scene_t *msg, uwmp_scene_t *out,
                                      uwmp_fault_t *fault);

/* precheck + decode + from_msg; *scene_id is set whenever the bytes decoded. */
uwmp_err_t uwmp_bridge_scene_decode(const void *data, size_t size, uwmp_scene_t *out, int32_t *scene_id,
                                    uwmp_fault_t *fault);

/* Core scene -> message, for the tools and tests. boxes and cube_rows are
 * caller storage of scene->num_boxes and scene->num_cubes entries; the
 * message points into them and into scene. */
void uwmp_bridge_scene_to_msg(const uwmp_scene_t *scene, int32_t scene_id, int64_t utime,
                              uwmp_lcm_box_t *boxes, int32_t **cube_rows, uwmp_lcm_scene_t *msg);

/* Message -> core request: the protocol's zero = default for every setting
 * (the defaults are *defaults, or uwmp_settings_default when NULL)
 * (alpha and k: all three zero), a negative link_clearance_min_mm = exactly
 * 0, deadline 0 = default_deadline_us, every other field the
 * uwmp_settings_default value. Then every check of
 * uwmp_request_validate that does not need a scene (the start and goal
 * bounds are checked by uwmp_bridge_request_check_scene). */
uwmp_err_t uwmp_bridge_request_from_msg(const uwmp_lcm_plan_request_t *msg, int64_t default_deadline_us,
                                        uwmp_request_t *out, uwmp_fault_t *fault);
uwmp_err_t uwmp_bridge_request_from_msg_with(const uwmp_lcm_plan_request_t *msg,
                                             const uwmp_settings_t *defaults,
                                             int64_t default_deadline_us, uwmp_request_t *out,
                                             uwmp_fault_t *fault);

/* Decode + from_msg. ids is filled whenever they can be recovered (return
 * value of uwmp_bridge_request_peek). */
uwmp_err_t uwmp_bridge_request_decode(const void *data, size_t size, int64_t default_deadline_us,
                                      uwmp_request_t *out, uwmp_bridge_ids_t *ids, bool *have_ids,
                                      uwmp_fault_t *fault);
uwmp_err_t uwmp_bridge_request_decode_with(const void *data, size_t size,
                                           const uwmp_settings_t *defaults, int64_t default_deadline_us,
                                           uwmp_request_t *out, uwmp_bridge_ids_t *ids, bool *have_ids,
                                           uwmp_fault_t *fault);
bool uwmp_bridge_request_peek(const void *data, size_t size, uwmp_bridge_ids_t *ids);

/* The scene-dependent part of uwmp_request_validate (start and goal inside the bounds). */
uwmp_err_t uwmp_bridge_request_check_scene(const uwmp_request_t *request, const uwmp_scene_t *scene,
                                           uwmp_fault_t *fault);

/* Core request -> message (every setting explicit; a link_clearance_min_mm
 * of 0 goes as -1), for the tools and tests. */
void uwmp_bridge_request_to_msg(const uwmp_request_t *request, const uwmp_bridge_ids_t *ids,
                                uwmp_lcm_plan_request_t *msg);

/* Core trajectory -> message. waypoints holds UWMP_MAX_PLANES entries; the
 * message points into it and into message (which outlives the message).
 * waypoints NULL: every field but the waypoints (num_waypoints is set). */
void uwmp_bridge_trajectory_to_msg(const uwmp_trajectory_t *traj, const uwmp_bridge_ids_t *ids,
                                   int64_t utime, uwmp_lcm_waypoint_t *waypoints,
                                   uwmp_lcm_trajectory_t *msg);

/* The bytes uwmp_lcm_trajectory_t_encode gives for that message, encoded
 * waypoint by waypoint, so that no array of wire waypoints is needed (the
 * bridge's replies: 1 MiB less). Returns the length, or < 0 when maxlen is
 * too small. */
int uwmp_bridge_trajectory_encode(const uwmp_trajectory_t *traj, const uwmp_bridge_ids_t *ids,
                                  int64_t utime, void *buf, int maxlen);

/* Joint state: decode and check (7 finite values within +-4 pi). */
uwmp_err_t uwmp_bridge_joint_state_decode(const void *data, size_t size, uwmp_lcm_joint_state_t *msg,
                                          uwmp_fault_t *fault);

/* "field[index]: message" (index only for repeated fields). */
void uwmp_bridge_fault_format(const uwmp_fault_t *fault, char *buf, size_t size);

/* ---- the endpoint ----------------------------------------------------- */

/* What the program supplies: the planner. set_scene, scene and a reply
 * buffer of at least UWMP_BRIDGE_TX_BYTES are required (uwmp_bridge_init
 * fails without them); plan NULL answers INTERNAL. */
typedef struct {
    /* A validated scene: build the workspace and keep a copy of the scene
     * in *scene (below), or say why not (fault). The bridge's buffer it is
     * given is the bridge's again once set_scene returns. */
    uwmp_err_t (*set_scene)(void *ctx, const uwmp_scene_t *scene, uwmp_fault_t *fault);
    /* Plan a validated request whose scene is current. request is the
     * bridge's copy and may be changed (e.g. start joints filled from
     * joints, the last joint state, or NULL when there is none fresh).
     * request->deadline_us is what is left of the deadline after queueing.
     * Returns the trajectory, which stays valid until the next call. */
    const uwmp_trajectory_t *(*plan)(void *ctx, uwmp_request_t *request, const double *joints);
    void *ctx;
    /* The planner's copy of its current scene (uwmpd: &planner.scene),
     * which set_scene replaces: the bridge's active scene, which the bridge
     * keeps no copy of. Read by the bridge on its planner side only (the
     * thread that calls set_scene and plan), and only after a set_scene that
     * succeeded: a request's start and goal against the bounds, the log. */
    const uwmp_scene_t *scene;
    /* Where a trajectory reply is encoded, on the planner side, after plan
     * returned and before the next call of plan or set_scene: storage the
     * planner does not read in between (uwmpd: the planner's arena,
     * uwmp_planner_idle_arena; 1 MB the bridge need not hold itself). */
    uint8_t *reply_buf;
    size_t reply_bytes; /* >= UWMP_BRIDGE_TX_BYTES */
} uwmp_bridge_planner_t;

/* The bridge's clocks, injected so that tests can step the wall clock:
 * deadlines, queue waits and joint-state ages run on mono_ns; wall_us
 * only stamps utime on what is published and converts LCM's recv_utime
 * (a wall-clock time) once, at receipt. NULL members: the real clocks. */
typedef struct {
    int64_t (*wall_us)(void *ctx); /* microseconds since the epoch (CLOCK_REALTIME) */
    int64_t (*mono_ns)(void *ctx); /* CLOCK_MONOTONIC nanoseconds */
    void *ctx;
} uwmp_bridge_clock_t;

/* The counters of planner_status_t. At every instant (every copy taken
 * under the lock) requests = replies_ok + replies_failed + queued. */
typedef struct {
    int8_t state; /* UWMP_LCM_PLANNER_STATUS_T_* */
    bool have_scene;
    int32_t scene_id;        /* -1 when none */
    int64_t last_request_id; /* -1 before the first request */
    int64_t requests;        /* messages on PLAN_REQUEST that carry a request_id */
    int64_t replies_ok, replies_failed, bad_messages, deadline_misses;
    int64_t overloaded;        /* answered OVERLOADED: the queue was full */
    int64_t queued;            /* received, not yet answered (in the queue or being planned) */
    int64_t scenes;            /* scenes accepted */
    int64_t scenes_superseded; /* replaced by a newer scene before the planner took them */
    int32_t last_plan_us, max_plan_us;
    bool fault; /* the last reply was INTERNAL, or its publish failed */
} uwmp_bridge_stats_t;

/* One reply, as logged. */
typedef struct {
    uwmp_bridge_ids_t ids;
    uwmp_status_t status;
    int32_t plan_us;
    int32_t num_waypoints;
    int64_t reply_us; /* receipt to publish, monotonic */
} uwmp_bridge_reply_t;

/* A request waiting for the planner. */
typedef struct {
    uwmp_bridge_ids_t ids;
    int64_t recv_ns;        /* monotonic time of LCM's receipt */
    uint64_t scene_seq;     /* scene events received before it */
    uwmp_request_t request; /* decoded and validated (all but the scene's bounds) */
} uwmp_bridge_job_t;

typedef enum { UWMP_SCENE_NONE = 0, UWMP_SCENE_GOOD, UWMP_SCENE_REJECTED } uwmp_bridge_scene_event_t;

typedef int (*uwmp_bridge_publish_fn)(lcm_t *lcm, const char *channel, const void *data, unsigned size);

typedef struct {
    lcm_t *lcm;
    char channel[UWMP_CH_COUNT_][UWMP_BRIDGE_MAX_CHANNEL];
    int64_t default_deadline_us;
    int64_t max_deadline_us; /* a larger deadline_us is BAD_REQUEST (--max-deadline-ms) */
    uwmp_bridge_planner_t planner;
    uwmp_bridge_clock_t clock;
    uwmp_bridge_publish_fn publish; /* lcm_publish; tests make it fail */
    FILE *log;                      /* one line per request; NULL: quiet */

    /* lock guards everything below that two threads touch: stats, queue,
     * pending scene, joints, defaults, stopping, and every publish. */
    pthread_mutex_t lock;
    pthread_cond_t work; /* signalled on a new job, a new scene, stop */
    uwmp_bridge_stats_t stats;
    uwmp_bridge_reply_t last_reply;
    uwmp_settings_t defaults; /* what a zero on the wire means (uwmpd --settings) */
    bool stopping;            /* shutting down: every request is answered DEADLINE at once */

    bool have_joints;
    double joints[UWMP_MAX_JOINTS];
    int64_t joints_recv_ns; /* monotonic */

    /* The request queue: a ring of UWMP_BRIDGE_QUEUE_CAPACITY jobs. */
    uwmp_bridge_job_t jobs[UWMP_BRIDGE_QUEUE_CAPACITY];
    int32_t job_head, job_count;

    /* Scenes, newest wins. Two buffers here (1.6 MB each), the third copy
     * being the planner's (planner.scene, *active):
     *   *incoming  the receive side's: it decodes into it outside the lock,
     *              between setting and clearing scene_decoding (under it);
     *   *pending   the newest good scene not yet taken (pending_event GOOD),
     *              or, while scene_taking, the one the planner side is
     *              reading in set_scene (outside the lock).
     * After a good decode the receive side swaps *incoming and *pending
     * (under the lock), unless the planner side is reading *pending: then the
     * new scene stays in *incoming (scene_held) and the planner side swaps
     * it in when it takes it. It waits for the receive side only when the
     * scene it is to take is being overwritten by a newer one (scene_held
     * and scene_decoding), for the rest of that one decode. Neither side
     * ever waits for the other's copy or build otherwise. */
    uwmp_scene_t scene_buf[2];
    uwmp_scene_t *incoming, *pending;
    const uwmp_scene_t *active; /* = planner.scene: the current scene once stats.have_scene */
    bool scene_decoding, scene_taking, scene_held;
    uwmp_bridge_scene_event_t pending_event;
    uint64_t scene_seq; /* scene events received so far */
    int32_t pending_id;
    char pending_why[UWMP_BRIDGE_MESSAGE_BYTES];

    bool scene_rejected; /* the last scene was bad: say why in STALE_SCENE replies */
    int32_t rejected_scene_id;
    char rejected_why[UWMP_BRIDGE_MESSAGE_BYTES];

    /* The planner side's storage (one thread): nothing is allocated per message. */
    uwmp_bridge_job_t current;
} uwmp_bridge_t;

/* Subscribe to SCENE, PLAN_REQUEST and JOINT_STATE under prefix, with LCM's
 * queue of each sized UWMP_BRIDGE_LCM_QUEUE. max_deadline_us 0: the
 * default (UWMP_BRIDGE_DEFAULT_MAX_DEADLINE_US). Returns 0, or -1 (bad
 * prefix, default deadline above the maximum, no set_scene or scene in
 * planner, subscription failed). */
int uwmp_bridge_init(uwmp_bridge_t *b, lcm_t *lcm, const char *prefix, int64_t default_deadline_us,
                     const uwmp_bridge_planner_t *planner);
void uwmp_bridge_fini(uwmp_bridge_t *b);

/* The receive side: one lcm_handle_timeout. Its handlers only decode,
 * check and enqueue (or answer at once: BAD_REQUEST, OVERLOADED, and
 * DEADLINE when stopping). Returns lcm_handle_timeout's value. */
int uwmp_bridge_handle(uwmp_bridge_t *b, int timeout_ms);

/* The planner side: wait up to timeout_ms for work, then take the newest
 * scene if one came, and answer one queued request (planning it, or
 * DEADLINE when it waited past its deadline or the bridge is stopping).
 * Returns 1 when it did something, 0 when there was nothing to do. */
int uwmp_bridge_serve(uwmp_bridge_t *b, int timeout_ms);

/* Everything received and queued, now, on one thread (tests): handle what
 * LCM holds, then serve until the queue is empty. */
void uwmp_bridge_poll(uwmp_bridge_t *b);

/* Stop taking requests: from now on every request, queued or arriving, is
 * answered DEADLINE "the daemon is shutting down" without planning. */
void uwmp_bridge_stop(uwmp_bridge_t *b);
bool uwmp_bridge_stopping(uwmp_bridge_t *b);

/* Replace what a zero setting on the wire means (validated first). */
uwmp_err_t uwmp_bridge_set_defaults(uwmp_bridge_t *b, const uwmp_settings_t *defaults,
                                    uwmp_fault_t *fault);

/* Publish planner_status_t now (heartbeat, after each reply, at shutdown). */
int uwmp_bridge_publish_status(uwmp_bridge_t *b);

/* A consistent copy of the counters. */
void uwmp_bridge_stats(uwmp_bridge_t *b, uwmp_bridge_stats_t *out);

/* Wall clock, microseconds since the epoch; monotonic clock, nanoseconds. */
int64_t uwmp_bridge_wall_us(void);
int64_t uwmp_bridge_mono_ns(void);

/* recv_utime (LCM's wall-clock receipt time) as a monotonic time, given
 * both clocks read now: now_mono less the time LCM held the message, that
 * time taken as 0 when it is negative or over UWMP_BRIDGE_LCM_HOLD_MAX_US
 * (a wall-clock step between receipt and now, not a real wait). */
int64_t uwmp_bridge_recv_to_mono_ns(int64_t recv_utime, int64_t now_wall_us, int64_t now_mono_ns);

/* A rate limit of errors (uwmpd's lcm_handle failures): true when more than
 * max errors fell in the last window_ns (a sliding window of
 * UWMP_BRIDGE_ERROR_SLOTS buckets). */
#define UWMP_BRIDGE_ERROR_SLOTS 10
typedef struct {
    int64_t window_ns;
    int max;
    int64_t slot_start_ns[UWMP_BRIDGE_ERROR_SLOTS];
    int count[UWMP_BRIDGE_ERROR_SLOTS];
} uwmp_bridge_error_rate_t;
void uwmp_bridge_error_rate_init(uwmp_bridge_error_rate_t *r, int64_t window_ns, int max);
bool uwmp_bridge_error_rate_exceeded(uwmp_bridge_error_rate_t *r, int64_t now_ns);

#endif /* UWMP_LCM_BRIDGE_H */
