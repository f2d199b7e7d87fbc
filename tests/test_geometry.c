/* Adversarial geometry, through the collision functions of collide.h and
 * path.h and end to end through uwmp_planner_plan (issue 17, part 3). The
 * truth is tests/support/check_plan.c (exact closest-pair distances over
 * the scene's own cubes); the planner's code is only under test.
 *
 *   - the checker itself against dense sampling (so the truth is true);
 *   - tangent contact: a capsule exactly its radius from a face, an edge, a
 *     corner is in contact (clearance 0); 1e-6 mm farther it is clear; and
 *     the same at a margin m: exactly m keeps it, m - 1e-6 does not; and
 *     through the planner, a cube tangent to the base link;
 *   - clear end points hiding a blocked segment: a capsule through a cube,
 *     a radius-0 segment touching only an edge, a tip-path segment between
 *     clear cube centres, and start/goal in adjacent planes;
 *   - a wall with a window one cube wider than the tool (and one as wide);
 *   - obstacles on and across the workspace bounds and at the grid's first
 *     and last cubes;
 *   - 0, 1, 8, 9 and 4096 domains: the same near obstacles plus far ones
 *     leave every clearance of a fixed capsule, and a whole plan, as they
 *     were.
 * Each test says what makes it fail. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "support/check_plan.h"
#include "support/uwmp_test.h"
#include "support/scene_build.h"
#include "uwmp/collide.h"
#include "uwmp/path.h"
#include "uwmp/planner.h"

static uwmp_planner_t planner;
static uwmp_workspace_t ws;
static uwmp_scene_t scene, scene2;
static chk_obstacles_t obs;
static uwmp_trajectory_t kept;

static const double DOWN[3] = {0.0, 3.14159265358979323846, 0.0};

static void small_scene(double cube, double lo, double hi)
{
    uwmp_scene_default(&scene);
    scene.cube_mm = cube;
    for (int a = 0; a < 3; a++) {
        scene.bounds_min_mm[a] = lo;
        scene.bounds_max_mm[a] = hi;
    }
}

/* The Table I workspace (bounds -1000..1000, -1000..1000, -200..1200). */
static void arm_scene(void)
{
    uwmp_scene_default(&scene);
    scene.cube_mm = 10.0;
    const double lo[3] = {-1000, -1000, -200}, hi[3] = {1000, 1000, 1200};
    memcpy(scene.bounds_min_mm, lo, sizeof lo);
    memcpy(scene.bounds_max_mm, hi, sizeof hi);
}

static void add_cube(uwmp_scene_t *s, int32_t i, int32_t j, int32_t k)
{
    int32_t *q = s->cubes[s->num_cubes++];
    q[0] = i;
    q[1] = j;
    q[2] = k;
}

static void add_box(uwmp_scene_t *s, double x0, double y0, double z0, double x1, double y1, double z1)
{
    test_add_box(s, x0, y0, z0, x1, y1, z1);
}

static void build(const uwmp_scene_t *s)
{
    uwmp_fault_t f;
    if (uwmp_ws_build(&ws, s, NULL, &f) != UWMP_OK)
        fail_msg("ws build: %s: %s", f.field, f.message);
    if (!chk_obstacles(s, &obs))
        fail_msg("too many obstacles for the checker");
}

static uwmp_capsule_t cap_of(const double p0[3], const double p1[3], double r)
{
    uwmp_capsule_t c;
    memcpy(c.p0_mm, p0, sizeof c.p0_mm);
    memcpy(c.p1_mm, p1, sizeof c.p1_mm);
    c.radius_mm = r;
    return c;
}

/* The truth for the current scene. */
static double truth(const uwmp_capsule_t *c)
{
    return chk_segment_distance(&obs, c->p0_mm, c->p1_mm) - c->radius_mm;
}

/* ---- the checker against dense sampling ---- */

static double ternary_d2(const double p0[3], const double p1[3], const double lo[3], const double hi[3])
{
    double a = 0, b = 1, best = INFINITY;
    for (int it = 0; it < 200; it++) {
        const double m[2] = {a + (b - a) / 3, b - (b - a) / 3};
        double f[2];
        for (int k = 0; k < 2; k++) {
            double p[3];
            for (int x = 0; x < 3; x++)
                p[x] = p0[x] + m[k] * (p1[x] - p0[x]);
            f[k] = chk_point_box_d2(p, lo, hi);
            best = f[k] < best ? f[k] : best;
        }
        if (f[0] < f[1])
            b = m[1];
        else
            a = m[0];
    }
    const double e0 = chk_point_box_d2(p0, lo, hi), e1 = chk_point_box_d2(p1, lo, hi);
    best = e0 < best ? e0 : best;
    return e1 < best ? e1 : best;
}

/* Fails if the checker's exact distance disagrees with a ternary search
 * over the segment (convex in t) by more than 1e-6 mm on 20000 random
 * segment-box pairs (segments through, along, beside, degenerate), or if
 * blocks and cube-by-cube brute force disagree. */
