/* The planner's only notion of time: a monotonic clock injected by the
 * caller, so that tests drive deadlines with a fake one. */
#ifndef UWMP_CLOCK_H
#define UWMP_CLOCK_H

#include <stdint.h>

typedef struct {
    int64_t (*now_ns)(void *ctx); /* monotonic nanoseconds */
    void *ctx;
} uwmp_clock_t;

static inline int64_t uwmp_clock_now(const uwmp_clock_t *clock)
{
    return clock && clock->now_ns ? clock->now_ns(clock->ctx) : 0;
}

#endif /* UWMP_CLOCK_H */
