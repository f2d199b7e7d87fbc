/* Posture selection: the g terms against hand-computed values, each
 * exclusion rule, and the continuous motion check. */
#include <string.h>

#include "support/uwmp_test.h"
#include "uwmp/collide.h"
#include "uwmp/posture.h"
#include "uwmp/rng.h"

#define PI 3.14159265358979323846

static uwmp_arm_t arm;
static uwmp_scene_t scene;
static uwmp_workspace_t ws;
static uwmp_settings_t settings;
static uwmp_posture_ctx_t ctx;
static uwmp_posture_candidate_t candidates[UWMP_POSTURE_MAX_CANDIDATES];

static void world(int with_cube, int32_t ci, int32_t cj, int32_t ck)
{
    uwmp_arm_default_pa10(&arm);
    uwmp_scene_default(&scene);
    const double lo[3] = {-1000, -1000, -200}, hi[3] = {1000, 1000, 1200};
    memcpy(scene.bounds_min_mm, lo, sizeof lo);
    memcpy(scene.bounds_max_mm, hi, sizeof hi);
    scene.num_cubes = with_cube ? 1 : 0;
    scene.cubes[0][0] = ci;
    scene.cubes[0][1] = cj;
    scene.cubes[0][2] = ck;
    uwmp_fault_t f;
    assert_int_equal(uwmp_ws_build(&ws, &scene, NULL, &f), UWMP_OK);
    uwmp_settings_default(&settings);
    uwmp_posture_init(&ctx, &arm, &ws, &scene, &settings);
    ctx.candidate = candidates;
}

static void tool_down_at(double x, double y, double z, uwmp_pose_t *pose)
{
    const double p[3] = {x, y, z}, rpy[3] = {0, PI, 0};
    uwmp_pose_from_xyz_rpy(pose, p, rpy);
}

/* eq. (4): w_j counts the link vectors joint j moves: joints 1-2 move the
 * last three, 3-4 the last two, 5-6 the tool link, 7 (a roll about the
 * tool axis) none. */
static void test_joint_weights(void **state)
{
    (void)state;
    world(0, 0, 0, 0);
    const double expect[7] = {3, 3, 2, 2, 1, 1, 0};
    for (int j = 0; j < 7; j++)
        assert_double_equal(ctx.weight[j], expect[j], 0);
}

static void test_g1_by_hand(void **state)
{
    (void)state;
    world(0, 0, 0, 0);
    const double prev[7] = {0, 0, 0, 0, 0, 0, 0};
    const double q[7] = {0.1, -0.2, 0.3, 0, 0.5, 0, 1.0};
    /* sqrt(3*0.01 + 3*0.04 + 2*0.09 + 0 + 1*0.25 + 0 + 0*1) */
    assert_double_equal(uwmp_posture_g1(&ctx, q, prev), sqrt(0.03 + 0.12 + 0.18 + 0.25), 1e-15);
}

static void test_limit_term_by_hand(void **state)
{
    (void)state;
    world(0, 0, 0, 0);
    double q[7] = {0, 0, 0, 0, 0, 0, 0};
    assert_double_equal(uwmp_posture_limit_term(&arm, q), 0.0, 0);
    q[0] = arm.upper_rad[0];                               /* at the limit: 1 */
    q[4] = arm.lower_rad[4] + 0.5 * UWMP_LIMIT_MARGIN_RAD; /* half the margin: 1/4 */
    assert_double_equal(uwmp_posture_limit_term(&arm, q), 1.25, 1e-12);
}

static void test_g2_by_hand(void **state)
{
    (void)state;
    const double R = UWMP_LINK_INFLUENCE_MM;
    const double c[4] = {0, 50, 100, 250};
    assert_double_equal(uwmp_posture_g2(c), R + R * 0.25, 1e-12);
    const double far[4] = {300, 200, 150, 100};
    assert_double_equal(uwmp_posture_g2(far), 0.0, 0);
    const double neg[4] = {-5, 1e9, 1e9, 1e9}; /* below contact counts as contact */
    assert_double_equal(uwmp_posture_g2(neg), R, 1e-12);
}

