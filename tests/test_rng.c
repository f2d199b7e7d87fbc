/* PRNG: known answers from the published reference, bounds, uniformity. */
#include <stdlib.h>

#include "support/uwmp_test.h"

#include "uwmp/rng.h"

/* xoshiro256** 1.0 from state {1, 2, 3, 4}: the sequence the reference C
 * implementation (prng.di.unimi.it/xoshiro256starstar.c) produces, as used
 * by independent ports' test suites. */
static void test_xoshiro_reference_sequence(void **state)
{
    (void)state;
    static const uint64_t expected[10] = {
        11520ULL,
        0ULL,
        1509978240ULL,
        1215971899390074240ULL,
        1216172134540287360ULL,
        607988272756665600ULL,
        16172922978634559625ULL,
        8476171486693032832ULL,
        10595114339597558777ULL,
        2904607092377533576ULL,
    };
    uwmp_rng_t rng;
    uwmp_rng_set_state(&rng, (const uint64_t[4]){1, 2, 3, 4});
    for (int i = 0; i < 10; i++)
        assert_int_equal(uwmp_rng_next(&rng), expected[i]);
}

/* splitmix64 from state 0: 0xe220a8397b1dcdaf, the first value of Java's
 * SplittableRandom(0).nextLong() (the same mixer and gamma). */
static void test_splitmix_reference(void **state)
{
    (void)state;
    uint64_t s = 0;
    assert_int_equal(uwmp_splitmix64(&s), 0xe220a8397b1dcdafULL);
    assert_int_equal(s, 0x9e3779b97f4a7c15ULL);
}

static void test_seed_is_deterministic_and_distinct(void **state)
{
    (void)state;
    uwmp_rng_t a, b, c;
    uwmp_rng_seed(&a, 42);
    uwmp_rng_seed(&b, 42);
    uwmp_rng_seed(&c, 43);
    int same_as_c = 0;
    for (int i = 0; i < 1000; i++) {
        const uint64_t x = uwmp_rng_next(&a);
        assert_int_equal(x, uwmp_rng_next(&b));
        same_as_c += x == uwmp_rng_next(&c);
    }
    assert_true(same_as_c < 2);
    /* Seed 0 must not give the all-zero state (which would emit zeros). */
    uwmp_rng_t z;
    uwmp_rng_seed(&z, 0);
    assert_true(z.s[0] | z.s[1] | z.s[2] | z.s[3]);
}

static void test_uniform_range_and_mean(void **state)
{
    (void)state;
    uwmp_rng_t rng;
    uwmp_rng_seed(&rng, 7);
    const int n = 200000;
    double sum = 0.0, lo = 1.0, hi = 0.0;
    for (int i = 0; i < n; i++) {
        const double u = uwmp_rng_uniform(&rng);
        assert_true(u >= 0.0 && u < 1.0);
        sum += u;
        lo = u < lo ? u : lo;
        hi = u > hi ? u : hi;
    }
    /* Mean of U[0,1) has sd 1/sqrt(12 n) = 6.5e-4; allow 5 sd. */
    assert_true(fabs(sum / n - 0.5) < 5 * 6.5e-4);
    assert_true(lo < 1e-3 && hi > 1 - 1e-3);
}

/* Bounded integers: in range, and every value equally likely (chi-square
 * over 7 bins, 99.9 % critical value for 6 dof is 22.46). */
static void test_below_unbiased(void **state)
{
    (void)state;
    uwmp_rng_t rng;
    uwmp_rng_seed(&rng, 11);
    long count[7] = {0};
    const long n = 700000;
    for (long i = 0; i < n; i++) {
        const uint32_t v = uwmp_rng_below(&rng, 7);
        assert_true(v < 7);
        count[v]++;
    }
    double chi2 = 0.0;
    for (int i = 0; i < 7; i++) {
        const double e = n / 7.0;
        chi2 += (count[i] - e) * (count[i] - e) / e;
    }
    assert_true(chi2 < 22.46);
    /* Edge bounds. */
    assert_int_equal(uwmp_rng_below(&rng, 0), 0);
    assert_int_equal(uwmp_rng_below(&rng, 1), 0);
    for (int i = 0; i < 1000; i++)
        (void)uwmp_rng_below(&rng, 1ULL << 32); /* any 32-bit value is valid */
}

/* A bound just above 2^31 rejects almost half the draws: the result must
 * still be in range and roughly uniform between halves. */
static void test_below_large_bound(void **state)
{
    (void)state;
    uwmp_rng_t rng;
    uwmp_rng_seed(&rng, 5);
    const uint64_t bound = (1ULL << 31) + 1;
    long low_half = 0;
    const long n = 100000;
    for (long i = 0; i < n; i++) {
        const uint32_t v = uwmp_rng_below(&rng, bound);
        assert_true(v < bound);
        low_half += v < bound / 2;
    }
    assert_true(labs(low_half - n / 2) < 5 * 158); /* sd = sqrt(n)/2 = 158 */
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_xoshiro_reference_sequence),
        cmocka_unit_test(test_splitmix_reference),
        cmocka_unit_test(test_seed_is_deterministic_and_distinct),
        cmocka_unit_test(test_uniform_range_and_mean),
        cmocka_unit_test(test_below_unbiased),
        cmocka_unit_test(test_below_large_bound),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
