/* Posture selection, paper §4 (see posture.h for the exact terms). */
#include <math.h>
#include <string.h>

#include "uwmp/collide.h"
#include "uwmp/drag.h"
#include "uwmp/posture.h"

/* ---- setup ---- */

static double link_change(const uwmp_fk_t *a, const uwmp_fk_t *b, int m)
{
    double s = 0.0;
    for (int k = 0; k < 3; k++) {
        const double va = a->point_mm[m + 1][k] - a->point_mm[m][k];
        const double vb = b->point_mm[m + 1][k] - b->point_mm[m][k];
        s += (va - vb) * (va - vb);
    }
    return sqrt(s);
}

void uwmp_joint_weights(const uwmp_arm_t *arm, double weight[UWMP_MAX_JOINTS])
{
    /* A generic posture (no joint at a special angle), within any limits
     * of at least +-0.9 rad. */
    double q[UWMP_MAX_JOINTS];
    for (int j = 0; j < UWMP_MAX_JOINTS; j++)
        q[j] = 0.3 + 0.1 * j;
    uwmp_fk_t ref, moved;
    uwmp_arm_fk(arm, q, NULL, &ref);
    for (int j = 0; j < UWMP_MAX_JOINTS; j++) {
        weight[j] = 0.0;
        if (j >= arm->num_joints)
            continue;
        double p[UWMP_MAX_JOINTS];
        memcpy(p, q, sizeof p);
        p[j] += 1e-3;
        uwmp_arm_fk(arm, p, NULL, &moved);
        for (int m = 0; m < UWMP_ARM_LINKS; m++)
            if (link_change(&ref, &moved, m) > 1e-9)
                weight[j] += 1.0;
    }
}

/* Two bounds for link point k and joint j, in every posture: point k is
 * the origin of frame f = point_frame[k]; joint j turns frames j + 1 ..
 * and its axis is z of frame j; each DH step i moves the origin by
 * (a_i, d_i), d_i along the axis before it. For j < f:
 *   D(j, k), its distance from joint j's axis:
 *       |a_j| + sum_{i = j+1}^{f-1} |(a_i, d_i)|
 *   E(j, k), its distance from joint j's frame origin (on that axis):
 *       |(a_j, d_j)| + sum_{i = j+1}^{f-1} |(a_i, d_i)|
 * (+ the tool's offset for the tool frame); for j >= f joint j does not
 * move the point (0). */
static void point_reaches(const uwmp_arm_t *arm, double reach_mm[UWMP_MAX_JOINTS][UWMP_ARM_POINTS],
                          double span_mm[UWMP_MAX_JOINTS][UWMP_ARM_POINTS])
{
    const int n = arm->num_joints;
    const double tool = sqrt(arm->tool.t_mm[0] * arm->tool.t_mm[0] +
                             arm->tool.t_mm[1] * arm->tool.t_mm[1] +
                             arm->tool.t_mm[2] * arm->tool.t_mm[2]);
    for (int j = 0; j < UWMP_MAX_JOINTS; j++)
        for (int k = 0; k < UWMP_ARM_POINTS; k++) {
            const int f = arm->point_frame[k];
            reach_mm[j][k] = span_mm[j][k] = 0.0;
            if (j >= n || j >= f)
                continue;
            double r = fabs(arm->dh[j].a_mm), e = hypot(arm->dh[j].a_mm, arm->dh[j].d_mm);
            for (int i = j + 1; i < f && i < n; i++) {
                r += hypot(arm->dh[i].a_mm, arm->dh[i].d_mm);
                e += hypot(arm->dh[i].a_mm, arm->dh[i].d_mm);
            }
            if (f == n + 1) {
                r += tool;
                e += tool;
            }
            reach_mm[j][k] = r;
            span_mm[j][k] = e;
        }
}

void uwmp_posture_init(uwmp_posture_ctx_t *ctx, const uwmp_arm_t *arm, const uwmp_workspace_t *ws,
                       const uwmp_scene_t *scene, const uwmp_settings_t *settings)
{
    ctx->arm = arm;
    ctx->ws = ws;
    ctx->settings = settings;
    uwmp_pose_from_xyz_rpy(&ctx->base_in_w, scene->base_pose, scene->base_pose + 3);
    uwmp_pose_inverse(&ctx->base_in_w, &ctx->w_in_base);
    memcpy(ctx->current_mps, scene->current_mps, sizeof ctx->current_mps);
    ctx->fluid_density = scene->fluid_density;
    uwmp_joint_weights(arm, ctx->weight);
    point_reaches(arm, ctx->point_reach_mm, ctx->point_span_mm);
    ctx->drag_area_sum_m2 = 0.0;
    double broadside_n = 0.0, broadside_nm = 0.0, reach_mm = 0.0;
    const double v_ref = sqrt(scene->current_mps[0] * scene->current_mps[0] +
                              scene->current_mps[1] * scene->current_mps[1] +
                              scene->current_mps[2] * scene->current_mps[2]) +
                         settings->tip_speed_mps;
    for (int m = 0; m < UWMP_ARM_LINKS; m++) {
        ctx->drag_area_sum_m2 += uwmp_arm_drag_area_mm2(arm, m) * 1e-6;
        /* rho/2 C_D d L v^2, eq. (6) with the link broadside to the flow */
        const double link_n = 0.5 * scene->fluid_density * arm->drag_cd[m] * arm->drag_diameter_mm[m] *
                              1e-3 * arm->drag_length_mm[m] * 1e-3 * v_ref * v_ref;
        broadside_n += link_n;
        broadside_nm += link_n * (reach_mm + 0.5 * arm->drag_length_mm[m]) *
                        1e-3; /* the arm stretched */
        reach_mm += arm->drag_length_mm[m];
    }
    ctx->drag_ref_n = broadside_n > 0.0 ? broadside_n : 1.0;
    ctx->drag_ref_nm = broadside_nm > 0.0 ? broadside_nm : 1.0;
    ctx->num_candidates = 0;
    ctx->budget = NULL;
    ctx->late = false;
    const int r = arm->redundant_joint;
    const int32_t N = settings->theta3_samples;
    ctx->num_theta3 = N > 0 && N <= UWMP_MAX_THETA3_SAMPLES ? N : 0;
    for (int32_t k = 0; k < ctx->num_theta3; k++) /* theta3_k, paper eq. (2) */
        uwmp_ik_theta3(arm->lower_rad[r] + (k + 0.5) * (arm->upper_rad[r] - arm->lower_rad[r]) / N,
                       &ctx->theta3[k]);
    ctx->ik_pose_known = false;
}

