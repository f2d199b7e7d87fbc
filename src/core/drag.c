/* Water drag on the links (eq. 6-9): see uwmp/drag.h. */
#include <math.h>
#include <string.h>

#include "fault.h"
#include "uwmp/vec3.h"
#include "uwmp/drag.h"

#define MM_TO_M 1e-3
#define MM2_TO_M2 1e-6

/* 8-point Gauss-Legendre on [-1, 1]: nodes +-x[i], weights w[i]. */
static const double gl_x[UWMP_DRAG_GAUSS_ORDER / 2] = {0.1834346424956498049, 0.5255324099163289858,
                                                       0.7966664774136267396, 0.9602898564975362317};
static const double gl_w[UWMP_DRAG_GAUSS_ORDER / 2] = {0.3626837833783619830, 0.3137066458778872873,
                                                       0.2223810344533744706, 0.1012285362903762592};

_Static_assert(UWMP_DRAG_GAUSS_ORDER == 8, "the node table is for 8 points");

uwmp_err_t uwmp_drag_input_validate(const uwmp_drag_input_t *in, uwmp_fault_t *fault)
{
    uwmp_err_t e;
    if (!in)
        return uwmp_fault(fault, UWMP_ERR_BAD_ARG, "drag", -1, "no drag input");
    if (in->model != UWMP_DRAG_PAPER && in->model != UWMP_DRAG_MORISON && in->model != UWMP_DRAG_MOMENT)
        return uwmp_fault(fault, UWMP_ERR_RANGE, "drag_model", -1,
                          "unknown drag model %d, expected paper, morison or moment", (int)in->model);
    if ((e = uwmp_check_finite(fault, "current_mps", -1, in->current_mps, 3)) ||
        (e = uwmp_check_finite(fault, "tip_velocity_mps", -1, in->tip_velocity_mps, 3)) ||
        (e = uwmp_check_range(fault, "fluid_density", -1, in->fluid_density, 0.0, 1e5)) ||
        (e = uwmp_check_range(fault, "dt_s", -1, in->dt_s, 1e-9, 1e6)))
        return e;
    return UWMP_OK;
}

void uwmp_drag_tip_motion(const double a_mm[3], const double b_mm[3], double speed_mps,
                          double velocity_mps[3], double *dt_s)
{
    double d[3];
    for (int k = 0; k < 3; k++)
        d[k] = b_mm[k] - a_mm[k];
    const double len_mm = sqrt(uwmp_dot3(d, d));
    for (int k = 0; k < 3; k++)
        velocity_mps[k] = len_mm > 0.0 ? speed_mps * d[k] / len_mm : 0.0;
    *dt_s = len_mm > 0.0 && speed_mps > 0.0 ? len_mm * MM_TO_M / speed_mps : 0.0;
}

/* ---- paper: eq. (8) ---- */

double uwmp_drag_sin_angle(const double p0_mm[3], const double p1_mm[3], const double flow_mps[3])
{
    double e[3], c[3];
    for (int k = 0; k < 3; k++)
        e[k] = p1_mm[k] - p0_mm[k];
    const double ee = uwmp_dot3(e, e), uu = uwmp_dot3(flow_mps, flow_mps);
    if (!(ee > 0.0) || !(uu > 0.0))
        return 0.0; /* no link direction or no relative flow: A_m = 0 */
    uwmp_cross3(e, flow_mps, c);
    const double s = sqrt(uwmp_dot3(c, c) / (ee * uu));
    return s < 1.0 ? s : 1.0;
}

double uwmp_drag_link_area_m2(const double p0_mm[3], const double p1_mm[3], double area_mm2,
                              const double flow_mps[3])
{
    return area_mm2 * MM2_TO_M2 * uwmp_drag_sin_angle(p0_mm, p1_mm, flow_mps); /* eq. (8) */
}

/* ---- morison: eq. (6)-(7) ---- */

/* acc += Int_lo^hi |A + B s| (A + B s) ds, and acc_s += the same with an
 * extra factor s (the first moment, for the wrench), 8-point
 * Gauss-Legendre. */
static void gauss_span(const double A[3], const double B[3], double lo, double hi, double acc[3],
                       double acc_s[3])
{
    const double h = 0.5 * (hi - lo), m = 0.5 * (hi + lo);
    for (int i = 0; i < UWMP_DRAG_GAUSS_ORDER / 2; i++)
        for (int side = -1; side <= 1; side += 2) {
            const double s = m + side * h * gl_x[i];
            double v[3];
            for (int k = 0; k < 3; k++)
                v[k] = A[k] + B[k] * s;
            const double wn = gl_w[i] * h * sqrt(uwmp_dot3(v, v));
            for (int k = 0; k < 3; k++) {
                acc[k] += wn * v[k];
                acc_s[k] += wn * v[k] * s;
            }
        }
}

/* The span between from (where |v_n| is smallest) and to, cut into
 * UWMP_DRAG_GRADED_SPANS pieces shrinking by 8 towards from. */
