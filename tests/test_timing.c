/* Time parameterization (timing.h): the closed-form trapezoid and triangle
 * of a straight move, the limits checked by finite differences densely over
 * the interpolated motion (not only at the waypoints) of synthetic and of
 * planned trajectories, rest at both ends, the tip speed where the limits
 * allow, and the wrench of a trajectory at rest in still water. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "support/uwmp_test.h"
#include "uwmp/drag.h"
#include "uwmp/planner.h"
#include "uwmp/problem_io.h"
#include "uwmp/rng.h"
#include "uwmp/timing.h"

#define DENSE 400        /* finite-difference steps per segment */
#define LIMIT_SLACK 1e-6 /* relative: rounding of the differences */

static uwmp_arm_t arm;
static uwmp_problem_t problem;
static uwmp_planner_t planner;
static uwmp_trajectory_t traj;

static int setup(void **state)
{
    (void)state;
    uwmp_arm_default_pa10(&arm);
    return 0;
}

static const uwmp_timing_env_t still_water = {
    .base_in_w = {.r = {1, 0, 0, 0, 1, 0, 0, 0, 1}, .t_mm = {0, 0, 0}},
    .current_mps = {0, 0, 0},
    .fluid_density = 1025.0,
    .tip_speed_mps = 0.0,
};

/* The textbook trapezoid of one joint moving d rad from rest to rest with
 * |v| <= vmax, |a| <= amax (or the triangle when d < vmax^2 / amax). */
static double trapezoid_q(double d, double vmax, double amax, double t, double *total)
{
    double ta = vmax / amax, T = d / vmax + ta;
    if (d < vmax * vmax / amax) {
        ta = sqrt(d / amax);
        T = 2 * ta;
    }
    *total = T;
    const double vpeak = amax * ta;
    if (t < ta)
        return 0.5 * amax * t * t;
    if (t < T - ta)
        return 0.5 * amax * ta * ta + vpeak * (t - ta);
    return d - 0.5 * amax * (T - t) * (T - t);
}

/* A two-waypoint trajectory q0 -> q1 with the tip standing still (so the
 * joint limits alone decide). */
static void straight(const double q0[], const double q1[])
{
    memset(&traj, 0, sizeof traj);
    traj.num_waypoints = 2;
    memcpy(traj.waypoint[0].joints_rad, q0, sizeof traj.waypoint[0].joints_rad);
    memcpy(traj.waypoint[1].joints_rad, q1, sizeof traj.waypoint[1].joints_rad);
    assert_true(uwmp_timing_apply(&arm, &still_water, &traj, NULL));
}

static void test_straight_move_is_the_trapezoid(void **state)
{
    (void)state;
    /* Joint 2 (1 rad/s, 2 rad/s^2) moves 1.2 rad and binds; joint 5 moves
     * 2 rad at 2 pi rad/s and would need less. */
    const double q0[UWMP_MAX_JOINTS] = {0, -0.6, 0, 0.3, -1.0, 0, 0};
    const double q1[UWMP_MAX_JOINTS] = {0, 0.6, 0, 0.3, 1.0, 0, 0};
    straight(q0, q1);
    double T;
    (void)trapezoid_q(1.2, arm.max_velocity_rad_s[1], arm.max_acceleration_rad_s2[1], 0, &T);
    assert_double_equal(T, 1.2 / 1.0 + 1.0 / 2.0, 1e-12); /* d / v + v / a */
    assert_double_equal(traj.duration_s, T, 1e-12);
    assert_double_equal(traj.waypoint[1].time_s, T, 1e-12);
    for (int k = 0; k <= 100; k++) {
        const double t = T * k / 100.0;
        double q[UWMP_MAX_JOINTS], qd[UWMP_MAX_JOINTS], qdd[UWMP_MAX_JOINTS], total;
        uwmp_timing_state_at(&arm, &traj, 0.0, t, q, qd, qdd);
        const double expect = -0.6 + trapezoid_q(1.2, 1.0, 2.0, t, &total);
        assert_double_equal(q[1], expect, 1e-12);
        assert_double_equal(q[4], -1.0 + (expect + 0.6) / 1.2 * 2.0,
                            1e-12); /* on the straight segment */
        assert_double_equal(q[3], 0.3, 0.0);
    }
    assert_double_equal(traj.peak_velocity_ratio, 1.0, 1e-12);
    assert_double_equal(traj.peak_acceleration_ratio, 1.0, 1e-12);
}