/* The chosen posture reaches the pose, and its E is eq. (3) of its terms. */
static void test_select_reaches_the_pose(void **state)
{
    (void)state;
    world(0, 0, 0, 0);
    uwmp_pose_t pose;
    tool_down_at(405, -295, 605, &pose);
    const double v[3] = {0, -0.05, 0};
    uwmp_posture_t out;
    uwmp_posture_stats_t st = {0};
    assert_true(uwmp_posture_select(&ctx, &pose, NULL, v, 1.0, &out, &st));
    assert_int_equal(st.ik_calls, settings.theta3_samples); /* no previous posture: every sample */
    uwmp_fk_t fk;
    uwmp_arm_fk(&arm, out.joints_rad, &ctx.base_in_w, &fk);
    for (int k = 0; k < 3; k++)
        assert_double_equal(fk.point_mm[4][k], pose.t_mm[k], 1e-6);
    assert_double_equal(out.g1_rad, 0.0, 0);
    assert_double_equal(out.g2_mm, 0.0, 0); /* no obstacles */
    assert_double_equal(out.evaluation,
                        settings.k[2] * out.g3 / ctx.drag_area_sum_m2 +
                            settings.k_limit * uwmp_posture_limit_term(&arm, out.joints_rad),
                        1e-12);
    /* A next point: g1 within the step, E = the three normalised terms. */
    uwmp_posture_t next;
    tool_down_at(405, -305, 605, &pose);
    memset(&st, 0, sizeof st);
    assert_true(uwmp_posture_select(&ctx, &pose, &out, v, 0.2, &next, &st));
    assert_true(st.ik_calls < settings.theta3_samples); /* pruned by g1 >= sqrt(w3) |d theta3| */
    assert_true(next.g1_rad <= settings.max_joint_step_rad);
    assert_double_equal(next.g1_rad, uwmp_posture_g1(&ctx, next.joints_rad, out.joints_rad), 1e-15);
    const double e = settings.k[0] * next.g1_rad / settings.max_joint_step_rad +
                     settings.k[1] * next.g2_mm / UWMP_LINK_INFLUENCE_MM +
                     settings.k[2] * next.g3 / ctx.drag_area_sum_m2 +
                     settings.k_limit * uwmp_posture_limit_term(&arm, next.joints_rad);
    assert_double_equal(next.evaluation, e, 1e-12);
}

/* Exclusion by g1: a previous posture far from every solution. */
static void test_excluded_over_step(void **state)
{
    (void)state;
    world(0, 0, 0, 0);
    uwmp_pose_t pose;
    tool_down_at(405, -295, 605, &pose);
    const double v[3] = {0, 0, 0};
    uwmp_posture_t prev, out;
    memset(&prev, 0, sizeof prev);
    prev.joints_rad[0] = 3.0; /* theta1 far from the pose's */
    /* theta3 at a sample, so that the sweep does reach the IK */
    prev.joints_rad[2] = arm.lower_rad[2] +
                         18.5 * (arm.upper_rad[2] - arm.lower_rad[2]) / settings.theta3_samples;
    uwmp_posture_stats_t st = {0};
    settings.max_joint_step_rad = 0.05;
    assert_false(uwmp_posture_select(&ctx, &pose, &prev, v, 1.0, &out, &st));
    assert_true(st.over_step > 0);
    assert_int_equal(st.contact, 0);
}

/* Exclusion by contact: a cube 20 mm above the tip meets the tool link
 * (70 mm long, 40 mm radius) whatever theta3 is. */
static void test_excluded_by_contact(void **state)
{
    (void)state;
    world(1, 40, -30, 62); /* the tip is at the centre of cube (40, -30, 60) */
    uwmp_pose_t pose;
    tool_down_at(405, -295, 605, &pose);
    const double v[3] = {0, 0, 0};
    uwmp_posture_t out;
    uwmp_posture_stats_t st = {0};
    assert_false(uwmp_posture_select(&ctx, &pose, NULL, v, 1.0, &out, &st));
    assert_true(st.contact > 0);
    assert_int_equal(st.contact, st.candidates - st.over_step);
}

/* Exclusion by the threshold on E (the paper's "all E can't exceed some
 * threshold"). */
static void test_excluded_by_threshold(void **state)
{
    (void)state;
    world(0, 0, 0, 0);
    uwmp_pose_t pose;
    tool_down_at(405, -295, 605, &pose);
    const double v[3] = {0, -0.05, 0};
    uwmp_posture_t out;
    uwmp_posture_stats_t st = {0};
    assert_true(uwmp_posture_select(&ctx, &pose, NULL, v, 1.0, &out, &st));
    settings.evaluation_max = out.evaluation * 0.999;
    memset(&st, 0, sizeof st);
    assert_false(uwmp_posture_select(&ctx, &pose, NULL, v, 1.0, &out, &st));
    assert_true(st.over_threshold > 0);
}