static void test_checker_is_exact(void **state)
{
    (void)state;
    chk_rng_t r = {12345};
    for (int n = 0; n < 20000; n++) {
        double lo[3], hi[3], p0[3], p1[3];
        for (int a = 0; a < 3; a++) {
            lo[a] = chk_uniform(&r, -50, 50);
            hi[a] = lo[a] + chk_uniform(&r, 0, 40);
            p0[a] = chk_uniform(&r, -100, 100);
            p1[a] = chk_uniform(&r, -100, 100);
        }
        const int kind = n % 5;
        if (kind == 1)
            memcpy(p1, p0, sizeof p1); /* a point */
        if (kind == 2)
            p1[0] = p0[0], p1[1] = p0[1]; /* along z */
        if (kind == 3) {                  /* in a face's plane */
            p0[2] = p1[2] = hi[2];
        }
        const double e = sqrt(chk_seg_box_d2(p0, p1, lo, hi)), s = sqrt(ternary_d2(p0, p1, lo, hi));
        if (!(e <= s + 1e-9 && s - e <= 1e-6))
            fail_msg("pair %d: exact %.12f, sampled %.12f", n, e, s);
    }
    /* blocks against cube by cube */
    arm_scene();
    add_box(&scene, 100, -200, 300, 155, -130, 342);
    add_box(&scene, 120, -150, 320, 180, -100, 360);
    add_cube(&scene, 5, -30, 40);
    assert_true(chk_obstacles(&scene, &obs));
    for (int n = 0; n < 2000; n++) {
        double p0[3], p1[3];
        for (int a = 0; a < 3; a++) {
            p0[a] = chk_uniform(&r, -100, 400) - (a == 1 ? 300 : 0);
            p1[a] = chk_uniform(&r, -100, 400) - (a == 1 ? 300 : 0);
        }
        const double b = chk_segment_distance(&obs, p0, p1),
                     c = chk_segment_distance_per_cube(&obs, p0, p1);
        if (fabs(b - c) > 1e-9)
            fail_msg("segment %d: blocks %.12f, cubes %.12f", n, b, c);
    }
}

/* ---- tangent contact ---- */

typedef struct {
    const char *name;
    double p0[3], p1[3]; /* at exactly distance d from the cube [0, 10]^3 */
    double dir[3];       /* unit: moving along it increases the distance */
    double d;            /* the distance (the radius at tangency) */
} tangent_t;

/* Face x = 10 (a segment parallel to it), edge x = y = 10 (3-4-5 and
 * 9-12-15 offsets), corner (10, 10, 10) (2-3-6-7 and 12-8-9-17 offsets):
 * every distance is exact in binary. */
static tangent_t tangent(int shape, double d)
{
    tangent_t t;
    memset(&t, 0, sizeof t);
    if (shape == 0) {
        t.name = "face";
        const double p0[3] = {10 + d, 3, -20}, p1[3] = {10 + d, 3, 30}, u[3] = {1, 0, 0};
        memcpy(t.p0, p0, sizeof p0), memcpy(t.p1, p1, sizeof p1), memcpy(t.dir, u, sizeof u);
    } else if (shape == 1) {
        t.name = "edge";
        const double a = d == 5 ? 3 : 9, b = d == 5 ? 4 : 12; /* d = 5 or 15 */
        const double p0[3] = {10 + a, 10 + b, -20}, p1[3] = {10 + a, 10 + b, 30},
                     u[3] = {a / d, b / d, 0};
        memcpy(t.p0, p0, sizeof p0), memcpy(t.p1, p1, sizeof p1), memcpy(t.dir, u, sizeof u);
    } else {
        t.name = "corner";
        const double a = d == 7 ? 2 : 12, b = d == 7 ? 3 : 8, c = d == 7 ? 6 : 9; /* d = 7 or 17 */
        const double p0[3] = {10 + a, 10 + b, 10 + c}, p1[3] = {10 + 6 * a, 10 + 6 * b, 10 + 6 * c};
        const double u[3] = {a / d, b / d, c / d};
        memcpy(t.p0, p0, sizeof p0), memcpy(t.p1, p1, sizeof p1), memcpy(t.dir, u, sizeof u);
    }
    t.d = d;
    return t;
}

static uwmp_capsule_t moved(const tangent_t *t, double by, double r)
{
    double p0[3], p1[3];
    for (int a = 0; a < 3; a++) {
        p0[a] = t->p0[a] + t->dir[a] * by;
        p1[a] = t->p1[a] + t->dir[a] * by;
    }
    return cap_of(p0, p1, r);
}

/* Fails if, at exact tangency (distance = radius), any of
 * uwmp_capsule_distance_mm, uwmp_link_clearance, uwmp_capsule_check,
 * uwmp_capsule_contact (GJK) misses the contact or the clearance is not 0
 * (within 1e-12 mm); if 1e-6 mm farther the exact functions still say
 * contact or a clearance outside (0, 2e-6]; if 1e-6 mm nearer anything
 * says clear; if GJK says contact 0.021 mm (> its documented 2 tau) away;
 * or if a margin m is not kept at exactly m or kept at m - 1e-6. */
