/* The LCM bridge: conversions both ways, the encoded layout its pre-decode
 * check relies on, and the protocol's rules over memq:// (in process): every
 * request answered once, BAD_REQUEST naming the field, STALE_SCENE, bad
 * messages counted. The planner is a fake: the bridge holds no planning. */
#include <string.h>
#include <time.h>

#include "support/scene_build.h"
#include "support/uwmp_test.h"
#include "bridge.h"
#include "uwmp/rng.h"

#define TOL 0.0 /* conversions copy doubles: exact */

static uwmp_bridge_t bridge; /* large: static */
static lcm_t *lcm;
static uwmp_lcm_trajectory_t_subscription_t *traj_sub;
static uwmp_lcm_planner_status_t_subscription_t *status_sub;
static uwmp_scene_t scene, back;
static uwmp_request_t req, req_back;
static uwmp_trajectory_t canned;
static uwmp_lcm_waypoint_t waypoints[UWMP_MAX_PLANES];
static uint8_t buf[UWMP_BRIDGE_TX_BYTES + 2000000];
static uwmp_lcm_box_t boxes[UWMP_MAX_SCENE_BOXES];
static int32_t *rows[UWMP_MAX_SCENE_CUBES];

/* ---- the fake planner ---------------------------------------------------- */
static uwmp_scene_t planner_scene; /* what a planner keeps: the bridge's active scene */
static void (*during_set_scene)(const uwmp_scene_t *s); /* called inside set_scene, when set */
static int scenes_set, plans;
static uwmp_err_t scene_result = UWMP_OK;
static uwmp_request_t planned;
static bool planned_with_joints;

static uwmp_err_t fake_set_scene(void *ctx, const uwmp_scene_t *s, uwmp_fault_t *fault)
{
    (void)ctx;
    scenes_set++;
    if (during_set_scene)
        during_set_scene(s);
    if (scene_result != UWMP_OK) {
        fault->err = scene_result;
        snprintf(fault->field, sizeof fault->field, "workspace");
        fault->index = -1;
        snprintf(fault->message, sizeof fault->message, "too many obstacle cubes");
    } else {
        test_copy_scene(&planner_scene, s);
    }
    return scene_result;
}

static const uwmp_trajectory_t *fake_plan(void *ctx, uwmp_request_t *r, const double *joints)
{
    (void)ctx;
    plans++;
    planned = *r;
    planned_with_joints = joints != NULL;
    return &canned;
}

/* ---- what the bridge publishes --------------------------------------------- */
typedef struct {
    int count;
    int64_t request_id;
    int32_t scene_id;
    int8_t status;
    char message[256];
    int32_t num_waypoints;
    uwmp_lcm_waypoint_t first;
    int64_t utime;
} replies_t;
static replies_t replies;
static uwmp_lcm_planner_status_t last_status;
static int statuses;

static void on_traj(const lcm_recv_buf_t *rb, const char *ch, const uwmp_lcm_trajectory_t *m, void *u)
{
    (void)rb;
    (void)ch;
    (void)u;
    replies.count++;
    replies.request_id = m->request_id;
    replies.scene_id = m->scene_id;
    replies.status = m->status;
    snprintf(replies.message, sizeof replies.message, "%s", m->message);
    replies.num_waypoints = m->num_waypoints;
    replies.utime = m->utime;
    if (m->num_waypoints)
        replies.first = m->waypoints[0];
}

static void on_status(const lcm_recv_buf_t *rb, const char *ch, const uwmp_lcm_planner_status_t *m,
                      void *u)
{
    (void)rb;
    (void)ch;
    (void)u;
    last_status = *m;
    statuses++;
}

/* Everything published so far, through the receive side and the planner side. */
static void pump(void)
{
    uwmp_bridge_poll(&bridge);
}

static void table_scene(uwmp_scene_t *s)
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

static void table_request(uwmp_request_t *r)
{
    uwmp_request_default(r);
    r->start_mm[0] = 405, r->start_mm[1] = -295, r->start_mm[2] = 605;
    r->goal_mm[0] = 255, r->goal_mm[1] = -795, r->goal_mm[2] = 155;
    r->seed = 7;
    r->deadline_us = 40000;
}

static int encode_scene(const uwmp_scene_t *s, int32_t id)
{
    uwmp_lcm_scene_t m;
    uwmp_bridge_scene_to_msg(s, id, 123, boxes, rows, &m);
    const int n = uwmp_lcm_scene_t_encode(buf, 0, (int)sizeof buf, &m);
    assert_true(n > 0);
    assert_int_equal(n, uwmp_lcm_scene_t_encoded_size(&m));
    return n;
}

static void publish_scene(const uwmp_scene_t *s, int32_t id)
{
    const int n = encode_scene(s, id);
    lcm_publish(lcm, bridge.channel[UWMP_CH_SCENE], buf, (unsigned)n);
    pump();
}

static void publish_request_msg(const uwmp_lcm_plan_request_t *m)
{
    const int n = uwmp_lcm_plan_request_t_encode(buf, 0, (int)sizeof buf, m);
    assert_true(n > 0);
    lcm_publish(lcm, bridge.channel[UWMP_CH_PLAN_REQUEST], buf, (unsigned)n);
    pump();
}

static void publish_request(const uwmp_request_t *r, int64_t id, int32_t scene_id)
{
    uwmp_lcm_plan_request_t m;
    const uwmp_bridge_ids_t ids = {1, id, scene_id};
    uwmp_bridge_request_to_msg(r, &ids, &m);
    publish_request_msg(&m);
}

static int setup(void **state)
{
    (void)state;
    lcm = lcm_create("memq://");
    assert_non_null(lcm);
    static uint8_t reply_buf[UWMP_BRIDGE_TX_BYTES]; /* a planner's idle storage */
    const uwmp_bridge_planner_t p = {fake_set_scene, fake_plan, NULL,
                                     &planner_scene, reply_buf, sizeof reply_buf};
    assert_int_equal(uwmp_bridge_init(&bridge, lcm, "T_", 25000, &p), 0);
    traj_sub = uwmp_lcm_trajectory_t_subscribe(lcm, bridge.channel[UWMP_CH_TRAJECTORY], on_traj, NULL);
    status_sub = uwmp_lcm_planner_status_t_subscribe(lcm, bridge.channel[UWMP_CH_STATUS], on_status,
                                                     NULL);
    uwmp_lcm_trajectory_t_subscription_set_queue_capacity(traj_sub, 2 * UWMP_BRIDGE_QUEUE_CAPACITY);
    uwmp_lcm_planner_status_t_subscription_set_queue_capacity(status_sub,
                                                              4 * UWMP_BRIDGE_QUEUE_CAPACITY);
    memset(&replies, 0, sizeof replies);
    scenes_set = plans = statuses = 0;
    during_set_scene = NULL;
    scene_result = UWMP_OK;
    memset(&canned, 0, sizeof canned);
    canned.status = UWMP_STATUS_OK;
    canned.num_waypoints = 3;
    for (int i = 0; i < 3; i++) {
        canned.waypoint[i].cube[1] = -30 - i;
        canned.waypoint[i].tip_mm[2] = 600.5 - i;
        canned.waypoint[i].joints_rad[6] = 0.125 * i;
        canned.waypoint[i].evaluation = 1.5;
        canned.waypoint[i].time_s = 0.25 * i; /* issue 16: the timed motion */
        canned.waypoint[i].joint_velocities_rad_s[4] = -0.5 * i;
        canned.waypoint[i].base_force_n[1] = 2.0 + i;
        canned.waypoint[i].base_moment_nm[2] = -1.0 - i;
    }
    canned.plan_us = 4321;
    canned.generations_total = 99;
    canned.fallbacks = 2;
    table_scene(&scene);
    table_request(&req);
    return 0;
}

