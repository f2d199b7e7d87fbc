/* Link clearance and contact (eq. 5, Fig. 9): see uwmp/collide.h. */
#include <math.h>
#include <string.h>

#include <ccd/ccd.h>
#include <ccd/quat.h>
#include <ccd/vec3.h>

#include "uwmp/vec3.h"
#include "uwmp/collide.h"
#include "uwmp/path.h"

#define NO_DISTANCE 1e300 /* "no obstacle", as in workspace.h */

/* Squared distance from q to the segment p0 + t d, t in [0, 1]. */
static double point_segment_distance2(const double q[3], const double p0[3], const double d[3])
{
    double w[3], e[3];
    uwmp_sub3(q, p0, w);
    const double dd = uwmp_dot3(d, d);
    double t = dd > 0.0 ? uwmp_dot3(w, d) / dd : 0.0;
    t = t < 0.0 ? 0.0 : (t > 1.0 ? 1.0 : t);
    for (int k = 0; k < 3; k++)
        e[k] = w[k] - t * d[k];
    return uwmp_dot3(e, e);
}

/* Squared distance from p to the box [lo, hi]. */
static double point_box_distance2(const double p[3], const double lo[3], const double hi[3])
{
    double s = 0.0;
    for (int k = 0; k < 3; k++) {
        const double g = p[k] < lo[k] ? lo[k] - p[k] : (p[k] > hi[k] ? p[k] - hi[k] : 0.0);
        s += g * g;
    }
    return s;
}

static void cube_box_mm(const uwmp_workspace_t *ws, const int32_t q[3], double lo[3], double hi[3])
{
    for (int k = 0; k < 3; k++) {
        lo[k] = q[k] * ws->cube_mm;
        hi[k] = lo[k] + ws->cube_mm;
    }
}

static void domain_box_mm(const uwmp_workspace_t *ws, const uwmp_domain_t *dom, double lo[3],
                          double hi[3])
{
    for (int k = 0; k < 3; k++) {
        lo[k] = dom->lo[k] * ws->cube_mm;
        hi[k] = (dom->hi[k] + 1) * ws->cube_mm;
    }
}

/* The obstacle cube holding p, if any (then the distance from p is 0). */
static bool point_in_obstacle(const uwmp_workspace_t *ws, const double p[3], int32_t q[3])
{
    return uwmp_ws_cube_of_point(ws, p, q) && uwmp_ws_is_obstacle(ws, q);
}

void uwmp_link_capsule(const uwmp_arm_t *arm, const uwmp_fk_t *fk, int link, uwmp_capsule_t *cap)
{
    for (int k = 0; k < 3; k++) {
        cap->p0_mm[k] = fk->point_mm[link][k];
        cap->p1_mm[k] = fk->point_mm[link + 1][k];
    }
    cap->radius_mm = arm->link_radius_mm[link];
}

/* ---- 1. the fast bound ---- */

/* Lower and upper bounds of the distance from p to the nearest obstacle
 * cube, from the exact distance dc at the centre of p's cube and the
 * offset o = |p - centre| (1-Lipschitz): lo = max(dc - o, 0), which is
 * uwmp_ws_point_clearance_mm, and hi = dc + o (the exact distance to the
 * cube itself when it is an obstacle, INFINITY when dc is capped at
 * range_mm). One field lookup, inlined (uwmp_ws_d2q), no division.
 *
 * Outside the grid, p is first projected onto the grid's box (p', at
 * distance g): every obstacle lies in that convex box, so the distance is
 * at least sqrt(g^2 + lo(p')^2) and at most g + hi(p'). (The clamped cube
 * of uwmp_ws_point_clearance_mm would give only dc - |p - centre|.) */
/* The grid as point_bounds reads it, worked out once per query: its box
 * in mm, its cube index range as doubles, the cube size and its inverse. */
typedef struct {
    const uwmp_workspace_t *ws;
    double c, inv_c, half_c, range_mm;
    double box_lo_mm[3], box_hi_mm[3]; /* grid_lo c, (grid_hi + 1) c */
    double index_lo[3], index_hi[3];   /* grid_lo, grid_hi */
} field_frame_t;