static void test_short_move_is_the_triangle(void **state)
{
    (void)state;
    const double q0[UWMP_MAX_JOINTS] = {0};
    const double q1[UWMP_MAX_JOINTS] = {0.2, 0, 0, 0, 0, 0, 0}; /* < vmax^2 / amax = 0.5 rad */
    straight(q0, q1);
    double T;
    (void)trapezoid_q(0.2, 1.0, 2.0, 0, &T);
    assert_double_equal(traj.duration_s, 2.0 * sqrt(0.2 / 2.0), 1e-12);
    assert_double_equal(traj.duration_s, T, 1e-12);
    for (int k = 0; k <= 50; k++) {
        double q[UWMP_MAX_JOINTS], total;
        const double t = T * k / 50.0;
        uwmp_timing_state_at(&arm, &traj, 0.0, t, q, NULL, NULL);
        assert_double_equal(q[0], trapezoid_q(0.2, 1.0, 2.0, t, &total), 1e-12);
    }
    assert_true(traj.peak_velocity_ratio < 1.0);
}

/* Central finite differences of the joints over the whole timed motion, DENSE
 * steps per segment: no velocity or acceleration beyond the limits, the
 * waypoints reached at their time_s at rest, the motion at rest at both ends. */
static void check_limits_densely(const uwmp_trajectory_t *t, double tip_speed_mps)
{
    const int n = arm.num_joints;
    double worst_v = 0, worst_a = 0;
    for (int32_t i = 0; i + 1 < t->num_waypoints; i++) {
        const double t0 = t->waypoint[i].time_s, T = t->waypoint[i + 1].time_s - t0;
        assert_true(T >= 0.0);
        double q[UWMP_MAX_JOINTS];
        uwmp_timing_state_at(&arm, t, tip_speed_mps, t0, q, NULL, NULL);
        for (int j = 0; j < n; j++)
            assert_double_equal(q[j], t->waypoint[i].joints_rad[j], 1e-12);
        for (int j = 0; j < n; j++)
            assert_double_equal(t->waypoint[i].joint_velocities_rad_s[j], 0.0, 0.0);
        if (!(T > 0.0))
            continue;
        const double h = T / DENSE;
        for (int k = 1; k < DENSE; k++) {
            double qm[UWMP_MAX_JOINTS], q0[UWMP_MAX_JOINTS], qp[UWMP_MAX_JOINTS];
            const double tk = t0 + k * h;
            uwmp_timing_state_at(&arm, t, tip_speed_mps, tk - h, qm, NULL, NULL);
            uwmp_timing_state_at(&arm, t, tip_speed_mps, tk, q0, NULL, NULL);
            uwmp_timing_state_at(&arm, t, tip_speed_mps, tk + h, qp, NULL, NULL);
            for (int j = 0; j < n; j++) {
                const double v = fabs(qp[j] - qm[j]) / (2 * h) / arm.max_velocity_rad_s[j];
                const double a = fabs(qp[j] - 2 * q0[j] + qm[j]) / (h * h) /
                                 arm.max_acceleration_rad_s2[j];
                worst_v = fmax(worst_v, v);
                worst_a = fmax(worst_a, a);
            }
        }
    }
    assert_true(worst_v <= 1.0 + LIMIT_SLACK);
    assert_true(worst_a <= 1.0 + 1e-4); /* h^2 in the denominator: rounding is larger */
    assert_true(t->peak_velocity_ratio <= 1.0 + 1e-12);
    assert_true(t->peak_acceleration_ratio <= 1.0 + 1e-12);
    /* at rest at both ends */
    double qd[UWMP_MAX_JOINTS];
    uwmp_timing_state_at(&arm, t, tip_speed_mps, 0.0, NULL, qd, NULL);
    for (int j = 0; j < n; j++)
        assert_double_equal(qd[j], 0.0, 0.0);
    uwmp_timing_state_at(&arm, t, tip_speed_mps, t->duration_s, NULL, qd, NULL);
    for (int j = 0; j < n; j++)
        assert_double_equal(qd[j], 0.0, 1e-12); /* the end time is a sum: rounding */
}