static int teardown(void **state)
{
    (void)state;
    uwmp_lcm_trajectory_t_unsubscribe(lcm, traj_sub);
    uwmp_lcm_planner_status_t_unsubscribe(lcm, status_sub);
    uwmp_bridge_fini(&bridge);
    lcm_destroy(lcm);
    return 0;
}

/* ---- conversions -------------------------------------------------------------- */

static void test_channels(void **state)
{
    (void)state;
    char ch[UWMP_BRIDGE_MAX_CHANNEL];
    assert_int_equal(uwmp_bridge_channel_name(ch, sizeof ch, "UWMP_", UWMP_CH_PLAN_REQUEST), 0);
    assert_string_equal(ch, "UWMP_PLAN_REQUEST");
    assert_int_equal(uwmp_bridge_channel_name(ch, sizeof ch, "", UWMP_CH_STATUS), 0);
    assert_string_equal(ch, "STATUS");
    assert_int_equal(uwmp_bridge_channel_name(ch, sizeof ch, "A.*", UWMP_CH_STATUS), -1); /* a regex */
    char longp[80];
    memset(longp, 'A', sizeof longp - 1);
    longp[sizeof longp - 1] = '\0';
    assert_int_equal(uwmp_bridge_channel_name(ch, sizeof ch, longp, UWMP_CH_STATUS), -1);
}

/* The pre-decode check reads counts at fixed offsets: hold them to the encoder. */
static void test_scene_layout(void **state)
{
    (void)state;
    for (int nb = 0; nb <= 2; nb++)
        for (int nc = 0; nc <= 3; nc += 3) {
            scene.num_boxes = nb;
            scene.num_cubes = nc;
            const int n = encode_scene(&scene, 5);
            assert_int_equal(n, 8 + 156 + 48 * nb + 12 * nc);
            assert_int_equal(uwmp_bridge_scene_precheck(buf, (size_t)n, NULL), UWMP_OK);
        }
    const int n = encode_scene(&scene, 5); /* 2 boxes, 3 cubes (the loop's last) */
    uwmp_fault_t f;
    assert_int_equal(uwmp_bridge_scene_precheck(buf, (size_t)n - 1, &f), UWMP_ERR_BAD_ARG);
    assert_string_equal(f.field, "cubes");
    /* num_boxes over the capacity, in the bytes: refused before decode. */
    buf[156] = 0, buf[157] = 0, buf[158] = 0x04, buf[159] = 0x01; /* 1025 */
    assert_int_equal(uwmp_bridge_scene_precheck(buf, (size_t)n, &f), UWMP_ERR_CAPACITY);
    assert_string_equal(f.field, "num_boxes");
    buf[156] = 0xff; /* negative */
    assert_int_equal(uwmp_bridge_scene_precheck(buf, (size_t)n, &f), UWMP_ERR_RANGE);
    buf[0] ^= 1; /* fingerprint */
    assert_int_equal(uwmp_bridge_scene_precheck(buf, (size_t)n, &f), UWMP_ERR_BAD_ARG);
    assert_string_equal(f.field, "scene_t");
    /* num_cubes over the capacity */
    scene.num_boxes = 1;
    scene.num_cubes = 0;
    const int m = encode_scene(&scene, 5);
    const int at = 156 + 4 + 48;
    buf[at] = 0x7f;
    assert_int_equal(uwmp_bridge_scene_precheck(buf, (size_t)m, &f), UWMP_ERR_CAPACITY);
    assert_string_equal(f.field, "num_cubes");
}

static void test_scene_round_trip(void **state)
{
    (void)state;
    const int n = encode_scene(&scene, 42);
    int32_t id = -1;
    uwmp_fault_t f;
    assert_int_equal(uwmp_bridge_scene_decode(buf, (size_t)n, &back, &id, &f), UWMP_OK);
    assert_int_equal(id, 42);
    assert_double_equal(back.cube_mm, scene.cube_mm, TOL);
    assert_memory_equal(back.bounds_min_mm, scene.bounds_min_mm, sizeof scene.bounds_min_mm);
    assert_memory_equal(back.bounds_max_mm, scene.bounds_max_mm, sizeof scene.bounds_max_mm);
    assert_memory_equal(back.base_pose, scene.base_pose, sizeof scene.base_pose);
    assert_memory_equal(back.current_mps, scene.current_mps, sizeof scene.current_mps);
    assert_double_equal(back.fluid_density, scene.fluid_density, TOL);
    assert_int_equal(back.num_boxes, 2);
    assert_memory_equal(back.boxes, scene.boxes, 2 * sizeof scene.boxes[0]);
    assert_int_equal(back.num_cubes, 3);
    assert_memory_equal(back.cubes, scene.cubes, 3 * sizeof scene.cubes[0]);
}

static void test_request_round_trip(void **state)
{
    (void)state;
    req.has_start_joints = true;
    for (int j = 0; j < 7; j++)
        req.start_joints[j] = 0.1 * j;
    req.seed = 0xfedcba9876543210ULL; /* all 64 bits survive the int64 on the wire */
    req.settings.population = 80;
    req.settings.k[2] = 0.5;
    req.settings.link_clearance_min_mm = 37.25;
    uwmp_lcm_plan_request_t m;
    const uwmp_bridge_ids_t ids = {77, 1234567890123LL, 9};
    uwmp_bridge_request_to_msg(&req, &ids, &m);
    const int n = uwmp_lcm_plan_request_t_encode(buf, 0, (int)sizeof buf, &m);
    uwmp_bridge_ids_t got;
    bool have;
    uwmp_fault_t f;
    assert_int_equal(uwmp_bridge_request_decode(buf, (size_t)n, 25000, &req_back, &got, &have, &f),
                     UWMP_OK);
    assert_true(have);
    assert_int_equal(got.request_id, 1234567890123LL);
    assert_int_equal(got.scene_id, 9);
    assert_int_equal(got.utime, 77);
    assert_memory_equal(req_back.start_mm, req.start_mm, sizeof req.start_mm);
    assert_memory_equal(req_back.goal_rpy, req.goal_rpy, sizeof req.goal_rpy);
    assert_true(req_back.has_start_joints);
    assert_memory_equal(req_back.start_joints, req.start_joints, sizeof req.start_joints);
    assert_true(req_back.seed == req.seed);
    assert_int_equal(req_back.deadline_us, 40000);
    assert_int_equal(req_back.settings.population, 80);
    assert_double_equal(req_back.settings.k[2], 0.5, TOL);
    assert_double_equal(req_back.settings.k[0], UWMP_DEFAULT_K, TOL);
    assert_double_equal(req_back.settings.link_clearance_min_mm, 37.25, TOL);
}

