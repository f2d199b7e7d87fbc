/* Water drag (eq. 6-9): each term against hand-computed values, the
 * Morison quadrature against a brute-force Riemann sum and the closed
 * form, and how the two models rank postures. */
#include <string.h>

#include "support/uwmp_test.h"

#include "uwmp/arm.h"
#include "uwmp/drag.h"

#define AREA_TOL 1e-15  /* m^2 */
#define FORCE_TOL 1e-12 /* N */
#define QUAD_REL 1e-6   /* Gauss-Legendre against a reference, relative */

/* A link of the tests: 100 mm across, 500 mm long, C_D 1.1, sea water. */
#define RHO 1025.0
#define CD 1.1
#define D_MM 100.0
#define L_MM 500.0
#define A_M2 (D_MM * L_MM * 1e-6)
#define PI 3.14159265358979323846
/* C11 does not add const to a pointer to arrays by itself. */
#define POINTS(fk) ((const double(*)[3])(fk).point_mm)

static const double origin[3] = {0, 0, 0};
static const double along_x[3] = {L_MM, 0, 0};

/* rho/2 C_D d L v^2, N: the broadside drag of the test link at v m/s. */
static double broadside_n(double v)
{
    return 0.5 * RHO * CD * (D_MM * 1e-3) * (L_MM * 1e-3) * v * v;
}

/* Morison drag of the static test link along x in a current. */
static double static_link_n(const double current[3], double force[3])
{
    return uwmp_drag_link_morison_n(origin, along_x, origin, along_x, 1.0, current, RHO, CD, D_MM, L_MM,
                                    force);
}

static void test_parallel_flow(void **state)
{
    (void)state;
    const double flow[3] = {0.5, 0, 0};
    double f[3];
    assert_double_equal(uwmp_drag_link_area_m2(origin, along_x, D_MM * L_MM, flow), 0.0, AREA_TOL);
    assert_double_equal(static_link_n(flow, f), 0.0, FORCE_TOL);
}

/* Broadside: A = a = d L = 0.05 m^2; D = 1025/2 * 1.1 * 0.1 * 0.5 * 0.5^2
 * = 7.046875 N, along the flow. */
static void test_perpendicular_flow(void **state)
{
    (void)state;
    const double flow[3] = {0, 0.5, 0};
    double f[3];
    assert_double_equal(uwmp_drag_link_area_m2(origin, along_x, D_MM * L_MM, flow), A_M2, AREA_TOL);
    assert_double_equal(static_link_n(flow, f), 7.046875, FORCE_TOL);
    assert_double_equal(broadside_n(0.5), 7.046875, FORCE_TOL);
    assert_double_equal(f[0], 0.0, FORCE_TOL);
    assert_double_equal(f[1], 7.046875, FORCE_TOL);
    assert_double_equal(f[2], 0.0, FORCE_TOL);
}

/* 30 deg: the paper's A is sin 30 = 1/2 of broadside, Morison's drag
 * sin^2 30 = 1/4 (only the normal part of the flow pushes). */
static void test_thirty_degrees(void **state)
{
    (void)state;
    const double v = 0.5, phi = PI / 6;
    const double flow[3] = {v * cos(phi), v * sin(phi), 0};
    double f[3];
    assert_double_equal(uwmp_drag_link_area_m2(origin, along_x, D_MM * L_MM, flow), 0.5 * A_M2,
                        AREA_TOL);
    assert_double_equal(static_link_n(flow, f), 0.25 * broadside_n(v), FORCE_TOL);
    assert_double_equal(f[0], 0.0, FORCE_TOL);
    assert_double_equal(uwmp_drag_sin_angle(origin, along_x, flow), 0.5, 1e-15);
}