static void test_random_paths_keep_the_limits(void **state)
{
    (void)state;
    uwmp_rng_t rng;
    uwmp_rng_seed(&rng, 16);
    for (int trial = 0; trial < 20; trial++) {
        memset(&traj, 0, sizeof traj);
        traj.num_waypoints = 2 + (int32_t)(uwmp_rng_next(&rng) % 30);
        const double step = trial < 10 ? 0.05 : 1.5; /* small planner-like steps and long swings */
        for (int32_t i = 0; i < traj.num_waypoints; i++)
            for (int j = 0; j < arm.num_joints; j++) {
                const double prev = i ? traj.waypoint[i - 1].joints_rad[j] : 0.0;
                traj.waypoint[i].joints_rad[j] = prev + step * (2.0 * uwmp_rng_uniform(&rng) - 1.0);
            }
        uwmp_timing_env_t env = still_water;
        env.tip_speed_mps = trial < 10 ? 0.05 : 0.0; /* the long swings: the joint limits alone bind */
        assert_true(uwmp_timing_apply(&arm, &env, &traj, NULL));
        check_limits_densely(&traj, env.tip_speed_mps);
    }
}

/* The tip cruises at tip_speed_mps when no joint limit binds: joint 2 turns
 * 0.01 rad at the zero pose, the tip 1000 mm from its axis moves 10 mm at
 * 1000 mm per unit s all the way (an arc). */
static void test_tip_speed_when_the_limits_allow(void **state)
{
    (void)state;
    const double q0[UWMP_MAX_JOINTS] = {0}, q1[UWMP_MAX_JOINTS] = {0, 0.01, 0, 0, 0, 0, 0};
    uwmp_segment_profile_t p;
    uwmp_timing_segment(&arm, q0, q1, 0.05, &p); /* 10 mm at 50 mm/s: 5 per s */
    assert_double_equal(p.rate_per_s, 5.0, 1e-9);
    assert_double_equal(p.duration_s, 1.0 / 5.0 + 5.0 / (2.0 / 0.01), 1e-9);
    uwmp_timing_segment(&arm, q0, q1, 50.0,
                        &p); /* asked too fast: the acceleration limit binds (a triangle) */
    assert_double_equal(p.rate_per_s, sqrt(arm.max_acceleration_rad_s2[1] / 0.01), 1e-12);
    const double far[UWMP_MAX_JOINTS] = {0, 0.8, 0, 0, 0, 0, 0}; /* long enough to cruise */
    uwmp_timing_segment(&arm, q0, far, 50.0, &p); /* asked too fast: the speed limit binds */
    assert_double_equal(p.rate_per_s * 0.8, arm.max_velocity_rad_s[1], 1e-12);
    uwmp_timing_segment(&arm, q0, far, 0.0, &p); /* no tip speed: the joint limits alone */
    assert_double_equal(p.rate_per_s * 0.8, arm.max_velocity_rad_s[1], 1e-12);
    const double spin[UWMP_MAX_JOINTS] = {0.8, 0, 0, 0, 0, 0, 0}; /* turns the tip about its own axis */
    uwmp_timing_segment(&arm, q0, spin, 0.05, &p);
    assert_double_equal(p.rate_per_s * 0.8, arm.max_velocity_rad_s[0], 1e-12); /* the tip stands still */
    uwmp_timing_segment(&arm, q0, q0, 0.05, &p);                               /* nothing moves */
    assert_double_equal(p.duration_s, 0.0, 0.0);
}

/* Over the whole timed Table I motion the tip is never much faster than
 * tip_speed_mps (sampled within each segment; between the samples it may be
 * a little faster). */
static void check_tip_speed(const uwmp_trajectory_t *t, double tip_speed_mps, double *peak_mps)
{
    *peak_mps = 0.0;
    for (int k = 0; k <= 20000; k++) {
        double q[UWMP_MAX_JOINTS], qd[UWMP_MAX_JOINTS], v[UWMP_ARM_POINTS][3];
        uwmp_timing_state_at(&arm, t, tip_speed_mps, t->duration_s * k / 20000.0, q, qd, NULL);
        uwmp_fk_t fk;
        uwmp_arm_fk(&arm, q, NULL, &fk);
        uwmp_timing_point_velocities(&arm, &fk, qd, v);
        const double *tip = v[UWMP_ARM_POINTS - 1];
        *peak_mps = fmax(*peak_mps, sqrt(tip[0] * tip[0] + tip[1] * tip[1] + tip[2] * tip[2]));
    }
}

