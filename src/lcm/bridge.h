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
#define UWMP_BRIDGE_MAX_CHANNEL 64       /* bytes of a channel name, prefix included */
#define UWMP_BRIDGE_REQUEST_QUEUE 4096   /* requests LCM may queue before it drops one */
#define UWMP_BRIDGE_SCENE_QUEUE 64
#define UWMP_BRIDGE_JOINT_STATE_MAX_AGE_US 1000000 /* older joint states are not used as a start */
#define UWMP_BRIDGE_MESSAGE_BYTES 256    /* trajectory_t.message, NUL included */

/* Encoded sizes: trajectory_t with every waypoint and the longest message. */
#define UWMP_BRIDGE_WAYPOINT_BYTES (3 * 4 + 31 * 8) /* + time_s, 7 velocities, 3 + 3 wrench (issue 16) */
#define UWMP_BRIDGE_TX_BYTES (64 + UWMP_BRIDGE_MESSAGE_BYTES + (size_t)UWMP_MAX_PLANES * UWMP_BRIDGE_WAYPOINT_BYTES)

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
uwmp_err_t uwmp_bridge_scene_from_msg(const uwmp_lcm_scene_t *msg, uwmp_scene_t *out, uwmp_fault_t *fault);

/* precheck + decode + from_msg; *scene_id is set whenever the bytes decoded. */
uwmp_err_t uwmp_bridge_scene_decode(const void *data, size_t size, uwmp_scene_t *out,
                                    int32_t *scene_id, uwmp_fault_t *fault);

/* Core scene -> message, for the tools and tests. boxes and cube_rows are
 * caller storage of scene->num_boxes and scene->num_cubes entries; the
 * message points into them and into scene. */
void uwmp_bridge_scene_to_msg(const uwmp_scene_t *scene, int32_t scene_id, int64_t utime,
                              uwmp_lcm_box_t *boxes, int32_t **cube_rows, uwmp_lcm_scene_t *msg);

/* Message -> core request: the protocol's zero = default for every setting
 * (alpha and k: all three zero), a negative link_clearance_min_mm = exactly
 * 0, deadline 0 = default_deadline_us, every other field the
 * uwmp_settings_default value. Then every check of
 * uwmp_request_validate that does not need a scene (the start and goal
 * bounds are checked by uwmp_bridge_request_check_scene). */
uwmp_err_t uwmp_bridge_request_from_msg(const uwmp_lcm_plan_request_t *msg, int64_t default_deadline_us,
                                        uwmp_request_t *out, uwmp_fault_t *fault);

/* Decode + from_msg. ids is filled whenever they can be recovered (return
 * value of uwmp_bridge_request_peek). */
uwmp_err_t uwmp_bridge_request_decode(const void *data, size_t size, int64_t default_deadline_us,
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
 * message points into it and into message (which outlives the message). */
void uwmp_bridge_trajectory_to_msg(const uwmp_trajectory_t *traj, const uwmp_bridge_ids_t *ids,
                                   int64_t utime, uwmp_lcm_waypoint_t *waypoints, uwmp_lcm_trajectory_t *msg);

/* Joint state: decode and check (7 finite values within +-4 pi). */
uwmp_err_t uwmp_bridge_joint_state_decode(const void *data, size_t size, uwmp_lcm_joint_state_t *msg,
                                          uwmp_fault_t *fault);

/* "field[index]: message" (index only for repeated fields). */
void uwmp_bridge_fault_format(const uwmp_fault_t *fault, char *buf, size_t size);

/* ---- the endpoint ----------------------------------------------------- */

/* What the program supplies: the planner. */
typedef struct {
    /* A validated scene: build the workspace, or say why not (fault). */
    uwmp_err_t (*set_scene)(void *ctx, const uwmp_scene_t *scene, uwmp_fault_t *fault);
    /* Plan a validated request whose scene is current. request is the
     * bridge's copy and may be changed (e.g. start joints filled from
     * joints, the last joint state, or NULL when there is none fresh).
     * request->deadline_us is what is left of the deadline after queueing.
     * Returns the trajectory, which stays valid until the next call. */
    const uwmp_trajectory_t *(*plan)(void *ctx, uwmp_request_t *request, const double *joints);
    void *ctx;
} uwmp_bridge_planner_t;

/* The counters of planner_status_t. */
typedef struct {
    int8_t state;             /* UWMP_LCM_PLANNER_STATUS_T_* */
    bool have_scene;
    int32_t scene_id;         /* -1 when none */
    int64_t last_request_id;  /* -1 before the first request */
    int64_t requests, replies_ok, replies_failed, bad_messages, deadline_misses;
    int64_t scenes;           /* scenes accepted */
    int32_t last_plan_us, max_plan_us;
    bool fault;               /* the last plan ended INTERNAL */
} uwmp_bridge_stats_t;

/* One reply, as logged. */
typedef struct {
    uwmp_bridge_ids_t ids;
    uwmp_status_t status;
    int32_t plan_us;
    int32_t num_waypoints;
    int64_t reply_us;         /* receipt to publish, wall clock */
    const char *message;
} uwmp_bridge_reply_t;

typedef struct {
    lcm_t *lcm;
    char channel[UWMP_CH_COUNT_][UWMP_BRIDGE_MAX_CHANNEL];
    int64_t default_deadline_us;
    uwmp_bridge_planner_t planner;
    FILE *log;                /* one line per request; NULL: quiet */
    volatile int *stop;       /* when set, requests are answered DEADLINE without planning */

    pthread_mutex_t lock;     /* guards stats and every publish (the heartbeat runs on its own thread) */
    uwmp_bridge_stats_t stats;
    uwmp_bridge_reply_t last_reply;

    bool have_joints;
    double joints[UWMP_MAX_JOINTS];
    int64_t joints_recv_utime;

    bool scene_rejected;      /* the last scene was bad: say why in STALE_SCENE replies */
    int32_t rejected_scene_id;
    char rejected_why[UWMP_BRIDGE_MESSAGE_BYTES];

    /* Storage: a static bridge means nothing here is allocated per message. */
    uwmp_scene_t scene;
    uwmp_request_t request;
    uwmp_trajectory_t reply;  /* for answers made without planning */
    uwmp_lcm_waypoint_t waypoints[UWMP_MAX_PLANES];
    char message[UWMP_BRIDGE_MESSAGE_BYTES];
    uint8_t tx[UWMP_BRIDGE_TX_BYTES];
} uwmp_bridge_t;

/* Subscribe to SCENE, PLAN_REQUEST and JOINT_STATE under prefix.
 * Returns 0, or -1 (bad prefix, subscription failed). */
int uwmp_bridge_init(uwmp_bridge_t *b, lcm_t *lcm, const char *prefix, int64_t default_deadline_us,
                     const uwmp_bridge_planner_t *planner);
void uwmp_bridge_fini(uwmp_bridge_t *b);

/* Publish planner_status_t now (heartbeat, after each reply, at shutdown). */
int uwmp_bridge_publish_status(uwmp_bridge_t *b);

/* A consistent copy of the counters. */
void uwmp_bridge_stats(uwmp_bridge_t *b, uwmp_bridge_stats_t *out);

/* Wall clock, microseconds since the epoch. */
int64_t uwmp_bridge_wall_us(void);

#endif /* UWMP_LCM_BRIDGE_H */
