/* The workspace of cubes (paper §2, Fig. 1-2): the grid over the scene's
 * bounds, the obstacle cubes, the obstacle domains, and O(1) distance
 * queries for the GA (§3) and the link checks (§4).
 *
 * Distances. Every distance here is measured from a point (for a cube: its
 * centre, where the tip passes, §3) to the nearest point of the nearest
 * obstacle cube, taken as the closed box it covers. So an obstacle cube is
 * at 0, its face neighbour at cube_mm/2, its edge neighbour at
 * cube_mm*sqrt(2)/2, and a cube n cubes away along an axis at
 * (n - 1/2) * cube_mm.
 *
 * Storage. Per-cube data exist only in the field box: the box holding every
 * obstacle cube, grown by range_mm on each side and clipped to the grid.
 * Outside it every cube is free and at least range_mm from any obstacle.
 * Distances are exact below range_mm and reported as range_mm (meaning "at
 * least that") beyond it. So scene-load time grows with the obstacles'
 * extent, not with the size of the workspace.
 *
 * Saturation. A stored d2q never exceeds d2q_cap, the smallest d2q at
 * range_mm (uwmp_ws_d2q_threshold(range_mm)): every query treats a value
 * at or above it as "at least range_mm", so the cap changes no answer, and
 * a cell's value then depends only on the obstacles within range_mm, which
 * is what lets uwmp_ws_update touch only the region an edit reaches.
 *
 * Memory. One uwmp_workspace_t is about 2 bytes x UWMP_MAX_FIELD_CELLS:
 * cell (a free cell's d2q, or an obstacle cell's domain: its distance is
 * 0, so one 16-bit value holds either; the build uses it as its scratch).
 * The f2 penalty of eq. (1) is not stored: penalty.h computes it plane by
 * plane from the domains and their scene entries kept here. The caller
 * owns the workspace (a static instance in a program). Nothing allocates.
 * A stored d2q never exceeds d2q_cap, which must be below
 * UWMP_WS_LABEL_BASE: range_mm below 124 cubes at 16 bits (cube_mm >=
 * 1.62 mm at the default 200 mm range). A scene with smaller cubes is
 * refused with a capacity fault naming cube_mm, unless uwmp is built with
 * -DUWMP_D2Q_BITS=32 (4 bytes a cell, any cube size). */
#ifndef UWMP_WORKSPACE_H
#define UWMP_WORKSPACE_H

#include <math.h>
#include <stdbool.h>
#include <stdint.h>

#include "uwmp/config.h"
#include "uwmp/error.h"
#include "uwmp/scene.h"

#define UWMP_DEFAULT_RANGE_MM \
    200.0 /* distances are exact below this: the link clearance bound needs R of g2 (100 mm) + the largest link radius (60 mm) + its slack */
#define UWMP_DEFAULT_INFLUENCE_MM 100.0 /* R of the f2 penalty, eq. (1) */

/* The field box's faces lie on multiples of this many cubes (when the
 * rounded box fits the capacities), so that a small move of an obstacle
 * keeps the layout and uwmp_ws_update can work in place. */
#define UWMP_WS_FIELD_BLOCK 16
/* uwmp_ws_update falls back to a full build beyond these: boxes changed,
 * entries (boxes and cubes) near one changed region. */
#define UWMP_WS_UPDATE_MAX_CHANGES 16
#define UWMP_WS_UPDATE_MAX_NEAR 256
/* A domain made of at most this many scene entries gets its penalty
 * distances in closed form (one box of cubes is one formula), a larger one
 * from a distance transform of its cubes. */
#define UWMP_WS_CLOSED_FORM_ENTRIES 4
/* The penalty is in fixed point: UWMP_WS_PENALTY_UNITS units make
 * R (one domain's term at contact), each domain's term is rounded to a
 * unit (R / 4096: 0.024 mm at R = 100 mm, far below a cube), and the sum
 * saturates at 65535 units (16 R: sixteen domains at contact, which only
 * a lattice of tiny domains reaches). Integer sums do not depend on the
 * order of the domains, so every way of computing it agrees to the bit. */
#define UWMP_WS_PENALTY_UNITS 4096
#define UWMP_WS_PENALTY_MAX 0xffffu
/* The penalty's per-domain term is tabled for squared distances below
 * this (quarter units: at 10 mm cubes and R = 100 mm, 400 are needed). */
#define UWMP_WS_PENALTY_TERMS 4096

/* Distances in mm of the squared distances below this are tabled (the
 * link checks take one per field lookup). */
#define UWMP_WS_DIST_TABLE 4096

/* Scratch of the distance transform (src/core/edt.h): 16 gather lines
 * and one line's lower envelope of parabolas. */
