/* uwmp-bench path: the GA tip path against the exhaustive per-plane
 * minimum of the same F, in the same run: time, per-plane optimality gap,
 * and the benefit of each option beyond the paper. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "bench.h"
#include "util.h"
#include "uwmp/uwmp.h"

#define MAX_FILES 4096
#define MAX_RUNS 1000

#define problem uwmp_bench_problem /* one instance for every subcommand (bench.h) */
#define workspace (uwmp_bench_planner.ws)
#define path (uwmp_bench_planner.path)
static double samples[MAX_RUNS];

typedef struct {
    const char *name;
    void (*apply)(uwmp_settings_t *s);
} variant_t;

static void v_tuned(uwmp_settings_t *s)
{
    uwmp_ga_options_tuned(&s->ga);
}
static void v_paper(uwmp_settings_t *s)
{
    uwmp_ga_options_paper(&s->ga);
}
static void v_elitism(uwmp_settings_t *s)
{
    uwmp_ga_options_paper(&s->ga);
    s->ga.elitism = true;
}
static void v_seed(uwmp_settings_t *s)
{
    uwmp_ga_options_paper(&s->ga);
    s->ga.seed_near_fraction = 0.25;
}
static void v_refine(uwmp_settings_t *s)
{
    uwmp_ga_options_paper(&s->ga);
    s->ga.refine = true;
}
static void v_stall(uwmp_settings_t *s)
{
    uwmp_ga_options_paper(&s->ga);
    s->ga.stall_generations = 5;
}
static void v_rescue(uwmp_settings_t *s)
{
    uwmp_ga_options_paper(&s->ga);
    s->ga.rescue_scan = true;
}

static const variant_t variants[] = {
    {"tuned (default)", v_tuned}, {"paper", v_paper},         {"paper+elitism", v_elitism},
    {"paper+seed_near", v_seed},  {"paper+refine", v_refine}, {"paper+stall", v_stall},
    {"paper+rescue", v_rescue},
};
#define NUM_VARIANTS (sizeof variants / sizeof variants[0])

typedef struct {
    long scenes, ok, planes, planes_within_2pct;
    double ga_cost_sum, exact_cost_sum; /* over the compared planes */
    double worst_gap;
    double *time_ms; /* median per scene, one entry per scene */
    long times;
} tally_t;

static tally_t tally[NUM_VARIANTS + 1]; /* + the exact path */

static int load(const char *file)
{
    if (uwmp_cli_load_problem(file, &problem) != 0)
        return -1;
    uwmp_fault_t fault;
    if (uwmp_ws_build(&workspace, &problem.scene, NULL, &fault) != UWMP_OK) {
        fprintf(stderr, "%s: %s: %s\n", file, fault.field, fault.message);
        return -1;
    }
    return 0;
}

/* Median plan time over runs, same seed; the path of the last run stays. */
static double time_path(const uwmp_request_t *req, long runs, uwmp_status_t *st)
{
    const uwmp_clock_t clock = uwmp_monotonic_clock();
    for (long r = 0; r < runs; r++) {
        const int64_t t0 = uwmp_now_ns();
        *st = uwmp_path_plan(&path, &workspace, req, &clock);
        samples[r] = (double)(uwmp_now_ns() - t0) / 1e6;
    }
    return uwmp_stats(samples, (size_t)runs).median;
}

/* For every GA-chosen plane, the exact minimum of F given the same
 * previous cube; the gap of the GA's best in that plane. */
static void compare_planes(tally_t *t)
{
    for (int32_t i = 1; i + 1 < path.depth; i++) {
        uwmp_plane_t pl;
        uwmp_plane_result_t exact;
        uwmp_plane_init(&pl, &workspace, path.axis, path.first_plane + i * path.step, path.cube[i - 1],
                        problem.request.goal_mm, problem.request.settings.alpha, path.clearance_mm);
        pl.guide = path.use_guide ? &path.guide : NULL; /* the same F the GA minimised */
        uwmp_plane_exact(&pl, &exact);
        if (exact.num == 0 || path.ranked[i].num == 0)
            continue;
        const double ga = path.ranked[i].ranked[0].cost, ex = exact.ranked[0].cost;
        const double gap = (ga - ex) / ex;
        t->planes++;
        t->planes_within_2pct += gap <= 0.02;
        t->ga_cost_sum += ga;
        t->exact_cost_sum += ex;
        if (gap > t->worst_gap)
            t->worst_gap = gap;
    }
}

