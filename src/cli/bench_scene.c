/* uwmp-bench scene: how long a scene takes to load (validate, mark, find
 * the domains, build the distance and penalty fields), median over runs. */
#include <stdio.h>
#include <stdlib.h>

#include "bench.h"
#include "util.h"
#include "uwmp/uwmp.h"

static uwmp_problem_t problem;
static uwmp_workspace_t workspace;
static double samples[100000];

static void usage(FILE *out)
{
    fputs("usage: uwmp-bench scene [--runs N] FILE.problem...\n"
          "\n"
          "Load each problem's scene N times (default 50) and print the median,\n"
          "p99 and maximum load time, with the grid, field and obstacle counts.\n",
          out);
}

int uwmp_bench_scene(int argc, char **argv)
{
    long runs = 50;
    const uwmp_bench_option_t opts[] = {
        {"runs", UWMP_BENCH_LONG, &runs, 1, (long long)(sizeof samples / sizeof samples[0]), 0},
        {NULL, 0, NULL, 0, 0, 0}};
    const int parsed = uwmp_bench_options(argc, argv, opts, usage);
    if (parsed)
        return UWMP_BENCH_OPTIONS_EXIT(parsed);
    if (runs < 1 || runs > (long)(sizeof samples / sizeof samples[0])) {
        fprintf(stderr, "uwmp-bench scene: --runs must be in 1..%zu\n",
                sizeof samples / sizeof samples[0]);
        return 2;
    }
    if (optind >= argc) {
        usage(stderr);
        return 2;
    }
    printf("%-32s %15s %10s %7s %7s %10s %10s %10s\n", "scene", "grid", "field", "cubes",
           "domains", "median_ms", "p99_ms", "max_ms");
    for (int f = optind; f < argc; f++) {
        if (uwmp_cli_load_problem(argv[f], &problem) != 0)
            return 2;
        for (long r = 0; r < runs; r++) {
            uwmp_fault_t fault;
            const int64_t t0 = uwmp_now_ns();
            if (uwmp_ws_build(&workspace, &problem.scene, NULL, &fault) != UWMP_OK) {
                fprintf(stderr, "%s: %s: %s\n", argv[f], fault.field, fault.message);
                return 2;
            }
            samples[r] = (double)(uwmp_now_ns() - t0) / 1e6;
        }
        const uwmp_stats_t s = uwmp_stats(samples, (size_t)runs);
        char grid[48];
        snprintf(grid, sizeof grid, "%dx%dx%d", workspace.grid_hi[0] - workspace.grid_lo[0] + 1,
                 workspace.grid_hi[1] - workspace.grid_lo[1] + 1,
                 workspace.grid_hi[2] - workspace.grid_lo[2] + 1);
        printf("%-32s %15s %10lld %7d %7d %10.3f %10.3f %10.3f\n", argv[f], grid,
               (long long)workspace.field_cells, workspace.num_cubes, workspace.num_domains,
               s.median, s.p99, s.max);
    }
    printf("(%ld runs each; peak RSS %ld KiB)\n", runs, uwmp_peak_rss_kib());
    return 0;
}
