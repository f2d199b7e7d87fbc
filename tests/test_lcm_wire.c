/* Wire edge cases of every message the daemon decodes (scene_t,
 * plan_request_t, joint_state_t), through the bridge's API (bridge.h) and
 * through its endpoint over memq:// (in process, no network): encoded
 * messages with trailing bytes, one byte short and one byte long, truncated
 * at every length; every array count at its capacity and one past it; every
 * numeric field at its range limits and just past them; NaN and infinities.
 * Each bad message must be rejected naming the field, counted in
 * bad_messages, never reach the planner, and leave what the bridge's rules
 * (docs/daemon.md) say it leaves: bytes that are not a scene_t (wrong
 * length, fingerprint, counts) keep the current scene (the mutant
 * "bridge.c:170" of issue 17 dropped it on trailing bytes); a scene_t that
 * decodes but does not validate removes it (departure 3: requests are then
 * STALE_SCENE naming the field); a bad joint state keeps the last good
 * one. The replies the daemon encodes (trajectory_t at
 * MAX_WAYPOINTS, planner_status_t) must decode to exactly their datagram.
 *
 * Ranges are those of the code that defines them (src/core/scene.c,
 * src/core/request.c, uwmp_bridge_joint_state_decode), written out here as
 * numbers so that a changed limit fails a test instead of moving with it.
 * The planner is a fake that records what reaches it: the bridge holds no
 * planning (tests/test_lcm_bridge.c does the same). */
#include <float.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "support/scene_build.h"
#include "support/uwmp_test.h"
#include "bridge.h"

#define PI 3.14159265358979323846

static uwmp_bridge_t bridge; /* large: static */
static lcm_t *lcm;
static uwmp_lcm_trajectory_t_subscription_t *traj_sub;
static uwmp_lcm_planner_status_t_subscription_t *status_sub;
static char *log_buf;
static size_t log_size;

/* Wire storage: one past every capacity, so that over-capacity messages can
 * be encoded by the generated encoder itself. */
static uint8_t buf[4u << 20];
static uint8_t buf2[4u << 20];
static uwmp_lcm_box_t wire_boxes[UWMP_MAX_SCENE_BOXES + 1];
static int32_t wire_cubes[UWMP_MAX_SCENE_CUBES + 1][3];
static int32_t *wire_rows[UWMP_MAX_SCENE_CUBES + 1];

/* Where num_boxes is in an encoded scene_t (LCM: big-endian, in field
 * order): fingerprint 8, utime 8, scene_id 4, cube_mm 8, bounds 48,
 * base_pose 48, current_mps 24, fluid_density 8; then boxes of 48 bytes,
 * num_cubes, cubes of 12. */
#define NB_AT 156

static uwmp_scene_t good, scratch; /* the current scene as the test published it; decode target */
#define GOOD_ID 10
/* The deadline of the test's requests: generous, so that a slow run
 * (valgrind, sanitizers, a loaded machine) cannot make one wait past it in
 * the queue; the planner is a fake and takes no time. */
#define REQUEST_DEADLINE_US 10000000

/* ---- the fake planner: records what reaches it -------------------------------- */
static uwmp_scene_t planner_scene; /* the last scene given to set_scene */
static int scenes_set, plans, plan_scene_mismatch;
static uwmp_request_t planned;
static bool planned_with_joints;
static double planned_joints[7];
static uwmp_trajectory_t canned;

static bool scene_same(const uwmp_scene_t *a, const uwmp_scene_t *b)
{
    return !memcmp(&a->cube_mm, &b->cube_mm, sizeof a->cube_mm) &&
           !memcmp(a->bounds_min_mm, b->bounds_min_mm, sizeof a->bounds_min_mm) &&
           !memcmp(a->bounds_max_mm, b->bounds_max_mm, sizeof a->bounds_max_mm) &&
           !memcmp(a->base_pose, b->base_pose, sizeof a->base_pose) &&
           !memcmp(a->current_mps, b->current_mps, sizeof a->current_mps) &&
           !memcmp(&a->fluid_density, &b->fluid_density, sizeof a->fluid_density) &&
           a->num_boxes == b->num_boxes && a->num_cubes == b->num_cubes &&
           !memcmp(a->boxes, b->boxes, (size_t)a->num_boxes * sizeof a->boxes[0]) &&
           !memcmp(a->cubes, b->cubes, (size_t)a->num_cubes * sizeof a->cubes[0]);
}

static uwmp_err_t fake_set_scene(void *ctx, const uwmp_scene_t *s, uwmp_fault_t *fault)
{
    (void)ctx;
    (void)fault;
    scenes_set++;
    test_copy_scene(&planner_scene, s);
    return UWMP_OK;
}

static const uwmp_trajectory_t *fake_plan(void *ctx, uwmp_request_t *r, const double *joints)
{
    (void)ctx;
    plans++;
    planned = *r;
    planned_with_joints = joints != NULL;
    if (joints)
        memcpy(planned_joints, joints, sizeof planned_joints);
    /* The bridge plans against its own copy of the scene: it must be the one
     * the planner was last given, not a bad scene's leftovers. */
    if (!scene_same(&(*bridge.active), &planner_scene))
        plan_scene_mismatch++;
    return &canned;
}

/* ---- what the bridge publishes ----------------------------------------------- */
static struct {
    int count;
    int64_t request_id;
    int32_t scene_id;
    int8_t status;
    char message[256];
    int32_t num_waypoints;
    int64_t datagram, decoded; /* bytes received, bytes the generated decoder used */
} reply;
static uwmp_lcm_planner_status_t last_status;
static int64_t status_datagram, status_decoded;

static void on_traj(const lcm_recv_buf_t *rb, const char *ch, const uwmp_lcm_trajectory_t *m, void *u)
{
    (void)ch;
    (void)u;
    reply.count++;
    reply.request_id = m->request_id;
    reply.scene_id = m->scene_id;
    reply.status = m->status;
    snprintf(reply.message, sizeof reply.message, "%s", m->message);
    reply.num_waypoints = m->num_waypoints;
    reply.datagram = rb->data_size;
    reply.decoded = uwmp_lcm_trajectory_t_encoded_size(m);
}

static void on_status(const lcm_recv_buf_t *rb, const char *ch, const uwmp_lcm_planner_status_t *m,
                      void *u)
{
    (void)ch;
    (void)u;
    last_status = *m;
    status_datagram = rb->data_size;
    status_decoded = uwmp_lcm_planner_status_t_encoded_size(m);
}

static void pump(void)
{
    uwmp_bridge_poll(&bridge);
}

static void publish(uwmp_channel_t c, const void *data, size_t n)
{
    assert_int_equal(lcm_publish(lcm, bridge.channel[c], data, (unsigned)n), 0);
    pump();
}

static uwmp_bridge_stats_t stats(void)
{
    uwmp_bridge_stats_t s;
    uwmp_bridge_stats(&bridge, &s);
    return s;
}

/* The log from offset mark on contains needle. */
static bool log_has(size_t mark, const char *needle)
{
    fflush(bridge.log);
    return log_size >= mark && strstr(log_buf + mark, needle) != NULL;
}

static size_t log_mark(void)
{
    fflush(bridge.log);
    return log_size;
}

/* An exact-size heap copy, so that a read past the end is a sanitizer or
 * valgrind error, not a read of the next bytes of buf. */
static uint8_t *exact_copy(const uint8_t *p, size_t n)
{
    uint8_t *q = malloc(n ? n : 1);
    assert_non_null(q);
    memcpy(q, p, n);
    return q;
}

/* ---- scenes ---------------------------------------------------------------------- */

static void base_scene(uwmp_scene_t *s)
{
    uwmp_scene_default(s);
    for (int a = 0; a < 3; a++) {
        s->bounds_min_mm[a] = -1000;
        s->bounds_max_mm[a] = 1000;
    }
    s->base_pose[5] = 0.25;
    s->current_mps[0] = 0.3;
    s->num_boxes = 2;
    s->boxes[0] = (uwmp_box_t){{330, -480, 440}, {370, -450, 460}};
    s->boxes[1] = (uwmp_box_t){{280, -650, 290}, {320, -620, 310}};
    s->num_cubes = 3;
    for (int i = 0; i < 3; i++)
        for (int a = 0; a < 3; a++)
            s->cubes[i][a] = 10 * i - a;
}

