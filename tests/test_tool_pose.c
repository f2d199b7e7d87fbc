/* The tool's orientation along the path (tool_pose.h): rotation <->
 * quaternion both ways, slerp's ends and constant rate, and rpy written
 * back the way it was asked for. */
#include <math.h>

#include "support/uwmp_test.h"
#include "uwmp/rng.h"
#include "uwmp/tool_pose.h"

#define PI 3.14159265358979323846

static void rotation_of_rpy(const double rpy[3], double r[9])
{
    uwmp_pose_t p;
    static const double origin[3] = {0, 0, 0};
    uwmp_pose_from_xyz_rpy(&p, origin, rpy);
    for (int k = 0; k < 9; k++)
        r[k] = p.r[k];
}

/* The angle of R_a^T R_b, rad. */
static double angle_between(const double a[9], const double b[9])
{
    double tr = 0.0;
    for (int i = 0; i < 3; i++)
        for (int k = 0; k < 3; k++)
            tr += a[3 * k + i] * b[3 * k + i];
    const double c = 0.5 * (tr - 1.0);
    return acos(c > 1.0 ? 1.0 : (c < -1.0 ? -1.0 : c));
}

/* Rotation -> quaternion -> rotation is the identity, on random rotations
 * and on the four branches of the conversion (the trace positive, or the
 * largest diagonal entry x, y or z: half-turns about each axis). Fails if a
 * branch divides or signs wrongly, or if the quaternion is not unit. */
static void test_quaternion_round_trip(void **state)
{
    (void)state;
    uwmp_rng_t rng;
    uwmp_rng_seed(&rng, 11);
    double rpys[64][3] = {{0, 0, 0}, {PI, 0, 0}, {0, PI, 0}, {0, 0, PI}, {0, PI, 0.3}, {PI, 0.2, 0}};
    for (int i = 6; i < 64; i++)
        for (int k = 0; k < 3; k++)
            rpys[i][k] = -PI + 2 * PI * uwmp_rng_uniform(&rng);
    for (int i = 0; i < 64; i++) {
        double r[9], q[4], back[9];
        rotation_of_rpy(rpys[i], r);
        uwmp_quat_of_rotation(r, q);
        assert_double_equal(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3], 1.0, 1e-12);
        uwmp_rotation_of_quat(q, back);
        for (int k = 0; k < 9; k++)
            assert_double_equal(back[k], r[k], 1e-12);
    }
}

/* Slerp: exactly the start at s = 0 and the goal at s = 1, and the angle
 * from the start grows linearly in s (a constant turn per waypoint), the
 * short way round. Fails if the weights, the shortest-way flip or the
 * normalisation are wrong. */
static void test_slerp_ends_and_rate(void **state)
{
    (void)state;
    uwmp_rng_t rng;
    uwmp_rng_seed(&rng, 12);
    for (int t = 0; t < 40; t++) {
        double a[3], b[3], ra[9], rb[9], r[9];
        for (int k = 0; k < 3; k++) {
            a[k] = -PI + 2 * PI * uwmp_rng_uniform(&rng);
            b[k] = -PI + 2 * PI * uwmp_rng_uniform(&rng);
        }
        rotation_of_rpy(a, ra);
        rotation_of_rpy(b, rb);
        const double total = angle_between(ra, rb);
        uwmp_tool_rotation(a, b, 0.0, r);
        for (int k = 0; k < 9; k++)
            assert_double_equal(r[k], ra[k], 1e-12);
        uwmp_tool_rotation(a, b, 1.0, r);
        for (int k = 0; k < 9; k++)
            assert_double_equal(r[k], rb[k], 1e-12);
        for (int j = 1; j < 10; j++) {
            const double s = j / 10.0;
            uwmp_tool_rotation(a, b, s, r);
            assert_double_equal(angle_between(ra, r), s * total, 1e-9);
            assert_double_equal(angle_between(r, rb), (1.0 - s) * total, 1e-9);
        }
    }
}

/* rpy written back: a constant posture (start = goal) comes back exactly as
 * given, also the tool pointing straight down (0, pi, 0), where the other
 * equivalent triple (pi, 0, pi) would be as valid; between different ends,
 * the triple describes the same rotation. Fails if the wrapping or the
 * choice between the two triples is wrong. */
static void test_rpy_comes_back_as_given(void **state)
{
    (void)state;
    const double cases[4][3] = {{0, PI, 0}, {0.1, 0.2, 0.3}, {-2.0, 0.5, 3.0}, {0, 3.14159265358979, 0}};
    for (int i = 0; i < 4; i++) {
        uwmp_pose_t p;
        static const double origin[3] = {0, 0, 0};
        uwmp_pose_from_xyz_rpy(&p, origin, cases[i]);
        double rpy[3];
        uwmp_tool_rpy_near(&p, cases[i], cases[i], 0.5, rpy);
        for (int k = 0; k < 3; k++)
            assert_true(rpy[k] == cases[i][k]);
    }
    const double a[3] = {0.1, 0.2, 0.3}, b[3] = {0.4, -0.3, 1.0};
    double r[9], back[9];
    uwmp_pose_t p;
    uwmp_tool_rotation(a, b, 0.3, r);
    for (int k = 0; k < 9; k++)
        p.r[k] = r[k];
    double rpy[3];
    uwmp_tool_rpy_near(&p, a, b, 0.3, rpy);
    rotation_of_rpy(rpy, back);
    assert_true(angle_between(back, r) < 1e-9);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_quaternion_round_trip),
        cmocka_unit_test(test_slerp_ends_and_rate),
        cmocka_unit_test(test_rpy_comes_back_as_given),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
