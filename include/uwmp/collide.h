/* Link clearance and contact (paper §4, eq. 5 and Fig. 9).
 *
 * Each of the arm's four link vectors (Fig. 8) is a capsule: the segment
 * p0 -> p1 in W, mm, swept by a sphere of the link's radius. Obstacles are
 * the workspace's obstacle cubes, each the closed box it covers. The
 * clearance of a capsule is (distance from its segment to the nearest
 * obstacle cube) - radius, mm; 0 or below means contact (Fig. 9 (iii)).
 *
 * Three tools, from cheap to exact:
 *
 * 1. uwmp_capsule_clearance_bound: sphere tracing along the segment on the
 *    workspace's O(1) point bound (workspace.h). A sample at arc length s
 *    with point bound l says no obstacle lies within l of p(s); two samples
 *    Ds apart bound the whole span between them by
 *        b = max((l0 + l1 - Ds) / 2, max(l0, l1) - Ds)
 *    (the lower envelope of two 1-Lipschitz cones), and the next sample is
 *    taken at Ds = max(eps, l - min(M, C)), M the smallest sample bound so
 *    far, C the accuracy ceiling, eps = cube_mm. So:
 *      - lower_mm <= the true clearance, always (also on early exit and
 *        when the step budget runs out);
 *      - lower_mm >= min(true, exact_below_mm, range_mm - radius)
 *                    - (sqrt(3) + 1/2) * cube_mm
 *        (sqrt(3) c from the point bound, c/2 from the step floor), when
 *        the budget was not exhausted and the segment lies in the grid
 *        (outside it, points are projected onto the grid box first: still
 *        valid, but looser);
 *      - upper_mm >= the true clearance (the point bound's partner:
 *        centre distance + offset; INFINITY while every sample is capped);
 *      - stop: as soon as upper_mm < stop_below_mm the clearance is proven
 *        below it and the call returns (known_below);
 *      - cost: one O(1) field lookup per sample (~35 ns, serial), at most
 *        UWMP_COLLIDE_MAX_STEPS samples; about L / (l - C) + 2 samples far
 *        from obstacles (a handful), up to L / cube_mm + 2 near them. If the
 *        budget runs out, the rest of the segment is bounded from its last
 *        sample and the end point (valid but loose; exhausted is set).
 *      - measured on Table I (PA-10 links of random postures, 40000
 *        capsules, stop 0, C = 100 mm): median 142 ns by sphere tracing
 *        (4.2 samples on average; a shortcut through the domains' boxes,
 *        19 ns, was removed: it made answers depend on the domain count); links
 *        within 100 mm of an obstacle: median 0.8 us (docs/collide-drag.md).
 *
 * 2. uwmp_capsule_contact: exact contact with libccd's GJK (ccdGJKIntersect
 *    with support functions for a capsule and an axis-aligned box), capsule
 *    against every candidate cube. Candidates come without scanning the
 *    world: only domains whose box overlaps the capsule's box are visited,
 *    and in each the cheaper of (its outer cubes) and (the grid cells of the
 *    overlap) is scanned; a cube goes to GJK only if its centre is within
 *    radius + cube_mm*sqrt(3)/2 of the segment. EPA is never called (it
 *    allocates). MPR is not used either: libccd 2.1's MPR refinement loop
 *    ignores max_iterations. GJK runs in cube units about the box centre
 *    (so its absolute epsilons are scale-free), with max_iterations =
 *    UWMP_COLLIDE_GJK_MAX_ITERATIONS. libccd reports "no intersection" when
 *    GJK runs out of iterations; we count support calls and take an
 *    exhausted run as contact (conservative, flagged gjk_exhausted).
 *    Tolerance. libccd's GJK (DBL_EPSILON tests) is reliable when the
 *    capsule is at least 1e-4 box edges from touching: measured over 5e5
 *    random capsules per level, each set to +-level from touching, no wrong
 *    answer at |distance| >= 1e-4 edge, and misses of real contact
 *    (36 in 5e5) at penetrations of 3e-5 edge and below. So
 *    uwmp_capsule_contact runs GJK on the capsule inflated by
 *    tau = UWMP_COLLIDE_GJK_INFLATE * cube_mm (0.01 mm for 10 mm cubes):
 *      exact clearance <= 0        => contact (never missed),
 *      exact clearance >  2 tau    => no contact,
 *      in (0, 2 tau]               => either (the safe side).
 *    Iterations: median about 12, 99.99th percentile 60 (pooled over
 *    levels 1e-2..1e-5 edge); max 61 at 1e-4 edge, 44 at tau; the budget
 *    is 128.
 *
 * 3. uwmp_capsule_distance_mm: the exact clearance, by exact segment-to-box
 *    distances (uwmp_segment_box_distance2) over the outer cubes of the
 *    domains that can still beat the best so far (domain box distance
 *    first), with the nearest cube and its Fig. 9 pattern. A segment that
 *    starts inside an obstacle cube is at 0 (the domain's interior need not
 *    be outer). Cost O(outer cubes of the near domains); for reports and
 *    tests, not the hot path.
 *
 * uwmp_link_clearance (below) is the one oracle the planner asks: the bound,
 * then the exact distance near obstacles. GJK (2.) is an independent
 * cross-check for the tests; the planner does not need it, since the exact
 * distance decides contact itself.
 *
 * No allocation, no I/O, no state: every function is pure in its inputs. */
