#include "uwmp/rng.h"

uint64_t uwmp_splitmix64(uint64_t *state)
{
    uint64_t z = (*state += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
}

void uwmp_rng_seed(uwmp_rng_t *rng, uint64_t seed)
{
    uint64_t sm = seed;
    for (int i = 0; i < 4; i++)
        rng->s[i] = uwmp_splitmix64(&sm);
}

void uwmp_rng_set_state(uwmp_rng_t *rng, const uint64_t state[4])
{
    for (int i = 0; i < 4; i++)
        rng->s[i] = state[i];
}

uint32_t uwmp_rng_below(uwmp_rng_t *rng, uint64_t bound)
{
    if (bound == 0)
        return 0;
    if (bound > (1ULL << 32))
        bound = 1ULL << 32;
    /* Lemire, "Fast random integer generation in an interval" (2019). */
    uint64_t m = (uwmp_rng_next(rng) >> 32) * bound;
    uint32_t low = (uint32_t)m;
    if (low < bound) {
        const uint32_t threshold = (uint32_t)((0x100000000ULL - bound) % bound);
        for (int i = 0; i < UWMP_RNG_MAX_REJECTIONS && low < threshold; i++) {
            m = (uwmp_rng_next(rng) >> 32) * bound;
            low = (uint32_t)m;
        }
    }
    return (uint32_t)(m >> 32);
}