/* theta3 sample k with its sine and cosine: from the table, or worked
 * out when the settings no longer match it (they changed after init). */
static const uwmp_ik_theta3_t *theta3_sample(const uwmp_posture_ctx_t *ctx, int32_t k,
                                             uwmp_ik_theta3_t *spare)
{
    const int32_t N = ctx->settings->theta3_samples;
    if (N == ctx->num_theta3)
        return &ctx->theta3[k];
    const int r = ctx->arm->redundant_joint;
    const double lo = ctx->arm->lower_rad[r], hi = ctx->arm->upper_rad[r];
    uwmp_ik_theta3(lo + (k + 0.5) * (hi - lo) / N, spare);
    return spare;
}

/* The same bits (not values: atan2 tells -0 from 0), so that the cached
 * pose part is exactly what a fresh one would be. uwmp_pose_t is doubles
 * only: no padding. */
static bool same_pose(const uwmp_pose_t *a, const uwmp_pose_t *b)
{
    _Static_assert(sizeof(uwmp_pose_t) == 12 * sizeof(double), "uwmp_pose_t has no padding");
    // NOLINTNEXTLINE(bugprone-suspicious-memory-comparison,cert-exp42-c,cert-flp37-c): bits on purpose
    return memcmp(a, b, sizeof *a) == 0;
}

/* The IK's pose part of tool_in_b, worked out when the pose is new. */
static const uwmp_ik_pose_t *ik_pose_of(uwmp_posture_ctx_t *ctx, const uwmp_pose_t *tool_in_b,
                                        uwmp_err_t *err)
{
    if (!ctx->ik_pose_known || !same_pose(&ctx->ik_pose_of, tool_in_b)) {
        ctx->ik_pose_err = uwmp_ik_prepare(ctx->arm, tool_in_b, &ctx->ik_pose);
        ctx->ik_pose_of = *tool_in_b;
        ctx->ik_pose_known = true;
    }
    *err = ctx->ik_pose_err;
    return &ctx->ik_pose;
}

/* ---- the terms ---- */

double uwmp_posture_g1(const uwmp_posture_ctx_t *ctx, const double q[], const double prev[])
{
    double s = 0.0;
    for (int j = 0; j < ctx->arm->num_joints; j++) {
        const double d = q[j] - prev[j];
        s += ctx->weight[j] * d * d;
    }
    return sqrt(s);
}

double uwmp_posture_limit_term(const uwmp_arm_t *arm, const double q[])
{
    double g4 = 0.0;
    for (int j = 0; j < arm->num_joints; j++) {
        const double m = fmin(q[j] - arm->lower_rad[j], arm->upper_rad[j] - q[j]);
        if (m < UWMP_LIMIT_MARGIN_RAD) {
            const double t = 1.0 - (m > 0.0 ? m : 0.0) / UWMP_LIMIT_MARGIN_RAD;
            g4 += t * t;
        }
    }
    return g4;
}

double uwmp_posture_g2(const double clearance_mm[UWMP_ARM_LINKS])
{
    const double R = UWMP_LINK_INFLUENCE_MM;
    double g2 = 0.0;
    for (int m = 0; m < UWMP_ARM_LINKS; m++)
        if (clearance_mm[m] < R) {
            const double t = 1.0 - (clearance_mm[m] > 0.0 ? clearance_mm[m] : 0.0) / R;
            g2 += R * t * t;
        }
    return g2;
}

/* The drag figures of a posture with link points `points`: the paper's
 * area in the flow relative to the moving tip, and the Morison force of
 * the motion from prev (or of the current alone at the start). */
static double paper_area(const uwmp_posture_ctx_t *ctx, const double points[UWMP_ARM_POINTS][3],
                         const double tip_velocity_mps[3])
{
    double flow[3];
    for (int k = 0; k < 3; k++) /* the water relative to a tip moving along the path */
        flow[k] = ctx->current_mps[k] - tip_velocity_mps[k];
    return uwmp_drag_paper_area_m2(ctx->arm, points, flow, NULL);
}