static void test_tangent_contact(void **state)
{
    (void)state;
    small_scene(10.0, -200, 200);
    add_cube(&scene, 0, 0, 0);
    build(&scene);
    static const double radius[3] = {5, 5, 7};
    for (int shape = 0; shape < 3; shape++) {
        const double r = radius[shape];
        const tangent_t t = tangent(shape, r);
        /* at tangency */
        uwmp_capsule_t c = moved(&t, 0.0, r);
        assert_double_equal(truth(&c), 0.0, 1e-12);
        uwmp_link_distance_t ld;
        const double d = uwmp_capsule_distance_mm(&ws, &c, &ld);
        if (!(d <= 0.0 && d >= -1e-12))
            fail_msg("%s tangent: uwmp_capsule_distance_mm %.17g, expected 0", t.name, d);
        assert_int_equal(ld.pattern, UWMP_FIG9_CONTACT);
        uwmp_clearance_t cl;
        const double lc = uwmp_link_clearance(&ws, &c, -INFINITY, 10.0, 100.0, &cl);
        if (!(cl.exact && lc <= 0.0 && lc >= -1e-12) || uwmp_clearance_keeps(lc, 0.0))
            fail_msg("%s tangent: uwmp_link_clearance %.17g (exact %d), expected exactly 0 and contact",
                     t.name, lc, cl.exact);
        uwmp_link_check_t ck;
        if (!uwmp_capsule_check(&ws, &c, 0.0, &ck))
            fail_msg("%s tangent: uwmp_capsule_check says clear (%.17g)", t.name, ck.clearance_mm);
        uwmp_contact_t ct;
        if (!uwmp_capsule_contact(&ws, &c, &ct))
            fail_msg("%s tangent: GJK (uwmp_capsule_contact) misses the contact", t.name);
        /* 1e-6 mm farther: clear */
        c = moved(&t, 1e-6, r);
        const double tr = truth(&c);
        assert_true(tr > 0.0 && tr <= 2e-6);
        const double d2 = uwmp_capsule_distance_mm(&ws, &c, &ld);
        if (!(d2 > 0.0 && d2 <= 2e-6) || ld.pattern == UWMP_FIG9_CONTACT)
            fail_msg("%s 1e-6 mm away: uwmp_capsule_distance_mm %.17g (pattern %d), expected in (0, "
                     "2e-6]",
                     t.name, d2, ld.pattern);
        const double lc2 = uwmp_link_clearance(&ws, &c, -INFINITY, 10.0, 100.0, &cl);
        if (!(cl.exact && lc2 > 0.0 && lc2 <= 2e-6) || !uwmp_clearance_keeps(lc2, 0.0))
            fail_msg("%s 1e-6 mm away: uwmp_link_clearance %.17g (exact %d), expected clear", t.name,
                     lc2, cl.exact);
        if (uwmp_capsule_check(&ws, &c, 0.0, &ck))
            fail_msg("%s 1e-6 mm away: uwmp_capsule_check says contact (%.17g)", t.name,
                     ck.clearance_mm);
        /* 1e-6 mm nearer: contact everywhere */
        c = moved(&t, -1e-6, r);
        if (uwmp_capsule_distance_mm(&ws, &c, &ld) > 0.0 ||
            uwmp_clearance_keeps(uwmp_link_clearance(&ws, &c, -INFINITY, 10.0, 100.0, &cl), 0.0) ||
            !uwmp_capsule_check(&ws, &c, 0.0, &ck) || !uwmp_capsule_contact(&ws, &c, &ct))
            fail_msg("%s 1e-6 mm inside: some function says clear", t.name);
        /* GJK's documented band: clear beyond 2 tau */
        c = moved(&t, 2 * UWMP_COLLIDE_GJK_INFLATE * scene.cube_mm + 1e-3, r);
        if (uwmp_capsule_contact(&ws, &c, &ct))
            fail_msg("%s %.3f mm away: GJK says contact", t.name, truth(&c));
        /* a margin m = 10: kept at exactly m, not at m - 1e-6 */
        const double m = 10.0;
        const tangent_t tm = tangent(shape, r + m);
        c = moved(&tm, 0.0, r);
        assert_double_equal(truth(&c), m, 1e-12);
        const double at = uwmp_link_clearance(&ws, &c, -INFINITY, m, 100.0, &cl);
        if (!uwmp_clearance_keeps(at, m))
            fail_msg("%s at exactly %.0f mm: uwmp_link_clearance %.17g does not keep the margin", t.name,
                     m, at);
        c = moved(&tm, -1e-6, r);
        const double below = uwmp_link_clearance(&ws, &c, -INFINITY, m, 100.0, &cl);
        if (uwmp_clearance_keeps(below, m) || !cl.exact)
            fail_msg("%s at %.0f mm - 1e-6: uwmp_link_clearance %.17g (exact %d) keeps the margin",
                     t.name, m, below, cl.exact);
    }
}

/* ---- clear end points, blocked segment ---- */

/* Fails if a capsule whose ends are 50 mm from a cube but whose middle
 * runs through it, or a radius-0 segment touching only a cube's edge, is
 * reported clear by any function; if the edge-touching segment 1e-6 mm
 * off is not clear; or if uwmp_segment_clear passes a tip segment between
 * two cube centres that clear the margin while the segment does not (or
 * fails one that keeps it). */