/* No relative flow, or no link direction: no flow angle, A = 0. */
static void test_zero_flow(void **state)
{
    (void)state;
    const double still[3] = {0, 0, 0}, flow[3] = {0, 1, 0};
    double f[3];
    assert_double_equal(uwmp_drag_link_area_m2(origin, along_x, D_MM * L_MM, still), 0.0, 0.0);
    assert_double_equal(uwmp_drag_link_area_m2(origin, origin, D_MM * L_MM, flow), 0.0, 0.0);
    assert_double_equal(static_link_n(still, f), 0.0, 0.0);
    /* no time step: no point velocities, no force */
    assert_double_equal(
        uwmp_drag_link_morison_n(origin, along_x, origin, along_x, 0.0, flow, RHO, CD, D_MM, L_MM, f),
        0.0, 0.0);
}

/* Brute force: midpoint Riemann sum of rho/2 C_D d L |v_n| v_n over n
 * pieces, the same definitions (mid-step axis, linear point velocity). */
static void riemann_n(const double b0[3], const double b1[3], const double a0[3], const double a1[3],
                      double dt, const double current[3], long n, double out[3])
{
    double e[3], len = 0.0;
    for (int k = 0; k < 3; k++) {
        e[k] = 0.5 * (b1[k] + a1[k]) - 0.5 * (b0[k] + a0[k]);
        len += e[k] * e[k];
    }
    len = sqrt(len);
    long double acc[3] = {0, 0, 0};
    for (long i = 0; i < n; i++) {
        const double s = (i + 0.5) / n;
        double w[3], along = 0.0;
        for (int k = 0; k < 3; k++) {
            const double p_move = (1 - s) * (a0[k] - b0[k]) + s * (a1[k] - b1[k]); /* mm */
            w[k] = current[k] - p_move * 1e-3 / dt;
            along += w[k] * e[k] / len;
        }
        double vn[3], nn = 0.0;
        for (int k = 0; k < 3; k++) {
            vn[k] = w[k] - along * e[k] / len;
            nn += vn[k] * vn[k];
        }
        for (int k = 0; k < 3; k++)
            acc[k] += sqrt(nn) * vn[k] / n;
    }
    for (int k = 0; k < 3; k++)
        out[k] = (double)(0.5 * RHO * CD * D_MM * 1e-3 * L_MM * 1e-3 * acc[k]);
}

static void expect_close(const double f[3], const double ref[3], double rel)
{
    const double n = sqrt(ref[0] * ref[0] + ref[1] * ref[1] + ref[2] * ref[2]);
    for (int k = 0; k < 3; k++)
        assert_double_equal(f[k], ref[k], rel * n);
}

/* A link swinging 0.5 rad in 1 s about its base, against a current: v_n
 * is +0.145 m/s at the base and -0.10 m/s at the tip, so it changes sign along the
 * link (in-plane: split there, the rule is exact). Then out of plane, where
 * |v_n| only comes near 0 (the rule is then close, not exact). */
static void test_rotating_link(void **state)
{
    (void)state;
    const double th = 0.5, dt = 1.0;
    const double b1[3] = {L_MM, 0, 0};
    const double a1[3] = {L_MM * cos(th), L_MM * sin(th), 0};
    const double planar[3] = {0, 0.15, 0}, skew[3] = {0, 0.15, 0.02};
    double f[3], ref[3];
    uwmp_drag_link_morison_n(origin, b1, origin, a1, dt, planar, RHO, CD, D_MM, L_MM, f);
    riemann_n(origin, b1, origin, a1, dt, planar, 2000000, ref);
    expect_close(f, ref, 1e-9);
    assert_true(fabs(ref[1]) > 0.01); /* not a trivial cancellation */
    uwmp_drag_link_morison_n(origin, b1, origin, a1, dt, skew, RHO, CD, D_MM, L_MM, f);
    riemann_n(origin, b1, origin, a1, dt, skew, 2000000, ref);
    expect_close(f, ref, QUAD_REL);
}

