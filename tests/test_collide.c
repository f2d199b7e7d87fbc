/* Link clearance and contact (eq. 5, Fig. 9): the patterns on a one-cube
 * scene, the sphere-traced bound against brute force on random scenes,
 * libccd GJK against exact distances, early exit and the step and
 * iteration bounds. */
#include <stdbool.h>
#include <string.h>

#include "support/uwmp_test.h"

#include "uwmp/arm.h"
#include "uwmp/collide.h"
#include "uwmp/path.h"
#include "uwmp/rng.h"
#include "uwmp/workspace.h"

#define MM_TOL 1e-9 /* distances computed two ways agree to this, mm */

static uwmp_workspace_t ws;
static uwmp_scene_t scene;

static void small_scene(double c, double lo, double hi)
{
    uwmp_scene_default(&scene);
    scene.cube_mm = c;
    for (int a = 0; a < 3; a++) {
        scene.bounds_min_mm[a] = lo;
        scene.bounds_max_mm[a] = hi;
    }
}

static void add_cube(int32_t i, int32_t j, int32_t k)
{
    int32_t *q = scene.cubes[scene.num_cubes++];
    q[0] = i;
    q[1] = j;
    q[2] = k;
}

static void add_box(const double lo[3], const double hi[3])
{
    uwmp_box_t *b = &scene.boxes[scene.num_boxes++];
    memcpy(b->min_mm, lo, sizeof b->min_mm);
    memcpy(b->max_mm, hi, sizeof b->max_mm);
}

static void build_with(const uwmp_ws_options_t *options)
{
    uwmp_fault_t f;
    if (uwmp_ws_build(&ws, &scene, options, &f) != UWMP_OK)
        fail_msg("build failed: %s: %s", f.field, f.message);
}

static void build(void)
{
    build_with(NULL);
}

static uwmp_capsule_t capsule(double x0, double y0, double z0, double x1, double y1, double z1, double r)
{
    return (uwmp_capsule_t){{x0, y0, z0}, {x1, y1, z1}, r};
}

/* The box [lo, hi] (mm) of obstacle cube i of the workspace. */
static void obstacle_box(int32_t i, double lo[3], double hi[3])
{
    int32_t q[3];
    uwmp_ws_field_cube(&ws, ws.cubes[i], q);
    for (int k = 0; k < 3; k++) {
        lo[k] = q[k] * ws.cube_mm;
        hi[k] = lo[k] + ws.cube_mm;
    }
}

/* Brute force: exact segment-to-box distance over every obstacle cube
 * (interior ones included), minus the radius. */
static double brute_clearance_mm(const uwmp_capsule_t *cap)
{
    double d[3], best = INFINITY;
    for (int k = 0; k < 3; k++)
        d[k] = cap->p1_mm[k] - cap->p0_mm[k];
    for (int32_t i = 0; i < ws.num_cubes; i++) {
        double lo[3], hi[3];
        obstacle_box(i, lo, hi);
        const double d2 = uwmp_segment_box_distance2(cap->p0_mm, d, lo, hi);
        best = d2 < best ? d2 : best;
    }
    return sqrt(best) - cap->radius_mm;
}

/* ---- Fig. 9 on one cube: the box [0, 10]^3 ---- */

static void one_cube_scene(void)
{
    small_scene(10, -500, 500);
    add_cube(0, 0, 0);
    build();
}

static void expect_pattern(const uwmp_capsule_t *cap, uwmp_fig9_t pattern, double clearance_mm)
{
    uwmp_link_distance_t dist;
    assert_double_equal(uwmp_capsule_distance_mm(&ws, cap, &dist), clearance_mm, MM_TOL);
    assert_int_equal(dist.pattern, pattern);
    assert_int_equal(dist.cube[0], 0);
    assert_int_equal(dist.domain, 0);
    uwmp_link_check_t check; /* the chain takes the exact path below its margin */
    assert_int_equal(uwmp_capsule_check(&ws, cap, 1000.0, &check), pattern == UWMP_FIG9_CONTACT);
    assert_int_equal(check.pattern, pattern);
    uwmp_contact_t contact;
    assert_int_equal(uwmp_capsule_contact(&ws, cap, &contact), pattern == UWMP_FIG9_CONTACT);
}

/* (i) a segment 15 mm above the top face, across it: the perpendicular
 * from the cube meets the segment inside; clearance 15 - 5. */
