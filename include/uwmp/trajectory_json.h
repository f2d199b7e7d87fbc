/* The JSON output of uwmp-plan --json (../shared/docs/problem-format.md). */
#ifndef UWMP_TRAJECTORY_JSON_H
#define UWMP_TRAJECTORY_JSON_H

#include <stdint.h>
#include <stdio.h>

#include "uwmp/planner.h"

/* One JSON object, then a newline. Every field except plan_us is the same
 * byte for byte for the same problem and seed (unless the deadline cut
 * generations). Returns 0, or -1 on a write error. */
int uwmp_trajectory_write_json(FILE *out, const uwmp_trajectory_t *t, const char *arm_name,
                               uint64_t seed);

#endif
