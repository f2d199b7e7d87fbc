/* The linalg shim: products, solve, SVD, DLS, rpy <-> rotation, every call
 * made with Eigen's heap forbidden (EIGEN_RUNTIME_NO_MALLOC: an allocation
 * would abort the test). */
#include <stdbool.h>
#include <string.h>

#include "support/uwmp_test.h"

#include "uwmp/linalg.h"
#include "uwmp/rng.h"

#define TOL_EXACT 1e-15 /* small integer arithmetic */
#define TOL_ROUND 1e-12 /* a few roundings of O(1) numbers */
#define PI 3.14159265358979323846

static int forbid_heap(void **state)
{
    (void)state;
    uwmp_la_set_malloc_allowed(false);
    return 0;
}

static int allow_heap(void **state)
{
    (void)state;
    uwmp_la_set_malloc_allowed(true);
    return 0;
}

static void test_heap_flag_round_trips(void **state)
{
    (void)state;
    /* The setup forbade it: the flag reads back as forbidden. */
    assert_false(uwmp_la_set_malloc_allowed(false));
    assert_false(uwmp_la_set_malloc_allowed(true));
    assert_true(uwmp_la_set_malloc_allowed(false));
}

static void test_products_against_hand_values(void **state)
{
    (void)state;
    const double a[9] = {1, 2, 3, 4, 5, 6, 7, 8, 10};
    const double b[9] = {2, 0, 1, 1, 3, 0, 0, 1, 4};
    double c[9];
    uwmp_la_mat3_mul(a, b, c);
    const double want[9] = {4, 9, 13, 13, 21, 28, 22, 34, 47};
    for (int i = 0; i < 9; i++)
        assert_double_equal(c[i], want[i], TOL_EXACT);
    /* Row-major: the (0, 1) entry is row 0 of a times column 1 of b. */
    double v[3];
    uwmp_la_mat3_mul_vec(a, (const double[3]){1, 0, -1}, v);
    assert_double_equal(v[0], -2, TOL_EXACT);
    assert_double_equal(v[1], -2, TOL_EXACT);
    assert_double_equal(v[2], -3, TOL_EXACT);
    /* Aliasing: out = a is allowed. */
    double aa[9];
    memcpy(aa, a, sizeof aa);
    uwmp_la_mat3_mul(aa, b, aa);
    for (int i = 0; i < 9; i++)
        assert_double_equal(aa[i], want[i], TOL_EXACT);

    double t[16] = {0}, u[16] = {0}, tu[16];
    for (int i = 0; i < 4; i++)
        t[5 * i] = u[5 * i] = 1.0;
    t[3] = 10, t[7] = 20, t[11] = 30;     /* translation */
    u[1] = -1, u[4] = 1, u[0] = u[5] = 0; /* rotation by 90 deg about z */
    uwmp_la_mat4_mul(t, u, tu);
    assert_double_equal(tu[1], -1, TOL_EXACT);
    assert_double_equal(tu[3], 10, TOL_EXACT);
    assert_double_equal(tu[11], 30, TOL_EXACT);
    assert_double_equal(tu[15], 1, TOL_EXACT);

    double m6[36], id6[36] = {0}, p6[36];
    for (int i = 0; i < 36; i++)
        m6[i] = (double)(i % 7) - 3.0;
    for (int i = 0; i < 6; i++)
        id6[7 * i] = 1.0;
    uwmp_la_mat6_mul(m6, id6, p6);
    for (int i = 0; i < 36; i++)
        assert_double_equal(p6[i], m6[i], TOL_EXACT);

    double j[42], q[7], jq[6];
    for (int i = 0; i < 42; i++)
        j[i] = (double)(i / 7 + 1) * (double)(i % 7);
    for (int i = 0; i < 7; i++)
        q[i] = 1.0;
    uwmp_la_mat67_mul_vec(j, q, jq);
    for (int r = 0; r < 6; r++)
        assert_double_equal(jq[r], (r + 1) * 21.0, TOL_EXACT); /* (r+1) * (0+1+...+6) */
}

