/* Time parameterization and the drag wrench on the vehicle: see
 * uwmp/timing.h. */
#include <math.h>
#include <string.h>

#include "uwmp/drag.h"
#include "uwmp/timing.h"
#include "uwmp/vec3.h"

#define MM_PER_M 1000.0

/* The largest tip speed along q0 + s (q1 - q0) per unit s, mm: |J(q(s)) dq|
 * at UWMP_TIMING_TIP_SAMPLES evenly spaced s (the tip of a straight joint
 * segment does not move straight: a step of the redundant joint swings it
 * out and back), and at least the chord of the tip's ends. */
static double tip_rate_mm(const uwmp_arm_t *arm, const double q0[], const double q1[])
{
    double dq[UWMP_MAX_JOINTS] = {0}, best = 0.0, first[3] = {0, 0, 0};
    for (int j = 0; j < arm->num_joints; j++)
        dq[j] = q1[j] - q0[j];
    for (int k = 0; k < UWMP_TIMING_TIP_SAMPLES; k++) {
        const double s = (double)k / (UWMP_TIMING_TIP_SAMPLES - 1);
        double q[UWMP_MAX_JOINTS] = {0}, v[UWMP_ARM_POINTS][3];
        for (int j = 0; j < arm->num_joints; j++)
            q[j] = q0[j] + s * dq[j];
        uwmp_fk_t fk;
        uwmp_arm_fk(arm, q, NULL, &fk);
        uwmp_timing_point_velocities(arm, &fk, dq, v); /* m per unit s */
        best = fmax(best, sqrt(uwmp_dot3(v[UWMP_ARM_POINTS - 1], v[UWMP_ARM_POINTS - 1])) * MM_PER_M);
        const double *tip = fk.point_mm[UWMP_ARM_POINTS - 1];
        if (k == 0)
            memcpy(first, tip, sizeof first);
        else if (k == UWMP_TIMING_TIP_SAMPLES - 1) {
            const double chord[3] = {tip[0] - first[0], tip[1] - first[1], tip[2] - first[2]};
            best = fmax(best, sqrt(uwmp_dot3(chord, chord)));
        }
    }
    return best;
}

void uwmp_timing_segment(const uwmp_arm_t *arm, const double q0[], const double q1[],
                         double tip_speed_mps, uwmp_segment_profile_t *out)
{
    double rate = INFINITY, accel = INFINITY;
    for (int j = 0; j < arm->num_joints; j++) {
        const double dq = fabs(q1[j] - q0[j]);
        if (dq > 0.0) {
            rate = fmin(rate, arm->max_velocity_rad_s[j] / dq);
            accel = fmin(accel, arm->max_acceleration_rad_s2[j] / dq);
        }
    }
    memset(out, 0, sizeof *out);
    if (isinf(accel))
        return; /* no joint moves: the segment takes no time */
    const double tip_mm = tip_speed_mps > 0.0 ? tip_rate_mm(arm, q0, q1) : 0.0;
    if (tip_mm > 0.0)
        rate = fmin(rate, tip_speed_mps * MM_PER_M / tip_mm);
    if (rate * rate > accel)
        rate = sqrt(accel); /* a triangle: the cruise rate is never reached */
    out->rate_per_s = rate;
    out->accel_per_s2 = accel;
    out->accel_s = rate / accel;
    out->duration_s = 1.0 / rate + out->accel_s; /* area under s'(t) is 1 */
}

void uwmp_timing_profile_at(const uwmp_segment_profile_t *p, double t_s, double *s, double *s_rate,
                            double *s_accel)
{
    const double T = p->duration_s, ta = p->accel_s, a = p->accel_per_s2, v = p->rate_per_s;
    const double t = t_s < 0.0 ? 0.0 : (t_s > T ? T : t_s);
    if (!(T > 0.0)) {
        *s = t_s > 0.0 ? 1.0 : 0.0;
        *s_rate = *s_accel = 0.0;
    } else if (t < ta) { /* accelerating */
        *s = 0.5 * a * t * t;
        *s_rate = a * t;
        *s_accel = a;
    } else if (t <= T - ta) { /* cruising */
        *s = 0.5 * a * ta * ta + v * (t - ta);
        *s_rate = v;
        *s_accel = 0.0;
    } else { /* decelerating */
        const double r = T - t;
        *s = 1.0 - 0.5 * a * r * r;
        *s_rate = a * r;
        *s_accel = -a;
    }
}

