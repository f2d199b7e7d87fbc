/* Private: exact distance transform for the workspace's distance fields.
 *
 * The metric is the one of workspace.h: from a cube centre to the nearest
 * point of an obstacle cube's box. Per axis that is h(n) = 0 for n = 0 and
 * (|n| - 1/2)^2 cubes^2 otherwise. In quarter-cube units (x4) h is the
 * integer (2|n| - 1)^2, and the squared 3-D distance is the sum over axes,
 * so it is computed exactly, one axis at a time, as three 1-D passes
 * (Felzenszwalb and Huttenlocher, "Distance Transforms of Sampled
 * Functions", 2012).
 *
 * One pass must give out(p) = min_q f(q) + h(p - q). For q != p the nearest
 * point of cube q's span is one of its faces, at positions 2q - 1 and
 * 2q + 1 in half-cube units, so h(p - q) = (2p - face)^2 for the face
 * between p and q. The pass therefore takes the lower envelope of the
 * parabolas (x - e)^2 + F(e), one per face e between cubes k - 1 and k with
 * F(e) = min(f(k-1), f(k)), evaluates it at x = 2p, and keeps f(p) itself
 * where that is smaller (the n = 0 case). The extra values that a face
 * offers the far side of its own cube are never below the true minimum,
 * so the result is exact, in O(n) per line. */
#ifndef UWMP_EDT_H
#define UWMP_EDT_H

#include <stdbool.h>
#include <stdint.h>

#include "uwmp/config.h"
#include "uwmp/workspace.h"

typedef struct {
    uint32_t (*line)[UWMP_MAX_FIELD_AXIS]; /* 16 gather lines */
    int32_t *pos;                          /* UWMP_MAX_FIELD_AXIS + 2 each */
    uint32_t *val;
    int64_t *from_num; /* where each parabola starts to be lowest, num/den */
    int64_t *from_den;
    uint32_t cap; /* saturation, 1 .. UWMP_WS_D2Q_STORE_MAX: values at or above it come out as cap
                     (0 only for uwmp_edt_line: no saturation) */
} uwmp_edt_buf_t;

/* The buffers of a transform in scratch s, saturated at cap. */
static inline uwmp_edt_buf_t uwmp_edt_buf(uwmp_ws_edt_scratch_t *s, uint32_t cap)
{
    return (uwmp_edt_buf_t){s->line, s->pos, s->val, s->from_num, s->from_den, cap};
}

/* Transform, in place, the sub-box [lo, hi] (inclusive, local indices) of
 * an nx*ny*nz array d, saturated at buf->cap: on entry exactly 0 at
 * sources and buf->cap elsewhere (the first pass relies on it), on return
 * min(cap, the squared distance to the nearest source in the sub-box),
 * quarter units. Saturating every pass instead of only the last gives the
 * same values (a height at or above cap can only give values at or above
 * it, and h(0) = 0), which is what lets the values be stored in 16 bits. */
void uwmp_edt3(uwmp_d2q_t *d, const int32_t dims[3], const int32_t lo[3], const int32_t hi[3],
               const uwmp_edt_buf_t *buf);

/* The same when every source lies in [src_lo, src_hi] (inside [lo, hi]):
 * rows along x with no source stay at cap after the first pass and
 * z-slices with no source after the second, so those passes visit only
 * the sources' rows and slices. Same result, less work. */
void uwmp_edt3_sources(uwmp_d2q_t *d, const int32_t dims[3], const int32_t lo[3], const int32_t hi[3],
                       const int32_t src_lo[3], const int32_t src_hi[3], const uwmp_edt_buf_t *buf);

/* Transform, in place, an nx*ny array d (row-major, x fastest) of any
 * values at most buf->cap: on return min(cap, min over q of d(q) + the
 * squared distance from p to q's cube, quarter units). Both passes take
 * general heights, so d may hold the squared distances along a third axis
 * (penalty.c: a plane of a 3-D transform). Rows outside [row_lo, row_hi]
 * must be all cap (no source): the first pass skips them. */
void uwmp_edt2(uwmp_d2q_t *d, int32_t nx, int32_t ny, int32_t row_lo, int32_t row_hi,
               const uwmp_edt_buf_t *buf);

/* One 1-D pass over n contiguous values (exposed for tests); true when
 * some value was lowered. */
bool uwmp_edt_line(uint32_t *f, int32_t n, const uwmp_edt_buf_t *buf);

#endif
