/* The arm model and FK: the PA-10 numbers, validation, known poses, the W
 * frame, rigid link lengths, the Jacobian against finite differences. */
#include <string.h>

#include "support/uwmp_test.h"

#include "uwmp/arm.h"
#include "uwmp/linalg.h"
#include "uwmp/rng.h"

#define PI 3.14159265358979323846
#define DEG (PI / 180.0)
#define TOL_MM 1e-9   /* positions from a few products of ~1000 mm */
#define TOL_RAD 1e-12 /* rotation entries, angles */
#define TOL_FD 1e-5   /* central differences, relative to ~1000 mm/rad */

static uwmp_arm_t arm;

static int setup(void **state)
{
    (void)state;
    uwmp_arm_default_pa10(&arm);
    return 0;
}

static void random_q(uwmp_rng_t *rng, double q[7])
{
    for (int i = 0; i < 7; i++)
        q[i] = arm.lower_rad[i] + (arm.upper_rad[i] - arm.lower_rad[i]) * uwmp_rng_uniform(rng);
}

static void test_default_is_the_pa10(void **state)
{
    (void)state;
    assert_string_equal(arm.name, "pa10-7c");
    assert_int_equal(arm.num_joints, 7);
    assert_int_equal(arm.redundant_joint, 2);
    const double d[7] = {317, 0, 450, 0, 480, 0, 70};
    const double alpha[7] = {-PI / 2, PI / 2, -PI / 2, PI / 2, -PI / 2, PI / 2, 0};
    const double lim[7] = {177, 91, 174, 137, 255, 165, 255};
    for (int i = 0; i < 7; i++) {
        assert_double_equal(arm.dh[i].d_mm, d[i], 0);
        assert_double_equal(arm.dh[i].a_mm, 0, 0);
        assert_double_equal(arm.dh[i].alpha_rad, alpha[i], 0);
        assert_double_equal(arm.upper_rad[i], lim[i] * DEG, TOL_RAD);
        assert_double_equal(arm.lower_rad[i], -lim[i] * DEG, TOL_RAD);
    }
    /* Rated speeds 57, 57, 114, 114, 360, 360, 360 deg/s; full speed in 0.5 s. */
    const double speed_deg_s[7] = {57.3, 57.3, 114.6, 114.6, 360, 360, 360};
    for (int i = 0; i < 7; i++) {
        assert_double_equal(arm.max_velocity_rad_s[i], speed_deg_s[i] * DEG, 0.001);
        assert_double_equal(arm.max_acceleration_rad_s2[i], 2.0 * arm.max_velocity_rad_s[i], 1e-12);
    }
    const double radius[4] = {60, 50, 45, 40};
    for (int m = 0; m < UWMP_ARM_LINKS; m++) {
        assert_double_equal(arm.link_radius_mm[m], radius[m], 0);
        assert_double_equal(arm.drag_cd[m], UWMP_DEFAULT_DRAG_CD, 0);
    }
    /* Eq. (8)'s a for the upper arm: diameter 100 mm x 450 mm. */
    assert_double_equal(uwmp_arm_drag_area_mm2(&arm, 1), 100.0 * 450.0, 0);
    assert_double_equal(uwmp_arm_drag_area_mm2(&arm, 4), 0.0, 0);
    uwmp_fault_t fault;
    assert_int_equal(uwmp_arm_validate(&arm, &fault), UWMP_OK);
}

