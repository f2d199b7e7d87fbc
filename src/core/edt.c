#include "uwmp/config.h"
#include "uwmp/workspace.h"
#include "edt.h"

#define GATHER 16 /* lines transformed together: one 64-byte cache line of the uint32 gather lines */

/* The parabola of face e (position u = 2k - 1) with height h, and where it
 * starts to be the lowest of the envelope: at the rational num / den
 * (den > 0), kept exactly in integers so that no division is needed. */
bool uwmp_edt_line(uint32_t *f, int32_t n, const uwmp_edt_buf_t *buf)
{
    int32_t *pos = buf->pos;
    uint32_t *val = buf->val;
    int64_t *num = buf->from_num;
    int64_t *den = buf->from_den;
    int32_t m = 0;
    /* Under saturation a height at or above the cap can only give values
     * at or above it: such parabolas are left out. */
    const uint32_t far = buf->cap ? buf->cap : UWMP_WS_FAR;
    for (int32_t k = 0; k <= n; k++) {
        const uint32_t left = k > 0 ? f[k - 1] : UWMP_WS_FAR;
        const uint32_t right = k < n ? f[k] : UWMP_WS_FAR;
        const uint32_t h = left < right ? left : right;
        if (h >= far)
            continue;
        const int64_t u = 2 * k - 1;
        int64_t sn = 0, sd = 1;
        while (m > 0) {
            /* Intersection with the top parabola (position v, height g):
             * s = ((h + u^2) - (g + v^2)) / (2 (u - v)). Pop it while s is
             * at or left of where it starts (s <= num/den). */
            const int64_t v = pos[m - 1];
            sn = ((int64_t)h + u * u) - ((int64_t)val[m - 1] + v * v);
            sd = 2 * (u - v);
            if (m > 1 && sn * den[m - 1] <= num[m - 1] * sd)
                m--;
            else
                break;
        }
        pos[m] = (int32_t)u;
        val[m] = h;
        num[m] = m == 0 ? INT64_MIN / 4 : sn; /* -infinity for the first */
        den[m] = m == 0 ? 1 : sd;
        m++;
    }
    if (m == 0)
        return false;
    bool changed = false;
    int32_t j = 0;
    for (int32_t p = 0; p < n; p++) {
        const int64_t x = 2 * p;
        while (j + 1 < m && num[j + 1] < x * den[j + 1])
            j++;
        const int64_t dx = x - pos[j];
        const uint64_t v = (uint64_t)(dx * dx) + val[j];
        if (v < f[p]) {
            f[p] = (uint32_t)v;
            changed = true;
        }
    }
    return changed;
}

/* The first pass sees only sources (0) and cap, so it is the distance to
 * the nearest source along the line, at most cap: two sweeps, no envelope. */
static void binary_line(uwmp_d2q_t *f, int32_t n, uint32_t cap)
{
    int32_t last = -1;
    for (int32_t p = 0; p < n; p++) {
        if (f[p] == 0)
            last = p;
        else if (last >= 0) {
            const uint32_t g = (uint32_t)(2 * (p - last) - 1);
            f[p] = (uwmp_d2q_t)(g * g < cap ? g * g : cap);
        }
    }
    last = -1;
    for (int32_t p = n - 1; p >= 0; p--) {
        if (f[p] == 0)
            last = p;
        else if (last >= 0) {
            const uint32_t g = (uint32_t)(2 * (last - p) - 1);
            if (g * g < f[p])
                f[p] = (uwmp_d2q_t)(g * g);
        }
    }
}

/* Rows along x over [lo[0], hi[0]], for y and z in [ylo, yhi] x [zlo, zhi]. */
static void transform_rows_x(uwmp_d2q_t *d, const int32_t dims[3], const int32_t lo[3],
                             const int32_t hi[3], const int32_t rows_lo[3], const int32_t rows_hi[3],
                             uint32_t cap)
{
    const int32_t n = hi[0] - lo[0] + 1;
    for (int32_t z = rows_lo[2]; z <= rows_hi[2]; z++)
        for (int32_t y = rows_lo[1]; y <= rows_hi[1]; y++)
            binary_line(d + ((int64_t)z * dims[1] + y) * dims[0] + lo[0], n, cap);
}

