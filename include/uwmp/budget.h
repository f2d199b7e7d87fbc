/* The one time budget of a plan, carried through every stage (start
 * postures, tip path, postures, motions), in the manner of OMPL's
 * PlannerTerminationCondition: a stage asks `uwmp_budget_spent` between
 * units of work and stops when it says so; once spent it stays spent, so
 * every later stage stops at once and the plan reports DEADLINE (never a
 * status that blames the scene, such as START_BLOCKED or NO_POSTURE, for
 * what time cut short).
 *
 * The clock is the injected monotonic one (clock.h); a NULL clock never
 * runs out (tests, offline tools). */
#ifndef UWMP_BUDGET_H
#define UWMP_BUDGET_H

#include <stdbool.h>
#include <stdint.h>

#include "uwmp/clock.h"

typedef struct {
    const uwmp_clock_t *clock;
    int64_t start_ns;
    int64_t deadline_ns; /* absolute, on clock */
    bool spent;          /* sticky: set by the first check at or past the deadline */
    int64_t checks;      /* how often it was asked (tests bound the work after expiry) */
} uwmp_budget_t;

static inline void uwmp_budget_begin(uwmp_budget_t *b, const uwmp_clock_t *clock, int64_t deadline_us)
{
    b->clock = clock;
    b->start_ns = uwmp_clock_now(clock);
    b->deadline_ns = b->start_ns + deadline_us * 1000;
    b->spent = false;
    b->checks = 0;
}

/* True once the deadline has passed (reads the clock until then). */
static inline bool uwmp_budget_spent(uwmp_budget_t *b)
{
    if (b->spent)
        return true;
    b->checks++;
    if (b->clock && b->clock->now_ns && uwmp_clock_now(b->clock) >= b->deadline_ns)
        b->spent = true;
    return b->spent;
}

/* Nanoseconds left (0 when spent; INT64_MAX without a clock). */
static inline int64_t uwmp_budget_left_ns(uwmp_budget_t *b)
{
    if (!b->clock || !b->clock->now_ns)
        return INT64_MAX;
    if (uwmp_budget_spent(b))
        return 0;
    return b->deadline_ns - uwmp_clock_now(b->clock);
}

#endif /* UWMP_BUDGET_H */