static void test_fig9_perpendicular(void **state)
{
    (void)state;
    one_cube_scene();
    const uwmp_capsule_t cap = capsule(-50, 5, 25, 50, 5, 25, 5);
    expect_pattern(&cap, UWMP_FIG9_PERPENDICULAR, 10.0);
    /* slanted, over an edge: nearest points (10, 5, 10) and (15, 5, 15) */
    const uwmp_capsule_t slant = capsule(0, 5, 30, 30, 5, 0, 1);
    expect_pattern(&slant, UWMP_FIG9_PERPENDICULAR, 5.0 * sqrt(2.0) - 1.0);
}

/* (ii) the segment points away from the cube: its start is nearest. */
static void test_fig9_end_point(void **state)
{
    (void)state;
    one_cube_scene();
    const uwmp_capsule_t cap = capsule(30, 5, 5, 80, 5, 5, 5);
    expect_pattern(&cap, UWMP_FIG9_END_POINT, 15.0);
    const uwmp_capsule_t corner = capsule(13, 14, 10, 40, 50, 10,
                                          2); /* end (13, 14) to corner (10, 10) */
    expect_pattern(&corner, UWMP_FIG9_END_POINT, 3.0);
}

/* (iii) the segment passes 8 mm above the cube with radius 10; and a
 * capsule that only touches within its radius at an end. */
static void test_fig9_contact(void **state)
{
    (void)state;
    one_cube_scene();
    const uwmp_capsule_t cap = capsule(-50, 5, 18, 50, 5, 18, 10);
    expect_pattern(&cap, UWMP_FIG9_CONTACT, -2.0);
    const uwmp_capsule_t end = capsule(14, 5, 5, 60, 5, 5, 5);
    expect_pattern(&end, UWMP_FIG9_CONTACT, -1.0);
    const uwmp_capsule_t through = capsule(-20, 5, 5, 30, 5, 5, 0.5);
    expect_pattern(&through, UWMP_FIG9_CONTACT, -0.5);
}

/* A segment wholly inside a block's interior cube, which is no outer cube:
 * still contact (the outer cubes alone are 10 mm away). */
static void test_inside_a_domain(void **state)
{
    (void)state;
    small_scene(10, -500, 500);
    for (int i = 0; i < 5; i++)
        for (int j = 0; j < 5; j++)
            for (int k = 0; k < 5; k++)
                add_cube(i, j, k);
    build();
    const uwmp_capsule_t cap = capsule(22, 23, 24, 28, 27, 26, 0.1);
    uwmp_link_distance_t dist;
    assert_true(uwmp_capsule_distance_mm(&ws, &cap, &dist) <= 0.0);
    assert_int_equal(dist.pattern, UWMP_FIG9_CONTACT);
    uwmp_contact_t contact;
    assert_true(uwmp_capsule_contact(&ws, &cap, &contact));
    assert_true(contact.inside);
    uwmp_clearance_bound_t b;
    uwmp_capsule_clearance_bound(&ws, &cap, -INFINITY, INFINITY, &b);
    assert_true(b.upper_mm <= 0.0);
}

/* ---- the fast bound ---- */

/* A zero-length, zero-radius capsule is a point: the bound is the
 * workspace's point bound. */
static void test_bound_of_a_point(void **state)
{
    (void)state;
    one_cube_scene();
    uwmp_rng_t rng;
    uwmp_rng_seed(&rng, 7);
    for (int i = 0; i < 1000; i++) {
        double p[3];
        for (int k = 0; k < 3; k++)
            p[k] = -200 + 400 * uwmp_rng_uniform(&rng);
        const uwmp_capsule_t cap = {{p[0], p[1], p[2]}, {p[0], p[1], p[2]}, 0.0};
        uwmp_clearance_bound_t b;
        assert_double_equal(uwmp_capsule_clearance_bound(&ws, &cap, -INFINITY, INFINITY, &b),
                            uwmp_ws_point_clearance_mm(&ws, p), 0.0);
        assert_int_equal(b.steps, 1);
    }
}

static void random_scene(uwmp_rng_t *rng, double c)
{
    small_scene(c, -400, 400);
    const int nbox = 1 + (int)uwmp_rng_below(rng, 4);
    for (int b = 0; b < nbox; b++) {
        double lo[3], hi[3];
        for (int a = 0; a < 3; a++) {
            lo[a] = -250 + 450 * uwmp_rng_uniform(rng);
            hi[a] = lo[a] + 5 + 80 * uwmp_rng_uniform(rng);
        }
        add_box(lo, hi);
    }
    const int ncube = (int)uwmp_rng_below(rng, 10);
    for (int i = 0; i < ncube; i++)
        add_cube(-30 + (int32_t)uwmp_rng_below(rng, 60), -30 + (int32_t)uwmp_rng_below(rng, 60),
                 -30 + (int32_t)uwmp_rng_below(rng, 60));
    build();
}