static double morison_force(const uwmp_posture_ctx_t *ctx, const double points[UWMP_ARM_POINTS][3],
                            const uwmp_posture_t *prev, double segment_s)
{
    const double(*before)[3] = prev ? (const double(*)[3])prev->link_points_mm : points;
    return uwmp_drag_morison_n(ctx->arm, before, points, prev ? segment_s : 1.0, ctx->current_mps,
                               ctx->fluid_density, NULL);
}

/* g3 of a candidate by the chosen model only (the other figure is worked
 * out for the chosen posture alone: Morison costs ~25 times the paper's). */
static void drag_terms(const uwmp_posture_ctx_t *ctx, const double points[UWMP_ARM_POINTS][3],
                       const uwmp_posture_t *prev, const double tip_velocity_mps[3], double segment_s,
                       double *g3, double *area_m2, double *force_n)
{
    if (ctx->settings->drag_model == UWMP_DRAG_MORISON) {
        *g3 = *force_n = morison_force(ctx, points, prev, segment_s);
        *area_m2 = NAN;
    } else if (ctx->settings->drag_model == UWMP_DRAG_MOMENT) {
        const double(*before)[3] = prev ? (const double(*)[3])prev->link_points_mm : points;
        *g3 = uwmp_drag_motion_moment_nm(ctx->arm, before, points, prev ? segment_s : 1.0,
                                         ctx->current_mps, ctx->fluid_density, ctx->base_in_w.t_mm);
        *area_m2 = *force_n = NAN;
    } else {
        *g3 = *area_m2 = paper_area(ctx, points, tip_velocity_mps);
        *force_n = NAN;
    }
}

/* Fill in the drag figure the model did not need. */
static void complete_drag(const uwmp_posture_ctx_t *ctx, const uwmp_posture_t *prev,
                          const double tip_velocity_mps[3], double segment_s, uwmp_posture_t *out)
{
    const double(*points)[3] = (const double(*)[3])out->link_points_mm;
    if (isnan(out->drag_area_m2))
        out->drag_area_m2 = paper_area(ctx, points, tip_velocity_mps);
    if (isnan(out->drag_n))
        out->drag_n = morison_force(ctx, points, prev, segment_s);
}

static double g3_scale(const uwmp_posture_ctx_t *ctx)
{
    return ctx->settings->drag_model == UWMP_DRAG_MORISON  ? ctx->drag_ref_n
           : ctx->settings->drag_model == UWMP_DRAG_MOMENT ? ctx->drag_ref_nm
                                                           : ctx->drag_area_sum_m2;
}

/* True once the plan's budget is spent (then `late` is set, and every
 * search above stops and reports DEADLINE). */
static bool out_of_time(const uwmp_posture_ctx_t *ctx)
{
    if (!ctx->budget || !uwmp_budget_spent(ctx->budget))
        return false;
    ((uwmp_posture_ctx_t *)ctx)->late = true;
    return true;
}

/* Clearances of the four links, capsules grown by grow_mm, through the one
 * oracle (collide.h): false as soon as one keeps less than the link margin.
 * Exact below exact_mm, accurate (a bound) up to accurate_mm. */
static bool link_clearances(const uwmp_posture_ctx_t *ctx, const uwmp_fk_t *fk, double grow_mm,
                            double exact_mm, double accurate_mm, double clearance_mm[UWMP_ARM_LINKS],
                            uwmp_posture_stats_t *stats)
{
    const double margin = ctx->settings->link_clearance_min_mm;
    for (int m = 0; m < UWMP_ARM_LINKS; m++) {
        uwmp_capsule_t cap;
        uwmp_link_capsule(ctx->arm, fk, m, &cap);
        cap.radius_mm += grow_mm;
        stats->collision_checks++;
        uwmp_clearance_t c;
        clearance_mm[m] = uwmp_link_clearance(ctx->ws, &cap, margin, fmax(margin, exact_mm),
                                              fmax(margin, accurate_mm), &c);
        if (!uwmp_clearance_keeps(clearance_mm[m], margin))
            return false;
    }
    return true;
}

/* The clearances g2 reads (eq. 5 as shaped in posture.h). Below
 * E = max(margin, UWMP_EXACT_BELOW_CUBES cubes) they are exact (the oracle);
 * above E, up to R, an estimate from the distance field at
 * UWMP_G2_SAMPLES points along the link (the paper's "distance between
 * each vector and the obstacle domains", at O(1) per point; a full trace
 * accurate to R cost three times the whole search). False when a link
 * keeps less than the margin. */
static bool g2_clearances(const uwmp_posture_ctx_t *ctx, const uwmp_fk_t *fk, double cl[UWMP_ARM_LINKS],
                          uwmp_posture_stats_t *stats)
{
    const double exact_mm = UWMP_EXACT_BELOW_CUBES * ctx->ws->cube_mm;
    if (!link_clearances(ctx, fk, 0.0, exact_mm, exact_mm, cl, stats))
        return false;
    const double above = fmax(exact_mm, ctx->settings->link_clearance_min_mm);
    for (int m = 0; m < UWMP_ARM_LINKS; m++) {
        if (cl[m] < above)
            continue; /* exact */
        const double r = ctx->arm->link_radius_mm[m];
        double est = INFINITY;
        for (int k = 0; k < UWMP_G2_SAMPLES; k++) {
            const double t = (double)k / (UWMP_G2_SAMPLES - 1);
            double p[3];
            for (int a = 0; a < 3; a++)
                p[a] = fk->point_mm[m][a] + t * (fk->point_mm[m + 1][a] - fk->point_mm[m][a]);
            est = fmin(est, uwmp_ws_point_clearance_mm(ctx->ws, p) - r);
        }
        cl[m] = fmin(UWMP_LINK_INFLUENCE_MM, fmax(cl[m], est));
    }
    return true;
}

