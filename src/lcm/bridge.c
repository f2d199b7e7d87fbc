/* The LCM bridge (bridge.h): wire <-> core, the protocol's rules, replies. */
#include <limits.h>
#include <math.h>
#include <stdarg.h>
#include <string.h>
#include <time.h>

#include "bridge.h"
#include "uwmp/version.h"

/* The wire and the core must agree on every capacity and on the joints. */
_Static_assert(UWMP_LCM_SCENE_T_MAX_BOXES == UWMP_MAX_SCENE_BOXES, "scene_t.MAX_BOXES != "
                                                                   "UWMP_MAX_SCENE_BOXES");
_Static_assert(UWMP_LCM_SCENE_T_MAX_CUBES == UWMP_MAX_SCENE_CUBES, "scene_t.MAX_CUBES != "
                                                                   "UWMP_MAX_SCENE_CUBES");
_Static_assert(UWMP_LCM_TRAJECTORY_T_MAX_WAYPOINTS == UWMP_MAX_PLANES, "trajectory_t.MAX_WAYPOINTS != "
                                                                       "UWMP_MAX_PLANES");
_Static_assert(UWMP_MAX_JOINTS == 7, "the wire carries 7 joints (protocol.md)");
_Static_assert(UWMP_LCM_TRAJECTORY_T_OK == UWMP_STATUS_OK &&
                   UWMP_LCM_TRAJECTORY_T_BAD_REQUEST == UWMP_STATUS_BAD_REQUEST &&
                   UWMP_LCM_TRAJECTORY_T_STALE_SCENE == UWMP_STATUS_STALE_SCENE &&
                   UWMP_LCM_TRAJECTORY_T_START_BLOCKED == UWMP_STATUS_START_BLOCKED &&
                   UWMP_LCM_TRAJECTORY_T_GOAL_BLOCKED == UWMP_STATUS_GOAL_BLOCKED &&
                   UWMP_LCM_TRAJECTORY_T_UNREACHABLE == UWMP_STATUS_UNREACHABLE &&
                   UWMP_LCM_TRAJECTORY_T_NO_PATH == UWMP_STATUS_NO_PATH &&
                   UWMP_LCM_TRAJECTORY_T_NO_POSTURE == UWMP_STATUS_NO_POSTURE &&
                   UWMP_LCM_TRAJECTORY_T_DEADLINE == UWMP_STATUS_DEADLINE &&
                   UWMP_LCM_TRAJECTORY_T_INTERNAL == UWMP_STATUS_INTERNAL,
               "trajectory_t status constants != uwmp_status_t");
_Static_assert(sizeof(((uwmp_trajectory_t *)0)->message) <= UWMP_BRIDGE_MESSAGE_BYTES, "reply message "
                                                                                       "room");

#define PI 3.14159265358979323846

/* Encoded layout of scene_t (LCM: big-endian, fields in order, nested
 * structs without their own fingerprint): 8 fingerprint, then utime 8,
 * scene_id 4, cube_mm 8, bounds 2 x 24, base_pose 48, current 24,
 * density 8 = offset 156 of num_boxes; boxes of 48 bytes; num_cubes;
 * cubes of 12 bytes. tests/test_lcm_bridge.c checks it against the
 * generated encoder. */
#define SCENE_NUM_BOXES_AT 156
#define SCENE_BOX_BYTES 48
#define SCENE_CUBE_BYTES 12
/* plan_request_t: fingerprint 8, utime 8, request_id 8, scene_id 4. */
#define REQUEST_ID_AT 16
#define REQUEST_SCENE_ID_AT 24

static const char *const suffixes[UWMP_CH_COUNT_] = {
    [UWMP_CH_SCENE] = "SCENE",           [UWMP_CH_PLAN_REQUEST] = "PLAN_REQUEST",
    [UWMP_CH_TRAJECTORY] = "TRAJECTORY", [UWMP_CH_JOINT_STATE] = "JOINT_STATE",
    [UWMP_CH_STATUS] = "STATUS",
};

const char *uwmp_bridge_channel_suffix(uwmp_channel_t ch)
{
    return (unsigned)ch < UWMP_CH_COUNT_ ? suffixes[ch] : "?";
}

int uwmp_bridge_channel_name(char *out, size_t size, const char *prefix, uwmp_channel_t ch)
{
    if (!prefix || (unsigned)ch >= UWMP_CH_COUNT_)
        return -1;
    /* lcm_subscribe takes a regular expression: keep the prefix literal. */
    for (const char *p = prefix; *p; p++)
        if (!((*p >= 'A' && *p <= 'Z') || (*p >= 'a' && *p <= 'z') || (*p >= '0' && *p <= '9') ||
              *p == '_' || *p == '-'))
            return -1;
    const int n = snprintf(out, size, "%s%s", prefix, suffixes[ch]);
    return n > 0 && (size_t)n < size ? 0 : -1;
}

int64_t uwmp_bridge_wall_us(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_REALTIME, &ts);
    return (int64_t)ts.tv_sec * 1000000 + ts.tv_nsec / 1000;
}

#if defined(__GNUC__)
__attribute__((format(printf, 5, 6)))
#endif
static uwmp_err_t
fail(uwmp_fault_t *fault, uwmp_err_t err, const char *field, long index, const char *fmt, ...)
{
    if (fault) {
        fault->err = err;
        snprintf(fault->field, sizeof fault->field, "%s", field);
        fault->index = index;
        va_list ap;
        va_start(ap, fmt);
        vsnprintf(fault->message, sizeof fault->message, fmt, ap);
        va_end(ap);
    }
    return err;
}

void uwmp_bridge_fault_format(const uwmp_fault_t *f, char *buf, size_t size)
{
    if (f->index >= 0)
        snprintf(buf, size, "%s[%ld]: %s", f->field, f->index, f->message);
    else
        snprintf(buf, size, "%s: %s", f->field, f->message);
}

static int32_t get_i32(const uint8_t *p)
{
    return (int32_t)(((uint32_t)p[0] << 24) | ((uint32_t)p[1] << 16) | ((uint32_t)p[2] << 8) | p[3]);
}

static int64_t get_i64(const uint8_t *p)
{
    return (int64_t)(((uint64_t)(uint32_t)get_i32(p) << 32) | (uint32_t)get_i32(p + 4));
}

/* ---- wire names ------------------------------------------------------------ */

static bool any_bad(const double *v, int n)
{
    for (int i = 0; i < n; i++)
        if (!isfinite(v[i]) || fabs(v[i]) > UWMP_MAX_COORD_MM)
            return true;
    return false;
}

/* The core names fields as the problem file does; the reply names them as
 * the message does. */