static void field_frame(const uwmp_workspace_t *ws, field_frame_t *f)
{
    f->ws = ws;
    f->c = ws->cube_mm;
    f->inv_c = 1.0 / ws->cube_mm;
    f->half_c = 0.5 * ws->cube_mm;
    f->range_mm = ws->options.range_mm;
    for (int k = 0; k < 3; k++) {
        f->box_lo_mm[k] = ws->grid_lo[k] * f->c;
        f->box_hi_mm[k] = (ws->grid_hi[k] + 1) * f->c;
        f->index_lo[k] = ws->grid_lo[k];
        f->index_hi[k] = ws->grid_hi[k];
    }
}

/* floor(v) for |v| < 2^53 without a library call (the same value, but
 * for the sign of a zero, which the sums below do not see). */
static inline double floor_small(double v)
{
    const double t = (double)(int64_t)v;
    return t > v ? t - 1.0 : t;
}

static void point_bounds(const field_frame_t *f, const double p[3], double *lo, double *hi)
{
    const double c = f->c;
    double g2 = 0.0, o2 = 0.0, box2 = 0.0;
    int32_t q[3];
    for (int k = 0; k < 3; k++) {
        const double a = f->box_lo_mm[k], b = f->box_hi_mm[k];
        const double x = p[k] < a ? a : (p[k] > b ? b : p[k]);
        g2 += (p[k] - x) * (p[k] - x);
        /* any cube would give a valid bound; rounding at a face is harmless */
        double i = floor_small(x * f->inv_c);
        i = i < f->index_lo[k] ? f->index_lo[k] : (i > f->index_hi[k] ? f->index_hi[k] : i);
        q[k] = (int32_t)i;
        const double lo_face = i * c, off = x - (lo_face + f->half_c);
        const double out = x < lo_face ? lo_face - x : (x > lo_face + c ? x - lo_face - c : 0.0);
        o2 += off * off;
        box2 += out * out;
    }
    const uwmp_workspace_t *ws = f->ws;
    const uint32_t d2q = uwmp_ws_d2q(ws, q);
    const double dc = d2q >= UWMP_WS_FAR ? INFINITY : uwmp_ws_d2q_mm(ws, d2q);
    const double o = sqrt(o2);
    double lo_in, hi_in;
    if (dc >= f->range_mm) { /* capped: at least range_mm from the centre */
        lo_in = f->range_mm - o;
        hi_in = INFINITY;
    } else {
        lo_in = dc - o;
        hi_in = d2q == 0 ? sqrt(box2) : dc + o;
    }
    lo_in = lo_in > 0.0 ? lo_in : 0.0;
    *lo = g2 > 0.0 ? sqrt(g2 + lo_in * lo_in) : lo_in;
    *hi = g2 > 0.0 ? sqrt(g2) + hi_in : hi_in;
}

/* Lower bound over a span of length ds whose ends have lower bounds l0 and
 * l1: the minimum of the upper envelope of the two cones. */
static double span_bound(double l0, double l1, double ds)
{
    const double mid = 0.5 * (l0 + l1 - ds);
    const double far = (l0 > l1 ? l0 : l1) - ds;
    const double b = mid > far ? mid : far;
    return b > 0.0 ? b : 0.0;
}

typedef struct {
    field_frame_t field;
    double p0[3], d[3], length;
} trace_t;

static void trace_sample(const trace_t *tr, double s, double *lo, double *hi)
{
    double p[3];
    const double t = tr->length > 0.0 ? s / tr->length : 0.0;
    for (int k = 0; k < 3; k++)
        p[k] = tr->p0[k] + t * tr->d[k];
    point_bounds(&tr->field, p, lo, hi);
}

static double finish_bound(uwmp_clearance_bound_t *out, double lb_seg, double ub_seg, double r)
{
    out->lower_mm = (lb_seg > 0.0 ? lb_seg : 0.0) - r;
    out->upper_mm = ub_seg - r;
    return out->lower_mm;
}