static uwmp_capsule_t random_capsule(uwmp_rng_t *rng)
{
    uwmp_capsule_t cap;
    const double len = 500 * uwmp_rng_uniform(rng);
    double dir[3], n = 0.0;
    for (int k = 0; k < 3; k++) {
        cap.p0_mm[k] = -350 + 700 * uwmp_rng_uniform(rng);
        dir[k] = uwmp_rng_uniform(rng) - 0.5;
        n += dir[k] * dir[k];
    }
    n = sqrt(n);
    for (int k = 0; k < 3; k++)
        cap.p1_mm[k] = cap.p0_mm[k] + len * dir[k] / n;
    cap.radius_mm = 60 * uwmp_rng_uniform(rng);
    return cap;
}

static bool in_bounds(const double p[3])
{
    for (int k = 0; k < 3; k++)
        if (p[k] < scene.bounds_min_mm[k] || p[k] > scene.bounds_max_mm[k])
            return false;
    return true;
}

/* Never above the exact clearance; the upper bound never below; for a
 * capsule inside the grid, never more than (sqrt 3 + 1/2) cube_mm below
 * min(exact, ceiling, range - radius) (outside, valid but looser); and the
 * exact distance equals brute force over every obstacle cube. */
static void test_bound_against_exact(void **state)
{
    (void)state;
    uwmp_rng_t rng;
    uwmp_rng_seed(&rng, 2026);
    const double ceilings[3] = {INFINITY, 100.0, 0.0};
    int32_t steps_max = 0;
    for (int s = 0; s < 12; s++) {
        const double c = s % 3 == 2 ? 7.5 : 10.0;
        random_scene(&rng, c);
        const double slack = (sqrt(3.0) + 0.5) * c;
        for (int i = 0; i < 400; i++) {
            const uwmp_capsule_t cap = random_capsule(&rng);
            const double truth = brute_clearance_mm(&cap);
            uwmp_link_distance_t dist;
            assert_double_equal(uwmp_capsule_distance_mm(&ws, &cap, &dist), truth, MM_TOL);
            for (int j = 0; j < 3; j++) {
                uwmp_clearance_bound_t b;
                const double lb = uwmp_capsule_clearance_bound(&ws, &cap, -INFINITY, ceilings[j], &b);
                assert_true(lb <= truth + MM_TOL);
                assert_true(b.upper_mm >= truth - MM_TOL);
                assert_false(b.exhausted);
                assert_false(b.known_below);
                double floor_mm = truth < ceilings[j] ? truth : ceilings[j];
                const double capped = ws.options.range_mm - cap.radius_mm;
                floor_mm = floor_mm < capped ? floor_mm : capped;
                if (in_bounds(cap.p0_mm) && in_bounds(cap.p1_mm) && lb < floor_mm - slack - MM_TOL)
                    fail_msg("bound %.6f too far below %.6f (slack %.3f)", lb, floor_mm, slack);
                steps_max = b.steps > steps_max ? b.steps : steps_max;
            }
        }
    }
    assert_true(steps_max <= UWMP_COLLIDE_MAX_STEPS);
}

/* Far from every obstacle the bound is cheap: sphere tracing takes a
 * handful of samples, with one domain or many (the answer must not
 * depend on how many there are: no shortcut through the domains' boxes). */
static void test_bound_far_is_cheap(void **state)
{
    (void)state;
    const uwmp_capsule_t cap = capsule(0, 0, 400, 450, 0, 400, 60); /* 390 mm above the cube */
    double first = NAN;
    for (int many = 0; many < 2; many++) {
        small_scene(10, -500, 500);
        add_cube(0, 0, 0);
        for (int i = 0; many && i <= 8; i++)
            add_cube(-45 + 4 * i, -45, -45); /* nine far domains more */
        build();
        uwmp_clearance_bound_t b;
        const double lb = uwmp_capsule_clearance_bound(&ws, &cap, 0.0, 100.0, &b);
        assert_true(lb >= 100.0);
        assert_true(lb <= brute_clearance_mm(&cap));
        /* 450 mm in steps of about (range - half diagonal) - (100 + r) */
        const double step = (ws.options.range_mm - 0.5 * sqrt(3.0) * ws.cube_mm) - (100.0 + 60.0);
        assert_true(b.steps >= 2 && b.steps <= (int32_t)ceil(450.0 / step) + 2);
        assert_true(isinf(b.upper_mm));
        uwmp_link_check_t check;
        assert_false(uwmp_capsule_check(&ws, &cap, 100.0, &check));
        assert_false(check.exact);
        assert_int_equal(check.pattern, UWMP_FIG9_NONE);
        if (many)
            assert_true(check.clearance_mm == first); /* bit for bit */
        first = check.clearance_mm;
    }
}

