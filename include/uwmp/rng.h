/* The planner's only source of randomness: xoshiro256** 1.0 (Blackman and
 * Vigna, https://prng.di.unimi.it/), seeded from one 64-bit value through
 * splitmix64 as its authors recommend. The state is explicit and owned by
 * the caller; nothing here reads a clock or calls rand(). */
#ifndef UWMP_RNG_H
#define UWMP_RNG_H

#include <stdint.h>

typedef struct {
    uint64_t s[4];
} uwmp_rng_t;

/* Seed from one value; every seed, 0 included, gives a valid state. */
void uwmp_rng_seed(uwmp_rng_t *rng, uint64_t seed);

/* Set the raw state (for the reference test vectors). Not all zero. */
void uwmp_rng_set_state(uwmp_rng_t *rng, const uint64_t state[4]);

/* Next 64 random bits (inline: it sits in the GA's inner loops). */
static inline uint64_t uwmp_rng_next(uwmp_rng_t *rng)
{
    uint64_t *s = rng->s;
    const uint64_t x = s[1] * 5;
    const uint64_t result = ((x << 7) | (x >> 57)) * 9;
    const uint64_t t = s[1] << 17;
    s[2] ^= s[0];
    s[3] ^= s[1];
    s[1] ^= s[2];
    s[0] ^= s[3];
    s[2] ^= t;
    s[3] = (s[3] << 45) | (s[3] >> 19);
    return result;
}

/* Uniform double in [0, 1), with 53 random bits. */
static inline double uwmp_rng_uniform(uwmp_rng_t *rng)
{
    return (double)(uwmp_rng_next(rng) >> 11) * 0x1.0p-53;
}

/* Uniform integer in [0, bound), 1 <= bound <= 2^32, without modulo bias
 * (Lemire's multiply-and-reject). The rejection loop is capped at
 * UWMP_RNG_MAX_REJECTIONS draws, which keeps every loop statically bounded;
 * the chance of reaching the cap is below 2^-64, and only then is the
 * result biased. bound == 0 returns 0. */
#define UWMP_RNG_MAX_REJECTIONS 64
uint32_t uwmp_rng_below(uwmp_rng_t *rng, uint64_t bound);

/* splitmix64 step, exposed for its own test vectors. */
uint64_t uwmp_splitmix64(uint64_t *state);

#endif /* UWMP_RNG_H */