static void test_validate_rejects_bad_models(void **state)
{
    (void)state;
    uwmp_fault_t fault;
    uwmp_arm_t bad = arm;
    bad.num_joints = 0;
    assert_int_equal(uwmp_arm_validate(&bad, &fault), UWMP_ERR_RANGE);
    assert_string_equal(fault.field, "num_joints");

    bad = arm;
    bad.dh[3].d_mm = NAN;
    assert_int_equal(uwmp_arm_validate(&bad, &fault), UWMP_ERR_NOT_FINITE);
    assert_string_equal(fault.field, "dh");
    assert_int_equal(fault.index, 3);

    bad = arm;
    bad.lower_rad[5] = bad.upper_rad[5] + 0.1;
    assert_int_equal(uwmp_arm_validate(&bad, &fault), UWMP_ERR_RANGE);
    assert_string_equal(fault.field, "upper_rad");
    assert_int_equal(fault.index, 5);

    bad = arm;
    bad.upper_rad[4] = 7.0; /* beyond 2 pi */
    assert_int_equal(uwmp_arm_validate(&bad, &fault), UWMP_ERR_RANGE);

    bad = arm;
    bad.max_acceleration_rad_s2[6] = 0.0; /* the timing divides by it */
    assert_int_equal(uwmp_arm_validate(&bad, &fault), UWMP_ERR_RANGE);
    assert_string_equal(fault.field, "max_acceleration_rad_s2");
    assert_int_equal(fault.index, 6);

    bad = arm;
    bad.max_velocity_rad_s[0] = 0.0;
    assert_int_equal(uwmp_arm_validate(&bad, &fault), UWMP_ERR_RANGE);
    assert_string_equal(fault.field, "max_velocity_rad_s");

    bad = arm;
    bad.link_radius_mm[2] = 0.0;
    assert_int_equal(uwmp_arm_validate(&bad, &fault), UWMP_ERR_RANGE);
    assert_string_equal(fault.field, "link_radius_mm");

    bad = arm;
    bad.point_frame[2] = bad.point_frame[1]; /* not increasing */
    assert_int_equal(uwmp_arm_validate(&bad, &fault), UWMP_ERR_RANGE);
    assert_string_equal(fault.field, "point_frame");

    bad = arm;
    bad.tool.r[0] = 1.1; /* not orthonormal */
    assert_int_equal(uwmp_arm_validate(&bad, &fault), UWMP_ERR_RANGE);
    assert_string_equal(fault.field, "tool");

    bad = arm;
    bad.tool.r[8] = -1.0; /* a reflection */
    assert_int_equal(uwmp_arm_validate(&bad, &fault), UWMP_ERR_RANGE);

    assert_int_equal(uwmp_arm_validate(NULL, &fault), UWMP_ERR_BAD_ARG);
}

static void test_limits(void **state)
{
    (void)state;
    double q[7] = {0};
    assert_int_equal(uwmp_arm_first_outside_limits(&arm, q), -1);
    q[1] = arm.upper_rad[1]; /* inclusive */
    assert_int_equal(uwmp_arm_first_outside_limits(&arm, q), -1);
    q[1] = nextafter(arm.upper_rad[1], 10.0);
    assert_int_equal(uwmp_arm_first_outside_limits(&arm, q), 1);
    q[1] = 0;
    q[6] = -256 * DEG;
    assert_int_equal(uwmp_arm_first_outside_limits(&arm, q), 6);
    q[6] = NAN;
    assert_int_equal(uwmp_arm_first_outside_limits(&arm, q), 6);
}

static void assert_point(const double p[3], double x, double y, double z)
{
    assert_double_equal(p[0], x, TOL_MM);
    assert_double_equal(p[1], y, TOL_MM);
    assert_double_equal(p[2], z, TOL_MM);
}

static void test_fk_zero_pose(void **state)
{
    (void)state;
    const double q[7] = {0};
    uwmp_fk_t fk;
    uwmp_arm_fk(&arm, q, NULL, &fk);
    assert_int_equal(fk.num_frames, 9);
    assert_point(fk.point_mm[0], 0, 0, 0);
    assert_point(fk.point_mm[1], 0, 0, 317);
    assert_point(fk.point_mm[2], 0, 0, 767);
    assert_point(fk.point_mm[3], 0, 0, 1247);
    assert_point(fk.point_mm[4], 0, 0, 1317); /* the known value */
    for (int i = 0; i < 9; i++)
        assert_double_equal(fk.frame[8].r[i], (i % 4 == 0) ? 1.0 : 0.0, TOL_RAD);
    uwmp_pose_t tool;
    uwmp_arm_fk_tool(&arm, q, &tool);
    assert_point(tool.t_mm, 0, 0, 1317);
}