/* stop_below: a capsule through an obstacle stops at the first sample
 * that proves it, long before the end. */
static void test_bound_early_exit(void **state)
{
    (void)state;
    small_scene(10, -500, 500);
    const double lo[3] = {0, -50, -50}, hi[3] = {20, 50, 50};
    add_box(lo, hi);
    build();
    const uwmp_capsule_t cap = capsule(-40, 0, 0, 400, 0, 0, 5);
    uwmp_clearance_bound_t full, early;
    uwmp_capsule_clearance_bound(&ws, &cap, -INFINITY, INFINITY, &full);
    uwmp_capsule_clearance_bound(&ws, &cap, 0.0, INFINITY, &early);
    assert_false(full.known_below);
    assert_true(early.known_below);
    assert_true(early.upper_mm < 0.0);
    assert_true(early.steps < full.steps);
    assert_true(early.steps <= 6);
    assert_true(early.lower_mm <= brute_clearance_mm(&cap));
    /* a stop above the true clearance but not provable from samples: no exit */
    const uwmp_capsule_t near = capsule(-40, 0, 100, 400, 0, 100, 5); /* clearance 45 */
    uwmp_capsule_clearance_bound(&ws, &near, 20.0, INFINITY, &early);
    assert_false(early.known_below);
    uwmp_capsule_clearance_bound(&ws, &near, 60.0, INFINITY, &early);
    assert_true(early.known_below);
    assert_true(early.upper_mm < 60.0 && early.upper_mm >= 45.0 - MM_TOL);
}

/* A 400 mm capsule 3 mm from a 1 mm-cube wall along its whole length
 * needs ~400 samples: the budget runs out and the answer stays a valid,
 * flagged lower bound. */
static void test_bound_step_budget(void **state)
{
    (void)state;
    small_scene(1, -10, 410);
    const double lo[3] = {0, 0, 0}, hi[3] = {400, 1, 1};
    add_box(lo, hi);
    uwmp_ws_options_t o;
    uwmp_ws_options_default(&o);
    o.range_mm = o.influence_mm = 20.0; /* keeps the field box small */
    build_with(&o);
    const uwmp_capsule_t cap = capsule(0, 5, 0.5, 400, 5, 0.5, 1);
    uwmp_clearance_bound_t b;
    const double lb = uwmp_capsule_clearance_bound(&ws, &cap, -INFINITY, INFINITY, &b);
    assert_true(b.exhausted);
    assert_int_equal(b.steps, UWMP_COLLIDE_MAX_STEPS);
    assert_true(lb <= 3.0 + MM_TOL);
    uwmp_link_distance_t dist;
    assert_double_equal(uwmp_capsule_distance_mm(&ws, &cap, &dist), 3.0, MM_TOL);
    assert_int_equal(dist.pattern, UWMP_FIG9_PERPENDICULAR);
}

/* ---- libccd GJK ---- */

/* Random capsules at a known signed distance from the box [0, 10]^3: plain
 * GJK is right at every distance >= 1e-4 box edges, within its budget. */
static void test_gjk_agrees_with_exact(void **state)
{
    (void)state;
    uwmp_rng_t rng;
    uwmp_rng_seed(&rng, 11);
    const double lo[3] = {0, 0, 0}, hi[3] = {10, 10, 10};
    const double gaps_mm[5] = {10.0, 1.0, 0.1, 0.01, 0.001};
    int32_t iter_max = 0;
    for (int i = 0; i < 20000; i++) {
        uwmp_capsule_t cap;
        double d[3];
        for (int k = 0; k < 3; k++) {
            cap.p0_mm[k] = 5 + 80 * (uwmp_rng_uniform(&rng) - 0.5);
            cap.p1_mm[k] = 5 + 80 * (uwmp_rng_uniform(&rng) - 0.5);
            d[k] = cap.p1_mm[k] - cap.p0_mm[k];
        }
        const double seg = sqrt(uwmp_segment_box_distance2(cap.p0_mm, d, lo, hi));
        if (seg < 0.01)
            continue;
        for (int g = 0; g < 5; g++)
            for (int side = -1; side <= 1; side += 2) {
                cap.radius_mm = seg + side * gaps_mm[g]; /* side +1: contact by gap */
                if (cap.radius_mm < 0.0)
                    continue;
                int32_t iters = 0;
                bool spent = true;
                const bool hit = uwmp_capsule_box_intersect(
                    &cap, lo, hi, UWMP_COLLIDE_GJK_MAX_ITERATIONS, &iters, &spent);
                if (hit != (side > 0))
                    fail_msg("GJK says %d at signed distance %g mm", hit, -side * gaps_mm[g]);
                assert_false(spent);
                iter_max = iters > iter_max ? iters : iter_max;
            }
    }
    assert_true(iter_max < UWMP_COLLIDE_GJK_MAX_ITERATIONS);
}