static void graded_side(const double A[3], const double B[3], double from, double to, double acc[3],
                        double acc_s[3])
{
    double edge = to;
    for (int i = 0; i < UWMP_DRAG_GRADED_SPANS; i++) {
        const double next = i + 1 < UWMP_DRAG_GRADED_SPANS ? from + (edge - from) / 8.0 : from;
        gauss_span(A, B, fmin(next, edge), fmax(next, edge), acc, acc_s);
        edge = next;
    }
}

/* Int_0^1 |v| v ds and Int_0^1 s |v| v ds for v(s) = A + B s, split at the
 * minimiser s* of |v|. */
static void integrate_cross_flow(const double A[3], const double B[3], double acc[3], double acc_s[3])
{
    const double bb = uwmp_dot3(B, B);
    double s_min = bb > 0.0 ? -uwmp_dot3(A, B) / bb : 0.0;
    s_min = s_min < 0.0 ? 0.0 : (s_min > 1.0 ? 1.0 : s_min);
    for (int k = 0; k < 3; k++)
        acc[k] = acc_s[k] = 0.0;
    if (s_min > 0.0)
        graded_side(A, B, s_min, 0.0, acc, acc_s);
    if (s_min < 1.0)
        graded_side(A, B, s_min, 1.0, acc, acc_s);
}

/* The part of v normal to the unit axis e. */
static void normal_part(const double v[3], const double e[3], double out[3])
{
    const double along = uwmp_dot3(v, e);
    for (int k = 0; k < 3; k++)
        out[k] = v[k] - along * e[k];
}

double uwmp_drag_link_morison_n(const double b0_mm[3], const double b1_mm[3], const double a0_mm[3],
                                const double a1_mm[3], double dt_s, const double current_mps[3],
                                double density, double cd, double diameter_mm, double length_mm,
                                double force_n[3])
{
    double e[3], w0[3], w1[3], dw[3], A[3], B[3], integral[3], first_moment[3];
    for (int k = 0; k < 3; k++) {
        /* axis of the mid-step link */
        e[k] = 0.5 * (b1_mm[k] + a1_mm[k]) - 0.5 * (b0_mm[k] + a0_mm[k]);
        /* water relative to the link's end points, m/s */
        w0[k] = current_mps[k] - (a0_mm[k] - b0_mm[k]) * MM_TO_M / dt_s;
        w1[k] = current_mps[k] - (a1_mm[k] - b1_mm[k]) * MM_TO_M / dt_s;
        dw[k] = w1[k] - w0[k];
        force_n[k] = 0.0;
    }
    const double len = sqrt(uwmp_dot3(e, e));
    if (!(len > 0.0) || !(dt_s > 0.0))
        return 0.0;
    for (int k = 0; k < 3; k++)
        e[k] /= len;
    normal_part(w0, e, A);
    normal_part(dw, e, B);
    integrate_cross_flow(A, B, integral, first_moment);
    /* eq. (6): rho/2 C_D d L Int |v_n| v_n, d and L in m */
    const double k_n = 0.5 * density * cd * diameter_mm * MM_TO_M * length_mm * MM_TO_M;
    for (int k = 0; k < 3; k++)
        force_n[k] = k_n * integral[k];
    return sqrt(uwmp_dot3(force_n, force_n));
}

void uwmp_drag_link_wrench(const double p0_mm[3], const double p1_mm[3], const double v0_mps[3],
                           const double v1_mps[3], const double current_mps[3], double density,
                           double cd, double diameter_mm, double length_mm, const double origin_mm[3],
                           double force_n[3], double moment_nm[3])
{
    double e[3], w0[3], dw[3], A[3], B[3], integral[3], first_moment[3];
    for (int k = 0; k < 3; k++) {
        e[k] = p1_mm[k] - p0_mm[k];
        w0[k] = current_mps[k] - v0_mps[k]; /* water relative to the link's first end */
        dw[k] = v0_mps[k] - v1_mps[k];      /* w1 - w0 */
        force_n[k] = moment_nm[k] = 0.0;
    }
    const double len = sqrt(uwmp_dot3(e, e));
    if (!(len > 0.0))
        return;
    for (int k = 0; k < 3; k++)
        e[k] /= len;
    normal_part(w0, e, A);
    normal_part(dw, e, B);
    integrate_cross_flow(A, B, integral, first_moment);
    const double k_n = 0.5 * density * cd * diameter_mm * MM_TO_M * length_mm * MM_TO_M; /* eq. (6) */
    double r0[3], f_s[3], c0[3], c1[3];
    for (int k = 0; k < 3; k++) {
        force_n[k] = k_n * integral[k];
        f_s[k] = k_n * first_moment[k];
        r0[k] = (p0_mm[k] - origin_mm[k]) * MM_TO_M;
        e[k] *= len * MM_TO_M; /* p(s) - origin = r0 + s (p1 - p0), m */
    }
    /* M = Int (p(s) - o) x dF = r0 x F + (p1 - p0) x Int s dF */
    uwmp_cross3(r0, force_n, c0);
    uwmp_cross3(e, f_s, c1);
    for (int k = 0; k < 3; k++)
        moment_nm[k] = c0[k] + c1[k];
}