double uwmp_posture_exact_clearance_mm(const uwmp_posture_ctx_t *ctx, const double q[])
{
    uwmp_fk_t fk;
    uwmp_arm_fk(ctx->arm, q, &ctx->base_in_w, &fk);
    uwmp_capsule_t cap[UWMP_ARM_LINKS];
    double upper[UWMP_ARM_LINKS];
    int order[UWMP_ARM_LINKS];
    for (int m = 0; m < UWMP_ARM_LINKS; m++) {
        uwmp_link_capsule(ctx->arm, &fk, m, &cap[m]);
        upper[m] = uwmp_capsule_upper_mm(ctx->ws, &cap[m]);
        order[m] = m;
        for (int k = m; k > 0 && upper[order[k - 1]] > upper[order[k]]; k--) { /* nearest link first */
            const int t = order[k];
            order[k] = order[k - 1];
            order[k - 1] = t;
        }
    }
    /* Each later link only needs looking at within the best so far. */
    double best = ctx->ws->options.range_mm;
    for (int k = 0; k < UWMP_ARM_LINKS; k++) {
        const int m = order[k];
        uwmp_clearance_t c;
        const double d = uwmp_link_clearance_exact(ctx->ws, &cap[m], best, &c);
        if (c.exact)
            best = fmin(best, d);
    }
    return best;
}

/* How fast the link points of the motion q0 + t (q1 - q0), t in [0, 1],
 * can move (joint rates dq = q1 - q0, constant): S_k >= |dp_k/dt| and
 * A_k >= |d2p_k/dt2| in every posture of it. With z_j joint j's axis and
 * o_j its frame's origin, dp/dt = sum_{j<f} dq_j z_j x (p - o_j), so
 *   S_k = sum_j |dq_j| D(j, k)                       (|z_j x (p - o_j)| <= D)
 * and, differentiating (z_j turns at most sum_{i<j} |dq_i|; p - o_j
 * changes at most sum_{i<j} |dq_i| E(j, k) + sum_{i>=j} |dq_i| D(i, k)),
 *   A_k = sum_j |dq_j| (2 E(j, k) sum_{i<j} |dq_i| + sum_{i>=j} |dq_i| D(i, k)). */
void uwmp_motion_rates(const uwmp_posture_ctx_t *ctx, const double q0[], const double q1[],
                       uwmp_motion_rates_t *out)
{
    memset(out, 0, sizeof *out);
    const int n = ctx->arm->num_joints;
    double rate[UWMP_MAX_JOINTS] = {0};
    for (int j = 0; j < n; j++) {
        out->dq_rad[j] = q1[j] - q0[j];
        rate[j] = fabs(out->dq_rad[j]);
    }
    for (int k = 0; k < UWMP_ARM_POINTS; k++) {
        double speed = 0.0, accel = 0.0, before = 0.0; /* before: sum_{i<j} |dq_i| */
        for (int j = 0; j < n; j++) {
            double after = 0.0; /* sum_{i>=j} |dq_i| D(i, k) */
            for (int i = j; i < n; i++)
                after += rate[i] * ctx->point_reach_mm[i][k];
            speed += rate[j] * ctx->point_reach_mm[j][k];
            accel += rate[j] * (2.0 * ctx->point_span_mm[j][k] * before + after);
            before += rate[j];
        }
        out->speed_mm[k] = speed;
        out->accel_mm[k] = accel;
    }
}

/* The velocity of link point k in the posture of fk along the motion of
 * `rates`: sum_j dq_j z_j x (p_k - o_j), mm per unit t. */
static double point_speed_mm(const uwmp_arm_t *arm, const uwmp_fk_t *fk,
                             const uwmp_motion_rates_t *rates, int k)
{
    const int f = arm->point_frame[k];
    const double *p = fk->point_mm[k];
    double v[3] = {0.0, 0.0, 0.0};
    for (int j = 0; j < arm->num_joints && j < f; j++) {
        const uwmp_pose_t *fr = &fk->frame[j]; /* joint j turns about z of frame j */
        const double z[3] = {fr->r[2], fr->r[5], fr->r[8]};
        const double r[3] = {p[0] - fr->t_mm[0], p[1] - fr->t_mm[1], p[2] - fr->t_mm[2]};
        const double w = rates->dq_rad[j];
        v[0] += w * (z[1] * r[2] - z[2] * r[1]);
        v[1] += w * (z[2] * r[0] - z[0] * r[2]);
        v[2] += w * (z[0] * r[1] - z[1] * r[0]);
    }
    return sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
}