/* Int_0^1 |v| v ds for v = A + B s in closed form: with s* the minimiser
 * of |v|, v* = v(s*) (normal to B), a = |v*|, b = |B|, u = s - s*,
 *   Int = v* [u/2 sqrt(a^2 + b^2 u^2) + a^2/(2b) asinh(b u / a)]
 *       + B [(a^2 + b^2 u^2)^(3/2) / (3 b^2)]          over the u range. */
static void closed_form(const double A[3], const double B[3], double out[3])
{
    long double bb = 0, ab = 0, a2 = 0, vs[3];
    for (int k = 0; k < 3; k++) {
        bb += (long double)B[k] * B[k];
        ab += (long double)A[k] * B[k];
    }
    const long double b = sqrtl(bb), ss = -ab / bb;
    for (int k = 0; k < 3; k++) {
        vs[k] = A[k] + B[k] * ss;
        a2 += vs[k] * vs[k];
    }
    const long double a = sqrtl(a2), u0 = -ss, u1 = 1 - ss;
    const long double i1 = u1 / 2 * sqrtl(a2 + bb * u1 * u1) - u0 / 2 * sqrtl(a2 + bb * u0 * u0) +
                           (a > 0 ? a2 / (2 * b) * (asinhl(b * u1 / a) - asinhl(b * u0 / a)) : 0);
    const long double i2 = (powl(a2 + bb * u1 * u1, 1.5L) - powl(a2 + bb * u0 * u0, 1.5L)) / (3 * bb);
    for (int k = 0; k < 3; k++)
        out[k] = (double)(vs[k] * i1 + B[k] * i2);
}

/* Random relative flows across a link along z, v_n = A + B s with A, B in
 * the x-y plane, passing near zero at every scale: the quadrature stays
 * within QUAD_REL of the closed form. */
static void test_quadrature_against_closed_form(void **state)
{
    (void)state;
    uint64_t x = 88172645463325252ull;
    const double b0[3] = {0, 0, 0};
    double worst = 0.0;
    for (int i = 0; i < 20000; i++) {
        double r[5];
        for (int k = 0; k < 5; k++) { /* xorshift: the test needs no PRNG module */
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            r[k] = (double)(x >> 11) * 0x1.0p-53;
        }
        const double B[3] = {2 * r[0] - 1, 2 * r[1] - 1, 0};
        const double s = r[2], gap = pow(10.0, -8.0 * r[3]) * (r[4] < 0.5 ? -1 : 1);
        const double A[3] = {-B[0] * s - gap * B[1], -B[1] * s + gap * B[0], 0};
        /* the tip end moves by -B (m/s) symmetrically about the z axis */
        const double bt[3] = {500 * B[0], 500 * B[1], L_MM}, at[3] = {-500 * B[0], -500 * B[1], L_MM};
        double f[3], ref[3];
        uwmp_drag_link_morison_n(b0, bt, b0, at, 1.0, A, 2.0, 1.0, 1000.0, 1000.0, f);
        closed_form(A, B, ref); /* rho/2 C_D d L = 1 */
        const double n = sqrt(ref[0] * ref[0] + ref[1] * ref[1]);
        const double e = sqrt((f[0] - ref[0]) * (f[0] - ref[0]) + (f[1] - ref[1]) * (f[1] - ref[1]));
        worst = e / n > worst ? e / n : worst;
    }
    if (!(worst < QUAD_REL))
        fail_msg("worst relative error %g", worst);
}

/* Links of equal a_m in one uniform flow. P: two links at 45 deg. Q: one
 * broadside, one at 10 deg. The paper prefers Q (1 + sin 10 = 1.17 <
 * 2 sin 45 = 1.41), Morison prefers P (2 sin^2 45 = 1.00 < 1 + sin^2 10 =
 * 1.03). */