/* Outside the reach: no IK solution, no candidate. */
static void test_out_of_reach(void **state)
{
    (void)state;
    world(0, 0, 0, 0);
    uwmp_pose_t pose;
    tool_down_at(990, -990, 100, &pose);
    const double v[3] = {0, 0, 0};
    uwmp_posture_t out;
    uwmp_posture_stats_t st = {0};
    assert_false(uwmp_posture_select(&ctx, &pose, NULL, v, 1.0, &out, &st));
    assert_int_equal(st.candidates, 0);
}

/* Both end postures are free, but the joint-space motion between them
 * sweeps through an obstacle placed at the middle posture's elbow. */
static void test_motion_collision(void **state)
{
    (void)state;
    const double q0[7] = {-0.6, 0.6, 0, 1.0, 0, 0.5, 0};
    const double q1[7] = {0.6, 0.6, 0, 1.0, 0, 0.5, 0};
    const double qm[7] = {0.0, 0.6, 0, 1.0, 0, 0.5, 0};
    uwmp_arm_default_pa10(&arm);
    uwmp_fk_t fk;
    uwmp_arm_fk(&arm, qm, NULL, &fk);
    const int32_t c[3] = {(int32_t)floor(fk.point_mm[2][0] / 10), (int32_t)floor(fk.point_mm[2][1] / 10),
                          (int32_t)floor(fk.point_mm[2][2] / 10)};
    world(1, c[0], c[1], c[2]);
    uwmp_posture_t a, b;
    uwmp_posture_stats_t st = {0};
    assert_true(uwmp_posture_evaluate(&ctx, q0, &a, &st));
    assert_true(uwmp_posture_evaluate(&ctx, q1, &b, &st));
    assert_false(uwmp_motion_clear(&ctx, q0, q1, &st));
    /* Without the obstacle the same motion is clear. */
    world(0, 0, 0, 0);
    assert_true(uwmp_motion_clear(&ctx, q0, q1, &st));
    /* A short motion far from the cube is clear with it too. */
    world(1, c[0], c[1], c[2]);
    const double q2[7] = {-0.5, 0.6, 0, 1.0, 0, 0.5, 0};
    assert_true(uwmp_motion_clear(&ctx, q0, q2, &st));
}

/* Second differences of link point k along the motion q0 -> q1 at t
 * (step 1e-3 of t): |d2p_k/dt2| within about 1e-4 mm. */
static double point_accel_mm(const double q0[7], const double q1[7], double t, int k)
{
    const double h = 1e-3;
    uwmp_fk_t f[3];
    for (int s = 0; s < 3; s++) {
        double q[7];
        for (int j = 0; j < 7; j++)
            q[j] = q0[j] + (t + (s - 1) * h) * (q1[j] - q0[j]);
        uwmp_arm_fk(&arm, q, &ctx.base_in_w, &f[s]);
    }
    double d2 = 0.0;
    for (int a = 0; a < 3; a++) {
        const double acc = (f[0].point_mm[k][a] - 2.0 * f[1].point_mm[k][a] + f[2].point_mm[k][a]) /
                           (h * h);
        d2 += acc * acc;
    }
    return sqrt(d2);
}

/* The motion's rates bound every link point (uwmp_motion_rates):
 * random motions, one joint alone (where the bound on the acceleration,
 * dq^2 D, is reached: a circle about that axis) or all of them (up to
 * +-1 rad each): |d2p/dt2| <= A_k everywhere, and the single-joint cases
 * come within 1e-3 of it (so a dropped term fails). Then
 * uwmp_motion_point_reach_mm, followed densely through random intervals:
 * no point strays from the middle posture's farther than its bound, which
 * is never looser than the Lipschitz one (h S_k). For a self-motion
 * (joints 1 and 3 turned opposite about the same vertical axis: the wrist
 * stays put) it is far tighter at the wrist. */