static void test_fk_known_poses(void **state)
{
    (void)state;
    uwmp_fk_t fk;
    /* theta2 = 90 deg: the arm lies along +x at shoulder height. */
    double q[7] = {0, PI / 2, 0, 0, 0, 0, 0};
    uwmp_arm_fk(&arm, q, NULL, &fk);
    assert_point(fk.point_mm[2], 450, 0, 317);
    assert_point(fk.point_mm[3], 930, 0, 317);
    assert_point(fk.point_mm[4], 1000, 0, 317);
    /* theta4 = 90 deg: the forearm turns to +x at the elbow. */
    double q4[7] = {0, 0, 0, PI / 2, 0, 0, 0};
    uwmp_arm_fk(&arm, q4, NULL, &fk);
    assert_point(fk.point_mm[3], 480, 0, 767);
    assert_point(fk.point_mm[4], 550, 0, 767);
    /* ... and theta1 = 90 deg turns it all to +y. */
    q4[0] = PI / 2;
    uwmp_arm_fk(&arm, q4, NULL, &fk);
    assert_point(fk.point_mm[4], 0, 550, 767);
    /* At the zero pose joints 1, 3, 5, 7 share the vertical: the tool turns
     * by their sum about z. */
    const double qz[7] = {0.1, 0, 0.2, 0, 0.3, 0, 0.4};
    uwmp_arm_fk(&arm, qz, NULL, &fk);
    double rpy[3];
    uwmp_pose_rpy(&fk.frame[8], rpy);
    assert_double_equal(rpy[0], 0, TOL_RAD);
    assert_double_equal(rpy[1], 0, TOL_RAD);
    assert_double_equal(rpy[2], 1.0, TOL_RAD);
    /* theta6 = 90 deg: the tool tilts, rotation Ry(90 deg), 70 mm along +x. */
    const double q6[7] = {0, 0, 0, 0, 0, PI / 2, 0};
    uwmp_arm_fk(&arm, q6, NULL, &fk);
    assert_point(fk.point_mm[4], 70, 0, 1247);
    uwmp_pose_rpy(&fk.frame[8], rpy);
    assert_double_equal(rpy[1], PI / 2, 1e-7);
}

static void test_fk_in_w(void **state)
{
    (void)state;
    const double xyz[3] = {100, -200, 50}, rpy[3] = {0.2, -0.4, 1.1};
    uwmp_pose_t base;
    uwmp_pose_from_xyz_rpy(&base, xyz, rpy);
    uwmp_rng_t rng;
    uwmp_rng_seed(&rng, 8);
    for (int k = 0; k < 100; k++) {
        double q[7];
        random_q(&rng, q);
        uwmp_fk_t in_b, in_w;
        uwmp_arm_fk(&arm, q, NULL, &in_b);
        uwmp_arm_fk(&arm, q, &base, &in_w);
        for (int p = 0; p < UWMP_ARM_POINTS; p++) {
            double expect[3];
            uwmp_pose_apply(&base, in_b.point_mm[p], expect);
            assert_point(in_w.point_mm[p], expect[0], expect[1], expect[2]);
        }
        uwmp_pose_t tool_w;
        uwmp_pose_mul(&base, &in_b.frame[8], &tool_w);
        double e_mm, e_rad;
        uwmp_pose_error(&tool_w, &in_w.frame[8], &e_mm, &e_rad);
        assert_double_equal(e_mm, 0, TOL_MM);
        assert_double_equal(e_rad, 0, TOL_RAD);
    }
    /* The base point is base_pose's translation. */
    uwmp_fk_t fk;
    const double q0[7] = {0};
    uwmp_arm_fk(&arm, q0, &base, &fk);
    assert_point(fk.point_mm[0], 100, -200, 50);
}

static void test_link_vectors_are_rigid(void **state)
{
    (void)state;
    const double len[4] = {317, 450, 480, 70};
    uwmp_rng_t rng;
    uwmp_rng_seed(&rng, 9);
    for (int k = 0; k < 1000; k++) {
        double q[7];
        random_q(&rng, q);
        uwmp_fk_t fk;
        uwmp_arm_fk(&arm, q, NULL, &fk);
        for (int m = 0; m < 4; m++) {
            const double *a = fk.point_mm[m], *b = fk.point_mm[m + 1];
            const double l = sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) +
                                  (a[2] - b[2]) * (a[2] - b[2]));
            assert_double_equal(l, len[m], TOL_MM);
        }
        /* Rotations stay orthonormal. */
        const double *r = fk.frame[8].r;
        for (int i = 0; i < 3; i++)
            for (int j = 0; j < 3; j++)
                assert_double_equal(r[3 * i] * r[3 * j] + r[3 * i + 1] * r[3 * j + 1] +
                                        r[3 * i + 2] * r[3 * j + 2],
                                    i == j ? 1.0 : 0.0, TOL_RAD);
    }
}

static void test_tool_offset(void **state)
{
    (void)state;
    uwmp_arm_t a = arm;
    const double xyz[3] = {0, 0, 100}, rpy[3] = {0, 0, PI / 2};
    uwmp_pose_from_xyz_rpy(&a.tool, xyz, rpy);
    uwmp_fault_t fault;
    assert_int_equal(uwmp_arm_validate(&a, &fault), UWMP_OK);
    const double q[7] = {0};
    uwmp_fk_t fk;
    uwmp_arm_fk(&a, q, NULL, &fk);
    assert_point(fk.point_mm[4], 0, 0, 1417);
    assert_point(fk.point_mm[3], 0, 0, 1247); /* the wrist does not move */
}