double uwmp_capsule_clearance_bound(const uwmp_workspace_t *ws, const uwmp_capsule_t *cap,
                                    double stop_below_mm, double exact_below_mm,
                                    uwmp_clearance_bound_t *out)
{
    trace_t tr;
    field_frame(ws, &tr.field);
    memcpy(tr.p0, cap->p0_mm, sizeof tr.p0);
    uwmp_sub3(cap->p1_mm, cap->p0_mm, tr.d);
    tr.length = sqrt(uwmp_dot3(tr.d, tr.d));
    const double r = cap->radius_mm;
    const double eps = ws->cube_mm;            /* step floor: c/2 of the error bound */
    const double ceiling = exact_below_mm + r; /* segment distances from here on */
    const double stop = stop_below_mm + r;
    out->known_below = out->exhausted = false;

    /* The field alone, never a shortcut through the domains' boxes: the
     * answer must not change with how many domains the scene has or where
     * the far ones lie (the field's values are local and exact). */
    double s = 0.0, l, h;
    trace_sample(&tr, 0.0, &l, &h);
    out->steps = 1;
    double lowest = l, lb = tr.length > 0.0 ? INFINITY : l, ub = h;
    if (h < stop) {
        out->known_below = true;
        return finish_bound(out, l - tr.length, ub, r); /* one cone covers the segment */
    }
    /* One sample is kept back for the fallback at the end point. */
    for (int32_t k = 1; k < UWMP_COLLIDE_MAX_STEPS - 1 && s < tr.length; k++) {
        const double level = lowest < ceiling ? lowest : ceiling;
        double ds = l - level > eps ? l - level : eps;
        if (s + ds >= tr.length * (1.0 - 1e-12))
            ds = tr.length - s;
        double l1, h1;
        trace_sample(&tr, s + ds, &l1, &h1);
        out->steps++;
        const double b = span_bound(l, l1, ds);
        lb = b < lb ? b : lb;
        lowest = l1 < lowest ? l1 : lowest;
        ub = h1 < ub ? h1 : ub;
        s = ds == tr.length - s ? tr.length : s + ds;
        l = l1;
        if (h1 < stop) {
            out->known_below = true;
            const double rest = l1 - (tr.length - s);
            return finish_bound(out, rest < lb ? rest : lb, ub, r);
        }
    }
    if (s < tr.length) { /* budget spent: bound the rest from both of its ends */
        double l1, h1;
        trace_sample(&tr, tr.length, &l1, &h1);
        out->steps++;
        out->exhausted = true;
        const double b = span_bound(l, l1, tr.length - s);
        lb = b < lb ? b : lb;
        ub = h1 < ub ? h1 : ub;
    }
    return finish_bound(out, lb, ub, r);
}

/* ---- 2. exact contact: libccd GJK ---- */

/* The shapes in cube units about the box centre, so that libccd's absolute
 * epsilons (DBL_EPSILON) act on numbers of order 1. */
typedef struct {
    ccd_vec3_t a, b;
    double radius;
    int32_t *support_calls; /* one call per GJK support point */
} gjk_capsule_t;

typedef struct {
    double half[3];
} gjk_box_t;

static void capsule_support(const void *obj, const ccd_vec3_t *dir, ccd_vec3_t *out)
{
    const gjk_capsule_t *c = obj;
    (*c->support_calls)++;
    const double along = (c->b.v[0] - c->a.v[0]) * dir->v[0] + (c->b.v[1] - c->a.v[1]) * dir->v[1] +
                         (c->b.v[2] - c->a.v[2]) * dir->v[2];
    const ccd_vec3_t *end = along >= 0.0 ? &c->b : &c->a;
    const double n = sqrt(ccdVec3Len2(dir));
    const double k = n > 0.0 ? c->radius / n : 0.0;
    for (int i = 0; i < 3; i++)
        out->v[i] = end->v[i] + k * dir->v[i];
}

static void box_support(const void *obj, const ccd_vec3_t *dir, ccd_vec3_t *out)
{
    const gjk_box_t *b = obj;
    for (int i = 0; i < 3; i++)
        out->v[i] = dir->v[i] >= 0.0 ? b->half[i] : -b->half[i];
}

static void capsule_centre(const void *obj, ccd_vec3_t *centre)
{
    const gjk_capsule_t *c = obj;
    for (int i = 0; i < 3; i++)
        centre->v[i] = 0.5 * (c->a.v[i] + c->b.v[i]);
}

static void box_centre(const void *obj, ccd_vec3_t *centre)
{
    (void)obj;
    ccdVec3Set(centre, 0.0, 0.0, 0.0);
}

/* First search direction: from the box centre towards the capsule's. */
static void first_dir(const void *obj1, const void *obj2, ccd_vec3_t *dir)
{
    capsule_centre(obj1, dir);
    (void)obj2;
    if (ccdVec3Len2(dir) < 1e-24)
        ccdVec3Set(dir, 1.0, 0.0, 0.0);
}