static void test_motion_rates_bound_every_point(void **state)
{
    (void)state;
    world(0, 0, 0, 0);
    uwmp_rng_t rng;
    uwmp_rng_seed(&rng, 77);
    double tightest = 0.0; /* of |p''| / A_k over the single-joint motions */
    for (int trial = 0; trial < 400; trial++) {
        const bool single = trial % 2 == 0;
        double q0[7], q1[7];
        for (int j = 0; j < 7; j++) {
            q0[j] = 4.0 * uwmp_rng_uniform(&rng) - 2.0;
            const bool moves = !single || j == (trial / 2) % 6; /* joint 7 moves no link point */
            q1[j] = q0[j] + (moves ? 2.0 * uwmp_rng_uniform(&rng) - 1.0 : 0.0);
        }
        uwmp_motion_rates_t rates;
        uwmp_motion_rates(&ctx, q0, q1, &rates);
        for (int s = 1; s < 10; s++)
            for (int k = 1; k < UWMP_ARM_POINTS; k++) {
                const double acc = point_accel_mm(q0, q1, s / 10.0, k);
                assert_true(acc <= rates.accel_mm[k] * (1.0 + 1e-6) + 1e-3);
                if (single && rates.accel_mm[k] > 10.0)
                    tightest = fmax(tightest, acc / rates.accel_mm[k]);
            }
        const double half = 0.5 * pow(0.5, (double)uwmp_rng_below(&rng, 6));
        const double mid = half + (1.0 - 2.0 * half) * uwmp_rng_uniform(&rng);
        double qm[7];
        for (int j = 0; j < 7; j++)
            qm[j] = q0[j] + mid * (q1[j] - q0[j]);
        uwmp_fk_t fm;
        uwmp_arm_fk(&arm, qm, &ctx.base_in_w, &fm);
        double bound[UWMP_ARM_POINTS];
        for (int k = 0; k < UWMP_ARM_POINTS; k++) {
            bound[k] = uwmp_motion_point_reach_mm(&ctx, &rates, &fm, k, half);
            assert_true(bound[k] <= half * rates.speed_mm[k] + 1e-12);
        }
        for (int s = -100; s <= 100; s++) {
            double q[7];
            for (int j = 0; j < 7; j++)
                q[j] = q0[j] + (mid + half * s / 100.0) * (q1[j] - q0[j]);
            uwmp_fk_t f;
            uwmp_arm_fk(&arm, q, &ctx.base_in_w, &f);
            for (int k = 0; k < UWMP_ARM_POINTS; k++) {
                double d2 = 0.0;
                for (int a = 0; a < 3; a++)
                    d2 += (f.point_mm[k][a] - fm.point_mm[k][a]) *
                          (f.point_mm[k][a] - fm.point_mm[k][a]);
                assert_true(sqrt(d2) <= bound[k] + 1e-9);
            }
        }
    }
    assert_true(tightest > 0.999);
    const double up0[7] = {0.3, 0, 0, 0.4, 0, 0, 0};
    const double up1[7] = {0.5, 0, -0.2, 0.4, 0, 0, 0};
    const double upm[7] = {0.4, 0, -0.1, 0.4, 0, 0, 0};
    uwmp_motion_rates_t rates;
    uwmp_motion_rates(&ctx, up0, up1, &rates);
    uwmp_fk_t fm;
    uwmp_arm_fk(&arm, upm, &ctx.base_in_w, &fm);
    assert_true(uwmp_motion_point_reach_mm(&ctx, &rates, &fm, 3, 0.5) < 0.25 * 0.5 * rates.speed_mm[3]);
}

/* uwmp_posture_node_valid decides what uwmp_posture_node_score decides
 * (the goal's postures take the former, the search's the latter): Table
 * I's two boxes and a third near the arm, tool poses on a grid around
 * them, every IK solution of every sample, at margins 0, 10 and 25 mm.
 * Fails if the validity check asks the oracle something else (a margin
 * off by the link radius, say). Both outcomes occur. */
