/* URDF export: it parses (a small scanner here, no XML library), the joint
 * chain is the model's (names, order, limits), composing its origins gives
 * the model's FK, and the collision cylinders are the four link vectors. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "support/uwmp_test.h"

#include "uwmp/arm.h"
#include "uwmp/rng.h"
#include "uwmp/urdf.h"

#define TOL_MM 1e-9 /* FK through the parsed URDF vs the model */
#define TOL_M 1e-12 /* lengths parsed back, metres */
#define MAX_JOINTS_URDF 16
#define MAX_CYLINDERS 8

static char text[1 << 16];
static uwmp_arm_t arm;

typedef struct {
    char name[32], type[16], parent[32], child[32];
    double xyz[3], rpy[3], axis[3], lower, upper;
    int has_limit;
} joint_t;

typedef struct {
    char link[32];
    double xyz[3], rpy[3], radius, length;
} cylinder_t;

typedef struct {
    int num_joints, num_cylinders, num_links;
    joint_t joint[MAX_JOINTS_URDF];
    cylinder_t cyl[MAX_CYLINDERS];
} urdf_t;

/* The value of attribute `name` inside the tag [tag, end), or NULL. */
static const char *attr(const char *tag, const char *end, const char *name, char *out, size_t size)
{
    char key[40];
    snprintf(key, sizeof key, " %s=\"", name);
    const char *p = strstr(tag, key);
    if (!p || p >= end)
        return NULL;
    p += strlen(key);
    const char *q = strchr(p, '"');
    if (!q || q >= end || (size_t)(q - p) >= size)
        return NULL;
    memcpy(out, p, (size_t)(q - p));
    out[q - p] = '\0';
    return out;
}

static int numbers(const char *s, double *v, int n)
{
    char *end;
    for (int i = 0; i < n; i++) {
        v[i] = strtod(s, &end);
        if (end == s)
            return -1;
        s = end;
    }
    while (*s == ' ')
        s++;
    return *s ? -1 : 0;
}

/* The next tag `<name` at or after p, before limit; its end '>' in *end. */
static const char *find_tag(const char *p, const char *limit, const char *name, const char **end)
{
    char key[40];
    snprintf(key, sizeof key, "<%s", name);
    const size_t k = strlen(key);
    for (const char *t = strstr(p, key); t && t < limit; t = strstr(t + 1, key))
        if (t[k] == ' ' || t[k] == '>' || t[k] == '/') {
            *end = strchr(t, '>');
            return *end ? t : NULL;
        }
    return NULL;
}

static void parse_origin(const char *from, const char *limit, double xyz[3], double rpy[3])
{
    const char *end;
    const char *o = find_tag(from, limit, "origin", &end);
    assert_non_null(o);
    char buf[128];
    assert_non_null(attr(o, end, "xyz", buf, sizeof buf));
    assert_int_equal(numbers(buf, xyz, 3), 0);
    assert_non_null(attr(o, end, "rpy", buf, sizeof buf));
    assert_int_equal(numbers(buf, rpy, 3), 0);
}