static void test_clear_ends_blocked_segment(void **state)
{
    (void)state;
    small_scene(10.0, -200, 200);
    add_cube(&scene, 0, 0, 0);
    build(&scene);
    const double a[3] = {-50, 5, 5}, b[3] = {60, 5, 5};
    uwmp_capsule_t c = cap_of(a, b, 1.0);
    uwmp_link_distance_t ld;
    uwmp_clearance_t cl;
    uwmp_link_check_t ck;
    uwmp_contact_t ct;
    assert_double_equal(truth(&c), -1.0, 1e-12);
    const double d = uwmp_capsule_distance_mm(&ws, &c, &ld);
    assert_double_equal(d, -1.0, 1e-9);
    assert_true(uwmp_link_clearance(&ws, &c, -INFINITY, 10.0, 100.0, &cl) <= 0.0);
    assert_true(uwmp_capsule_check(&ws, &c, 0.0, &ck));
    assert_true(uwmp_capsule_contact(&ws, &c, &ct));
    /* a segment touching only the edge x = y = 10, radius 0 */
    const double e0[3] = {0, 20, 5}, e1[3] = {20, 0, 5};
    c = cap_of(e0, e1, 0.0);
    assert_double_equal(truth(&c), 0.0, 1e-12);
    if (uwmp_capsule_distance_mm(&ws, &c, &ld) > 0.0)
        fail_msg("a segment touching an edge: uwmp_capsule_distance_mm %.17g > 0",
                 uwmp_capsule_distance_mm(&ws, &c, &ld));
    assert_false(uwmp_clearance_keeps(uwmp_link_clearance(&ws, &c, -INFINITY, 10.0, 100.0, &cl), 0.0));
    assert_true(uwmp_capsule_check(&ws, &c, 0.0, &ck));
    const double s = 1e-6 / sqrt(2.0);
    const double f0[3] = {e0[0] + s, e0[1] + s, 5}, f1[3] = {e1[0] + s, e1[1] + s, 5};
    c = cap_of(f0, f1, 0.0);
    const double off = uwmp_capsule_distance_mm(&ws, &c, &ld);
    if (!(off > 0.0 && off < 2e-6))
        fail_msg("the edge-touching segment 1e-6 mm off: %.17g", off);
    assert_false(uwmp_capsule_check(&ws, &c, 0.0, &ck));

    /* tip segments between cube centres (path.h), clearance 50 */
    const int32_t through_a[3] = {-6, 0, 0},
                  through_b[3] = {6, 0, 0}; /* centres 55 mm away, segment through */
    const int32_t over_a[3] = {-6, 0, 5}, over_b[3] = {6, 0, 5}; /* 45 mm over the cube's top */
    const int32_t high_a[3] = {-6, 0, 6}, high_b[3] = {6, 0, 6}; /* 55 mm over it */
    const int32_t *pairs[3][2] = {{through_a, through_b}, {over_a, over_b}, {high_a, high_b}};
    for (int k = 0; k < 3; k++) {
        double p[3], q[3];
        uwmp_ws_cube_centre_mm(&ws, pairs[k][0], p);
        uwmp_ws_cube_centre_mm(&ws, pairs[k][1], q);
        const bool ends_clear = chk_segment_distance(&obs, p, p) >= 50 &&
                                chk_segment_distance(&obs, q, q) >= 50;
        assert_true(ends_clear);
        const bool want = chk_segment_distance(&obs, p, q) >= 50.0;
        assert_int_equal(want, k == 2);
        if (uwmp_segment_clear(&ws, pairs[k][0], pairs[k][1], 50.0) != want)
            fail_msg("tip segment %d: uwmp_segment_clear says %s, the segment is %.3f mm from the cube",
                     k, want ? "blocked" : "clear", chk_segment_distance(&obs, p, q));
    }
}

/* ---- end to end helpers ---- */

static void plan_setup(const uwmp_scene_t *s)
{
    uwmp_fault_t f;
    assert_int_equal(uwmp_planner_init(&planner, NULL, &f), UWMP_OK);
    if (uwmp_planner_set_scene(&planner, s, &f) != UWMP_OK)
        fail_msg("set_scene: %s: %s", f.field, f.message);
    assert_true(chk_obstacles(s, &obs));
}

static void request_at(uwmp_request_t *r, const double start[3], const double goal[3])
{
    uwmp_request_default(r);
    memcpy(r->start_mm, start, sizeof r->start_mm);
    memcpy(r->goal_mm, goal, sizeof r->goal_mm);
    memcpy(r->start_rpy, DOWN, sizeof DOWN);
    memcpy(r->goal_rpy, DOWN, sizeof DOWN);
    r->deadline_us = 20000000;
}

/* Plan; on OK run the checker (reported clearance included) into the
 * test's report, judged by checks_done() at the end of the test (so that a
 * violation does not hide the test's other findings). */
static chk_report_t geo_rep;

static void checks_begin(void)
{
    chk_report_init(&geo_rep);
}

static void checks_done(const char *test)
{
    if (!chk_report_total(&geo_rep))
        return;
    printf("geometry: %s: the checker on its OK plans:\n", test);
    chk_report_print(&geo_rep, stdout);
    fflush(stdout);
    fail_msg("%s: %lld property violations in OK plans (above)", test,
             (long long)chk_report_total(&geo_rep));
}

static uwmp_status_t plan_checked(const uwmp_scene_t *s, const uwmp_request_t *r, const char *tag)
{
    const uwmp_status_t st = uwmp_planner_plan(&planner, r, NULL);
    if (st != UWMP_STATUS_OK)
        return st;
    chk_model_t m;
    chk_model_init(&m, &planner.arm, s, &obs);
    chk_options_t opt;
    chk_options_default(&opt);
    chk_trajectory(&m, &opt, r, &planner.traj, tag, &geo_rep);
    return st;
}

static void expect(const char *tag, uwmp_status_t got, uwmp_status_t want)
{
    if (got != want)
        fail_msg("%s: %s (\"%s\"), expected %s", tag, uwmp_status_name(got), planner.traj.message,
                 uwmp_status_name(want));
}

static void expect_not_ok(const char *tag, uwmp_status_t got)
{
    if (got == UWMP_STATUS_OK)
        fail_msg("%s: OK, expected a failure status", tag);
}

/* Table I's start and goal (cube centres), which plan OK without
 * obstacles at every margin. */
static const double T1_START[3] = {405, -295, 605}, T1_GOAL[3] = {255, -795, 155};

/* ---- tangent contact through the planner ---- */

/* The base link (base -> shoulder, radius 60) is the same segment in every
 * posture: z from 0 to 317 mm above the base. A cube beside it at exactly
 * the radius (its face, its edge, its corner) touches it in every posture:
 * START_BLOCKED at margin 0. 1e-6 mm farther (the base moved): not
 * blocked. At margin 10: a cube at exactly 70 mm keeps the margin (not
 * blocked), 1e-6 mm nearer is START_BLOCKED. 1.5 mm beyond the margin the
 * plan is OK (the motion check is documented conservative by at most
 * UWMP_MOTION_STEP_MM = 1 mm; the base link never moves, so the plan of the
 * scene without the cube is a solution, which the checker confirms), and
 * waypoint 0 reports that clearance to 0.1 mm. Fails on any other outcome,
 * or if an OK plan breaks a property of the checker. (Not blocked but not
 * planned, within the 1 mm, is printed: documented conservatism.) */