typedef struct {
    uint32_t line[16][UWMP_MAX_FIELD_AXIS];
    int32_t pos[UWMP_MAX_FIELD_AXIS + 2];
    uint32_t val[UWMP_MAX_FIELD_AXIS + 2];
    int64_t from_num[UWMP_MAX_FIELD_AXIS + 2];
    int64_t from_den[UWMP_MAX_FIELD_AXIS + 2];
} uwmp_ws_edt_scratch_t;

/* A scene entry (a box, or an explicit cube) as a range of grid cubes,
 * inclusive, and the domain it lies in (its cubes are connected). */
typedef struct {
    int32_t lo[3], hi[3];
    int32_t domain;
} uwmp_ws_entry_t;

/* Squared distances are kept in quarter-cube units: d2q = (2 d / cube_mm)^2,
 * an exact integer for every cube centre. UWMP_WS_FAR marks "beyond" in
 * queries (it is never stored). */
#define UWMP_WS_FAR 0x3fffffffu

/* The stored type of a squared distance (see Memory above). */
#ifndef UWMP_D2Q_BITS
#define UWMP_D2Q_BITS 16
#endif
#if UWMP_D2Q_BITS == 16
typedef uint16_t uwmp_d2q_t;
#define UWMP_WS_STORED_MAX 0xffffu
#elif UWMP_D2Q_BITS == 32
typedef uint32_t uwmp_d2q_t;
#define UWMP_WS_STORED_MAX 0xffffffffu
#else
#error "UWMP_D2Q_BITS must be 16 or 32"
#endif
/* A field cell stores a free cube's d2q (at most UWMP_WS_D2Q_STORE_MAX),
 * or UWMP_WS_LABEL_BASE + d for an obstacle cube of domain d (its d2q is
 * 0); UWMP_WS_STORED_MAX marks an obstacle cube not yet given a domain
 * while a workspace is built. */
#define UWMP_WS_LABEL_BASE (UWMP_WS_STORED_MAX - (uint32_t)UWMP_MAX_DOMAINS)
#define UWMP_WS_D2Q_STORE_MAX (UWMP_WS_LABEL_BASE - 1u) /* the largest d2q_cap a field holds */
_Static_assert(UWMP_WS_LABEL_BASE > 40000u, "a 16-bit cell keeps room for d2q next to the labels");

/* The part of a squared distance along one axis, quarter units, from a
 * cube centre at index v to a range of cubes [lo, hi] n cubes away (0
 * inside): (2n - 1)^2. */
static inline uint32_t uwmp_ws_axis_d2q(int32_t v, int32_t lo, int32_t hi)
{
    const int32_t n = v < lo ? lo - v : (v > hi ? v - hi : 0);
    return n == 0 ? 0u : (uint32_t)(2 * n - 1) * (uint32_t)(2 * n - 1);
}

/* Lower row[u - o] for u in [first, last] to base + the along-row part of
 * the squared distance to the cube range [lo, hi] (indices on the row's
 * own axis, in the same frame as u). Three runs: before the range
 * ((2n - 1)^2, n = lo - u), over it (0), after it (n = u - hi), written
 * out so that the loops have no branch. */
static inline void uwmp_ws_row_min_range(uint32_t *row, int32_t o, int32_t first, int32_t last,
                                         int32_t lo, int32_t hi, uint32_t base)
{
    for (int32_t u = first; u <= last && u < lo; u++) {
        const uint32_t g = (uint32_t)(2 * (lo - u) - 1), q = base + g * g;
        row[u - o] = q < row[u - o] ? q : row[u - o];
    }
    for (int32_t u = first > lo ? first : lo; u <= last && u <= hi; u++)
        row[u - o] = base < row[u - o] ? base : row[u - o];
    for (int32_t u = first > hi + 1 ? first : hi + 1; u <= last; u++) {
        const uint32_t g = (uint32_t)(2 * (u - hi) - 1), q = base + g * g;
        row[u - o] = q < row[u - o] ? q : row[u - o];
    }
}

/* The d2q of a stored cell (0 for an obstacle), and whether it is one. */
static inline uint32_t uwmp_ws_cell_d2q(uwmp_d2q_t v)
{
    return v >= UWMP_WS_LABEL_BASE ? 0u : (uint32_t)v;
}
static inline bool uwmp_ws_cell_is_obstacle(uwmp_d2q_t v)
{
    return v >= UWMP_WS_LABEL_BASE;
}

/* Per-scene options of the distance data. */
typedef struct {
    double range_mm;     /* exact distances below this, mm; > 0 */
    double influence_mm; /* the f2 penalty of a domain is 0 at and beyond this, mm; <= range_mm */
} uwmp_ws_options_t;