static void test_models_rank_differently(void **state)
{
    (void)state;
    const double flow[3] = {0.4, 0, 0};
    const double deg = PI / 180;
    const double angles[2][2] = {{45 * deg, -45 * deg}, {90 * deg, 10 * deg}};
    double paper[2] = {0, 0}, morison[2] = {0, 0};
    for (int p = 0; p < 2; p++)
        for (int m = 0; m < 2; m++) {
            const double end[3] = {L_MM * cos(angles[p][m]), L_MM * sin(angles[p][m]), 0};
            double f[3];
            paper[p] += uwmp_drag_link_area_m2(origin, end, D_MM * L_MM, flow);
            morison[p] += uwmp_drag_link_morison_n(origin, end, origin, end, 1.0, flow, RHO, CD, D_MM,
                                                   L_MM, f);
        }
    assert_double_equal(paper[0], 2 * sin(45 * deg) * A_M2, AREA_TOL);
    assert_double_equal(paper[1], (1 + sin(10 * deg)) * A_M2, AREA_TOL);
    assert_double_equal(morison[0], 2 * 0.5 * broadside_n(0.4), FORCE_TOL);
    assert_double_equal(morison[1], (1 + pow(sin(10 * deg), 2)) * broadside_n(0.4), FORCE_TOL);
    assert_true(paper[1] < paper[0]);
    assert_true(morison[0] < morison[1]);
}

/* Per posture on the PA-10: sums of the link terms, the model switch, the
 * relative flow (a tip moving with the current sees none), and Morison's
 * motion drag in still water, which the paper model cannot see. */
static void test_posture_eval(void **state)
{
    (void)state;
    uwmp_arm_t arm;
    uwmp_fk_t before, after;
    uwmp_arm_default_pa10(&arm);
    const double q0[UWMP_MAX_JOINTS] = {0.2, 0.6, 0.0, 1.1, 0.0, 0.5, 0.0};
    double q1[UWMP_MAX_JOINTS];
    memcpy(q1, q0, sizeof q1);
    q1[0] += 0.05; /* swing the whole arm about joint 1 */
    uwmp_arm_fk(&arm, q0, NULL, &before);
    uwmp_arm_fk(&arm, q1, NULL, &after);
    uwmp_drag_input_t in = {.model = UWMP_DRAG_PAPER,
                            .current_mps = {0.3, 0.1, 0.0},
                            .fluid_density = RHO,
                            .dt_s = 0.2};
    uwmp_fault_t fault;
    assert_int_equal(uwmp_drag_input_validate(&in, &fault), UWMP_OK);
    uwmp_drag_result_t r;
    const double g3 = uwmp_drag_eval(&arm, &in, POINTS(before), POINTS(after), &r);
    double area = 0.0, force = 0.0;
    for (int m = 0; m < UWMP_ARM_LINKS; m++) {
        area += r.area_m2[m];
        force += r.link_drag_n[m];
        assert_true(r.area_m2[m] <= uwmp_arm_drag_area_mm2(&arm, m) * 1e-6 + AREA_TOL);
    }
    assert_double_equal(g3, area, AREA_TOL);
    assert_double_equal(r.drag_area_m2, area, AREA_TOL);
    assert_double_equal(r.drag_n, force, FORCE_TOL);
    assert_double_equal(uwmp_drag_paper_area_m2(&arm, POINTS(after), in.current_mps, NULL), area,
                        AREA_TOL);
    assert_double_equal(
        uwmp_drag_morison_n(&arm, POINTS(before), POINTS(after), in.dt_s, in.current_mps, RHO, NULL),
        force, FORCE_TOL);
    in.model = UWMP_DRAG_MORISON;
    assert_double_equal(uwmp_drag_eval(&arm, &in, POINTS(before), POINTS(after), &r), force, FORCE_TOL);
    /* no previous posture: no Morison terms */
    assert_double_equal(uwmp_drag_eval(&arm, &in, NULL, POINTS(after), &r), 0.0, 0.0);
    /* the tip moving with the water: no relative flow for the paper model */
    memcpy(in.tip_velocity_mps, in.current_mps, sizeof in.current_mps);
    in.model = UWMP_DRAG_PAPER;
    assert_double_equal(uwmp_drag_eval(&arm, &in, POINTS(before), POINTS(after), &r), 0.0, 0.0);
    /* still water, moving arm: Morison sees the motion */
    memset(in.current_mps, 0, sizeof in.current_mps);
    memset(in.tip_velocity_mps, 0, sizeof in.tip_velocity_mps);
    uwmp_drag_eval(&arm, &in, POINTS(before), POINTS(after), &r);
    assert_double_equal(r.drag_area_m2, 0.0, 0.0);
    assert_true(r.drag_n > 0.0);
}