static void test_tangent_through_the_planner(void **state)
{
    (void)state;
    checks_begin();
    static uwmp_request_t r;
    /* for distance D: the cube and base position, per shape */
    for (int k = 0; k < 2; k++) {
        const double margin = k ? 10.0 : 0.0, r1 = 60.0, D = r1 + margin;
        for (int shape = 0; shape < 3; shape++)
            for (int away = -1; away <= 2; away++) {
                if (away == -1 && k == 0)
                    continue; /* inside at margin 0 is the tangent case's job */
                arm_scene();
                double off[3] = {0, 0, 0}; /* the base, mm */
                int32_t cube[3];
                double u[3] = {0, 0, 0};
                if (shape == 0) { /* face x = 60 of cube (6, -1, 10) */
                    cube[0] = 6, cube[1] = -1, cube[2] = 10;
                    off[0] = 60 - D;
                    u[0] = -1;
                } else if (shape ==
                           1) { /* edge (40, 50) of cube (4, 5, 10): offsets 36-48-60 or 42-56-70 */
                    cube[0] = 4, cube[1] = 5, cube[2] = 10;
                    const double a = D == 60 ? 36 : 42, b = D == 60 ? 48 : 56;
                    off[0] = 40 - a, off[1] = 50 - b;
                    u[0] = -a / D, u[1] = -b / D;
                } else { /* corner (20, 40, -40) below the base: 20-40-40-60 or 20-30-60-70 */
                    const double a = 20, b = D == 60 ? 40 : 30, c = D == 60 ? 40 : 60;
                    cube[0] = 2, cube[1] = D == 60 ? 4 : 3, cube[2] = D == 60 ? -5 : -7;
                    off[0] = cube[0] * 10.0 - a, off[1] = cube[1] * 10.0 - b,
                    off[2] = (cube[2] + 1) * 10.0 + c;
                    u[0] = -a / D, u[1] = -b / D, u[2] = c / D;
                }
                const double by = away == 2 ? 1.5 : away * 1e-6;
                for (int a = 0; a < 3; a++)
                    scene.base_pose[a] = off[a] + u[a] * by;
                add_cube(&scene, cube[0], cube[1], cube[2]);
                plan_setup(&scene);
                /* the checker agrees on the geometry */
                const double p0[3] = {scene.base_pose[0], scene.base_pose[1], scene.base_pose[2]};
                const double p1[3] = {p0[0], p0[1], p0[2] + 317.0};
                const double cl = chk_segment_distance(&obs, p0, p1) - r1;
                assert_double_equal(cl, margin + by, 1e-9);
                request_at(&r, T1_START, T1_GOAL);
                for (int a = 0; a < 3; a++) {
                    r.start_mm[a] += scene.base_pose[a];
                    r.goal_mm[a] += scene.base_pose[a];
                }
                r.settings.link_clearance_min_mm = margin;
                char tag[96];
                snprintf(tag, sizeof tag,
                         "%s of a cube at %.0f mm %+g mm from the base link, margin %.0f",
                         shape == 0   ? "face"
                         : shape == 1 ? "edge"
                                      : "corner",
                         D, by, margin);
                const uwmp_status_t st = plan_checked(&scene, &r, tag);
                const bool blocked = k == 0 ? away == 0 : away == -1;
                if (blocked) {
                    expect(tag, st, UWMP_STATUS_START_BLOCKED);
                } else if (away == 2) {
                    /* the solution without the cube: OK, and it clears the cube by the margin */
                    static uwmp_scene_t bare;
                    memcpy(&bare, &scene, sizeof bare);
                    bare.num_cubes = 0;
                    static chk_obstacles_t none;
                    assert_true(chk_obstacles(&bare, &none));
                    uwmp_fault_t f;
                    assert_int_equal(uwmp_planner_set_scene(&planner, &bare, &f), UWMP_OK);
                    expect("without the cube", uwmp_planner_plan(&planner, &r, NULL), UWMP_STATUS_OK);
                    chk_model_t m;
                    chk_model_init(&m, &planner.arm, &scene, &obs);
                    double worst = INFINITY;
                    for (int32_t i = 0; i < planner.traj.num_waypoints; i++) {
                        worst = fmin(worst, chk_arm_clearance(&m, planner.traj.waypoint[i].joints_rad,
                                                              false, NULL));
                        if (i)
                            worst = fmin(
                                worst, chk_motion_clearance(&m, planner.traj.waypoint[i - 1].joints_rad,
                                                            planner.traj.waypoint[i].joints_rad, 0.5,
                                                            NULL, NULL));
                    }
                    if (!(worst >= margin + 1.0))
                        fail_msg("%s: the plan without the cube keeps only %.6f mm from it", tag, worst);
                    assert_int_equal(uwmp_planner_set_scene(&planner, &scene, &f), UWMP_OK);
                    const uwmp_status_t again = plan_checked(&scene, &r, tag);
                    expect(tag, again, UWMP_STATUS_OK);
                    assert_double_equal(planner.traj.waypoint[0].clearance_mm, cl, 0.1);
                } else {
                    if (st == UWMP_STATUS_START_BLOCKED)
                        fail_msg("%s: START_BLOCKED (\"%s\")", tag, planner.traj.message);
                    if (st == UWMP_STATUS_OK)
                        assert_double_equal(planner.traj.waypoint[0].clearance_mm, cl, 0.1);
                    else
                        printf("geometry: %s: %s (\"%s\"): not blocked, not planned\n", tag,
                               uwmp_status_name(st), planner.traj.message);
                }
            }
    }
    checks_done("tangent_through_the_planner");
}