/* Scene level, random scenes: contact never missed when the exact
 * clearance is <= 0 (touching included), never claimed beyond 2 tau. */
static void test_contact_agrees_with_exact(void **state)
{
    (void)state;
    uwmp_rng_t rng;
    uwmp_rng_seed(&rng, 99);
    int contacts = 0, clear = 0, touching = 0;
    for (int s = 0; s < 10; s++) {
        random_scene(&rng, 10.0);
        const double tau = UWMP_COLLIDE_GJK_INFLATE * ws.cube_mm;
        for (int i = 0; i < 300; i++) {
            uwmp_capsule_t cap = random_capsule(&rng);
            const double seg = brute_clearance_mm(&cap) + cap.radius_mm;
            /* half the radii set so the capsule touches exactly or nearly */
            if (i % 2 && seg > 0.0)
                cap.radius_mm = seg + (i % 4 == 1 ? 0.0 : 1e-6);
            const double truth = brute_clearance_mm(&cap);
            uwmp_contact_t c;
            const bool hit = uwmp_capsule_contact(&ws, &cap, &c);
            if (truth <= 0.0 && !hit)
                fail_msg("missed contact at clearance %g mm", truth);
            if (truth > 2 * tau && hit)
                fail_msg("contact claimed at clearance %g mm", truth);
            assert_false(c.gjk_exhausted);
            uwmp_link_check_t check;
            assert_int_equal(uwmp_capsule_check(&ws, &cap, 50.0, &check), truth <= 0.0);
            assert_true(check.clearance_mm <= truth + MM_TOL);
            contacts += truth <= 0.0;
            touching += fabs(truth) < 1e-5;
            clear += truth > 0.0;
        }
    }
    assert_true(contacts > 300 && clear > 300 && touching > 300);
}

/* The iteration bound holds: a budget of 2 is exhausted on a hard pair
 * and reported as contact (the safe side); the full budget decides. */
static void test_gjk_iteration_bound(void **state)
{
    (void)state;
    const double lo[3] = {0, 0, 0}, hi[3] = {10, 10, 10};
    uwmp_capsule_t cap = capsule(-20, 13, 31, 40, 37, 2, 0.0);
    double d[3];
    for (int k = 0; k < 3; k++)
        d[k] = cap.p1_mm[k] - cap.p0_mm[k];
    cap.radius_mm = sqrt(uwmp_segment_box_distance2(cap.p0_mm, d, lo, hi)) - 0.3; /* clear by 0.3 mm */
    assert_true(cap.radius_mm > 1.0);
    int32_t iters = 0;
    bool spent = false;
    assert_false(
        uwmp_capsule_box_intersect(&cap, lo, hi, UWMP_COLLIDE_GJK_MAX_ITERATIONS, &iters, &spent));
    assert_false(spent);
    assert_true(iters > 2);
    assert_true(uwmp_capsule_box_intersect(&cap, lo, hi, 2, &iters, &spent));
    assert_true(spent);
    assert_int_equal(iters, 2);
}

/* A large domain: the contact scan visits the cells near the capsule, not
 * the domain's thousands of outer cubes. */