static void usage(FILE *out)
{
    fputs("usage: uwmp-bench path [--runs N] [--seeds K] FILE.problem...\n"
          "\n"
          "For each problem: the tip path by the GA in each variant (tuned default,\n"
          "the paper's GA, and the paper's GA plus one option each) and by the\n"
          "exhaustive per-plane minimum (path_mode exact), in the same run.\n"
          "Time: median of N runs (default 20) at the problem's seed. Quality: over\n"
          "K seeds (default 5), each GA plane's best F against the exact minimum of\n"
          "F for that plane after the same previous cube.\n",
          out);
}

int uwmp_bench_path(int argc, char **argv)
{
    long runs = 20, seeds = 5;
    const uwmp_bench_option_t opts[] = {{"runs", UWMP_BENCH_LONG, &runs, 1, MAX_RUNS, 0},
                                        {"seeds", UWMP_BENCH_LONG, &seeds, 1, 1000, 0},
                                        {NULL, 0, NULL, 0, 0, 0}};
    const int parsed = uwmp_bench_options(argc, argv, opts, usage);
    if (parsed)
        return UWMP_BENCH_OPTIONS_EXIT(parsed);
    const long files = argc - optind;
    if (runs < 1 || runs > MAX_RUNS || seeds < 1 || seeds > 1000 || files < 1 || files > MAX_FILES) {
        usage(stderr);
        return 2;
    }
    for (size_t v = 0; v <= NUM_VARIANTS; v++)
        tally[v].time_ms = calloc((size_t)files, sizeof(double));
    const int tty = isatty(2);
    for (int f = optind; f < argc; f++) {
        if (load(argv[f]) != 0)
            return 2;
        if (tty)
            fprintf(stderr, "\r%ld/%ld %s ", (long)f - optind + 1, files, argv[f]);
        uwmp_request_t req = problem.request;
        /* The exhaustive reference path. */
        req.settings.path_mode = UWMP_PATH_EXACT;
        uwmp_status_t st;
        tally_t *te = &tally[NUM_VARIANTS];
        te->time_ms[te->times++] = time_path(&req, runs > 5 ? 5 : runs, &st);
        te->scenes++;
        te->ok += st == UWMP_STATUS_OK;
        for (size_t v = 0; v < NUM_VARIANTS; v++) {
            tally_t *t = &tally[v];
            req = problem.request;
            variants[v].apply(&req.settings);
            t->time_ms[t->times++] = time_path(&req, runs, &st);
            for (long k = 0; k < seeds; k++) {
                req.seed = problem.request.seed + (uint64_t)k * 7919u;
                const uwmp_clock_t clock = uwmp_monotonic_clock();
                st = uwmp_path_plan(&path, &workspace, &req, &clock);
                t->scenes++;
                t->ok += st == UWMP_STATUS_OK;
                if (st == UWMP_STATUS_OK)
                    compare_planes(t);
            }
        }
    }
    if (tty)
        fputs("\r\033[K", stderr);
    const double exact_ms = uwmp_stats(tally[NUM_VARIANTS].time_ms, (size_t)files).median;
    printf("%ld problem file%s, GA time median of %ld runs each, quality over %ld seeds each\n\n", files,
           files == 1 ? "" : "s", runs, seeds);
    printf("%-18s %10s %10s %9s %12s %12s %11s %9s\n", "variant", "median_ms", "max_ms", "vs_exact",
           "ok", "planes<=2%", "cost/exact", "worst");
    for (size_t v = 0; v <= NUM_VARIANTS; v++) {
        tally_t *t = &tally[v];
        const uwmp_stats_t s = uwmp_stats(t->time_ms, (size_t)t->times);
        char ok[32], within[32], ratio[32], worst[32];
        snprintf(ok, sizeof ok, "%ld/%ld", t->ok, t->scenes);
        if (v < NUM_VARIANTS && t->planes) {
            snprintf(within, sizeof within, "%.1f%%", 100.0 * t->planes_within_2pct / t->planes);
            snprintf(ratio, sizeof ratio, "%.4f", t->ga_cost_sum / t->exact_cost_sum);
            snprintf(worst, sizeof worst, "%.1f%%", 100.0 * t->worst_gap);
        } else {
            snprintf(within, sizeof within, "-");
            snprintf(ratio, sizeof ratio, v < NUM_VARIANTS ? "-" : "1");
            snprintf(worst, sizeof worst, "-");
        }
        printf("%-18s %10.3f %10.3f %8.3fx %12s %12s %11s %9s\n",
               v < NUM_VARIANTS ? variants[v].name : "exact (reference)", s.median, s.max,
               s.median / exact_ms, ok, within, ratio, worst);
    }
    printf("\nmedian_ms/max_ms: over the files of each file's median; vs_exact: GA time / exact time.\n"
           "planes<=2%%: GA planes whose best F is within 2%% of the plane's exact minimum.\n");
    for (size_t v = 0; v <= NUM_VARIANTS; v++)
        free(tally[v].time_ms);
    return 0;
}