/* Start and goal in adjacent planes (two points: the tip goes straight
 * from one to the other). A cube row 45 mm below the middle of that
 * segment, 64 mm from both ends: the segment breaks clearance_min_mm 50
 * though both ends keep it: not OK (NO_PATH; NO_POSTURE is let pass, an
 * arm-aware search may find no chain first). 55 mm below: OK. Fails if the
 * first plans OK (only the ends were checked) or says anything else, if
 * the second does not plan OK, or if an OK plan breaks a property. */
static void test_adjacent_planes_hidden_obstacle(void **state)
{
    (void)state;
    checks_begin();
    static uwmp_request_t r;
    for (int k = 0; k < 2; k++) {
        const double h = k ? 55.0 : 45.0;
        arm_scene();
        add_box(&scene, 450, -310, 605 - h - 10, 460, -290, 605 - h);
        plan_setup(&scene);
        const double start[3] = {405, -295, 605}, goal[3] = {505, -305, 605};
        request_at(&r, start, goal);
        r.settings.link_clearance_min_mm = 0.0; /* the tool's sphere is 5 mm over the cubes at 45 */
        r.settings.max_joint_step_rad = 1.5;    /* one 100 mm step: this is about the tip path */
        assert_true(chk_segment_distance(&obs, start, start) > 60 &&
                    chk_segment_distance(&obs, goal, goal) > 60);
        assert_double_equal(chk_segment_distance(&obs, start, goal), h, 1e-9);
        char tag[80];
        snprintf(tag, sizeof tag, "adjacent planes, cubes %.0f mm below the segment", h);
        const uwmp_status_t st = plan_checked(&scene, &r, tag);
        printf("geometry: %s: %s%s%s\n", tag, uwmp_status_name(st), st ? ": " : "",
               st ? planner.traj.message : "");
        if (k == 1)
            expect(tag, st, UWMP_STATUS_OK);
        else if (st != UWMP_STATUS_NO_PATH && st != UWMP_STATUS_NO_POSTURE)
            fail_msg("%s: %s (\"%s\"), expected NO_PATH (or NO_POSTURE)", tag, uwmp_status_name(st),
                     planner.traj.message);
    }
    checks_done("adjacent_planes_hidden_obstacle");
}

/* ---- a wall with a window ---- */

/* A horizontal plate (one cube thick, z 300..310) with a square window;
 * the tip goes straight down through it (sweep axis z, tool pointing
 * down): only the tool link (radius 40 mm) passes the window.
 * The goal is 35 mm below the plate (clearance_min_mm 30), so the tool
 * link (tip to wrist, 70 mm) is in the window there.
 *   window 90 mm (one cube wider than the tool's 80), the tip's column at
 *     its centre: the tool keeps 5 mm: OK at margin 0 (and the checker
 *     passes); not OK at margin 10;
 *   window 80 mm (as wide as the tool): the tip path still fits (35 mm from
 *     the edges), the tool cannot pass: not OK at margin 0.
 * Fails on any other outcome, or if an OK plan breaks a property. */
static void test_window_one_cube_wider_than_the_tool(void **state)
{
    (void)state;
    checks_begin();
    static uwmp_request_t r;
    for (int v = 0; v < 3; v++) {
        const double w = v == 2 ? 80.0 : 90.0, margin = v == 1 ? 10.0 : 0.0, cmin = 30.0;
        const double x0 = 410, y0 = -390, x1 = x0 + w, y1 = y0 + w, z0 = 300, z1 = 310;
        arm_scene();
        add_box(&scene, 250, -550, z0, x0, -140, z1); /* left */
        add_box(&scene, x1, -550, z0, 660, -140, z1); /* right */
        add_box(&scene, x0, -550, z0, x1, y0, z1);    /* front */
        add_box(&scene, x0, y1, z0, x1, -140, z1);    /* back */
        plan_setup(&scene);
        /* the column: the window's centre cube (90) or the cube beside the centre (80) */
        const double cx = v == 2 ? 445 : 455, cy = v == 2 ? -355 : -345;
        const double start[3] = {cx, cy, 455}, goal[3] = {cx, cy, 265};
        request_at(&r, start, goal);
        r.settings.sweep_axis = UWMP_SWEEP_Z;
        r.settings.clearance_min_mm = cmin;
        r.settings.link_clearance_min_mm = margin;
        /* the geometry as stated: the tool's axis 45 (or 35) mm from the window's edge */
        const double tip[3] = {cx, cy, 265}, wrist[3] = {cx, cy, 335};
        const double tool = chk_segment_distance(&obs, tip, wrist) - planner.arm.link_radius_mm[3];
        assert_double_equal(tool, v == 2 ? -5.0 : 5.0, 1e-9);
        char tag[96];
        snprintf(tag, sizeof tag, "window %.0f mm, margin %.0f, clearance_min %.0f", w, margin, cmin);
        const uwmp_status_t st = plan_checked(&scene, &r, tag);
        printf("geometry: %s: %s%s%s\n", tag, uwmp_status_name(st), st ? ": " : "",
               st ? planner.traj.message : "");
        if (v == 0)
            expect(tag, st, UWMP_STATUS_OK);
        else
            expect_not_ok(tag, st);
    }
    checks_done("window_one_cube_wider_than_the_tool");
}

/* ---- the bounds and the grid's ends ---- */

/* Boxes across, on and just inside the bounds, boxes ending on a cube
 * face, cubes at the grid's first and last index: the workspace marks
 * exactly the cubes the rule of problem-format.md says (the checker's
 * reading), and capsules by them, inside and outside the bounds, get the
 * exact clearance from uwmp_capsule_distance_mm and uwmp_link_clearance.
 * Then a plan with all of that around a solvable scene is OK and passes the
 * checker. Fails on any mismatch. */