/* link_clearance_min_mm: 0 is the default (10 mm), a negative value asks for
 * exactly 0 (contact only); over 100, NaN or -inf is refused naming the field. */
static void test_request_link_clearance(void **state)
{
    (void)state;
    uwmp_lcm_plan_request_t m;
    uwmp_fault_t f;
    const uwmp_bridge_ids_t ids = {1, 2, 3};
    uwmp_bridge_request_to_msg(&req, &ids, &m);
    m.link_clearance_min_mm = 0.0;
    assert_int_equal(uwmp_bridge_request_from_msg(&m, 25000, &req_back, &f), UWMP_OK);
    assert_double_equal(req_back.settings.link_clearance_min_mm, UWMP_DEFAULT_LINK_CLEARANCE_MIN_MM,
                        TOL);
    static const double negative[] = {-1.0, -0.001, -1e300};
    for (size_t i = 0; i < sizeof negative / sizeof negative[0]; i++) {
        m.link_clearance_min_mm = negative[i];
        assert_int_equal(uwmp_bridge_request_from_msg(&m, 25000, &req_back, &f), UWMP_OK);
        assert_double_equal(req_back.settings.link_clearance_min_mm, 0.0, TOL);
    }
    m.link_clearance_min_mm = UWMP_MAX_LINK_CLEARANCE_MM;
    assert_int_equal(uwmp_bridge_request_from_msg(&m, 25000, &req_back, &f), UWMP_OK);
    assert_double_equal(req_back.settings.link_clearance_min_mm, UWMP_MAX_LINK_CLEARANCE_MM, TOL);
    m.link_clearance_min_mm = 100.5;
    assert_int_equal(uwmp_bridge_request_from_msg(&m, 25000, &req_back, &f), UWMP_ERR_RANGE);
    assert_string_equal(f.field, "link_clearance_min_mm");
    m.link_clearance_min_mm = NAN;
    assert_int_equal(uwmp_bridge_request_from_msg(&m, 25000, &req_back, &f), UWMP_ERR_NOT_FINITE);
    assert_string_equal(f.field, "link_clearance_min_mm");
    m.link_clearance_min_mm = -INFINITY;
    assert_int_equal(uwmp_bridge_request_from_msg(&m, 25000, &req_back, &f), UWMP_ERR_NOT_FINITE);
    assert_string_equal(f.field, "link_clearance_min_mm");
    /* A core 0 goes on the wire as a negative value and comes back 0. */
    req.settings.link_clearance_min_mm = 0.0;
    uwmp_bridge_request_to_msg(&req, &ids, &m);
    assert_true(m.link_clearance_min_mm < 0.0);
    const int n = uwmp_lcm_plan_request_t_encode(buf, 0, (int)sizeof buf, &m);
    uwmp_bridge_ids_t got;
    bool have;
    assert_int_equal(uwmp_bridge_request_decode(buf, (size_t)n, 25000, &req_back, &got, &have, &f),
                     UWMP_OK);
    assert_double_equal(req_back.settings.link_clearance_min_mm, 0.0, TOL);
    /* ... and reaches the planner as 0 through the daemon's path. */
    publish_scene(&scene, 4);
    publish_request(&req, 9001, 4);
    assert_int_equal(replies.status, UWMP_LCM_TRAJECTORY_T_OK);
    assert_int_equal(plans, 1);
    assert_double_equal(planned.settings.link_clearance_min_mm, 0.0, TOL);
}

/* protocol.md: a zero setting means "use the default"; alpha and k as a whole. */
static void test_request_zero_means_default(void **state)
{
    (void)state;
    uwmp_lcm_plan_request_t m;
    memset(&m, 0, sizeof m);
    m.start_mm[2] = 600;
    m.goal_mm[2] = 200;
    m.alpha[1] = 2.0; /* one weight given: all three are taken as given */
    uwmp_fault_t f;
    assert_int_equal(uwmp_bridge_request_from_msg(&m, 25000, &req_back, &f), UWMP_OK);
    assert_int_equal(req_back.deadline_us, 25000);
    assert_int_equal(req_back.settings.population, UWMP_DEFAULT_POPULATION);
    assert_int_equal(req_back.settings.generations, UWMP_DEFAULT_GENERATIONS);
    assert_double_equal(req_back.settings.crossover_p, UWMP_DEFAULT_CROSSOVER_P, TOL);
    assert_double_equal(req_back.settings.mutation_p, UWMP_DEFAULT_MUTATION_P, TOL);
    assert_int_equal(req_back.settings.theta3_samples, UWMP_DEFAULT_THETA3_SAMPLES);
    assert_double_equal(req_back.settings.clearance_min_mm, UWMP_DEFAULT_CLEARANCE_MIN_MM, TOL);
    assert_double_equal(req_back.settings.link_clearance_min_mm, UWMP_DEFAULT_LINK_CLEARANCE_MIN_MM,
                        TOL);
    assert_double_equal(req_back.settings.max_joint_step_rad, UWMP_DEFAULT_MAX_JOINT_STEP_RAD, TOL);
    assert_double_equal(req_back.settings.k[1], UWMP_DEFAULT_K, TOL);
    assert_double_equal(req_back.settings.alpha[0], 0.0, TOL);
    assert_double_equal(req_back.settings.alpha[1], 2.0, TOL);
    assert_false(req_back.has_start_joints);
    assert_true(req_back.seed == 0);
}

static void test_trajectory_round_trip(void **state)
{
    (void)state;
    snprintf(canned.message, sizeof canned.message, "%s", "");
    uwmp_lcm_trajectory_t m, d;
    const uwmp_bridge_ids_t ids = {1, 55, 3};
    uwmp_bridge_trajectory_to_msg(&canned, &ids, 999, waypoints, &m);
    const int n = uwmp_lcm_trajectory_t_encode(buf, 0, (int)sizeof buf, &m);
    assert_true(n > 0 && (size_t)n <= UWMP_BRIDGE_TX_BYTES);
    assert_int_equal(uwmp_lcm_trajectory_t_decode(buf, 0, n, &d), n);
    assert_int_equal(d.request_id, 55);
    assert_int_equal(d.scene_id, 3);
    assert_int_equal(d.utime, 999);
    assert_int_equal(d.status, UWMP_LCM_TRAJECTORY_T_OK);
    assert_string_equal(d.message, "");
    assert_int_equal(d.num_waypoints, 3);
    assert_int_equal(d.waypoints[2].cube[1], -32);
    assert_double_equal(d.waypoints[2].tip_mm[2], 598.5, TOL);
    assert_double_equal(d.waypoints[2].joints[6], 0.25, TOL);
    assert_double_equal(d.waypoints[1].evaluation, 1.5, TOL);
    assert_double_equal(d.waypoints[2].time_s, 0.5, TOL);
    assert_double_equal(d.waypoints[2].joint_velocities_rad_s[4], -1.0, TOL);
    assert_double_equal(d.waypoints[2].base_force_n[1], 4.0, TOL);
    assert_double_equal(d.waypoints[2].base_moment_nm[2], -3.0, TOL);
    assert_int_equal(d.plan_us, 4321);
    assert_int_equal(d.generations_total, 99);
    assert_int_equal(d.fallbacks, 2);
    uwmp_lcm_trajectory_t_decode_cleanup(&d);
    /* The largest reply fits the bridge's transmit buffer. */
    canned.num_waypoints = UWMP_MAX_PLANES;
    memset(canned.message, 'x', sizeof canned.message - 1);
    canned.message[sizeof canned.message - 1] = '\0';
    uwmp_bridge_trajectory_to_msg(&canned, &ids, 999, waypoints, &m);
    assert_true((size_t)uwmp_lcm_trajectory_t_encoded_size(&m) <= UWMP_BRIDGE_TX_BYTES);
}

