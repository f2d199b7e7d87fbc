/* An independent checker of plans, and a generator of solvable scenes, for
 * the property, deadline and geometry tests (issue 17).
 *
 * Independent: nothing here calls the planner's collision code
 * (collide.h, the workspace's distance queries, path.h's segment checks).
 * The obstacles are read from the scene itself, by the rule of
 * problem-format.md: a box, clipped to the bounds, marks every cube whose
 * interior it overlaps; an explicit cube marks itself. The cubes one box
 * marks are a block of whole cubes, and the union of a block of closed
 * cubes is one closed box, so the distance to the block's box is exactly
 * the least distance to its cubes; chk_clearance_per_cube computes the
 * latter cube by cube (brute force) and the checker compares the two at
 * every waypoint. Distances are exact: segment-to-box by the closest pair
 * (an end point against the box, or the segment against one of the box's
 * twelve edges, or zero when it crosses the box), not by sampling.
 *
 * The model, not the oracle: the arm's forward kinematics (uwmp_arm_fk),
 * its joint limits and radii, and the g1 weights of eq. (4)
 * (uwmp_joint_weights) are used as given.
 *
 * Point motion along a joint-space interpolation. Between postures q and
 * q + dq, no point of the arm's link segments moves farther than
 * sum_j |dq_j| reach_j, reach_j = the chain length from joint j's frame to
 * the farthest link point (an upper bound on its distance from joint j's
 * axis: every DH offset and length beyond the joint, plus the tool's
 * offset); a capsule's clearance is 1-Lipschitz in the motion of its
 * segment's end points. So motions sampled with at most `step_mm` of that
 * bound between samples miss no dip of more than step_mm / 2.
 *
 * Memory: the obstacle list is caller-owned (static in a test). */
#ifndef UWMP_TEST_CHECK_PLAN_H
#define UWMP_TEST_CHECK_PLAN_H

#include <stdbool.h>
#include <stdint.h>
#include <stdio.h>

#include "uwmp/planner.h"

#define CHK_MAX_BLOCKS 16384  /* boxes + explicit cubes a checked scene may hold */
#define CHK_NO_OBSTACLE 1e300 /* the distance when there is nothing to hit */

/* ---- a seeded generator (splitmix64, as tools/gen_scenes.py) ---- */

typedef struct {
    uint64_t state;
} chk_rng_t;

uint64_t chk_next(chk_rng_t *r);
double chk_uniform(chk_rng_t *r, double lo, double hi); /* [lo, hi) */
int32_t chk_below(chk_rng_t *r, int32_t n);             /* [0, n), n >= 1 */

/* ---- exact geometry ---- */

/* Squared distance from the segment p0-p1 to the closed box [lo, hi]. */
double chk_seg_box_d2(const double p0[3], const double p1[3], const double lo[3], const double hi[3]);
/* Squared distance between segments p0-p1 and q0-q1. */
double chk_seg_seg_d2(const double p0[3], const double p1[3], const double q0[3], const double q1[3]);
/* Squared distance from point p to the box. */
double chk_point_box_d2(const double p[3], const double lo[3], const double hi[3]);

/* ---- the scene's obstacles ---- */

typedef struct {
    int32_t ilo[3], ihi[3]; /* cube indices, inclusive */
    double lo[3], hi[3];    /* the block's closed box, mm */
} chk_block_t;

typedef struct {
    double cube_mm;
    int32_t n;
    chk_block_t block[CHK_MAX_BLOCKS];
} chk_obstacles_t;

/* The blocks of a scene (boxes that mark nothing are left out). False when
 * the scene holds more than CHK_MAX_BLOCKS entries. */
bool chk_obstacles(const uwmp_scene_t *scene, chk_obstacles_t *o);
/* Cubes marked, counting overlaps once (brute force over the blocks' cubes
 * against the earlier blocks). */
int64_t chk_obstacle_cubes(const chk_obstacles_t *o);
/* Is cube c marked? */
bool chk_is_obstacle(const chk_obstacles_t *o, const int32_t c[3]);

