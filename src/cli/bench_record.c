/* uwmp-bench record: one JSON object per problem file with every raw figure
 * `make bench` (tools/bench/run.py) aggregates: scene-load time, the tip
 * path stage alone (uwmp_path_plan), whole plans (uwmp_planner_plan: all
 * run times, status, fallbacks, clearance, drag), optionally the same with
 * k3 = 0, the A* reference (bench_astar.c), and at the end one object with
 * the memory figures.
 *
 * The trajectory's path_us / posture_us fields are not filled by the core
 * (planner.c zeroes them), so the path stage is timed here on its own with
 * uwmp_path_plan on the same workspace and request, and the posture stage
 * is reported by the aggregator as plan - path. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "bench.h"
#include "util.h"
#include "uwmp/uwmp.h"

#define MAX_RUNS 1000

#define problem uwmp_bench_problem /* one instance for every subcommand (bench.h) */
#define planner uwmp_bench_planner
#define path (uwmp_bench_planner.path)
static double samples[MAX_RUNS];

static void usage(FILE *out)
{
    fputs("usage: uwmp-bench record [--runs N] [--load-runs L] [--k3-zero] [--no-astar]\n"
          "                         [--theta3 N] [--population P] [--generations G]\n"
          "                         [--deadline-ms D] FILE.problem...\n"
          "\n"
          "One JSON line per file: scene load (median of L loads, default 3), the tip\n"
          "path alone and the whole plan (N runs each at the file's seed, default 5;\n"
          "every plan time is printed), the plan's status, fallbacks, backtracks,\n"
          "smallest link clearance, mean drag area, tip path lengths, the A* grid\n"
          "reference; --k3-zero also plans with k3 = 0. The overrides replace the\n"
          "file's settings (scaling runs). Last line: sizeof and peak RSS.\n",
          out);
}

static void print_samples(const char *name, const double *v, long n)
{
    printf(",\"%s\":[", name);
    for (long i = 0; i < n; i++)
        printf("%s%.4f", i ? "," : "", v[i]);
    putchar(']');
}

typedef struct {
    uwmp_status_t status;
    int32_t fallbacks, backtracks, planes_cut, start_retries, waypoints;
    double min_clearance, mean_area, mean_clearance, mean_dq, length_mm;
    double duration_s, peak_force_n, mean_force_n, peak_moment_nm, mean_moment_nm; /* timing.h */
    int64_t ik_calls;
} plan_figs_t;

static plan_figs_t figures(void)
{
    const uwmp_trajectory_t *t = &planner.traj;
    plan_figs_t f = {.status = t->status, .min_clearance = INFINITY};
    f.fallbacks = t->fallbacks;
    f.backtracks = t->backtracks;
    f.planes_cut = t->planes_cut;
    f.start_retries = t->start_retries;
    f.ik_calls = t->ik_calls;
    if (t->status != UWMP_STATUS_OK)
        return f;
    f.waypoints = t->num_waypoints;
    double area = 0.0, clr = 0.0, dq = 0.0, len = 0.0;
    for (int32_t i = 0; i < t->num_waypoints; i++) {
        const uwmp_waypoint_t *w = &t->waypoint[i];
        f.min_clearance = fmin(f.min_clearance, w->clearance_mm);
        clr += w->clearance_mm;
        area += w->drag_area_m2;
        if (i > 0) {
            const uwmp_waypoint_t *p = &t->waypoint[i - 1];
            for (int j = 0; j < UWMP_MAX_JOINTS; j++)
                dq += fabs(w->joints_rad[j] - p->joints_rad[j]);
            const double dx = w->cube[0] - p->cube[0], dy = w->cube[1] - p->cube[1],
                         dz = w->cube[2] - p->cube[2];
            len += planner.ws.cube_mm * sqrt(dx * dx + dy * dy + dz * dz);
        }
    }
    const double n = t->num_waypoints ? (double)t->num_waypoints : 1.0;
    f.mean_area = area / n;
    f.mean_clearance = clr / n;
    f.mean_dq = dq / n;
    f.length_mm = len;
    f.duration_s = t->duration_s;
    f.peak_force_n = t->peak_base_force_n;
    f.mean_force_n = t->mean_base_force_n;
    f.peak_moment_nm = t->peak_base_moment_nm;
    f.mean_moment_nm = t->mean_base_moment_nm;
    return f;
}