static void parse(const char *s, urdf_t *u)
{
    memset(u, 0, sizeof *u);
    assert_true(strncmp(s, "<?xml version=\"1.0\"?>", 21) == 0);
    const char *stop = s + strlen(s);
    const char *robot_end;
    const char *robot = find_tag(s, stop, "robot", &robot_end);
    assert_non_null(robot);
    assert_non_null(strstr(s, "</robot>"));
    char buf[128];
    /* Joints, in document order. */
    const char *end;
    for (const char *j = find_tag(s, stop, "joint", &end); j; j = find_tag(end, stop, "joint", &end)) {
        assert_true(u->num_joints < MAX_JOINTS_URDF);
        joint_t *jt = &u->joint[u->num_joints++];
        const char *close = strstr(j, "</joint>");
        assert_non_null(close);
        assert_non_null(attr(j, end, "name", jt->name, sizeof jt->name));
        assert_non_null(attr(j, end, "type", jt->type, sizeof jt->type));
        const char *e2;
        const char *t = find_tag(end, close, "parent", &e2);
        assert_non_null(t);
        assert_non_null(attr(t, e2, "link", jt->parent, sizeof jt->parent));
        t = find_tag(end, close, "child", &e2);
        assert_non_null(t);
        assert_non_null(attr(t, e2, "link", jt->child, sizeof jt->child));
        parse_origin(end, close, jt->xyz, jt->rpy);
        t = find_tag(end, close, "axis", &e2);
        if (t) {
            assert_non_null(attr(t, e2, "xyz", buf, sizeof buf));
            assert_int_equal(numbers(buf, jt->axis, 3), 0);
        }
        t = find_tag(end, close, "limit", &e2);
        if (t) {
            jt->has_limit = 1;
            assert_non_null(attr(t, e2, "lower", buf, sizeof buf));
            jt->lower = strtod(buf, NULL);
            assert_non_null(attr(t, e2, "upper", buf, sizeof buf));
            jt->upper = strtod(buf, NULL);
            assert_non_null(attr(t, e2, "effort", buf, sizeof buf));
            assert_non_null(attr(t, e2, "velocity", buf, sizeof buf));
        }
        end = close;
    }
    /* Links and their collision cylinders. */
    for (const char *l = find_tag(s, stop, "link", &end); l; l = find_tag(end, stop, "link", &end)) {
        char name[32];
        assert_non_null(attr(l, end, "name", name, sizeof name));
        u->num_links++;
        if (end[-1] == '/')
            continue; /* <link name=".."/> */
        const char *close = strstr(end, "</link>");
        assert_non_null(close);
        const char *ce;
        for (const char *c = find_tag(end, close, "collision", &ce); c;
             c = find_tag(ce, close, "collision", &ce)) {
            const char *cclose = strstr(c, "</collision>");
            assert_non_null(cclose);
            assert_true(cclose < close);
            assert_true(u->num_cylinders < MAX_CYLINDERS);
            cylinder_t *cy = &u->cyl[u->num_cylinders++];
            snprintf(cy->link, sizeof cy->link, "%s", name);
            parse_origin(ce, cclose, cy->xyz, cy->rpy);
            const char *ge;
            const char *g = find_tag(ce, cclose, "cylinder", &ge);
            assert_non_null(g);
            assert_non_null(attr(g, ge, "radius", buf, sizeof buf));
            cy->radius = strtod(buf, NULL);
            assert_non_null(attr(g, ge, "length", buf, sizeof buf));
            cy->length = strtod(buf, NULL);
            ce = cclose;
        }
        end = close;
    }
}

static int setup(void **state)
{
    (void)state;
    uwmp_arm_default_pa10(&arm);
    const size_t n = uwmp_urdf_write(&arm, text, sizeof text);
    assert_true(n < sizeof text);
    assert_int_equal(strlen(text), n);
    return 0;
}

static void test_chain_matches_model(void **state)
{
    (void)state;
    urdf_t u;
    parse(text, &u);
    assert_int_equal(u.num_joints, 8);
    assert_int_equal(u.num_links, 9); /* base_link, link1..7, tip */
    for (int i = 0; i < 7; i++) {
        const joint_t *j = &u.joint[i];
        char name[16], parent[16], child[16];
        snprintf(name, sizeof name, "joint%d", i + 1);
        snprintf(parent, sizeof parent, i ? "link%d" : "base_link", i);
        snprintf(child, sizeof child, "link%d", i + 1);
        assert_string_equal(j->name, name);
        assert_string_equal(j->type, "revolute");
        assert_string_equal(j->parent, parent);
        assert_string_equal(j->child, child);
        assert_true(j->has_limit);
        assert_double_equal(j->lower, arm.lower_rad[i], 0); /* written to round-trip */
        assert_double_equal(j->upper, arm.upper_rad[i], 0);
        assert_double_equal(j->axis[2], 1.0, 0);
        /* Origin: DH row i-1's fixed part, in metres. */
        const double d = i ? arm.dh[i - 1].d_mm * 1e-3 : 0.0;
        const double alpha = i ? arm.dh[i - 1].alpha_rad : 0.0;
        assert_double_equal(j->xyz[2], d, TOL_M);
        assert_double_equal(j->rpy[0], alpha, 1e-15);
    }
    assert_string_equal(u.joint[7].name, "tip_joint");
    assert_string_equal(u.joint[7].type, "fixed");
    assert_string_equal(u.joint[7].parent, "link7");
    assert_string_equal(u.joint[7].child, "tip");
    assert_double_equal(u.joint[7].xyz[2], 0.070, TOL_M);
    assert_non_null(strstr(text, "<robot name=\"pa10-7c\">"));
}

/* A pose from URDF's xyz (m -> mm) and rpy. */
static void urdf_pose(const double xyz[3], const double rpy[3], uwmp_pose_t *p)
{
    const double mm[3] = {xyz[0] * 1e3, xyz[1] * 1e3, xyz[2] * 1e3};
    uwmp_pose_from_xyz_rpy(p, mm, rpy);
}