double uwmp_motion_point_reach_mm(const uwmp_posture_ctx_t *ctx, const uwmp_motion_rates_t *rates,
                                  const uwmp_fk_t *fk, int k, double half)
{
    const double lipschitz = half * rates->speed_mm[k];
    const double taylor = half * point_speed_mm(ctx->arm, fk, rates, k) +
                          0.5 * half * half * rates->accel_mm[k];
    return taylor < lipschitz ? taylor : lipschitz;
}

/* Is every configuration of q0 + t (q1 - q0), t in [0, 1], clear by the
 * link margin? Over an interval [m - h, m + h] no link point k moves
 * farther from where it is at the middle than
 *   min(h S_k, h |dp_k/dt (m)| + h^2 A_k / 2)     (uwmp_motion_point_reach_mm:
 * the Lipschitz bound, or Taylor's with the velocity of the middle
 * posture, which is far smaller when the joints' motions partly cancel,
 * as the redundant arm's self-motion does); a link's segment then stays
 * within the larger of its two end points' moves (Hausdorff distance of
 * segments), so the link's capsule at the middle grown by that much covers
 * every capsule of the interval. Links that clear an interval clear all of
 * its parts and are not looked at again below it; the others halve the
 * interval, down to UWMP_MOTION_STEP_MM of growth, where a link still
 * nearer than the margin blocks the motion. */
bool uwmp_motion_clear(const uwmp_posture_ctx_t *ctx, const double q0[], const double q1[],
                       uwmp_posture_stats_t *stats)
{
    const int n = ctx->arm->num_joints;
    const double margin = ctx->settings->link_clearance_min_mm;
    uwmp_motion_rates_t rates;
    uwmp_motion_rates(ctx, q0, q1, &rates);
    struct {
        double t0, t1;
        unsigned mask;
    } stack[UWMP_MOTION_MAX_DEPTH + 2];
    int top = 0;
    stack[top].t0 = 0.0;
    stack[top].t1 = 1.0;
    stack[top++].mask = (1u << UWMP_ARM_LINKS) - 1;
    /* Depth-first: at most one pending sibling per level. */
    for (int32_t visit = 0; top > 0 && visit < UWMP_MOTION_MAX_CHECKS; visit++) {
        if ((visit & 7) == 0 && out_of_time(ctx))
            return false; /* the search above reports DEADLINE */
        top--;
        const double t0 = stack[top].t0, t1 = stack[top].t1, half = 0.5 * (t1 - t0), t = t0 + half;
        unsigned mask = stack[top].mask;
        double q[UWMP_MAX_JOINTS] = {0};
        for (int j = 0; j < n; j++)
            q[j] = q0[j] + t * (q1[j] - q0[j]);
        uwmp_fk_t fk;
        uwmp_arm_fk(ctx->arm, q, &ctx->base_in_w, &fk);
        double reach[UWMP_ARM_POINTS];
        for (int k = 0; k < UWMP_ARM_POINTS; k++)
            reach[k] = mask & (3u << k >> 1) /* links k - 1 and k */
                           ? uwmp_motion_point_reach_mm(ctx, &rates, &fk, k, half)
                           : 0.0;
        double worst_grow = 0.0;
        for (int m = 0; m < UWMP_ARM_LINKS; m++) {
            if (!(mask & (1u << m)))
                continue;
            uwmp_capsule_t cap;
            uwmp_link_capsule(ctx->arm, &fk, m, &cap);
            const double grow = fmax(reach[m], reach[m + 1]);
            cap.radius_mm += grow;
            stats->collision_checks++;
            uwmp_clearance_t c;
            if (uwmp_clearance_keeps(uwmp_link_clearance(ctx->ws, &cap, margin, margin, margin, &c),
                                     margin))
                mask &= ~(1u << m);
            else
                worst_grow = fmax(worst_grow, grow);
        }
        if (!mask)
            continue;
        if (worst_grow <= UWMP_MOTION_STEP_MM || top + 2 > UWMP_MOTION_MAX_DEPTH + 2)
            return false; /* nearer than the margin within the finest step: blocked */
        stack[top].t0 = t;
        stack[top].t1 = t1;
        stack[top++].mask = mask;
        stack[top].t0 = t0;
        stack[top].t1 = t;
        stack[top++].mask = mask;
    }
    return top == 0;
}

/* ---- candidates ---- */

static void add_solutions(uwmp_posture_ctx_t *ctx, const uwmp_ik_pose_t *pose,
                          const uwmp_ik_result_t *ik, const uwmp_posture_t *prev,
                          uwmp_posture_stats_t *stats)
{
    const double max_step = ctx->settings->max_joint_step_rad;
    for (int s = 0; s < ik->count && ctx->num_candidates < UWMP_POSTURE_MAX_CANDIDATES; s++) {
        const double *q = ik->solution[s].joints_rad;
        const double g1 = prev ? uwmp_posture_g1(ctx, q, prev->joints_rad) : 0.0;
        stats->candidates++;
        if (g1 > max_step) {
            stats->over_step++;
            continue;
        }
        uwmp_posture_candidate_t *c = &ctx->candidate[ctx->num_candidates++];
        memcpy(c->joints_rad, q, sizeof c->joints_rad);
        c->branch = ik->solution[s].branch;
        c->g1_rad = g1;
        c->done = false;
        uwmp_ik_link_points(ctx->arm, pose, ik, c->branch, &ctx->base_in_w, c->points_mm);
    }
}