static void test_validation_and_tip_motion(void **state)
{
    (void)state;
    uwmp_drag_input_t in = {.model = UWMP_DRAG_MORISON, .fluid_density = RHO, .dt_s = 0.0};
    uwmp_fault_t fault;
    assert_int_equal(uwmp_drag_input_validate(&in, &fault), UWMP_ERR_RANGE);
    assert_string_equal(fault.field, "dt_s");
    in.dt_s = 0.2;
    in.current_mps[1] = NAN;
    assert_int_equal(uwmp_drag_input_validate(&in, &fault), UWMP_ERR_NOT_FINITE);
    in.current_mps[1] = 0.0;
    in.model = (uwmp_drag_model_t)7;
    assert_int_equal(uwmp_drag_input_validate(&in, &fault), UWMP_ERR_RANGE);

    const double a[3] = {0, 0, 0}, b[3] = {0, 6, 8}; /* a 10 mm step */
    double v[3], dt;
    uwmp_drag_tip_motion(a, b, UWMP_DEFAULT_TIP_SPEED_MPS, v, &dt);
    assert_double_equal(dt, 0.2, 1e-15);
    assert_double_equal(v[1], 0.03, 1e-15);
    assert_double_equal(v[2], 0.04, 1e-15);
    uwmp_drag_tip_motion(a, a, UWMP_DEFAULT_TIP_SPEED_MPS, v, &dt);
    assert_double_equal(dt, 0.0, 0.0);
    assert_double_equal(v[0] + v[1] + v[2], 0.0, 0.0);
}

/* ---- the wrench on the vehicle (issue 16) ---- */

static const double zero3[3] = {0, 0, 0};

/* A link broadside to the flow: the textbook rho/2 C_D d L v^2 along the
 * flow, and about the link's first end the moment of that force at mid-link. */
static void test_wrench_broadside(void **state)
{
    (void)state;
    const double current[3] = {0, 0.5, 0};
    double f[3], m[3];
    uwmp_drag_link_wrench(origin, along_x, zero3, zero3, current, RHO, CD, D_MM, L_MM, origin, f, m);
    assert_double_equal(f[1], broadside_n(0.5), FORCE_TOL);
    assert_double_equal(f[1], 7.046875, FORCE_TOL);
    assert_double_equal(f[0], 0.0, FORCE_TOL);
    assert_double_equal(f[2], 0.0, FORCE_TOL);
    assert_double_equal(m[2], 0.5 * L_MM * 1e-3 * 7.046875, FORCE_TOL); /* r x F, r = L/2 along x */
    assert_double_equal(m[0], 0.0, FORCE_TOL);
    assert_double_equal(m[1], 0.0, FORCE_TOL);
    /* the same link moving at -0.5 m/s in still water feels the same */
    const double moving[3] = {0, -0.5, 0};
    double f2[3], m2[3];
    uwmp_drag_link_wrench(origin, along_x, moving, moving, zero3, RHO, CD, D_MM, L_MM, origin, f2, m2);
    assert_double_equal(f2[1], f[1], FORCE_TOL);
    assert_double_equal(m2[2], m[2], FORCE_TOL);
}