/* Lines along y or z: gathered GATHER at a time over consecutive x, so that
 * every cache line read is used whole. Every value stays at most cap, so
 * only lowered lines are written back. */
static void transform_rows_yz(uwmp_d2q_t *d, const int32_t dims[3], const int32_t lo[3],
                              const int32_t hi[3], int axis, int32_t other_lo, int32_t other_hi,
                              const uwmp_edt_buf_t *buf)
{
    const int64_t stride[3] = {1, dims[0], (int64_t)dims[0] * dims[1]};
    const int other = axis == 1 ? 2 : 1;
    const int32_t n = hi[axis] - lo[axis] + 1;
    for (int32_t c = other_lo; c <= other_hi; c++) {
        for (int32_t x0 = lo[0]; x0 <= hi[0]; x0 += GATHER) {
            const int32_t width = hi[0] - x0 + 1 < GATHER ? hi[0] - x0 + 1 : GATHER;
            uwmp_d2q_t *base = d + c * stride[other] + lo[axis] * stride[axis] + x0;
            for (int32_t t = 0; t < n; t++) {
                const uwmp_d2q_t *row = base + t * stride[axis];
                for (int32_t b = 0; b < width; b++)
                    buf->line[b][t] = row[b];
            }
            bool changed = false;
            for (int32_t b = 0; b < width; b++)
                changed = uwmp_edt_line(buf->line[b], n, buf) || changed;
            for (int32_t t = 0; t < n && changed; t++) {
                uwmp_d2q_t *row = base + t * stride[axis];
                for (int32_t b = 0; b < width; b++)
                    row[b] = (uwmp_d2q_t)buf->line[b][t]; /* lowered values only: below cap */
            }
        }
    }
}

void uwmp_edt3_sources(uwmp_d2q_t *d, const int32_t dims[3], const int32_t lo[3], const int32_t hi[3],
                       const int32_t src_lo[3], const int32_t src_hi[3], const uwmp_edt_buf_t *buf)
{
    for (int a = 0; a < 3; a++)
        if (hi[a] < lo[a] || src_hi[a] < src_lo[a])
            return;
    transform_rows_x(d, dims, lo, hi, src_lo, src_hi, buf->cap);
    transform_rows_yz(d, dims, lo, hi, 1, src_lo[2], src_hi[2], buf); /* slices with a source */
    transform_rows_yz(d, dims, lo, hi, 2, lo[1], hi[1], buf);
}

void uwmp_edt3(uwmp_d2q_t *d, const int32_t dims[3], const int32_t lo[3], const int32_t hi[3],
               const uwmp_edt_buf_t *buf)
{
    uwmp_edt3_sources(d, dims, lo, hi, lo, hi, buf);
}

void uwmp_edt2(uwmp_d2q_t *d, int32_t nx, int32_t ny, int32_t row_lo, int32_t row_hi,
               const uwmp_edt_buf_t *buf)
{
    if (nx <= 0 || ny <= 0)
        return;
    uint32_t *line = buf->line[0];
    row_lo = row_lo > 0 ? row_lo : 0;
    row_hi = row_hi < ny - 1 ? row_hi : ny - 1;
    for (int32_t y = row_lo; y <= row_hi; y++) {
        uwmp_d2q_t *row = d + (int64_t)y * nx;
        for (int32_t x = 0; x < nx; x++)
            line[x] = row[x];
        if (uwmp_edt_line(line, nx, buf))
            for (int32_t x = 0; x < nx; x++)
                row[x] = (uwmp_d2q_t)line[x]; /* lowered values only: below cap */
    }
    const int32_t dims[3] = {nx, ny, 1}, lo[3] = {0, 0, 0}, hi[3] = {nx - 1, ny - 1, 0};
    transform_rows_yz(d, dims, lo, hi, 1, 0, 0, buf);
}