static void test_urdf_fk_equals_model_fk(void **state)
{
    (void)state;
    urdf_t u;
    parse(text, &u);
    uwmp_rng_t rng;
    uwmp_rng_seed(&rng, 12);
    for (int k = 0; k < 200; k++) {
        double q[7];
        for (int i = 0; i < 7; i++)
            q[i] = arm.lower_rad[i] + (arm.upper_rad[i] - arm.lower_rad[i]) * uwmp_rng_uniform(&rng);
        /* Link frames by the URDF rule: child = parent * origin * Rz(q). */
        uwmp_pose_t link[9];
        uwmp_pose_identity(&link[0]);
        for (int i = 0; i < 8; i++) {
            uwmp_pose_t o, turn;
            urdf_pose(u.joint[i].xyz, u.joint[i].rpy, &o);
            uwmp_pose_mul(&link[i], &o, &link[i + 1]);
            if (i < 7) {
                uwmp_pose_from_xyz_rpy(&turn, (const double[3]){0, 0, 0}, (const double[3]){0, 0, q[i]});
                uwmp_pose_mul(&link[i + 1], &turn, &link[i + 1]);
            }
        }
        uwmp_fk_t fk;
        uwmp_arm_fk(&arm, q, NULL, &fk);
        double e_mm, e_rad;
        uwmp_pose_error(&link[8], &fk.frame[8], &e_mm, &e_rad);
        assert_double_equal(e_mm, 0.0, TOL_MM);
        assert_double_equal(e_rad, 0.0, 1e-12);

        /* Each cylinder's axis ends on the model's link points. */
        assert_int_equal(u.num_cylinders, UWMP_ARM_LINKS);
        for (int c = 0; c < u.num_cylinders; c++) {
            const cylinder_t *cy = &u.cyl[c];
            const int l = !strcmp(cy->link, "base_link") ? 0 : atoi(cy->link + 4);
            uwmp_pose_t cp;
            urdf_pose(cy->xyz, cy->rpy, &cp);
            uwmp_pose_mul(&link[l], &cp, &cp);
            const double h = 0.5 * cy->length * 1e3;
            double a[3], b[3];
            uwmp_pose_apply(&cp, (const double[3]){0, 0, -h}, a);
            uwmp_pose_apply(&cp, (const double[3]){0, 0, h}, b);
            for (int i = 0; i < 3; i++) {
                assert_double_equal(a[i], fk.point_mm[c][i], TOL_MM);
                assert_double_equal(b[i], fk.point_mm[c + 1][i], TOL_MM);
            }
        }
    }
}

static void test_cylinders_are_the_link_vectors(void **state)
{
    (void)state;
    urdf_t u;
    parse(text, &u);
    assert_int_equal(u.num_cylinders, 4);
    const double radius_m[4] = {0.060, 0.050, 0.045, 0.040};
    const double length_m[4] = {0.317, 0.450, 0.480, 0.070};
    const char *on[4] = {"link1", "link3", "link5", "link7"};
    for (int m = 0; m < 4; m++) {
        assert_double_equal(u.cyl[m].radius, radius_m[m], TOL_M);
        assert_double_equal(u.cyl[m].length, length_m[m], TOL_M);
        assert_string_equal(u.cyl[m].link, on[m]);
    }
}

static void test_buffer_too_small_truncates(void **state)
{
    (void)state;
    char small[64];
    memset(small, 'x', sizeof small);
    const size_t n = uwmp_urdf_write(&arm, small, sizeof small);
    assert_int_equal(n, strlen(text)); /* the full length, like snprintf */
    assert_int_equal(small[sizeof small - 1], '\0');
    assert_int_equal(strncmp(small, text, sizeof small - 1), 0);
    assert_int_equal(uwmp_urdf_write(&arm, NULL, 0), strlen(text));
}

static void test_tool_offset_moves_tip(void **state)
{
    (void)state;
    uwmp_arm_t a = arm;
    a.tool.t_mm[2] = 100.0;
    static char t2[1 << 16];
    assert_true(uwmp_urdf_write(&a, t2, sizeof t2) < sizeof t2);
    urdf_t u;
    parse(t2, &u);
    assert_double_equal(u.joint[7].xyz[2], 0.170, TOL_M);
    assert_double_equal(u.cyl[3].length, 0.170, TOL_M);
}

/* The frames of the URDF's links at joints q, by the URDF rule child =
 * parent * origin * Rz(q): link[0] base_link, link[i] linkI, link[n+1] tip. */
