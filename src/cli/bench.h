/* uwmp-bench: one subcommand per measured concern. Each prints a table a
 * person reads, medians over many runs, and ratios to its peers. */
#ifndef UWMP_BENCH_H
#define UWMP_BENCH_H

typedef struct {
    const char *name;
    const char *summary;
    int (*run)(int argc, char **argv); /* argv[0] is the subcommand */
} uwmp_bench_command_t;

#include "uwmp/uwmp.h"

/* One problem and one planner for every subcommand (a process runs one):
 * the planner's workspace and path serve the subcommands that need only
 * those, so the program's static memory is about one planner's
 * (bench_state.c; `uwmp-bench footprint` prints it). */
extern uwmp_problem_t uwmp_bench_problem;
extern uwmp_planner_t uwmp_bench_planner;

int uwmp_bench_scene(int argc, char **argv);
int uwmp_bench_footprint(int argc, char **argv); /* bench_footprint.c (issue 13) */
int uwmp_bench_ik(int argc, char **argv);
int uwmp_bench_path(int argc, char **argv);
int uwmp_bench_plan(int argc, char **argv);
int uwmp_bench_astar(int argc, char **argv);  /* bench_astar.c (issue 8) */
int uwmp_bench_record(int argc, char **argv); /* bench_record.c (issue 8) */

/* bench_astar.c: A* on the 26-connected cube graph under the GA's clearance
 * rule, shared with bench_record.c. */
#include <stdint.h>
#include "uwmp/workspace.h"
typedef struct {
    int ok;
    double length_mm, shortcut_mm, ms, total_ms;
    int64_t expanded, nodes, edges_unclear;
} uwmp_astar_result_t;
uwmp_astar_result_t uwmp_bench_astar_run(const uwmp_workspace_t *ws, const int32_t start[3],
                                         const int32_t goal[3], double clearance_mm);
double uwmp_bench_cube_path_mm(const uwmp_workspace_t *ws, const int32_t (*cube)[3], int32_t count);

#endif