static void test_candidates_stay_local(void **state)
{
    (void)state;
    small_scene(10, -1000, 1000);
    const double lo[3] = {-800, -800, 0}, hi[3] = {800, 800, 30}; /* a 160 x 160 x 3 seabed */
    add_box(lo, hi);
    build();
    assert_true(ws.domains[0].num_surface > 20000);
    const uwmp_capsule_t cap = capsule(0, 0, 60, 100, 50, 45, 20); /* touches at the far end */
    uwmp_contact_t c;
    assert_true(uwmp_capsule_contact(&ws, &cap, &c));
    assert_true(c.candidates < 2000);
    assert_true(brute_clearance_mm(&cap) <= 0.0);
    const uwmp_capsule_t above = capsule(0, 0, 80, 100, 50, 75, 20); /* clear by 25 */
    assert_false(uwmp_capsule_contact(&ws, &above, &c));
    assert_true(c.candidates < 5000);
    uwmp_link_distance_t dist;
    assert_double_equal(uwmp_capsule_distance_mm(&ws, &above, &dist), 25.0, MM_TOL);
    assert_int_equal(dist.pattern, UWMP_FIG9_END_POINT);
}

/* Link m of a posture runs from link point m to m+1 with radius m. */
static void test_link_capsule(void **state)
{
    (void)state;
    uwmp_arm_t arm;
    uwmp_fk_t fk;
    uwmp_arm_default_pa10(&arm);
    const double q[UWMP_MAX_JOINTS] = {0.1, 0.5, -0.2, 1.0, 0.3, -0.4, 0.0};
    uwmp_arm_fk(&arm, q, NULL, &fk);
    for (int m = 0; m < UWMP_ARM_LINKS; m++) {
        uwmp_capsule_t cap;
        uwmp_link_capsule(&arm, &fk, m, &cap);
        for (int k = 0; k < 3; k++) {
            assert_double_equal(cap.p0_mm[k], fk.point_mm[m][k], 0.0);
            assert_double_equal(cap.p1_mm[k], fk.point_mm[m + 1][k], 0.0);
        }
        assert_double_equal(cap.radius_mm, arm.link_radius_mm[m], 0.0);
    }
}

/* ---- the one clearance oracle (issue 12 part 1) ---- */

/* An exact capsule-box distance that shares nothing with the core: the
 * distance from p(t) to a box is convex in t, so golden-section search
 * finds its minimum (to ~1e-12 of the segment) without any of the core's
 * piecewise algebra. */
static double point_box_mm(const double p[3], const double lo[3], const double hi[3])
{
    double s = 0.0;
    for (int k = 0; k < 3; k++) {
        const double g = p[k] < lo[k] ? lo[k] - p[k] : (p[k] > hi[k] ? p[k] - hi[k] : 0.0);
        s += g * g;
    }
    return sqrt(s);
}

static double at_mm(const uwmp_capsule_t *cap, double t, const double lo[3], const double hi[3])
{
    double p[3];
    for (int k = 0; k < 3; k++)
        p[k] = cap->p0_mm[k] + t * (cap->p1_mm[k] - cap->p0_mm[k]);
    return point_box_mm(p, lo, hi);
}

static double segment_box_golden_mm(const uwmp_capsule_t *cap, const double lo[3], const double hi[3])
{
    const double g = 0.5 * (sqrt(5.0) - 1.0);
    double a = 0.0, b = 1.0;
    double x1 = b - g * (b - a), x2 = a + g * (b - a);
    double f1 = at_mm(cap, x1, lo, hi), f2 = at_mm(cap, x2, lo, hi);
    for (int it = 0; it < 90; it++) {
        if (f1 <= f2) {
            b = x2;
            x2 = x1;
            f2 = f1;
            x1 = b - g * (b - a);
            f1 = at_mm(cap, x1, lo, hi);
        } else {
            a = x1;
            x1 = x2;
            f1 = f2;
            x2 = a + g * (b - a);
            f2 = at_mm(cap, x2, lo, hi);
        }
    }
    return fmin(fmin(f1, f2), fmin(at_mm(cap, 0.0, lo, hi), at_mm(cap, 1.0, lo, hi)));
}

static double golden_clearance_mm(const uwmp_capsule_t *cap)
{
    double best = INFINITY;
    for (int32_t i = 0; i < ws.num_cubes; i++) {
        double lo[3], hi[3];
        obstacle_box(i, lo, hi);
        best = fmin(best, segment_box_golden_mm(cap, lo, hi));
    }
    return best - cap->radius_mm;
}

/* A scene of `domains` separate domains: a few boxes near the origin (the
 * capsules' region), the rest single cubes at least 300 mm beyond it. */