static void to_wire_names(uwmp_fault_t *f, const uwmp_scene_t *scene)
{
    static const struct {
        const char *core, *wire;
    } names[] = {
        {"box_mm", "boxes"},
        {"cube", "cubes"},
        {"start", "start_mm"},
        {"goal", "goal_mm"},
        {"deadline_ms", "deadline_us"},
    };
    if (!f)
        return;
    if (!strcmp(f->field, "bounds_mm") && scene) {
        const char *w = any_bad(scene->bounds_min_mm, 3) ? "bounds_min_mm" : "bounds_max_mm";
        snprintf(f->field, sizeof f->field, "%s", w);
        return;
    }
    for (size_t i = 0; i < sizeof names / sizeof names[0]; i++)
        if (!strcmp(f->field, names[i].core)) {
            snprintf(f->field, sizeof f->field, "%s", names[i].wire);
            break;
        }
    if (f->err == UWMP_ERR_CAPACITY && f->index < 0) {
        if (!strcmp(f->field, "boxes"))
            snprintf(f->field, sizeof f->field, "num_boxes");
        else if (!strcmp(f->field, "cubes"))
            snprintf(f->field, sizeof f->field, "num_cubes");
    }
}

/* ---- scene ----------------------------------------------------------------------- */

uwmp_err_t uwmp_bridge_scene_precheck(const void *data, size_t size, uwmp_fault_t *fault)
{
    const uint8_t *p = data;
    if (!p || size < 8 || get_i64(p) != __uwmp_lcm_scene_t_get_hash())
        return fail(fault, UWMP_ERR_BAD_ARG, "scene_t", -1,
                    "%zu bytes that are not a scene_t (fingerprint)", size);
    if (size < SCENE_NUM_BOXES_AT + 4)
        return fail(fault, UWMP_ERR_BAD_ARG, "scene_t", -1, "truncated: %zu bytes", size);
    const int32_t nb = get_i32(p + SCENE_NUM_BOXES_AT);
    if (nb < 0 || nb > UWMP_MAX_SCENE_BOXES)
        return fail(fault, nb < 0 ? UWMP_ERR_RANGE : UWMP_ERR_CAPACITY, "num_boxes", -1,
                    "%ld boxes, expected 0..%d (UWMP_MAX_SCENE_BOXES)", (long)nb, UWMP_MAX_SCENE_BOXES);
    const size_t at_cubes = SCENE_NUM_BOXES_AT + 4 + (size_t)nb * SCENE_BOX_BYTES;
    if (size < at_cubes + 4)
        return fail(fault, UWMP_ERR_BAD_ARG, "boxes", -1, "truncated: %zu bytes for %ld boxes", size,
                    (long)nb);
    const int32_t nc = get_i32(p + at_cubes);
    if (nc < 0 || nc > UWMP_MAX_SCENE_CUBES)
        return fail(fault, nc < 0 ? UWMP_ERR_RANGE : UWMP_ERR_CAPACITY, "num_cubes", -1,
                    "%ld cubes, expected 0..%ld (UWMP_MAX_SCENE_CUBES)", (long)nc,
                    (long)UWMP_MAX_SCENE_CUBES);
    const size_t want = at_cubes + 4 + (size_t)nc * SCENE_CUBE_BYTES;
    if (size != want)
        return fail(fault, UWMP_ERR_BAD_ARG, "cubes", -1,
                    "%zu bytes, expected %zu for %ld boxes and %ld cubes", size, want, (long)nb,
                    (long)nc);
    return UWMP_OK;
}

uwmp_err_t uwmp_bridge_scene_from_msg(const uwmp_lcm_scene_t *m, uwmp_scene_t *s, uwmp_fault_t *fault)
{
    if (m->num_boxes < 0 || m->num_boxes > UWMP_MAX_SCENE_BOXES || (m->num_boxes && !m->boxes))
        return fail(fault, UWMP_ERR_CAPACITY, "num_boxes", -1,
                    "%ld boxes, expected 0..%d (UWMP_MAX_SCENE_BOXES)", (long)m->num_boxes,
                    UWMP_MAX_SCENE_BOXES);
    if (m->num_cubes < 0 || m->num_cubes > UWMP_MAX_SCENE_CUBES || (m->num_cubes && !m->cubes))
        return fail(fault, UWMP_ERR_CAPACITY, "num_cubes", -1,
                    "%ld cubes, expected 0..%ld (UWMP_MAX_SCENE_CUBES)", (long)m->num_cubes,
                    (long)UWMP_MAX_SCENE_CUBES);
    /* Scene fields have no defaults on the wire: a zero cube_mm is a zero-size cube (protocol.md). */
    s->cube_mm = m->cube_mm;
    memcpy(s->bounds_min_mm, m->bounds_min_mm, sizeof s->bounds_min_mm);
    memcpy(s->bounds_max_mm, m->bounds_max_mm, sizeof s->bounds_max_mm);
    memcpy(s->base_pose, m->base_pose, sizeof s->base_pose);
    memcpy(s->current_mps, m->current_mps, sizeof s->current_mps);
    s->fluid_density = m->fluid_density;
    s->num_boxes = m->num_boxes;
    for (int32_t i = 0; i < m->num_boxes; i++) {
        memcpy(s->boxes[i].min_mm, m->boxes[i].min_mm, sizeof s->boxes[i].min_mm);
        memcpy(s->boxes[i].max_mm, m->boxes[i].max_mm, sizeof s->boxes[i].max_mm);
    }
    s->num_cubes = m->num_cubes;
    for (int32_t i = 0; i < m->num_cubes; i++)
        memcpy(s->cubes[i], m->cubes[i], sizeof s->cubes[i]);
    const uwmp_err_t e = uwmp_scene_validate(s, fault);
    if (e)
        to_wire_names(fault, s);
    return e;
}

uwmp_err_t uwmp_bridge_scene_decode(const void *data, size_t size, uwmp_scene_t *out, int32_t *scene_id,
                                    uwmp_fault_t *fault)
{
    uwmp_err_t e = uwmp_bridge_scene_precheck(data, size, fault);
    if (e)
        return e;
    uwmp_lcm_scene_t msg;
    if (size > INT32_MAX || uwmp_lcm_scene_t_decode(data, 0, (int)size, &msg) != (int)size)
        return fail(fault, UWMP_ERR_BAD_ARG, "scene_t", -1, "LCM could not decode %zu bytes", size);
    if (scene_id)
        *scene_id = msg.scene_id;
    e = uwmp_bridge_scene_from_msg(&msg, out, fault);
    uwmp_lcm_scene_t_decode_cleanup(&msg);
    return e;
}