/* Every IK solution of every useful theta3 sample, with g1 within the limit. */
static void gather(uwmp_posture_ctx_t *ctx, const uwmp_pose_t *tool_in_b, const uwmp_posture_t *prev,
                   uwmp_posture_stats_t *stats)
{
    const uwmp_arm_t *arm = ctx->arm;
    const int r = arm->redundant_joint;
    const int32_t N = ctx->settings->theta3_samples;
    const double reach = ctx->weight[r] > 0.0 ? ctx->settings->max_joint_step_rad / sqrt(ctx->weight[r])
                                              : INFINITY;
    static const double zero[UWMP_MAX_JOINTS] = {0};
    ctx->num_candidates = 0;
    uwmp_err_t pose_err;
    const uwmp_ik_pose_t *pose = ik_pose_of(ctx, tool_in_b, &pose_err); /* once for every sample */
    for (int32_t k = 0; k < N; k++) {
        if ((k & 63) == 63 && out_of_time(ctx))
            break; /* the caller reports DEADLINE */
        uwmp_ik_theta3_t spare;
        const uwmp_ik_theta3_t *theta3 = theta3_sample(ctx, k, &spare);
        if (prev && fabs(theta3->rad - prev->joints_rad[r]) > reach)
            continue; /* g1 >= sqrt(w_3) |d theta3| > max_joint_step_rad */
        uwmp_ik_result_t ik;
        stats->ik_calls++;
        if (pose_err != UWMP_OK ||
            uwmp_ik_solve_prepared(arm, pose, theta3, prev ? prev->joints_rad : zero, &ik) != UWMP_OK)
            continue;
        add_solutions(ctx, pose, &ik, prev, stats);
    }
}

/* Fill each candidate's drag and lower bound of E (its link points are set). */
static void bound_candidate(const uwmp_posture_ctx_t *ctx, uwmp_posture_candidate_t *c,
                            const uwmp_posture_t *prev, const double tip_velocity_mps[3],
                            double segment_s)
{
    const uwmp_settings_t *s = ctx->settings;
    drag_terms(ctx, (const double(*)[3])c->points_mm, prev, tip_velocity_mps, segment_s, &c->g3,
               &c->drag_area_m2, &c->drag_n);
    c->bound = s->k[0] * c->g1_rad / s->max_joint_step_rad + s->k[2] * c->g3 / g3_scale(ctx) +
               s->k_limit * uwmp_posture_limit_term(ctx->arm, c->joints_rad);
}

static void bound_candidates(uwmp_posture_ctx_t *ctx, const uwmp_posture_t *prev,
                             const double tip_velocity_mps[3], double segment_s)
{
    for (int32_t i = 0; i < ctx->num_candidates; i++)
        bound_candidate(ctx, &ctx->candidate[i], prev, tip_velocity_mps, segment_s);
}

static int32_t lowest_bound(const uwmp_posture_ctx_t *ctx)
{
    int32_t best = -1;
    for (int32_t i = 0; i < ctx->num_candidates; i++)
        if (!ctx->candidate[i].done &&
            (best < 0 || ctx->candidate[i].bound < ctx->candidate[best].bound))
            best = i;
    return best;
}

static void fill_posture(const uwmp_posture_candidate_t *c, double g2, double evaluation,
                         double clearance_mm, uwmp_posture_t *out)
{
    memcpy(out->joints_rad, c->joints_rad, sizeof out->joints_rad);
    out->branch = c->branch;
    out->g1_rad = c->g1_rad;
    out->g2_mm = g2;
    out->g3 = c->g3;
    out->evaluation = evaluation;
    out->clearance_mm = clearance_mm;
    out->drag_area_m2 = c->drag_area_m2;
    out->drag_n = c->drag_n;
    memcpy(out->link_points_mm, c->points_mm, sizeof out->link_points_mm);
}

/* Score candidate c completely; false when excluded. */
static bool score(uwmp_posture_ctx_t *ctx, const uwmp_posture_candidate_t *c, double *g2,
                  double *evaluation, double *clearance_mm, uwmp_posture_stats_t *stats)
{
    uwmp_fk_t fk;
    memcpy(fk.point_mm, c->points_mm, sizeof fk.point_mm);
    double cl[UWMP_ARM_LINKS];
    if (!g2_clearances(ctx, &fk, cl, stats)) {
        stats->contact++;
        return false;
    }
    *g2 = uwmp_posture_g2(cl);
    *evaluation = c->bound + ctx->settings->k[1] * *g2 / UWMP_LINK_INFLUENCE_MM;
    *clearance_mm = fmin(cl[0], ctx->ws->options.range_mm); /* "at least" beyond the range */
    for (int m = 1; m < UWMP_ARM_LINKS; m++)
        *clearance_mm = fmin(*clearance_mm, cl[m]);
    return true;
}

/* Insert (e, posture of c) into the sorted list out[0..*n) of at most max. */
static void keep_best(uwmp_posture_t *out, int32_t *n, int32_t max, const uwmp_posture_candidate_t *c,
                      double g2, double e, double clearance)
{
    int32_t at = *n < max ? *n : max;
    while (at > 0 && out[at - 1].evaluation > e)
        at--;
    if (at >= max)
        return;
    for (int32_t k = (*n < max ? *n : max - 1); k > at; k--)
        out[k] = out[k - 1];
    fill_posture(c, g2, e, clearance, &out[at]);
    if (*n < max)
        (*n)++;
}