/* Core scene -> message on the wire storage (counts may then be changed). */
static void scene_msg(const uwmp_scene_t *s, int32_t id, uwmp_lcm_scene_t *m)
{
    for (int32_t i = 0; i < s->num_cubes; i++)
        memcpy(wire_cubes[i], s->cubes[i], sizeof wire_cubes[i]);
    for (int32_t i = 0; i <= UWMP_MAX_SCENE_CUBES; i++)
        wire_rows[i] = wire_cubes[i];
    uwmp_bridge_scene_to_msg(s, id, 123, wire_boxes, wire_rows, m);
    m->cubes = wire_rows;
}

static size_t encode_msg(const uwmp_lcm_scene_t *m, uint8_t *out)
{
    const int n = uwmp_lcm_scene_t_encode(out, 0, (int)sizeof buf, m);
    assert_true(n > 0);
    assert_int_equal(n, uwmp_lcm_scene_t_encoded_size(m));
    return (size_t)n;
}

static size_t encode_scene(const uwmp_scene_t *s, int32_t id, uint8_t *out)
{
    uwmp_lcm_scene_t m;
    scene_msg(s, id, &m);
    return encode_msg(&m, out);
}

/* A request whose start and goal lie inside s (its bounds' centre, and a
 * quarter of the way towards the max corner), for scene_id id. */
static void request_for(const uwmp_scene_t *s, int64_t request_id, int32_t scene_id,
                        uwmp_lcm_plan_request_t *m)
{
    uwmp_request_t r;
    uwmp_request_default(&r);
    for (int a = 0; a < 3; a++) {
        const double lo = s->bounds_min_mm[a], hi = s->bounds_max_mm[a];
        r.start_mm[a] = lo / 2 + hi / 2;
        r.goal_mm[a] = r.start_mm[a] + (hi / 4 - lo / 4);
    }
    r.seed = 7;
    r.deadline_us = REQUEST_DEADLINE_US;
    const uwmp_bridge_ids_t ids = {1, request_id, scene_id};
    uwmp_bridge_request_to_msg(&r, &ids, m);
}

static int64_t next_request_id = 1;

/* Publish a request, expect exactly one reply for it; returns its status. */
static int8_t ask_msg(const uwmp_lcm_plan_request_t *m)
{
    static uint8_t tx[1024]; /* its own: callers hold bytes in buf and buf2 */
    const int n = uwmp_lcm_plan_request_t_encode(tx, 0, (int)sizeof tx, m);
    assert_true(n > 0);
    const int before = reply.count;
    publish(UWMP_CH_PLAN_REQUEST, tx, (size_t)n);
    if (reply.count != before + 1)
        fail_msg("request %lld: %d replies, expected exactly 1", (long long)m->request_id,
                 reply.count - before);
    assert_int_equal(reply.request_id, m->request_id);
    return reply.status;
}

static int8_t ask(const uwmp_scene_t *s, int32_t scene_id)
{
    uwmp_lcm_plan_request_t m;
    request_for(s, next_request_id++, scene_id, &m);
    return ask_msg(&m);
}

/* A request for the scene plans: OK, planned once, against the scene the
 * planner holds, which is want. */
static void expect_plans(const uwmp_scene_t *want, int32_t scene_id)
{
    const int p = plans;
    const int8_t st = ask(want, scene_id);
    if (st != UWMP_LCM_TRAJECTORY_T_OK)
        fail_msg("a request for scene %ld: status %d '%s', expected OK", (long)scene_id, st,
                 reply.message);
    assert_int_equal(plans, p + 1);
    assert_int_equal(plan_scene_mismatch, 0);
    assert_true(scene_same(&planner_scene, want));
    assert_true(scene_same(&(*bridge.active), want));
}

static void publish_good(void)
{
    const size_t n = encode_scene(&good, GOOD_ID, buf);
    publish(UWMP_CH_SCENE, buf, n);
    const uwmp_bridge_stats_t s = stats();
    assert_true(s.have_scene);
    assert_int_equal(s.scene_id, GOOD_ID);
}

/* The scene is taken: counted as a scene, handed to the planner unchanged,
 * current; a request for it plans. */
static void expect_scene_accepted(const uwmp_scene_t *s, int32_t id)
{
    const size_t n = encode_scene(s, id, buf);
    int32_t got = -1;
    uwmp_fault_t f;
    uint8_t *p = exact_copy(buf, n);
    const uwmp_err_t e = uwmp_bridge_scene_decode(p, n, &scratch, &got, &f);
    free(p);
    if (e) {
        char why[256];
        uwmp_bridge_fault_format(&f, why, sizeof why);
        fail_msg("scene %ld rejected: %s", (long)id, why);
    }
    assert_int_equal(got, id);
    const uwmp_bridge_stats_t before = stats();
    const int set = scenes_set;
    publish(UWMP_CH_SCENE, buf, n);
    const uwmp_bridge_stats_t after = stats();
    assert_int_equal(after.bad_messages, before.bad_messages);
    assert_int_equal(after.scenes, before.scenes + 1);
    assert_int_equal(scenes_set, set + 1);
    assert_true(after.have_scene);
    assert_int_equal(after.scene_id, id);
    assert_true(scene_same(&planner_scene, s)); /* bit for bit: no clamping */
    expect_plans(s, id);
}

typedef enum { KEEPS_CURRENT, DROPS_CURRENT } after_bad_t;

/* bytes (n of them) on the scene channel, with the good scene current: the
 * API rejects them naming field (index: the entry, -1 none, -2 any); the
 * endpoint counts one bad message, hands nothing to the planner, logs the
 * field, and then either keeps the good scene (a request for it plans on it
 * unchanged) or, for a scene_t that decoded but does not validate, drops it
 * (docs/daemon.md, "Where the protocol is changed", 3: a request is answered
 * STALE_SCENE naming the field). The good scene is current again after. */
static void expect_scene_bytes_rejected(const uint8_t *bytes, size_t n, const char *field, long index,
                                        after_bad_t after_bad)
{
    /* The endpoint first: what becomes of the current scene. bytes may be
     * buf, which publish_good() reuses: the API check below decodes a copy
     * made now (exact size: a read past the end is a sanitizer error). */
    uwmp_fault_t f;
    int32_t got = -1;
    uint8_t *p = exact_copy(bytes, n);
    const uwmp_err_t e = uwmp_bridge_scene_decode(p, n, &scratch, &got, &f);
    free(p);
    const uwmp_bridge_stats_t before = stats();
    const int set = scenes_set;
    const size_t mark = log_mark();
    publish(UWMP_CH_SCENE, bytes, n);
    const uwmp_bridge_stats_t after = stats();
    assert_int_equal(after.bad_messages, before.bad_messages + 1);
    assert_int_equal(after.scenes, before.scenes);
    assert_int_equal(scenes_set, set);
    char stale[256] = "";
    if (after_bad == KEEPS_CURRENT) {
        if (!after.have_scene || after.scene_id != GOOD_ID)
            fail_msg("%zu bytes that are not a scene_t dropped or replaced the current scene %d (now "
                     "%s, %ld)",
                     n, GOOD_ID, after.have_scene ? "a scene" : "none", (long)after.scene_id);
        expect_plans(&good, GOOD_ID);
    } else {
        assert_false(after.have_scene);
        assert_int_equal(after.state, UWMP_LCM_PLANNER_STATUS_T_NO_SCENE);
        const int p0 = plans;
        assert_int_equal(ask(&good, GOOD_ID), UWMP_LCM_TRAJECTORY_T_STALE_SCENE);
        assert_int_equal(plans, p0);
        snprintf(stale, sizeof stale, "%s", reply.message);
        publish_good();
    }

    /* Then the API: the same bytes, refused naming the field. */
    if (e == UWMP_OK)
        fail_msg("%zu bytes accepted as a scene, expected a rejection naming %s", n, field);
    if (field && strcmp(f.field, field))
        fail_msg("%zu bytes rejected naming '%s' (%s), expected %s", n, f.field, f.message, field);
    if (field && index != -2 && f.index != index)
        fail_msg("%s rejected at index %ld, expected %ld", field, f.index, index);
    char named[300];
    if (!field)
        snprintf(named, sizeof named, "rejected: ");
    else if (f.index >= 0)
        snprintf(named, sizeof named, "rejected: %s[%ld]: ", field, f.index);
    else
        snprintf(named, sizeof named, "rejected: %s: ", field);
    if (!log_has(mark, named))
        fail_msg("the log does not say '%s': %s", named, log_buf + mark);
    if (after_bad == DROPS_CURRENT && !strstr(stale, named + strlen("rejected: ")))
        fail_msg("STALE_SCENE reply '%s' does not name '%s'", stale, named + strlen("rejected: "));
}