/* Plan path, with drag_model and a current when current is not NULL. */
static void plan_in(const char *path, uwmp_drag_model_t model, const double *current)
{
    uwmp_parse_error_t err;
    if (uwmp_problem_load(path, &problem, &err) != 0)
        fail_msg("%s:%ld: %s: %s", err.file, err.line, err.key, err.message);
    if (current) {
        memcpy(problem.scene.current_mps, current, sizeof problem.scene.current_mps);
        problem.request.settings.drag_model = model;
    }
    uwmp_fault_t f;
    assert_int_equal(uwmp_planner_init(&planner, NULL, &f), UWMP_OK);
    assert_int_equal(uwmp_planner_set_scene(&planner, &problem.scene, &f), UWMP_OK);
    problem.request.deadline_us = UWMP_MAX_DEADLINE_US; /* the check, not the clock, is under test */
    assert_int_equal(uwmp_planner_plan(&planner, &problem.request, NULL), UWMP_STATUS_OK);
}

static void plan(const char *path)
{
    plan_in(path, UWMP_DRAG_PAPER, NULL);
}

static void test_table1_is_timed_within_the_limits(void **state)
{
    (void)state;
    plan("tools/scenes/table1.problem");
    const uwmp_trajectory_t *t = &planner.traj;
    assert_true(t->num_waypoints > 2);
    check_limits_densely(t, problem.request.settings.tip_speed_mps);
    assert_double_equal(t->duration_s, t->waypoint[t->num_waypoints - 1].time_s, 0.0);
    double peak_tip;
    check_tip_speed(t, problem.request.settings.tip_speed_mps, &peak_tip);
    print_message("table1: peak tip speed %.4f m/s (tip_speed_mps %.3f)\n", peak_tip,
                  problem.request.settings.tip_speed_mps);
    assert_true(peak_tip <= 1.02 * problem.request.settings.tip_speed_mps);
    assert_true(peak_tip >= 0.98 * problem.request.settings.tip_speed_mps); /* it does cruise at it */
    /* no segment's tip chord is faster than tip_speed_mps on average */
    for (int32_t i = 1; i < t->num_waypoints; i++) {
        const double *a = t->waypoint[i - 1].tip_mm, *b = t->waypoint[i].tip_mm;
        const double chord_m = sqrt((b[0] - a[0]) * (b[0] - a[0]) + (b[1] - a[1]) * (b[1] - a[1]) +
                                    (b[2] - a[2]) * (b[2] - a[2])) *
                               1e-3;
        const double dt = t->waypoint[i].time_s - t->waypoint[i - 1].time_s;
        assert_true(chord_m <= problem.request.settings.tip_speed_mps * dt * (1 + 1e-12));
    }
    /* still water: the drag is the arm's own motion's, and zero at rest at the start */
    for (int k = 0; k < 3; k++) {
        assert_double_equal(t->waypoint[0].base_force_n[k], 0.0, 1e-12);
        assert_double_equal(t->waypoint[0].base_moment_nm[k], 0.0, 1e-12);
    }
    assert_true(t->peak_base_force_n > 0.0);
    assert_true(t->mean_base_force_n <= t->peak_base_force_n);
    assert_true(t->mean_base_moment_nm <= t->peak_base_moment_nm);
}

/* Every drag model in a current: planned, timed within the limits, and the
 * wrench at the start is the current's alone (the arm at rest). */