static void test_node_valid_agrees_with_node_score(void **state)
{
    (void)state;
    uwmp_arm_default_pa10(&arm);
    uwmp_scene_default(&scene);
    const double lo[3] = {-1000, -1000, -200}, hi[3] = {1000, 1000, 1200};
    memcpy(scene.bounds_min_mm, lo, sizeof lo);
    memcpy(scene.bounds_max_mm, hi, sizeof hi);
    const uwmp_box_t boxes[3] = {{{330, -480, 440}, {370, -450, 460}},
                                 {{280, -650, 290}, {320, -620, 310}},
                                 {{150, -400, 500}, {250, -300, 620}}};
    scene.num_boxes = 3;
    memcpy(scene.boxes, boxes, sizeof boxes);
    uwmp_fault_t f;
    assert_int_equal(uwmp_ws_build(&ws, &scene, NULL, &f), UWMP_OK);
    uwmp_settings_default(&settings);
    settings.theta3_samples = 12;
    int valid = 0, invalid = 0;
    const double margins[3] = {0.0, 10.0, 25.0};
    for (int m = 0; m < 3; m++) {
        settings.link_clearance_min_mm = margins[m];
        uwmp_posture_init(&ctx, &arm, &ws, &scene, &settings);
        ctx.candidate = candidates;
        for (int x = 250; x <= 450; x += 50)
            for (int y = -700; y <= -300; y += 100)
                for (int z = 100; z <= 500; z += 100) {
                    uwmp_pose_t w, b;
                    tool_down_at(x, y, z, &w);
                    uwmp_pose_mul(&ctx.w_in_base, &w, &b);
                    for (int32_t k = 0; k < settings.theta3_samples; k++) {
                        uwmp_ik_result_t ik;
                        const int32_t n = uwmp_posture_solve_sample(&ctx, &b, k, &ik);
                        for (int32_t j = 0; j < n; j++) {
                            uwmp_posture_stats_t s1 = {0}, s2 = {0};
                            double terms;
                            const double still[3] = {0, 0, 0};
                            const bool scored = uwmp_posture_node_score(
                                &ctx, &b, ik.solution[j].joints_rad, ik.solution[j].branch, still,
                                &terms, &s1);
                            const bool ok = uwmp_posture_node_valid(&ctx, &b, ik.solution[j].joints_rad,
                                                                    ik.solution[j].branch, &s2);
                            assert_int_equal(ok, scored);
                            valid += ok;
                            invalid += !ok;
                        }
                    }
                }
    }
    assert_true(valid > 100);
    assert_true(invalid > 100);
}

/* The motion check covers every posture of the motion, not only the
 * middle one: obstacle cubes at the elbow of the posture a quarter and
 * three quarters of the way (none at the ends or the middle) block it,
 * while the end and middle postures themselves are clear. A long motion
 * checked against many random obstacle cubes agrees with a dense sampling
 * of the motion (every 1/2000) whenever that finds a posture nearer than the
 * margin. Fails if the growth of the capsules is lost or of the wrong sign
 * (then only the sampled postures would be checked). */
static void test_motion_check_covers_the_whole_motion(void **state)
{
    (void)state;
    const double q0[7] = {-0.8, 0.6, 0, 1.0, 0, 0.5, 0};
    const double q1[7] = {0.8, 0.6, 0, 1.0, 0, 0.5, 0};
    for (int which = 0; which < 2; which++) {
        const double t = which ? 0.75 : 0.25;
        double qt[7];
        for (int j = 0; j < 7; j++)
            qt[j] = q0[j] + t * (q1[j] - q0[j]);
        uwmp_arm_default_pa10(&arm);
        uwmp_fk_t fk;
        uwmp_arm_fk(&arm, qt, NULL, &fk);
        world(1, (int32_t)floor(fk.point_mm[2][0] / 10), (int32_t)floor(fk.point_mm[2][1] / 10),
              (int32_t)floor(fk.point_mm[2][2] / 10));
        const double qm[7] = {0.0, 0.6, 0, 1.0, 0, 0.5, 0};
        uwmp_posture_t a;
        uwmp_posture_stats_t st = {0};
        assert_true(uwmp_posture_evaluate(&ctx, q0, &a, &st));
        assert_true(uwmp_posture_evaluate(&ctx, q1, &a, &st));
        assert_true(uwmp_posture_evaluate(&ctx, qm, &a, &st));
        assert_false(uwmp_motion_clear(&ctx, q0, q1, &st));
    }
    /* random single cubes near the swept elbow and wrist */
    uwmp_rng_t rng;
    uwmp_rng_seed(&rng, 31);
    int blocked = 0;
    for (int trial = 0; trial < 60; trial++) {
        const double t = uwmp_rng_uniform(&rng);
        double qt[7];
        for (int j = 0; j < 7; j++)
            qt[j] = q0[j] + t * (q1[j] - q0[j]);
        uwmp_fk_t fk;
        uwmp_arm_fk(&arm, qt, NULL, &fk);
        const int p = 2 + (int)uwmp_rng_below(&rng, 2);
        world(1, (int32_t)floor((fk.point_mm[p][0] + 80 * (uwmp_rng_uniform(&rng) - 0.5)) / 10),
              (int32_t)floor((fk.point_mm[p][1] + 80 * (uwmp_rng_uniform(&rng) - 0.5)) / 10),
              (int32_t)floor((fk.point_mm[p][2] + 80 * (uwmp_rng_uniform(&rng) - 0.5)) / 10));
        bool dense_hit = false;
        for (int k = 0; k <= 2000 && !dense_hit; k++) {
            double q[7];
            for (int j = 0; j < 7; j++)
                q[j] = q0[j] + (k / 2000.0) * (q1[j] - q0[j]);
            uwmp_arm_fk(&arm, q, &ctx.base_in_w, &fk);
            for (int m = 0; m < UWMP_ARM_LINKS && !dense_hit; m++) {
                uwmp_capsule_t cap;
                uwmp_link_capsule(&arm, &fk, m, &cap);
                uwmp_link_distance_t d;
                dense_hit = uwmp_capsule_distance_mm(&ws, &cap, &d) < settings.link_clearance_min_mm;
            }
        }
        uwmp_posture_stats_t st = {0};
        if (dense_hit) {
            assert_false(uwmp_motion_clear(&ctx, q0, q1, &st));
            blocked++;
        }
    }
    assert_true(blocked > 10);
}

