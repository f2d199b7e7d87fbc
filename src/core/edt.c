#include <math.h>

#include "uwmp/config.h"
#include "uwmp/workspace.h"
#include "edt.h"

#define GATHER 16 /* lines transformed together: one 64-byte cache line of uint32 */

void uwmp_edt_line(uint32_t *f, int32_t n, const uwmp_edt_buf_t *buf)
{
    int32_t *pos = buf->pos;
    uint32_t *val = buf->val;
    double *from = buf->from; /* from[j]: where parabola j starts to be lowest */
    int32_t m = 0;
    for (int32_t k = 0; k <= n; k++) {
        const uint32_t left = k > 0 ? f[k - 1] : UWMP_WS_FAR;
        const uint32_t right = k < n ? f[k] : UWMP_WS_FAR;
        const uint32_t h = left < right ? left : right;
        if (h >= UWMP_WS_FAR)
            continue;
        const int32_t u = 2 * k - 1; /* the face between cubes k-1 and k */
        double s = -INFINITY;
        while (m > 0) {
            const double du = (double)u, dv = (double)pos[m - 1];
            s = ((double)h + du * du - ((double)val[m - 1] + dv * dv)) / (2.0 * (du - dv));
            if (s <= from[m - 1])
                m--;
            else
                break;
        }
        if (m == 0)
            s = -INFINITY;
        pos[m] = u;
        val[m] = h;
        from[m] = s;
        m++;
    }
    if (m == 0)
        return;
    int32_t j = 0;
    for (int32_t p = 0; p < n; p++) {
        const int32_t x = 2 * p;
        while (j + 1 < m && from[j + 1] < (double)x)
            j++;
        const int64_t dx = (int64_t)x - pos[j];
        const uint64_t v = (uint64_t)(dx * dx) + val[j];
        if (v < f[p])
            f[p] = (uint32_t)v;
    }
}

static void transform_rows_x(uint32_t *d, const int32_t dims[3], const int32_t lo[3],
                             const int32_t hi[3], const uwmp_edt_buf_t *buf)
{
    const int32_t n = hi[0] - lo[0] + 1;
    for (int32_t z = lo[2]; z <= hi[2]; z++)
        for (int32_t y = lo[1]; y <= hi[1]; y++)
            uwmp_edt_line(d + ((int64_t)z * dims[1] + y) * dims[0] + lo[0], n, buf);
}

/* Lines along y or z: gathered GATHER at a time over consecutive x, so that
 * every cache line read is used whole. */
static void transform_rows_yz(uint32_t *d, const int32_t dims[3], const int32_t lo[3],
                              const int32_t hi[3], int axis, const uwmp_edt_buf_t *buf)
{
    const int64_t stride[3] = {1, dims[0], (int64_t)dims[0] * dims[1]};
    const int other = axis == 1 ? 2 : 1;
    const int32_t n = hi[axis] - lo[axis] + 1;
    for (int32_t c = lo[other]; c <= hi[other]; c++) {
        for (int32_t x0 = lo[0]; x0 <= hi[0]; x0 += GATHER) {
            const int32_t width = hi[0] - x0 + 1 < GATHER ? hi[0] - x0 + 1 : GATHER;
            uint32_t *base = d + c * stride[other] + lo[axis] * stride[axis] + x0;
            for (int32_t t = 0; t < n; t++) {
                const uint32_t *row = base + t * stride[axis];
                for (int32_t b = 0; b < width; b++)
                    buf->line[b][t] = row[b];
            }
            for (int32_t b = 0; b < width; b++)
                uwmp_edt_line(buf->line[b], n, buf);
            for (int32_t t = 0; t < n; t++) {
                uint32_t *row = base + t * stride[axis];
                for (int32_t b = 0; b < width; b++)
                    row[b] = buf->line[b][t];
            }
        }
    }
}

void uwmp_edt3(uint32_t *d, const int32_t dims[3], const int32_t lo[3], const int32_t hi[3],
               const uwmp_edt_buf_t *buf)
{
    for (int a = 0; a < 3; a++)
        if (hi[a] < lo[a])
            return;
    transform_rows_x(d, dims, lo, hi, buf);
    transform_rows_yz(d, dims, lo, hi, 1, buf);
    transform_rows_yz(d, dims, lo, hi, 2, buf);
}