/* The bridge's replies are encoded waypoint by waypoint
 * (uwmp_bridge_trajectory_encode): the bytes of the generated encoder's,
 * at every count from none to the largest, and the same failure when the
 * buffer is short. */
static void test_trajectory_encode_is_the_generated_one(void **state)
{
    (void)state;
    static uint8_t a[UWMP_BRIDGE_TX_BYTES], b[UWMP_BRIDGE_TX_BYTES];
    static const int32_t counts[] = {0, 1, 3, 17, UWMP_MAX_PLANES};
    const uwmp_bridge_ids_t ids = {7, -3, 12};
    uwmp_rng_t rng;
    uwmp_rng_seed(&rng, 13);
    for (size_t c = 0; c < sizeof counts / sizeof counts[0]; c++) {
        memset(&canned, 0, sizeof canned);
        canned.status = c % 2 ? UWMP_STATUS_DEADLINE : UWMP_STATUS_OK;
        snprintf(canned.message, sizeof canned.message, "count %d", (int)counts[c]);
        canned.num_waypoints = counts[c];
        canned.plan_us = 1234 + (int64_t)c;
        canned.generations_total = 5 * (int64_t)c;
        canned.fallbacks = (int32_t)c;
        for (int32_t i = 0; i < counts[c]; i++) {
            uwmp_waypoint_t *w = &canned.waypoint[i];
            uint8_t *bytes = (uint8_t *)w; /* every field random, padding too */
            for (size_t k = 0; k < sizeof *w; k++)
                bytes[k] = (uint8_t)uwmp_rng_next(&rng);
        }
        uwmp_lcm_trajectory_t m;
        uwmp_bridge_trajectory_to_msg(&canned, &ids, 4242, waypoints, &m);
        const int na = uwmp_lcm_trajectory_t_encode(a, 0, (int)sizeof a, &m);
        const int nb = uwmp_bridge_trajectory_encode(&canned, &ids, 4242, b, (int)sizeof b);
        assert_true(na > 0);
        assert_int_equal(nb, na);
        assert_memory_equal(a, b, (size_t)na);
        assert_true(uwmp_bridge_trajectory_encode(&canned, &ids, 4242, b, na - 1) < 0);
    }
}

static void test_joint_state_and_status_round_trip(void **state)
{
    (void)state;
    uwmp_lcm_joint_state_t js = {.utime = 5, .joints = {0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6}}, jd;
    int n = uwmp_lcm_joint_state_t_encode(buf, 0, (int)sizeof buf, &js);
    uwmp_fault_t f;
    assert_int_equal(uwmp_bridge_joint_state_decode(buf, (size_t)n, &jd, &f), UWMP_OK);
    assert_memory_equal(jd.joints, js.joints, sizeof js.joints);
    js.joints[3] = NAN;
    n = uwmp_lcm_joint_state_t_encode(buf, 0, (int)sizeof buf, &js);
    assert_int_equal(uwmp_bridge_joint_state_decode(buf, (size_t)n, &jd, &f), UWMP_ERR_NOT_FINITE);
    assert_string_equal(f.field, "joints");
    assert_int_equal(f.index, 3);
    /* Status: published by the bridge, decoded here. */
    assert_int_equal(uwmp_bridge_publish_status(&bridge), 0);
    pump();
    assert_int_equal(statuses, 1);
    assert_int_equal(last_status.state, UWMP_LCM_PLANNER_STATUS_T_NO_SCENE);
    assert_int_equal(last_status.scene_id, -1);
    assert_int_equal(last_status.last_request_id, -1);
}

/* ---- the rules, over memq -------------------------------------------------------- */

static void test_request_gets_its_trajectory(void **state)
{
    (void)state;
    publish_scene(&scene, 4);
    assert_int_equal(scenes_set, 1);
    req.deadline_us = 0; /* the daemon's default */
    publish_request(&req, 1001, 4);
    assert_int_equal(plans, 1);
    assert_int_equal(replies.count, 1);
    assert_int_equal(replies.request_id, 1001);
    assert_int_equal(replies.scene_id, 4);
    assert_int_equal(replies.status, UWMP_LCM_TRAJECTORY_T_OK);
    assert_int_equal(replies.num_waypoints, 3);
    assert_double_equal(replies.first.tip_mm[2], 600.5, TOL);
    assert_true(planned.deadline_us > 0 && planned.deadline_us <= 25000); /* less what it queued */
    assert_true(planned.seed == 7);
    assert_false(planned_with_joints);
    assert_int_equal(last_status.state, UWMP_LCM_PLANNER_STATUS_T_IDLE);
    assert_int_equal(last_status.replies_ok, 1);
    assert_int_equal(last_status.requests, 1);
    assert_int_equal(last_status.last_request_id, 1001);
    assert_int_equal(last_status.last_plan_us, 4321);
    /* A fresh joint state is offered to the planner. */
    uwmp_lcm_joint_state_t js = {.utime = 5, .joints = {0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6}};
    const int n = uwmp_lcm_joint_state_t_encode(buf, 0, (int)sizeof buf, &js);
    lcm_publish(lcm, bridge.channel[UWMP_CH_JOINT_STATE], buf, (unsigned)n);
    pump();
    publish_request(&req, 1002, 4);
    assert_true(planned_with_joints);
    assert_int_equal(replies.count, 2);
}

static void test_stale_scene(void **state)
{
    (void)state;
    publish_request(&req, 1, 0); /* before any scene */
    assert_int_equal(replies.count, 1);
    assert_int_equal(replies.status, UWMP_LCM_TRAJECTORY_T_STALE_SCENE);
    assert_non_null(strstr(replies.message, "no scene"));
    assert_int_equal(last_status.state, UWMP_LCM_PLANNER_STATUS_T_NO_SCENE);
    publish_scene(&scene, 7);
    publish_request(&req, 2, 6); /* an older scene */
    assert_int_equal(replies.status, UWMP_LCM_TRAJECTORY_T_STALE_SCENE);
    assert_non_null(strstr(replies.message, "scene_id 6"));
    publish_request(&req, 3, 7);
    assert_int_equal(replies.status, UWMP_LCM_TRAJECTORY_T_OK);
    /* A lower id replaces the scene too (a restarted controller). */
    publish_scene(&scene, 1);
    publish_request(&req, 4, 7);
    assert_int_equal(replies.status, UWMP_LCM_TRAJECTORY_T_STALE_SCENE);
    publish_request(&req, 5, 1);
    assert_int_equal(replies.status, UWMP_LCM_TRAJECTORY_T_OK);
    assert_int_equal(plans, 2);
    assert_int_equal(replies.count, 5);
    assert_int_equal(last_status.bad_messages, 0);
    assert_int_equal(last_status.replies_failed, 3);
}

