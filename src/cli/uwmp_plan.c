/* uwmp-plan: plan one problem file.
 *
 * This session's build loads and validates the problem and builds the
 * workspace of cubes; the GA path (issue 3) and the postures (issue 5) come
 * next, and --json will print the object of problem-format.md. */
#include <getopt.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "uwmp/uwmp.h"
#include "util.h"

static uwmp_problem_t problem;   /* large: static, never on the stack */
static uwmp_workspace_t workspace;

static void usage(FILE *out)
{
    fputs("usage: uwmp-plan [options] FILE.problem\n"
          "\n"
          "Load a problem file (scene + plan request, see docs/problem-format.md),\n"
          "validate it and build the workspace of cubes.\n"
          "\n"
          "  --summary     print the workspace summary (the default for now)\n"
          "  --check       validate only; print nothing on success\n"
          "  --write       print the problem back in canonical form (every key)\n"
          "  -h, --help    this text\n"
          "\n"
          "Exit status: 0 ok, 2 bad input (the message names file:line: key),\n"
          "3 any other failure. Planning itself (--json) arrives with issues 3-5.\n",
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
        printf("  domain %-3d %5d cubes, x %d..%d, y %d..%d, z %d..%d\n", d, dom->num_cubes,
               dom->lo[0], dom->hi[0], dom->lo[1], dom->hi[1], dom->lo[2], dom->hi[2]);
    }
    if (ws->num_domains > 20)
        printf("  ... %d more domains\n", ws->num_domains - 20);
    printf("field        %d x %d x %d cubes (%lld), distances exact below %g mm\n",
           ws->field_dims[0], ws->field_dims[1], ws->field_dims[2], (long long)ws->field_cells,
           ws->options.range_mm);
    const char *names[2] = {"start", "goal"};
    const double *pts[2] = {r->start_mm, r->goal_mm};
    for (int i = 0; i < 2; i++) {
        int32_t c[3];
        uwmp_ws_cube_of_point(ws, pts[i], c);
        printf("%-12s (%g, %g, %g) mm, cube (%d, %d, %d), clearance %.1f mm%s\n", names[i],
               pts[i][0], pts[i][1], pts[i][2], c[0], c[1], c[2], uwmp_ws_clearance_mm(ws, c),
               uwmp_ws_clearance_mm(ws, c) >= ws->options.range_mm ? " or more" : "");
    }
    printf("settings     population %d, generations %d, theta3_samples %d, seed %llu, "
           "deadline %g ms\n",
           r->settings.population, r->settings.generations, r->settings.theta3_samples,
           (unsigned long long)r->seed, (double)r->deadline_us / 1000.0);
    printf("scene load   %.3f ms\n", load_ms);
}

int main(int argc, char **argv)
{
    enum { SUMMARY, CHECK, WRITE } mode = SUMMARY;
    static const struct option opts[] = {{"summary", no_argument, NULL, 's'},
                                         {"check", no_argument, NULL, 'c'},
                                         {"write", no_argument, NULL, 'w'},
                                         {"help", no_argument, NULL, 'h'},
                                         {NULL, 0, NULL, 0}};
    int c;
    while ((c = getopt_long(argc, argv, "h", opts, NULL)) != -1) {
        switch (c) {
        case 's': mode = SUMMARY; break;
        case 'c': mode = CHECK; break;
        case 'w': mode = WRITE; break;
        case 'h': usage(stdout); return 0;
        default: usage(stderr); return 2;
        }
    }
    if (optind != argc - 1) {
        fprintf(stderr, "uwmp-plan: expected one problem file\n");
        usage(stderr);
        return 2;
    }
    const char *path = argv[optind];
    uwmp_parse_error_t perr;
    if (uwmp_problem_load(path, &problem, &perr) != 0) {
        char msg[600];
        uwmp_parse_error_format(&perr, msg, sizeof msg);
        fprintf(stderr, "%s\n", msg);
        return 2;
    }
    if (mode == WRITE)
        return uwmp_problem_write(stdout, &problem) == 0 ? 0 : 3;
    uwmp_fault_t fault;
    const int64_t t0 = uwmp_now_ns();
    const uwmp_err_t e = uwmp_ws_build(&workspace, &problem.scene, NULL, &fault);
    const double load_ms = (double)(uwmp_now_ns() - t0) / 1e6;
    if (e != UWMP_OK) {
        fprintf(stderr, "%s: %s: %s\n", path, fault.field, fault.message);
        return 2;
    }
    if (mode == SUMMARY)
        print_summary(path, &problem, &workspace, load_ms);
    return 0;
}