static void test_bounds_and_grid_ends(void **state)
{
    (void)state;
    checks_begin();
    arm_scene();
    add_box(&scene, 990, -100, 0, 1100, -50, 40);          /* across x max: cubes 99 only */
    add_box(&scene, 1000, 100, 0, 1100, 150, 40);          /* on x max from outside: nothing */
    add_box(&scene, -1100, 300, -250, -980, 340, -180);    /* across x min and z min */
    add_box(&scene, 500, 500, 500, 520, 520, 520);         /* on cube faces: 2 x 2 x 2 */
    add_box(&scene, 505, 600, 505, 515, 610, 515);         /* faces inside cubes: 2 x 1 x 2 */
    add_box(&scene, -1000, -1000, 1190, 1000, 1000, 1200); /* the whole top layer */
    add_cube(&scene, -100, -100, -20);                     /* the grid's first cube */
    add_cube(&scene, 99, 99, 119);                         /* and its last */
    build(&scene);
    assert_int_equal(ws.grid_lo[0], -100);
    assert_int_equal(ws.grid_hi[2], 119);
    int64_t mism = 0;
    for (int32_t k = 0; k < obs.n + 2; k++) {
        /* every cube within two of each block (and of the unmarked box) */
        int32_t lo[3], hi[3];
        if (k < obs.n) {
            memcpy(lo, obs.block[k].ilo, sizeof lo);
            memcpy(hi, obs.block[k].ihi, sizeof hi);
        } else {
            const int32_t l[2][3] = {{99, 9, -1}, {-101, 29, -21}},
                          h[2][3] = {{101, 15, 4}, {-97, 34, -17}};
            memcpy(lo, l[k - obs.n], sizeof lo);
            memcpy(hi, h[k - obs.n], sizeof hi);
        }
        if ((int64_t)(hi[0] - lo[0] + 5) * (hi[1] - lo[1] + 5) > 100000)
            continue; /* the top layer: checked by its count below */
        int32_t c[3];
        for (c[0] = lo[0] - 2; c[0] <= hi[0] + 2; c[0]++)
            for (c[1] = lo[1] - 2; c[1] <= hi[1] + 2; c[1]++)
                for (c[2] = lo[2] - 2; c[2] <= hi[2] + 2; c[2]++) {
                    const bool in = c[0] >= ws.grid_lo[0] && c[0] <= ws.grid_hi[0] &&
                                    c[1] >= ws.grid_lo[1] && c[1] <= ws.grid_hi[1] &&
                                    c[2] >= ws.grid_lo[2] && c[2] <= ws.grid_hi[2];
                    if (!in)
                        continue;
                    if (uwmp_ws_is_obstacle(&ws, c) != chk_is_obstacle(&obs, c) && mism++ < 5)
                        fprintf(stderr, "  cube (%d %d %d): workspace %d, the rule %d\n", c[0], c[1],
                                c[2], uwmp_ws_is_obstacle(&ws, c), chk_is_obstacle(&obs, c));
                }
    }
    if (mism)
        fail_msg("%lld cubes marked unlike the rule", (long long)mism);
    assert_int_equal(ws.num_cubes, chk_obstacle_cubes(&obs));
    /* the box on x max from outside marks nothing; across: only cube 99 */
    const int32_t outside[3] = {99, 10, 0}, across[3] = {99, -10, 0}, before[3] = {98, -10, 0};
    assert_false(uwmp_ws_is_obstacle(&ws, outside));
    assert_true(uwmp_ws_is_obstacle(&ws, across));
    assert_false(uwmp_ws_is_obstacle(&ws, before));
    /* capsules by the grid's corners and across the bounds */
    chk_rng_t rng = {777};
    for (int n = 0; n < 600; n++) {
        const int corner = n % 3;
        const double base[3][3] = {{-1000, -1000, -200}, {1000, 1000, 1200}, {1000, -75, 20}};
        double p0[3], p1[3];
        for (int a = 0; a < 3; a++) {
            p0[a] = base[corner][a] + chk_uniform(&rng, -60, 60);
            p1[a] = base[corner][a] + chk_uniform(&rng, -60, 60);
        }
        const uwmp_capsule_t c = cap_of(p0, p1, chk_uniform(&rng, 0, 20));
        const double t = truth(&c);
        uwmp_link_distance_t ld;
        const double d = uwmp_capsule_distance_mm(&ws, &c, &ld);
        if (fabs(d - t) > 1e-9)
            fail_msg("capsule %d by corner %d: uwmp_capsule_distance_mm %.12f, exact %.12f", n, corner,
                     d, t);
        uwmp_clearance_t cl;
        const double l = uwmp_link_clearance(&ws, &c, -INFINITY, 100.0, 100.0, &cl);
        if (t < 100.0 && !(cl.exact && fabs(l - t) <= 1e-9))
            fail_msg("capsule %d by corner %d: uwmp_link_clearance %.12f (exact %d), exact %.12f", n,
                     corner, l, cl.exact, t);
        if (l > t + 1e-9)
            fail_msg("capsule %d: uwmp_link_clearance %.12f above the truth %.12f", n, l, t);
    }
    /* end to end: Table I's start and goal among all of that */
    static uwmp_request_t r;
    plan_setup(&scene);
    request_at(&r, T1_START, T1_GOAL);
    const uwmp_status_t st = plan_checked(&scene, &r, "bounds");
    expect("Table I's ends with obstacles on the bounds", st, UWMP_STATUS_OK);
    checks_done("bounds_and_grid_ends");
}

/* ---- the number of domains ---- */

/* The near obstacles: one box (1 domain) in front of Table I's start.
 * Far ones: single cubes two apart (each its own domain) in the corner
 * x -1000..-690, y 690..1000, z -200..110, over 900 mm from anything near. */