/* Each rule of the request: BAD_REQUEST, the message starts with the field. */
static void expect_bad_request(const char *field)
{
    static int64_t id = 100;
    const int before = replies.count;
    publish_request(&req, ++id, 4);
    assert_int_equal(replies.count, before + 1);
    assert_int_equal(replies.request_id, id);
    assert_int_equal(replies.status, UWMP_LCM_TRAJECTORY_T_BAD_REQUEST);
    if (strncmp(replies.message, field, strlen(field)))
        fail_msg("expected a message naming %s, got '%s'", field, replies.message);
    table_request(&req);
}

static void test_bad_requests(void **state)
{
    (void)state;
    publish_scene(&scene, 4);
    req.start_mm[1] = NAN;
    expect_bad_request("start_mm");
    req.goal_mm[0] = 1500;
    expect_bad_request("goal_mm");
    req.start_rpy[2] = INFINITY;
    expect_bad_request("start_rpy");
    req.goal_rpy[0] = 100;
    expect_bad_request("goal_rpy");
    req.has_start_joints = true;
    req.start_joints[4] = NAN;
    expect_bad_request("start_joints");
    req.deadline_us = -5;
    expect_bad_request("deadline_us");
    req.deadline_us = UWMP_MAX_DEADLINE_US + 1;
    expect_bad_request("deadline_us");
    req.settings.population = UWMP_MAX_POPULATION + 1;
    expect_bad_request("population");
    req.settings.population = -3;
    expect_bad_request("population");
    req.settings.generations = -1;
    expect_bad_request("generations");
    req.settings.crossover_p = 1.5;
    expect_bad_request("crossover_p");
    req.settings.mutation_p = NAN;
    expect_bad_request("mutation_p");
    req.settings.alpha[2] = -1;
    expect_bad_request("alpha");
    req.settings.fitness_stop = -1;
    expect_bad_request("fitness_stop");
    req.settings.theta3_samples = UWMP_MAX_THETA3_SAMPLES + 1;
    expect_bad_request("theta3_samples");
    req.settings.k[0] = NAN;
    expect_bad_request("k");
    req.settings.clearance_min_mm = -2;
    expect_bad_request("clearance_min_mm");
    req.settings.link_clearance_min_mm = 100.5;
    expect_bad_request("link_clearance_min_mm");
    req.settings.link_clearance_min_mm = NAN;
    expect_bad_request("link_clearance_min_mm");
    req.settings.max_joint_step_rad = 10;
    expect_bad_request("max_joint_step_rad");
    assert_int_equal(plans, 0);
    assert_int_equal(last_status.bad_messages, 20);
    assert_int_equal(last_status.replies_failed, 20);
}

/* Nonsense is BAD_REQUEST even before any scene (protocol: it never reaches
 * the planner and is counted); a sound request then is STALE_SCENE. */
static void test_bad_request_before_scene(void **state)
{
    (void)state;
    req.settings.k[1] = NAN;
    publish_request(&req, 1, 0);
    assert_int_equal(replies.status, UWMP_LCM_TRAJECTORY_T_BAD_REQUEST);
    assert_int_equal(strncmp(replies.message, "k:", 2), 0);
    table_request(&req);
    req.goal_mm[0] = 1e6; /* outside any bounds, but there is no scene to say so */
    publish_request(&req, 2, 0);
    assert_int_equal(replies.status, UWMP_LCM_TRAJECTORY_T_STALE_SCENE);
    assert_int_equal(last_status.bad_messages, 1);
}

static void expect_scene_rejected(const char *field)
{
    static int32_t id = 50;
    uwmp_bridge_stats_t before, after;
    uwmp_bridge_stats(&bridge, &before);
    publish_scene(&scene, ++id);
    uwmp_bridge_stats(&bridge, &after);
    assert_int_equal(after.bad_messages, before.bad_messages + 1);
    assert_false(after.have_scene);
    assert_int_equal(after.state, UWMP_LCM_PLANNER_STATUS_T_NO_SCENE);
    publish_request(&req, 7000 + id, id);
    assert_int_equal(replies.status, UWMP_LCM_TRAJECTORY_T_STALE_SCENE);
    if (!strstr(replies.message, field))
        fail_msg("expected the reply to name %s, got '%s'", field, replies.message);
    table_scene(&scene);
}

static void test_bad_scenes(void **state)
{
    (void)state;
    scene.boxes[1].min_mm[2] = 400;
    expect_scene_rejected("boxes[1]");
    scene.boxes[0].max_mm[0] = NAN;
    expect_scene_rejected("boxes[0]");
    scene.cubes[2][1] = 5000;
    expect_scene_rejected("cubes[2]");
    scene.cube_mm = 0;
    expect_scene_rejected("cube_mm");
    scene.bounds_min_mm[1] = NAN;
    expect_scene_rejected("bounds_min_mm");
    scene.bounds_max_mm[2] = -2000;
    expect_scene_rejected("bounds_max_mm");
    scene.base_pose[4] = INFINITY;
    expect_scene_rejected("base_pose");
    scene.current_mps[1] = NAN;
    expect_scene_rejected("current_mps");
    scene.fluid_density = 0;
    expect_scene_rejected("fluid_density");
    scene_result = UWMP_ERR_CAPACITY;
    expect_scene_rejected("workspace");
    scene_result = UWMP_OK;
    assert_int_equal(plans, 0);
    /* A good scene after them is taken. */
    publish_scene(&scene, 90);
    publish_request(&req, 9090, 90);
    assert_int_equal(replies.status, UWMP_LCM_TRAJECTORY_T_OK);
}