static void print_figs(const char *name, const plan_figs_t *f)
{
    printf(",\"%s\":{\"status\":\"%s\",\"fallbacks\":%d,\"backtracks\":%d,\"planes_cut\":%d,"
           "\"start_retries\":%d,\"waypoints\":%d,\"ik_calls\":%lld,\"min_clearance_mm\":%.3f,"
           "\"mean_clearance_mm\":%.3f,\"mean_area_m2\":%.6f,\"mean_dq_rad\":%.5f,\"cube_path_mm\":%.3f,"
           "\"duration_s\":%.4f,\"peak_force_n\":%.5f,\"mean_force_n\":%.5f,\"peak_moment_nm\":%.5f,"
           "\"mean_moment_nm\":%.5f}",
           name, uwmp_status_name(f->status), f->fallbacks, f->backtracks, f->planes_cut,
           f->start_retries, f->waypoints, (long long)f->ik_calls,
           isfinite(f->min_clearance) ? f->min_clearance : -1.0, f->mean_clearance, f->mean_area,
           f->mean_dq, f->length_mm, f->duration_s, f->peak_force_n, f->mean_force_n, f->peak_moment_nm,
           f->mean_moment_nm);
}

int uwmp_bench_record(int argc, char **argv)
{
    long runs = 5, load_runs = 3, theta3 = 0, pop = 0, gens = 0, deadline_ms = 0;
    int k3_zero = 0, astar = 1;
    int no_astar = 0;
    const uwmp_bench_option_t opts[] = {
        {"runs", UWMP_BENCH_LONG, &runs, 1, MAX_RUNS, 0},
        {"load-runs", UWMP_BENCH_LONG, &load_runs, 1, MAX_RUNS, 0},
        {"k3-zero", UWMP_BENCH_FLAG, &k3_zero, 0, 0, 0},
        {"no-astar", UWMP_BENCH_FLAG, &no_astar, 0, 0, 0},
        {"theta3", UWMP_BENCH_LONG, &theta3, 0, INT32_MAX, 0},
        {"population", UWMP_BENCH_LONG, &pop, 0, INT32_MAX, 0},
        {"generations", UWMP_BENCH_LONG, &gens, 0, INT32_MAX, 0},
        {"deadline-ms", UWMP_BENCH_LONG, &deadline_ms, 0, UWMP_MAX_DEADLINE_US / 1000, 0},
        {NULL, 0, NULL, 0, 0, 0}};
    const int parsed = uwmp_bench_options(argc, argv, opts, usage);
    if (parsed)
        return UWMP_BENCH_OPTIONS_EXIT(parsed);
    astar = !no_astar;
    const long files = argc - optind;
    if (runs < 1 || runs > MAX_RUNS || load_runs < 1 || load_runs > MAX_RUNS || files < 1) {
        usage(stderr);
        return 2;
    }
    uwmp_fault_t fault;
    if (uwmp_planner_init(&planner, NULL, &fault) != UWMP_OK)
        return 3;
    const int tty = isatty(2);
    const uwmp_clock_t clock = uwmp_monotonic_clock();
    for (int f = optind; f < argc; f++) {
        if (tty)
            fprintf(stderr, "\r%ld/%ld %s ", (long)f - optind + 1, files, argv[f]);
        if (uwmp_cli_load_problem(argv[f], &problem) != 0)
            return 2;
        uwmp_request_t req = problem.request;
        if (theta3)
            req.settings.theta3_samples = (int32_t)theta3;
        if (pop)
            req.settings.population = (int32_t)pop;
        if (gens)
            req.settings.generations = (int32_t)gens;
        if (deadline_ms)
            req.deadline_us = deadline_ms * 1000;
        for (long r = 0; r < load_runs; r++) {
            const int64_t t0 = uwmp_now_ns();
            if (uwmp_planner_set_scene(&planner, &problem.scene, &fault) != UWMP_OK) {
                fprintf(stderr, "%s: %s: %s\n", argv[f], fault.field, fault.message);
                return 2;
            }
            samples[r] = (double)(uwmp_now_ns() - t0) / 1e6;
        }
        const uwmp_stats_t load = uwmp_stats(samples, (size_t)load_runs);
        const uwmp_workspace_t *ws = &planner.ws;
        printf("{\"file\":\"%s\",\"grid\":[%d,%d,%d],\"cube_mm\":%g,\"field_cells\":%lld,\"cubes\":%d,"
               "\"domains\":%d,\"deadline_ms\":%.3f,\"theta3_samples\":%d,\"population\":%d,"
               "\"generations\":%d,\"load_ms\":%.4f,\"load_max_ms\":%.4f",
               argv[f], ws->grid_hi[0] - ws->grid_lo[0] + 1, ws->grid_hi[1] - ws->grid_lo[1] + 1,
               ws->grid_hi[2] - ws->grid_lo[2] + 1, ws->cube_mm, (long long)ws->field_cells,
               ws->num_cubes, ws->num_domains, (double)req.deadline_us / 1000.0,
               req.settings.theta3_samples, req.settings.population, req.settings.generations,
               load.median, load.max);
        /* The tip path stage alone. */
        uwmp_status_t pst = UWMP_STATUS_INTERNAL;
        for (long r = 0; r < runs; r++) {
            const int64_t t0 = uwmp_now_ns();
            pst = uwmp_path_plan(&path, ws, &req, &clock);
            samples[r] = (double)(uwmp_now_ns() - t0) / 1e6;
        }
        printf(",\"path_status\":\"%s\",\"path_planes\":%d,\"path_planes_cut\":%d,\"path_backtracks\":%"
               "d",
               uwmp_status_name(pst), path.num_points, path.planes_cut, path.backtracks);
        printf(",\"path_mm\":%.3f",
               pst == UWMP_STATUS_OK
                   ? uwmp_bench_cube_path_mm(ws, (const int32_t(*)[3])path.cube, path.num_points)
                   : 0.0);
        print_samples("path_ms", samples, runs);
        uwmp_astar_result_t a = {0};
        if (astar && pst != UWMP_STATUS_START_BLOCKED && pst != UWMP_STATUS_GOAL_BLOCKED &&
            pst != UWMP_STATUS_BAD_REQUEST)
            a = uwmp_bench_astar_run(ws, path.start_cube, path.goal_cube, path.clearance_mm);
        {
            const double dx = path.goal_cube[0] - path.start_cube[0],
                         dy = path.goal_cube[1] - path.start_cube[1],
                         dz = path.goal_cube[2] - path.start_cube[2];
            printf(",\"straight_mm\":%.3f", ws->cube_mm * sqrt(dx * dx + dy * dy + dz * dz));
        }
        printf(",\"astar\":{\"ok\":%d,\"mm\":%.3f,\"shortcut_mm\":%.3f,\"ms\":%.4f,\"expanded\":%lld,"
               "\"edges_unclear\":%lld}",
               a.ok, a.length_mm, a.shortcut_mm, a.ms, (long long)a.expanded,
               (long long)a.edges_unclear);
        /* Whole plans. */
        for (long r = 0; r < runs; r++) {
            const int64_t t0 = uwmp_now_ns();
            uwmp_planner_plan(&planner, &req, &clock);
            samples[r] = (double)(uwmp_now_ns() - t0) / 1e6;
        }
        print_samples("plan_ms", samples, runs);
        plan_figs_t figs = figures();
        print_figs("plan", &figs);
        if (k3_zero) {
            uwmp_request_t r0 = req;
            r0.settings.k[2] = 0.0;
            const long n0 = runs < 3 ? runs : 3;
            for (long r = 0; r < n0; r++) {
                const int64_t t0 = uwmp_now_ns();
                uwmp_planner_plan(&planner, &r0, &clock);
                samples[r] = (double)(uwmp_now_ns() - t0) / 1e6;
            }
            print_samples("plan_k3_0_ms", samples, n0);
            figs = figures();
            print_figs("plan_k3_0", &figs);
        }
        puts("}");
        fflush(stdout);
    }
    if (tty)
        fputs("\r\033[K", stderr);
    printf("{\"memory\":true,\"sizeof_planner\":%zu,\"sizeof_workspace\":%zu,\"sizeof_path\":%zu,"
           "\"peak_rss_kib\":%ld}\n",
           sizeof(uwmp_planner_t), sizeof(uwmp_workspace_t), sizeof(uwmp_path_t), uwmp_peak_rss_kib());
    return 0;
}
