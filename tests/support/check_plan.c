/* The independent plan checker and the solvable-scene generator
 * (check_plan.h). Uses the arm model (FK, limits, radii, eq. 4 weights)
 * and the planner's public entry points to make references; never its
 * collision code. */
#include "support/check_plan.h"
#include "support/scene_build.h"

#include <math.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#define PI 3.14159265358979323846

/* ---- the generator's numbers ---- */

uint64_t chk_next(chk_rng_t *r)
{
    uint64_t z = (r->state += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
}

double chk_uniform(chk_rng_t *r, double lo, double hi)
{
    return lo + (hi - lo) * ((double)(chk_next(r) >> 11) * 0x1p-53);
}

int32_t chk_below(chk_rng_t *r, int32_t n)
{
    return (int32_t)(chk_next(r) % (uint64_t)n); /* bias < 2^-32 for these n: fine for tests */
}

/* ---- exact geometry ---- */

static double dot3(const double a[3], const double b[3])
{
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

static double clamp01(double x)
{
    return x < 0.0 ? 0.0 : (x > 1.0 ? 1.0 : x);
}

double chk_point_box_d2(const double p[3], const double lo[3], const double hi[3])
{
    double s = 0.0;
    for (int a = 0; a < 3; a++) {
        const double g = p[a] < lo[a] ? lo[a] - p[a] : (p[a] > hi[a] ? p[a] - hi[a] : 0.0);
        s += g * g;
    }
    return s;
}

/* Closest points of two segments (Ericson, Real-Time Collision Detection
 * 5.1.9), clamped to both; handles points and parallel segments. */
double chk_seg_seg_d2(const double p0[3], const double p1[3], const double q0[3], const double q1[3])
{
    double d1[3], d2[3], r[3];
    for (int k = 0; k < 3; k++) {
        d1[k] = p1[k] - p0[k];
        d2[k] = q1[k] - q0[k];
        r[k] = p0[k] - q0[k];
    }
    const double a = dot3(d1, d1), e = dot3(d2, d2), f = dot3(d2, r);
    double s, t;
    if (a <= 1e-300 && e <= 1e-300) {
        s = t = 0.0;
    } else if (a <= 1e-300) {
        s = 0.0;
        t = clamp01(f / e);
    } else {
        const double c = dot3(d1, r);
        if (e <= 1e-300) {
            t = 0.0;
            s = clamp01(-c / a);
        } else {
            const double b = dot3(d1, d2), denom = a * e - b * b;
            s = denom > 0.0 ? clamp01((b * f - c * e) / denom) : 0.0;
            t = (b * s + f) / e;
            if (t < 0.0) {
                t = 0.0;
                s = clamp01(-c / a);
            } else if (t > 1.0) {
                t = 1.0;
                s = clamp01((b - c) / a);
            }
        }
    }
    double g = 0.0;
    for (int k = 0; k < 3; k++) {
        const double x = (p0[k] + d1[k] * s) - (q0[k] + d2[k] * t);
        g += x * x;
    }
    return g;
}

/* Does the segment meet the closed box? (slabs) */
static bool seg_meets_box(const double p0[3], const double p1[3], const double lo[3], const double hi[3])
{
    double t0 = 0.0, t1 = 1.0;
    for (int a = 0; a < 3; a++) {
        const double d = p1[a] - p0[a];
        if (d == 0.0) {
            if (p0[a] < lo[a] || p0[a] > hi[a])
                return false;
            continue;
        }
        double ta = (lo[a] - p0[a]) / d, tb = (hi[a] - p0[a]) / d;
        if (ta > tb) {
            const double x = ta;
            ta = tb;
            tb = x;
        }
        t0 = ta > t0 ? ta : t0;
        t1 = tb < t1 ? tb : t1;
        if (t0 > t1)
            return false;
    }
    return true;
}

/* Disjoint convex sets: the closest pair has an end point of the segment,
 * or a point of a box edge (a closest box point inside a face with the
 * segment's point inside the segment means the segment runs parallel to
 * the face, and sliding along it reaches an end point or an edge at the
 * same distance). So: 0 if they meet, else the least of the two end points
 * against the box and the segment against the twelve edges. */
double chk_seg_box_d2(const double p0[3], const double p1[3], const double lo[3], const double hi[3])
{
    if (seg_meets_box(p0, p1, lo, hi))
        return 0.0;
    double best = chk_point_box_d2(p0, lo, hi);
    const double b1 = chk_point_box_d2(p1, lo, hi);
    best = b1 < best ? b1 : best;
    for (int a = 0; a < 3; a++) {
        const int u = (a + 1) % 3, v = (a + 2) % 3;
        for (int cu = 0; cu < 2; cu++)
            for (int cv = 0; cv < 2; cv++) {
                double e0[3], e1[3];
                e0[a] = lo[a];
                e1[a] = hi[a];
                e0[u] = e1[u] = cu ? hi[u] : lo[u];
                e0[v] = e1[v] = cv ? hi[v] : lo[v];
                const double d = chk_seg_seg_d2(p0, p1, e0, e1);
                best = d < best ? d : best;
            }
    }
    return best;
}

/* ---- the scene's obstacles ---- */

static void block_box(chk_block_t *b, double c)
{
    for (int a = 0; a < 3; a++) {
        b->lo[a] = b->ilo[a] * c;
        b->hi[a] = (b->ihi[a] + 1) * c;
    }
}

bool chk_obstacles(const uwmp_scene_t *s, chk_obstacles_t *o)
{
    const double c = s->cube_mm;
    o->cube_mm = c;
    o->n = 0;
    for (int32_t k = 0; k < s->num_boxes; k++) {
        chk_block_t b;
        bool empty = false;
        for (int a = 0; a < 3; a++) {
            const double lo = fmax(s->boxes[k].min_mm[a], s->bounds_min_mm[a]);
            const double hi = fmin(s->boxes[k].max_mm[a], s->bounds_max_mm[a]);
            if (!(lo < hi)) {
                empty = true; /* touching a face (or outside) marks nothing */
                break;
            }
            /* cube i spans [i c, (i+1) c): it overlaps (lo, hi) iff i c < hi and (i+1) c > lo */
            b.ilo[a] = (int32_t)floor(lo / c);
            b.ihi[a] = (int32_t)ceil(hi / c) - 1;
            if ((b.ilo[a] + 1) * c <= lo)
                b.ilo[a]++;
            if (b.ihi[a] * c >= hi)
                b.ihi[a]--;
        }
        if (empty)
            continue;
        if (o->n >= CHK_MAX_BLOCKS)
            return false;
        block_box(&b, c);
        o->block[o->n++] = b;
    }
    for (int32_t k = 0; k < s->num_cubes; k++) {
        if (o->n >= CHK_MAX_BLOCKS)
            return false;
        chk_block_t b;
        for (int a = 0; a < 3; a++)
            b.ilo[a] = b.ihi[a] = s->cubes[k][a];
        block_box(&b, c);
        o->block[o->n++] = b;
    }
    return true;
}

static bool in_block(const chk_block_t *b, const int32_t c[3])
{
    for (int a = 0; a < 3; a++)
        if (c[a] < b->ilo[a] || c[a] > b->ihi[a])
            return false;
    return true;
}

bool chk_is_obstacle(const chk_obstacles_t *o, const int32_t c[3])
{
    for (int32_t k = 0; k < o->n; k++)
        if (in_block(&o->block[k], c))
            return true;
    return false;
}

int64_t chk_obstacle_cubes(const chk_obstacles_t *o)
{
    int64_t n = 0;
    for (int32_t k = 0; k < o->n; k++) {
        const chk_block_t *b = &o->block[k];
        int32_t c[3];
        for (c[2] = b->ilo[2]; c[2] <= b->ihi[2]; c[2]++)
            for (c[1] = b->ilo[1]; c[1] <= b->ihi[1]; c[1]++)
                for (c[0] = b->ilo[0]; c[0] <= b->ihi[0]; c[0]++) {
                    bool seen = false;
                    for (int32_t e = 0; e < k && !seen; e++)
                        seen = in_block(&o->block[e], c);
                    n += !seen;
                }
    }
    return n;
}

double chk_segment_distance(const chk_obstacles_t *o, const double p0[3], const double p1[3])
{
    double best = INFINITY;
    for (int32_t k = 0; k < o->n; k++) {
        const chk_block_t *b = &o->block[k];
        /* axis gaps of the segment's box: a lower bound, to skip far blocks */
        double g2 = 0.0;
        for (int a = 0; a < 3; a++) {
            const double lo = fmin(p0[a], p1[a]), hi = fmax(p0[a], p1[a]);
            const double g = b->lo[a] > hi ? b->lo[a] - hi : (lo > b->hi[a] ? lo - b->hi[a] : 0.0);
            g2 += g * g;
        }
        if (g2 >= best)
            continue;
        const double d2 = chk_seg_box_d2(p0, p1, b->lo, b->hi);
        best = d2 < best ? d2 : best;
    }
    return o->n ? sqrt(best) : CHK_NO_OBSTACLE;
}

double chk_segment_distance_per_cube(const chk_obstacles_t *o, const double p0[3], const double p1[3])
{
    const double c = o->cube_mm;
    double smin[3], smax[3];
    for (int a = 0; a < 3; a++) {
        smin[a] = fmin(p0[a], p1[a]);
        smax[a] = fmax(p0[a], p1[a]);
    }
    double best = INFINITY;
    for (int32_t k = 0; k < o->n; k++) {
        const chk_block_t *b = &o->block[k];
        int32_t i[3];
        for (i[2] = b->ilo[2]; i[2] <= b->ihi[2]; i[2]++) {
            const double lz = i[2] * c, hz = lz + c;
            const double gz = lz > smax[2] ? lz - smax[2] : (smin[2] > hz ? smin[2] - hz : 0.0);
            if (gz * gz >= best)
                continue;
            for (i[1] = b->ilo[1]; i[1] <= b->ihi[1]; i[1]++) {
                const double ly = i[1] * c, hy = ly + c;
                const double gy = ly > smax[1] ? ly - smax[1] : (smin[1] > hy ? smin[1] - hy : 0.0);
                if (gz * gz + gy * gy >= best)
                    continue;
                for (i[0] = b->ilo[0]; i[0] <= b->ihi[0]; i[0]++) {
                    const double lo[3] = {i[0] * c, ly, lz}, hi[3] = {i[0] * c + c, hy, hz};
                    const double gx = lo[0] > smax[0] ? lo[0] - smax[0]
                                                      : (smin[0] > hi[0] ? smin[0] - hi[0] : 0.0);
                    if (gz * gz + gy * gy + gx * gx >= best)
                        continue;
                    const double d2 = chk_seg_box_d2(p0, p1, lo, hi);
                    best = d2 < best ? d2 : best;
                }
            }
        }
    }
    return o->n ? sqrt(best) : CHK_NO_OBSTACLE;
}

/* ---- the arm ---- */

void chk_model_init(chk_model_t *m, const uwmp_arm_t *arm, const uwmp_scene_t *scene,
                    const chk_obstacles_t *obs)
{
    m->arm = arm;
    m->obs = obs;
    uwmp_pose_from_xyz_rpy(&m->base_in_w, scene->base_pose, scene->base_pose + 3);
    uwmp_joint_weights(arm, m->weight);
    const int n = arm->num_joints;
    const double tool = sqrt(dot3(arm->tool.t_mm, arm->tool.t_mm));
    for (int j = 0; j < UWMP_MAX_JOINTS; j++) {
        m->reach_mm[j] = 0.0;
        if (j >= n)
            continue;
        /* joint j turns about frame j's z axis, through frame j's origin */
        for (int k = 0; k < UWMP_ARM_POINTS; k++) {
            const int f = arm->point_frame[k];
            if (f <= j)
                continue; /* on the fixed side (or on the axis) */
            double len = 0.0;
            for (int r = j; r < f && r < n; r++)
                len += sqrt(arm->dh[r].a_mm * arm->dh[r].a_mm + arm->dh[r].d_mm * arm->dh[r].d_mm);
            if (f == n + 1)
                len += tool;
            m->reach_mm[j] = fmax(m->reach_mm[j], len);
        }
    }
}

void chk_points(const chk_model_t *m, const double q[], double pts[UWMP_ARM_POINTS][3])
{
    uwmp_fk_t fk;
    uwmp_arm_fk(m->arm, q, &m->base_in_w, &fk);
    memcpy(pts, fk.point_mm, sizeof fk.point_mm);
}

static double points_clearance(const chk_model_t *m, double pts[UWMP_ARM_POINTS][3], bool per_cube,
                               double per_link[UWMP_ARM_LINKS])
{
    double worst = INFINITY;
    for (int l = 0; l < UWMP_ARM_LINKS; l++) {
        const double d = per_cube ? chk_segment_distance_per_cube(m->obs, pts[l], pts[l + 1])
                                  : chk_segment_distance(m->obs, pts[l], pts[l + 1]);
        const double c = d >= CHK_NO_OBSTACLE ? CHK_NO_OBSTACLE : d - m->arm->link_radius_mm[l];
        if (per_link)
            per_link[l] = c;
        worst = c < worst ? c : worst;
    }
    return worst;
}

double chk_arm_clearance(const chk_model_t *m, const double q[], bool per_cube,
                         double per_link[UWMP_ARM_LINKS])
{
    double pts[UWMP_ARM_POINTS][3];
    chk_points(m, q, pts);
    return points_clearance(m, pts, per_cube, per_link);
}

double chk_g1(const chk_model_t *m, const double q[], const double prev[])
{
    double s = 0.0;
    for (int j = 0; j < m->arm->num_joints; j++)
        s += m->weight[j] * (q[j] - prev[j]) * (q[j] - prev[j]);
    return sqrt(s);
}

double chk_motion_bound_mm(const chk_model_t *m, const double q0[], const double q1[])
{
    double s = 0.0;
    for (int j = 0; j < m->arm->num_joints; j++)
        s += fabs(q1[j] - q0[j]) * m->reach_mm[j];
    return s;
}

double chk_motion_clearance(const chk_model_t *m, const double q0[], const double q1[], double step_mm,
                            int64_t *samples, double *at)
{
    const double bound = chk_motion_bound_mm(m, q0, q1);
    const double nd = ceil(bound / step_mm);
    const int64_t n = nd < 1.0 ? 1 : (int64_t)nd;
    double worst = INFINITY, where = 0.0;
    for (int64_t i = 0; i <= n; i++) {
        const double s = (double)i / (double)n;
        double q[UWMP_MAX_JOINTS] = {0};
        for (int j = 0; j < m->arm->num_joints; j++)
            q[j] = q0[j] + (q1[j] - q0[j]) * s;
        const double c = chk_arm_clearance(m, q, false, NULL);
        if (c < worst) {
            worst = c;
            where = s;
        }
    }
    if (samples)
        *samples += n + 1;
    if (at)
        *at = where;
    return worst;
}

/* ---- the checker ---- */

const char *const chk_prop_name[CHK_NUM_PROPS] = {
    [CHK_FINITE] = "finite numbers",
    [CHK_COUNT] = "waypoint count and planes",
    [CHK_LIMITS] = "joint limits",
    [CHK_STEP] = "g1 <= max_joint_step_rad",
    [CHK_ENDS] = "first/last tip on start/goal (1 mm)",
    [CHK_CENTRES] = "tips at cube centres, tip_mm and link points = FK",
    [CHK_POSE] = "tool rotation = requested rpy",
    [CHK_WAYPOINT_CLEAR] = "waypoint link clearance >= link_clearance_min_mm",
    [CHK_MOTION_CLEAR] = "motion link clearance >= link_clearance_min_mm - 0.5",
    [CHK_REPORTED] = "reported clearance_mm = exact (0.1 mm)",
    [CHK_TIP_PATH] = "tip path segments >= clearance_min_mm",
    [CHK_FALLBACKS] = "fallbacks within max_fallbacks per attempt",
    [CHK_ORACLE] = "checker self-check: blocks = cube by cube",
};

void chk_options_default(chk_options_t *o)
{
    o->step_mm = 0.5;
    o->reported_tol_mm = 0.1;
    o->reported_below_mm = UWMP_DEFAULT_RANGE_MM;
    o->per_cube = true;
    o->check_reported = true;
}

void chk_report_init(chk_report_t *r)
{
    memset(r, 0, sizeof *r);
    r->min_waypoint_clearance_mm = INFINITY;
    r->min_motion_clearance_mm = INFINITY;
}

#if defined(__GNUC__)
__attribute__((format(printf, 5, 6)))
#endif
static void
violate(chk_report_t *r, int prop, double excess, int64_t *count, const char *fmt, ...)
{
    if (r->violations[prop] == 0) {
        va_list ap;
        va_start(ap, fmt);
        vsnprintf(r->first[prop], sizeof r->first[prop], fmt, ap);
        va_end(ap);
    }
    r->violations[prop]++;
    (*count)++;
    if (excess > r->worst[prop])
        r->worst[prop] = excess;
}

static void rotation_of_rpy(const double rpy[3], double r[9])
{
    uwmp_pose_t p;
    const double zero[3] = {0, 0, 0};
    uwmp_pose_from_xyz_rpy(&p, zero, rpy);
    memcpy(r, p.r, sizeof p.r);
}

static double rot_diff(const double a[9], const double b[9])
{
    double s = 0.0;
    for (int k = 0; k < 9; k++)
        s += (a[k] - b[k]) * (a[k] - b[k]);
    return sqrt(s);
}

static double dist3(const double a[3], const double b[3])
{
    double s = 0.0;
    for (int k = 0; k < 3; k++)
        s += (a[k] - b[k]) * (a[k] - b[k]);
    return sqrt(s);
}

int64_t chk_trajectory(const chk_model_t *m, const chk_options_t *opt, const uwmp_request_t *req,
                       const uwmp_trajectory_t *t, const char *tag, chk_report_t *rep)
{
    int64_t bad = 0;
    const uwmp_settings_t *s = &req->settings;
    const double c = m->obs->cube_mm;
    const int nj = m->arm->num_joints;
    const int32_t n = t->num_waypoints;
    rep->trajectories++;

    /* The planes: one waypoint per plane along the sweep axis. */
    int32_t sc[3], gc[3];
    for (int a = 0; a < 3; a++) {
        sc[a] = (int32_t)floor(req->start_mm[a] / c);
        gc[a] = (int32_t)floor(req->goal_mm[a] / c);
    }
    if (t->axis < 0 || t->axis > 2 || n < 1 || n > UWMP_MAX_PLANES) {
        violate(rep, CHK_COUNT, 1, &bad, "%s: axis %d, %d waypoints", tag, t->axis, (int)n);
        return bad;
    }
    const int ax = t->axis;
    const int32_t span = gc[ax] - sc[ax];
    const int32_t expect = span ? abs(span) + 1 : (memcmp(sc, gc, sizeof sc) ? 2 : 1);
    if (n != expect)
        violate(rep, CHK_COUNT, fabs((double)(n - expect)), &bad,
                "%s: %d waypoints, expected %d (axis %c)", tag, (int)n, (int)expect, "xyz"[ax]);
    if (memcmp(t->waypoint[0].cube, sc, sizeof sc) || memcmp(t->waypoint[n - 1].cube, gc, sizeof gc))
        violate(rep, CHK_COUNT, 1, &bad,
                "%s: first/last cube (%d %d %d)/(%d %d %d) are not start/goal's", tag,
                t->waypoint[0].cube[0], t->waypoint[0].cube[1], t->waypoint[0].cube[2],
                t->waypoint[n - 1].cube[0], t->waypoint[n - 1].cube[1], t->waypoint[n - 1].cube[2]);
    if (span)
        for (int32_t i = 0; i < n; i++)
            if (t->waypoint[i].cube[ax] != sc[ax] + i * (span > 0 ? 1 : -1)) {
                violate(rep, CHK_COUNT, 1, &bad, "%s: waypoint %d in plane %d, expected %d", tag, (int)i,
                        t->waypoint[i].cube[ax], sc[ax] + i * (span > 0 ? 1 : -1));
                break;
            }

    /* Fallbacks: max_fallbacks per attempt (README: "per start posture");
     * an attempt may run twice (straight f1, then the guide). */
    const int64_t attempts = 2 * ((int64_t)t->start_retries + 1);
    if (t->fallbacks < 0 || t->fallbacks > (int64_t)s->max_fallbacks * attempts)
        violate(rep, CHK_FALLBACKS, t->fallbacks, &bad,
                "%s: %d fallbacks, max_fallbacks %d, %d start retries", tag, (int)t->fallbacks,
                (int)s->max_fallbacks, (int)t->start_retries);

    double want_r[9];
    rotation_of_rpy(req->start_rpy, want_r); /* the generated requests keep one tool rotation */
    const bool constant_rpy = !memcmp(req->start_rpy, req->goal_rpy, sizeof req->start_rpy);
    const double margin = s->link_clearance_min_mm;

    for (int32_t i = 0; i < n; i++) {
        const uwmp_waypoint_t *w = &t->waypoint[i];
        rep->waypoints++;
        bool finite = isfinite(w->clearance_mm) && isfinite(w->evaluation);
        for (int j = 0; j < nj; j++)
            finite = finite && isfinite(w->joints_rad[j]);
        for (int a = 0; a < 3; a++)
            finite = finite && isfinite(w->tip_mm[a]) && isfinite(w->rpy[a]);
        if (!finite) {
            violate(rep, CHK_FINITE, 1, &bad, "%s: waypoint %d has a non-finite number", tag, (int)i);
            continue;
        }
        for (int j = 0; j < nj; j++) {
            const double lo = m->arm->lower_rad[j], hi = m->arm->upper_rad[j], q = w->joints_rad[j];
            if (q < lo - 1e-12 || q > hi + 1e-12)
                violate(rep, CHK_LIMITS, fmax(lo - q, q - hi), &bad,
                        "%s: waypoint %d joint %d = %.9f outside [%.6f, %.6f]", tag, (int)i, j + 1, q,
                        lo, hi);
        }
        uwmp_fk_t fk;
        uwmp_arm_fk(m->arm, w->joints_rad, &m->base_in_w, &fk);
        const double *tip = fk.point_mm[UWMP_ARM_POINTS - 1];
        const double tip_err = dist3(tip, w->tip_mm);
        double pts_err = 0.0;
        for (int k = 0; k < UWMP_ARM_POINTS; k++)
            pts_err = fmax(pts_err, dist3(fk.point_mm[k], w->link_points_mm[k]));
        if (tip_err > 1e-6 || pts_err > 1e-6)
            violate(rep, CHK_CENTRES, fmax(tip_err, pts_err), &bad,
                    "%s: waypoint %d: FK tip %.6f mm from tip_mm, link points %.6f mm from FK's", tag,
                    (int)i, tip_err, pts_err);
        if (i == 0 || i == n - 1) {
            const double *end = i == 0 ? req->start_mm : req->goal_mm;
            const double e = dist3(tip, end);
            if (e > 1.0)
                violate(rep, CHK_ENDS, e, &bad, "%s: waypoint %d tip %.3f mm from the %s", tag, (int)i,
                        e, i == 0 ? "start" : "goal");
        }
        if (i > 0 && i < n - 1) {
            double centre[3];
            for (int a = 0; a < 3; a++)
                centre[a] = (w->cube[a] + 0.5) * c;
            const double e = dist3(tip, centre);
            if (e > 1e-6)
                violate(rep, CHK_CENTRES, e, &bad, "%s: waypoint %d tip %.6f mm from its cube's centre",
                        tag, (int)i, e);
        }
        if (constant_rpy) {
            const double *tool_r = fk.frame[fk.num_frames - 1].r;
            double wr[9];
            rotation_of_rpy(w->rpy, wr);
            const double e1 = rot_diff(tool_r, want_r), e2 = rot_diff(wr, want_r);
            if (e1 > 1e-6 || e2 > 1e-6)
                violate(rep, CHK_POSE, fmax(e1, e2), &bad,
                        "%s: waypoint %d: tool rotation off the request by %.3g, its rpy by %.3g "
                        "(Frobenius)",
                        tag, (int)i, e1, e2);
        }

        /* Link clearance at the waypoint: exact, and cube by cube. */
        double per_link[UWMP_ARM_LINKS];
        const double cl = points_clearance(m, fk.point_mm, false, per_link);
        if (opt->per_cube) {
            const double cc = points_clearance(m, fk.point_mm, true, NULL);
            if (!(fabs(cc - cl) <= 1e-9 * fmax(1.0, fabs(cl))))
                violate(rep, CHK_ORACLE, fabs(cc - cl), &bad,
                        "%s: waypoint %d: blocks say %.12f mm, cubes %.12f mm", tag, (int)i, cl, cc);
        }
        rep->min_waypoint_clearance_mm = fmin(rep->min_waypoint_clearance_mm, cl);
        if (cl < margin - 1e-6)
            violate(rep, CHK_WAYPOINT_CLEAR, margin - cl, &bad,
                    "%s: waypoint %d: link clearance %.4f mm < link_clearance_min_mm %.1f (links %.2f "
                    "%.2f %.2f %.2f)",
                    tag, (int)i, cl, margin, per_link[0], per_link[1], per_link[2], per_link[3]);
        if (opt->check_reported && cl < CHK_NO_OBSTACLE) {
            const double r = w->clearance_mm;
            const bool off = cl < opt->reported_below_mm ? fabs(r - cl) > opt->reported_tol_mm
                                                         : r > cl + opt->reported_tol_mm;
            if (off) {
                violate(rep, CHK_REPORTED, fabs(r - cl), &bad,
                        "%s: waypoint %d reports clearance_mm %.4f, exact %.4f", tag, (int)i, r, cl);
                if (cl < UWMP_LINK_INFLUENCE_MM)
                    rep->reported_off_below_100++;
                else
                    rep->reported_off_100_200++;
            }
        }
        if (i == 0)
            continue;

        const uwmp_waypoint_t *p = &t->waypoint[i - 1];
        const double g1 = chk_g1(m, w->joints_rad, p->joints_rad);
        if (g1 > s->max_joint_step_rad + 1e-9)
            violate(rep, CHK_STEP, g1 - s->max_joint_step_rad, &bad, "%s: step %d -> %d: g1 %.9f > %.9f",
                    tag, (int)i - 1, (int)i, g1, s->max_joint_step_rad);
        double at = 0.0;
        const double mc = chk_motion_clearance(m, p->joints_rad, w->joints_rad, opt->step_mm,
                                               &rep->motion_samples, &at);
        rep->min_motion_clearance_mm = fmin(rep->min_motion_clearance_mm, mc);
        if (mc < margin - opt->step_mm)
            violate(rep, CHK_MOTION_CLEAR, margin - mc, &bad,
                    "%s: motion %d -> %d: link clearance %.4f mm at s = %.4f < %.1f - %.1f", tag,
                    (int)i - 1, (int)i, mc, at, margin, opt->step_mm);
        double a[3], b[3];
        for (int k = 0; k < 3; k++) {
            a[k] = (p->cube[k] + 0.5) * c;
            b[k] = (w->cube[k] + 0.5) * c;
        }
        const double td = chk_segment_distance(m->obs, a, b);
        if (td < s->clearance_min_mm - 1e-6)
            violate(rep, CHK_TIP_PATH, s->clearance_min_mm - td, &bad,
                    "%s: tip segment %d -> %d: %.4f mm from an obstacle < clearance_min_mm %.1f", tag,
                    (int)i - 1, (int)i, td, s->clearance_min_mm);
    }
    return bad;
}

int64_t chk_report_total(const chk_report_t *r)
{
    int64_t n = 0;
    for (int k = 0; k < CHK_NUM_PROPS; k++)
        n += r->violations[k];
    return n;
}

void chk_report_print(const chk_report_t *r, FILE *out)
{
    fprintf(out,
            "  checked %lld trajectories, %lld waypoints, %lld motion samples; least clearance %.3f mm "
            "at a "
            "waypoint, %.3f mm sampled along a motion\n",
            (long long)r->trajectories, (long long)r->waypoints, (long long)r->motion_samples,
            r->min_waypoint_clearance_mm, r->min_motion_clearance_mm);
    if (!chk_report_total(r)) {
        fprintf(out, "  no violations\n");
        return;
    }
    for (int k = 0; k < CHK_NUM_PROPS; k++) {
        if (!r->violations[k])
            continue;
        fprintf(out, "  VIOLATED %-52s %6lld times, worst excess %.4g; first: %s\n", chk_prop_name[k],
                (long long)r->violations[k], r->worst[k], r->first[k]);
        if (k == CHK_REPORTED)
            fprintf(out,
                    "    (of them %lld with the exact clearance below 100 mm, %lld at 100-200 mm)\n",
                    (long long)r->reported_off_below_100, (long long)r->reported_off_100_200);
    }
}

/* ---- solvable scenes ---- */

const char *const chk_family_name[3] = {"sparse", "clutter", "wall"};

#define REF_MAX_CAPS 131072
#define REF_STEP_MM 5.0 /* reference motions sampled this finely */

typedef struct {
    double p0[3], p1[3], r;
    double lo[3], hi[3]; /* its box, grown by r */
} ref_cap_t;

static ref_cap_t ref_caps[REF_MAX_CAPS];
static int32_t ref_num_caps;
static chk_obstacles_t gen_one; /* one box at a time */
static chk_obstacles_t gen_empty;

static void add_ref_posture(const chk_model_t *m, const double q[])
{
    double pts[UWMP_ARM_POINTS][3];
    chk_points(m, q, pts);
    for (int l = 0; l < UWMP_ARM_LINKS && ref_num_caps < REF_MAX_CAPS; l++) {
        ref_cap_t *c = &ref_caps[ref_num_caps++];
        memcpy(c->p0, pts[l], sizeof c->p0);
        memcpy(c->p1, pts[l + 1], sizeof c->p1);
        c->r = m->arm->link_radius_mm[l];
        for (int a = 0; a < 3; a++) {
            c->lo[a] = fmin(c->p0[a], c->p1[a]) - c->r;
            c->hi[a] = fmax(c->p0[a], c->p1[a]) + c->r;
        }
    }
}

static void reference_capsules(const chk_model_t *m, const uwmp_trajectory_t *t)
{
    ref_num_caps = 0;
    const int nj = m->arm->num_joints;
    for (int32_t i = 0; i < t->num_waypoints; i++) {
        add_ref_posture(m, t->waypoint[i].joints_rad);
        if (i == 0)
            continue;
        const double *q0 = t->waypoint[i - 1].joints_rad, *q1 = t->waypoint[i].joints_rad;
        const int64_t k = (int64_t)ceil(chk_motion_bound_mm(m, q0, q1) / REF_STEP_MM);
        for (int64_t s = 1; s < k; s++) {
            double q[UWMP_MAX_JOINTS] = {0};
            for (int j = 0; j < nj; j++)
                q[j] = q0[j] + (q1[j] - q0[j]) * (double)s / (double)k;
            add_ref_posture(m, q);
        }
    }
}

/* Is the box clear of the reference by margin (capsules), of its tip path
 * by tip_mm, and 80 mm from start and goal? (The box as the block of cubes
 * it marks.) */
static bool box_clear(const uwmp_scene_t *scene, const uwmp_box_t *box, const uwmp_trajectory_t *t,
                      const uwmp_request_t *req, double margin)
{
    static uwmp_scene_t one; /* the box alone, in the scene's grid */
    one.cube_mm = scene->cube_mm;
    memcpy(one.bounds_min_mm, scene->bounds_min_mm, sizeof one.bounds_min_mm);
    memcpy(one.bounds_max_mm, scene->bounds_max_mm, sizeof one.bounds_max_mm);
    one.boxes[0] = *box;
    one.num_boxes = 1;
    one.num_cubes = 0;
    chk_obstacles(&one, &gen_one);
    if (gen_one.n == 0)
        return false; /* marks nothing */
    const chk_block_t *b = &gen_one.block[0];
    const double need = margin + REF_STEP_MM / 2;
    for (int32_t k = 0; k < ref_num_caps; k++) {
        const ref_cap_t *c = &ref_caps[k];
        bool near = true;
        for (int a = 0; a < 3 && near; a++)
            near = b->lo[a] < c->hi[a] + need && b->hi[a] > c->lo[a] - need;
        if (near && sqrt(chk_seg_box_d2(c->p0, c->p1, b->lo, b->hi)) - c->r < need)
            return false;
    }
    const double cm = scene->cube_mm, tip = req->settings.clearance_min_mm + 10.0;
    for (int32_t i = 1; i < t->num_waypoints; i++) {
        double a[3], e[3];
        for (int k = 0; k < 3; k++) {
            a[k] = (t->waypoint[i - 1].cube[k] + 0.5) * cm;
            e[k] = (t->waypoint[i].cube[k] + 0.5) * cm;
        }
        if (sqrt(chk_seg_box_d2(a, e, b->lo, b->hi)) < tip)
            return false;
    }
    return sqrt(chk_point_box_d2(req->start_mm, b->lo, b->hi)) > 80.0 &&
           sqrt(chk_point_box_d2(req->goal_mm, b->lo, b->hi)) > 80.0;
}

static void random_end(chk_rng_t *r, const double lo[3], const double hi[3], double cube_mm,
                       double out[3])
{
    for (int a = 0; a < 3; a++)
        out[a] = (floor(chk_uniform(r, lo[a], hi[a]) / cube_mm) + 0.5) * cube_mm; /* a cube centre */
}

static uwmp_box_t corridor_box(chk_rng_t *r, const uwmp_request_t *req, double size_lo, double size_hi,
                               double spread)
{
    const double t = chk_uniform(r, 0.15, 0.85);
    uwmp_box_t b;
    for (int a = 0; a < 3; a++) {
        const double c = req->start_mm[a] + (req->goal_mm[a] - req->start_mm[a]) * t +
                         chk_uniform(r, -spread, spread);
        const double h = chk_uniform(r, size_lo, size_hi) / 2;
        b.min_mm[a] = c - h;
        b.max_mm[a] = c + h;
    }
    return b;
}

/* A cube-shaped box 20-80 mm against a random reference capsule: along a
 * random axis direction from a random point of its segment, its near face
 * r + margin + 3..13 mm away. */
static uwmp_box_t hugging_box(chk_rng_t *r, double margin)
{
    const ref_cap_t *c = &ref_caps[chk_below(r, ref_num_caps)];
    const double t = chk_uniform(r, 0.0, 1.0), side = chk_uniform(r, 20, 80);
    const int axis = chk_below(r, 3), sign = chk_below(r, 2) ? 1 : -1;
    const double gap = c->r + margin + chk_uniform(r, 3.0, 13.0) + side / 2;
    uwmp_box_t b;
    for (int a = 0; a < 3; a++) {
        double x = c->p0[a] + (c->p1[a] - c->p0[a]) * t;
        if (a == axis)
            x += sign * gap;
        b.min_mm[a] = x - side / 2;
        b.max_mm[a] = x + side / 2;
    }
    return b;
}

bool chk_generate(uwmp_planner_t *pl, const uwmp_clock_t *clock, uint64_t seed, int32_t index,
                  chk_family_t f, double margin_mm, bool hug, int64_t deadline_us, uwmp_scene_t *scene,
                  uwmp_request_t *req, uwmp_trajectory_t *reference, chk_gen_info_t *info)
{
    chk_rng_t rng = {seed * 0x2545F4914F6CDD1Dull + (uint64_t)index * 0x9E3779B97F4A7C15ull +
                     (uint64_t)f};
    memset(info, 0, sizeof *info);
    info->family = f;
    uwmp_scene_default(scene);
    scene->cube_mm = 10.0;
    const double bmin[3] = {-1000, -1000, -200}, bmax[3] = {1000, 1000, 1200};
    memcpy(scene->bounds_min_mm, bmin, sizeof bmin);
    memcpy(scene->bounds_max_mm, bmax, sizeof bmax);
    chk_model_t m;
    gen_empty.n = 0;
    gen_empty.cube_mm = scene->cube_mm;
    chk_model_init(&m, &pl->arm, scene, &gen_empty);
    static const double s_lo[3] = {250, -350, 350}, s_hi[3] = {500, -250, 650};
    static const double g_lo[3] = {150, -850, 100}, g_hi[3] = {450, -750, 400};
    static const double margins[3] = {0.0, 5.0, 10.0};
    for (int tries = 0; tries < 30; tries++) {
        info->reference_tries = tries + 1;
        uwmp_request_default(req);
        random_end(&rng, s_lo, s_hi, scene->cube_mm, req->start_mm);
        random_end(&rng, g_lo, g_hi, scene->cube_mm, req->goal_mm);
        const double down[3] = {0.0, PI, 0.0};
        memcpy(req->start_rpy, down, sizeof down);
        memcpy(req->goal_rpy, down, sizeof down);
        req->seed = chk_next(&rng);
        req->deadline_us = deadline_us;
        req->settings.theta3_samples = 12 + chk_below(&rng, 61);
        req->settings.max_joint_step_rad = chk_uniform(&rng, 0.35, 0.8);
        req->settings.link_clearance_min_mm = margins[chk_below(&rng, 3)];
        /* the reference: the same request without obstacles */
        scene->num_boxes = scene->num_cubes = 0;
        uwmp_fault_t fault;
        if (uwmp_planner_set_scene(pl, scene, &fault) != UWMP_OK)
            return false;
        if (uwmp_planner_plan(pl, req, clock) != UWMP_STATUS_OK)
            continue;
        const uwmp_trajectory_t *t = &pl->traj;
        if (reference) {
            memcpy(reference, t, offsetof(uwmp_trajectory_t, waypoint));
            memcpy(reference->waypoint, t->waypoint, (size_t)t->num_waypoints * sizeof t->waypoint[0]);
        }
        reference_capsules(&m, t);
        int32_t want = 0, attempts = 0;
        if (f == CHK_SPARSE || f == CHK_CLUTTER) {
            want = f == CHK_SPARSE ? 1 + chk_below(&rng, 4) : 2 + chk_below(&rng, 3);
            const double lo = f == CHK_SPARSE ? 30 : 10, hi = f == CHK_SPARSE ? 120 : 40;
            const double spread = f == CHK_SPARSE ? 120 : 60;
            for (attempts = 0; attempts < want * 60 && scene->num_boxes < want; attempts++) {
                const uwmp_box_t b = hug && chk_below(&rng, 2) ? hugging_box(&rng, margin_mm)
                                                               : corridor_box(&rng, req, lo, hi, spread);
                if (box_clear(scene, &b, t, req, margin_mm))
                    scene->boxes[scene->num_boxes++] = b;
                else
                    info->boxes_rejected++;
            }
        } else {
            /* A plate across the X-Z plane at y0 (20 mm thick), its window
             * cut where the reference arm crosses it. */
            const double y0 = chk_uniform(&rng, -650, -450), y1 = y0 + 20.0;
            const double g = margin_mm + REF_STEP_MM + 10.0;
            double wx0 = INFINITY, wx1 = -INFINITY, wz0 = INFINITY, wz1 = -INFINITY;
            for (int32_t k = 0; k < ref_num_caps; k++) {
                const ref_cap_t *c = &ref_caps[k];
                if (c->hi[1] + g < y0 || c->lo[1] - g > y1)
                    continue;
                /* the part of the segment within the slab grown by r + g */
                double ta = 0.0, tb = 1.0;
                const double dy = c->p1[1] - c->p0[1];
                const double ylo = y0 - c->r - g, yhi = y1 + c->r + g;
                if (dy != 0.0) {
                    double u = (ylo - c->p0[1]) / dy, v = (yhi - c->p0[1]) / dy;
                    if (u > v) {
                        const double x = u;
                        u = v;
                        v = x;
                    }
                    ta = fmax(ta, u);
                    tb = fmin(tb, v);
                } else if (c->p0[1] < ylo || c->p0[1] > yhi) {
                    continue;
                }
                if (ta > tb)
                    continue;
                for (int e = 0; e < 2; e++) {
                    const double s = e ? tb : ta;
                    const double x = c->p0[0] + (c->p1[0] - c->p0[0]) * s,
                                 z = c->p0[2] + (c->p1[2] - c->p0[2]) * s;
                    wx0 = fmin(wx0, x - c->r - g);
                    wx1 = fmax(wx1, x + c->r + g);
                    wz0 = fmin(wz0, z - c->r - g);
                    wz1 = fmax(wz1, z + c->r + g);
                }
            }
            if (!(wx0 < wx1))
                continue;
            const double x0 = fmin(wx0 - chk_uniform(&rng, 100, 500), -200),
                         x1 = fmax(wx1 + chk_uniform(&rng, 100, 400), 800);
            const double z0 = -200, z1 = fmax(wz1 + chk_uniform(&rng, 100, 300), 900);
            uwmp_box_t wall[4];
            test_set_box(&wall[0], x0, y0, z0, wx0, y1, z1);
            test_set_box(&wall[1], wx1, y0, z0, x1, y1, z1);
            test_set_box(&wall[2], wx0, y0, z0, wx1, y1, wz0);
            test_set_box(&wall[3], wx0, y0, wz1, wx1, y1, z1);
            want = 4;
            for (int k = 0; k < 4; k++) {
                bool ok = true;
                for (int a = 0; a < 3; a++)
                    ok = ok && wall[k].min_mm[a] < wall[k].max_mm[a];
                if (ok && box_clear(scene, &wall[k], t, req, margin_mm))
                    scene->boxes[scene->num_boxes++] = wall[k];
                else
                    info->boxes_rejected++;
            }
        }
        if (scene->num_boxes == 0)
            continue;
        /* what the reference keeps in the final scene, sampled */
        static chk_obstacles_t obs;
        chk_obstacles(scene, &obs);
        chk_model_t mf;
        chk_model_init(&mf, &pl->arm, scene, &obs);
        double worst = INFINITY;
        for (int32_t i = 1; i < t->num_waypoints; i++)
            worst = fmin(worst,
                         chk_motion_clearance(&mf, t->waypoint[i - 1].joints_rad,
                                              t->waypoint[i].joints_rad, REF_STEP_MM, NULL, NULL));
        info->reference_clearance_mm = worst;
        return true;
    }
    return false;
}

/* ---- fake clocks ---- */

static int64_t fake_now(void *ctx)
{
    chk_fake_clock_t *f = ctx;
    f->calls++;
    int64_t v = (f->calls - 1) * f->step_ns;
    if (f->jump_at > 0 && f->calls >= f->jump_at)
        v = f->jump_ns +
            (f->calls - f->jump_at) * (f->after_jump_step_ns ? f->after_jump_step_ns : f->step_ns);
    const int64_t work = chk_work_ns();
    if (f->calls > 1 && work - f->work_last_ns > f->work_max_gap_ns)
        f->work_max_gap_ns = work - f->work_last_ns;
    f->work_last_ns = work;
    f->t_ns = v;
    if (f->calls == 1 && f->budget_ns > 0)
        f->late_ns = v + f->budget_ns;
    if (f->late_ns && v >= f->late_ns && !f->first_late_call) {
        f->first_late_call = f->calls;
        f->work_first_late_ns = work;
    }
    return v;
}

void chk_fake_clock(chk_fake_clock_t *f, uwmp_clock_t *clock, int64_t step_ns, int64_t jump_at,
                    int64_t jump_ns)
{
    memset(f, 0, sizeof *f);
    f->step_ns = step_ns;
    f->jump_at = jump_at;
    f->jump_ns = jump_ns;
    clock->now_ns = fake_now;
    clock->ctx = f;
}

int64_t chk_real_ns(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (int64_t)ts.tv_sec * 1000000000 + ts.tv_nsec;
}

int64_t chk_work_ns(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return (int64_t)ts.tv_sec * 1000000000 + ts.tv_nsec;
}
