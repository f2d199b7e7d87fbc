/* Water drag on the arm's links (paper §4, eq. 6-9): the g3 term of
 * E = k1 g1 + k2 g2 + k3 g3 (eq. 3), by one of two models.
 *
 * Units: positions mm (W), velocities m/s (W), time s, density kg/m^3,
 * areas m^2, forces N. Link m (0-based) runs from link point m to m+1.
 *
 * paper (eq. 8-9): g3 = sum_m A_m, A_m = a_m sin(phi_m), with a_m the
 *   link's projected area across the flow (uwmp_arm_drag_area_mm2: drag
 *   diameter x drag length) and phi_m the angle between link m and the
 *   relative flow u = current - tip velocity (the paper's tip moves
 *   linearly at a fixed speed, eq. 7's V is then fixed and drops out).
 *   sin(phi) = |e x u| / (|e| |u|). If u = 0 (or the link has no length)
 *   there is no flow direction and A_m = 0. m^2.
 *
 * morison (beyond the paper): the cross-flow drag of each link cylinder,
 *   D_m = rho/2 C_D d_m L_m Int_0^1 |v_n(s)| v_n(s) ds     (eq. 6-7, vector form)
 *   with v_n(s) the part, normal to the link axis e, of the water velocity
 *   relative to the link point at s: w(s) = current - (p_after(s) -
 *   p_before(s)) / dt, p(s) linear along the link, so v_n(s) = A + B s is
 *   linear in s. The axis e and the length are those of the mid-step link
 *   (the average of the before and after end points), the second-order
 *   choice over the step. d_m, L_m and C_D are the model's drag diameter,
 *   drag length and drag_cd (the velocity profile is spread over the drag
 *   length). The force is along the relative flow; drag_n = sum_m |D_m|
 *   (the paper's "sum of the drag force to each link").
 *
 *   Quadrature: fixed 8-point Gauss-Legendre (exact to degree 15) on each
 *   side of s*, the point where |v_n| is smallest (the "sign change": in
 *   1-D v_n changes sign there), each side cut into 2 graded sub-spans (the
 *   one next to s* 1/8 of the side): 32 integrand evaluations per link.
 *   When v_n passes through 0 (A parallel to B, e.g. a link rotating in a
 *   plane across the current) each piece's integrand is +-(quadratic) and
 *   the rule is exact. Otherwise |v_n| = sqrt(a^2 + b^2 (s - s*)^2) is
 *   smooth but nearly kinked when a is small (worst when a ~ b/100); the
 *   grading keeps the relative error below 1e-6: worst 8.8e-7 over 10^6
 *   random cases with a from 1e-8 to 10 b, against the closed form
 *   (test_drag.c checks 1e-6). 3 sub-spans would give 2.3e-8 at 1.3x the
 *   cost; 1 gives 5.7e-5.
 *
 * How the two rank postures. For a uniform flow of speed |v| at angle phi
 *   to a link, v_n = |v| sin(phi), so the cross-flow drag grows with
 *   sin^2(phi) (and with |v|^2), while the paper's A_m grows with sin(phi).
 *   A link at 30 deg to the flow scores 0.5 of its broadside value in the
 *   paper model but 0.25 in Morison's: the paper over-penalises postures
 *   with links slightly off the flow and under-rewards aligning them, and
 *   it ignores the links' own motion (the joint rates between postures),
 *   which Morison's counts, so a posture that swings a long link fast
 *   scores worse there even in still water. The order of two postures can
 *   flip between the models (see test_drag.c, ranking). */
#ifndef UWMP_DRAG_H
#define UWMP_DRAG_H

#include <stdbool.h>

#include "uwmp/arm.h"
#include "uwmp/error.h"
#include "uwmp/request.h" /* uwmp_drag_model_t (the setting), UWMP_DEFAULT_TIP_SPEED_MPS */

#define UWMP_DRAG_GAUSS_ORDER 8  /* Gauss-Legendre points per sub-span */
#define UWMP_DRAG_GRADED_SPANS 2 /* sub-spans per side of s* */

/* What the posture stage knows about the water and the motion. */
typedef struct {
    uwmp_drag_model_t model;
    double current_mps[3];      /* water current, W, m/s */
    double tip_velocity_mps[3]; /* tip motion along the path (paper model), W, m/s */
    double fluid_density;       /* kg/m^3 (morison) */
    double dt_s;                /* time between consecutive postures (morison), s, > 0 */
} uwmp_drag_input_t;

typedef struct {
    double area_m2[UWMP_ARM_LINKS];     /* A_m of eq. (8) */
    double drag_area_m2;                /* sum of A_m, eq. (9) */
    double force_n[UWMP_ARM_LINKS][3];  /* D_m (morison), W, N; 0 without a previous posture */
    double link_drag_n[UWMP_ARM_LINKS]; /* |D_m|, N */
    double drag_n;                      /* sum of |D_m|, N */
    double g3;                          /* drag_area_m2 (paper) or drag_n (morison) */
} uwmp_drag_result_t;