static void test_drag_models_in_a_current(void **state)
{
    (void)state;
    const double current[3] = {0.3, 0.2, 0.0};
    const uwmp_drag_model_t models[] = {UWMP_DRAG_PAPER, UWMP_DRAG_MORISON, UWMP_DRAG_MOMENT};
    for (int k = 0; k < 3; k++) {
        plan_in("tools/scenes/table1.problem", models[k], current);
        const uwmp_trajectory_t *t = &planner.traj;
        check_limits_densely(t, problem.request.settings.tip_speed_mps);
        assert_true(t->peak_base_force_n >= t->mean_base_force_n && t->mean_base_force_n > 0.0);
        double f[3], m[3];
        const double still[UWMP_ARM_POINTS][3] = {{0}};
        uwmp_drag_arm_wrench(&arm, (const double(*)[3])t->waypoint[0].link_points_mm, still, current,
                             problem.scene.fluid_density, planner.posture.base_in_w.t_mm, f, m);
        for (int c = 0; c < 3; c++) {
            assert_double_equal(t->waypoint[0].base_force_n[c], f[c], 1e-9);
            assert_double_equal(t->waypoint[0].base_moment_nm[c], m[c], 1e-9);
        }
    }
}

/* The peak and the time mean of |F| and |M| against a dense sampling of the
 * timed motion (20000 instants, trapezoidal rule), in a current and in still
 * water. */
static void check_wrench_summary(const uwmp_trajectory_t *t, const double current[3], double *err_peak,
                                 double *err_mean)
{
    const int steps = 20000;
    double peak_f = 0, peak_m = 0, int_f = 0, int_m = 0, prev_f = 0, prev_m = 0;
    const double dt = t->duration_s / steps;
    for (int k = 0; k <= steps; k++) {
        double q[UWMP_MAX_JOINTS], qd[UWMP_MAX_JOINTS], v[UWMP_ARM_POINTS][3], f[3], m[3];
        uwmp_timing_state_at(&arm, t, problem.request.settings.tip_speed_mps, k * dt, q, qd, NULL);
        uwmp_fk_t fk;
        uwmp_arm_fk(&arm, q, &planner.posture.base_in_w, &fk);
        uwmp_timing_point_velocities(&arm, &fk, qd, v);
        uwmp_drag_arm_wrench(&arm, (const double(*)[3])fk.point_mm, (const double(*)[3])v, current,
                             problem.scene.fluid_density, planner.posture.base_in_w.t_mm, f, m);
        const double nf = sqrt(f[0] * f[0] + f[1] * f[1] + f[2] * f[2]);
        const double nm = sqrt(m[0] * m[0] + m[1] * m[1] + m[2] * m[2]);
        peak_f = fmax(peak_f, nf);
        peak_m = fmax(peak_m, nm);
        if (k) {
            int_f += 0.5 * dt * (nf + prev_f);
            int_m += 0.5 * dt * (nm + prev_m);
        }
        prev_f = nf;
        prev_m = nm;
    }
    *err_peak = fmax(fabs(t->peak_base_force_n / peak_f - 1), fabs(t->peak_base_moment_nm / peak_m - 1));
    *err_mean = fmax(fabs(t->mean_base_force_n * t->duration_s / int_f - 1),
                     fabs(t->mean_base_moment_nm * t->duration_s / int_m - 1));
}

static void test_wrench_summary_against_dense_sampling(void **state)
{
    (void)state;
    const double still[3] = {0, 0, 0}, current[3] = {0.3, 0.2, 0.0};
    double ep, em;
    plan("tools/scenes/table1.problem");
    check_wrench_summary(&planner.traj, still, &ep, &em);
    print_message("table1, still water: peak off by %.2g, mean by %.2g (relative)\n", ep, em);
    assert_true(ep < 1e-3 && em < 1e-4); /* measured: 6e-5 and 2e-6 */
    plan_in("tools/scenes/table1.problem", UWMP_DRAG_PAPER, current);
    check_wrench_summary(&planner.traj, current, &ep, &em);
    print_message("table1, current: peak off by %.2g, mean by %.2g (relative)\n", ep, em);
    assert_true(ep < 1e-3 && em < 1e-4); /* measured: 6e-5 and 2e-6 */
}

static void test_deterministic(void **state)
{
    (void)state;
    plan("tools/scenes/table1.problem");
    static uwmp_trajectory_t first;
    first = planner.traj;
    plan("tools/scenes/table1.problem");
    for (int32_t i = 0; i < first.num_waypoints; i++) {
        const uwmp_waypoint_t *a = &first.waypoint[i], *b = &planner.traj.waypoint[i];
        assert_memory_equal(&a->time_s, &b->time_s, sizeof a->time_s);
        assert_memory_equal(a->base_force_n, b->base_force_n, sizeof a->base_force_n);
        assert_memory_equal(a->base_moment_nm, b->base_moment_nm, sizeof a->base_moment_nm);
    }
}