bool uwmp_capsule_box_intersect(const uwmp_capsule_t *cap, const double lo_mm[3], const double hi_mm[3],
                                unsigned long max_iterations, int32_t *iterations, bool *exhausted)
{
    double centre[3], extent = 0.0;
    for (int k = 0; k < 3; k++) {
        centre[k] = 0.5 * (lo_mm[k] + hi_mm[k]);
        extent = hi_mm[k] - lo_mm[k] > extent ? hi_mm[k] - lo_mm[k] : extent;
    }
    const double scale = extent > 0.0 ? 1.0 / extent : 1.0;
    int32_t calls = 0;
    gjk_capsule_t c = {.radius = cap->radius_mm * scale, .support_calls = &calls};
    gjk_box_t b;
    for (int k = 0; k < 3; k++) {
        c.a.v[k] = (cap->p0_mm[k] - centre[k]) * scale;
        c.b.v[k] = (cap->p1_mm[k] - centre[k]) * scale;
        b.half[k] = 0.5 * (hi_mm[k] - lo_mm[k]) * scale;
    }
    ccd_t ccd;
    CCD_INIT(&ccd);
    ccd.support1 = capsule_support;
    ccd.support2 = box_support;
    ccd.center1 = capsule_centre;
    ccd.center2 = box_centre;
    ccd.first_dir = first_dir;
    ccd.max_iterations = max_iterations; /* CCD_INIT leaves it unbounded */
    ccd.epa_tolerance = 1e-9;            /* unused by GJK intersection; EPA is never called */
    ccd.mpr_tolerance = 1e-9;            /* unused: MPR is not called */
    ccd.dist_tolerance = 1e-9;
    const bool hit = ccdGJKIntersect(&c, &b, &ccd) != 0;
    /* One support call before the loop, one per iteration: a miss that
     * used every iteration may be an exhausted budget. */
    const bool spent = !hit && (unsigned long)calls > max_iterations;
    if (iterations)
        *iterations = calls > 0 ? calls - 1 : 0;
    if (exhausted)
        *exhausted = spent;
    return hit || spent;
}

/* Axis-aligned box of the capsule, as the index range of the cubes whose
 * closed box meets it, clipped to [lo, hi]; false when empty. */
static bool capsule_cube_range(const uwmp_workspace_t *ws, const uwmp_capsule_t *cap,
                               const int32_t lo[3], const int32_t hi[3], int32_t out_lo[3],
                               int32_t out_hi[3])
{
    const double c = ws->cube_mm, r = cap->radius_mm;
    for (int k = 0; k < 3; k++) {
        const double a = fmin(cap->p0_mm[k], cap->p1_mm[k]) - r;
        const double b = fmax(cap->p0_mm[k], cap->p1_mm[k]) + r;
        const double i0 = fmax(ceil(a / c) - 1.0, (double)lo[k]);
        const double i1 = fmin(floor(b / c), (double)hi[k]);
        if (!(i0 <= i1))
            return false;
        out_lo[k] = (int32_t)i0;
        out_hi[k] = (int32_t)i1;
    }
    return true;
}

static bool in_range(const int32_t q[3], const int32_t lo[3], const int32_t hi[3])
{
    return q[0] >= lo[0] && q[0] <= hi[0] && q[1] >= lo[1] && q[1] <= hi[1] && q[2] >= lo[2] &&
           q[2] <= hi[2];
}

typedef struct {
    const uwmp_workspace_t *ws;
    const uwmp_capsule_t *cap;
    double d[3];
    double reach2;           /* (radius + half diagonal)^2: farther cube centres cannot touch */
    uwmp_capsule_t inflated; /* the capsule grown by tau for GJK */
    uwmp_contact_t *out;
} contact_scan_t;

/* Prefilter on the cube centre, then GJK. True on contact. */
static bool contact_cube(contact_scan_t *sc, const int32_t q[3])
{
    double centre[3], lo[3], hi[3];
    sc->out->candidates++;
    uwmp_ws_cube_centre_mm(sc->ws, q, centre);
    if (point_segment_distance2(centre, sc->cap->p0_mm, sc->d) > sc->reach2)
        return false;
    cube_box_mm(sc->ws, q, lo, hi);
    int32_t iters = 0;
    bool spent = false;
    sc->out->gjk_calls++;
    const bool hit = uwmp_capsule_box_intersect(&sc->inflated, lo, hi, UWMP_COLLIDE_GJK_MAX_ITERATIONS,
                                                &iters, &spent);
    if (iters > sc->out->gjk_iterations_max)
        sc->out->gjk_iterations_max = iters;
    if (hit) {
        sc->out->gjk_exhausted = spent;
        memcpy(sc->out->cube, q, sizeof sc->out->cube);
    }
    return hit;
}