#ifndef UWMP_COLLIDE_H
#define UWMP_COLLIDE_H

#include <stdbool.h>
#include <stdint.h>

#include "uwmp/arm.h"
#include "uwmp/workspace.h"

/* Sphere-tracing samples per capsule (static loop bound). */
#ifndef UWMP_COLLIDE_MAX_STEPS
#define UWMP_COLLIDE_MAX_STEPS 128
#endif
/* GJK iterations per capsule-box pair (measured need: <= 61, see above). */
#ifndef UWMP_COLLIDE_GJK_MAX_ITERATIONS
#define UWMP_COLLIDE_GJK_MAX_ITERATIONS 128
#endif
/* The capsule goes to GJK inflated by this many cube edges (tau above). */
#define UWMP_COLLIDE_GJK_INFLATE 1e-3

_Static_assert(UWMP_COLLIDE_MAX_STEPS >= 2, "the bound needs both end points");
_Static_assert(UWMP_COLLIDE_GJK_MAX_ITERATIONS >= 8, "GJK needs a few iterations");

/* A link as a capsule, W, mm. */
typedef struct {
    double p0_mm[3];
    double p1_mm[3];
    double radius_mm; /* >= 0 */
} uwmp_capsule_t;

/* The paper's Fig. 9 patterns, for the nearest obstacle cube. */
typedef enum {
    UWMP_FIG9_NONE = 0,      /* not determined (no obstacle, or only bounded) */
    UWMP_FIG9_PERPENDICULAR, /* (i) the perpendicular from the cube meets the segment inside */
    UWMP_FIG9_END_POINT,     /* (ii) the nearest point is an end point (ties go here) */
    UWMP_FIG9_CONTACT        /* (iii) the capsule touches or enters the cube */
} uwmp_fig9_t;

/* Link vector m (0-based) of a posture: link points m -> m+1 of fk, with
 * the model's collision radius. */
void uwmp_link_capsule(const uwmp_arm_t *arm, const uwmp_fk_t *fk, int link, uwmp_capsule_t *cap);

/* ---- 1. the fast bound ---- */

typedef struct {
    double lower_mm;  /* <= the true clearance */
    double upper_mm;  /* >= the true clearance; INFINITY when not known */
    int32_t steps;    /* point-bound samples taken */
    bool known_below; /* upper_mm < stop_below_mm: returned early */
    bool exhausted;   /* UWMP_COLLIDE_MAX_STEPS ran out: lower_mm is the loose fallback */
} uwmp_clearance_bound_t;

/* Returns out->lower_mm. stop_below_mm: return as soon as the clearance is
 * proven below it (-INFINITY: never). exact_below_mm: the accuracy ceiling C
 * above (INFINITY: up to the field's range); a larger C costs more samples
 * far from obstacles. */
double uwmp_capsule_clearance_bound(const uwmp_workspace_t *ws, const uwmp_capsule_t *cap,
                                    double stop_below_mm, double exact_below_mm,
                                    uwmp_clearance_bound_t *out);

/* ---- 2. exact contact (libccd GJK) ---- */

/* Plain GJK (no inflation), capsule against the box [lo, hi] (W, mm), at
 * most max_iterations iterations. True on intersection, and when the budget
 * ran out (*exhausted set, may be NULL). *iterations (may be NULL) gets the
 * GJK iterations used. Reliable at >= 1e-4 box edges from touching. */
bool uwmp_capsule_box_intersect(const uwmp_capsule_t *cap, const double lo_mm[3], const double hi_mm[3],
                                unsigned long max_iterations, int32_t *iterations, bool *exhausted);

typedef struct {
    bool contact;
    bool inside;                /* p0 lies in an obstacle cube (no GJK needed) */
    bool gjk_exhausted;         /* a GJK run hit its budget and was counted as contact */
    int32_t cube[3];            /* the cube in contact, when contact */
    int32_t candidates;         /* cubes looked at */
    int32_t gjk_calls;          /* cubes that went to GJK */
    int32_t gjk_iterations_max; /* most iterations of one GJK run */
} uwmp_contact_t;

