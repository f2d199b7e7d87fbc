/* The one problem and planner that every uwmp-bench subcommand uses
 * (bench.h). */
#include "bench.h"

uwmp_problem_t uwmp_bench_problem;
uwmp_planner_t uwmp_bench_planner;
