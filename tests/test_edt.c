/* The 1-D and 3-D distance transforms against brute force. */
#include <stdlib.h>

#include "support/uwmp_test.h"
#include "uwmp/rng.h"
#include "uwmp/workspace.h"
#include "edt.h"

static uint32_t line_buf[16][UWMP_MAX_FIELD_AXIS];
static int32_t pos[UWMP_MAX_FIELD_AXIS + 2];
static uint32_t val[UWMP_MAX_FIELD_AXIS + 2];
static int64_t from_num[UWMP_MAX_FIELD_AXIS + 2], from_den[UWMP_MAX_FIELD_AXIS + 2];
static const uwmp_edt_buf_t buf = {line_buf, pos, val, from_num, from_den, 0};

/* h(n) in quarter units: 0 for n = 0, (2|n| - 1)^2 otherwise. */
static uint64_t h(int64_t n)
{
    if (n == 0)
        return 0;
    const int64_t m = 2 * llabs(n) - 1;
    return (uint64_t)(m * m);
}

static void test_line_matches_brute_force(void **state)
{
    (void)state;
    uwmp_rng_t rng;
    uwmp_rng_seed(&rng, 3);
    uint32_t f[300], out[300];
    for (int trial = 0; trial < 2000; trial++) {
        const int32_t n = 1 + (int32_t)uwmp_rng_below(&rng, 300);
        for (int32_t i = 0; i < n; i++) {
            const uint32_t r = uwmp_rng_below(&rng, 10);
            f[i] = r < 6 ? UWMP_WS_FAR : uwmp_rng_below(&rng, r < 8 ? 4 : 20000);
        }
        for (int32_t p = 0; p < n; p++) {
            uint64_t best = UWMP_WS_FAR;
            for (int32_t q = 0; q < n; q++)
                if (f[q] < UWMP_WS_FAR && f[q] + h(p - q) < best)
                    best = f[q] + h(p - q);
            out[p] = (uint32_t)best;
        }
        uwmp_edt_line(f, n, &buf);
        for (int32_t p = 0; p < n; p++)
            assert_int_equal(f[p], out[p]);
    }
}

/* A line with no source stays all FAR; a single source gives h. */
static void test_line_edge_cases(void **state)
{
    (void)state;
    uint32_t f[5] = {UWMP_WS_FAR, UWMP_WS_FAR, UWMP_WS_FAR, UWMP_WS_FAR, UWMP_WS_FAR};
    uwmp_edt_line(f, 5, &buf);
    for (int i = 0; i < 5; i++)
        assert_int_equal(f[i], UWMP_WS_FAR);
    f[2] = 0;
    uwmp_edt_line(f, 5, &buf);
    const uint32_t expect[5] = {9, 1, 0, 1, 9};
    for (int i = 0; i < 5; i++)
        assert_int_equal(f[i], expect[i]);
    uint32_t one = 7;
    uwmp_edt_line(&one, 1, &buf);
    assert_int_equal(one, 7);
}

/* The 3-D transform over a sub-box only sees sources inside it, and
 * gives min(cap, the exact value). */
static void check_3d_sub_box(uint32_t cap)
{
    const uwmp_edt_buf_t b3 = {line_buf, pos, val, from_num, from_den, cap};
    enum { NX = 23, NY = 17, NZ = 19 };
    static uwmp_d2q_t d[NX * NY * NZ];
    uwmp_rng_t rng;
    uwmp_rng_seed(&rng, 8);
    for (int trial = 0; trial < 20; trial++) {
        for (int i = 0; i < NX * NY * NZ; i++)
            d[i] = uwmp_rng_below(&rng, 200) == 0 ? 0 : (uwmp_d2q_t)cap;
        const int32_t dims[3] = {NX, NY, NZ};
        const int32_t lo[3] = {2, 1, 3}, hi[3] = {NX - 3, NY - 1, NZ - 5};
        static uwmp_d2q_t src[NX * NY * NZ];
        for (int i = 0; i < NX * NY * NZ; i++)
            src[i] = d[i];
        uwmp_edt3(d, dims, lo, hi, &b3);
        for (int32_t z = 0; z < NZ; z++)
            for (int32_t y = 0; y < NY; y++)
                for (int32_t x = 0; x < NX; x++) {
                    const int i = (z * NY + y) * NX + x;
                    const bool inside = x >= lo[0] && x <= hi[0] && y >= lo[1] && y <= hi[1] &&
                                        z >= lo[2] && z <= hi[2];
                    if (!inside) {
                        assert_int_equal(d[i], src[i]); /* untouched */
                        continue;
                    }
                    uint64_t best = cap; /* no source in the sub-box: the cap */
                    for (int32_t qz = lo[2]; qz <= hi[2]; qz++)
                        for (int32_t qy = lo[1]; qy <= hi[1]; qy++)
                            for (int32_t qx = lo[0]; qx <= hi[0]; qx++)
                                if (src[(qz * NY + qy) * NX + qx] == 0) {
                                    const uint64_t v = h(x - qx) + h(y - qy) + h(z - qz);
                                    best = v < best ? v : best;
                                }
                    assert_int_equal(d[i], best);
                }
    }
}

/* A cap above every value of the box (3 * (2 * 23)^2 = 6348): exact. */
static void test_3d_sub_box(void **state)
{
    (void)state;
    check_3d_sub_box(60000u);
}

/* A cap inside the range of values: saturated, exact below it. */
static void test_3d_sub_box_saturated(void **state)
{
    (void)state;
    check_3d_sub_box(37u);
    check_3d_sub_box(1u);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_line_matches_brute_force),
        cmocka_unit_test(test_line_edge_cases),
        cmocka_unit_test(test_3d_sub_box),
        cmocka_unit_test(test_3d_sub_box_saturated),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
