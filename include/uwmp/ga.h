/* One genetic algorithm per plane (paper §3, Fig. 3-5): it picks the cube
 * the tool tip passes through in one plane across the sweep axis.
 *
 * Genotype (Fig. 4): the plane's two cube indices (local, from the grid's
 * first cube) in binary, u in the low bits and v above, with just enough
 * bits to cover the plane. A value outside the plane, on an obstacle cube,
 * or nearer than clearance_min_mm to any obstacle is infeasible.
 *
 * Cost, eq. (1), in mm, smaller is better:
 *     F = a1 f1 + a2 f2 + a3 f3
 *   f1 = distance from the cube centre to the goal point (straight, or,
 *        with a guide, the obstacle-aware estimate of guide.h; a cube the
 *        guide cannot reach gets the straight distance + 1e6 mm);
 *   f2 = sum over every obstacle domain d of R (1 - dist_d / R)^2 for
 *        dist_d < R, else 0 (R = influence_mm; uwmp_ws_penalty_mm), which
 *        falls with distance, so minimising F keeps the tip away;
 *   f3 = distance from the cube centre to the cube chosen in the previous
 *        plane.
 * The paper's "if f2 is less than some threshold, F isn't considered" is
 * the feasibility rule: a cube nearer than clearance_min_mm is infeasible.
 *
 * Each generation: roulette-wheel selection with multiplication (P draws
 * with replacement), two-point crossover of consecutive pairs with
 * probability pc, bit-flip mutation with probability pm per bit. Stop at
 * the generation cap, or when the mean F of the feasible individuals falls
 * below fitness_stop.
 *
 * Selection weight (roulette must favour small F): over the feasible
 * individuals, w = (F_max - F) + (F_max - F_min) / P, so the best has the
 * largest share, the worst a small non-zero one; infeasible ones get 0. When
 * no individual is feasible, every weight is 1. Each of the P spins of the
 * wheel draws index i with probability w_i / sum(w), independently, as a
 * roulette wheel does; the wheel is the cumulative weights plus a guide
 * table (Chen and Asau's indexed search: where each of P equal slices of
 * the wheel starts), so a spin costs O(1) expected instead of a binary
 * search, and building it is two branch-light passes.
 *
 * Named options beyond the paper (uwmp_ga_options_t): elitism,
 * seed_near_fraction (a share of the first population within 3 cubes of
 * the previous cube), refine (hill-climb of the best over its 8 in-plane
 * neighbours), stall_generations (stop after that many generations without
 * a better best), rescue_scan (exhaustive scan when nothing feasible was
 * found). */
#ifndef UWMP_GA_H
#define UWMP_GA_H

#include <stdbool.h>
#include <stdint.h>

#include "uwmp/clock.h"
#include "uwmp/config.h"
#include "uwmp/guide.h"
#include "uwmp/penalty.h"
#include "uwmp/request.h"
#include "uwmp/rng.h"
#include "uwmp/workspace.h"

#define UWMP_GA_SEED_RADIUS 3 /* cubes around the previous cube for seeding */
#define UWMP_GA_REFINE_STEPS 64

/* One plane's problem. */
typedef struct {
    const uwmp_workspace_t *ws;
    int axis;           /* sweep axis: 0 x, 1 y, 2 z */
    int au, av;         /* the plane's two axes, in increasing order */
    int32_t plane;      /* grid index along the sweep axis */
    int32_t nu, nv;     /* plane size, cubes */
    int32_t lo_u, lo_v; /* grid index of local 0 */
    int bits_u, bits_v; /* genotype bits for u and v */
    double alpha[3];
    uint32_t d2q_min; /* feasible iff d2q >= this */
    /* Offsets from the goal and from the previous cube centre, mm: along
     * the sweep axis (fixed for the plane), and the u, v origins. */
    double goal_w, goal_u0, goal_v0;
    double prev_w, prev_u0, prev_v0;
    double cube_mm;
    int32_t prev_local_u, prev_local_v;
    const uwmp_guide_t *guide; /* set after init for a geodesic f1; NULL: straight line */
    /* Set after init: f2 of this plane from penalty.h's cache (the same
     * bits); NULL: computed cube by cube (uwmp_penalty_units, slower). */
    const uwmp_penalty_slice_t *penalty;
} uwmp_plane_t;