/* A core scene with one field changed, encoded and rejected. */
static void expect_scene_rejected(const uwmp_scene_t *s, const char *field, long index,
                                  after_bad_t after_bad)
{
    const size_t n = encode_scene(s, GOOD_ID + 1, buf);
    expect_scene_bytes_rejected(buf, n, field, index, after_bad);
}

/* ---- requests -------------------------------------------------------------------- */

static void table_request(int64_t id, uwmp_lcm_plan_request_t *m)
{
    uwmp_request_t r;
    uwmp_request_default(&r);
    r.start_mm[0] = 405, r.start_mm[1] = -295, r.start_mm[2] = 605;
    r.goal_mm[0] = 255, r.goal_mm[1] = -795, r.goal_mm[2] = 155;
    r.seed = 7;
    r.deadline_us = REQUEST_DEADLINE_US;
    const uwmp_bridge_ids_t ids = {1, id, GOOD_ID};
    uwmp_bridge_request_to_msg(&r, &ids, m);
}

/* The request is planned: one OK reply, the planner called once. */
static void expect_request_ok(const uwmp_lcm_plan_request_t *m, const char *what)
{
    const int p = plans;
    const int64_t bad = stats().bad_messages;
    const int8_t st = ask_msg(m);
    if (st != UWMP_LCM_TRAJECTORY_T_OK)
        fail_msg("%s: status %d '%s', expected OK", what, st, reply.message);
    assert_int_equal(plans, p + 1);
    assert_int_equal(stats().bad_messages, bad);
}

/* The request is refused: one BAD_REQUEST reply whose message starts with
 * the field, counted bad, never planned. */
static void expect_request_bad(const uwmp_lcm_plan_request_t *m, const char *field, const char *what)
{
    const int p = plans;
    const uwmp_bridge_stats_t before = stats();
    const int8_t st = ask_msg(m);
    if (st != UWMP_LCM_TRAJECTORY_T_BAD_REQUEST)
        fail_msg("%s: status %d '%s', expected BAD_REQUEST naming %s", what, st, reply.message, field);
    char prefix[64];
    snprintf(prefix, sizeof prefix, "%s:", field);
    if (strncmp(reply.message, prefix, strlen(prefix)))
        fail_msg("%s: BAD_REQUEST '%s' does not start with '%s'", what, reply.message, prefix);
    assert_int_equal(plans, p);
    const uwmp_bridge_stats_t after = stats();
    assert_int_equal(after.bad_messages, before.bad_messages + 1);
    assert_int_equal(after.requests, before.requests + 1);
    assert_int_equal(after.replies_failed, before.replies_failed + 1);
}

/* ---- fixture -------------------------------------------------------------------- */

static int setup(void **state)
{
    (void)state;
    lcm = lcm_create("memq://");
    assert_non_null(lcm);
    static uint8_t reply_buf[UWMP_BRIDGE_TX_BYTES]; /* a planner's idle storage */
    const uwmp_bridge_planner_t p = {fake_set_scene, fake_plan, NULL,
                                     &planner_scene, reply_buf, sizeof reply_buf};
    assert_int_equal(uwmp_bridge_init(&bridge, lcm, "W_", 25000, &p), 0);
    bridge.max_deadline_us = UWMP_MAX_DEADLINE_US; /* these tests ask with 10 s deadlines */
    bridge.log = open_memstream(&log_buf, &log_size);
    assert_non_null(bridge.log);
    traj_sub = uwmp_lcm_trajectory_t_subscribe(lcm, bridge.channel[UWMP_CH_TRAJECTORY], on_traj, NULL);
    status_sub = uwmp_lcm_planner_status_t_subscribe(lcm, bridge.channel[UWMP_CH_STATUS], on_status,
                                                     NULL);
    memset(&reply, 0, sizeof reply);
    scenes_set = plans = plan_scene_mismatch = 0;
    memset(&canned, 0, sizeof canned);
    canned.status = UWMP_STATUS_OK;
    canned.num_waypoints = 3;
    canned.plan_us = 100;
    base_scene(&good);
    publish_good();
    assert_int_equal(scenes_set, 1);
    return 0;
}

static int teardown(void **state)
{
    (void)state;
    uwmp_lcm_trajectory_t_unsubscribe(lcm, traj_sub);
    uwmp_lcm_planner_status_t_unsubscribe(lcm, status_sub);
    uwmp_bridge_fini(&bridge);
    lcm_destroy(lcm);
    fclose(bridge.log);
    free(log_buf);
    log_buf = NULL;
    return 0;
}

/* ---- scene_t: lengths --------------------------------------------------------------- */

/* Issue 17's mutant "bridge.c:170": a scene with trailing bytes must be
 * refused as not a scene_t and leave the current scene current. Fails if
 * such bytes are accepted, are not counted, reach the planner, or drop or
 * change the current scene (then the request for GOOD_ID is STALE_SCENE or
 * plans against other bytes). */
static void test_scene_trailing_bytes_keep_current(void **state)
{
    (void)state;
    static uwmp_scene_t other; /* a different, valid scene: would it replace the good one? */
    base_scene(&other);
    other.boxes[0].max_mm[0] = 390;
    other.num_cubes = 1;
    const size_t n = encode_scene(&other, GOOD_ID + 1, buf);
    static const size_t extra[] = {1, 7, 8, 48, 12};
    for (size_t i = 0; i < sizeof extra / sizeof extra[0]; i++) {
        memset(buf + n, 0xa5, extra[i]);
        expect_scene_bytes_rejected(buf, n + extra[i], "cubes", -1, KEEPS_CURRENT);
        assert_int_equal(ask(&other, GOOD_ID + 1), UWMP_LCM_TRAJECTORY_T_STALE_SCENE);
    }
    /* Two whole scene_t in one datagram. */
    memcpy(buf + n, buf, n);
    expect_scene_bytes_rejected(buf, 2 * n, "cubes", -1, KEEPS_CURRENT);
    /* The same bytes without the extra ones are a scene. */
    expect_scene_accepted(&other, GOOD_ID + 1);
}

/* Every prefix of an encoded scene_t, 0 bytes to one short of whole, is not
 * a scene_t: rejected, counted once each, never decoded into the current
 * scene. Fails on a crash or sanitizer report (the API gets exact-size heap
 * copies, the endpoint LCM's own copy), an accepted prefix, a prefix not
 * counted, or a dropped or changed current scene. */
static void test_scene_truncated_at_every_length(void **state)
{
    (void)state;
    static uwmp_scene_t other;
    base_scene(&other);
    other.fluid_density = 1000;
    const size_t n = encode_scene(&other, GOOD_ID + 1, buf);
    assert_true(n > NB_AT + 8); /* a header, boxes and cubes to cut into */
    const int64_t bad0 = stats().bad_messages;
    for (size_t len = 0; len < n; len++) {
        publish(UWMP_CH_SCENE, buf, len);
        const uwmp_bridge_stats_t s = stats();
        if (s.bad_messages != bad0 + (int64_t)len + 1)
            fail_msg("%zu of %zu bytes: bad_messages %lld, expected %lld", len, n,
                     (long long)s.bad_messages, (long long)(bad0 + (int64_t)len + 1));
        if (!s.have_scene || s.scene_id != GOOD_ID)
            fail_msg("%zu of %zu bytes dropped or replaced the current scene", len, n);
        expect_plans(&good, GOOD_ID);
        uwmp_fault_t f;
        int32_t id;
        uint8_t *p = exact_copy(buf, len);
        const uwmp_err_t e1 = uwmp_bridge_scene_precheck(p, len, &f);
        const uwmp_err_t e2 = uwmp_bridge_scene_decode(p, len, &scratch, &id, &f);
        free(p);
        assert_int_not_equal(e1, UWMP_OK);
        assert_int_not_equal(e2, UWMP_OK);
    }
    assert_int_equal(scenes_set, 1);
    expect_scene_accepted(&other, GOOD_ID + 1); /* and whole, it is one */
}