static void domains_scene(uwmp_rng_t *rng, int domains)
{
    small_scene(10, -1000, 1000);
    const int near = domains < 3 ? domains : 3;
    for (int b = 0; b < near; b++) {
        double lo[3], hi[3];
        for (int a = 0; a < 3; a++) {
            lo[a] = -150 + 100 * b + 30 * uwmp_rng_uniform(rng) + (a ? -60 : 0);
            hi[a] = lo[a] + 10 + 50 * uwmp_rng_uniform(rng);
        }
        add_box(lo, hi);
    }
    for (int d = near; d < domains; d++) /* far: x in 60..95 cubes, spaced 3 apart */
        add_cube(60 + 3 * (d % 12), -90 + 3 * ((d / 12) % 60), -90 + 3 * (d / 720));
    build();
    assert_int_equal(ws.num_domains, domains);
}

static uwmp_capsule_t capsule_near_origin(uwmp_rng_t *rng)
{
    uwmp_capsule_t cap;
    for (int k = 0; k < 3; k++) {
        cap.p0_mm[k] = -250 + 400 * uwmp_rng_uniform(rng);
        cap.p1_mm[k] = cap.p0_mm[k] - 150 + 300 * uwmp_rng_uniform(rng);
    }
    cap.radius_mm = 5 + 60 * uwmp_rng_uniform(rng);
    return cap;
}

/* Property: on random capsules over scenes of 1, 8, 9 and 200 domains the
 * oracle is exact below E (to 1e-6 mm of an independent exact distance),
 * a lower bound within its stated slack above E, never "contact" where the
 * exact distance is positive, and a rejection only below the reject level.
 * Fails if the oracle trusts a bound near contact (the margin-0 bug), or if
 * its field bound overestimates. */
static void test_oracle_agrees_with_exact_distance(void **state)
{
    (void)state;
    static const int counts[] = {1, 8, 9, 200};
    uwmp_rng_t rng;
    uwmp_rng_seed(&rng, 2026);
    int exact_seen = 0, bound_seen = 0, contact_seen = 0, rejected_seen = 0;
    for (size_t n = 0; n < sizeof counts / sizeof counts[0]; n++) {
        domains_scene(&rng, counts[n]);
        for (int i = 0; i < 400; i++) {
            const uwmp_capsule_t cap = capsule_near_origin(&rng);
            const double truth = golden_clearance_mm(&cap);
            const double E = 20.0, A = 100.0, margin = (i % 3) * 5.0;
            uwmp_clearance_t c;
            const double got = uwmp_link_clearance(&ws, &cap, i % 2 ? margin : -INFINITY, E, A, &c);
            if (c.rejected) {
                assert_true(truth < margin + 1e-6);
                rejected_seen++;
                continue;
            }
            if (truth < E) {
                assert_true(c.exact);
                if (fabs(got - truth) > 1e-6)
                    fail_msg("%d domains: exact %.9f, truth %.9f", counts[n], got, truth);
                exact_seen++;
            } else {
                const double slack = (sqrt(3.0) + 0.5) * ws.cube_mm + 1e-9;
                assert_true(got >= E - 1e-9 && got <= fmin(truth, A) + 1e-9);
                assert_true(got >= fmin(truth, A) - slack);
                bound_seen++;
            }
            if (c.exact && got <= 0.0) {
                assert_true(truth <= 1e-6); /* never contact where the distance is positive */
                contact_seen++;
            }
            /* "keeps the margin" is decided exactly (E >= margin) */
            if (fabs(truth - margin) > 1e-6)
                assert_int_equal(uwmp_clearance_keeps(got, margin),
                                 margin > 0.0 ? truth >= margin : truth > 0.0);
        }
    }
    print_message("oracle: %d exact, %d bounded, %d contacts, %d rejected\n", exact_seen, bound_seen,
                  contact_seen, rejected_seen);
    assert_true(exact_seen > 100 && bound_seen > 100 && contact_seen > 20 && rejected_seen > 20);
}

/* Property: obstacles far away change nothing. The same capsules against
 * the same near boxes give bit-identical answers with 0, 8, 200 and 4,000
 * extra domains at least 300 mm away (fails if any shortcut, budget or
 * scan order depends on the domain count). */
static void test_oracle_ignores_far_domains(void **state)
{
    (void)state;
    static const int extra[] = {0, 8, 200, 4000};
    static double first[300][3];
    for (size_t n = 0; n < sizeof extra / sizeof extra[0]; n++) {
        uwmp_rng_t rng;
        uwmp_rng_seed(&rng, 7);
        domains_scene(&rng, 3 + extra[n]);
        for (int i = 0; i < 300; i++) {
            const uwmp_capsule_t cap = capsule_near_origin(&rng);
            uwmp_clearance_t c;
            const double a = uwmp_link_clearance(&ws, &cap, -INFINITY, 20.0, 100.0, &c);
            const double b = uwmp_link_clearance(&ws, &cap, 10.0, 10.0, 10.0, &c);
            const double e = uwmp_link_clearance(&ws, &cap, -INFINITY, 0.0, 0.0, &c);
            if (n == 0) {
                first[i][0] = a;
                first[i][1] = b;
                first[i][2] = e;
            } else if (a != first[i][0] || b != first[i][1] || e != first[i][2]) {
                fail_msg("capsule %d: %.17g %.17g %.17g with %d far domains, %.17g %.17g %.17g without",
                         i, a, b, e, extra[n], first[i][0], first[i][1], first[i][2]);
            }
        }
    }
}