static void test_solve_and_singular(void **state)
{
    (void)state;
    const double a[9] = {4, -2, 1, -2, 4, -2, 1, -2, 4};
    const double b[3] = {11, -16, 17};
    double x[3];
    assert_int_equal(uwmp_la_mat3_solve(a, b, x), 0);
    assert_double_equal(x[0], 1, TOL_ROUND);
    assert_double_equal(x[1], -2, TOL_ROUND);
    assert_double_equal(x[2], 3, TOL_ROUND);
    const double sing[9] = {1, 2, 3, 2, 4, 6, 1, 0, 1};
    x[0] = 99;
    assert_int_equal(uwmp_la_mat3_solve(sing, b, x), -1);
    assert_double_equal(x[0], 99, 0); /* untouched */

    uwmp_rng_t rng;
    uwmp_rng_seed(&rng, 3);
    double m[36], xs[6], rhs[6], got[6];
    for (int i = 0; i < 36; i++)
        m[i] = uwmp_rng_uniform(&rng) - 0.5 + (i % 7 == 0 ? 3.0 : 0.0);
    for (int i = 0; i < 6; i++)
        xs[i] = (double)i - 2.5;
    for (int r = 0; r < 6; r++) {
        rhs[r] = 0;
        for (int c = 0; c < 6; c++)
            rhs[r] += m[6 * r + c] * xs[c];
    }
    assert_int_equal(uwmp_la_mat6_solve(m, rhs, got), 0);
    for (int i = 0; i < 6; i++)
        assert_double_equal(got[i], xs[i], TOL_ROUND);
    double zero[36] = {0};
    assert_int_equal(uwmp_la_mat6_solve(zero, rhs, got), -1);
}

static void test_svd_known_values(void **state)
{
    (void)state;
    /* diag(6, 5, 4, 3, 2, 1) in the first six columns, column 7 zero;
     * rows permuted so that sorting is exercised. */
    double j[42] = {0};
    const double d[6] = {3, 1, 6, 2, 5, 4};
    for (int r = 0; r < 6; r++)
        j[7 * r + r] = d[r];
    double s[6];
    uwmp_la_svd67(j, s);
    for (int i = 0; i < 6; i++)
        assert_double_equal(s[i], 6.0 - i, TOL_ROUND);
    /* Rank 5: one zero singular value. */
    j[7 * 1 + 1] = 0.0;
    uwmp_la_svd67(j, s);
    assert_double_equal(s[5], 0.0, TOL_ROUND);
    assert_double_equal(s[0], 6.0, TOL_ROUND);
}

static void test_dls_matches_formula(void **state)
{
    (void)state;
    uwmp_rng_t rng;
    uwmp_rng_seed(&rng, 11);
    double j[42], e[6], dq[7];
    for (int i = 0; i < 42; i++)
        j[i] = uwmp_rng_uniform(&rng) - 0.5;
    for (int i = 0; i < 6; i++)
        e[i] = uwmp_rng_uniform(&rng) - 0.5;
    /* Undamped on a full-rank J: J dq = e exactly (minimum-norm solution). */
    assert_int_equal(uwmp_la_dls67(j, e, 0.0, dq), 0);
    double back[6];
    uwmp_la_mat67_mul_vec(j, dq, back);
    for (int i = 0; i < 6; i++)
        assert_double_equal(back[i], e[i], TOL_ROUND);
    /* Damped: (J J^T + l^2 I) y = e with dq = J^T y, so J dq + l^2 y = e,
     * i.e. the residual e - J dq is l^2 y; check through y = J^T-solve. */
    const double lambda = 0.3;
    assert_int_equal(uwmp_la_dls67(j, e, lambda, dq), 0);
    uwmp_la_mat67_mul_vec(j, dq, back);
    double a[36], y[6], resid[6];
    for (int r = 0; r < 6; r++)
        for (int c = 0; c < 6; c++) {
            a[6 * r + c] = 0;
            for (int k = 0; k < 7; k++)
                a[6 * r + c] += j[7 * r + k] * j[7 * c + k];
            a[6 * r + c] += r == c ? lambda * lambda : 0.0;
        }
    assert_int_equal(uwmp_la_mat6_solve(a, e, y), 0);
    for (int i = 0; i < 6; i++) {
        resid[i] = e[i] - back[i];
        assert_double_equal(resid[i], lambda * lambda * y[i], TOL_ROUND);
    }
    /* A zero Jacobian with no damping is singular. */
    double z[42] = {0};
    assert_int_equal(uwmp_la_dls67(z, e, 0.0, dq), -1);
    assert_int_equal(uwmp_la_dls67(z, e, 0.1, dq), 0);
    for (int i = 0; i < 7; i++)
        assert_double_equal(dq[i], 0.0, 0);
}