/* The largest scene the protocol allows, 1024 boxes and 131072 cubes, is
 * taken whole; one byte short or long it is refused and the current scene
 * stays. Fails if a full-capacity scene is refused or altered, or a
 * one-byte-off one is accepted or drops the current scene. */
static void test_scene_at_capacity_and_one_byte_off(void **state)
{
    (void)state;
    static uwmp_scene_t big;
    base_scene(&big);
    big.num_boxes = UWMP_MAX_SCENE_BOXES;
    for (int32_t i = 0; i < big.num_boxes; i++)
        for (int a = 0; a < 3; a++) {
            big.boxes[i].min_mm[a] = -990 + (i % 97) * 20 + a;
            big.boxes[i].max_mm[a] = big.boxes[i].min_mm[a] + 5;
        }
    big.num_cubes = UWMP_MAX_SCENE_CUBES;
    for (int32_t i = 0; i < big.num_cubes; i++) {
        big.cubes[i][0] = i % 200 - 100;
        big.cubes[i][1] = (i / 200) % 200 - 100;
        big.cubes[i][2] = i / 40000 - 100;
    }
    const size_t n = encode_scene(&big, GOOD_ID + 1, buf);
    assert_int_equal(n, NB_AT + 4 + 48 * (size_t)UWMP_MAX_SCENE_BOXES + 4 +
                            12 * (size_t)UWMP_MAX_SCENE_CUBES);
    expect_scene_bytes_rejected(buf, n - 1, "cubes", -1, KEEPS_CURRENT);
    buf[n] = 0;
    expect_scene_bytes_rejected(buf, n + 1, "cubes", -1, KEEPS_CURRENT);
    expect_scene_accepted(&big, GOOD_ID + 1);
}

/* ---- scene_t: counts -------------------------------------------------------------- */

/* num_boxes and num_cubes: at their capacities (MAX_BOXES 1024, MAX_CUBES
 * 131072) accepted; one past, with every entry really on the wire, refused
 * before decode naming the count; so are negative counts and counts that
 * lie about the bytes that follow. Refused before decode means "not a
 * scene_t" to the bridge: the current scene stays (on_scene). Fails if one
 * past is accepted, is not named, or changes the current scene. */
static void test_scene_counts_at_and_past_capacity(void **state)
{
    (void)state;
    uwmp_lcm_scene_t m;
    static uwmp_scene_t s;

    /* num_boxes */
    base_scene(&s);
    s.num_boxes = UWMP_MAX_SCENE_BOXES;
    for (int32_t i = 0; i < s.num_boxes; i++)
        s.boxes[i] = (uwmp_box_t){{-500.0 + i, 0, 0}, {-499.5 + i, 10, 10}};
    expect_scene_accepted(&s, GOOD_ID + 1);
    publish_good();
    scene_msg(&s, GOOD_ID + 2, &m);
    m.num_boxes = UWMP_MAX_SCENE_BOXES + 1;
    wire_boxes[UWMP_MAX_SCENE_BOXES] = wire_boxes[0];
    size_t n = encode_msg(&m, buf);
    expect_scene_bytes_rejected(buf, n, "num_boxes", -1, KEEPS_CURRENT);

    /* num_cubes */
    base_scene(&s);
    s.num_cubes = UWMP_MAX_SCENE_CUBES;
    for (int32_t i = 0; i < s.num_cubes; i++) {
        s.cubes[i][0] = i % 200 - 100;
        s.cubes[i][1] = (i / 200) % 200 - 100;
        s.cubes[i][2] = i / 40000 - 100;
    }
    expect_scene_accepted(&s, GOOD_ID + 1);
    publish_good();
    scene_msg(&s, GOOD_ID + 2, &m);
    m.num_cubes = UWMP_MAX_SCENE_CUBES + 1;
    memcpy(wire_cubes[UWMP_MAX_SCENE_CUBES], wire_cubes[0], sizeof wire_cubes[0]);
    n = encode_msg(&m, buf);
    expect_scene_bytes_rejected(buf, n, "num_cubes", -1, KEEPS_CURRENT);

    /* Both at once: the first over the capacity is named. */
    m.num_boxes = UWMP_MAX_SCENE_BOXES + 1;
    n = encode_msg(&m, buf);
    expect_scene_bytes_rejected(buf, n, "num_boxes", -1, KEEPS_CURRENT);

    /* Counts that lie, in the bytes of the good scene (2 boxes, 3 cubes):
     * negative, huge, or more or fewer entries than follow. */
    base_scene(&s);
    n = encode_scene(&s, GOOD_ID + 2, buf);
    const size_t nc_at = NB_AT + 4 + 2 * 48;
    const struct {
        size_t at;
        uint32_t value;
        const char *field;
    } lies[] = {
        {NB_AT, 0xffffffffu, "num_boxes"},
        {NB_AT, 0x80000000u, "num_boxes"},
        {NB_AT, 0x7fffffffu, "num_boxes"},
        {NB_AT, 1025, "num_boxes"},
        {nc_at, 0xffffffffu, "num_cubes"},
        {nc_at, 0x80000000u, "num_cubes"},
        {nc_at, 0x7fffffffu, "num_cubes"},
        {nc_at, 131073, "num_cubes"},
        {nc_at, 4, "cubes"},
        {nc_at, 2, "cubes"},
        {nc_at, 0, "cubes"}, /* more or fewer than follow */
        {NB_AT, 3, "boxes"},
        {NB_AT, 1, NULL},
        {NB_AT, 0, NULL}, /* the rest is read at the wrong place */
    };
    for (size_t i = 0; i < sizeof lies / sizeof lies[0]; i++) {
        memcpy(buf2, buf, n);
        uint8_t *p = buf2 + lies[i].at;
        p[0] = (uint8_t)(lies[i].value >> 24), p[1] = (uint8_t)(lies[i].value >> 16);
        p[2] = (uint8_t)(lies[i].value >> 8), p[3] = (uint8_t)lies[i].value;
        expect_scene_bytes_rejected(buf2, n, lies[i].field, -1, KEEPS_CURRENT);
    }
    /* The fingerprint: one bit off. */
    memcpy(buf2, buf, n);
    buf2[7] ^= 0x01;
    expect_scene_bytes_rejected(buf2, n, "scene_t", -1, KEEPS_CURRENT);
    /* Zero of each is a scene. */
    base_scene(&s);
    s.num_boxes = 0;
    s.num_cubes = 0;
    expect_scene_accepted(&s, GOOD_ID + 3);
}

/* ---- scene_t: numbers ------------------------------------------------------------- */

static double up(double v)
{
    return nextafter(v, INFINITY);
}
static double down(double v)
{
    return nextafter(v, -INFINITY);
}

/* Every double of a scene_t: NaN, +inf and -inf are refused naming the
 * field (and the box); a decoded scene_t that does not validate drops the
 * current scene, as docs/daemon.md (departure 3) says. Fails if any
 * non-finite value is accepted, a different field is named, or the
 * documented drop does not happen. */