static void test_pose_helpers(void **state)
{
    (void)state;
    const double xyz[3] = {1, 2, 3}, rpy[3] = {0.5, 0.25, -1.5};
    uwmp_pose_t a, inv, id;
    uwmp_pose_from_xyz_rpy(&a, xyz, rpy);
    uwmp_pose_inverse(&a, &inv);
    uwmp_pose_mul(&a, &inv, &id);
    for (int i = 0; i < 9; i++)
        assert_double_equal(id.r[i], (i % 4 == 0) ? 1.0 : 0.0, TOL_RAD);
    for (int i = 0; i < 3; i++)
        assert_double_equal(id.t_mm[i], 0, TOL_RAD);
    double e_mm, e_rad;
    uwmp_pose_t b = a;
    const double small[3] = {0, 0, 1e-3};
    uwmp_pose_t turn;
    uwmp_pose_from_xyz_rpy(&turn, (const double[3]){0, 0, 0}, small);
    uwmp_pose_mul(&b, &turn, &b);
    uwmp_pose_error(&a, &b, &e_mm, &e_rad);
    assert_double_equal(e_mm, 0, TOL_RAD);
    assert_double_equal(e_rad, 1e-3, TOL_RAD);
    /* Half a turn is measured as pi. */
    uwmp_pose_from_xyz_rpy(&turn, (const double[3]){0, 0, 0}, (const double[3]){PI, 0, 0});
    uwmp_pose_mul(&a, &turn, &b);
    uwmp_pose_error(&a, &b, &e_mm, &e_rad);
    assert_double_equal(e_rad, PI, TOL_RAD);
}

static void test_jacobian_against_finite_differences(void **state)
{
    (void)state;
    uwmp_rng_t rng;
    uwmp_rng_seed(&rng, 10);
    const double h = 1e-6;
    for (int k = 0; k < 20; k++) {
        double q[7], j[42];
        random_q(&rng, q);
        uwmp_arm_jacobian(&arm, q, j);
        for (int c = 0; c < 7; c++) {
            double qp[7], qm[7];
            memcpy(qp, q, sizeof qp);
            memcpy(qm, q, sizeof qm);
            qp[c] += h;
            qm[c] -= h;
            uwmp_pose_t tp, tm;
            uwmp_arm_fk_tool(&arm, qp, &tp);
            uwmp_arm_fk_tool(&arm, qm, &tm);
            for (int r = 0; r < 3; r++)
                assert_double_equal(j[7 * r + c], (tp.t_mm[r] - tm.t_mm[r]) / (2 * h), TOL_FD * 1000);
            /* Angular part: the skew of dR R^T. */
            double dr[9];
            for (int i = 0; i < 9; i++)
                dr[i] = (tp.r[i] - tm.r[i]) / (2 * h);
            uwmp_pose_t t0;
            uwmp_arm_fk_tool(&arm, q, &t0);
            double w[9]; /* dR R^T */
            for (int a = 0; a < 3; a++)
                for (int b = 0; b < 3; b++)
                    w[3 * a + b] = dr[3 * a] * t0.r[3 * b] + dr[3 * a + 1] * t0.r[3 * b + 1] +
                                   dr[3 * a + 2] * t0.r[3 * b + 2];
            assert_double_equal(j[7 * 3 + c], w[7], TOL_FD);
            assert_double_equal(j[7 * 4 + c], w[2], TOL_FD);
            assert_double_equal(j[7 * 5 + c], w[3], TOL_FD);
        }
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup(test_default_is_the_pa10, setup),
        cmocka_unit_test_setup(test_validate_rejects_bad_models, setup),
        cmocka_unit_test_setup(test_limits, setup),
        cmocka_unit_test_setup(test_fk_zero_pose, setup),
        cmocka_unit_test_setup(test_fk_known_poses, setup),
        cmocka_unit_test_setup(test_fk_in_w, setup),
        cmocka_unit_test_setup(test_link_vectors_are_rigid, setup),
        cmocka_unit_test_setup(test_tool_offset, setup),
        cmocka_unit_test_setup(test_pose_helpers, setup),
        cmocka_unit_test_setup(test_jacobian_against_finite_differences, setup),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