static void test_garbage_is_counted(void **state)
{
    (void)state;
    publish_scene(&scene, 4);
    static const uint8_t junk[] = "\x00\x01garbage bytes that are no message at all";
    for (int c = 0; c < UWMP_CH_COUNT_; c++)
        if (c == UWMP_CH_SCENE || c == UWMP_CH_PLAN_REQUEST || c == UWMP_CH_JOINT_STATE) {
            lcm_publish(lcm, bridge.channel[c], junk, sizeof junk);
            lcm_publish(lcm, bridge.channel[c], junk, 0);
        }
    pump();
    uwmp_bridge_stats_t st;
    uwmp_bridge_stats(&bridge, &st);
    assert_int_equal(st.bad_messages, 6);
    assert_int_equal(replies.count, 0); /* not requests: nobody to answer */
    assert_true(st.have_scene);         /* bytes that are not a scene leave it alone */
    /* Bytes without a request_id are not requests (they cannot be answered):
     * requests = replies_ok + replies_failed + queued holds. */
    assert_int_equal(st.requests, 0);
    assert_int_equal(st.requests, st.replies_ok + st.replies_failed + st.queued);
    /* A truncated plan_request_t still names its request: answered. */
    uwmp_lcm_plan_request_t m;
    const uwmp_bridge_ids_t ids = {1, 31337, 4};
    uwmp_bridge_request_to_msg(&req, &ids, &m);
    const int n = uwmp_lcm_plan_request_t_encode(buf, 0, (int)sizeof buf, &m);
    lcm_publish(lcm, bridge.channel[UWMP_CH_PLAN_REQUEST], buf, (unsigned)n - 9);
    pump();
    assert_int_equal(replies.count, 1);
    assert_int_equal(replies.request_id, 31337);
    assert_int_equal(replies.status, UWMP_LCM_TRAJECTORY_T_BAD_REQUEST);
    assert_non_null(strstr(replies.message, "plan_request_t"));
    /* Still serving. */
    publish_request(&req, 31338, 4);
    assert_int_equal(replies.status, UWMP_LCM_TRAJECTORY_T_OK);
    uwmp_bridge_stats(&bridge, &st);
    assert_int_equal(st.bad_messages, 7);
}

static void test_shutdown_answers_deadline(void **state)
{
    (void)state;
    publish_scene(&scene, 4);
    uwmp_bridge_stop(&bridge);
    publish_request(&req, 5, 4);
    assert_int_equal(plans, 0);
    assert_int_equal(replies.status, UWMP_LCM_TRAJECTORY_T_DEADLINE);
    assert_int_equal(last_status.deadline_misses, 1);
}

/* CLOCK_REALTIME in microseconds since the epoch, truncated. */
static int64_t realtime_us(void)
{
    struct timespec ts;
    assert_int_equal(clock_gettime(CLOCK_REALTIME, &ts), 0);
    return (int64_t)ts.tv_sec * 1000000 + ts.tv_nsec / 1000;
}

/* uwmp_bridge_wall_us is the wall clock in microseconds since the epoch:
 * read between two readings of CLOCK_REALTIME it lies between them; and the
 * utime the bridge stamps on a reply and on its status message is that
 * clock at the time of sending. Fails if the conversion from seconds and
 * nanoseconds is wrong (e.g. the sub-second part subtracted, off by up to
 * 2 s), or a reply carries another clock. */
static void test_wall_clock_and_reply_utime(void **state)
{
    (void)state;
    for (int i = 0; i < 50; i++) {
        const int64_t t0 = realtime_us();
        const int64_t w = uwmp_bridge_wall_us();
        const int64_t t1 = realtime_us();
        if (w < t0 || w > t1)
            fail_msg("wall_us %lld outside the realtime readings [%lld, %lld] around it", (long long)w,
                     (long long)t0, (long long)t1);
        const struct timespec pause = {0, 137000}; /* other sub-second parts */
        nanosleep(&pause, NULL);
    }
    publish_scene(&scene, 4);
    const int64_t t0 = realtime_us();
    publish_request(&req, 2001, 4);
    const int64_t t1 = realtime_us();
    assert_int_equal(replies.count, 1);
    assert_int_equal(replies.request_id, 2001);
    assert_true(replies.utime >= t0 && replies.utime <= t1);
    assert_true(last_status.utime >= t0 && last_status.utime <= t1);
}

/* ---- issue 14: queue, scenes, clocks, faults, settings ------------------------- */

/* Only the receive side: LCM's handlers decode and enqueue, nothing is planned. */
static void receive_only(void)
{
    while (lcm_handle_timeout(lcm, 0) > 0)
        ;
}

static void publish_request_unserved(const uwmp_request_t *r, int64_t id, int32_t scene_id)
{
    uwmp_lcm_plan_request_t m;
    const uwmp_bridge_ids_t ids = {1, id, scene_id};
    uwmp_bridge_request_to_msg(r, &ids, &m);
    const int n = uwmp_lcm_plan_request_t_encode(buf, 0, (int)sizeof buf, &m);
    lcm_publish(lcm, bridge.channel[UWMP_CH_PLAN_REQUEST], buf, (unsigned)n);
    receive_only();
}

static void expect_invariant(void)
{
    uwmp_bridge_stats_t st;
    uwmp_bridge_stats(&bridge, &st);
    if (st.requests != st.replies_ok + st.replies_failed + st.queued)
        fail_msg("requests %lld != ok %lld + failed %lld + queued %lld", (long long)st.requests,
                 (long long)st.replies_ok, (long long)st.replies_failed, (long long)st.queued);
}

/* A queue of UWMP_BRIDGE_QUEUE_CAPACITY: the ones beyond it are answered
 * OVERLOADED at once (before anything is planned) and counted; the queued
 * ones are planned later; the invariant holds throughout. Fails if a
 * request beyond the capacity is queued or dropped, or one within it is
 * refused. */
static void test_full_queue_is_overloaded(void **state)
{
    (void)state;
    publish_scene(&scene, 4);
    const int extra = 5;
    for (int i = 0; i < UWMP_BRIDGE_QUEUE_CAPACITY + extra; i++) {
        publish_request_unserved(&req, 10000 + i, 4);
        if (i % 97 == 0)
            expect_invariant();
    }
    uwmp_bridge_stats_t st;
    uwmp_bridge_stats(&bridge, &st);
    assert_int_equal(st.queued, UWMP_BRIDGE_QUEUE_CAPACITY);
    assert_int_equal(st.overloaded, extra);
    assert_int_equal(replies.count, extra);
    assert_int_equal(replies.status, UWMP_LCM_TRAJECTORY_T_OVERLOADED);
    assert_int_equal(replies.request_id, 10000 + UWMP_BRIDGE_QUEUE_CAPACITY + extra - 1);
    assert_non_null(strstr(replies.message, "queue is full"));
    assert_int_equal(plans, 0);
    expect_invariant();
    pump();
    uwmp_bridge_stats(&bridge, &st);
    assert_int_equal(plans, UWMP_BRIDGE_QUEUE_CAPACITY);
    assert_int_equal(st.queued, 0);
    assert_int_equal(st.requests, UWMP_BRIDGE_QUEUE_CAPACITY + extra);
    assert_int_equal(replies.count, UWMP_BRIDGE_QUEUE_CAPACITY + extra);
    assert_int_equal(last_status.overloaded, extra);
    expect_invariant();
}

/* Scenes that arrive while the planner is busy: the newest wins, the
 * others are counted as superseded, the workspace is built once, and a
 * status is published when it is taken. A request queued before the new
 * scenes is answered against the scene it was made for. */
static void test_newest_scene_wins(void **state)
{
    (void)state;
    publish_scene(&scene, 4);
    const int built = scenes_set;
    publish_request_unserved(&req, 1, 4); /* before the new scenes: for scene 4 */
    for (int32_t id = 5; id <= 8; id++) {
        const int n = encode_scene(&scene, id);
        lcm_publish(lcm, bridge.channel[UWMP_CH_SCENE], buf, (unsigned)n);
    }
    receive_only();
    publish_request_unserved(&req, 2, 8);
    const int st0 = statuses;
    pump();
    uwmp_bridge_stats_t st;
    uwmp_bridge_stats(&bridge, &st);
    assert_int_equal(scenes_set, built + 1);
    assert_int_equal(st.scenes_superseded, 3);
    assert_int_equal(st.scene_id, 8);
    assert_int_equal(plans, 2); /* request 1 on scene 4, request 2 on scene 8 */
    assert_int_equal(replies.status, UWMP_LCM_TRAJECTORY_T_OK);
    assert_true(statuses >= st0 + 3); /* two replies and the scene taken */
    assert_int_equal(last_status.scenes_superseded, 3);
}

