#include <stdlib.h>
#include <sys/resource.h>
#include <time.h>

#include "util.h"

int64_t uwmp_now_ns(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (int64_t)ts.tv_sec * 1000000000LL + ts.tv_nsec;
}

static int64_t monotonic_now(void *ctx)
{
    (void)ctx;
    return uwmp_now_ns();
}

uwmp_clock_t uwmp_monotonic_clock(void)
{
    return (uwmp_clock_t){monotonic_now, NULL};
}

static int cmp_double(const void *a, const void *b)
{
    const double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

uwmp_stats_t uwmp_stats(double *v, size_t n)
{
    uwmp_stats_t s = {0, 0, 0, 0};
    if (n == 0)
        return s;
    qsort(v, n, sizeof v[0], cmp_double);
    s.min = v[0];
    s.max = v[n - 1];
    s.median = n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
    size_t k = (size_t)((double)(n - 1) * 0.99 + 0.5); /* nearest rank */
    s.p99 = v[k];
    return s;
}

long uwmp_peak_rss_kib(void)
{
    struct rusage ru;
    getrusage(RUSAGE_SELF, &ru);
    return ru.ru_maxrss;
}