/* Distance from segment p0-p1 to the nearest obstacle, mm (blocks). */
double chk_segment_distance(const chk_obstacles_t *o, const double p0[3], const double p1[3]);
/* The same, cube by cube over every marked cube (brute force, exact; a
 * cube is skipped only when its axis gaps alone prove it farther than the
 * best so far). */
double chk_segment_distance_per_cube(const chk_obstacles_t *o, const double p0[3], const double p1[3]);

/* ---- the arm ---- */

typedef struct {
    const uwmp_arm_t *arm;
    uwmp_pose_t base_in_w;
    double weight[UWMP_MAX_JOINTS]; /* eq. (4) */
    double reach_mm[UWMP_MAX_JOINTS];
    const chk_obstacles_t *obs;
} chk_model_t;

void chk_model_init(chk_model_t *m, const uwmp_arm_t *arm, const uwmp_scene_t *scene,
                    const chk_obstacles_t *obs);
/* The five link points of q in W. */
void chk_points(const chk_model_t *m, const double q[], double pts[UWMP_ARM_POINTS][3]);
/* Smallest link-surface clearance at q (mm, <= 0 is contact); per_link
 * (may be NULL) gets each link's; per_cube: brute force cube by cube. */
double chk_arm_clearance(const chk_model_t *m, const double q[], bool per_cube,
                         double per_link[UWMP_ARM_LINKS]);
/* g1 of eq. (4). */
double chk_g1(const chk_model_t *m, const double q[], const double prev[]);
/* The bound on any arm point's motion from q0 to q1 (see above), mm. */
double chk_motion_bound_mm(const chk_model_t *m, const double q0[], const double q1[]);
/* Least clearance over the joint-space interpolation q0 -> q1 sampled so
 * that no arm point moves more than step_mm between samples (both ends
 * included). *samples (may be NULL) gets the number of postures checked;
 * *at (may be NULL) the interpolation parameter of the least. */
double chk_motion_clearance(const chk_model_t *m, const double q0[], const double q1[], double step_mm,
                            int64_t *samples, double *at);

/* ---- the checker of one trajectory ---- */

enum {
    CHK_FINITE,         /* every number finite */
    CHK_COUNT,          /* num_waypoints = planes from start to goal, one plane per waypoint */
    CHK_LIMITS,         /* joints within the limits */
    CHK_STEP,           /* g1 <= max_joint_step_rad + 1e-9 */
    CHK_ENDS,           /* first/last tip (FK) within 1 mm of start/goal */
    CHK_CENTRES,        /* intermediate tips at their cubes' centres; tip_mm and link points are FK's */
    CHK_POSE,           /* the tool's rotation is the requested one */
    CHK_WAYPOINT_CLEAR, /* exact link clearance >= link_clearance_min_mm at every waypoint */
    CHK_MOTION_CLEAR,   /* sampled motion clearance >= link_clearance_min_mm - the sampling slack */
    CHK_REPORTED,       /* waypoint clearance_mm = the exact clearance to 0.1 mm (below the range) */
    CHK_TIP_PATH,       /* cube-centre segments keep clearance_min_mm */
    CHK_FALLBACKS,      /* fallbacks within the budget */
    CHK_ORACLE,         /* the checker's own two distances agree (blocks vs cube by cube) */
    CHK_NUM_PROPS
};

extern const char *const chk_prop_name[CHK_NUM_PROPS];

typedef struct {
    double step_mm;           /* motion sampling: most point motion between samples (0.5) */
    double reported_tol_mm;   /* |clearance_mm - exact| allowed (0.1) */
    double reported_below_mm; /* the reported clearance is checked exactly below this (200) */
    bool per_cube;            /* brute force cube by cube at waypoints too (and compare) */
    bool check_reported;      /* CHK_REPORTED on (off for requests planned by another core) */
} chk_options_t;

void chk_options_default(chk_options_t *o);

typedef struct {
    int64_t violations[CHK_NUM_PROPS];
    double worst[CHK_NUM_PROPS];    /* the worst excess seen, in the property's unit */
    char first[CHK_NUM_PROPS][200]; /* the first violation of each, said in full */
    int64_t trajectories, waypoints, motion_samples;
    double min_waypoint_clearance_mm;                     /* over every checked trajectory (exact) */
    double min_motion_clearance_mm;                       /* sampled */
    int64_t reported_off_below_100, reported_off_100_200; /* CHK_REPORTED split at R of g2 */
} chk_report_t;

