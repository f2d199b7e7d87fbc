/* Helpers shared by the programs: a monotonic clock and run statistics. */
#ifndef UWMP_CLI_UTIL_H
#define UWMP_CLI_UTIL_H

#include <stddef.h>
#include <stdint.h>

#include "uwmp/clock.h"
#include "uwmp/problem_io.h"

/* Monotonic time in nanoseconds (CLOCK_MONOTONIC). */
int64_t uwmp_now_ns(void);

/* The real monotonic clock, in the core's injected form. */
uwmp_clock_t uwmp_monotonic_clock(void);

/* Median, 99th percentile and maximum of n samples (sorts them in place). */
typedef struct {
    double median, p99, max, min;
} uwmp_stats_t;
uwmp_stats_t uwmp_stats(double *samples, size_t n);

/* Load a problem file; on error print "file:line: key: message" on
 * stderr and return -1. */
int uwmp_cli_load_problem(const char *path, uwmp_problem_t *problem);

/* Peak resident set size of this process, KiB (getrusage). */
long uwmp_peak_rss_kib(void);

#endif
