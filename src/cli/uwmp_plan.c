/* uwmp-plan: plan one problem file: the tip path (GA per plane, paper §3)
 * and the posture at every point (§4), printed for a person or, with
 * --json, as the object of docs/problem-format.md. */
#include <errno.h>
#include <getopt.h>
#include <math.h>
#include <stdbool.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "uwmp/uwmp.h"
#include "util.h"
#include "uwmp/text.h"

static uwmp_problem_t problem; /* large: static, never on the stack */
static uwmp_planner_t planner;

static void usage(FILE *out)
{
    fputs("usage: uwmp-plan [options] FILE.problem\n"
          "\n"
          "Load a problem file (scene + plan request; FILE - reads standard input),\n"
          "build the workspace of cubes, plan the tip path (one GA per plane along the\n"
          "sweep axis, paper section 3) and the arm's posture at every point (theta3\n"
          "sweep, E = k1 g1 + k2 g2 + k3 g3, section 4). Prints a summary and one line\n"
          "per waypoint.\n"
          "\n"
          "  --json              print the result as one JSON object instead\n"
          "  --no-times          print the times (plan_us, path_us, posture_us) as 0, so\n"
          "                      that the same problem and seed give the same bytes\n"
          "  --drag MODEL        paper (A = a sin phi, default), morison (cross-flow force)\n"
          "                      or moment (its moment about the arm's base, N m)\n"
          "  --path-only         plan the tip path only (no postures) and print it\n"
          "  --seed N            override the problem's seed\n"
          "  --deadline-ms MS    override the problem's deadline\n"
          "  --ga-mode MODE      paper (the paper's GA, no extras) or tuned (default)\n"
          "  --path-mode MODE    ga (default) or exact (exhaustive minimum per plane)\n"
          "  --sweep-axis AXIS   x, y (default, as in the paper), z or auto\n"
          "  --summary           print the workspace summary instead of planning (--json: as JSON)\n"
          "  --check             validate only; print nothing on success\n"
          "  --write             print the problem back in canonical form (every key)\n"
          "  -h, --help          this text\n"
          "  --version           the version of uwmp\n"
          "\n"
          "Exit status: 0 ok, 2 bad input (the message names file:line: key) or\n"
          "bad_request, 3 any other failure (start_blocked, goal_blocked, unreachable,\n"
          "no_path, no_posture, deadline). With --json the object is printed in every\n"
          "case where the file parsed.\n"
          "\n"
          "The problem file and the JSON are described in problem-format.md: docs/ of\n"
          "the source tree, share/doc/uwmp/ of an installed uwmp.\n",
          out);
}