/* The margin-0 case: a capsule that GJK and the exact distance both call
 * clear must not be reported as contact (it was: the exact step looked
 * only within 0 mm and returned 0). Tangent is contact; 1e-6 mm is clear. */
static void test_oracle_margin_zero(void **state)
{
    (void)state;
    one_cube_scene();
    for (int k = 0; k < 3; k++) {
        const double gap = k == 0 ? 5.0 : (k == 1 ? 1e-6 : 0.0);
        const uwmp_capsule_t cap = capsule(-50, 5, 10 + 20 + gap, 50, 5, 10 + 20 + gap, 20);
        uwmp_link_check_t check;
        const bool contact = uwmp_capsule_check(&ws, &cap, 0.0, &check);
        assert_int_equal(contact, gap == 0.0);
        assert_true(check.exact);
        assert_double_equal(check.clearance_mm, gap, 1e-9);
    }
}

/* Outside the grid the bound projects the point onto the grid's box (every
 * obstacle lies in it): sqrt(g^2 + l^2), g the distance to the box and l
 * the bound at the projection. Points beyond a small grid around one cube:
 * the bound stays below the truth and within a few cubes of
 * sqrt(g^2 + (truth at the projection)^2). Fails if the two parts are
 * combined wrongly (e.g. l added instead of squared). */
static void test_bound_outside_the_grid(void **state)
{
    (void)state;
    small_scene(10, -200, 200);
    add_cube(0, 0, 0);
    build();
    uwmp_rng_t rng;
    uwmp_rng_seed(&rng, 77);
    for (int t = 0; t < 500; t++) {
        double p[3], proj[3];
        for (int k = 0; k < 3; k++) {
            p[k] = -400 + 800 * uwmp_rng_uniform(&rng);
            proj[k] = p[k] < -200 ? -200 : (p[k] > 200 ? 200 : p[k]);
        }
        const uwmp_capsule_t cap = capsule(p[0], p[1], p[2], p[0], p[1], p[2], 0.0);
        const uwmp_capsule_t at = capsule(proj[0], proj[1], proj[2], proj[0], proj[1], proj[2], 0.0);
        double g2 = 0.0;
        for (int k = 0; k < 3; k++)
            g2 += (p[k] - proj[k]) * (p[k] - proj[k]);
        uwmp_clearance_bound_t b;
        const double lb = uwmp_capsule_clearance_bound(&ws, &cap, -INFINITY, INFINITY, &b);
        const double truth = brute_clearance_mm(&cap), truth_at = brute_clearance_mm(&at);
        assert_true(lb <= truth + 1e-9);
        const double slack = (sqrt(3.0) + 0.5) * ws.cube_mm;
        const double l = fmin(truth_at, ws.options.range_mm) - slack;
        if (g2 > 0.0 && l > 0.0)
            assert_true(lb >= sqrt(g2 + l * l) - 1e-9);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_fig9_perpendicular),
        cmocka_unit_test(test_fig9_end_point),
        cmocka_unit_test(test_fig9_contact),
        cmocka_unit_test(test_inside_a_domain),
        cmocka_unit_test(test_bound_of_a_point),
        cmocka_unit_test(test_bound_against_exact),
        cmocka_unit_test(test_bound_far_is_cheap),
        cmocka_unit_test(test_bound_early_exit),
        cmocka_unit_test(test_bound_step_budget),
        cmocka_unit_test(test_gjk_agrees_with_exact),
        cmocka_unit_test(test_contact_agrees_with_exact),
        cmocka_unit_test(test_gjk_iteration_bound),
        cmocka_unit_test(test_candidates_stay_local),
        cmocka_unit_test(test_link_capsule),
        cmocka_unit_test(test_oracle_agrees_with_exact_distance),
        cmocka_unit_test(test_oracle_ignores_far_domains),
        cmocka_unit_test(test_oracle_margin_zero),
        cmocka_unit_test(test_bound_outside_the_grid),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