static void segment_profile(const uwmp_arm_t *arm, const uwmp_trajectory_t *traj, double tip_speed_mps,
                            int32_t i, uwmp_segment_profile_t *p)
{
    uwmp_timing_segment(arm, traj->waypoint[i].joints_rad, traj->waypoint[i + 1].joints_rad,
                        tip_speed_mps, p);
}

/* The segment i (waypoint i -> i + 1) that holds time t: the last whose
 * start is <= t (binary search over the waypoint times). */
static int32_t segment_at(const uwmp_trajectory_t *traj, double t_s)
{
    int32_t lo = 0, hi = traj->num_waypoints - 1; /* waypoint[lo].time_s <= t < waypoint[hi].time_s */
    for (int k = 0; k < 32 && hi - lo > 1; k++) {
        const int32_t mid = lo + (hi - lo) / 2;
        if (traj->waypoint[mid].time_s <= t_s)
            lo = mid;
        else
            hi = mid;
    }
    return lo;
}

static void joint_state(const uwmp_arm_t *arm, const uwmp_waypoint_t *a, const uwmp_waypoint_t *b,
                        const uwmp_segment_profile_t *p, double tau_s, double q[], double qd[],
                        double qdd[])
{
    double s, sd, sdd;
    uwmp_timing_profile_at(p, tau_s, &s, &sd, &sdd);
    for (int j = 0; j < arm->num_joints; j++) {
        const double dq = b->joints_rad[j] - a->joints_rad[j];
        if (q)
            q[j] = a->joints_rad[j] + s * dq;
        if (qd)
            qd[j] = sd * dq;
        if (qdd)
            qdd[j] = sdd * dq;
    }
}

void uwmp_timing_state_at(const uwmp_arm_t *arm, const uwmp_trajectory_t *traj, double tip_speed_mps,
                          double t_s, double q[], double qd[], double qdd[])
{
    const int n = arm->num_joints;
    if (traj->num_waypoints < 2) {
        for (int j = 0; j < n; j++) {
            if (q)
                q[j] = traj->num_waypoints ? traj->waypoint[0].joints_rad[j] : 0.0;
            if (qd)
                qd[j] = 0.0;
            if (qdd)
                qdd[j] = 0.0;
        }
        return;
    }
    const int32_t i = segment_at(traj, t_s);
    uwmp_segment_profile_t p;
    segment_profile(arm, traj, tip_speed_mps, i, &p);
    joint_state(arm, &traj->waypoint[i], &traj->waypoint[i + 1], &p, t_s - traj->waypoint[i].time_s, q,
                qd, qdd);
}

void uwmp_timing_point_velocities(const uwmp_arm_t *arm, const uwmp_fk_t *fk, const double qd[],
                                  double velocity_mps[UWMP_ARM_POINTS][3])
{
    for (int k = 0; k < UWMP_ARM_POINTS; k++) {
        const int f = arm->point_frame[k];
        const double *p = fk->point_mm[k];
        for (int c = 0; c < 3; c++)
            velocity_mps[k][c] = 0.0;
        for (int j = 0; j < f && j < arm->num_joints; j++) { /* joints 1..f move frame f */
            const uwmp_pose_t *axis = &fk->frame[j];         /* joint j + 1 turns about z of frame j */
            const double z[3] = {axis->r[2], axis->r[5], axis->r[8]};
            const double r[3] = {p[0] - axis->t_mm[0], p[1] - axis->t_mm[1], p[2] - axis->t_mm[2]};
            double zxr[3];
            uwmp_cross3(z, r, zxr);
            for (int c = 0; c < 3; c++)
                velocity_mps[k][c] += qd[j] * zxr[c] / MM_PER_M;
        }
    }
}