static void print_summary(const char *path, const uwmp_problem_t *p, const uwmp_workspace_t *ws,
                          double load_ms)
{
    const uwmp_request_t *r = &p->request;
    printf("problem      %s\n", path);
    printf("grid         %d x %d x %d cubes of %g mm (x %d..%d, y %d..%d, z %d..%d)\n",
           ws->grid_hi[0] - ws->grid_lo[0] + 1, ws->grid_hi[1] - ws->grid_lo[1] + 1,
           ws->grid_hi[2] - ws->grid_lo[2] + 1, ws->cube_mm, ws->grid_lo[0], ws->grid_hi[0],
           ws->grid_lo[1], ws->grid_hi[1], ws->grid_lo[2], ws->grid_hi[2]);
    printf("obstacles    %d cubes in %d domain%s (%d outer cubes), from %d box%s and %d cube%s",
           ws->num_cubes, ws->num_domains, ws->num_domains == 1 ? "" : "s", ws->num_surface,
           p->scene.num_boxes, p->scene.num_boxes == 1 ? "" : "es", p->scene.num_cubes,
           p->scene.num_cubes == 1 ? "" : "s");
    if (ws->num_boxes_outside)
        printf("; %d box%s outside the grid", ws->num_boxes_outside,
               ws->num_boxes_outside == 1 ? "" : "es");
    printf("\n");
    for (int32_t d = 0; d < ws->num_domains && d < 20; d++) {
        const uwmp_domain_t *dom = &ws->domains[d];
        printf("  domain %-3d %5d cubes, x %d..%d, y %d..%d, z %d..%d\n", d, dom->num_cubes, dom->lo[0],
               dom->hi[0], dom->lo[1], dom->hi[1], dom->lo[2], dom->hi[2]);
    }
    if (ws->num_domains > 20)
        printf("  ... %d more domains\n", ws->num_domains - 20);
    printf("field        %d x %d x %d cubes (%lld), distances exact below %g mm\n", ws->field_dims[0],
           ws->field_dims[1], ws->field_dims[2], (long long)ws->field_cells, ws->options.range_mm);
    const char *names[2] = {"start", "goal"};
    const double *pts[2] = {r->start_mm, r->goal_mm};
    for (int i = 0; i < 2; i++) {
        int32_t c[3];
        uwmp_ws_cube_of_point(ws, pts[i], c);
        printf("%-12s (%g, %g, %g) mm, cube (%d, %d, %d), clearance %.1f mm%s\n", names[i], pts[i][0],
               pts[i][1], pts[i][2], c[0], c[1], c[2], uwmp_ws_clearance_mm(ws, c),
               uwmp_ws_clearance_mm(ws, c) >= ws->options.range_mm ? " or more" : "");
    }
    printf("settings     population %d, generations %d, theta3_samples %d, seed %llu, "
           "deadline %g ms\n",
           r->settings.population, r->settings.generations, r->settings.theta3_samples,
           (unsigned long long)r->seed, (double)r->deadline_us / 1000.0);
    printf("scene load   %.3f ms\n", load_ms);
}

/* The workspace summary as one JSON object (--summary --json). */
static void print_summary_json(const uwmp_problem_t *p, const uwmp_workspace_t *ws, double load_ms)
{
    const uwmp_request_t *r = &p->request;
    char b[3][UWMP_NUMBER_CHARS];
    printf("{\n  \"grid\": [%d, %d, %d],\n  \"grid_lo\": [%d, %d, %d],\n  \"cube_mm\": %s,\n",
           ws->grid_hi[0] - ws->grid_lo[0] + 1, ws->grid_hi[1] - ws->grid_lo[1] + 1,
           ws->grid_hi[2] - ws->grid_lo[2] + 1, ws->grid_lo[0], ws->grid_lo[1], ws->grid_lo[2],
           uwmp_format_double(ws->cube_mm, b[0]));
    printf("  \"obstacle_cubes\": %d,\n  \"domains\": %d,\n  \"outer_cubes\": %d,\n"
           "  \"boxes\": %d,\n  \"cubes\": %d,\n  \"boxes_outside\": %d,\n",
           ws->num_cubes, ws->num_domains, ws->num_surface, p->scene.num_boxes, p->scene.num_cubes,
           ws->num_boxes_outside);
    printf("  \"field\": [%d, %d, %d],\n  \"range_mm\": %s,\n", ws->field_dims[0], ws->field_dims[1],
           ws->field_dims[2], uwmp_format_double(ws->options.range_mm, b[0]));
    const char *names[2] = {"start", "goal"};
    const double *pts[2] = {r->start_mm, r->goal_mm};
    for (int i = 0; i < 2; i++) {
        int32_t c[3];
        uwmp_ws_cube_of_point(ws, pts[i], c);
        printf("  \"%s\": { \"mm\": [%s, %s, %s], \"cube\": [%d, %d, %d], ", names[i],
               uwmp_format_double(pts[i][0], b[0]), uwmp_format_double(pts[i][1], b[1]),
               uwmp_format_double(pts[i][2], b[2]), c[0], c[1], c[2]);
        printf("\"clearance_mm\": %s },\n", uwmp_format_double(uwmp_ws_clearance_mm(ws, c), b[0]));
    }
    printf("  \"seed\": %llu,\n  \"deadline_ms\": %s,\n  \"load_us\": %lld\n}\n",
           (unsigned long long)r->seed, uwmp_format_double((double)r->deadline_us / 1000.0, b[0]),
           (long long)(load_ms * 1000.0));
}

