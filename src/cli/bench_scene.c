/* uwmp-bench scene: how long a scene takes to load (validate, mark, find
 * the domains and their entries, build the distance field), median over runs;
 * with --move-box, how long an incremental update (uwmp_ws_update) takes
 * against a full load of the same edited scene. */
#include <math.h>
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>

#include "bench.h"
#include "util.h"
#include "uwmp/uwmp.h"

#define problem uwmp_bench_problem /* one instance for every subcommand (bench.h) */
#define workspace (uwmp_bench_planner.ws)
static double samples[100000];
static double full_samples[100000];
static uwmp_scene_t edited;

static void usage(FILE *out)
{
    fputs("usage: uwmp-bench scene [--runs N] FILE.problem...\n"
          "       uwmp-bench scene --move-box MM [--runs N] FILE.problem...\n"
          "\n"
          "Load each problem's scene N times (default 50) and print the median,\n"
          "p99 and maximum load time, with the grid, field and obstacle counts.\n"
          "\n"
          "--move-box MM: N times per file, move one box by MM along one axis (run r\n"
          "moves box r mod boxes, along +x -x +y -y +z -z in turn) and time the\n"
          "update from the loaded scene (uwmp_ws_update, what the daemon does when\n"
          "a scene arrives) and a full load of the moved scene; print one line,\n"
          "the medians over every run of every file and their ratio:\n"
          "  incremental update: X us, full load: Y us, ratio R\n"
          "(and on stderr how many updates were done in place).\n",
          out);
}

/* --move-box: the medians over runs x files of update and full load. */
static int bench_move_box(char **files, int num_files, long runs, double move_mm)
{
    size_t n = 0;
    long in_place = 0;
    uwmp_fault_t fault;
    for (int f = 0; f < num_files; f++) {
        if (uwmp_cli_load_problem(files[f], &problem) != 0)
            return 2;
        if (problem.scene.num_boxes == 0) {
            fprintf(stderr, "%s: no box_mm to move\n", files[f]);
            return 2;
        }
        for (long r = 0; r < runs && n < sizeof samples / sizeof samples[0]; r++, n++) {
            const int32_t box = (int32_t)(r % problem.scene.num_boxes);
            const int dir = (int)((r / problem.scene.num_boxes) % 6), axis = dir / 2;
            edited = problem.scene;
            edited.boxes[box].min_mm[axis] += dir % 2 ? -move_mm : move_mm;
            edited.boxes[box].max_mm[axis] += dir % 2 ? -move_mm : move_mm;
            if (uwmp_ws_build(&workspace, &problem.scene, NULL, &fault) != UWMP_OK) { /* untimed */
                fprintf(stderr, "%s: %s: %s\n", files[f], fault.field, fault.message);
                return 2;
            }
            bool incremental = false;
            int64_t t0 = uwmp_now_ns();
            if (uwmp_ws_update(&workspace, &problem.scene, &edited, NULL, &incremental, &fault) !=
                UWMP_OK) {
                fprintf(stderr, "%s: moved box %d: %s: %s\n", files[f], (int)box, fault.field,
                        fault.message);
                return 2;
            }
            samples[n] = (double)(uwmp_now_ns() - t0) / 1e3;
            in_place += incremental;
            t0 = uwmp_now_ns();
            uwmp_ws_build(&workspace, &edited, NULL, &fault);
            full_samples[n] = (double)(uwmp_now_ns() - t0) / 1e3;
        }
    }
    const uwmp_stats_t inc = uwmp_stats(samples, n), full = uwmp_stats(full_samples, n);
    printf("incremental update: %.0f us, full load: %.0f us, ratio %.3f\n", inc.median, full.median,
           inc.median / full.median);
    fflush(stdout);
    fprintf(stderr,
            "(%zu moves of %.1f mm over %d files; %ld updated in place, %zu fell back to a full load)\n",
            n, move_mm, num_files, in_place, n - (size_t)in_place);
    return 0;
}

int uwmp_bench_scene(int argc, char **argv)
{
    long runs = 50;
    double move_mm = NAN; /* --move-box: NAN when not given */
    const uwmp_bench_option_t opts[] = {
        {"runs", UWMP_BENCH_LONG, &runs, 1, (long long)(sizeof samples / sizeof samples[0]), 0},
        {"move-box", UWMP_BENCH_DOUBLE, &move_mm, -1000000, 1000000, 0},
        {NULL, 0, NULL, 0, 0, 0}};
    const int parsed = uwmp_bench_options(argc, argv, opts, usage);
    if (parsed)
        return UWMP_BENCH_OPTIONS_EXIT(parsed);
    const bool move = !isnan(move_mm);
    if (runs < 1 || runs > (long)(sizeof samples / sizeof samples[0])) {
        fprintf(stderr, "uwmp-bench scene: --runs must be in 1..%zu\n",
                sizeof samples / sizeof samples[0]);
        return 2;
    }
    if (optind >= argc) {
        usage(stderr);
        return 2;
    }
    if (move)
        return bench_move_box(argv + optind, argc - optind, runs, move_mm);
    printf("%-32s %15s %10s %7s %7s %10s %10s %10s\n", "scene", "grid", "field", "cubes", "domains",
           "median_ms", "p99_ms", "max_ms");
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
               (long long)workspace.field_cells, workspace.num_cubes, workspace.num_domains, s.median,
               s.p99, s.max);
    }
    printf("(%ld runs each; peak RSS %ld KiB)\n", runs, uwmp_peak_rss_kib());
    return 0;
}