/* Scenes that come while the planner side copies the last one (uwmpd's
 * receive and planner threads; bridge.h: the scene buffers): the buffer the
 * planner reads is not written, the newest scene waits in the other one
 * (held) and is the one taken next, and a held scene that a newer one is
 * being decoded over is not taken until that decode ends. */
static uwmp_scene_t scene_a, scene_b, scene_c;
static bool copy_undisturbed;
static int32_t during_first_id, during_count;

static uwmp_bridge_stats_t bridge_stats(void);

static void publish_during_copy(const uwmp_scene_t *s)
{
    during_set_scene = NULL;
    for (int32_t i = 0; i < during_count; i++) {
        const int n = encode_scene(i == during_count - 1 ? &scene_c : &scene_b, during_first_id + i);
        lcm_publish(lcm, bridge.channel[UWMP_CH_SCENE], buf, (unsigned)n);
    }
    receive_only(); /* the receive side decodes them now, while the planner side reads s */
    pthread_mutex_lock(&bridge.lock);
    const bool held = bridge.scene_held && bridge.pending_event == UWMP_SCENE_GOOD;
    pthread_mutex_unlock(&bridge.lock);
    copy_undisturbed = held && test_scene_equal(s, &scene_a);
}

static void take_during_copy(int32_t id, int32_t later, int count)
{
    const int n = encode_scene(&scene_a, id);
    lcm_publish(lcm, bridge.channel[UWMP_CH_SCENE], buf, (unsigned)n);
    receive_only();
    during_first_id = later;
    during_count = count;
    copy_undisturbed = false;
    during_set_scene = publish_during_copy;
    assert_int_equal(uwmp_bridge_serve(&bridge, 0), 1); /* takes A; B (and C) come meanwhile */
    assert_true(copy_undisturbed);
    assert_true(test_scene_equal(&planner_scene, &scene_a));
    assert_int_equal(bridge_stats().scene_id, id);
}

static uwmp_bridge_stats_t bridge_stats(void)
{
    uwmp_bridge_stats_t st;
    uwmp_bridge_stats(&bridge, &st);
    return st;
}

static void *serve_once(void *arg)
{
    (void)arg;
    uwmp_bridge_serve(&bridge, 0);
    return NULL;
}

static void test_scene_during_copy(void **state)
{
    (void)state;
    table_scene(&scene_a);
    test_copy_scene(&scene_b, &scene_a);
    scene_b.boxes[0].min_mm[0] += 5.0;
    scene_b.boxes[0].max_mm[0] += 5.0;
    test_copy_scene(&scene_c, &scene_a);
    scene_c.num_boxes = 1;
    scene_c.num_cubes = 2;
    const uwmp_bridge_stats_t st0 = bridge_stats();

    take_during_copy(20, 21, 2); /* B 21 and C 22 while A 20 is copied */
    assert_int_equal(uwmp_bridge_serve(&bridge, 0), 1);
    assert_true(test_scene_equal(&planner_scene, &scene_c));
    uwmp_bridge_stats_t st = bridge_stats();
    assert_int_equal(st.scene_id, 22);
    assert_int_equal(st.scenes, st0.scenes + 2);
    assert_int_equal(st.scenes_superseded, st0.scenes_superseded + 1); /* B */
    assert_int_equal(scenes_set, 2);
    publish_scene(&scene_b, 23); /* the buffers after a held one was swapped in */
    assert_true(test_scene_equal(&planner_scene, &scene_b));
    assert_int_equal(bridge_stats().scene_id, 23);

    take_during_copy(24, 25, 1); /* C 25 held */
    pthread_mutex_lock(&bridge.lock);
    bridge.scene_decoding = true; /* as if a newer scene were being decoded over C */
    pthread_mutex_unlock(&bridge.lock);
    pthread_t th;
    assert_int_equal(pthread_create(&th, NULL, serve_once, NULL), 0);
    const struct timespec pause = {0, 20000000};
    nanosleep(&pause, NULL);
    pthread_mutex_lock(&bridge.lock);
    const bool waited = bridge.pending_event == UWMP_SCENE_GOOD && bridge.scene_held;
    bridge.scene_decoding = false;
    pthread_cond_broadcast(&bridge.work);
    pthread_mutex_unlock(&bridge.lock);
    assert_int_equal(pthread_join(th, NULL), 0);
    assert_true(waited);
    assert_true(test_scene_equal(&planner_scene, &scene_c));
    assert_int_equal(bridge_stats().scene_id, 25);
    publish_request(&req, 1, 25);
    assert_int_equal(replies.status, UWMP_LCM_TRAJECTORY_T_OK);
}

/* The injected wall clock: it steps by an hour either way between LCM's
 * receipt and the bridge's; deadlines, queue waits and the joint state's
 * age run on the monotonic clock, so nothing changes: OK, planned from
 * the fresh joint state with (nearly) the whole deadline, no deadline miss. */
static int64_t wall_offset_us;
static int64_t stepped_wall_us(void *ctx)
{
    (void)ctx;
    return uwmp_bridge_wall_us() + wall_offset_us;
}

static void test_wall_clock_step_changes_no_status(void **state)
{
    (void)state;
    bridge.clock.wall_us = stepped_wall_us;
    publish_scene(&scene, 4);
    const int64_t steps[] = {0, 3600000000LL, -3600000000LL, 1500000, -1500000};
    for (int i = 0; i < 5; i++) {
        wall_offset_us = 0;
        uwmp_lcm_joint_state_t js = {.utime = 5, .joints = {0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6}};
        const int n = uwmp_lcm_joint_state_t_encode(buf, 0, (int)sizeof buf, &js);
        wall_offset_us = steps[i];
        lcm_publish(lcm, bridge.channel[UWMP_CH_JOINT_STATE], buf, (unsigned)n);
        publish_request(&req, 500 + i, 4);
        if (replies.status != UWMP_LCM_TRAJECTORY_T_OK)
            fail_msg("wall clock stepped %lld us: status %d '%s'", (long long)steps[i], replies.status,
                     replies.message);
        assert_true(planned_with_joints);
        if (planned.deadline_us < req.deadline_us - 20000)
            fail_msg("wall clock stepped %lld us: planned with %lld of %lld us", (long long)steps[i],
                     (long long)planned.deadline_us, (long long)req.deadline_us);
    }
    uwmp_bridge_stats_t st;
    uwmp_bridge_stats(&bridge, &st);
    assert_int_equal(st.deadline_misses, 0);
    assert_int_equal(st.replies_ok, 5);
    wall_offset_us = 0;
    /* The conversion itself, at its edges. */
    assert_int_equal(uwmp_bridge_recv_to_mono_ns(1000, 1500, 7000000), 7000000 - 500000);
    assert_int_equal(uwmp_bridge_recv_to_mono_ns(2000, 1500, 7000000), 7000000); /* backwards step */
    assert_int_equal(uwmp_bridge_recv_to_mono_ns(0, UWMP_BRIDGE_LCM_HOLD_MAX_US + 1, 7000000), 7000000);
}