/* A 26-connected component of obstacle cubes (Fig. 2). */
typedef struct {
    int32_t lo[3], hi[3]; /* bounding box, grid indices, inclusive */
    int32_t first_cube;   /* its cubes: ws->cubes[first_cube .. + num_cubes) */
    int32_t num_cubes;
    int32_t first_surface; /* its outer cubes: ws->surface[first_surface .. + num_surface) */
    int32_t num_surface;
} uwmp_domain_t;

typedef struct {
    /* The grid: cube (i, j, k) spans [i*c, (i+1)*c) x ... mm, c = cube_mm. */
    double cube_mm;
    int32_t grid_lo[3], grid_hi[3]; /* index range, inclusive */
    uwmp_ws_options_t options;

    /* The field box, in grid indices; dims may be 0 (no obstacles). */
    int32_t field_lo[3];
    int32_t field_dims[3];
    int64_t field_cells;
    int32_t obstacle_lo[3], obstacle_hi[3]; /* bounding box of the obstacle cubes, grid indices */
    uint32_t d2q_cap;                       /* stored d2q values are at most this (see above) */

    int32_t num_boxes_outside; /* boxes that lie wholly outside the grid */
    int32_t num_cubes;         /* distinct obstacle cubes */
    int32_t num_surface;       /* outer cubes: a free face neighbour in the grid */
    int32_t num_domains;
    uwmp_domain_t domains[UWMP_MAX_DOMAINS];
    int32_t cubes[UWMP_MAX_OBSTACLE_CUBES];   /* field indices, grouped by domain */
    int32_t surface[UWMP_MAX_OBSTACLE_CUBES]; /* field indices, grouped by domain */

    /* Per field cell (index (z * ny + y) * nx + x, local coordinates):
     * free, the squared distance to any obstacle, quarter units, at most
     * d2q_cap; obstacle, UWMP_WS_LABEL_BASE + its domain (see above). */
    uwmp_d2q_t cell[UWMP_MAX_FIELD_CELLS];

    /* What f2 of eq. (1) is computed from (penalty.h): per domain its
     * scene entries (when it has at most UWMP_WS_CLOSED_FORM_ENTRIES; the
     * count stops at one more), and one domain's term by d2q. */
    int32_t domain_entries[UWMP_MAX_DOMAINS];
    uwmp_ws_entry_t domain_entry[UWMP_MAX_DOMAINS][UWMP_WS_CLOSED_FORM_ENTRIES];
    double penalty_unit_mm;                       /* influence_mm / UWMP_WS_PENALTY_UNITS */
    double dist_mm[UWMP_WS_DIST_TABLE];           /* sqrt(q) * 0.5 * cube_mm: uwmp_ws_d2q_mm's table */
    uint16_t penalty_term[UWMP_WS_PENALTY_TERMS]; /* one domain's f2 term by d2q, units (penalty.c) */
    int32_t penalty_terms;

    /* Scratch of the build, not meaningful between calls. */
    uwmp_ws_edt_scratch_t edt;
} uwmp_workspace_t;

/* Defaults: range 200 mm, influence 100 mm. */
void uwmp_ws_options_default(uwmp_ws_options_t *options);

/* Build the workspace of a scene: validate it (uwmp_scene_validate), mark
 * the obstacle cubes, find the domains and their outer cubes and entries,
 * compute the distance field. options may be NULL for the defaults.
 * Fails (UWMP_ERR_CAPACITY, naming the field) when the obstacles exceed a
 * UWMP_MAX_* capacity; the workspace is then empty but usable. */
uwmp_err_t uwmp_ws_build(uwmp_workspace_t *ws, const uwmp_scene_t *scene,
                         const uwmp_ws_options_t *options, uwmp_fault_t *fault);

/* Bring a workspace built from old_scene (with the same options; options
 * may be NULL for the defaults) up to date with scene. When the two differ
 * only by a few boxes (moved, added, removed: at most
 * UWMP_WS_UPDATE_MAX_CHANGES; the explicit cubes and the frame unchanged),
 * the field is moved in place when the field box changes, and only the
 * region within range_mm of the changed cubes is recomputed; the domains
 * and their entries are found again (f2 follows from them, penalty.h). The
 * result is bit for bit what uwmp_ws_build(ws, scene) gives, which it
 * falls back to otherwise. *incremental (may be NULL) says which was done.
 * Errors as uwmp_ws_build. */
uwmp_err_t uwmp_ws_update(uwmp_workspace_t *ws, const uwmp_scene_t *old_scene, const uwmp_scene_t *scene,
                          const uwmp_ws_options_t *options, bool *incremental, uwmp_fault_t *fault);

/* ---- cubes and points ---- */