/* Validation: finite vectors, density >= 0, dt > 0, a known model. */
uwmp_err_t uwmp_drag_input_validate(const uwmp_drag_input_t *in, uwmp_fault_t *fault);

/* The tip velocity and the segment time of a straight tip step from a to b
 * (mm) at speed_mps: v = speed (b - a)/|b - a|, dt = |b - a| / speed. With
 * a == b, v = 0 and dt = 0. */
void uwmp_drag_tip_motion(const double a_mm[3], const double b_mm[3], double speed_mps,
                          double velocity_mps[3], double *dt_s);

/* sin of the angle between the link p0 -> p1 and the flow; 0 when either
 * has no direction. */
double uwmp_drag_sin_angle(const double p0_mm[3], const double p1_mm[3], const double flow_mps[3]);

/* A_m of eq. (8) for a link from p0 to p1 with area a_m (mm^2) in the
 * relative flow (m/s): a_m sin(phi) in m^2. */
double uwmp_drag_link_area_m2(const double p0_mm[3], const double p1_mm[3], double area_mm2,
                              const double flow_mps[3]);

/* Morison drag of one link cylinder (eq. 6-7) moving from (b0, b1) to
 * (a0, a1) (end points, mm) in dt_s, in the current: the force in N (W)
 * into force_n; returns |force|. 0 when dt_s <= 0 or the link has no
 * length. */
double uwmp_drag_link_morison_n(const double b0_mm[3], const double b1_mm[3], const double a0_mm[3],
                                const double a1_mm[3], double dt_s, const double current_mps[3],
                                double density, double cd, double diameter_mm, double length_mm,
                                double force_n[3]);

/* The drag wrench of one rigid link cylinder from p0 to p1 (mm) whose end
 * points move at v0, v1 (m/s; the velocity is linear along a rigid link),
 * in the current: per unit length rho/2 C_D d |w_n| w_n, w = current - v(s),
 * w_n its part normal to the axis, integrated over the drag length (eq. 6-7
 * at one instant); the force (N) into force_n, the moment about origin_mm
 * (N m) into moment_nm. Zero when the link has no length. */
void uwmp_drag_link_wrench(const double p0_mm[3], const double p1_mm[3], const double v0_mps[3],
                           const double v1_mps[3], const double current_mps[3], double density,
                           double cd, double diameter_mm, double length_mm, const double origin_mm[3],
                           double force_n[3], double moment_nm[3]);

/* The sum of uwmp_drag_link_wrench over the four links of a posture with
 * link points points_mm moving at velocity_mps (W): what the water exerts on
 * the arm, which its mount passes to the vehicle. */
void uwmp_drag_arm_wrench(const uwmp_arm_t *arm, const double points_mm[UWMP_ARM_POINTS][3],
                          const double velocity_mps[UWMP_ARM_POINTS][3], const double current_mps[3],
                          double density, const double origin_mm[3], double force_n[3],
                          double moment_nm[3]);

/* ---- per posture: points are the five link points (uwmp_fk_t point_mm, W) ---- */

/* The moment g3 (drag_model moment, issue 16): |M| about origin_mm (the
 * arm's base) of the drag of the motion before -> after in dt_s, at the
 * mid-step posture with the step's mean point velocities, N m. */
double uwmp_drag_motion_moment_nm(const uwmp_arm_t *arm, const double before_mm[UWMP_ARM_POINTS][3],
                                  const double after_mm[UWMP_ARM_POINTS][3], double dt_s,
                                  const double current_mps[3], double density,
                                  const double origin_mm[3]);

/* The paper's g3 (eq. 9): sum of A_m in the relative flow, m^2; the terms
 * into area_m2 (may be NULL). */
double uwmp_drag_paper_area_m2(const uwmp_arm_t *arm, const double points_mm[UWMP_ARM_POINTS][3],
                               const double flow_mps[3], double area_m2[UWMP_ARM_LINKS]);

/* The Morison g3: sum of |D_m| over the motion before -> after in dt_s, N;
 * the forces into force_n (may be NULL). */
double uwmp_drag_morison_n(const uwmp_arm_t *arm, const double before_mm[UWMP_ARM_POINTS][3],
                           const double after_mm[UWMP_ARM_POINTS][3], double dt_s,
                           const double current_mps[3], double density,
                           double force_n[UWMP_ARM_LINKS][3]);

/* Both models for one posture. before: the previous posture's points, or
 * NULL (then the Morison terms are 0). Returns out->g3 of in->model. in
 * must be valid (uwmp_drag_input_validate). */
double uwmp_drag_eval(const uwmp_arm_t *arm, const uwmp_drag_input_t *in,
                      const double before_mm[UWMP_ARM_POINTS][3],
                      const double after_mm[UWMP_ARM_POINTS][3], uwmp_drag_result_t *out);

#endif /* UWMP_DRAG_H */