/* The PA-10 at one general posture (no joint at 0 or a limit), and its link points. */
static void pa10_at_test_posture(uwmp_arm_t *arm, uwmp_fk_t *fk)
{
    static const double q[UWMP_MAX_JOINTS] = {0.3, 0.7, -0.4, 1.1, 0.2, -0.5, 0.1};
    uwmp_arm_default_pa10(arm);
    uwmp_arm_fk(arm, q, NULL, fk);
}

static void test_wrench_still_arm_still_water(void **state)
{
    (void)state;
    uwmp_arm_t arm;
    uwmp_fk_t fk;
    pa10_at_test_posture(&arm, &fk);
    const double v[UWMP_ARM_POINTS][3] = {{0}};
    double f[3], m[3];
    uwmp_drag_arm_wrench(&arm, POINTS(fk), v, zero3, RHO, origin, f, m);
    for (int k = 0; k < 3; k++) {
        assert_double_equal(f[k], 0.0, 0.0);
        assert_double_equal(m[k], 0.0, 0.0);
    }
}

/* A current that dominates the flow (1 m/s against a link moving at 1 cm/s):
 * doubling it multiplies the force, and the moment, by ~4. */
static void test_wrench_doubling_current(void **state)
{
    (void)state;
    uwmp_arm_t arm;
    uwmp_fk_t fk;
    pa10_at_test_posture(&arm, &fk);
    double v[UWMP_ARM_POINTS][3] = {{0}};
    for (int k = 1; k < UWMP_ARM_POINTS; k++) /* a slow swing about joint 1 */
        v[k][1] = 0.01 * fk.point_mm[k][0] * 1e-3;
    const double c1[3] = {0.6, 0.0, 0.8}, c2[3] = {1.2, 0.0, 1.6};
    double f1[3], m1[3], f2[3], m2[3];
    uwmp_drag_arm_wrench(&arm, POINTS(fk), (const double(*)[3])v, c1, RHO, origin, f1, m1);
    uwmp_drag_arm_wrench(&arm, POINTS(fk), (const double(*)[3])v, c2, RHO, origin, f2, m2);
    const double rf = sqrt(f2[0] * f2[0] + f2[1] * f2[1] + f2[2] * f2[2]) /
                      sqrt(f1[0] * f1[0] + f1[1] * f1[1] + f1[2] * f1[2]);
    const double rm = sqrt(m2[0] * m2[0] + m2[1] * m2[1] + m2[2] * m2[2]) /
                      sqrt(m1[0] * m1[0] + m1[1] * m1[1] + m1[2] * m1[2]);
    assert_double_equal(rf, 4.0, 0.05);
    assert_double_equal(rm, 4.0, 0.05);
}

/* A rotating, translating link: force and moment against a brute-force
 * midpoint sum of rho/2 C_D d |w_n| w_n and (p - o) x that. */
static void test_wrench_against_riemann_sum(void **state)
{
    (void)state;
    const double p0[3] = {100, -50, 300}, p1[3] = {400, 200, 500}, o[3] = {10, 20, -30};
    const double v0[3] = {0.05, -0.1, 0.02}, v1[3] = {-0.3, 0.25, 0.1}, current[3] = {0.2, 0.05, -0.1};
    double f[3], m[3];
    uwmp_drag_link_wrench(p0, p1, v0, v1, current, RHO, CD, D_MM, L_MM, o, f, m);
    double e[3], len = 0;
    for (int k = 0; k < 3; k++) {
        e[k] = p1[k] - p0[k];
        len += e[k] * e[k];
    }
    len = sqrt(len);
    double fr[3] = {0}, mr[3] = {0};
    const int steps = 200000;
    const double kn = 0.5 * RHO * CD * D_MM * 1e-3 * L_MM * 1e-3 / steps;
    for (int i = 0; i < steps; i++) {
        const double s = (i + 0.5) / steps;
        double w[3], r[3], along = 0, wn[3], nn = 0;
        for (int k = 0; k < 3; k++) {
            w[k] = current[k] - (v0[k] + s * (v1[k] - v0[k]));
            along += w[k] * e[k] / len;
        }
        for (int k = 0; k < 3; k++) {
            wn[k] = w[k] - along * e[k] / len;
            nn += wn[k] * wn[k];
            r[k] = (p0[k] + s * e[k] - o[k]) * 1e-3;
        }
        double df[3];
        for (int k = 0; k < 3; k++) {
            df[k] = kn * sqrt(nn) * wn[k];
            fr[k] += df[k];
        }
        mr[0] += r[1] * df[2] - r[2] * df[1];
        mr[1] += r[2] * df[0] - r[0] * df[2];
        mr[2] += r[0] * df[1] - r[1] * df[0];
    }
    for (int k = 0; k < 3; k++) {
        assert_double_equal(f[k], fr[k], 1e-6 * fabs(fr[k]) + 1e-9);
        assert_double_equal(m[k], mr[k], 1e-6 * fabs(mr[k]) + 1e-9);
    }
}