bool uwmp_ws_in_grid(const uwmp_workspace_t *ws, const int32_t cube[3]);
void uwmp_ws_cube_centre_mm(const uwmp_workspace_t *ws, const int32_t cube[3], double p_mm[3]);
/* The cube that holds p (half-open spans); false when outside the grid. */
bool uwmp_ws_cube_of_point(const uwmp_workspace_t *ws, const double p_mm[3], int32_t cube[3]);

/* ---- O(1) queries (the GA's hot path) ---- */

/* Field index of a grid cube, or -1 outside the field box. */
static inline int64_t uwmp_ws_field_index(const uwmp_workspace_t *ws, const int32_t cube[3])
{
    const uint32_t x = (uint32_t)(cube[0] - ws->field_lo[0]);
    const uint32_t y = (uint32_t)(cube[1] - ws->field_lo[1]);
    const uint32_t z = (uint32_t)(cube[2] - ws->field_lo[2]);
    if (x >= (uint32_t)ws->field_dims[0] || y >= (uint32_t)ws->field_dims[1] ||
        z >= (uint32_t)ws->field_dims[2])
        return -1;
    return ((int64_t)z * ws->field_dims[1] + y) * ws->field_dims[0] + x;
}

/* Squared distance from the cube's centre to the nearest obstacle, in
 * quarter-cube units; d2q_cap or UWMP_WS_FAR when at least range_mm away. */
static inline uint32_t uwmp_ws_d2q(const uwmp_workspace_t *ws, const int32_t cube[3])
{
    const int64_t i = uwmp_ws_field_index(ws, cube);
    return i < 0 ? UWMP_WS_FAR : uwmp_ws_cell_d2q(ws->cell[i]);
}

/* A squared distance d2q (< UWMP_WS_FAR) in mm, sqrt(d2q) * 0.5 * cube_mm
 * to the bit, from a table for small values. */
static inline double uwmp_ws_d2q_mm(const uwmp_workspace_t *ws, uint32_t d2q)
{
    return d2q < UWMP_WS_DIST_TABLE ? ws->dist_mm[d2q] : sqrt((double)d2q) * 0.5 * ws->cube_mm;
}

/* The smallest d2q value at which a cube centre is at least mm from every
 * obstacle: compare d2q >= this instead of taking square roots. */
uint32_t uwmp_ws_d2q_threshold(const uwmp_workspace_t *ws, double mm);

bool uwmp_ws_is_obstacle(const uwmp_workspace_t *ws, const int32_t cube[3]);
/* Domain of an obstacle cube (0-based), or -1 for a free cube. */
int32_t uwmp_ws_domain_of(const uwmp_workspace_t *ws, const int32_t cube[3]);

/* Distance from the cube's centre to the nearest obstacle, mm, capped at
 * range_mm. */
double uwmp_ws_clearance_mm(const uwmp_workspace_t *ws, const int32_t cube[3]);

/* The obstacle term f2 of eq. (1) at the cube's centre, summed over every
 * domain d (the paper: "sum ... each obstacle domain"):
 *     f2 = sum_d R * (1 - dist_d / R)^2   for dist_d < R, else 0,
 * R = influence_mm, dist_d the distance to domain d. It is R at contact
 * and falls smoothly to 0 at R, so minimising F keeps the tip away. mm;
 * each term rounded to R / UWMP_WS_PENALTY_UNITS, the sum saturated at
 * UWMP_WS_PENALTY_MAX units (see above). Computed on the spot
 * (penalty.c); the GA takes whole planes of it from penalty.h's cache. */
double uwmp_ws_penalty_mm(const uwmp_workspace_t *ws, const int32_t cube[3]);

/* A lower bound of the distance from any point p to the nearest obstacle
 * cube, mm, capped at range_mm: the distance at the centre of p's cube
 * minus |p - centre| (distances are 1-Lipschitz). Exact at cube centres;
 * never above the truth; low by at most cube_mm * sqrt(3). */
double uwmp_ws_point_clearance_mm(const uwmp_workspace_t *ws, const double p_mm[3]);

/* ---- exact references (O(outer cubes); for tests and checks) ---- */

/* Distance from p to the nearest cube of domain d, mm, uncapped. */
double uwmp_ws_point_domain_distance_mm(const uwmp_workspace_t *ws, const double p_mm[3], int32_t d);
/* Distance from p to the nearest obstacle cube, mm, uncapped; a large
 * value (1e300) when there are no obstacles. */
double uwmp_ws_point_distance_mm(const uwmp_workspace_t *ws, const double p_mm[3]);
/* The same from a cube's centre to domain d. */
double uwmp_ws_domain_distance_mm(const uwmp_workspace_t *ws, const int32_t cube[3], int32_t d);

/* Grid indices of field cell i. */
void uwmp_ws_field_cube(const uwmp_workspace_t *ws, int32_t i, int32_t cube[3]);

#endif /* UWMP_WORKSPACE_H */