/* A reply that cannot be published shows as FAULT (in the counters and in
 * the status, which still goes out), and the next good reply clears it. */
static int failing_publish(lcm_t *l, const char *channel, const void *data, unsigned size)
{
    if (strstr(channel, "TRAJECTORY"))
        return -1;
    return lcm_publish(l, channel, data, size);
}

static void test_failed_publish_shows_fault(void **state)
{
    (void)state;
    publish_scene(&scene, 4);
    bridge.publish = failing_publish;
    publish_request(&req, 77, 4);
    assert_int_equal(replies.count, 0);
    uwmp_bridge_stats_t st;
    uwmp_bridge_stats(&bridge, &st);
    assert_int_equal(st.state, UWMP_LCM_PLANNER_STATUS_T_FAULT);
    assert_int_equal(last_status.state, UWMP_LCM_PLANNER_STATUS_T_FAULT);
    assert_int_equal(st.replies_ok, 1); /* it was answered, the answer was lost */
    bridge.publish = lcm_publish;
    publish_request(&req, 78, 4);
    assert_int_equal(replies.count, 1);
    assert_int_equal(last_status.state, UWMP_LCM_PLANNER_STATUS_T_IDLE);
}

/* The error counter is a rate: 100 errors over 100 s never trip a limit of
 * 100 per 10 s; 101 within 10 s do. */
static void test_error_rate_is_a_window(void **state)
{
    (void)state;
    uwmp_bridge_error_rate_t r;
    uwmp_bridge_error_rate_init(&r, 10000000000LL, 100);
    int64_t t = 5000000000LL;
    for (int i = 0; i < 1000; i++, t += 1000000000LL) /* one a second for 1000 s */
        assert_false(uwmp_bridge_error_rate_exceeded(&r, t));
    bool tripped = false;
    for (int i = 0; i < 101; i++, t += 10000000LL) /* then 101 in 1 s */
        tripped = uwmp_bridge_error_rate_exceeded(&r, t);
    assert_true(tripped);
    uwmp_bridge_error_rate_init(&r, 10000000000LL, 100);
    for (int i = 0; i < 100; i++)
        assert_false(uwmp_bridge_error_rate_exceeded(&r, t + i));
    assert_true(uwmp_bridge_error_rate_exceeded(&r, t + 100));
}

/* The daemon's settings (uwmpd --settings) are what a zero on the wire
 * means, and the settings the wire lacks; a bad one is refused naming it. */
static void test_defaults_from_settings(void **state)
{
    (void)state;
    uwmp_settings_t d;
    uwmp_settings_default(&d);
    d.clearance_min_mm = 77.0;
    d.drag_model = UWMP_DRAG_MORISON;
    d.link_clearance_min_mm = 0.0;
    uwmp_ga_options_paper(&d.ga);
    uwmp_fault_t f;
    assert_int_equal(uwmp_bridge_set_defaults(&bridge, &d, &f), UWMP_OK);
    publish_scene(&scene, 4);
    req.settings.clearance_min_mm = 0.0;       /* 0 on the wire: the daemon's */
    req.settings.link_clearance_min_mm = 25.0; /* given: the request's */
    publish_request(&req, 90, 4);
    assert_int_equal(replies.status, UWMP_LCM_TRAJECTORY_T_OK);
    assert_double_equal(planned.settings.clearance_min_mm, 77.0, 0.0);
    assert_double_equal(planned.settings.link_clearance_min_mm, 25.0, 0.0);
    assert_int_equal(planned.settings.drag_model, UWMP_DRAG_MORISON);
    assert_false(planned.settings.ga.elitism);
    d.theta3_samples = UWMP_MAX_THETA3_SAMPLES + 1;
    assert_int_not_equal(uwmp_bridge_set_defaults(&bridge, &d, &f), UWMP_OK);
    assert_string_equal(f.field, "theta3_samples");
}

/* A deadline above the daemon's maximum is refused naming deadline_us. */
static void test_deadline_over_the_maximum(void **state)
{
    (void)state;
    publish_scene(&scene, 4);
    req.deadline_us = bridge.max_deadline_us + 1;
    publish_request(&req, 91, 4);
    assert_int_equal(replies.status, UWMP_LCM_TRAJECTORY_T_BAD_REQUEST);
    assert_int_equal(strncmp(replies.message, "deadline_us:", 12), 0);
    assert_int_equal(plans, 0);
    req.deadline_us = bridge.max_deadline_us;
    publish_request(&req, 92, 4);
    assert_int_equal(replies.status, UWMP_LCM_TRAJECTORY_T_OK);
}

/* The bridge keeps no reply storage of its own: init refuses a planner
 * without the scene copy or a large enough reply buffer, before it
 * touches anything. */
static void test_init_needs_planner_storage(void **state)
{
    (void)state;
    static uwmp_bridge_t other;
    static uint8_t buf[UWMP_BRIDGE_TX_BYTES];
    uwmp_bridge_planner_t p = {fake_set_scene, fake_plan, NULL, &planner_scene, buf, sizeof buf - 1};
    assert_int_equal(uwmp_bridge_init(&other, lcm, "U_", 25000, &p), -1); /* one byte short */
    p.reply_bytes = sizeof buf;
    p.reply_buf = NULL;
    assert_int_equal(uwmp_bridge_init(&other, lcm, "U_", 25000, &p), -1);
    p.reply_buf = buf;
    p.scene = NULL;
    assert_int_equal(uwmp_bridge_init(&other, lcm, "U_", 25000, &p), -1);
}

int main(void)
{
#define T(f) cmocka_unit_test_setup_teardown(f, setup, teardown)
    const struct CMUnitTest tests[] = {
        T(test_channels),
        T(test_init_needs_planner_storage),
        T(test_scene_layout),
        T(test_scene_round_trip),
        T(test_request_round_trip),
        T(test_request_zero_means_default),
        T(test_request_link_clearance),
        T(test_trajectory_round_trip),
        T(test_trajectory_encode_is_the_generated_one),
        T(test_joint_state_and_status_round_trip),
        T(test_request_gets_its_trajectory),
        T(test_stale_scene),
        T(test_bad_requests),
        T(test_bad_request_before_scene),
        T(test_bad_scenes),
        T(test_garbage_is_counted),
        T(test_shutdown_answers_deadline),
        T(test_wall_clock_and_reply_utime),
        T(test_full_queue_is_overloaded),
        T(test_newest_scene_wins),
        T(test_scene_during_copy),
        T(test_wall_clock_step_changes_no_status),
        T(test_failed_publish_shows_fault),
        T(test_error_rate_is_a_window),
        T(test_defaults_from_settings),
        T(test_deadline_over_the_maximum),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
