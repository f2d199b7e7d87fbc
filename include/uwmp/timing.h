/* Time parameterization of a trajectory (issue 16): when the arm is where,
 * within its joint velocity and acceleration limits, and the drag wrench
 * that motion puts on the vehicle.
 *
 * The interpolation. The executed motion is the piecewise-linear joint path
 * through the waypoints, the very path the planner's motion check covers
 * (posture.h: continuous check of q0 + s (q1 - q0), s in [0, 1]). Each
 * segment is run from rest to rest with a trapezoidal profile of the path
 * parameter s(t) (a triangle when the segment is too short to reach the
 * cruise rate):
 *     accelerate at s'' = a for t_a, cruise at s' = v, decelerate at -a,
 *     v = min( tip_speed / max_s |J(q(s)) dq|, min_j vmax_j / |dq_j| ),
 *     a = min_j amax_j / |dq_j|,
 *     v^2 <= a: t_a = v / a, T = 1 / v + t_a      (trapezoid)
 *     else      v = sqrt(a), t_a = 1 / v, T = 2 t_a (triangle)
 * with dq the segment's joint change and |J(q(s)) dq| the tip's speed per
 * unit s (mm), its largest value over UWMP_TIMING_TIP_SAMPLES evenly spaced s
 * (the tip of a straight joint segment does not move straight: a step of the
 * redundant joint swings it out and back). Joint j moves at q_j' = dq_j s'
 * and q_j'' = dq_j s'', so |q_j'| <= vmax_j and |q_j''| <= amax_j
 * everywhere, by construction; the tip cruises at up to tip_speed where no
 * joint limit binds (exactly at the sampled s, within a few per cent between
 * them), slower where one does. The profile is fixed by T and a alone
 * (v = (a T - sqrt(a^2 T^2 - 4 a)) / 2), so a controller that knows the
 * joint limits can rebuild it from the waypoints' joints and time_s. Every waypoint is passed at rest
 * (joint_velocities_rad_s = 0): the price is that the arm stops at each
 * waypoint, some v / a per segment (a blend would cut the corner off the
 * checked path). Any controller that interpolates between two waypoints
 * at rest with one scalar profile (linear, cubic, quintic in time) stays on
 * the same checked straight joint segment.
 *
 * The wrench. Per waypoint, base_force_n / base_moment_nm are the drag of
 * the motion into it (the previous segment) at the sampled instant of its
 * largest force: the force and the moment, about the arm's base (the origin of B)
 * and in W's axes (the vehicle's frame: the scene is what the vehicle sees),
 * that the water exerts on the arm, which the mount passes to the vehicle
 * (drag.h, uwmp_drag_arm_wrench). The start waypoint: the arm at rest in
 * the current. Over the whole motion: peak |F| and |M|, and their time
 * means (Simpson's rule on each phase of each segment). The instants: the
 * segment's start and end (at rest), the ends of its ramps (where the cruise
 * starts and stops: the fastest) and the middle of each phase, 6 a segment
 * besides its start (UWMP_TIMING_INSTANTS). The link point velocities come
 * from the joint axes (uwmp_timing_point_velocities), exact for the rigid
 * links; the drag is linear in s along each link's axis, as in drag.h.
 *
 * Deterministic, no allocation, every loop bounded by the waypoint count
 * and UWMP_TIMING_INSTANTS; the budget is read once a segment. Cost: 7.7 us
 * a segment, 0.38 ms for Table I's 51 waypoints (docs/collide-drag.md). */
#ifndef UWMP_TIMING_H
#define UWMP_TIMING_H

#include <stdbool.h>
#include <stdint.h>

#include "uwmp/arm.h"
#include "uwmp/budget.h"
#include "uwmp/planner.h"

#define UWMP_TIMING_INSTANTS 6    /* wrench samples per segment (besides its start) */
#define UWMP_TIMING_TIP_SAMPLES 5 /* tip speed samples along a segment (the cruise rate) */

/* The rest-to-rest profile of one straight joint segment. */
typedef struct {
    double duration_s;   /* T; 0 when no joint moves */
    double accel_s;      /* t_a, the acceleration (and deceleration) phase */
    double rate_per_s;   /* v: the top of s'(t), 1/s */
    double accel_per_s2; /* a: |s''| in the ramps, 1/s^2 */
} uwmp_segment_profile_t;

/* The profile of q0 -> q1, the tip at most at tip_speed_mps where the limits
 * allow (tip_speed_mps <= 0: the joint limits alone). */
void uwmp_timing_segment(const uwmp_arm_t *arm, const double q0[], const double q1[],
                         double tip_speed_mps, uwmp_segment_profile_t *out);

/* s, s' and s'' of the profile at time t in [0, T] (clamped). */
void uwmp_timing_profile_at(const uwmp_segment_profile_t *p, double t_s, double *s, double *s_rate,
                            double *s_accel);

/* Where the environment is: for the wrench. */
typedef struct {
    uwmp_pose_t base_in_w;
    double current_mps[3]; /* W */
    double fluid_density;  /* kg/m^3 */
    double tip_speed_mps;
} uwmp_timing_env_t;

/* Time the trajectory's waypoints (time_s, joint_velocities_rad_s, the
 * wrench, drag_n with the timed segment durations) and its summary
 * (duration_s, peaks, means). False when the budget ran out first (budget
 * NULL: never). */
bool uwmp_timing_apply(const uwmp_arm_t *arm, const uwmp_timing_env_t *env, uwmp_trajectory_t *traj,
                       uwmp_budget_t *budget);

/* The timed motion of traj at time t (clamped to [0, duration]): joints,
 * velocities and accelerations (any may be NULL). traj must have been
 * timed with the same arm and tip speed. */
void uwmp_timing_state_at(const uwmp_arm_t *arm, const uwmp_trajectory_t *traj, double tip_speed_mps,
                          double t_s, double q[], double qd[], double qdd[]);

/* The velocities (m/s, in fk's frame) of the five link points of posture fk
 * (uwmp_arm_fk) when the joints move at qd (rad/s): sum over the joints
 * before each point of qd_j z_j x (p - o_j), z_j and o_j the axis and origin
 * of DH frame j (joint j + 1 turns about it). */
void uwmp_timing_point_velocities(const uwmp_arm_t *arm, const uwmp_fk_t *fk, const double qd[],
                                  double velocity_mps[UWMP_ARM_POINTS][3]);

#endif /* UWMP_TIMING_H */