/* R = Rz(yaw) Ry(pitch) Rx(roll), written out by hand. */
static void rpy_by_hand(const double rpy[3], double r[9])
{
    const double cr = cos(rpy[0]), sr = sin(rpy[0]), cp = cos(rpy[1]), sp = sin(rpy[1]),
                 cy = cos(rpy[2]), sy = sin(rpy[2]);
    const double m[9] = {cy * cp,
                         cy * sp * sr - sy * cr,
                         cy * sp * cr + sy * sr,
                         sy * cp,
                         sy * sp * sr + cy * cr,
                         sy * sp * cr - cy * sr,
                         -sp,
                         cp * sr,
                         cp * cr};
    memcpy(r, m, sizeof m);
}

static void test_rpy_convention_is_urdf(void **state)
{
    (void)state;
    /* yaw alone turns x into y: column 0 of Rz(pi/2) is (0, 1, 0). */
    double r[9];
    uwmp_la_rpy_to_rot((const double[3]){0, 0, PI / 2}, r);
    assert_double_equal(r[0], 0, TOL_ROUND);
    assert_double_equal(r[3], 1, TOL_ROUND);
    /* The order: yaw is applied last (outermost). */
    const double rpy[3] = {0.3, -0.7, 2.1};
    double hand[9];
    uwmp_la_rpy_to_rot(rpy, r);
    rpy_by_hand(rpy, hand);
    for (int i = 0; i < 9; i++)
        assert_double_equal(r[i], hand[i], TOL_ROUND);
    double back[3];
    uwmp_la_rot_to_rpy(r, back);
    for (int i = 0; i < 3; i++)
        assert_double_equal(back[i], rpy[i], TOL_ROUND);
}

static void test_rpy_round_trip_random_and_gimbal(void **state)
{
    (void)state;
    uwmp_rng_t rng;
    uwmp_rng_seed(&rng, 5);
    for (int k = 0; k < 20000; k++) {
        double rpy[3] = {(2 * uwmp_rng_uniform(&rng) - 1) * PI,
                         (2 * uwmp_rng_uniform(&rng) - 1) * PI / 2,
                         (2 * uwmp_rng_uniform(&rng) - 1) * PI};
        if (k % 4 == 0) /* at and next to the gimbal lock */
            rpy[1] = (k % 8 ? 1 : -1) * (PI / 2 - (k % 3) * 1e-9);
        double r[9], back[3], r2[9];
        uwmp_la_rpy_to_rot(rpy, r);
        uwmp_la_rot_to_rpy(r, back);
        uwmp_la_rpy_to_rot(back, r2);
        for (int i = 0; i < 9; i++)
            assert_double_equal(r2[i], r[i], TOL_ROUND);
        assert_true(back[1] >= -PI / 2 && back[1] <= PI / 2);
        assert_true(back[0] > -PI - 1e-15 && back[0] <= PI);
        assert_true(back[2] > -PI - 1e-15 && back[2] <= PI);
    }
    /* Exactly at the lock, yaw is 0 by convention. */
    double r[9], back[3];
    uwmp_la_rpy_to_rot((const double[3]){0.4, PI / 2, 0.0}, r);
    r[0] = r[3] = 0.0; /* remove rounding so the lock is exact */
    uwmp_la_rot_to_rpy(r, back);
    assert_double_equal(back[2], 0.0, 0);
    assert_double_equal(back[1], PI / 2, TOL_ROUND);
    assert_double_equal(back[0], 0.4, TOL_ROUND);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup_teardown(test_heap_flag_round_trips, forbid_heap, allow_heap),
        cmocka_unit_test_setup_teardown(test_products_against_hand_values, forbid_heap, allow_heap),
        cmocka_unit_test_setup_teardown(test_solve_and_singular, forbid_heap, allow_heap),
        cmocka_unit_test_setup_teardown(test_svd_known_values, forbid_heap, allow_heap),
        cmocka_unit_test_setup_teardown(test_dls_matches_formula, forbid_heap, allow_heap),
        cmocka_unit_test_setup_teardown(test_rpy_convention_is_urdf, forbid_heap, allow_heap),
        cmocka_unit_test_setup_teardown(test_rpy_round_trip_random_and_gimbal, forbid_heap, allow_heap),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