static void test_scene_non_finite_fields(void **state)
{
    (void)state;
    static const double bad[] = {NAN, INFINITY, -INFINITY};
    static uwmp_scene_t s;
    for (size_t b = 0; b < 3; b++) {
        const double v = bad[b];
        base_scene(&s);
        s.cube_mm = v;
        expect_scene_rejected(&s, "cube_mm", -1, DROPS_CURRENT);
        for (int a = 0; a < 3; a++) {
            base_scene(&s);
            s.bounds_min_mm[a] = v;
            expect_scene_rejected(&s, "bounds_min_mm", -1, DROPS_CURRENT);
            base_scene(&s);
            s.bounds_max_mm[a] = v;
            expect_scene_rejected(&s, "bounds_max_mm", -1, DROPS_CURRENT);
            base_scene(&s);
            s.current_mps[a] = v;
            expect_scene_rejected(&s, "current_mps", -1, DROPS_CURRENT);
            base_scene(&s);
            s.boxes[1].min_mm[a] = v;
            expect_scene_rejected(&s, "boxes", 1, DROPS_CURRENT);
            base_scene(&s);
            s.boxes[0].max_mm[a] = v;
            expect_scene_rejected(&s, "boxes", 0, DROPS_CURRENT);
        }
        for (int i = 0; i < 6; i++) {
            base_scene(&s);
            s.base_pose[i] = v;
            expect_scene_rejected(&s, "base_pose", -1, DROPS_CURRENT);
        }
        base_scene(&s);
        s.fluid_density = v;
        expect_scene_rejected(&s, "fluid_density", -1, DROPS_CURRENT);
    }
}

/* Every numeric field of a scene_t at the limits of its range (accepted,
 * bit for bit) and the next double or integer past them (refused naming the
 * field): cube_mm [0.1, 1e5] (and the grid's 4096 cubes per axis),
 * bounds |v| <= 1e7 with min < max, base_pose |x,y,z| <= 1e7 and
 * |roll,pitch,yaw| <= 4 pi, current_mps |v| <= 100, fluid_density [1, 1e4],
 * boxes |v| <= 1e7 with min <= max, cubes inside the grid (-100..99 for
 * bounds +-1000 and 10 mm cubes); utime and scene_id take any value. Fails
 * if a limit is refused, a value past one is accepted, or another field is
 * named. */
static void test_scene_numeric_limits(void **state)
{
    (void)state;
    static uwmp_scene_t s;
    int32_t id = 100;
    /* A scene of bounds lo..hi, no entries (so that only the frame matters). */
#define FRAME(lo, hi, c)                                            \
    do {                                                            \
        base_scene(&s);                                             \
        s.num_boxes = s.num_cubes = 0;                              \
        s.cube_mm = (c);                                            \
        for (int a_ = 0; a_ < 3; a_++)                              \
            s.bounds_min_mm[a_] = (lo), s.bounds_max_mm[a_] = (hi); \
    } while (0)

    /* cube_mm */
    FRAME(0, 100, 0.1);
    expect_scene_accepted(&s, ++id);
    FRAME(0, 100, down(0.1));
    expect_scene_rejected(&s, "cube_mm", -1, DROPS_CURRENT);
    FRAME(-1000, 1000, 1e5);
    expect_scene_accepted(&s, ++id);
    FRAME(-1000, 1000, up(1e5));
    expect_scene_rejected(&s, "cube_mm", -1, DROPS_CURRENT);
    FRAME(-1000, 1000, 0);
    expect_scene_rejected(&s, "cube_mm", -1, DROPS_CURRENT);
    FRAME(-1000, 1000, -10);
    expect_scene_rejected(&s, "cube_mm", -1, DROPS_CURRENT);
    /* 4096 cubes on an axis fit, 4097 do not (UWMP_MAX_GRID_AXIS) */
    FRAME(0, 40960, 10);
    expect_scene_accepted(&s, ++id);
    FRAME(0, 40970, 10);
    expect_scene_rejected(&s, "cube_mm", -1, DROPS_CURRENT);
    /* bounds */
    FRAME(-1e7, 1e7, 1e5);
    expect_scene_accepted(&s, ++id);
    for (int a = 0; a < 3; a++) {
        FRAME(-1e7, 1e7, 1e5);
        s.bounds_min_mm[a] = down(-1e7);
        expect_scene_rejected(&s, "bounds_min_mm", -1, DROPS_CURRENT);
        FRAME(-1e7, 1e7, 1e5);
        s.bounds_max_mm[a] = up(1e7);
        expect_scene_rejected(&s, "bounds_max_mm", -1, DROPS_CURRENT);
        FRAME(-1000, 1000, 10);
        s.bounds_min_mm[a] = down(1000);
        expect_scene_accepted(&s, ++id); /* min < max by one ulp */
        FRAME(-1000, 1000, 10);
        s.bounds_min_mm[a] = 1000;
        expect_scene_rejected(&s, "bounds_max_mm", -1, DROPS_CURRENT);
    }
    /* base_pose */
    for (int i = 0; i < 6; i++) {
        const double lim = i < 3 ? 1e7 : 4.0 * PI;
        base_scene(&s);
        s.base_pose[i] = lim;
        expect_scene_accepted(&s, ++id);
        base_scene(&s);
        s.base_pose[i] = -lim;
        expect_scene_accepted(&s, ++id);
        base_scene(&s);
        s.base_pose[i] = up(lim);
        expect_scene_rejected(&s, "base_pose", -1, DROPS_CURRENT);
        base_scene(&s);
        s.base_pose[i] = down(-lim);
        expect_scene_rejected(&s, "base_pose", -1, DROPS_CURRENT);
    }
    /* current_mps */
    for (int a = 0; a < 3; a++) {
        base_scene(&s);
        s.current_mps[a] = 100;
        expect_scene_accepted(&s, ++id);
        base_scene(&s);
        s.current_mps[a] = -100;
        expect_scene_accepted(&s, ++id);
        base_scene(&s);
        s.current_mps[a] = up(100);
        expect_scene_rejected(&s, "current_mps", -1, DROPS_CURRENT);
        base_scene(&s);
        s.current_mps[a] = down(-100);
        expect_scene_rejected(&s, "current_mps", -1, DROPS_CURRENT);
    }
    /* fluid_density */
    base_scene(&s);
    s.fluid_density = 1;
    expect_scene_accepted(&s, ++id);
    base_scene(&s);
    s.fluid_density = 1e4;
    expect_scene_accepted(&s, ++id);
    base_scene(&s);
    s.fluid_density = down(1);
    expect_scene_rejected(&s, "fluid_density", -1, DROPS_CURRENT);
    base_scene(&s);
    s.fluid_density = up(1e4);
    expect_scene_rejected(&s, "fluid_density", -1, DROPS_CURRENT);
    base_scene(&s);
    s.fluid_density = 0;
    expect_scene_rejected(&s, "fluid_density", -1, DROPS_CURRENT);
    /* boxes: anywhere within +-1e7 (beyond the bounds marks nothing), min <= max */
    for (int a = 0; a < 3; a++) {
        base_scene(&s);
        s.boxes[1].min_mm[a] = -1e7;
        s.boxes[1].max_mm[a] = 1e7;
        expect_scene_accepted(&s, ++id);
        base_scene(&s);
        s.boxes[1].min_mm[a] = down(-1e7);
        expect_scene_rejected(&s, "boxes", 1, DROPS_CURRENT);
        base_scene(&s);
        s.boxes[0].max_mm[a] = up(1e7);
        expect_scene_rejected(&s, "boxes", 0, DROPS_CURRENT);
        base_scene(&s);
        s.boxes[1].min_mm[a] = s.boxes[1].max_mm[a];
        expect_scene_accepted(&s, ++id); /* flat */
        base_scene(&s);
        s.boxes[1].min_mm[a] = up(s.boxes[1].max_mm[a]);
        expect_scene_rejected(&s, "boxes", 1, DROPS_CURRENT);
    }
    /* cubes: the grid's first and last index on each axis, and one past */
    for (int a = 0; a < 3; a++) {
        base_scene(&s);
        s.cubes[2][a] = -100;
        expect_scene_accepted(&s, ++id);
        base_scene(&s);
        s.cubes[2][a] = 99;
        expect_scene_accepted(&s, ++id);
        base_scene(&s);
        s.cubes[2][a] = -101;
        expect_scene_rejected(&s, "cubes", 2, DROPS_CURRENT);
        base_scene(&s);
        s.cubes[1][a] = 100;
        expect_scene_rejected(&s, "cubes", 1, DROPS_CURRENT);
        base_scene(&s);
        s.cubes[0][a] = INT32_MIN;
        expect_scene_rejected(&s, "cubes", 0, DROPS_CURRENT);
        base_scene(&s);
        s.cubes[0][a] = INT32_MAX;
        expect_scene_rejected(&s, "cubes", 0, DROPS_CURRENT);
    }
    /* utime and scene_id: any value */
    base_scene(&s);
    expect_scene_accepted(&s, INT32_MAX);
    expect_scene_accepted(&s, INT32_MIN);
    uwmp_lcm_scene_t m;
    scene_msg(&s, 5, &m);
    static const int64_t utimes[] = {INT64_MIN, -1, 0, INT64_MAX};
    for (size_t i = 0; i < 4; i++) {
        m.utime = utimes[i];
        const size_t n = encode_msg(&m, buf);
        int32_t got;
        uwmp_fault_t f;
        assert_int_equal(uwmp_bridge_scene_decode(buf, n, &scratch, &got, &f), UWMP_OK);
    }
#undef FRAME
}