/* Domain d within the cube range [lo, hi]: the grid cells of the range or
 * the domain's outer cubes, whichever list is shorter. */
static bool contact_domain(contact_scan_t *sc, int32_t d, const int32_t lo[3], const int32_t hi[3])
{
    const uwmp_workspace_t *ws = sc->ws;
    const uwmp_domain_t *dom = &ws->domains[d];
    const int64_t volume = (int64_t)(hi[0] - lo[0] + 1) * (hi[1] - lo[1] + 1) *
                           (int64_t)(hi[2] - lo[2] + 1);
    int32_t q[3];
    if (volume <= dom->num_surface) { /* every cube of d there, interior ones included */
        for (q[2] = lo[2]; q[2] <= hi[2]; q[2]++)
            for (q[1] = lo[1]; q[1] <= hi[1]; q[1]++)
                for (q[0] = lo[0]; q[0] <= hi[0]; q[0]++)
                    if (uwmp_ws_domain_of(ws, q) == d && contact_cube(sc, q))
                        return true;
        return false;
    }
    for (int32_t k = 0; k < dom->num_surface; k++) {
        uwmp_ws_field_cube(ws, ws->surface[dom->first_surface + k], q);
        if (in_range(q, lo, hi) && contact_cube(sc, q))
            return true;
    }
    return false;
}

bool uwmp_capsule_contact(const uwmp_workspace_t *ws, const uwmp_capsule_t *cap, uwmp_contact_t *out)
{
    memset(out, 0, sizeof *out);
    int32_t q[3];
    if (point_in_obstacle(ws, cap->p0_mm, q)) {
        out->contact = out->inside = true;
        memcpy(out->cube, q, sizeof out->cube);
        return true;
    }
    const double half_diagonal = 0.5 * sqrt(3.0) * ws->cube_mm;
    const double tau = UWMP_COLLIDE_GJK_INFLATE * ws->cube_mm;
    const double reach = cap->radius_mm + tau + half_diagonal;
    contact_scan_t sc = {.ws = ws,
                         .cap = cap,
                         .reach2 = reach * reach * (1.0 + 1e-12),
                         .inflated = *cap,
                         .out = out};
    sc.inflated.radius_mm += tau;
    uwmp_sub3(cap->p1_mm, cap->p0_mm, sc.d);
    for (int32_t d = 0; d < ws->num_domains; d++) {
        int32_t lo[3], hi[3];
        if (capsule_cube_range(ws, &sc.inflated, ws->domains[d].lo, ws->domains[d].hi, lo, hi) &&
            contact_domain(&sc, d, lo, hi))
            return out->contact = true;
    }
    return false;
}

/* ---- 3. exact distance ---- */

typedef struct {
    const uwmp_workspace_t *ws;
    const double *p0;
    double d[3];
    double best2;
    uwmp_link_distance_t *out;
} distance_scan_t;

static void distance_domain(distance_scan_t *sc, int32_t d)
{
    const uwmp_workspace_t *ws = sc->ws;
    const uwmp_domain_t *dom = &ws->domains[d];
    const double half_diagonal = 0.5 * sqrt(3.0) * ws->cube_mm;
    for (int32_t k = 0; k < dom->num_surface; k++) {
        int32_t q[3];
        double centre[3], lo[3], hi[3];
        uwmp_ws_field_cube(ws, ws->surface[dom->first_surface + k], q);
        uwmp_ws_cube_centre_mm(ws, q, centre);
        /* The box is at least (centre distance - half diagonal) away. */
        const double dc = sqrt(point_segment_distance2(centre, sc->p0, sc->d)) - half_diagonal;
        if (dc > 0.0 && dc * dc >= sc->best2)
            continue;
        cube_box_mm(ws, q, lo, hi);
        const double d2 = uwmp_segment_box_distance2(sc->p0, sc->d, lo, hi);
        sc->out->cubes_tested++;
        if (d2 < sc->best2) {
            sc->best2 = d2;
            memcpy(sc->out->cube, q, sizeof sc->out->cube);
            sc->out->domain = d;
        }
    }
}