int32_t uwmp_posture_rank(uwmp_posture_ctx_t *ctx, const uwmp_pose_t *tool_in_w,
                          const uwmp_posture_t *prev, const double tip_velocity_mps[3], double segment_s,
                          uwmp_posture_t *out, int32_t max, uwmp_posture_stats_t *stats)
{
    ctx->rank_calls++;
    ctx->num_candidates = 0;
    if (!ctx->candidate)
        return 0; /* no storage for the candidates given */
    uwmp_pose_t tool_in_b;
    uwmp_pose_mul(&ctx->w_in_base, tool_in_w, &tool_in_b);
    gather(ctx, &tool_in_b, prev, stats);
    bound_candidates(ctx, prev, tip_velocity_mps, segment_s);
    const double threshold = ctx->settings->evaluation_max > 0.0 ? ctx->settings->evaluation_max
                                                                 : INFINITY;
    int32_t n = 0;
    /* Branch and bound: each pass retires one candidate; stop when the
     * lowest bound left cannot beat the max-th best. */
    for (int32_t pass = 0; pass < ctx->num_candidates && max > 0; pass++) {
        if ((pass & 7) == 0 && out_of_time(ctx))
            break; /* the caller reports DEADLINE */
        const int32_t i = lowest_bound(ctx);
        const double worst = n == max ? out[n - 1].evaluation : INFINITY;
        if (i < 0 || ctx->candidate[i].bound >= worst)
            break;
        uwmp_posture_candidate_t *c = &ctx->candidate[i];
        c->done = true;
        double g2, e, clearance;
        if (!score(ctx, c, &g2, &e, &clearance, stats) || e >= worst)
            continue;
        if (e >= threshold) {
            stats->over_threshold++;
            continue;
        }
        if (prev && !uwmp_motion_clear(ctx, prev->joints_rad, c->joints_rad, stats)) {
            stats->motion_blocked++;
            continue;
        }
        keep_best(out, &n, max, c, g2, e, clearance);
    }
    for (int32_t k = 0; k < n; k++)
        complete_drag(ctx, prev, tip_velocity_mps, segment_s, &out[k]);
    return n;
}

bool uwmp_posture_select(uwmp_posture_ctx_t *ctx, const uwmp_pose_t *tool_in_w,
                         const uwmp_posture_t *prev, const double tip_velocity_mps[3], double segment_s,
                         uwmp_posture_t *out, uwmp_posture_stats_t *stats)
{
    return uwmp_posture_rank(ctx, tool_in_w, prev, tip_velocity_mps, segment_s, out, 1, stats) == 1;
}

bool uwmp_posture_describe(uwmp_posture_ctx_t *ctx, const double q[], const uwmp_posture_t *prev,
                           const double tip_velocity_mps[3], double segment_s, uwmp_posture_t *out,
                           uwmp_posture_stats_t *stats)
{
    uwmp_posture_candidate_t one; /* its own record: the candidate array is rank's alone */
    uwmp_posture_candidate_t *c = &one;
    memcpy(c->joints_rad, q, sizeof c->joints_rad);
    c->branch = uwmp_ik_branch_of(ctx->arm, q);
    c->g1_rad = prev ? uwmp_posture_g1(ctx, q, prev->joints_rad) : 0.0;
    c->done = false;
    uwmp_fk_t fk; /* q is any posture here: its link points from the FK */
    uwmp_arm_fk(ctx->arm, q, &ctx->base_in_w, &fk);
    memcpy(c->points_mm, fk.point_mm, sizeof c->points_mm);
    bound_candidate(ctx, c, prev, tip_velocity_mps, segment_s);
    double g2, e, clearance;
    if (!score(ctx, c, &g2, &e, &clearance, stats))
        return false;
    fill_posture(c, g2, e, clearance, out);
    complete_drag(ctx, prev, tip_velocity_mps, segment_s, out);
    return true;
}

bool uwmp_posture_evaluate(uwmp_posture_ctx_t *ctx, const double q[], uwmp_posture_t *out,
                           uwmp_posture_stats_t *stats)
{
    static const double still[3] = {0, 0, 0};
    return uwmp_posture_describe(ctx, q, NULL, still, 1.0, out, stats);
}

/* ---- node primitives for the chain search (chain.h) ---- */

double uwmp_posture_theta3(const uwmp_posture_ctx_t *ctx, int32_t k)
{
    uwmp_ik_theta3_t spare;
    return theta3_sample(ctx, k, &spare)->rad;
}

double uwmp_posture_theta3_reach(const uwmp_posture_ctx_t *ctx)
{
    const int r = ctx->arm->redundant_joint;
    return ctx->weight[r] > 0.0 ? ctx->settings->max_joint_step_rad / sqrt(ctx->weight[r]) : INFINITY;
}

