/* uwmp-bench footprint: the static memory of the planner, member by
 * member (config.h's capacities fix every size at compile time). The
 * README's memory figures come from this table. */
#include <stddef.h>
#include <stdio.h>
#include <string.h>

#include "bench.h"

typedef struct {
    int depth; /* indentation: 0 the whole, 1 a member, 2 a member's member, ... */
    const char *name;
    size_t bytes;
} footprint_row_t;

#define MEMBER(depth, type, member)                           \
    {                                                         \
        depth, #type "." #member, sizeof(((type *)0)->member) \
    }

static const footprint_row_t rows[] = {
    {0, "uwmp_planner_t", sizeof(uwmp_planner_t)},
    MEMBER(1, uwmp_planner_t, ws),
    MEMBER(2, uwmp_workspace_t, cell),
    MEMBER(2, uwmp_workspace_t, cubes),
    MEMBER(2, uwmp_workspace_t, surface),
    MEMBER(2, uwmp_workspace_t, domains),
    MEMBER(2, uwmp_workspace_t, domain_entry),
    MEMBER(1, uwmp_planner_t, path),
    MEMBER(2, uwmp_path_t, guide),
    MEMBER(2, uwmp_path_t, ranked),
    MEMBER(2, uwmp_path_t, cube),
    MEMBER(2, uwmp_path_t, ga),
    MEMBER(2, uwmp_path_t, penalty),
    {1, "arena (one storage for the three below)", UWMP_PLANNER_ARENA_BYTES},
    MEMBER(2, uwmp_planner_t, chain),
    MEMBER(3, uwmp_chain_t, node),
    MEMBER(3, uwmp_chain_t, sample),
    MEMBER(3, uwmp_chain_t, site),
    MEMBER(3, uwmp_chain_t, goal_rad),
    MEMBER(3, uwmp_chain_t, frame),
    MEMBER(3, uwmp_chain_t, cache_rad), /* the joints cache (and cache_node, 4 B a slot) */
    MEMBER(2, uwmp_planner_t, guide_queue),
    MEMBER(2, uwmp_planner_t, candidates),
    MEMBER(1, uwmp_planner_t, posture),
    MEMBER(1, uwmp_planner_t, scene),
    MEMBER(1, uwmp_planner_t, traj),
    MEMBER(1, uwmp_planner_t, postures),
    {0, "uwmp_guide_t", sizeof(uwmp_guide_t)},
    MEMBER(1, uwmp_guide_t, excess_mm), /* and, during the build, the keys (a union) */
    {0, "uwmp_guide_queue_t (the guide's build scratch)", sizeof(uwmp_guide_queue_t)},
    MEMBER(1, uwmp_guide_queue_t, order),
    {0, "uwmp_problem_t (the CLI programs' problem file)", sizeof(uwmp_problem_t)},
};

static void usage(FILE *out)
{
    fputs("usage: uwmp-bench footprint\n"
          "\n"
          "Print sizeof of the planner and of every large member (bytes and MiB),\n"
          "the static memory uwmpd and the CLI programs hold for one planner at\n"
          "the capacities of config.h. uwmpd adds its LCM bridge buffers (see\n"
          "`size build/bin/uwmpd`); uwmp-bench holds one planner and one problem.\n",
          out);
}

int uwmp_bench_footprint(int argc, char **argv)
{
    const uwmp_bench_option_t opts[] = {{NULL, 0, NULL, 0, 0, 0}};
    const int parsed = uwmp_bench_options(argc, argv, opts, usage);
    if (parsed)
        return UWMP_BENCH_OPTIONS_EXIT(parsed);
    if (optind != argc) {
        fprintf(stderr, "uwmp-bench footprint: unexpected argument '%s'\n", argv[optind]);
        usage(stderr);
        return 2;
    }
    printf("%-56s %12s %9s\n", "struct.member", "bytes", "MiB");
    for (size_t i = 0; i < sizeof rows / sizeof rows[0]; i++)
        printf("%*s%-*s %12zu %9.2f\n", 2 * rows[i].depth, "", 56 - 2 * rows[i].depth, rows[i].name,
               rows[i].bytes, (double)rows[i].bytes / 1048576.0);
    const size_t bench = sizeof(uwmp_planner_t) + sizeof(uwmp_problem_t);
    printf("%-56s %12zu %9.2f\n", "total: one planner (uwmpd's core state)", sizeof(uwmp_planner_t),
           (double)sizeof(uwmp_planner_t) / 1048576.0);
    printf("%-56s %12zu %9.2f\n", "total: uwmp-bench (one planner + one problem)", bench,
           (double)bench / 1048576.0);
    return 0;
}
