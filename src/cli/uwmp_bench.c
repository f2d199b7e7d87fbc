/* uwmp-bench: benchmarks, not timed tests. Quote medians and ratios. */
#include <stdio.h>
#include <string.h>

#include "bench.h"
#include "uwmp/version.h"

static const uwmp_bench_command_t commands[] = {
    {"scene", "scene-load time: validation, domains, distance field", uwmp_bench_scene},
    {"ik", "IK with theta3 fixed: round trip, exactness, time per call, ratio to KDL", uwmp_bench_ik},
    {"path", "GA tip path against the exhaustive per-plane minimum: time, gap, options",
     uwmp_bench_path},
    {"plan", "whole plans (path + postures): success, fallbacks, clearance, time, drag",
     uwmp_bench_plan},
    {"astar", "A* on the cube grid, same clearance: GA path length / shortest grid path",
     uwmp_bench_astar},
    {"record", "per-scene JSON lines for `make bench`: load, path, plan, A*, memory", uwmp_bench_record},
    {"footprint", "static memory: sizeof the planner and of every large member", uwmp_bench_footprint},
};

static void usage(FILE *out)
{
    fputs("usage: uwmp-bench COMMAND [options]\n\ncommands:\n", out);
    for (size_t i = 0; i < sizeof commands / sizeof commands[0]; i++)
        fprintf(out, "  %-8s %s\n", commands[i].name, commands[i].summary);
    fputs("\n`uwmp-bench COMMAND --help` describes each one; `uwmp-bench --version`\n"
          "prints the version.\n",
          out);
}

int main(int argc, char **argv)
{
    if (argc < 2 || !strcmp(argv[1], "-h") || !strcmp(argv[1], "--help")) {
        usage(argc < 2 ? stderr : stdout);
        return argc < 2 ? 2 : 0;
    }
    if (!strcmp(argv[1], "--version")) {
        printf("uwmp-bench %s\n", uwmp_version());
        return 0;
    }
    /* The subcommands that use the planner's path alone build guides with
     * the planner's arena as scratch (planner.h). */
    uwmp_bench_planner.path.guide_queue = &uwmp_bench_planner.guide_queue;
    for (size_t i = 0; i < sizeof commands / sizeof commands[0]; i++)
        if (!strcmp(argv[1], commands[i].name))
            return commands[i].run(argc - 1, argv + 1);
    fprintf(stderr, "uwmp-bench: unknown command '%s'\n", argv[1]);
    usage(stderr);
    return 2;
}