/* The moment g3: a still arm in a current gives the |M| of the wrench; a
 * motion gives the wrench of the mid-step posture at the step's mean point
 * velocities. */
static void test_motion_moment(void **state)
{
    (void)state;
    uwmp_arm_t arm;
    uwmp_arm_default_pa10(&arm);
    const double q0[UWMP_MAX_JOINTS] = {0.3, 0.7, -0.4, 1.1, 0.2, -0.5, 0.1};
    double q1[UWMP_MAX_JOINTS];
    memcpy(q1, q0, sizeof q1);
    q1[0] += 0.1;
    uwmp_fk_t a, b;
    uwmp_arm_fk(&arm, q0, NULL, &a);
    uwmp_arm_fk(&arm, q1, NULL, &b);
    const double current[3] = {0.2, -0.1, 0.05}, still[UWMP_ARM_POINTS][3] = {{0}};
    double f[3], m[3];
    uwmp_drag_arm_wrench(&arm, POINTS(a), still, current, RHO, origin, f, m);
    assert_double_equal(
        uwmp_drag_motion_moment_nm(&arm, POINTS(a), POINTS(a), 0.5, current, RHO, origin),
        sqrt(m[0] * m[0] + m[1] * m[1] + m[2] * m[2]), FORCE_TOL);
    double mid[UWMP_ARM_POINTS][3], v[UWMP_ARM_POINTS][3];
    for (int k = 0; k < UWMP_ARM_POINTS; k++)
        for (int c = 0; c < 3; c++) {
            mid[k][c] = 0.5 * (a.point_mm[k][c] + b.point_mm[k][c]);
            v[k][c] = (b.point_mm[k][c] - a.point_mm[k][c]) * 1e-3 / 0.5;
        }
    uwmp_drag_arm_wrench(&arm, (const double(*)[3])mid, (const double(*)[3])v, current, RHO, origin, f,
                         m);
    const double moving = uwmp_drag_motion_moment_nm(&arm, POINTS(a), POINTS(b), 0.5, current, RHO,
                                                     origin);
    assert_double_equal(moving, sqrt(m[0] * m[0] + m[1] * m[1] + m[2] * m[2]), FORCE_TOL);
    assert_true(moving > 0.0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_parallel_flow),
        cmocka_unit_test(test_perpendicular_flow),
        cmocka_unit_test(test_thirty_degrees),
        cmocka_unit_test(test_zero_flow),
        cmocka_unit_test(test_rotating_link),
        cmocka_unit_test(test_quadrature_against_closed_form),
        cmocka_unit_test(test_models_rank_differently),
        cmocka_unit_test(test_posture_eval),
        cmocka_unit_test(test_validation_and_tip_motion),
        cmocka_unit_test(test_wrench_broadside),
        cmocka_unit_test(test_wrench_still_arm_still_water),
        cmocka_unit_test(test_wrench_doubling_current),
        cmocka_unit_test(test_wrench_against_riemann_sum),
        cmocka_unit_test(test_motion_moment),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