int32_t uwmp_posture_solve_sample(uwmp_posture_ctx_t *ctx, const uwmp_pose_t *tool_in_b, int32_t k,
                                  uwmp_ik_result_t *ik)
{
    static const double zero[UWMP_MAX_JOINTS] = {0};
    uwmp_err_t err;
    const uwmp_ik_pose_t *pose = ik_pose_of(ctx, tool_in_b, &err);
    uwmp_ik_theta3_t spare;
    if (err != UWMP_OK ||
        uwmp_ik_solve_prepared(ctx->arm, pose, theta3_sample(ctx, k, &spare), zero, ik) != UWMP_OK)
        ik->count = 0;
    return ik->count;
}

/* The sample whose theta3 is theta3_rad (a solution's own joint 3), with
 * its sine and cosine: from the table when it is one of its values (it
 * always is for uwmp_posture_solve_sample's solutions), else computed. */
static void theta3_of(const uwmp_posture_ctx_t *ctx, double theta3_rad, uwmp_ik_theta3_t *out)
{
    const int r = ctx->arm->redundant_joint;
    const double lo = ctx->arm->lower_rad[r], hi = ctx->arm->upper_rad[r];
    const int32_t N = ctx->settings->theta3_samples;
    const double at = (theta3_rad - lo) / (hi - lo) * N; /* k + 1/2 */
    const int32_t k = at >= 0.0 && at < N ? (int32_t)at : -1;
    if (k >= 0 && N == ctx->num_theta3 && ctx->theta3[k].rad == theta3_rad)
        *out = ctx->theta3[k];
    else
        uwmp_ik_theta3(theta3_rad, out);
}

/* The link points (W) of posture q: from the one-branch IK of tool_in_b
 * when q is one of its solutions, else from the FK. */
static void node_points(uwmp_posture_ctx_t *ctx, const uwmp_pose_t *tool_in_b, const double q[],
                        uint32_t branch, double points_mm[UWMP_ARM_POINTS][3])
{
    if (tool_in_b) {
        static const double zero[UWMP_MAX_JOINTS] = {0};
        uwmp_err_t err;
        const uwmp_ik_pose_t *pose = ik_pose_of(ctx, tool_in_b, &err);
        uwmp_ik_theta3_t theta3;
        theta3_of(ctx, q[ctx->arm->redundant_joint], &theta3);
        uwmp_ik_result_t one;
        if (err == UWMP_OK &&
            uwmp_ik_solve_branch(ctx->arm, pose, &theta3, branch, zero, &one) == UWMP_OK &&
            one.count > 0) {
            uwmp_ik_link_points(ctx->arm, pose, &one, branch, &ctx->base_in_w, points_mm);
            return;
        }
    }
    uwmp_fk_t fk;
    uwmp_arm_fk(ctx->arm, q, &ctx->base_in_w, &fk);
    memcpy(points_mm, fk.point_mm, sizeof fk.point_mm);
}

bool uwmp_posture_node_score(uwmp_posture_ctx_t *ctx, const uwmp_pose_t *tool_in_b, const double q[],
                             uint32_t branch, const double tip_velocity_mps[3], double *terms,
                             uwmp_posture_stats_t *stats)
{
    const uwmp_settings_t *s = ctx->settings;
    uwmp_fk_t fk;
    node_points(ctx, tool_in_b, q, branch, fk.point_mm);
    double cl[UWMP_ARM_LINKS];
    if (!g2_clearances(ctx, &fk, cl, stats)) {
        stats->contact++;
        return false;
    }
    double g3, area, force;
    drag_terms(ctx, (const double(*)[3])fk.point_mm, NULL, tip_velocity_mps, 1.0, &g3, &area, &force);
    *terms = s->k[1] * uwmp_posture_g2(cl) / UWMP_LINK_INFLUENCE_MM + s->k[2] * g3 / g3_scale(ctx);
    return true;
}

bool uwmp_posture_node_valid(uwmp_posture_ctx_t *ctx, const uwmp_pose_t *tool_in_b, const double q[],
                             uint32_t branch, uwmp_posture_stats_t *stats)
{
    uwmp_fk_t fk;
    node_points(ctx, tool_in_b, q, branch, fk.point_mm);
    double cl[UWMP_ARM_LINKS];
    if (!link_clearances(ctx, &fk, 0.0, 0.0, 0.0, cl, stats)) {
        stats->contact++;
        return false;
    }
    return true;
}

bool uwmp_posture_reachable(const uwmp_posture_ctx_t *ctx, const uwmp_pose_t *tool_in_w,
                            uwmp_posture_stats_t *stats)
{
    static const double zero[UWMP_MAX_JOINTS] = {0};
    uwmp_pose_t tool_in_b;
    uwmp_pose_mul(&ctx->w_in_base, tool_in_w, &tool_in_b);
    uwmp_ik_pose_t pose;
    const uwmp_err_t err = uwmp_ik_prepare(ctx->arm, &tool_in_b, &pose); /* once for every sample */
    for (int32_t k = 0; k < ctx->settings->theta3_samples; k++) {
        if ((k & 31) == 31 && out_of_time(ctx))
            return true; /* not decided: the plan answers DEADLINE */
        uwmp_ik_result_t ik;
        stats->ik_calls++;
        uwmp_ik_theta3_t spare;
        if (err == UWMP_OK &&
            uwmp_ik_solve_prepared(ctx->arm, &pose, theta3_sample(ctx, k, &spare), zero, &ik) ==
                UWMP_OK &&
            ik.count > 0)
            return true;
    }
    return false;
}