typedef struct {
    uint32_t key; /* u | v << bits_u */
    double cost;  /* F, mm */
} uwmp_candidate_t;

/* Result of one plane: the best feasible cube and the next-best distinct
 * feasible cubes seen, ranked by F (ties keep the order found). */
typedef struct {
    int32_t num;
    uwmp_candidate_t ranked[UWMP_MAX_ALTERNATIVES];
    int32_t generations;
    int64_t evaluations;
    bool cut_by_deadline; /* the deadline stopped it before its own stop rule */
    bool rescued;         /* found by the rescue scan */
} uwmp_plane_result_t;

/* The roulette wheel: cumulative weights, and for each of the n equal
 * slices of [0, total) the first index whose sector reaches into it. */
typedef struct {
    double cum[UWMP_MAX_POPULATION];
    int32_t guide[UWMP_MAX_POPULATION];
    double total;
} uwmp_roulette_t;

/* Scratch of one GA run (caller-owned, no malloc). */
typedef struct {
    uint32_t genome[2][UWMP_MAX_POPULATION];
    double cost[2][UWMP_MAX_POPULATION];
    int32_t parent[UWMP_MAX_POPULATION]; /* the slot each child was copied from */
    double weight[UWMP_MAX_POPULATION];
    uwmp_roulette_t wheel;
} uwmp_ga_work_t;

/* Set up plane `plane` along `axis`, after the cube `prev`, towards goal. */
void uwmp_plane_init(uwmp_plane_t *pl, const uwmp_workspace_t *ws, int axis, int32_t plane,
                     const int32_t prev[3], const double goal_mm[3], const double alpha[3],
                     double clearance_min_mm);

/* F of local cube (u, v); +INFINITY when infeasible. */
double uwmp_plane_cost(const uwmp_plane_t *pl, int32_t u, int32_t v);

/* Grid cube of a candidate key. */
void uwmp_plane_cube(const uwmp_plane_t *pl, uint32_t key, int32_t cube[3]);

/* Run the GA. It stops early, marking cut_by_deadline, when the clock
 * passes deadline_ns (clock may be NULL: no deadline). */
void uwmp_ga_run(const uwmp_plane_t *pl, const uwmp_settings_t *s, uwmp_rng_t *rng,
                 const uwmp_clock_t *clock, int64_t deadline_ns, uwmp_ga_work_t *work,
                 uwmp_plane_result_t *out);

/* The exact reference: F over every cube of the plane, ranked. */
void uwmp_plane_exact(const uwmp_plane_t *pl, uwmp_plane_result_t *out);
/* The same, reading clock once a row: stops at deadline_ns (clock NULL:
 * never) with cut_by_deadline set and the rows scanned so far ranked. */
void uwmp_plane_exact_until(const uwmp_plane_t *pl, const uwmp_clock_t *clock, int64_t deadline_ns,
                            uwmp_plane_result_t *out);

/* ---- the operators, exposed for their tests ---- */

/* Two-point crossover: bits [cut1, cut2) of a and b are exchanged. */
void uwmp_ga_crossover(uint32_t a, uint32_t b, int cut1, int cut2, uint32_t *child_a, uint32_t *child_b);

/* Flip each of the bits low bits of n genomes with probability pm, by
 * geometric skips between flips. Returns the number of flips. */
int64_t uwmp_ga_mutate(uint32_t *genome, int32_t n, int bits, double pm, uwmp_rng_t *rng);

/* Selection weights of n costs (see above); returns their sum (> 0). */
double uwmp_ga_weights(const double *cost, int32_t n, double *weight);

/* Lay out the wheel for n weights summing to total (> 0). */
void uwmp_roulette_build(uwmp_roulette_t *wheel, const double *weight, int32_t n, double total);

/* One spin: index i with probability weight_i / total. */
int32_t uwmp_roulette_spin(const uwmp_roulette_t *wheel, int32_t n, uwmp_rng_t *rng);

#endif /* UWMP_GA_H */
