/* One option parser for every uwmp-bench subcommand: getopt_long over a
 * table of options, each value checked (whole token, in range) and stored. */
#include <errno.h>
#include <getopt.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "bench.h"

enum { MAX_OPTIONS = 32 };

static int bad_value(const char *command, const uwmp_bench_option_t *o, const char *arg)
{
    if (o->kind == UWMP_BENCH_STRING)
        fprintf(stderr, "uwmp-bench %s: --%s: '%s' is longer than %zu bytes\n", command, o->name, arg,
                o->size - 1);
    else
        fprintf(stderr, "uwmp-bench %s: --%s: '%s', expected %s in %lld..%lld\n", command, o->name, arg,
                o->kind == UWMP_BENCH_DOUBLE ? "a number" : "an integer", o->lo, o->hi);
    return -1;
}

/* Store one option's value; -1 (after saying why) when it is not valid. */
static int store(const char *command, const uwmp_bench_option_t *o, const char *arg)
{
    switch (o->kind) {
    case UWMP_BENCH_FLAG: *(int *)o->dest = 1; return 0;
    case UWMP_BENCH_STRING:
        if (strlen(arg) >= o->size)
            return bad_value(command, o, arg);
        memcpy(o->dest, arg, strlen(arg) + 1);
        return 0;
    case UWMP_BENCH_DOUBLE: {
        char *end = NULL;
        const double v = strtod(arg, &end);
        if (end == arg || *end || !(v >= (double)o->lo && v <= (double)o->hi))
            return bad_value(command, o, arg);
        *(double *)o->dest = v;
        return 0;
    }
    case UWMP_BENCH_LONG:
    case UWMP_BENCH_INT:
    case UWMP_BENCH_U64: break;
    }
    char *end = NULL;
    errno = 0;
    const long long v = strtoll(arg, &end, 10);
    if (end == arg || *end || errno == ERANGE || v < o->lo || v > o->hi)
        return bad_value(command, o, arg);
    if (o->kind == UWMP_BENCH_LONG)
        *(long *)o->dest = (long)v;
    else if (o->kind == UWMP_BENCH_INT)
        *(int *)o->dest = (int)v;
    else
        *(unsigned long long *)o->dest = (unsigned long long)v;
    return 0;
}

int uwmp_bench_options(int argc, char **argv, const uwmp_bench_option_t *opts, void (*usage)(FILE *out))
{
    struct option longs[MAX_OPTIONS + 2];
    int n = 0;
    for (; n < MAX_OPTIONS && opts[n].name; n++)
        longs[n] = (struct option){opts[n].name,
                                   opts[n].kind == UWMP_BENCH_FLAG ? no_argument : required_argument,
                                   NULL, 256 + n};
    longs[n] = (struct option){"help", no_argument, NULL, 'h'};
    longs[n + 1] = (struct option){NULL, 0, NULL, 0};
    optind = 1;
    int c;
    while ((c = getopt_long(argc, argv, "h", longs, NULL)) != -1) {
        if (c == 'h') {
            usage(stdout);
            return 1;
        }
        if (c < 256 || c >= 256 + n || store(argv[0], &opts[c - 256], optarg) != 0) {
            usage(stderr);
            return -1;
        }
    }
    return 0;
}