static double domain_distance2(const distance_scan_t *sc, int32_t d)
{
    double lo[3], hi[3];
    domain_box_mm(sc->ws, &sc->ws->domains[d], lo, hi);
    return uwmp_segment_box_distance2(sc->p0, sc->d, lo, hi);
}

/* Fig. 9 for a cube that the capsule does not touch: (ii) when an end
 * point is as near as the segment, else (i). */
static uwmp_fig9_t pattern_of(const uwmp_workspace_t *ws, const uwmp_capsule_t *cap, const int32_t q[3],
                              double segment2)
{
    double lo[3], hi[3];
    cube_box_mm(ws, q, lo, hi);
    const double e0 = point_box_distance2(cap->p0_mm, lo, hi);
    const double e1 = point_box_distance2(cap->p1_mm, lo, hi);
    const double ends = e0 < e1 ? e0 : e1;
    return ends <= segment2 * (1.0 + 1e-9) + 1e-18 ? UWMP_FIG9_END_POINT : UWMP_FIG9_PERPENDICULAR;
}

double uwmp_capsule_distance_mm(const uwmp_workspace_t *ws, const uwmp_capsule_t *cap,
                                uwmp_link_distance_t *out)
{
    memset(out, 0, sizeof *out);
    out->clearance_mm = out->segment_mm = NO_DISTANCE;
    out->domain = -1;
    if (ws->num_domains == 0)
        return out->clearance_mm;
    int32_t q[3];
    if (point_in_obstacle(ws, cap->p0_mm, q)) {
        memcpy(out->cube, q, sizeof out->cube);
        out->domain = uwmp_ws_domain_of(ws, q);
        out->segment_mm = 0.0;
        out->pattern = UWMP_FIG9_CONTACT;
        return out->clearance_mm = -cap->radius_mm;
    }
    distance_scan_t sc = {.ws = ws, .p0 = cap->p0_mm, .best2 = INFINITY, .out = out};
    uwmp_sub3(cap->p1_mm, cap->p0_mm, sc.d);
    int32_t first = 0;
    double first2 = INFINITY;
    for (int32_t d = 0; d < ws->num_domains; d++) { /* nearest domain box first */
        const double b2 = domain_distance2(&sc, d);
        if (b2 < first2) {
            first2 = b2;
            first = d;
        }
    }
    distance_domain(&sc, first);
    for (int32_t d = 0; d < ws->num_domains; d++)
        if (d != first && domain_distance2(&sc, d) < sc.best2)
            distance_domain(&sc, d);
    out->segment_mm = sqrt(sc.best2);
    out->clearance_mm = out->segment_mm - cap->radius_mm;
    out->pattern = out->clearance_mm <= 0.0 ? UWMP_FIG9_CONTACT
                                            : pattern_of(ws, cap, out->cube, sc.best2);
    return out->clearance_mm;
}

/* The scan of uwmp_capsule_distance_within_mm: the best squared segment
 * distance so far and its cube. */
typedef struct {
    const uwmp_workspace_t *ws;
    const double *p0;
    double d[3];
    double half_diagonal;
    double best2;
    bool found;
    uwmp_link_distance_t *out;
} window_scan_t;

static void window_cube(window_scan_t *sc, const int32_t q[3], int32_t dn)
{
    double centre[3], blo[3], bhi[3];
    uwmp_ws_cube_centre_mm(sc->ws, q, centre);
    /* The box is at least (centre distance - half diagonal) away. */
    const double dc = sqrt(point_segment_distance2(centre, sc->p0, sc->d)) - sc->half_diagonal;
    if (dc > 0.0 && dc * dc >= sc->best2)
        return;
    cube_box_mm(sc->ws, q, blo, bhi);
    const double d2 = uwmp_segment_box_distance2(sc->p0, sc->d, blo, bhi);
    sc->out->cubes_tested++;
    if (d2 < sc->best2) {
        sc->best2 = d2;
        sc->found = true;
        memcpy(sc->out->cube, q, sizeof sc->out->cube);
        sc->out->domain = dn;
    }
}

#define WINDOW_BLOCK 8 /* cells per block edge: a block farther than the best is skipped whole */