static void print_path(const uwmp_path_t *p, uwmp_status_t st, double plan_ms)
{
    const char axis = "xyz"[p->axis % 3];
    printf("status       %s%s%s\n", uwmp_status_name(st), p->message[0] ? ": " : "", p->message);
    printf("sweep axis   %c, %d points\n", axis, p->depth);
    printf("%5s %16s %22s %10s %5s\n", "point", "cube", "tip_mm", "F_mm", "rank");
    for (int32_t i = 0; i < p->depth; i++) {
        double mm[3];
        char cube[48], tip[64];
        uwmp_ws_cube_centre_mm(p->ws, p->cube[i], mm);
        snprintf(cube, sizeof cube, "(%d, %d, %d)", p->cube[i][0], p->cube[i][1], p->cube[i][2]);
        snprintf(tip, sizeof tip, "(%g, %g, %g)", mm[0], mm[1], mm[2]);
        printf("%5d %16s %22s %10.1f %5d\n", i, cube, tip, p->cost[i], p->alt[i]);
    }
    printf("generations  %lld, cost evaluations %lld\n", (long long)p->generations_total,
           (long long)p->evaluations_total);
    printf("dead ends    %d backtracks, %d blocked segments, %d planes rescued by a scan\n",
           p->backtracks, p->blocked_segments, p->planes_rescued);
    printf("deadline     %d planes cut short%s\n", p->planes_cut,
           p->planes_cut ? " (the path may differ from an uncut run with this seed)" : "");
    printf("plan time    %.3f ms\n", plan_ms);
}

static void print_plan(const uwmp_planner_t *pl, uwmp_status_t st)
{
    const uwmp_trajectory_t *t = &pl->traj;
    printf("status       %s%s%s\n", uwmp_status_name(st), t->message[0] ? ": " : "", t->message);
    printf("%5s %15s %24s %42s %8s %9s %7s\n", "point", "cube", "tip_mm", "joints_rad", "clear_mm",
           "drag_m2", "E");
    double min_clear = INFINITY;
    for (int32_t i = 0; i < t->num_waypoints; i++) {
        const uwmp_waypoint_t *w = &t->waypoint[i];
        char cube[40], tip[48], q[96];
        snprintf(cube, sizeof cube, "(%d, %d, %d)", w->cube[0], w->cube[1], w->cube[2]);
        snprintf(tip, sizeof tip, "(%.1f, %.1f, %.1f)", w->tip_mm[0], w->tip_mm[1], w->tip_mm[2]);
        snprintf(q, sizeof q, "%5.2f %5.2f %5.2f %5.2f %5.2f %5.2f %5.2f", w->joints_rad[0],
                 w->joints_rad[1], w->joints_rad[2], w->joints_rad[3], w->joints_rad[4],
                 w->joints_rad[5], w->joints_rad[6]);
        printf("%5d %15s %24s %42s %8.1f %9.5f %7.3f\n", i, cube, tip, q, w->clearance_mm,
               w->drag_area_m2, w->evaluation);
        min_clear = fmin(min_clear, w->clearance_mm);
    }
    if (t->num_waypoints)
        printf("waypoints    %d along %c; smallest link clearance %.1f mm\n", t->num_waypoints,
               "xyz"[t->axis % 3], min_clear);
    else
        printf("waypoints    none (no link clearance to report)\n");
    if (t->num_waypoints)
        printf("motion       %.2f s rest to rest, peak joint speed %.0f %% of its limit; drag on the "
               "vehicle "
               "|F| peak %.3g N mean %.3g N, |M| peak %.3g N m mean %.3g N m\n",
               t->duration_s, 100.0 * t->peak_velocity_ratio, t->peak_base_force_n, t->mean_base_force_n,
               t->peak_base_moment_nm, t->mean_base_moment_nm);
    printf("search       %lld generations, %lld IK calls, %lld link checks, %d fallbacks, "
           "%d backtracks, %d planes cut by the deadline\n",
           (long long)t->generations_total, (long long)t->ik_calls, (long long)t->collision_checks,
           t->fallbacks, t->backtracks, t->planes_cut);
    printf("postures     %lld entered, %lld scored, %lld motions blocked (chain search)\n",
           (long long)t->nodes_entered, (long long)t->nodes_scored, (long long)t->motions_blocked);
    printf("plan time    %.3f ms\n", (double)t->plan_us / 1000.0);
}

