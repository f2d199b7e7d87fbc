/* f2 of eq. (1), the obstacle penalty of a cube, computed on demand.
 *
 *     f2(p) = sum over domains d with dist_d(p) < R of R (1 - dist_d / R)^2
 *
 * (R = influence_mm; dist_d from the cube's centre to the nearest point of
 * domain d, workspace.h). Each domain's term is rounded to a unit of
 * R / UWMP_WS_PENALTY_UNITS and the sum saturates at UWMP_WS_PENALTY_MAX
 * units (workspace.h): integer sums do not depend on the order of the
 * domains, so every way of computing it here gives the same bits.
 *
 * Why on demand. The GA (§3) reads f2 only in the planes it searches, one
 * plane at a time. A stored field would take 2 bytes for each of the
 * UWMP_MAX_FIELD_CELLS cells (16 MiB) and would have to be rebuilt, domain
 * by domain, whenever the scene moves. Here a plane's f2 (a "slice", over
 * the field box's cross-section: outside the box f2 is 0) is computed when
 * the GA first asks for it, and kept in a small cache of slices: a search
 * that comes back to a plane (the chain search ranks a plane once for each
 * cube before it) finds it there. Per domain within R of the plane:
 *   - closed form, for a domain of at most UWMP_WS_CLOSED_FORM_ENTRIES
 *     scene entries (its distance is the least over boxes of cubes), over
 *     each row's cells within R only;
 *   - otherwise, when no other domain comes within twice the reach of it
 *     ("isolated"), the distance field itself: wherever this domain's
 *     term is not 0, the nearest obstacle is this domain's;
 *   - otherwise the distance transform of its cubes, restricted to the
 *     plane: along the sweep axis the nearest cube of each column in
 *     closed form, then the two in-plane passes (edt.h). The transform is
 *     separable, so this is exactly the 3-D transform's value there.
 *
 * Memory. One uwmp_penalty_cache_t is about 1 MiB: a pool of 2^18 slice
 * cells (one slice of the largest cross-section, 512 x 512 cubes, or up to
 * UWMP_PENALTY_MAX_SLICES smaller ones: a plan's planes are mostly asked
 * for once each, so more slots would buy little), and the transform's
 * scratch. The caller owns it (the path keeps one). Nothing allocates. */
#ifndef UWMP_PENALTY_H
#define UWMP_PENALTY_H

#include <stdbool.h>
#include <stdint.h>

#include "uwmp/config.h"
#include "uwmp/workspace.h"

#define UWMP_PENALTY_MAX_SLICES 8
/* Domain pairs the cache's reset compares at most to find isolated ones. */
#define UWMP_PENALTY_MAX_ISOLATION_PAIRS (1L << 18)
#define UWMP_PENALTY_SLICE_CELLS ((long)UWMP_MAX_FIELD_AXIS * UWMP_MAX_FIELD_AXIS)
#define UWMP_PENALTY_POOL_CELLS UWMP_PENALTY_SLICE_CELLS /* one largest slice at least */

/* f2 over one plane of the field box, in units of ws->penalty_unit_mm. */
typedef struct {
    int axis;              /* the plane is normal to this axis (0 x, 1 y, 2 z) */
    int32_t plane;         /* grid index along axis */
    int au, av;            /* the plane's two axes, in increasing order */
    int32_t lo_u, lo_v;    /* grid indices of cell 0: the field box's corner */
    int32_t nu, nv;        /* cells along au and av; 0 when the plane misses the field box */
    const uint16_t *units; /* nu * nv, index (v - lo_v) * nu + (u - lo_u) */
} uwmp_penalty_slice_t;

/* The slices of one workspace, and the scratch to compute them. */
typedef struct {
    const uwmp_workspace_t *ws;
    int32_t slot_cells; /* pool cells per slice: the largest cross-section of the field box */
    int32_t num_slots;  /* slices the pool holds, 1 .. UWMP_PENALTY_MAX_SLICES */
    int32_t num_used;
    uwmp_penalty_slice_t slice[UWMP_PENALTY_MAX_SLICES];
    uint64_t last_use[UWMP_PENALTY_MAX_SLICES];
    uint64_t uses;
    int64_t built; /* slices computed since the reset (the rest were found in the cache) */
    bool isolated[UWMP_MAX_DOMAINS]; /* a transform domain no other comes near: f2 from the field */
    uint16_t pool[UWMP_PENALTY_POOL_CELLS];
    uwmp_d2q_t scratch[UWMP_PENALTY_SLICE_CELLS]; /* one domain's squared distances over the plane */
    uint32_t row[UWMP_MAX_FIELD_AXIS];
    uwmp_ws_edt_scratch_t edt;
} uwmp_penalty_cache_t;

/* Empty the cache and tie it to ws (call it whenever ws changes). */
void uwmp_penalty_cache_reset(uwmp_penalty_cache_t *c, const uwmp_workspace_t *ws);

/* The slice of plane `plane` (grid index) normal to `axis`, from the
 * cache or computed now (evicting the least recently used slice). Valid
 * until the next call or reset: a caller keeps one slice at a time. */
const uwmp_penalty_slice_t *uwmp_penalty_slice(uwmp_penalty_cache_t *c, int axis, int32_t plane);

/* f2 of a cube of the slice's plane, units; the cube must lie in the field box. */
static inline uint32_t uwmp_penalty_slice_units(const uwmp_penalty_slice_t *s, const int32_t cube[3])
{
    return s->units[(int64_t)(cube[s->av] - s->lo_v) * s->nu + (cube[s->au] - s->lo_u)];
}

/* f2 of one cube directly, units (0 outside the field box): the same bits
 * as a slice, slower (a large domain costs a pass over its cubes);
 * uwmp_ws_penalty_mm (workspace.h) is this in mm. */
uint32_t uwmp_penalty_units(const uwmp_workspace_t *ws, const int32_t cube[3]);

/* Fill ws->penalty_term, the table of one domain's term by squared
 * distance (uwmp_ws_build calls it). */
void uwmp_penalty_fill_terms(uwmp_workspace_t *ws);

#endif /* UWMP_PENALTY_H */
