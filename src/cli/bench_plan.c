/* uwmp-bench plan: whole plans (tip path + postures) on Table I and random
 * scenes: success, fallbacks, link clearance, time; and the drag-aware
 * choice (k3 > 0) against the same plan with k3 = 0. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "bench.h"
#include "util.h"
#include "uwmp/uwmp.h"

#define MAX_RUNS 1000
#define MAX_FILES 4096

#define problem uwmp_bench_problem /* one instance for every subcommand (bench.h) */
#define planner uwmp_bench_planner
static double samples[MAX_RUNS];

typedef struct {
    long plans, ok, fallbacks;
    double min_clearance, sum_drag_area, sum_drag_n, sum_joint_motion, sum_clearance;
    long waypoints;
    double median_ms[MAX_FILES], max_ms[MAX_FILES]; /* per file */
    long timed;
    long status[UWMP_STATUS_COUNT_];
} tally_t;

static void record(tally_t *t, uwmp_status_t st)
{
    const uwmp_trajectory_t *tr = &planner.traj;
    t->plans++;
    t->status[st]++;
    if (st != UWMP_STATUS_OK)
        return;
    t->ok++;
    t->fallbacks += tr->fallbacks;
    for (int32_t i = 0; i < tr->num_waypoints; i++) {
        const uwmp_waypoint_t *w = &tr->waypoint[i];
        t->min_clearance = fmin(t->min_clearance, w->clearance_mm);
        t->sum_clearance += w->clearance_mm;
        t->sum_drag_area += w->drag_area_m2;
        t->sum_drag_n += w->drag_n;
        if (i > 0) {
            double s = 0.0;
            for (int j = 0; j < UWMP_MAX_JOINTS; j++)
                s += fabs(w->joints_rad[j] - tr->waypoint[i - 1].joints_rad[j]);
            t->sum_joint_motion += s;
        }
        t->waypoints++;
    }
}

static uwmp_status_t run(const uwmp_request_t *req, long runs, tally_t *t)
{
    const uwmp_clock_t clock = uwmp_monotonic_clock();
    uwmp_status_t st = UWMP_STATUS_INTERNAL;
    for (long r = 0; r < runs; r++) {
        const int64_t t0 = uwmp_now_ns();
        st = uwmp_planner_plan(&planner, req, &clock);
        samples[r] = (double)(uwmp_now_ns() - t0) / 1e6;
    }
    const uwmp_stats_t s = uwmp_stats(samples, (size_t)runs);
    t->median_ms[t->timed] = s.median;
    t->max_ms[t->timed++] = s.max;
    record(t, st);
    return st;
}

static void usage(FILE *out)
{
    fputs("usage: uwmp-bench plan [--runs N] FILE.problem...\n"
          "\n"
          "Plans each problem whole (tip path and postures) N times (default 20) at its\n"
          "seed, as given and again with k3 = 0 (no drag term), and prints the success\n"
          "rate, fallbacks, smallest link clearance, plan time (median of each file's\n"
          "median, and the largest time seen), and what the drag term buys: mean drag\n"
          "per waypoint, mean clearance and joint motion, with and without it.\n",
          out);
}

static void print_row(const char *name, tally_t *t)
{
    const uwmp_stats_t med = uwmp_stats(t->median_ms, (size_t)t->timed);
    const uwmp_stats_t mx = uwmp_stats(t->max_ms, (size_t)t->timed);
    const double n = t->waypoints ? (double)t->waypoints : 1.0;
    char clearance[16] = "-"; /* no OK plan: no clearance to report */
    if (t->ok)
        snprintf(clearance, sizeof clearance, "%.1f", t->min_clearance);
    printf("%-12s %8ld/%-5ld %9ld %11s %10.3f %9.3f %11.5f %9.3f %10.1f %11.4f\n", name, t->ok, t->plans,
           t->fallbacks, clearance, med.median, mx.max, t->sum_drag_area / n, t->sum_drag_n / n,
           t->sum_clearance / n, t->sum_joint_motion / n);
}

int uwmp_bench_plan(int argc, char **argv)
{
    long runs = 20;
    const uwmp_bench_option_t opts[] = {{"runs", UWMP_BENCH_LONG, &runs, 1, MAX_RUNS, 0},
                                        {NULL, 0, NULL, 0, 0, 0}};
    const int parsed = uwmp_bench_options(argc, argv, opts, usage);
    if (parsed)
        return UWMP_BENCH_OPTIONS_EXIT(parsed);
    const long files = argc - optind;
    if (runs < 1 || runs > MAX_RUNS || files < 1 || files > MAX_FILES) {
        usage(stderr);
        return 2;
    }
    uwmp_fault_t fault;
    if (uwmp_planner_init(&planner, NULL, &fault) != UWMP_OK)
        return 3;
    static tally_t with, without; /* large (per-file times): static */
    with = (tally_t){.min_clearance = INFINITY};
    without = (tally_t){.min_clearance = INFINITY};
    const int tty = isatty(2);
    for (int f = optind; f < argc; f++) {
        if (uwmp_cli_load_problem(argv[f], &problem) != 0)
            return 2;
        if (uwmp_planner_set_scene(&planner, &problem.scene, &fault) != UWMP_OK) {
            fprintf(stderr, "%s: %s: %s\n", argv[f], fault.field, fault.message);
            return 2;
        }
        if (tty)
            fprintf(stderr, "\r%ld/%ld %s ", (long)f - optind + 1, files, argv[f]);
        run(&problem.request, runs, &with);
        uwmp_request_t req = problem.request;
        req.settings.k[2] = 0.0;
        run(&req, runs, &without);
    }
    if (tty)
        fputs("\r\033[K", stderr);
    printf("%ld problem file%s, %ld runs each\n\n", files, files == 1 ? "" : "s", runs);
    printf("%-12s %14s %9s %11s %10s %9s %11s %9s %10s %11s\n", "variant", "ok", "fallbacks",
           "min_clr_mm", "median_ms", "max_ms", "area_m2/wp", "drag_N/wp", "clr_mm/wp", "dq_rad/wp");
    print_row("k3 as given", &with);
    print_row("k3 = 0", &without);
    printf("\nfailures (k3 as given):");
    for (int s = 1; s < UWMP_STATUS_COUNT_; s++)
        if (with.status[s])
            printf(" %s %ld", uwmp_status_name((uwmp_status_t)s), with.status[s]);
    printf("\nper waypoint means over successful plans; dq_rad: sum of |joint changes|.\n");
    if (without.sum_drag_area > 0 && with.waypoints && without.waypoints)
        printf("drag term: mean A %.1f%% lower, mean clearance %+.1f mm, joint motion %+.1f%%\n",
               100.0 * (1.0 - (with.sum_drag_area / with.waypoints) /
                                  (without.sum_drag_area / without.waypoints)),
               with.sum_clearance / with.waypoints - without.sum_clearance / without.waypoints,
               100.0 * ((with.sum_joint_motion / with.waypoints) /
                            (without.sum_joint_motion / without.waypoints) -
                        1.0));
    return 0;
}