/* docs/daemon.md, departure 3: a scene_t that decodes but does not validate
 * removes the current scene; requests, also for the old scene_id, are
 * STALE_SCENE naming the rejected scene and the field, until a good scene
 * comes; the planner keeps whatever it had but is never asked to plan.
 * Fails if the invalid scene is planned on, the reply does not name why,
 * or the next good scene is not taken. */
static void test_invalid_scene_is_never_planned(void **state)
{
    (void)state;
    static uwmp_scene_t s;
    base_scene(&s);
    s.boxes[1].min_mm[2] = 400; /* > max z 310 */
    const size_t n = encode_scene(&s, GOOD_ID + 1, buf);
    publish(UWMP_CH_SCENE, buf, n);
    const int p = plans;
    assert_int_equal(ask(&s, GOOD_ID + 1), UWMP_LCM_TRAJECTORY_T_STALE_SCENE);
    assert_non_null(strstr(reply.message, "scene_id 11) was rejected: boxes[1]: min z (400) > max z "
                                          "(310)"));
    assert_int_equal(ask(&good, GOOD_ID), UWMP_LCM_TRAJECTORY_T_STALE_SCENE);
    assert_int_equal(plans, p);
    assert_int_equal(scenes_set, 1);
    assert_int_equal(uwmp_bridge_publish_status(&bridge), 0);
    pump();
    assert_int_equal(last_status.state, UWMP_LCM_PLANNER_STATUS_T_NO_SCENE);
    assert_int_equal(last_status.scene_id, -1);
    publish_good();
    expect_plans(&good, GOOD_ID);
}

/* ---- plan_request_t ----------------------------------------------------------------- */

/* plan_request_t is fixed-size: every prefix (0 .. one byte short), one
 * byte long, trailing bytes and two requests in one datagram are refused.
 * From 28 bytes on (fingerprint, utime, request_id, scene_id) the request
 * is answered BAD_REQUEST naming plan_request_t with its request_id; below,
 * there is nobody to answer: counted as a bad message only, not as a
 * request (issue 14: requests = replies_ok + replies_failed + queued). Fails on a crash, an accepted or
 * planned malformed request, a missing, extra or misaddressed reply, or a
 * message not counted. */
static void test_request_lengths(void **state)
{
    (void)state;
    uwmp_lcm_plan_request_t m;
    table_request(777, &m);
    const int nn = uwmp_lcm_plan_request_t_encode(buf, 0, (int)sizeof buf, &m);
    assert_true(nn > 28);
    const size_t n = (size_t)nn;
    expect_request_ok(&m, "the whole request");
    const int p = plans;
    for (size_t len = 0; len <= 2 * n; len++) {
        if (len == n)
            continue;
        if (len > n + 8 && len < 2 * n)
            continue; /* one long, 8 trailing, two whole: enough beyond the end */
        memcpy(buf2, buf, n);
        memcpy(buf2 + n, buf, n);
        uwmp_request_t r;
        uwmp_bridge_ids_t ids;
        bool have = true;
        uwmp_fault_t f;
        uint8_t *q = exact_copy(buf2, len);
        const uwmp_err_t e = uwmp_bridge_request_decode(q, len, 25000, &r, &ids, &have, &f);
        free(q);
        assert_int_not_equal(e, UWMP_OK);
        assert_int_equal(have, len >= 28);
        assert_string_equal(f.field, "plan_request_t");
        if (have)
            assert_int_equal(ids.request_id, 777);

        const uwmp_bridge_stats_t before = stats();
        const int replies = reply.count;
        publish(UWMP_CH_PLAN_REQUEST, buf2, len);
        const uwmp_bridge_stats_t after = stats();
        /* requests counts what carries a request_id (it is answered); every one is a bad message. */
        assert_int_equal(after.requests, before.requests + (len >= 28));
        assert_int_equal(after.requests, after.replies_ok + after.replies_failed + after.queued);
        assert_int_equal(after.bad_messages, before.bad_messages + 1);
        if (len >= 28) {
            if (reply.count != replies + 1)
                fail_msg("%zu of %zu bytes: %d replies, expected 1", len, n, reply.count - replies);
            assert_int_equal(reply.request_id, 777);
            assert_int_equal(reply.status, UWMP_LCM_TRAJECTORY_T_BAD_REQUEST);
            assert_int_equal(strncmp(reply.message, "plan_request_t:", 15), 0);
        } else if (reply.count != replies) {
            fail_msg("%zu bytes: answered, but they carry no request_id", len);
        }
    }
    assert_int_equal(plans, p);
    /* Whole, with the fingerprint one bit off: not a plan_request_t, not answered. */
    memcpy(buf2, buf, n);
    buf2[0] ^= 0x80;
    const int replies = reply.count;
    const int64_t bad = stats().bad_messages;
    publish(UWMP_CH_PLAN_REQUEST, buf2, n);
    assert_int_equal(reply.count, replies);
    assert_int_equal(stats().bad_messages, bad + 1);
    expect_request_ok(&m, "the whole request, after all that");
}

typedef struct {
    const char *field;
    size_t at;           /* offset of the double in uwmp_lcm_plan_request_t */
    double lo, hi;       /* accepted */
    double below, above; /* refused (NAN: none on that side) */
    size_t planned_at;   /* offset of the value in uwmp_request_t, or (size_t)-1 */
    double lo_planned;   /* what lo becomes (NAN: lo itself) */
} double_field_t;

#define RQ(f) offsetof(uwmp_lcm_plan_request_t, f)
#define CR(f) offsetof(uwmp_request_t, f)
#define TINY 4.9406564584124654e-324 /* the least positive double */

/* Every double of plan_request_t at both ends of its range (accepted, and
 * reaching the planner as sent, or as its documented default for 0) and
 * the next double past each end (BAD_REQUEST naming the field); NaN, +inf
 * and -inf everywhere (BAD_REQUEST naming the field). Ranges: start_mm and
 * goal_mm inside the scene's bounds (+-1000), start_rpy/goal_rpy and
 * start_joints within +-4 pi, crossover_p/mutation_p (0, 1] (0 = default),
 * alpha, k, fitness_stop [0, 1e9], clearance_min_mm [0, 1e4] (0 = default,
 * no negative-for-zero), link_clearance_min_mm [0, 100] (any finite
 * negative = exactly 0), max_joint_step_rad (0, 2 pi]. Fails if a limit is
 * refused or altered, a value past one is planned, or the reply names
 * another field. */