void chk_report_init(chk_report_t *r);
/* Check one OK trajectory of request req (tagged `tag` in the messages);
 * returns the number of violations found in it. */
int64_t chk_trajectory(const chk_model_t *m, const chk_options_t *opt, const uwmp_request_t *req,
                       const uwmp_trajectory_t *t, const char *tag, chk_report_t *rep);
/* Violations over every property. */
int64_t chk_report_total(const chk_report_t *r);
/* One line per property with violations (or "no violations"). */
void chk_report_print(const chk_report_t *r, FILE *out);

/* ---- solvable scenes ---- */

typedef enum { CHK_SPARSE = 0, CHK_CLUTTER = 1, CHK_WALL = 2 } chk_family_t;
extern const char *const chk_family_name[3];

typedef struct {
    chk_family_t family;
    int32_t reference_tries;       /* requests drawn until one planned OK without obstacles */
    int32_t boxes_rejected;        /* candidate boxes too near the reference */
    double reference_clearance_mm; /* the reference's least clearance in the final scene (sampled) */
} chk_gen_info_t;

/* Scene `index` of family f (deterministic in seed and index): a request
 * (start and goal cube centres within reach, tool down, random seed,
 * theta3_samples 12..72, max_joint_step_rad 0.35..0.8,
 * link_clearance_min_mm 0/5/10, deadline_us as given) that plans OK
 * without obstacles on planner pl under clock (the reference), and 1-4
 * boxes near the start-goal line, each at least margin_mm from every link
 * capsule of the reference at every waypoint and along every motion
 * (sampled every 5 mm of point motion, the margin raised by 2.5 mm), from
 * its cube-centre tip path by clearance_min_mm + 10 mm, and 80 mm from start
 * and goal. hug: half of the sparse/clutter candidates are put against a
 * random reference capsule instead (a face margin_mm + 3..13 mm from its
 * axis point), so that plans must pass near them. So the reference itself
 * solves the scene; it is copied to
 * *reference (may be NULL). pl is left with the empty scene. False when no
 * reference with at least one box was found in 30 requests. */
bool chk_generate(uwmp_planner_t *pl, const uwmp_clock_t *clock, uint64_t seed, int32_t index,
                  chk_family_t f, double margin_mm, bool hug, int64_t deadline_us, uwmp_scene_t *scene,
                  uwmp_request_t *req, uwmp_trajectory_t *reference, chk_gen_info_t *info);

/* ---- fake clocks (clock.h) ---- */

typedef struct {
    int64_t step_ns; /* each call advances this much */
    int64_t jump_at; /* from this call on (1-based; 0: never), return jump_ns */
    int64_t jump_ns;
    int64_t after_jump_step_ns; /* from the jump on, each read advances this much (0: step_ns) */
    int64_t calls;
    int64_t t_ns;            /* the value of the last call */
    int64_t budget_ns;       /* set by the caller: the request's deadline, ns (0: not watched) */
    int64_t late_ns;         /* the first read + budget_ns: a read at or past it is late */
    int64_t first_late_call; /* 0 until a read was late */
    /* Work, not wall time: this thread's CPU time (CLOCK_THREAD_CPUTIME_ID),
     * so that a preemption on a shared machine does not count. */
    int64_t work_first_late_ns; /* at the first late read */
    int64_t work_last_ns;       /* at the last read */
    int64_t work_max_gap_ns;    /* the most work between two reads */
} chk_fake_clock_t;

/* A clock on f: starts at 0, advances step_ns per read, jumps to jump_ns
 * at read jump_at (then advances after_jump_step_ns a read, set by the
 * caller; 0 keeps step_ns). */
void chk_fake_clock(chk_fake_clock_t *f, uwmp_clock_t *clock, int64_t step_ns, int64_t jump_at,
                    int64_t jump_ns);
/* The monotonic wall clock, ns. */
int64_t chk_real_ns(void);
/* This thread's CPU time, ns. */
int64_t chk_work_ns(void);

#endif /* UWMP_TEST_CHECK_PLAN_H */