/* The drag wrench of the arm at joints q moving at qd. */
static void wrench_at(const uwmp_arm_t *arm, const uwmp_timing_env_t *env, const double q[],
                      const double qd[], double force_n[3], double moment_nm[3])
{
    uwmp_fk_t fk;
    uwmp_arm_fk(arm, q, &env->base_in_w, &fk);
    double v[UWMP_ARM_POINTS][3];
    uwmp_timing_point_velocities(arm, &fk, qd, v);
    uwmp_drag_arm_wrench(arm, (const double(*)[3])fk.point_mm, (const double(*)[3])v, env->current_mps,
                         env->fluid_density, env->base_in_w.t_mm, force_n, moment_nm);
}

typedef struct {
    double peak_f, peak_m; /* |F|, |M| */
    double int_f, int_m;   /* time integrals, for the means */
    double peak_v, peak_a; /* velocity / acceleration ratios to the limits */
    double last_f, last_m; /* |F|, |M| at the end of the previous segment */
} summary_t;

static void track_ratios(const uwmp_arm_t *arm, const double qd[], const double qdd[], summary_t *sum)
{
    for (int j = 0; j < arm->num_joints; j++) {
        sum->peak_v = fmax(sum->peak_v, fabs(qd[j]) / arm->max_velocity_rad_s[j]);
        sum->peak_a = fmax(sum->peak_a, fabs(qdd[j]) / arm->max_acceleration_rad_s2[j]);
    }
}

/* Sample segment a -> b at the corners of its profile and the middle of
 * each phase (UWMP_TIMING_INSTANTS instants; its start is the previous
 * segment's end, sampled there, or the start waypoint): b's wrench is the
 * one of largest |F|; the peaks into sum, and the time integrals of |F| and
 * |M| by Simpson's rule on each phase (ramp, cruise, ramp: start, middle,
 * end; exact where |F| is quadratic in time, as in a ramp of a link in still
 * water, where F ~ v^2 ~ t^2). */
static void segment_wrench(const uwmp_arm_t *arm, const uwmp_timing_env_t *env, const uwmp_waypoint_t *a,
                           uwmp_waypoint_t *b, const uwmp_segment_profile_t *p, summary_t *sum)
{
    const double T = p->duration_s, ta = p->accel_s;
    const double tau[UWMP_TIMING_INSTANTS] = {0.5 * ta, ta, 0.5 * T, T - ta, T - 0.5 * ta, T};
    double nf[UWMP_TIMING_INSTANTS + 1], nm[UWMP_TIMING_INSTANTS + 1], best = -1.0;
    nf[0] = sum->last_f;
    nm[0] = sum->last_m;
    for (int k = 0; k < UWMP_TIMING_INSTANTS; k++) {
        double q[UWMP_MAX_JOINTS] = {0}, qd[UWMP_MAX_JOINTS] = {0}, qdd[UWMP_MAX_JOINTS] = {0};
        double f[3], m[3];
        joint_state(arm, a, b, p, tau[k], q, qd, qdd);
        track_ratios(arm, qd, qdd, sum);
        wrench_at(arm, env, q, qd, f, m);
        nf[k + 1] = sqrt(uwmp_dot3(f, f));
        nm[k + 1] = sqrt(uwmp_dot3(m, m));
        if (nf[k + 1] > best) {
            best = nf[k + 1];
            memcpy(b->base_force_n, f, sizeof b->base_force_n);
            memcpy(b->base_moment_nm, m, sizeof b->base_moment_nm);
        }
        sum->peak_f = fmax(sum->peak_f, nf[k + 1]);
        sum->peak_m = fmax(sum->peak_m, nm[k + 1]);
    }
    const double phase_s[3] = {ta, T - 2.0 * ta, ta};
    for (int ph = 0; ph < 3; ph++) {
        const int i = 2 * ph; /* start, middle, end: i, i + 1, i + 2 */
        sum->int_f += phase_s[ph] / 6.0 * (nf[i] + 4.0 * nf[i + 1] + nf[i + 2]);
        sum->int_m += phase_s[ph] / 6.0 * (nm[i] + 4.0 * nm[i + 1] + nm[i + 2]);
    }
    sum->last_f = nf[UWMP_TIMING_INSTANTS];
    sum->last_m = nm[UWMP_TIMING_INSTANTS];
}