static void urdf_links(const urdf_t *u, const double q[7], uwmp_pose_t link[9])
{
    uwmp_pose_identity(&link[0]);
    for (int i = 0; i < 8; i++) {
        uwmp_pose_t o, turn;
        urdf_pose(u->joint[i].xyz, u->joint[i].rpy, &o);
        uwmp_pose_mul(&link[i], &o, &link[i + 1]);
        if (i < 7) {
            uwmp_pose_from_xyz_rpy(&turn, (const double[3]){0, 0, 0}, (const double[3]){0, 0, q[i]});
            uwmp_pose_mul(&link[i + 1], &turn, &link[i + 1]);
        }
    }
}

/* A tool offset across the flange puts the last link vector (wrist to
 * tool point) off its link's z axis, in any direction: then the
 * cylinder's rpy must turn the cylinder's z onto it, yaw included
 * (R = Rz(yaw) Ry(pitch), yaw = atan2(dy, dx)). For offsets along +-x,
 * +-y and oblique ones, at random postures, each cylinder's two ends (its
 * origin -+ half its length along its z, through the URDF's own frames)
 * are the model's FK link points. Fails if a cylinder's yaw or pitch is
 * wrong for a link vector with an x or y component (with d = (0, dy, dz)
 * the yaw must be +-pi/2, with dx != 0 atan2(dy, dx)). */
static void test_cylinders_follow_off_axis_link_vectors(void **state)
{
    (void)state;
    const double offsets[][3] = {{30, 0, 100},  {-30, 0, 100}, {0, 40, 100},
                                 {0, -40, 100}, {30, 40, 100}, {-25, 60, -10},
                                 {50, -20, 0},  {0, 35, -80},  {-45, -45, 20}};
    static char t2[1 << 16];
    uwmp_rng_t rng;
    uwmp_rng_seed(&rng, 31);
    for (size_t k = 0; k < sizeof offsets / sizeof offsets[0]; k++) {
        uwmp_arm_t a = arm;
        memcpy(a.tool.t_mm, offsets[k], sizeof a.tool.t_mm);
        uwmp_fault_t f;
        assert_int_equal(uwmp_arm_validate(&a, &f), UWMP_OK);
        assert_true(uwmp_urdf_write(&a, t2, sizeof t2) < sizeof t2);
        urdf_t u;
        parse(t2, &u);
        assert_int_equal(u.num_cylinders, UWMP_ARM_LINKS);
        for (int n = 0; n < 20; n++) {
            double q[7];
            for (int i = 0; i < 7; i++)
                q[i] = a.lower_rad[i] + (a.upper_rad[i] - a.lower_rad[i]) * uwmp_rng_uniform(&rng);
            uwmp_pose_t link[9];
            urdf_links(&u, q, link);
            uwmp_fk_t fk;
            uwmp_arm_fk(&a, q, NULL, &fk);
            for (int c = 0; c < u.num_cylinders; c++) {
                const cylinder_t *cy = &u.cyl[c];
                const int l = !strcmp(cy->link, "base_link") ? 0 : atoi(cy->link + 4);
                uwmp_pose_t cp;
                urdf_pose(cy->xyz, cy->rpy, &cp);
                uwmp_pose_mul(&link[l], &cp, &cp);
                const double h = 0.5 * cy->length * 1e3;
                double e0[3], e1[3];
                uwmp_pose_apply(&cp, (const double[3]){0, 0, -h}, e0);
                uwmp_pose_apply(&cp, (const double[3]){0, 0, h}, e1);
                for (int i = 0; i < 3; i++)
                    if (fabs(e0[i] - fk.point_mm[c][i]) > TOL_MM ||
                        fabs(e1[i] - fk.point_mm[c + 1][i]) > TOL_MM)
                        fail_msg("tool offset (%g, %g, %g), cylinder %d (rpy %g %g %g): ends (%.3f %.3f "
                                 "%.3f) - "
                                 "(%.3f %.3f %.3f), link points (%.3f %.3f %.3f) - (%.3f %.3f %.3f)",
                                 offsets[k][0], offsets[k][1], offsets[k][2], c + 1, cy->rpy[0],
                                 cy->rpy[1], cy->rpy[2], e0[0], e0[1], e0[2], e1[0], e1[1], e1[2],
                                 fk.point_mm[c][0], fk.point_mm[c][1], fk.point_mm[c][2],
                                 fk.point_mm[c + 1][0], fk.point_mm[c + 1][1], fk.point_mm[c + 1][2]);
            }
        }
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_chain_matches_model),
        cmocka_unit_test(test_urdf_fk_equals_model_fk),
        cmocka_unit_test(test_cylinders_are_the_link_vectors),
        cmocka_unit_test(test_buffer_too_small_truncates),
        cmocka_unit_test(test_tool_offset_moves_tip),
        cmocka_unit_test(test_cylinders_follow_off_axis_link_vectors),
    };
    return cmocka_run_group_tests(tests, setup, NULL);
}