/* Domain dn's cubes in the cell window [lo, hi], block by block. */
static void window_blocks(window_scan_t *sc, int32_t dn, const int32_t lo[3], const int32_t hi[3])
{
    const uwmp_workspace_t *ws = sc->ws;
    int32_t b[3], q[3];
    for (b[2] = lo[2]; b[2] <= hi[2]; b[2] += WINDOW_BLOCK)
        for (b[1] = lo[1]; b[1] <= hi[1]; b[1] += WINDOW_BLOCK)
            for (b[0] = lo[0]; b[0] <= hi[0]; b[0] += WINDOW_BLOCK) {
                int32_t e[3];
                double blo[3], bhi[3];
                for (int k = 0; k < 3; k++) {
                    e[k] = b[k] + WINDOW_BLOCK - 1 < hi[k] ? b[k] + WINDOW_BLOCK - 1 : hi[k];
                    blo[k] = b[k] * ws->cube_mm;
                    bhi[k] = (e[k] + 1) * ws->cube_mm;
                }
                if (uwmp_segment_box_distance2(sc->p0, sc->d, blo, bhi) >= sc->best2)
                    continue;
                for (q[2] = b[2]; q[2] <= e[2]; q[2]++)
                    for (q[1] = b[1]; q[1] <= e[1]; q[1]++)
                        for (q[0] = b[0]; q[0] <= e[0]; q[0]++)
                            if (uwmp_ws_domain_of(ws, q) == dn)
                                window_cube(sc, q, dn);
            }
}

/* The exact distance when it is below limit_mm, looking only at the cubes
 * within limit_mm of the capsule (the window's cells block by block, or the
 * domain's outer cubes when that list is shorter); otherwise
 * clearance_mm >= limit_mm is all that is known and limit_mm is returned.
 * Cost grows with the window, not with the size of the domains. */
double uwmp_capsule_distance_within_mm(const uwmp_workspace_t *ws, const uwmp_capsule_t *cap,
                                       double limit_mm, uwmp_link_distance_t *out)
{
    memset(out, 0, sizeof *out);
    out->clearance_mm = limit_mm;
    out->segment_mm = limit_mm + cap->radius_mm;
    out->domain = -1;
    int32_t q[3];
    if (point_in_obstacle(ws, cap->p0_mm, q)) {
        memcpy(out->cube, q, sizeof out->cube);
        out->domain = uwmp_ws_domain_of(ws, q);
        out->segment_mm = 0.0;
        out->pattern = UWMP_FIG9_CONTACT;
        return out->clearance_mm = -cap->radius_mm;
    }
    uwmp_capsule_t grown = *cap;
    grown.radius_mm += limit_mm;
    const double reach = limit_mm + cap->radius_mm;
    window_scan_t sc = {.ws = ws,
                        .p0 = cap->p0_mm,
                        .half_diagonal = 0.5 * sqrt(3.0) * ws->cube_mm,
                        .best2 = reach * reach,
                        .found = false,
                        .out = out};
    uwmp_sub3(cap->p1_mm, cap->p0_mm, sc.d);
    for (int32_t dn = 0; dn < ws->num_domains; dn++) {
        const uwmp_domain_t *dom = &ws->domains[dn];
        int32_t lo[3], hi[3];
        if (!capsule_cube_range(ws, &grown, dom->lo, dom->hi, lo, hi))
            continue;
        const int64_t volume = (int64_t)(hi[0] - lo[0] + 1) * (hi[1] - lo[1] + 1) *
                               (int64_t)(hi[2] - lo[2] + 1);
        if (volume <= 8 * (int64_t)dom->num_surface) {
            window_blocks(&sc, dn, lo, hi);
            continue;
        }
        for (int32_t k = 0; k < dom->num_surface; k++) {
            uwmp_ws_field_cube(ws, ws->surface[dom->first_surface + k], q);
            if (in_range(q, lo, hi))
                window_cube(&sc, q, dn);
        }
    }
    if (!sc.found)
        return out->clearance_mm;
    out->segment_mm = sqrt(sc.best2);
    out->clearance_mm = out->segment_mm - cap->radius_mm;
    out->pattern = out->clearance_mm <= 0.0 ? UWMP_FIG9_CONTACT
                                            : pattern_of(ws, cap, out->cube, sc.best2);
    return out->clearance_mm;
}

/* ---- the one clearance oracle ---- */