/* The cross-flow drag of the motion into waypoint i + 1 over the timed
 * segment (eq. 6-7 with the segment's mean velocities; no motion: the
 * current alone). */
static double timed_drag_n(const uwmp_arm_t *arm, const uwmp_timing_env_t *env, const uwmp_waypoint_t *a,
                           const uwmp_waypoint_t *b, double duration_s)
{
    return uwmp_drag_morison_n(
        arm, (const double(*)[3])a->link_points_mm, (const double(*)[3])b->link_points_mm,
        duration_s > 0.0 ? duration_s : 1.0, env->current_mps, env->fluid_density, NULL);
}

bool uwmp_timing_apply(const uwmp_arm_t *arm, const uwmp_timing_env_t *env, uwmp_trajectory_t *traj,
                       uwmp_budget_t *budget)
{
    summary_t sum = {0};
    const int32_t n = traj->num_waypoints;
    traj->duration_s = 0.0;
    traj->tip_speed_mps = env->tip_speed_mps;
    memcpy(traj->max_velocity_rad_s, arm->max_velocity_rad_s, sizeof traj->max_velocity_rad_s);
    memcpy(traj->max_acceleration_rad_s2, arm->max_acceleration_rad_s2,
           sizeof traj->max_acceleration_rad_s2);
    if (n > 0) {
        uwmp_waypoint_t *w0 = &traj->waypoint[0];
        static const double still[UWMP_MAX_JOINTS] = {0};
        w0->time_s = 0.0;
        memset(w0->joint_velocities_rad_s, 0, sizeof w0->joint_velocities_rad_s);
        wrench_at(arm, env, w0->joints_rad, still, w0->base_force_n, w0->base_moment_nm);
        sum.peak_f = sum.last_f = sqrt(uwmp_dot3(w0->base_force_n, w0->base_force_n));
        sum.peak_m = sum.last_m = sqrt(uwmp_dot3(w0->base_moment_nm, w0->base_moment_nm));
    }
    for (int32_t i = 0; i + 1 < n; i++) {
        if (budget && uwmp_budget_spent(budget))
            return false;
        uwmp_segment_profile_t p;
        segment_profile(arm, traj, env->tip_speed_mps, i, &p);
        uwmp_waypoint_t *a = &traj->waypoint[i], *b = &traj->waypoint[i + 1];
        b->time_s = a->time_s + p.duration_s;
        memset(b->joint_velocities_rad_s, 0, sizeof b->joint_velocities_rad_s); /* rest to rest */
        b->drag_n = timed_drag_n(arm, env, a, b, p.duration_s);
        segment_wrench(arm, env, a, b, &p, &sum);
    }
    traj->duration_s = n > 0 ? traj->waypoint[n - 1].time_s : 0.0;
    traj->peak_velocity_ratio = sum.peak_v;
    traj->peak_acceleration_ratio = sum.peak_a;
    traj->peak_base_force_n = sum.peak_f;
    traj->peak_base_moment_nm = sum.peak_m;
    const bool moves = traj->duration_s > 0.0;
    traj->mean_base_force_n = moves ? sum.int_f / traj->duration_s : sum.peak_f;
    traj->mean_base_moment_nm = moves ? sum.int_m / traj->duration_s : sum.peak_m;
    return true;
}