static void test_request_double_limits(void **state)
{
    (void)state;
    /* The table's macros: clang-format 14 does not settle on one layout for them. */
    /* clang-format off */
    const double_field_t fields[] = { /* not static: up() and down() are calls */
#define XYZ(name, core)                                                                                  \
    {#name, RQ(name[0]), -1000, 1000, down(-1000), up(1000), CR(core[0]), NAN},                          \
    {#name, RQ(name[1]), -1000, 1000, down(-1000), up(1000), CR(core[1]), NAN},                          \
    {#name, RQ(name[2]), -1000, 1000, down(-1000), up(1000), CR(core[2]), NAN}
#define ANG(name, i) {#name, RQ(name[i]), -4.0 * PI, 4.0 * PI, down(-4.0 * PI), up(4.0 * PI), CR(name[i]), NAN}
        XYZ(start_mm, start_mm), XYZ(goal_mm, goal_mm),
        ANG(start_rpy, 0), ANG(start_rpy, 1), ANG(start_rpy, 2),
        ANG(goal_rpy, 0), ANG(goal_rpy, 1), ANG(goal_rpy, 2),
        ANG(start_joints, 0), ANG(start_joints, 1), ANG(start_joints, 2), ANG(start_joints, 3),
        ANG(start_joints, 4), ANG(start_joints, 5), ANG(start_joints, 6),
        {"crossover_p", RQ(crossover_p), TINY, 1, -TINY, up(1), CR(settings.crossover_p), NAN},
        {"mutation_p", RQ(mutation_p), TINY, 1, -TINY, up(1), CR(settings.mutation_p), NAN},
        {"alpha", RQ(alpha[0]), 0, 1e9, -TINY, up(1e9), CR(settings.alpha[0]), NAN},
        {"alpha", RQ(alpha[1]), 0, 1e9, -TINY, up(1e9), CR(settings.alpha[1]), NAN},
        {"alpha", RQ(alpha[2]), 0, 1e9, -TINY, up(1e9), CR(settings.alpha[2]), NAN},
        {"fitness_stop", RQ(fitness_stop), 0, 1e9, -TINY, up(1e9), CR(settings.fitness_stop), NAN},
        {"k", RQ(k[0]), 0, 1e9, -TINY, up(1e9), CR(settings.k[0]), NAN},
        {"k", RQ(k[1]), 0, 1e9, -TINY, up(1e9), CR(settings.k[1]), NAN},
        {"k", RQ(k[2]), 0, 1e9, -TINY, up(1e9), CR(settings.k[2]), NAN},
        {"clearance_min_mm", RQ(clearance_min_mm), TINY, 1e4, -TINY, up(1e4), CR(settings.clearance_min_mm), NAN},
        {"link_clearance_min_mm", RQ(link_clearance_min_mm), -DBL_MAX, 100, NAN, up(100),
         CR(settings.link_clearance_min_mm), 0.0},
        {"max_joint_step_rad", RQ(max_joint_step_rad), TINY, 2.0 * PI, -TINY, up(2.0 * PI),
         CR(settings.max_joint_step_rad), NAN},
#undef XYZ
#undef ANG
    };
    /* clang-format on */
    static const double non_finite[] = {NAN, INFINITY, -INFINITY};
    int64_t id = 5000;
    for (size_t i = 0; i < sizeof fields / sizeof fields[0]; i++) {
        const double_field_t *d = &fields[i];
        const double accepted[2] = {d->lo, d->hi}, refused[2] = {d->below, d->above};
        char what[96];
        for (int e = 0; e < 2; e++) {
            uwmp_lcm_plan_request_t m;
            table_request(++id, &m);
            m.has_start_joints = 1;
            memcpy((char *)&m + d->at, &accepted[e], sizeof(double));
            snprintf(what, sizeof what, "%s = %.17g", d->field, accepted[e]);
            expect_request_ok(&m, what);
            double got;
            memcpy(&got, (const char *)&planned + d->planned_at, sizeof got);
            const double want = e == 0 && !isnan(d->lo_planned) ? d->lo_planned : accepted[e];
            if (memcmp(&got, &want, sizeof got))
                fail_msg("%s reached the planner as %.17g, expected %.17g", what, got, want);
            if (isnan(refused[e]))
                continue;
            table_request(++id, &m);
            m.has_start_joints = 1;
            memcpy((char *)&m + d->at, &refused[e], sizeof(double));
            snprintf(what, sizeof what, "%s = %.17g", d->field, refused[e]);
            expect_request_bad(&m, d->field, what);
        }
        for (int e = 0; e < 3; e++) {
            uwmp_lcm_plan_request_t m;
            table_request(++id, &m);
            m.has_start_joints = 1;
            memcpy((char *)&m + d->at, &non_finite[e], sizeof(double));
            snprintf(what, sizeof what, "%s = %g", d->field, non_finite[e]);
            expect_request_bad(&m, d->field, what);
        }
    }
    /* start_joints count only when has_start_joints is set: then even NaN
     * there is not looked at, and the planner is told there are none. */
    uwmp_lcm_plan_request_t m;
    table_request(++id, &m);
    m.has_start_joints = 0;
    m.start_joints[3] = NAN;
    expect_request_ok(&m, "start_joints NaN without has_start_joints");
    assert_false(planned.has_start_joints);
}

/* Every integer of plan_request_t at its limits and past them:
 * deadline_us 1..60e6 (0 = the daemon's default; UWMP_MAX_DEADLINE_US),
 * population 2..1024, generations 1..100000, theta3_samples 1..720 (0 =
 * default); seed, request_id and utime take any int64 and come back bit
 * for bit. Fails if a limit is refused or altered, a value past one is
 * planned, or another field is named. A deadline of 1 us may run out in
 * the queue: DEADLINE then, never BAD_REQUEST. */
static void test_request_integer_limits(void **state)
{
    (void)state;
    static const struct {
        const char *field;
        size_t at, planned_at;
        int32_t lo, hi, dflt;
    } ints[] = {
        {"population", RQ(population), CR(settings.population), 2, 1024, UWMP_DEFAULT_POPULATION},
        {"generations", RQ(generations), CR(settings.generations), 1, 100000, UWMP_DEFAULT_GENERATIONS},
        {"theta3_samples", RQ(theta3_samples), CR(settings.theta3_samples), 1, 720,
         UWMP_DEFAULT_THETA3_SAMPLES},
    };
    int64_t id = 8000;
    char what[96];
    for (size_t i = 0; i < sizeof ints / sizeof ints[0]; i++) {
        const int32_t ok[] = {ints[i].lo, ints[i].hi, 0},
                      bad[] = {ints[i].lo - 1, ints[i].hi + 1, -1, INT32_MIN, INT32_MAX};
        for (size_t e = 0; e < 3; e++) {
            uwmp_lcm_plan_request_t m;
            table_request(++id, &m);
            memcpy((char *)&m + ints[i].at, &ok[e], sizeof(int32_t));
            snprintf(what, sizeof what, "%s = %ld", ints[i].field, (long)ok[e]);
            expect_request_ok(&m, what);
            int32_t got;
            memcpy(&got, (const char *)&planned + ints[i].planned_at, sizeof got);
            assert_int_equal(got, ok[e] ? ok[e] : ints[i].dflt);
        }
        for (size_t e = 0; e < 5; e++) {
            if (bad[e] == 0)
                continue; /* generations/theta3_samples lo - 1 is the default */
            uwmp_lcm_plan_request_t m;
            table_request(++id, &m);
            memcpy((char *)&m + ints[i].at, &bad[e], sizeof(int32_t));
            snprintf(what, sizeof what, "%s = %ld", ints[i].field, (long)bad[e]);
            expect_request_bad(&m, ints[i].field, what);
        }
    }
    /* deadline_us */
    uwmp_lcm_plan_request_t m;
    table_request(++id, &m);
    m.deadline_us = 60000000;
    expect_request_ok(&m, "deadline_us = 60e6");
    assert_true(planned.deadline_us <= 60000000 && planned.deadline_us > 60000000 - 1000000);
    table_request(++id, &m);
    m.deadline_us = 0;
    expect_request_ok(&m, "deadline_us = 0");
    assert_true(planned.deadline_us <= 25000 &&
                planned.deadline_us > 0); /* the daemon's default, less the queueing */
    table_request(++id, &m);
    m.deadline_us = 1;
    const int8_t st = ask_msg(&m);
    if (st != UWMP_LCM_TRAJECTORY_T_OK && st != UWMP_LCM_TRAJECTORY_T_DEADLINE)
        fail_msg("deadline_us = 1: status %d '%s', expected OK or DEADLINE", st, reply.message);
    static const int32_t bad_deadlines[] = {60000001, -1, INT32_MIN, INT32_MAX};
    for (size_t i = 0; i < 4; i++) {
        table_request(++id, &m);
        m.deadline_us = bad_deadlines[i];
        snprintf(what, sizeof what, "deadline_us = %ld", (long)bad_deadlines[i]);
        expect_request_bad(&m, "deadline_us", what);
    }
    /* seed, request_id, utime: any int64, bit for bit */
    static const int64_t any[] = {INT64_MIN, -1, 0, INT64_MAX};
    for (size_t i = 0; i < 4; i++) {
        table_request(any[i], &m);
        m.seed = any[i];
        m.utime = any[i];
        expect_request_ok(&m, "any int64");
        assert_true(planned.seed == (uint64_t)any[i]);
        assert_true(reply.request_id == any[i]);
        assert_int_equal(reply.scene_id, GOOD_ID);
    }
}

/* ---- joint_state_t ------------------------------------------------------------------ */

static const uwmp_lcm_joint_state_t good_joints = {.utime = 5,
                                                   .joints = {0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7}};

/* A request without start joints gets the last accepted joint state. */
static void expect_planner_joints(const double want[7])
{
    uwmp_lcm_plan_request_t m;
    table_request(next_request_id++, &m);
    m.has_start_joints = 0;
    expect_request_ok(&m, "a request using the last joint state");
    assert_true(planned_with_joints);
    if (memcmp(planned_joints, want, sizeof planned_joints))
        fail_msg("the planner got joints %.17g %.17g ... , not the last good joint state %.17g %.17g "
                 "...",
                 planned_joints[0], planned_joints[1], want[0], want[1]);
}

/* joint_state_t is fixed-size: every prefix, one byte long, trailing bytes,
 * two states in one datagram and a wrong fingerprint are refused naming
 * joint_state_t, counted, and leave the last good joint state the one the
 * planner gets. Fails on a crash, an accepted malformed state, an uncounted
 * one, or a planner given anything but the last good joints. */
static void test_joint_state_lengths(void **state)
{
    (void)state;
    const int nn = uwmp_lcm_joint_state_t_encode(buf, 0, (int)sizeof buf, &good_joints);
    assert_int_equal(nn, 8 + 8 + 7 * 8);
    const size_t n = (size_t)nn;
    publish(UWMP_CH_JOINT_STATE, buf, n);
    assert_int_equal(stats().bad_messages, 0);
    expect_planner_joints(good_joints.joints);
    uwmp_lcm_joint_state_t other = good_joints;
    for (int j = 0; j < 7; j++)
        other.joints[j] = -1.0 - j;
    const size_t n2 = (size_t)uwmp_lcm_joint_state_t_encode(buf2, 0, (int)sizeof buf2, &other);
    memcpy(buf2 + n2, buf2,
           n2); /* another state's bytes: what trailing or truncated bytes would carry */
    for (size_t len = 0; len <= 2 * n; len++) {
        if (len == n)
            continue;
        uwmp_lcm_joint_state_t js;
        uwmp_fault_t f;
        uint8_t *q = exact_copy(buf2, len);
        const uwmp_err_t e = uwmp_bridge_joint_state_decode(q, len, &js, &f);
        free(q);
        assert_int_not_equal(e, UWMP_OK);
        assert_string_equal(f.field, "joint_state_t");
        const int64_t bad = stats().bad_messages;
        publish(UWMP_CH_JOINT_STATE, buf2, len);
        assert_int_equal(stats().bad_messages, bad + 1);
        expect_planner_joints(good_joints.joints);
    }
    memcpy(buf2, buf2 + n2, n2);
    buf2[3] ^= 0x10;
    publish(UWMP_CH_JOINT_STATE, buf2, n2);
    expect_planner_joints(good_joints.joints);
}

/* Each joint of joint_state_t at +-4 pi (accepted, and then the start the
 * planner gets), the next double past (refused naming joints[j]), NaN and
 * +-inf (refused naming joints[j]); utime any int64. Fails if a limit is
 * refused, a value past one or a non-finite one is accepted or reaches the
 * planner, or another joint is named. */
static void test_joint_state_limits(void **state)
{
    (void)state;
    static const double refused[] = {NAN, INFINITY, -INFINITY, 0, 0};
    uwmp_lcm_joint_state_t last = good_joints;
    for (int j = 0; j < 7; j++) {
        const double lim[2] = {4.0 * PI, -4.0 * PI};
        for (int e = 0; e < 2; e++) {
            uwmp_lcm_joint_state_t js = good_joints;
            js.joints[j] = lim[e];
            js.utime = e ? INT64_MIN : INT64_MAX;
            const size_t n = (size_t)uwmp_lcm_joint_state_t_encode(buf, 0, (int)sizeof buf, &js);
            uwmp_lcm_joint_state_t d;
            uwmp_fault_t f;
            assert_int_equal(uwmp_bridge_joint_state_decode(buf, n, &d, &f), UWMP_OK);
            const int64_t bad = stats().bad_messages;
            publish(UWMP_CH_JOINT_STATE, buf, n);
            assert_int_equal(stats().bad_messages, bad);
            last = js;
            expect_planner_joints(last.joints);
        }
        double past[5];
        memcpy(past, refused, sizeof past);
        past[3] = up(4.0 * PI);
        past[4] = down(-4.0 * PI);
        for (int e = 0; e < 5; e++) {
            uwmp_lcm_joint_state_t js = good_joints;
            js.joints[j] = past[e];
            const size_t n = (size_t)uwmp_lcm_joint_state_t_encode(buf, 0, (int)sizeof buf, &js);
            uwmp_lcm_joint_state_t d;
            uwmp_fault_t f;
            assert_int_not_equal(uwmp_bridge_joint_state_decode(buf, n, &d, &f), UWMP_OK);
            assert_string_equal(f.field, "joints");
            assert_int_equal(f.index, j);
            const int64_t bad = stats().bad_messages;
            publish(UWMP_CH_JOINT_STATE, buf, n);
            assert_int_equal(stats().bad_messages, bad + 1);
            expect_planner_joints(last.joints);
        }
    }
}

/* ---- what the daemon encodes -------------------------------------------------------- */

/* trajectory_t at MAX_WAYPOINTS (4096 = UWMP_MAX_PLANES) with the longest
 * message: published whole, and the generated decoder reads exactly the
 * datagram; the bridge never puts more than MAX_WAYPOINTS on the wire (a
 * core trajectory cannot hold more; the bridge clamps what it is given).
 * planner_status_t decodes to exactly its datagram too. Fails if the
 * largest reply is not sent, is cut, or carries trailing bytes. */
static void test_replies_decode_exactly(void **state)
{
    (void)state;
    canned.num_waypoints = UWMP_MAX_PLANES;
    for (int i = 0; i < UWMP_MAX_PLANES; i++)
        canned.waypoint[i].tip_mm[0] = i;
    memset(canned.message, 'x', sizeof canned.message - 1);
    canned.message[sizeof canned.message - 1] = '\0';
    uwmp_lcm_plan_request_t m;
    table_request(4242, &m);
    expect_request_ok(&m, "a reply of MAX_WAYPOINTS");
    assert_int_equal(reply.num_waypoints, UWMP_LCM_TRAJECTORY_T_MAX_WAYPOINTS);
    assert_int_equal((int)strlen(reply.message), (int)sizeof canned.message - 1);
    assert_int_equal(reply.datagram, reply.decoded);
    assert_true(reply.datagram <= (int64_t)UWMP_BRIDGE_TX_BYTES);
    assert_int_equal(status_datagram, status_decoded);
    assert_int_equal(last_status.replies_ok, 1);
    assert_int_equal(last_status.last_request_id, 4242);
    /* Only what goes on the wire is checked here, not the status of such a
     * trajectory (the protocol does not say). */
    canned.num_waypoints = UWMP_MAX_PLANES + 1;
    table_request(4243, &m);
    (void)ask_msg(&m);
    assert_true(reply.num_waypoints <= UWMP_LCM_TRAJECTORY_T_MAX_WAYPOINTS);
    assert_int_equal(reply.datagram, reply.decoded);
}

int main(void)
{
#define T(f) cmocka_unit_test_setup_teardown(f, setup, teardown)
    const struct CMUnitTest tests[] = {
        T(test_scene_trailing_bytes_keep_current),
        T(test_scene_truncated_at_every_length),
        T(test_scene_at_capacity_and_one_byte_off),
        T(test_scene_counts_at_and_past_capacity),
        T(test_scene_non_finite_fields),
        T(test_scene_numeric_limits),
        T(test_invalid_scene_is_never_planned),
        T(test_request_lengths),
        T(test_request_double_limits),
        T(test_request_integer_limits),
        T(test_joint_state_lengths),
        T(test_joint_state_limits),
        T(test_replies_decode_exactly),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
