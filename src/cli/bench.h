/* uwmp-bench: one subcommand per measured concern. Each prints a table a
 * person reads, medians over many runs, and ratios to its peers. */
#ifndef UWMP_BENCH_H
#define UWMP_BENCH_H

typedef struct {
    const char *name;
    const char *summary;
    int (*run)(int argc, char **argv); /* argv[0] is the subcommand */
} uwmp_bench_command_t;

int uwmp_bench_scene(int argc, char **argv);
int uwmp_bench_ik(int argc, char **argv);
int uwmp_bench_path(int argc, char **argv);
int uwmp_bench_plan(int argc, char **argv);

#endif