/* An arm at rest in still water: no wrench anywhere. */
static void test_still_arm_still_water_no_wrench(void **state)
{
    (void)state;
    const double q[UWMP_MAX_JOINTS] = {0.3, 0.5, -0.2, 1.2, 0.1, 0.4, 0};
    straight(q, q);
    assert_double_equal(traj.duration_s, 0.0, 0.0);
    assert_double_equal(traj.peak_base_force_n, 0.0, 0.0);
    assert_double_equal(traj.peak_base_moment_nm, 0.0, 0.0);
    for (int k = 0; k < 3; k++)
        assert_double_equal(traj.waypoint[1].base_force_n[k], 0.0, 0.0);
}

/* The link point velocities from the joint axes against a central
 * difference of FK, at random postures and joint rates, in W. */
static void test_point_velocities_against_fk(void **state)
{
    (void)state;
    uwmp_rng_t rng;
    uwmp_rng_seed(&rng, 7);
    uwmp_pose_t base;
    const double xyz[3] = {100, -50, 20}, rpy[3] = {0.1, -0.2, 0.7};
    uwmp_pose_from_xyz_rpy(&base, xyz, rpy);
    for (int trial = 0; trial < 200; trial++) {
        double q[UWMP_MAX_JOINTS], qd[UWMP_MAX_JOINTS], qp[UWMP_MAX_JOINTS], qm[UWMP_MAX_JOINTS];
        const double h = 1e-6; /* s */
        for (int j = 0; j < UWMP_MAX_JOINTS; j++) {
            q[j] = 3.0 * (2 * uwmp_rng_uniform(&rng) - 1);
            qd[j] = arm.max_velocity_rad_s[j] * (2 * uwmp_rng_uniform(&rng) - 1);
            qp[j] = q[j] + h * qd[j];
            qm[j] = q[j] - h * qd[j];
        }
        uwmp_fk_t fk, fp, fm;
        uwmp_arm_fk(&arm, q, &base, &fk);
        uwmp_arm_fk(&arm, qp, &base, &fp);
        uwmp_arm_fk(&arm, qm, &base, &fm);
        double v[UWMP_ARM_POINTS][3];
        uwmp_timing_point_velocities(&arm, &fk, qd, v);
        for (int k = 0; k < UWMP_ARM_POINTS; k++)
            for (int c = 0; c < 3; c++)
                assert_double_equal(v[k][c], (fp.point_mm[k][c] - fm.point_mm[k][c]) / (2 * h) * 1e-3,
                                    1e-6);
        for (int c = 0; c < 3; c++)
            assert_double_equal(v[0][c], 0.0, 0.0); /* the base does not move */
    }
}

static void test_budget_spent_stops(void **state)
{
    (void)state;
    const double q0[UWMP_MAX_JOINTS] = {0}, q1[UWMP_MAX_JOINTS] = {0.5, 0, 0, 0, 0, 0, 0};
    memset(&traj, 0, sizeof traj);
    traj.num_waypoints = 2;
    memcpy(traj.waypoint[0].joints_rad, q0, sizeof q0);
    memcpy(traj.waypoint[1].joints_rad, q1, sizeof q1);
    uwmp_budget_t spent = {.spent = true};
    assert_false(uwmp_timing_apply(&arm, &still_water, &traj, &spent));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup(test_straight_move_is_the_trapezoid, setup),
        cmocka_unit_test_setup(test_short_move_is_the_triangle, setup),
        cmocka_unit_test_setup(test_random_paths_keep_the_limits, setup),
        cmocka_unit_test_setup(test_tip_speed_when_the_limits_allow, setup),
        cmocka_unit_test_setup(test_table1_is_timed_within_the_limits, setup),
        cmocka_unit_test_setup(test_drag_models_in_a_current, setup),
        cmocka_unit_test_setup(test_wrench_summary_against_dense_sampling, setup),
        cmocka_unit_test_setup(test_deterministic, setup),
        cmocka_unit_test_setup(test_still_arm_still_water_no_wrench, setup),
        cmocka_unit_test_setup(test_point_velocities_against_fk, setup),
        cmocka_unit_test_setup(test_budget_spent_stops, setup),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