/* GJK (capsule inflated by tau) against every candidate cube; stops at
 * the first cube in contact. */
bool uwmp_capsule_contact(const uwmp_workspace_t *ws, const uwmp_capsule_t *cap, uwmp_contact_t *out);

/* ---- 3. exact distance ---- */

typedef struct {
    double clearance_mm;  /* segment distance - radius; 1e300 without obstacles */
    double segment_mm;    /* distance from the segment to the nearest cube */
    int32_t cube[3];      /* the nearest obstacle cube (first found on ties) */
    int32_t domain;       /* its domain, -1 without obstacles */
    uwmp_fig9_t pattern;  /* (i), (ii) or (iii) for that cube */
    int32_t cubes_tested; /* exact segment-box distances computed */
} uwmp_link_distance_t;

double uwmp_capsule_distance_mm(const uwmp_workspace_t *ws, const uwmp_capsule_t *cap,
                                uwmp_link_distance_t *out);

/* The same, exact only below limit_mm: only the cubes within limit_mm of
 * the capsule are looked at; when there are none, limit_mm is returned
 * (the clearance is at least that). */
double uwmp_capsule_distance_within_mm(const uwmp_workspace_t *ws, const uwmp_capsule_t *cap,
                                       double limit_mm, uwmp_link_distance_t *out);

/* ---- the one clearance oracle ---- */

/* Every link-clearance question of the planner (posture, motion, the
 * reported clearance_mm) is answered here, and the answer depends only on
 * the obstacle cubes near the capsule: not on how many domains the scene
 * has, nor on obstacles beyond accurate_below_mm (+ the field range).
 *   clearance < E (E = max(exact_below_mm, cube_mm)): exact (exact set), by
 *     exact segment-to-box distances over the cubes within E; <= 0 is
 *     contact, including the tangent case (distance exactly the radius);
 *   otherwise: a lower bound from the distance field, clamped to
 *     A = max(accurate_below_mm, E) (exact set false): E <= answer <= A,
 *     never above the truth, at most (sqrt 3 + 1/2) cubes below it, and A
 *     whenever the truth is far enough beyond A. Nothing the planner
 *     decides reads a value above A, so no value above A is given.
 *   reject_below_mm (-INFINITY: never): when the bound alone proves the
 *     clearance below it, the call returns at once with rejected set and an
 *     upper bound (< reject_below_mm) instead of the exact figure.
 * So "clear by a margin m" is exact for m <= E: clearance_mm >= m, with
 * m = 0 meaning clearance_mm > 0 (uwmp_clearance_keeps). */
typedef struct {
    double clearance_mm;
    bool exact;
    int32_t cube[3];      /* the nearest cube, when exact */
    int32_t domain;       /* its domain, -1 when not exact */
    uwmp_fig9_t pattern;  /* Fig. 9 for that cube, when exact */
    int32_t steps;        /* field samples of the bound */
    int32_t cubes_tested; /* exact segment-box distances */
    bool rejected;        /* proven below reject_below_mm by the bound */
} uwmp_clearance_t;

double uwmp_link_clearance(const uwmp_workspace_t *ws, const uwmp_capsule_t *cap, double reject_below_mm,
                           double exact_below_mm, double accurate_below_mm, uwmp_clearance_t *out);

/* An upper bound of the clearance from nine points of the segment (the
 * field's point bounds; INFINITY when every point is beyond the range). */
double uwmp_capsule_upper_mm(const uwmp_workspace_t *ws, const uwmp_capsule_t *cap);

/* The oracle's exact stage alone, for reports: the exact clearance when it
 * is below limit_mm (else limit_mm, meaning "at least"), the scan narrowed
 * by an upper bound from nine points of the segment. */
double uwmp_link_clearance_exact(const uwmp_workspace_t *ws, const uwmp_capsule_t *cap, double limit_mm,
                                 uwmp_clearance_t *out);

/* True when a clearance answer keeps margin_mm (0: no contact at all). */
static inline bool uwmp_clearance_keeps(double clearance_mm, double margin_mm)
{
    return margin_mm > 0.0 ? clearance_mm >= margin_mm : clearance_mm > 0.0;
}

/* The oracle as a contact test with margin_mm as the exact ceiling (kept
 * for the tests and tools that ask "contact?"): contact iff the exact
 * clearance is <= 0. */
typedef struct {
    double clearance_mm; /* exact when exact, else a lower bound >= max(margin, cube) */
    bool exact;
    bool contact;        /* Fig. 9 (iii) */
    uwmp_fig9_t pattern; /* NONE when not exact */
} uwmp_link_check_t;

bool uwmp_capsule_check(const uwmp_workspace_t *ws, const uwmp_capsule_t *cap, double margin_mm,
                        uwmp_link_check_t *out);

#endif /* UWMP_COLLIDE_H */