static void domain_scene(uwmp_scene_t *s, int domains)
{
    arm_scene();
    memcpy(s, &scene, offsetof(uwmp_scene_t, boxes));
    s->num_boxes = s->num_cubes = 0;
    if (domains >= 1)
        add_box(s, 330, -480, 440, 370, -450, 460);
    for (int d = 1; d < domains; d++) {
        const int k = d - 1;
        add_cube(s, -100 + 2 * (k % 16), 69 + 2 * ((k / 16) % 16), -20 + 2 * (k / 256));
    }
}

/* With 0, 1, 8, 9 and 4096 domains (the workspace finds exactly that
 * many): fixed capsules near the box get bit-identical answers from
 * uwmp_capsule_distance_mm, uwmp_link_clearance (three settings) and
 * uwmp_capsule_check whatever the number of far domains, equal to the
 * truth; with 0 domains, no contact and the documented "no obstacle"
 * figures. And Table I's start and goal planned among them give the same
 * status and message and bit-identical waypoints for 1, 8, 9 and 4096.
 * Fails on any difference. */
static void test_domain_counts(void **state)
{
    (void)state;
    checks_begin();
    static const int counts[5] = {0, 1, 8, 9, 4096};
    enum { NCAPS = 64 };
    static double ref[NCAPS][6];
    static uwmp_capsule_t caps[NCAPS];
    chk_rng_t rng = {4242};
    for (int n = 0; n < NCAPS; n++) {
        double p0[3], p1[3];
        const double centre[3] = {350, -465, 450};
        for (int a = 0; a < 3; a++) {
            p0[a] = centre[a] + chk_uniform(&rng, -150, 150);
            p1[a] = centre[a] + chk_uniform(&rng, -150, 150);
        }
        caps[n] = cap_of(p0, p1, chk_uniform(&rng, 0, 60));
    }
    static uwmp_request_t r;
    for (int k = 0; k < 5; k++) {
        domain_scene(&scene2, counts[k]);
        build(&scene2);
        assert_int_equal(ws.num_domains, counts[k]);
        for (int n = 0; n < NCAPS; n++) {
            const uwmp_capsule_t *c = &caps[n];
            uwmp_link_distance_t ld;
            uwmp_clearance_t cl;
            uwmp_link_check_t ck;
            double v[6];
            v[0] = uwmp_capsule_distance_mm(&ws, c, &ld);
            v[1] = uwmp_link_clearance(&ws, c, -INFINITY, 10.0, 100.0, &cl);
            v[2] = uwmp_link_clearance(&ws, c, -INFINITY, 100.0, 100.0, &cl);
            v[3] = uwmp_link_clearance(&ws, c, 5.0, 10.0, 200.0, &cl);
            v[4] = uwmp_capsule_check(&ws, c, 10.0, &ck) ? 1.0 : 0.0;
            v[5] = ck.clearance_mm;
            if (counts[k] == 0) {
                if (v[0] < 1e299 || v[4] != 0.0)
                    fail_msg("no obstacles, capsule %d: distance %.17g, contact %g", n, v[0], v[4]);
                continue;
            }
            const double t = truth(c);
            if (fabs(v[0] - t) > 1e-9)
                fail_msg("%d domains, capsule %d: distance %.12f, truth %.12f", counts[k], n, v[0], t);
            if (counts[k] == 1) {
                memcpy(ref[n], v, sizeof v);
                continue;
            }
            for (int j = 0; j < 6; j++)
                if (memcmp(&v[j], &ref[n][j], sizeof v[j]))
                    fail_msg("capsule %d, answer %d: %.17g with %d domains, %.17g with 1", n, j, v[j],
                             counts[k], ref[n][j]);
        }
        if (counts[k] == 0)
            continue;
        plan_setup(&scene2);
        request_at(&r, T1_START, T1_GOAL);
        char tag[64];
        snprintf(tag, sizeof tag, "Table I's ends, %d domains", counts[k]);
        const uwmp_status_t st = plan_checked(&scene2, &r, tag);
        printf("geometry: %s: %s%s%s\n", tag, uwmp_status_name(st), st ? ": " : "",
               st ? planner.traj.message : "");
        if (counts[k] == 1) {
            memcpy(&kept, &planner.traj, offsetof(uwmp_trajectory_t, waypoint));
            memcpy(kept.waypoint, planner.traj.waypoint,
                   (size_t)planner.traj.num_waypoints * sizeof kept.waypoint[0]);
        } else if (st != kept.status || strcmp(planner.traj.message, kept.message)) {
            fail_msg("%s: %s (\"%s\"), with 1 domain %s (\"%s\")", tag, uwmp_status_name(st),
                     planner.traj.message, uwmp_status_name(kept.status), kept.message);
        } else if (planner.traj.num_waypoints != kept.num_waypoints ||
                   memcmp(planner.traj.waypoint, kept.waypoint,
                          (size_t)kept.num_waypoints * sizeof kept.waypoint[0])) {
            int32_t i = 0;
            while (i < kept.num_waypoints &&
                   !memcmp(&planner.traj.waypoint[i], &kept.waypoint[i], sizeof kept.waypoint[0]))
                i++;
            fail_msg("%s: the plan differs from the 1-domain plan from waypoint %d on (clearance %.6f "
                     "vs %.6f)",
                     tag, (int)i, planner.traj.waypoint[i].clearance_mm, kept.waypoint[i].clearance_mm);
        }
    }
    checks_done("domain_counts");
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_checker_is_exact),
        cmocka_unit_test(test_tangent_contact),
        cmocka_unit_test(test_clear_ends_blocked_segment),
        cmocka_unit_test(test_tangent_through_the_planner),
        cmocka_unit_test(test_adjacent_planes_hidden_obstacle),
        cmocka_unit_test(test_window_one_cube_wider_than_the_tool),
        cmocka_unit_test(test_bounds_and_grid_ends),
        cmocka_unit_test(test_domain_counts),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
