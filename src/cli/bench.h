/* uwmp-bench: one subcommand per measured concern. Each prints a table a
 * person reads, medians over many runs, and ratios to its peers. */
#ifndef UWMP_BENCH_H
#define UWMP_BENCH_H

typedef struct {
    const char *name;
    const char *summary;
    int (*run)(int argc, char **argv); /* argv[0] is the subcommand */
} uwmp_bench_command_t;

/* One option of a subcommand, for uwmp_bench_options: --NAME stores into
 * dest (a long, int, unsigned long long, a double, an int set to 1 for a
 * FLAG, or a char[size] for a STRING), numbers checked whole and within
 * lo..hi. */
#include <stdio.h>
#include <unistd.h> /* optind: the first operand after uwmp_bench_options */
typedef enum {
    UWMP_BENCH_LONG,
    UWMP_BENCH_INT,
    UWMP_BENCH_U64,
    UWMP_BENCH_DOUBLE,
    UWMP_BENCH_FLAG,
    UWMP_BENCH_STRING
} uwmp_bench_kind_t;
typedef struct {
    const char *name; /* without the leading "--"; NULL ends the table */
    uwmp_bench_kind_t kind;
    void *dest;
    long long lo, hi; /* numbers */
    size_t size;      /* STRING: the size of dest */
} uwmp_bench_option_t;

/* Parse argv (argv[0] is the subcommand) against opts (plus --help).
 * Returns 0 with optind at the first operand; 1 after printing usage on
 * stdout for --help (exit 0); -1 after printing why and usage on stderr
 * (exit 2). */
int uwmp_bench_options(int argc, char **argv, const uwmp_bench_option_t *opts, void (*usage)(FILE *out));
/* What a subcommand returns for uwmp_bench_options's result r != 0. */
#define UWMP_BENCH_OPTIONS_EXIT(r) ((r) > 0 ? 0 : 2)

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