void uwmp_bridge_scene_to_msg(const uwmp_scene_t *s, int32_t scene_id, int64_t utime,
                              uwmp_lcm_box_t *boxes, int32_t **cube_rows, uwmp_lcm_scene_t *m)
{
    memset(m, 0, sizeof *m);
    m->utime = utime;
    m->scene_id = scene_id;
    m->cube_mm = s->cube_mm;
    memcpy(m->bounds_min_mm, s->bounds_min_mm, sizeof m->bounds_min_mm);
    memcpy(m->bounds_max_mm, s->bounds_max_mm, sizeof m->bounds_max_mm);
    memcpy(m->base_pose, s->base_pose, sizeof m->base_pose);
    memcpy(m->current_mps, s->current_mps, sizeof m->current_mps);
    m->fluid_density = s->fluid_density;
    m->num_boxes = s->num_boxes;
    m->boxes = boxes;
    for (int32_t i = 0; i < s->num_boxes; i++) {
        memcpy(boxes[i].min_mm, s->boxes[i].min_mm, sizeof boxes[i].min_mm);
        memcpy(boxes[i].max_mm, s->boxes[i].max_mm, sizeof boxes[i].max_mm);
    }
    m->num_cubes = s->num_cubes;
    m->cubes = cube_rows;
    for (int32_t i = 0; i < s->num_cubes; i++)
        cube_rows[i] = (int32_t *)s->cubes[i];
}

/* ---- request ------------------------------------------------------------------ */

static bool any_nonzero(const double v[3])
{
    return v[0] != 0.0 || v[1] != 0.0 || v[2] != 0.0; /* NaN counts as given, and fails validation */
}

/* The wire column of request.h's table, as code: a row marked WIRE or
 * WIRE_NEG0 is the plan_request_t field of its member's name. */
#define SETTING_FROM_WIRE(key, member, kind, def, lo, hi, lo_open, cap, words, wire, meaning) \
    FROM_WIRE_##wire(member, kind)
#define FROM_WIRE_NOWIRE(member, kind)
#define FROM_WIRE_WIRE(member, kind) FROM_WIRE_##kind(member)
/* A real zero (contact only) is asked for with a negative value; -inf and
 * NaN are nonsense and go on to validation, which names the field. */
#define FROM_WIRE_WIRE_NEG0(member, kind)       \
    if (m->member < 0.0 && isfinite(m->member)) \
        s->member = 0.0;                        \
    else if (m->member != 0.0)                  \
        s->member = m->member;
#define FROM_WIRE_INT(member) \
    if (m->member)            \
        s->member = m->member;
#define FROM_WIRE_REAL(member) \
    if (m->member != 0.0)      \
        s->member = m->member;
#define FROM_WIRE_VEC3(member)  \
    if (any_nonzero(m->member)) \
        memcpy(s->member, m->member, sizeof s->member);

#define SETTING_TO_WIRE(key, member, kind, def, lo, hi, lo_open, cap, words, wire, meaning) \
    TO_WIRE_##wire(member, kind)
#define TO_WIRE_NOWIRE(member, kind)
#define TO_WIRE_WIRE(member, kind) TO_WIRE_##kind(member)
/* 0 on the wire is the default: a real 0 goes as a negative value. */
#define TO_WIRE_WIRE_NEG0(member, kind) m->member = s->member == 0.0 ? -1.0 : s->member;
#define TO_WIRE_INT(member) m->member = s->member;
#define TO_WIRE_REAL(member) m->member = s->member;
#define TO_WIRE_VEC3(member) memcpy(m->member, s->member, sizeof m->member);

uwmp_err_t uwmp_bridge_request_from_msg(const uwmp_lcm_plan_request_t *m, int64_t default_deadline_us,
                                        uwmp_request_t *r, uwmp_fault_t *fault)
{
    return uwmp_bridge_request_from_msg_with(m, NULL, default_deadline_us, r, fault);
}

uwmp_err_t uwmp_bridge_request_from_msg_with(const uwmp_lcm_plan_request_t *m,
                                             const uwmp_settings_t *defaults,
                                             int64_t default_deadline_us, uwmp_request_t *r,
                                             uwmp_fault_t *fault)
{
    uwmp_request_default(r);
    if (defaults)
        r->settings = *defaults;
    memcpy(r->start_mm, m->start_mm, sizeof r->start_mm);
    memcpy(r->goal_mm, m->goal_mm, sizeof r->goal_mm);
    memcpy(r->start_rpy, m->start_rpy, sizeof r->start_rpy);
    memcpy(r->goal_rpy, m->goal_rpy, sizeof r->goal_rpy);
    r->has_start_joints = m->has_start_joints != 0;
    if (r->has_start_joints)
        memcpy(r->start_joints, m->start_joints, sizeof r->start_joints);
    r->seed = (uint64_t)m->seed; /* the 64 bits as they are */
    r->deadline_us = m->deadline_us ? m->deadline_us : default_deadline_us;
    /* protocol.md: a zero setting means "use the default" (request.h's table, the wire column). */
    uwmp_settings_t *s = &r->settings;
    UWMP_SETTINGS(SETTING_FROM_WIRE)
    static const double unbounded_lo[3] = {-INFINITY, -INFINITY, -INFINITY}; /* the checks that need */
    static const double unbounded_hi[3] = {INFINITY, INFINITY, INFINITY};    /* no scene */
    const uwmp_err_t e = uwmp_request_validate_in(r, unbounded_lo, unbounded_hi, fault);
    if (e)
        to_wire_names(fault, NULL);
    return e;
}

bool uwmp_bridge_request_peek(const void *data, size_t size, uwmp_bridge_ids_t *ids)
{
    const uint8_t *p = data;
    if (!p || size < REQUEST_SCENE_ID_AT + 4 || get_i64(p) != __uwmp_lcm_plan_request_t_get_hash())
        return false;
    ids->utime = get_i64(p + 8);
    ids->request_id = get_i64(p + REQUEST_ID_AT);
    ids->scene_id = get_i32(p + REQUEST_SCENE_ID_AT);
    return true;
}

uwmp_err_t uwmp_bridge_request_decode(const void *data, size_t size, int64_t default_deadline_us,
                                      uwmp_request_t *out, uwmp_bridge_ids_t *ids, bool *have_ids,
                                      uwmp_fault_t *fault)
{
    return uwmp_bridge_request_decode_with(data, size, NULL, default_deadline_us, out, ids, have_ids,
                                           fault);
}

uwmp_err_t uwmp_bridge_request_decode_with(const void *data, size_t size,
                                           const uwmp_settings_t *defaults, int64_t default_deadline_us,
                                           uwmp_request_t *out, uwmp_bridge_ids_t *ids, bool *have_ids,
                                           uwmp_fault_t *fault)
{
    *have_ids = uwmp_bridge_request_peek(data, size, ids);
    if (!*have_ids)
        return fail(fault, UWMP_ERR_BAD_ARG, "plan_request_t", -1,
                    "%zu bytes that are not a plan_request_t", size);
    uwmp_lcm_plan_request_t msg; /* fixed size: LCM's decode allocates nothing */
    const int n = size > INT32_MAX ? -1 : uwmp_lcm_plan_request_t_decode(data, 0, (int)size, &msg);
    if (n < 0 || (size_t)n != size)
        return fail(fault, UWMP_ERR_BAD_ARG, "plan_request_t", -1, "%zu bytes, expected %d", size,
                    uwmp_lcm_plan_request_t_encoded_size(&msg));
    return uwmp_bridge_request_from_msg_with(&msg, defaults, default_deadline_us, out, fault);
}