void uwmp_drag_arm_wrench(const uwmp_arm_t *arm, const double points_mm[UWMP_ARM_POINTS][3],
                          const double velocity_mps[UWMP_ARM_POINTS][3], const double current_mps[3],
                          double density, const double origin_mm[3], double force_n[3],
                          double moment_nm[3])
{
    for (int k = 0; k < 3; k++)
        force_n[k] = moment_nm[k] = 0.0;
    for (int m = 0; m < UWMP_ARM_LINKS; m++) {
        double f[3], mo[3];
        uwmp_drag_link_wrench(points_mm[m], points_mm[m + 1], velocity_mps[m], velocity_mps[m + 1],
                              current_mps, density, arm->drag_cd[m], arm->drag_diameter_mm[m],
                              arm->drag_length_mm[m], origin_mm, f, mo);
        for (int k = 0; k < 3; k++) {
            force_n[k] += f[k];
            moment_nm[k] += mo[k];
        }
    }
}

double uwmp_drag_motion_moment_nm(const uwmp_arm_t *arm, const double before_mm[UWMP_ARM_POINTS][3],
                                  const double after_mm[UWMP_ARM_POINTS][3], double dt_s,
                                  const double current_mps[3], double density, const double origin_mm[3])
{
    double mid[UWMP_ARM_POINTS][3], v[UWMP_ARM_POINTS][3], f[3], m[3];
    for (int k = 0; k < UWMP_ARM_POINTS; k++)
        for (int c = 0; c < 3; c++) {
            mid[k][c] = 0.5 * (before_mm[k][c] + after_mm[k][c]);
            v[k][c] = dt_s > 0.0 ? (after_mm[k][c] - before_mm[k][c]) * MM_TO_M / dt_s : 0.0;
        }
    uwmp_drag_arm_wrench(arm, (const double(*)[3])mid, (const double(*)[3])v, current_mps, density,
                         origin_mm, f, m);
    return sqrt(uwmp_dot3(m, m));
}

/* ---- per posture ---- */

double uwmp_drag_paper_area_m2(const uwmp_arm_t *arm, const double points_mm[UWMP_ARM_POINTS][3],
                               const double flow_mps[3], double area_m2[UWMP_ARM_LINKS])
{
    double sum = 0.0;
    for (int m = 0; m < UWMP_ARM_LINKS; m++) {
        const double a = uwmp_drag_link_area_m2(points_mm[m], points_mm[m + 1],
                                                uwmp_arm_drag_area_mm2(arm, m), flow_mps);
        if (area_m2)
            area_m2[m] = a;
        sum += a; /* eq. (9) */
    }
    return sum;
}

double uwmp_drag_morison_n(const uwmp_arm_t *arm, const double before_mm[UWMP_ARM_POINTS][3],
                           const double after_mm[UWMP_ARM_POINTS][3], double dt_s,
                           const double current_mps[3], double density,
                           double force_n[UWMP_ARM_LINKS][3])
{
    double sum = 0.0;
    for (int m = 0; m < UWMP_ARM_LINKS; m++) {
        double f[3];
        sum += uwmp_drag_link_morison_n(before_mm[m], before_mm[m + 1], after_mm[m], after_mm[m + 1],
                                        dt_s, current_mps, density, arm->drag_cd[m],
                                        arm->drag_diameter_mm[m], arm->drag_length_mm[m], f);
        if (force_n)
            memcpy(force_n[m], f, sizeof f);
    }
    return sum;
}

double uwmp_drag_eval(const uwmp_arm_t *arm, const uwmp_drag_input_t *in,
                      const double before_mm[UWMP_ARM_POINTS][3],
                      const double after_mm[UWMP_ARM_POINTS][3], uwmp_drag_result_t *out)
{
    double flow[3];
    for (int k = 0; k < 3; k++)
        flow[k] = in->current_mps[k] - in->tip_velocity_mps[k]; /* relative flow, paper model */
    memset(out, 0, sizeof *out);
    out->drag_area_m2 = uwmp_drag_paper_area_m2(arm, after_mm, flow, out->area_m2);
    if (before_mm) {
        uwmp_drag_morison_n(arm, before_mm, after_mm, in->dt_s, in->current_mps, in->fluid_density,
                            out->force_n);
        for (int m = 0; m < UWMP_ARM_LINKS; m++) {
            const double *f = out->force_n[m];
            out->link_drag_n[m] = sqrt(f[0] * f[0] + f[1] * f[1] + f[2] * f[2]);
            out->drag_n += out->link_drag_n[m];
        }
    }
    out->g3 = in->model == UWMP_DRAG_PAPER ? out->drag_area_m2 : out->drag_n; /* moment: posture.c */
    return out->g3;
}