/* An exact answer of the oracle, from the exact scan's result. */
static double exact_answer(uwmp_clearance_t *out, const uwmp_link_distance_t *d)
{
    out->exact = true;
    out->clearance_mm = d->clearance_mm;
    out->domain = d->domain;
    out->pattern = d->pattern;
    memcpy(out->cube, d->cube, sizeof out->cube);
    return out->clearance_mm;
}

double uwmp_link_clearance(const uwmp_workspace_t *ws, const uwmp_capsule_t *cap, double reject_below_mm,
                           double exact_below_mm, double accurate_below_mm, uwmp_clearance_t *out)
{
    memset(out, 0, sizeof *out);
    out->domain = -1;
    /* At least one cube exact: a tangent contact (clearance 0) and a zero
     * margin are then decided by the exact distance, never by a bound. */
    const double exact_mm = fmax(exact_below_mm, ws->cube_mm);
    const double accurate_mm = fmax(accurate_below_mm, exact_mm);
    const double stop_mm = reject_below_mm > -INFINITY ? fmin(reject_below_mm, exact_mm) : exact_mm;
    uwmp_clearance_bound_t bound;
    uwmp_capsule_clearance_bound(ws, cap, stop_mm, accurate_mm, &bound);
    out->steps = bound.steps;
    if (bound.known_below && bound.upper_mm < reject_below_mm) {
        out->rejected = true; /* proven below reject_below_mm: no exact figure needed */
        out->clearance_mm = bound.upper_mm;
        return out->clearance_mm;
    }
    if (!bound.known_below && bound.lower_mm >= exact_mm) {
        out->clearance_mm = fmin(bound.lower_mm, accurate_mm);
        return out->clearance_mm;
    }
    /* Exact: only cubes nearer than min(E, the bound's upper end) can be the
     * nearest, so the scan window is as small as the bound allows. */
    const double limit_mm = fmin(exact_mm, bound.upper_mm + 1e-6);
    uwmp_link_distance_t d;
    uwmp_capsule_distance_within_mm(ws, cap, limit_mm, &d);
    out->cubes_tested = d.cubes_tested;
    if (d.domain < 0) { /* nothing within the limit after all */
        out->clearance_mm = fmin(fmax(bound.lower_mm, limit_mm), accurate_mm);
        out->exact = false; /* (an upper bound below E makes this unreachable but for rounding) */
        return out->clearance_mm;
    }
    return exact_answer(out, &d);
}

double uwmp_capsule_upper_mm(const uwmp_workspace_t *ws, const uwmp_capsule_t *cap)
{
    field_frame_t field;
    field_frame(ws, &field);
    double upper = INFINITY;
    for (int k = 0; k <= 8; k++) {
        double p[3], lo, hi;
        for (int a = 0; a < 3; a++)
            p[a] = cap->p0_mm[a] + (k / 8.0) * (cap->p1_mm[a] - cap->p0_mm[a]);
        point_bounds(&field, p, &lo, &hi);
        upper = fmin(upper, hi - cap->radius_mm);
    }
    return upper;
}

double uwmp_link_clearance_exact(const uwmp_workspace_t *ws, const uwmp_capsule_t *cap, double limit_mm,
                                 uwmp_clearance_t *out)
{
    memset(out, 0, sizeof *out);
    out->domain = -1;
    /* An upper bound from a few points of the segment narrows the scan. */
    const double window_mm = fmin(limit_mm, uwmp_capsule_upper_mm(ws, cap) + 1e-6);
    uwmp_link_distance_t d;
    uwmp_capsule_distance_within_mm(ws, cap, window_mm, &d);
    out->cubes_tested = d.cubes_tested;
    if (d.domain < 0) {
        out->clearance_mm = limit_mm; /* nothing nearer than the limit: "at least" */
        return out->clearance_mm;
    }
    return exact_answer(out, &d);
}

bool uwmp_capsule_check(const uwmp_workspace_t *ws, const uwmp_capsule_t *cap, double margin_mm,
                        uwmp_link_check_t *out)
{
    memset(out, 0, sizeof *out);
    uwmp_clearance_t c;
    out->clearance_mm = uwmp_link_clearance(ws, cap, -INFINITY, margin_mm, margin_mm, &c);
    out->exact = c.exact;
    out->contact = c.exact && c.clearance_mm <= 0.0;
    out->pattern = c.exact ? c.pattern : UWMP_FIG9_NONE;
    return out->contact;
}