uwmp_err_t uwmp_bridge_request_check_scene(const uwmp_request_t *r, const uwmp_scene_t *scene,
                                           uwmp_fault_t *fault)
{
    const uwmp_err_t e = uwmp_request_validate(r, scene, fault);
    if (e)
        to_wire_names(fault, NULL);
    return e;
}

void uwmp_bridge_request_to_msg(const uwmp_request_t *r, const uwmp_bridge_ids_t *ids,
                                uwmp_lcm_plan_request_t *m)
{
    memset(m, 0, sizeof *m);
    m->utime = ids->utime;
    m->request_id = ids->request_id;
    m->scene_id = ids->scene_id;
    memcpy(m->start_mm, r->start_mm, sizeof m->start_mm);
    memcpy(m->goal_mm, r->goal_mm, sizeof m->goal_mm);
    memcpy(m->start_rpy, r->start_rpy, sizeof m->start_rpy);
    memcpy(m->goal_rpy, r->goal_rpy, sizeof m->goal_rpy);
    m->has_start_joints = r->has_start_joints;
    memcpy(m->start_joints, r->start_joints, sizeof m->start_joints);
    m->seed = (int64_t)r->seed;
    m->deadline_us = (int32_t)(r->deadline_us > INT32_MAX ? INT32_MAX : r->deadline_us);
    const uwmp_settings_t *s = &r->settings;
    UWMP_SETTINGS(SETTING_TO_WIRE)
}

/* ---- trajectory, joint state ----------------------------------------------------- */

static int32_t clamp_i32(int64_t v)
{
    return v > INT32_MAX ? INT32_MAX : v < INT32_MIN ? INT32_MIN : (int32_t)v;
}

static void waypoint_to_msg(const uwmp_waypoint_t *c, uwmp_lcm_waypoint_t *w)
{
    memcpy(w->cube, c->cube, sizeof w->cube);
    memcpy(w->tip_mm, c->tip_mm, sizeof w->tip_mm);
    memcpy(w->rpy, c->rpy, sizeof w->rpy);
    memcpy(w->joints, c->joints_rad, sizeof w->joints);
    w->clearance_mm = c->clearance_mm;
    w->drag_area_m2 = c->drag_area_m2;
    w->drag_n = c->drag_n;
    w->evaluation = c->evaluation;
    w->time_s = c->time_s; /* issue 16: the timed motion (timing.h) */
    memcpy(w->joint_velocities_rad_s, c->joint_velocities_rad_s, sizeof w->joint_velocities_rad_s);
    memcpy(w->base_force_n, c->base_force_n, sizeof w->base_force_n);
    memcpy(w->base_moment_nm, c->base_moment_nm, sizeof w->base_moment_nm);
}

void uwmp_bridge_trajectory_to_msg(const uwmp_trajectory_t *t, const uwmp_bridge_ids_t *ids,
                                   int64_t utime, uwmp_lcm_waypoint_t *w, uwmp_lcm_trajectory_t *m)
{
    memset(m, 0, sizeof *m);
    m->utime = utime;
    m->request_id = ids->request_id;
    m->scene_id = ids->scene_id;
    m->status = (int8_t)t->status;
    m->message = (char *)t->message;
    int32_t n = t->num_waypoints;
    if (n < 0)
        n = 0;
    if (n > UWMP_MAX_PLANES)
        n = UWMP_MAX_PLANES;
    m->num_waypoints = n;
    m->waypoints = w;
    for (int32_t i = 0; w && i < n; i++)
        waypoint_to_msg(&t->waypoint[i], &w[i]);
    m->plan_us = clamp_i32(t->plan_us);
    m->generations_total = t->generations_total;
    m->fallbacks = t->fallbacks;
}