/* A plan refused as bad_request names its field ("start_joints: joint 1
 * ..."): say it on stderr as every problem-file error is said,
 * file:line: key: message (the line where the key was given, if it was). */
static void report_bad_request(const char *path, const uwmp_problem_t *p, const char *message)
{
    char key[32] = "";
    const char *colon = strchr(message, ':');
    if (colon && (size_t)(colon - message) < sizeof key)
        memcpy(key, message, (size_t)(colon - message));
    const long line = key[0] ? uwmp_problem_key_line(p, key) : 0;
    if (line > 0)
        fprintf(stderr, "%s:%ld: %s\n", path, line, message);
    else
        fprintf(stderr, "%s: %s\n", path, message);
}

static int parse_word(const char *opt, const char *arg, const char *const *words)
{
    for (int i = 0; words[i]; i++)
        if (!strcmp(arg, words[i]))
            return i;
    fprintf(stderr, "uwmp-plan: %s: unknown value '%s'\n", opt, arg);
    exit(2);
}

int main(int argc, char **argv)
{
    enum { PLAN, PATH, SUMMARY, CHECK, WRITE } mode = PLAN;
    bool json = false, no_times = false;
    static const struct option opts[] = {{"summary", no_argument, NULL, 's'},
                                         {"json", no_argument, NULL, 'j'},
                                         {"no-times", no_argument, NULL, 'T'},
                                         {"path-only", no_argument, NULL, 'p'},
                                         {"drag", required_argument, NULL, 'd'},
                                         {"check", no_argument, NULL, 'c'},
                                         {"write", no_argument, NULL, 'w'},
                                         {"seed", required_argument, NULL, 'S'},
                                         {"deadline-ms", required_argument, NULL, 'D'},
                                         {"ga-mode", required_argument, NULL, 'G'},
                                         {"path-mode", required_argument, NULL, 'P'},
                                         {"sweep-axis", required_argument, NULL, 'A'},
                                         {"help", no_argument, NULL, 'h'},
                                         {"version", no_argument, NULL, 'V'},
                                         {NULL, 0, NULL, 0}};
    static const char *const ga_modes[] = {"paper", "tuned", NULL};
    static const char *const path_modes[] = {"ga", "exact", NULL};
    static const char *const axes[] = {"x", "y", "z", "auto", NULL};
    static const char *const drags[] = {"paper", "morison", "moment", NULL};
    int drag = -1;
    const char *seed_arg = NULL, *deadline_arg = NULL;
    int ga_mode = -1, path_mode = -1, sweep = -1;
    int c;
    while ((c = getopt_long(argc, argv, "h", opts, NULL)) != -1) {
        switch (c) {
        case 's': mode = SUMMARY; break;
        case 'j': json = true; break;
        case 'T': no_times = true; break;
        case 'p': mode = PATH; break;
        case 'd': drag = parse_word("--drag", optarg, drags); break;
        case 'c': mode = CHECK; break;
        case 'w': mode = WRITE; break;
        case 'S': seed_arg = optarg; break;
        case 'D': deadline_arg = optarg; break;
        case 'G': ga_mode = parse_word("--ga-mode", optarg, ga_modes); break;
        case 'P': path_mode = parse_word("--path-mode", optarg, path_modes); break;
        case 'A': sweep = parse_word("--sweep-axis", optarg, axes); break;
        case 'h': usage(stdout); return 0;
        case 'V': printf("uwmp-plan %s\n", uwmp_version()); return 0;
        default: usage(stderr); return 2;
        }
    }
    if (optind != argc - 1) {
        fprintf(stderr, "uwmp-plan: expected one problem file\n");
        usage(stderr);
        return 2;
    }
    if (json && mode != PLAN && mode != SUMMARY) {
        fprintf(stderr, "uwmp-plan: --json prints a plan or, with --summary, the summary; "
                        "not with --path-only, --check or --write\n");
        return 2;
    }
    const char *path = strcmp(argv[optind], "-") ? argv[optind] : "stdin"; /* as in errors */
    if (uwmp_cli_load_problem(argv[optind], &problem) != 0)
        return 2;
    uwmp_request_t *req = &problem.request;
    if (seed_arg) {
        char *end;
        errno = 0;
        const unsigned long long v = strtoull(seed_arg, &end, 10);
        if (*end || errno || seed_arg[0] == '-' || v > INT64_MAX) {
            fprintf(stderr, "uwmp-plan: --seed: expected an integer in 0..%lld\n", (long long)INT64_MAX);
            return 2;
        }
        req->seed = v;
    }
    if (deadline_arg) {
        char *end;
        const double ms = strtod(deadline_arg, &end);
        if (*end || !(ms > 0 && ms <= UWMP_MAX_DEADLINE_US / 1000.0)) {
            fprintf(stderr, "uwmp-plan: --deadline-ms: expected a number in (0, %d]\n",
                    UWMP_MAX_DEADLINE_US / 1000);
            return 2;
        }
        req->deadline_us = (int64_t)(ms * 1000.0 + 0.5);
    }
    if (ga_mode == 0)
        uwmp_ga_options_paper(&req->settings.ga);
    else if (ga_mode == 1)
        uwmp_ga_options_tuned(&req->settings.ga);
    if (path_mode >= 0)
        req->settings.path_mode = (uwmp_path_mode_t)path_mode;
    if (sweep >= 0)
        req->settings.sweep_axis = (uwmp_sweep_t)sweep;
    if (drag >= 0)
        req->settings.drag_model = (uwmp_drag_model_t)drag;
    if (mode == WRITE)
        return uwmp_problem_write(stdout, &problem) == 0 ? 0 : 3;
    uwmp_fault_t fault;
    if (uwmp_planner_init(&planner, NULL, &fault) != UWMP_OK) {
        fprintf(stderr, "uwmp-plan: arm model: %s: %s\n", fault.field, fault.message);
        return 3;
    }
    const int64_t t0 = uwmp_now_ns();
    const uwmp_err_t e = uwmp_planner_set_scene(&planner, &problem.scene, &fault);
    const double load_ms = (double)(uwmp_now_ns() - t0) / 1e6;
    if (e != UWMP_OK) {
        /* a whole-scene key (cube_mm, bounds_mm) has one line; an entry's
         * fault (box_mm i) names its index instead */
        const long line = fault.index < 0 ? uwmp_problem_key_line(&problem, fault.field) : 0;
        if (line > 0)
            fprintf(stderr, "%s:%ld: %s: %s\n", path, line, fault.field, fault.message);
        else
            fprintf(stderr, "%s: %s: %s\n", path, fault.field, fault.message);
        return 2;
    }
    if (mode == SUMMARY && json)
        print_summary_json(&problem, &planner.ws, load_ms);
    else if (mode == SUMMARY)
        print_summary(path, &problem, &planner.ws, load_ms);
    if (mode == SUMMARY || mode == CHECK)
        return 0;
    const uwmp_clock_t clock = uwmp_monotonic_clock();
    uwmp_status_t st;
    if (mode == PATH) {
        const int64_t t1 = uwmp_now_ns();
        st = uwmp_path_plan(&planner.path, &planner.ws, req, &clock);
        print_path(&planner.path, st, (double)(uwmp_now_ns() - t1) / 1e6);
    } else {
        st = uwmp_planner_plan(&planner, req, &clock);
        if (no_times)
            planner.traj.plan_us = planner.traj.path_us = planner.traj.posture_us = 0;
        if (json)
            uwmp_trajectory_write_json(stdout, &planner.traj, planner.arm.name, req->seed);
        else
            print_plan(&planner, st);
    }
    if (st == UWMP_STATUS_BAD_REQUEST)
        report_bad_request(path, &problem, planner.traj.message);
    return st == UWMP_STATUS_OK ? 0 : st == UWMP_STATUS_BAD_REQUEST ? 2 : 3;
}