/* The drag terms are scaled so that their weight means what it says:
 * g3' = g3 / sum(a_m) for the paper's area lies in [0, 1] and reaches well
 * above 0 for some posture (every A_m <= a_m); the Morison force against
 * its broadside reference likewise. Fails if a unit factor in the scales is
 * off (mm^2 -> m^2, mm -> m), which would make the drag term vanish or
 * swamp E. */
static void test_drag_terms_are_scaled(void **state)
{
    (void)state;
    world(0, 0, 0, 0);
    uwmp_rng_t rng;
    uwmp_rng_seed(&rng, 21);
    double most_area = 0.0, most_force = 0.0;
    for (int t = 0; t < 200; t++) {
        double q[7], prev[7];
        for (int j = 0; j < 7; j++) {
            q[j] = arm.lower_rad[j] + (arm.upper_rad[j] - arm.lower_rad[j]) * uwmp_rng_uniform(&rng);
            prev[j] = q[j] + 0.05 * (uwmp_rng_uniform(&rng) - 0.5);
        }
        const double v[3] = {0.05, 0.0, 0.0};
        uwmp_posture_t before, now;
        uwmp_posture_stats_t st = {0};
        if (!uwmp_posture_describe(&ctx, prev, NULL, v, 1.0, &before, &st) ||
            !uwmp_posture_describe(&ctx, q, &before, v, 0.2, &now, &st))
            continue;
        assert_true(now.drag_area_m2 >= 0.0 && now.drag_area_m2 <= ctx.drag_area_sum_m2 * (1 + 1e-12));
        most_area = fmax(most_area, now.drag_area_m2 / ctx.drag_area_sum_m2);
        most_force = fmax(most_force, now.drag_n / ctx.drag_ref_n);
    }
    assert_true(most_area > 0.3); /* some posture stands well across the flow */
    assert_true(most_force > 1e-3 && most_force < 1e3);
    /* the scale of the paper's term is sum a_m in m^2: PA-10 links are
     * decimetres thick and long, so between 0.01 and 1 m^2 */
    assert_true(ctx.drag_area_sum_m2 > 0.01 && ctx.drag_area_sum_m2 < 1.0);
    /* and the Morison scale is, as posture.h defines it, every link
     * broadside to the reference flow (|current| + tip speed), SI units */
    double broadside = 0.0;
    const double v_ref = settings.tip_speed_mps; /* still water here */
    for (int m = 0; m < UWMP_ARM_LINKS; m++)
        broadside += 0.5 * scene.fluid_density * arm.drag_cd[m] * (arm.drag_diameter_mm[m] / 1000.0) *
                     (arm.drag_length_mm[m] / 1000.0) * v_ref * v_ref;
    assert_double_equal(ctx.drag_ref_n, broadside, 1e-12 * broadside);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_drag_terms_are_scaled),
        cmocka_unit_test(test_motion_check_covers_the_whole_motion),
        cmocka_unit_test(test_motion_rates_bound_every_point),
        cmocka_unit_test(test_node_valid_agrees_with_node_score),
        cmocka_unit_test(test_joint_weights),
        cmocka_unit_test(test_g1_by_hand),
        cmocka_unit_test(test_limit_term_by_hand),
        cmocka_unit_test(test_g2_by_hand),
        cmocka_unit_test(test_select_reaches_the_pose),
        cmocka_unit_test(test_excluded_over_step),
        cmocka_unit_test(test_excluded_by_contact),
        cmocka_unit_test(test_excluded_by_threshold),
        cmocka_unit_test(test_out_of_reach),
        cmocka_unit_test(test_motion_collision),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