int uwmp_bridge_trajectory_encode(const uwmp_trajectory_t *t, const uwmp_bridge_ids_t *ids,
                                  int64_t utime, void *buf, int maxlen)
{
    uwmp_lcm_trajectory_t m; /* the message without its waypoints: they go one by one */
    uwmp_bridge_trajectory_to_msg(t, ids, utime, NULL, &m);
    const int64_t hash = __uwmp_lcm_trajectory_t_get_hash();
    int pos = 0, len;
#define PUT(kind, field)                                                          \
    if ((len = __##kind##_encode_array(buf, pos, maxlen - pos, &(field), 1)) < 0) \
        return len;                                                               \
    pos += len;
    /* The fields in the order of lcm_types/uwmp/trajectory_t.lcm (the
     * fingerprint first), as uwmp_lcm_trajectory_t_encode writes them. */
    PUT(int64_t, hash)
    PUT(int64_t, m.utime)
    PUT(int64_t, m.request_id)
    PUT(int32_t, m.scene_id)
    PUT(int8_t, m.status)
    PUT(string, m.message)
    PUT(int32_t, m.num_waypoints)
    for (int32_t i = 0; i < m.num_waypoints; i++) {
        uwmp_lcm_waypoint_t w;
        waypoint_to_msg(&t->waypoint[i], &w);
        PUT(uwmp_lcm_waypoint_t, w)
    }
    PUT(int32_t, m.plan_us)
    PUT(int64_t, m.generations_total)
    PUT(int32_t, m.fallbacks)
#undef PUT
    return pos;
}

uwmp_err_t uwmp_bridge_joint_state_decode(const void *data, size_t size, uwmp_lcm_joint_state_t *m,
                                          uwmp_fault_t *fault)
{
    const int n = size > INT32_MAX ? -1 : uwmp_lcm_joint_state_t_decode(data, 0, (int)size, m);
    if (n < 0 || (size_t)n != size)
        return fail(fault, UWMP_ERR_BAD_ARG, "joint_state_t", -1,
                    "%zu bytes that are not a joint_state_t", size);
    for (int j = 0; j < 7; j++)
        if (!isfinite(m->joints[j]) || fabs(m->joints[j]) > 4.0 * PI)
            return fail(fault, isfinite(m->joints[j]) ? UWMP_ERR_RANGE : UWMP_ERR_NOT_FINITE, "joints",
                        j, "%.17g rad, expected a finite value within +-4 pi", m->joints[j]);
    return UWMP_OK;
}

/* ---- clocks, error rate ---------------------------------------------------------- */

int64_t uwmp_bridge_mono_ns(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (int64_t)ts.tv_sec * 1000000000 + ts.tv_nsec;
}

static int64_t wall_us(const uwmp_bridge_t *b)
{
    return b->clock.wall_us ? b->clock.wall_us(b->clock.ctx) : uwmp_bridge_wall_us();
}

static int64_t mono_ns(const uwmp_bridge_t *b)
{
    return b->clock.mono_ns ? b->clock.mono_ns(b->clock.ctx) : uwmp_bridge_mono_ns();
}

int64_t uwmp_bridge_recv_to_mono_ns(int64_t recv_utime, int64_t now_wall_us, int64_t now_mono_ns)
{
    int64_t held_us = now_wall_us - recv_utime;
    if (held_us < 0 || held_us > UWMP_BRIDGE_LCM_HOLD_MAX_US)
        held_us = 0; /* the wall clock stepped between LCM's receipt and now */
    return now_mono_ns - held_us * 1000;
}

/* Both clocks read now, and LCM's receipt time converted with them. */
static int64_t receipt_ns(const uwmp_bridge_t *b, const lcm_recv_buf_t *rbuf)
{
    const int64_t mono = mono_ns(b);
    return uwmp_bridge_recv_to_mono_ns(rbuf->recv_utime, wall_us(b), mono);
}

void uwmp_bridge_error_rate_init(uwmp_bridge_error_rate_t *r, int64_t window_ns, int max)
{
    memset(r, 0, sizeof *r);
    r->window_ns = window_ns > UWMP_BRIDGE_ERROR_SLOTS ? window_ns : UWMP_BRIDGE_ERROR_SLOTS;
    r->max = max;
    for (int i = 0; i < UWMP_BRIDGE_ERROR_SLOTS; i++)
        r->slot_start_ns[i] = INT64_MIN;
}

bool uwmp_bridge_error_rate_exceeded(uwmp_bridge_error_rate_t *r, int64_t now_ns)
{
    const int64_t slot_ns = r->window_ns / UWMP_BRIDGE_ERROR_SLOTS;
    const int64_t start = now_ns - ((now_ns % slot_ns) + slot_ns) % slot_ns;
    const int i = (int)((((start / slot_ns) % UWMP_BRIDGE_ERROR_SLOTS) + UWMP_BRIDGE_ERROR_SLOTS) %
                        UWMP_BRIDGE_ERROR_SLOTS);
    if (r->slot_start_ns[i] != start) {
        r->slot_start_ns[i] = start;
        r->count[i] = 0;
    }
    r->count[i]++;
    int64_t total = 0;
    for (int k = 0; k < UWMP_BRIDGE_ERROR_SLOTS; k++)
        if (r->slot_start_ns[k] != INT64_MIN && now_ns - r->slot_start_ns[k] < r->window_ns)
            total += r->count[k];
    return total > r->max;
}

/* ---- the endpoint: status and replies ------------------------------------------------- */

static int8_t state_of(const uwmp_bridge_stats_t *s)
{
    if (s->fault)
        return UWMP_LCM_PLANNER_STATUS_T_FAULT;
    if (s->state == UWMP_LCM_PLANNER_STATUS_T_PLANNING)
        return s->state;
    return s->have_scene ? UWMP_LCM_PLANNER_STATUS_T_IDLE : UWMP_LCM_PLANNER_STATUS_T_NO_SCENE;
}

/* Caller holds b->lock. */
static int publish_status_locked(uwmp_bridge_t *b)
{
    const uwmp_bridge_stats_t *s = &b->stats;
    uwmp_lcm_planner_status_t m = {
        .utime = wall_us(b),
        .state = state_of(s),
        .scene_id = s->have_scene ? s->scene_id : -1,
        .last_request_id = s->last_request_id,
        .requests = s->requests,
        .replies_ok = s->replies_ok,
        .replies_failed = s->replies_failed,
        .bad_messages = s->bad_messages,
        .deadline_misses = s->deadline_misses,
        .overloaded = s->overloaded,
        .queued = s->queued,
        .scenes_superseded = s->scenes_superseded,
        .last_plan_us = s->last_plan_us,
        .max_plan_us = s->max_plan_us,
        .version = (char *)uwmp_version(),
    };
    uint8_t buf[256];
    const int n = uwmp_lcm_planner_status_t_encode(buf, 0, (int)sizeof buf, &m);
    return n < 0 ? -1 : b->publish(b->lcm, b->channel[UWMP_CH_STATUS], buf, (unsigned)n);
}

int uwmp_bridge_publish_status(uwmp_bridge_t *b)
{
    pthread_mutex_lock(&b->lock);
    const int r = publish_status_locked(b);
    pthread_mutex_unlock(&b->lock);
    return r;
}

void uwmp_bridge_stats(uwmp_bridge_t *b, uwmp_bridge_stats_t *out)
{
    pthread_mutex_lock(&b->lock);
    *out = b->stats;
    out->state = state_of(&b->stats);
    pthread_mutex_unlock(&b->lock);
}

static void count_bad(uwmp_bridge_t *b)
{
    pthread_mutex_lock(&b->lock);
    b->stats.bad_messages++;
    pthread_mutex_unlock(&b->lock);
}

/* What one reply is, for the counters and the log. */
typedef struct {
    const uwmp_bridge_ids_t *ids;
    uwmp_status_t status;
    int32_t plan_us;
    int32_t num_waypoints;
    int64_t recv_ns;
    int64_t deadline_us; /* 0: none (the request did not decode) */
    const char *message;
} reply_info_t;

/* Publish the encoded reply, count it (the request leaves `queued` in the
 * same locked step in which it enters replies_ok/replies_failed), publish
 * the status, log one line. */
static void send_reply(uwmp_bridge_t *b, const reply_info_t *ri, const uint8_t *tx, int n)
{
    pthread_mutex_lock(&b->lock);
    const bool sent = n >= 0 && b->publish(b->lcm, b->channel[UWMP_CH_TRAJECTORY], tx, (unsigned)n) == 0;
    uwmp_bridge_stats_t *s = &b->stats;
    const int64_t reply_us = (mono_ns(b) - ri->recv_ns) / 1000;
    s->state = UWMP_LCM_PLANNER_STATUS_T_IDLE;
    s->queued--;
    if (ri->status == UWMP_STATUS_OK)
        s->replies_ok++;
    else
        s->replies_failed++;
    if (ri->status == UWMP_STATUS_OVERLOADED)
        s->overloaded++;
    /* FAULT: the last reply was INTERNAL or could not be sent; the next
     * good reply clears it. */
    s->fault = ri->status == UWMP_STATUS_INTERNAL || !sent;
    if (ri->status == UWMP_STATUS_DEADLINE || (ri->deadline_us > 0 && reply_us > ri->deadline_us))
        s->deadline_misses++;
    s->last_request_id = ri->ids->request_id;
    s->last_plan_us = ri->plan_us;
    if (s->last_plan_us > s->max_plan_us)
        s->max_plan_us = s->last_plan_us;
    b->last_reply = (uwmp_bridge_reply_t){*ri->ids, ri->status, ri->plan_us, ri->num_waypoints,
                                          reply_us};
    publish_status_locked(b);
    pthread_mutex_unlock(&b->lock);
    if (b->log)
        fprintf(b->log,
                "uwmpd: request %lld scene %ld: %s plan_us %ld reply_us %lld waypoints %ld%s%s%s\n",
                (long long)ri->ids->request_id, (long)ri->ids->scene_id, uwmp_status_name(ri->status),
                (long)ri->plan_us, (long long)reply_us, (long)ri->num_waypoints,
                ri->message[0] ? ": " : "", ri->message, sent ? "" : " (publish FAILED)");
}

/* The reply to a planned request (planner side: the planner's reply buffer). */
static void reply_planned(uwmp_bridge_t *b, const uwmp_bridge_job_t *job, const uwmp_trajectory_t *t)
{
    uwmp_lcm_trajectory_t m; /* for the figures the log and the status take */
    uwmp_bridge_trajectory_to_msg(t, &job->ids, 0, NULL, &m);
    const int n = uwmp_bridge_trajectory_encode(t, &job->ids, wall_us(b), b->planner.reply_buf,
                                                (int)b->planner.reply_bytes);
    const reply_info_t ri = {&job->ids,       t->status,    m.plan_us,
                             m.num_waypoints, job->recv_ns, job->request.deadline_us,
                             t->message};
    send_reply(b, &ri, b->planner.reply_buf, n);
}

/* A reply without waypoints, made without planning; usable from either
 * side (its buffers are on the stack). */
#if defined(__GNUC__)
__attribute__((format(printf, 6, 7)))
#endif
static void
answer(uwmp_bridge_t *b, const uwmp_bridge_ids_t *ids, uwmp_status_t st, int64_t recv_ns,
       int64_t deadline_us, const char *fmt, ...)
{
    char message[UWMP_BRIDGE_MESSAGE_BYTES];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(message, sizeof message, fmt, ap);
    va_end(ap);
    uwmp_lcm_trajectory_t m;
    memset(&m, 0, sizeof m);
    m.utime = wall_us(b);
    m.request_id = ids->request_id;
    m.scene_id = ids->scene_id;
    m.status = (int8_t)st;
    m.message = message;
    uint8_t tx[128 + UWMP_BRIDGE_MESSAGE_BYTES];
    const int n = uwmp_lcm_trajectory_t_encode(tx, 0, (int)sizeof tx, &m);
    const reply_info_t ri = {ids, st, 0, 0, recv_ns, deadline_us, message};
    send_reply(b, &ri, tx, n);
}

static const char shutting_down[] = "the daemon is shutting down";

/* ---- the receive side: decode, check, enqueue -------------------------------------------- */

static void on_scene(const lcm_recv_buf_t *rbuf, const char *channel, void *user)
{
    (void)channel;
    uwmp_bridge_t *b = user;
    uwmp_fault_t fault;
    int32_t id = -1;
    uwmp_err_t e = uwmp_bridge_scene_precheck(rbuf->data, rbuf->data_size, &fault);
    if (e) { /* bytes that are not a scene_t: counted, the current scene stays */
        count_bad(b);
        if (b->log) {
            char why[UWMP_BRIDGE_MESSAGE_BYTES];
            uwmp_bridge_fault_format(&fault, why, sizeof why);
            fprintf(b->log, "uwmpd: %u bytes on %s rejected: %s\n", (unsigned)rbuf->data_size, channel,
                    why);
        }
        return;
    }
    pthread_mutex_lock(&b->lock);
    b->scene_decoding = true; /* *incoming is being written (bridge.h: the scene buffers) */
    uwmp_scene_t *into = b->incoming;
    pthread_mutex_unlock(&b->lock);
    e = uwmp_bridge_scene_decode(rbuf->data, rbuf->data_size, into, &id, &fault);
    pthread_mutex_lock(&b->lock);
    b->scene_decoding = false;
    if (b->pending_event != UWMP_SCENE_NONE)
        b->stats.scenes_superseded++; /* newest wins; counted, never silently lost */
    b->pending_id = id;
    if (e) {
        b->stats.bad_messages++;
        b->pending_event = UWMP_SCENE_REJECTED;
        b->scene_held = false; /* *incoming holds a bad scene's leftovers */
        uwmp_bridge_fault_format(&fault, b->pending_why, sizeof b->pending_why);
    } else if (b->scene_taking) {
        b->scene_held = true; /* the planner side reads *pending: it swaps this one in itself */
        b->pending_event = UWMP_SCENE_GOOD;
    } else {
        b->incoming = b->pending;
        b->pending = into;
        b->scene_held = false;
        b->pending_event = UWMP_SCENE_GOOD;
    }
    b->scene_seq++;
    pthread_cond_signal(&b->work);
    pthread_mutex_unlock(&b->lock);
}

/* Enqueue, or answer at once when the queue is full. */
static void enqueue(uwmp_bridge_t *b, const uwmp_bridge_ids_t *ids, int64_t recv_ns,
                    const uwmp_request_t *r)
{
    pthread_mutex_lock(&b->lock);
    if (b->job_count == UWMP_BRIDGE_QUEUE_CAPACITY) {
        const int32_t queued = b->job_count;
        pthread_mutex_unlock(&b->lock);
        answer(b, ids, UWMP_STATUS_OVERLOADED, recv_ns, r->deadline_us,
               "the daemon's request queue is full (%ld requests waiting): ask again later",
               (long)queued);
        return;
    }
    uwmp_bridge_job_t *job = &b->jobs[(b->job_head + b->job_count++) % UWMP_BRIDGE_QUEUE_CAPACITY];
    job->ids = *ids;
    job->recv_ns = recv_ns;
    job->scene_seq = b->scene_seq;
    job->request = *r;
    pthread_cond_signal(&b->work);
    pthread_mutex_unlock(&b->lock);
}

static void on_request(const lcm_recv_buf_t *rbuf, const char *channel, void *user)
{
    uwmp_bridge_t *b = user;
    const int64_t recv_ns = receipt_ns(b, rbuf);
    uwmp_bridge_ids_t ids = {0, -1, -1};
    if (!uwmp_bridge_request_peek(rbuf->data, rbuf->data_size, &ids)) { /* nobody to answer */
        count_bad(b);
        if (b->log)
            fprintf(b->log, "uwmpd: %u bytes on %s are not a plan_request_t; counted, not answered\n",
                    (unsigned)rbuf->data_size, channel);
        return;
    }
    pthread_mutex_lock(&b->lock);
    b->stats.requests++;
    b->stats.queued++; /* until its reply: requests = replies_ok + replies_failed + queued */
    const uwmp_settings_t defaults = b->defaults;
    const bool stopping = b->stopping;
    pthread_mutex_unlock(&b->lock);

    uwmp_request_t r = {
        0}; /* filled by the decode; zero for the analyzer, which cannot see that a failed decode returns non-zero */
    uwmp_fault_t fault;
    bool have_ids;
    if (uwmp_bridge_request_decode_with(rbuf->data, rbuf->data_size, &defaults, b->default_deadline_us,
                                        &r, &ids, &have_ids, &fault)) {
        count_bad(b);
        char why[UWMP_BRIDGE_MESSAGE_BYTES];
        uwmp_bridge_fault_format(&fault, why, sizeof why);
        answer(b, &ids, UWMP_STATUS_BAD_REQUEST, recv_ns, 0, "%s", why);
        return;
    }
    if (r.deadline_us > b->max_deadline_us) {
        count_bad(b);
        answer(b, &ids, UWMP_STATUS_BAD_REQUEST, recv_ns, 0,
               "deadline_us: %lld us is over this daemon's maximum of %lld us (--max-deadline-ms %g)",
               (long long)r.deadline_us, (long long)b->max_deadline_us,
               (double)b->max_deadline_us / 1000.0);
        return;
    }
    if (stopping) {
        answer(b, &ids, UWMP_STATUS_DEADLINE, recv_ns, r.deadline_us, "%s", shutting_down);
        return;
    }
    enqueue(b, &ids, recv_ns, &r);
}

static void on_joint_state(const lcm_recv_buf_t *rbuf, const char *channel, void *user)
{
    (void)channel;
    uwmp_bridge_t *b = user;
    const int64_t recv_ns = receipt_ns(b, rbuf);
    uwmp_lcm_joint_state_t m;
    uwmp_fault_t fault;
    if (uwmp_bridge_joint_state_decode(rbuf->data, rbuf->data_size, &m, &fault)) {
        count_bad(b);
        return;
    }
    pthread_mutex_lock(&b->lock);
    memcpy(b->joints, m.joints, sizeof b->joints);
    b->joints_recv_ns = recv_ns;
    b->have_joints = true;
    pthread_mutex_unlock(&b->lock);
}

int uwmp_bridge_handle(uwmp_bridge_t *b, int timeout_ms)
{
    return lcm_handle_timeout(b->lcm, timeout_ms);
}

/* ---- the planner side ----------------------------------------------------------------- */

/* Take the pending scene (the newest received): the planner copies and
 * builds it, or the reason it was rejected is recorded. */
static void take_scene(uwmp_bridge_t *b)
{
    pthread_mutex_lock(&b->lock);
    /* The newest good scene is in *incoming (held) and a newer one is being
     * decoded over it: wait for that one (it supersedes this). */
    while (b->pending_event == UWMP_SCENE_GOOD && b->scene_held && b->scene_decoding)
        pthread_cond_wait(&b->work, &b->lock);
    const uwmp_bridge_scene_event_t ev = b->pending_event;
    const int32_t id = b->pending_id;
    char why[UWMP_BRIDGE_MESSAGE_BYTES];
    snprintf(why, sizeof why, "%s", b->pending_why);
    if (ev == UWMP_SCENE_GOOD) {
        if (b->scene_held) { /* decoded while the last one was being taken */
            uwmp_scene_t *t = b->pending;
            b->pending = b->incoming;
            b->incoming = t;
            b->scene_held = false;
        }
        b->scene_taking = true; /* *pending is read below, outside the lock */
    }
    const uwmp_scene_t *scene = b->pending;
    b->pending_event = UWMP_SCENE_NONE;
    pthread_mutex_unlock(&b->lock);
    if (ev == UWMP_SCENE_NONE)
        return;
    uwmp_fault_t fault;
    bool ok = ev == UWMP_SCENE_GOOD;
    const int64_t t0 = mono_ns(b);
    if (ok && b->planner.set_scene(b->planner.ctx, scene, &fault)) {
        ok = false;
        uwmp_bridge_fault_format(&fault, why, sizeof why);
    }
    const int64_t taken_us = (mono_ns(b) - t0) / 1000;
    pthread_mutex_lock(&b->lock);
    b->scene_taking = false;
    if (ok) {
        b->stats.have_scene = true;
        b->stats.scene_id = id;
        b->stats.scenes++;
        b->scene_rejected = false;
    } else {
        /* A scene_t that does not validate replaces the current one by
         * nothing: the controller's picture changed, and the old one is no
         * longer it. */
        if (ev == UWMP_SCENE_GOOD)
            b->stats.bad_messages++; /* the workspace could not hold it */
        b->stats.have_scene = false;
        b->stats.scene_id = -1;
        b->scene_rejected = true;
        b->rejected_scene_id = id;
        snprintf(b->rejected_why, sizeof b->rejected_why, "%s", why);
    }
    publish_status_locked(b); /* a status when a scene is taken or rejected */
    pthread_mutex_unlock(&b->lock);
    if (b->log && !ok)
        fprintf(b->log, "uwmpd: scene %ld rejected: %s\n", (long)id, why);
    else if (b->log)
        fprintf(b->log, "uwmpd: scene %ld: %ld boxes, %ld cubes, taken in %lld us\n", (long)id,
                (long)b->active->num_boxes, (long)b->active->num_cubes, (long long)taken_us);
}

/* Answer one queued request: plan it, or say why not. */
static void serve_job(uwmp_bridge_t *b, uwmp_bridge_job_t *job)
{
    const uwmp_bridge_ids_t *ids = &job->ids;
    uwmp_request_t *r = &job->request;
    const int64_t deadline_us = r->deadline_us, recv = job->recv_ns;
    pthread_mutex_lock(&b->lock);
    const bool have_scene = b->stats.have_scene, rejected = b->scene_rejected, stopping = b->stopping;
    const int32_t scene_id = b->stats.scene_id;
    pthread_mutex_unlock(&b->lock);
    uwmp_fault_t fault;
    if (stopping) {
        answer(b, ids, UWMP_STATUS_DEADLINE, recv, deadline_us, "%s", shutting_down);
    } else if (!have_scene && rejected) {
        answer(b, ids, UWMP_STATUS_STALE_SCENE, recv, deadline_us,
               "the last scene (scene_id %ld) was rejected: %s", (long)b->rejected_scene_id,
               b->rejected_why);
    } else if (!have_scene) {
        answer(b, ids, UWMP_STATUS_STALE_SCENE, recv, deadline_us,
               "no scene yet: publish a scene_t on %s first", b->channel[UWMP_CH_SCENE]);
    } else if (ids->scene_id != scene_id) {
        answer(b, ids, UWMP_STATUS_STALE_SCENE, recv, deadline_us,
               "made for scene_id %ld, the current scene is %ld: ask again for it", (long)ids->scene_id,
               (long)scene_id);
    } else if (uwmp_bridge_request_check_scene(r, b->active, &fault)) {
        count_bad(b);
        char why[UWMP_BRIDGE_MESSAGE_BYTES];
        uwmp_bridge_fault_format(&fault, why, sizeof why);
        answer(b, ids, UWMP_STATUS_BAD_REQUEST, recv, deadline_us, "%s", why);
    } else {
        const int64_t now = mono_ns(b);
        const int64_t waited_us = (now - recv) / 1000;
        if (waited_us >= deadline_us) {
            answer(b, ids, UWMP_STATUS_DEADLINE, recv, deadline_us,
                   "waited %.1f ms in the queue, past its deadline of %.1f ms",
                   (double)waited_us / 1000.0, (double)deadline_us / 1000.0);
            return;
        }
        r->deadline_us = deadline_us - (waited_us > 0 ? waited_us : 0);
        double joints[UWMP_MAX_JOINTS];
        pthread_mutex_lock(&b->lock);
        const int64_t age_ns = now - b->joints_recv_ns;
        const bool fresh = b->have_joints && age_ns >= 0 &&
                           age_ns <= (int64_t)UWMP_BRIDGE_JOINT_STATE_MAX_AGE_US * 1000;
        memcpy(joints, b->joints, sizeof joints);
        b->stats.state = UWMP_LCM_PLANNER_STATUS_T_PLANNING;
        pthread_mutex_unlock(&b->lock);
        const uwmp_trajectory_t *t = b->planner.plan
                                         ? b->planner.plan(b->planner.ctx, r, fresh ? joints : NULL)
                                         : NULL;
        r->deadline_us = deadline_us; /* the request's own, for the deadline-miss count */
        if (!t)
            answer(b, ids, UWMP_STATUS_INTERNAL, recv, deadline_us, "no planner");
        else
            reply_planned(b, job, t);
    }
}

int uwmp_bridge_serve(uwmp_bridge_t *b, int timeout_ms)
{
    pthread_mutex_lock(&b->lock);
    if (timeout_ms > 0 && b->job_count == 0 && b->pending_event == UWMP_SCENE_NONE) {
        struct timespec until;
        clock_gettime(CLOCK_MONOTONIC, &until);
        const int64_t ns = until.tv_nsec + (int64_t)timeout_ms * 1000000;
        until.tv_sec += (time_t)(ns / 1000000000);
        until.tv_nsec = (long)(ns % 1000000000);
        pthread_cond_timedwait(&b->work, &b->lock, &until);
    }
    /* Arrival order: a scene is taken before the first request that came
     * after it, not before those that came before it. */
    const bool scene_first = b->pending_event != UWMP_SCENE_NONE &&
                             (b->job_count == 0 || b->jobs[b->job_head].scene_seq >= b->scene_seq);
    pthread_mutex_unlock(&b->lock);
    if (scene_first) {
        take_scene(b);
        return 1;
    }
    pthread_mutex_lock(&b->lock);
    const bool have_job = b->job_count > 0;
    if (have_job) {
        b->current = b->jobs[b->job_head];
        b->job_head = (b->job_head + 1) % UWMP_BRIDGE_QUEUE_CAPACITY;
        b->job_count--;
    }
    pthread_mutex_unlock(&b->lock);
    if (have_job)
        serve_job(b, &b->current);
    return have_job;
}

void uwmp_bridge_poll(uwmp_bridge_t *b)
{
    for (int busy = 1; busy;) {
        busy = 0;
        while (lcm_handle_timeout(b->lcm, 0) > 0)
            busy = 1;
        while (uwmp_bridge_serve(b, 0))
            busy = 1;
    }
}

void uwmp_bridge_stop(uwmp_bridge_t *b)
{
    pthread_mutex_lock(&b->lock);
    b->stopping = true;
    pthread_cond_broadcast(&b->work);
    pthread_mutex_unlock(&b->lock);
}

bool uwmp_bridge_stopping(uwmp_bridge_t *b)
{
    pthread_mutex_lock(&b->lock);
    const bool s = b->stopping;
    pthread_mutex_unlock(&b->lock);
    return s;
}

uwmp_err_t uwmp_bridge_set_defaults(uwmp_bridge_t *b, const uwmp_settings_t *defaults,
                                    uwmp_fault_t *fault)
{
    const uwmp_err_t e = uwmp_settings_validate(defaults, fault);
    if (e)
        return e;
    pthread_mutex_lock(&b->lock);
    b->defaults = *defaults;
    pthread_mutex_unlock(&b->lock);
    return UWMP_OK;
}

static int subscribe(uwmp_bridge_t *b, uwmp_channel_t ch, lcm_msg_handler_t handler)
{
    lcm_subscription_t *sub = lcm_subscribe(b->lcm, b->channel[ch], handler, b);
    if (!sub)
        return -1;
    lcm_subscription_set_queue_capacity(sub, UWMP_BRIDGE_LCM_QUEUE);
    return 0;
}

int uwmp_bridge_init(uwmp_bridge_t *b, lcm_t *lcm, const char *prefix, int64_t default_deadline_us,
                     const uwmp_bridge_planner_t *planner)
{
    if (!planner || !planner->set_scene || !planner->scene || !planner->reply_buf ||
        planner->reply_bytes < UWMP_BRIDGE_TX_BYTES || planner->reply_bytes > INT_MAX)
        return -1; /* the active scene and the reply's storage are the planner's (bridge.h) */
    b->lcm = lcm;
    for (int c = 0; c < UWMP_CH_COUNT_; c++)
        if (uwmp_bridge_channel_name(b->channel[c], sizeof b->channel[c], prefix, (uwmp_channel_t)c))
            return -1;
    b->default_deadline_us = default_deadline_us;
    b->max_deadline_us = UWMP_BRIDGE_DEFAULT_MAX_DEADLINE_US;
    b->planner = *planner;
    b->clock = (uwmp_bridge_clock_t){NULL, NULL, NULL};
    b->publish = lcm_publish;
    b->log = NULL;
    pthread_mutex_init(&b->lock, NULL);
    pthread_condattr_t ca;
    pthread_condattr_init(&ca);
    pthread_condattr_setclock(&ca, CLOCK_MONOTONIC);
    pthread_cond_init(&b->work, &ca);
    pthread_condattr_destroy(&ca);
    memset(&b->stats, 0, sizeof b->stats);
    b->stats.scene_id = -1;
    b->stats.last_request_id = -1;
    b->stats.state = UWMP_LCM_PLANNER_STATUS_T_NO_SCENE;
    uwmp_settings_default(&b->defaults);
    b->stopping = false;
    b->have_joints = false;
    b->job_head = b->job_count = 0;
    b->incoming = &b->scene_buf[0];
    b->pending = &b->scene_buf[1];
    b->active = planner->scene;
    b->scene_decoding = b->scene_taking = b->scene_held = false;
    b->pending_event = UWMP_SCENE_NONE;
    b->scene_seq = 0;
    b->scene_rejected = false;
    b->rejected_why[0] = '\0';
    if (subscribe(b, UWMP_CH_SCENE, on_scene) || subscribe(b, UWMP_CH_PLAN_REQUEST, on_request) ||
        subscribe(b, UWMP_CH_JOINT_STATE, on_joint_state))
        return -1;
    return 0;
}

void uwmp_bridge_fini(uwmp_bridge_t *b)
{
    pthread_cond_destroy(&b->work);
    pthread_mutex_destroy(&b->lock);
}
