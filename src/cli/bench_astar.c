/* uwmp-bench astar: the shortest tip path on the cube grid, for the GA's
 * path-length ratio (issue 8).
 *
 * A* on the 26-connected graph of the workspace's cubes, Euclidean step
 * costs between cube centres, Euclidean heuristic (consistent, so the first
 * time the goal is popped its cost is the shortest). A cube is free by the
 * GA's own rule: uwmp_ws_d2q(ws, c) >= uwmp_ws_d2q_threshold(ws,
 * clearance_min_mm), and in the grid. Edges are not checked (the GA's
 * segments are, with uwmp_segment_clear); the found path's edges are
 * checked afterwards and the ones that pass closer than the clearance are
 * counted, so the A* length is a lower bound of any path under the node
 * rule. A second reference: the A* path shortened greedily by line of sight
 * (uwmp_segment_clear, exact), i.e. the any-angle-like shortest path a
 * planner with straight segments could reach near the grid optimum.
 *
 * A benchmark program, not the core: it allocates. */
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
#define workspace (uwmp_bench_planner.ws)
#define path (uwmp_bench_planner.path)
static double samples[MAX_RUNS];

/* ---- A* ------------------------------------------------------------------ */

typedef struct {
    float f;
    int64_t node;
} heap_item_t;

typedef struct {
    int64_t cap;     /* nodes the arrays below are sized for */
    uint32_t *stamp; /* == epoch: seen in this search */
    float *g;
    uint8_t *dir; /* parent direction (0..25), 255 none; bit 7 set: closed */
    heap_item_t *heap;
    int64_t heap_n, heap_cap;
    uint32_t epoch;
    int64_t *nodes; /* the path, goal to start */
    int64_t nodes_cap;
} astar_work_t;

static astar_work_t aw;

static int dirs[26][3];
static float dir_len[26];

static void heap_push(float f, int64_t node)
{
    if (aw.heap_n == aw.heap_cap) {
        aw.heap_cap = aw.heap_cap ? aw.heap_cap * 2 : 1 << 16;
        aw.heap = realloc(aw.heap, (size_t)aw.heap_cap * sizeof *aw.heap);
        if (!aw.heap) {
            fputs("uwmp-bench astar: out of memory\n", stderr);
            exit(3);
        }
    }
    int64_t i = aw.heap_n++;
    while (i > 0) {
        const int64_t p = (i - 1) / 2;
        if (aw.heap[p].f <= f)
            break;
        aw.heap[i] = aw.heap[p];
        i = p;
    }
    aw.heap[i] = (heap_item_t){f, node};
}

static heap_item_t heap_pop(void)
{
    const heap_item_t top = aw.heap[0];
    const heap_item_t last = aw.heap[--aw.heap_n];
    int64_t i = 0;
    for (;;) {
        int64_t c = 2 * i + 1;
        if (c >= aw.heap_n)
            break;
        if (c + 1 < aw.heap_n && aw.heap[c + 1].f < aw.heap[c].f)
            c++;
        if (aw.heap[c].f >= last.f)
            break;
        aw.heap[i] = aw.heap[c];
        i = c;
    }
    if (aw.heap_n > 0)
        aw.heap[i] = last;
    return top;
}

static void astar_init_dirs(void)
{
    int n = 0;
    for (int dz = -1; dz <= 1; dz++)
        for (int dy = -1; dy <= 1; dy++)
            for (int dx = -1; dx <= 1; dx++)
                if (dx || dy || dz) {
                    dirs[n][0] = dx;
                    dirs[n][1] = dy;
                    dirs[n][2] = dz;
                    dir_len[n] = (float)sqrt((double)(dx * dx + dy * dy + dz * dz));
                    n++;
                }
}

static int astar_reserve(int64_t cells)
{
    if (cells <= aw.cap)
        return 0;
    free(aw.stamp);
    free(aw.g);
    free(aw.dir);
    /* calloc: pages become resident only where the search goes. */
    aw.stamp = calloc((size_t)cells, sizeof *aw.stamp);
    aw.g = malloc((size_t)cells * sizeof *aw.g);
    aw.dir = malloc((size_t)cells);
    aw.cap = cells;
    aw.epoch = 0;
    return aw.stamp && aw.g && aw.dir ? 0 : -1;
}

uwmp_astar_result_t uwmp_bench_astar_run(const uwmp_workspace_t *ws, const int32_t start[3],
                                         const int32_t goal[3], double clearance_mm)
{
    uwmp_astar_result_t r;
    memset(&r, 0, sizeof r);
    if (!dir_len[0])
        astar_init_dirs();
    const int64_t t0 = uwmp_now_ns();
    int32_t n[3];
    for (int a = 0; a < 3; a++)
        n[a] = ws->grid_hi[a] - ws->grid_lo[a] + 1;
    const int64_t cells = (int64_t)n[0] * n[1] * n[2];
    if (astar_reserve(cells) != 0) {
        fputs("uwmp-bench astar: out of memory\n", stderr);
        exit(3);
    }
    if (++aw.epoch == 0) { /* wrapped: start over */
        memset(aw.stamp, 0, (size_t)cells * sizeof *aw.stamp);
        aw.epoch = 1;
    }
    const uint32_t need = uwmp_ws_d2q_threshold(ws, clearance_mm);
#define IDX(x, y, z) (((int64_t)(z)*n[1] + (y)) * n[0] + (x))
    const int32_t s[3] = {start[0] - ws->grid_lo[0], start[1] - ws->grid_lo[1],
                          start[2] - ws->grid_lo[2]};
    const int32_t gl[3] = {goal[0] - ws->grid_lo[0], goal[1] - ws->grid_lo[1], goal[2] - ws->grid_lo[2]};
    const int64_t snode = IDX(s[0], s[1], s[2]), gnode = IDX(gl[0], gl[1], gl[2]);
    aw.heap_n = 0;
    aw.stamp[snode] = aw.epoch;
    aw.g[snode] = 0.0f;
    aw.dir[snode] = 255;
    const float c = (float)ws->cube_mm;
#define H(x, y, z) \
    (c *           \
     sqrtf((float)(((x)-gl[0]) * ((x)-gl[0]) + ((y)-gl[1]) * ((y)-gl[1]) + ((z)-gl[2]) * ((z)-gl[2]))))
    heap_push(H(s[0], s[1], s[2]), snode);
    const int64_t plane = (int64_t)n[0] * n[1];
    while (aw.heap_n > 0) {
        const heap_item_t it = heap_pop();
        const int64_t u = it.node;
        if (aw.dir[u] != 255 && (aw.dir[u] & 0x80))
            continue; /* closed already (stale heap entry) */
        if (u == snode && r.expanded > 0)
            continue;
        r.expanded++;
        if (u == gnode) {
            r.ok = 1;
            break;
        }
        if (u != snode)
            aw.dir[u] |= 0x80;
        const int32_t uz = (int32_t)(u / plane), uy = (int32_t)((u % plane) / n[0]),
                      ux = (int32_t)(u % n[0]);
        const float gu = aw.g[u];
        for (int d = 0; d < 26; d++) {
            const int32_t vx = ux + dirs[d][0], vy = uy + dirs[d][1], vz = uz + dirs[d][2];
            if (vx < 0 || vy < 0 || vz < 0 || vx >= n[0] || vy >= n[1] || vz >= n[2])
                continue;
            const int64_t v = IDX(vx, vy, vz);
            const float gv = gu + c * dir_len[d];
            if (aw.stamp[v] == aw.epoch) {
                if ((aw.dir[v] != 255 && (aw.dir[v] & 0x80)) || v == snode || aw.g[v] <= gv)
                    continue;
            } else {
                const int32_t cube[3] = {vx + ws->grid_lo[0], vy + ws->grid_lo[1], vz + ws->grid_lo[2]};
                aw.stamp[v] = aw.epoch;
                if (uwmp_ws_d2q(ws, cube) < need) {
                    aw.dir[v] = 0x80 | 0x40; /* blocked: closed for good */
                    continue;
                }
            }
            aw.g[v] = gv;
            aw.dir[v] = (uint8_t)d;
            heap_push(gv + H(vx, vy, vz), v);
        }
    }
    r.ms = (double)(uwmp_now_ns() - t0) / 1e6;
    if (!r.ok)
        return r;
    r.length_mm = aw.g[gnode];
    /* The path, goal to start, then checked and shortened. */
    int64_t count = 0;
    for (int64_t v = gnode;;) {
        if (count == aw.nodes_cap) {
            aw.nodes_cap = aw.nodes_cap ? aw.nodes_cap * 2 : 4096;
            aw.nodes = realloc(aw.nodes, (size_t)aw.nodes_cap * sizeof *aw.nodes);
            if (!aw.nodes)
                exit(3);
        }
        aw.nodes[count++] = v;
        if (v == snode)
            break;
        const int d = aw.dir[v] & 0x3f;
        const int32_t vz = (int32_t)(v / plane), vy = (int32_t)((v % plane) / n[0]),
                      vx = (int32_t)(v % n[0]);
        v = IDX(vx - dirs[d][0], vy - dirs[d][1], vz - dirs[d][2]);
    }
    r.nodes = count;
#define CUBE_OF(v, out)                                              \
    do {                                                             \
        (out)[2] = (int32_t)((v) / plane) + ws->grid_lo[2];          \
        (out)[1] = (int32_t)(((v) % plane) / n[0]) + ws->grid_lo[1]; \
        (out)[0] = (int32_t)((v) % n[0]) + ws->grid_lo[0];           \
    } while (0)
    for (int64_t i = 0; i + 1 < count; i++) {
        int32_t a[3], b[3];
        CUBE_OF(aw.nodes[i], a);
        CUBE_OF(aw.nodes[i + 1], b);
        r.edges_unclear += !uwmp_segment_clear(ws, a, b, clearance_mm);
    }
    /* Greedy line-of-sight shortening: from each kept node, the farthest
     * later node whose straight segment keeps the clearance. */
    double len = 0.0;
    int64_t i = count - 1; /* the start */
    while (i > 0) {
        int32_t a[3];
        CUBE_OF(aw.nodes[i], a);
        int64_t j = 0;
        for (; j < i - 1; j++) {
            int32_t b[3];
            CUBE_OF(aw.nodes[j], b);
            if (uwmp_segment_clear(ws, a, b, clearance_mm))
                break;
        }
        int32_t b[3];
        CUBE_OF(aw.nodes[j], b);
        const double dx = b[0] - a[0], dy = b[1] - a[1], dz = b[2] - a[2];
        len += ws->cube_mm * sqrt(dx * dx + dy * dy + dz * dz);
        i = j;
    }
    r.shortcut_mm = len;
    r.total_ms = (double)(uwmp_now_ns() - t0) / 1e6;
#undef IDX
#undef H
#undef CUBE_OF
    return r;
}

double uwmp_bench_cube_path_mm(const uwmp_workspace_t *ws, const int32_t (*cube)[3], int32_t count)
{
    double len = 0.0;
    for (int32_t i = 0; i + 1 < count; i++) {
        const double dx = cube[i + 1][0] - cube[i][0], dy = cube[i + 1][1] - cube[i][1],
                     dz = cube[i + 1][2] - cube[i][2];
        len += ws->cube_mm * sqrt(dx * dx + dy * dy + dz * dz);
    }
    return len;
}

/* ---- the subcommand -------------------------------------------------------- */

static void usage(FILE *out)
{
    fputs("usage: uwmp-bench astar [--runs N] [--jsonl] FILE.problem...\n"
          "\n"
          "For each problem: A* on the 26-connected cube graph under the GA's\n"
          "clearance rule (a cube is free iff its centre keeps clearance_min_mm),\n"
          "Euclidean step costs: the shortest tip path on the grid; the same path\n"
          "shortened by line of sight (uwmp_segment_clear); and the GA tip path\n"
          "(uwmp_path_plan at the problem's seed, time median of N runs, default 5).\n"
          "Lengths between cube centres, start cube to goal cube. Prints the ratio\n"
          "GA / A* per file (--jsonl: one JSON object per file) and a summary.\n",
          out);
}

static int cmp_double(const void *a, const void *b)
{
    const double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

int uwmp_bench_astar(int argc, char **argv)
{
    long runs = 5;
    int jsonl = 0;
    const uwmp_bench_option_t opts[] = {{"runs", UWMP_BENCH_LONG, &runs, 1, MAX_RUNS, 0},
                                        {"jsonl", UWMP_BENCH_FLAG, &jsonl, 0, 0, 0},
                                        {NULL, 0, NULL, 0, 0, 0}};
    const int parsed = uwmp_bench_options(argc, argv, opts, usage);
    if (parsed)
        return UWMP_BENCH_OPTIONS_EXIT(parsed);
    const long files = argc - optind;
    if (runs < 1 || runs > MAX_RUNS || files < 1) {
        usage(stderr);
        return 2;
    }
    double *ratio = calloc((size_t)files, sizeof *ratio);
    double *ratio_sc = calloc((size_t)files, sizeof *ratio_sc);
    long nratio = 0, astar_ok = 0, ga_ok = 0, unclear_paths = 0;
    double astar_ms_sum = 0.0;
    const int tty = isatty(2);
    if (!jsonl)
        printf("%-44s %8s %10s %10s %10s %8s %8s %9s\n", "scene", "ga", "ga_mm", "astar_mm", "short_mm",
               "ga/A*", "ga/short", "astar_ms");
    for (int f = optind; f < argc; f++) {
        if (tty)
            fprintf(stderr, "\r%ld/%ld %s ", (long)f - optind + 1, files, argv[f]);
        if (uwmp_cli_load_problem(argv[f], &problem) != 0)
            return 2;
        uwmp_fault_t fault;
        if (uwmp_ws_build(&workspace, &problem.scene, NULL, &fault) != UWMP_OK) {
            fprintf(stderr, "%s: %s: %s\n", argv[f], fault.field, fault.message);
            return 2;
        }
        const uwmp_clock_t clock = uwmp_monotonic_clock();
        uwmp_status_t st = UWMP_STATUS_INTERNAL;
        for (long r = 0; r < runs; r++) {
            const int64_t t0 = uwmp_now_ns();
            st = uwmp_path_plan(&path, &workspace, &problem.request, &clock);
            samples[r] = (double)(uwmp_now_ns() - t0) / 1e6;
        }
        const uwmp_stats_t ts = uwmp_stats(samples, (size_t)runs);
        /* path_begin resolved the end cubes even when the path failed later. */
        uwmp_astar_result_t a = {0};
        if (st != UWMP_STATUS_START_BLOCKED && st != UWMP_STATUS_GOAL_BLOCKED &&
            st != UWMP_STATUS_BAD_REQUEST)
            a = uwmp_bench_astar_run(&workspace, path.start_cube, path.goal_cube, path.clearance_mm);
        const double ga_mm = st == UWMP_STATUS_OK
                                 ? uwmp_bench_cube_path_mm(&workspace, (const int32_t(*)[3])path.cube,
                                                           path.num_points)
                                 : 0.0;
        astar_ok += a.ok;
        ga_ok += st == UWMP_STATUS_OK;
        astar_ms_sum += a.ms;
        unclear_paths += a.ok && a.edges_unclear > 0;
        if (a.ok && st == UWMP_STATUS_OK && a.length_mm > 0) {
            ratio[nratio] = ga_mm / a.length_mm;
            ratio_sc[nratio++] = ga_mm / a.shortcut_mm;
        }
        if (jsonl)
            printf("{\"file\":\"%s\",\"ga_status\":\"%s\",\"ga_mm\":%.3f,\"ga_ms_median\":%.4f,"
                   "\"ga_ms_max\":%.4f,\"astar_ok\":%d,\"astar_mm\":%.3f,\"shortcut_mm\":%.3f,"
                   "\"astar_ms\":%.4f,\"astar_total_ms\":%.4f,\"expanded\":%lld,\"astar_nodes\":%lld,"
                   "\"astar_edges_unclear\":%lld}\n",
                   argv[f], uwmp_status_name(st), ga_mm, ts.median, ts.max, a.ok, a.length_mm,
                   a.shortcut_mm, a.ms, a.total_ms, (long long)a.expanded, (long long)a.nodes,
                   (long long)a.edges_unclear);
        else
            printf("%-44s %8s %10.1f %10.1f %10.1f %8.4f %8.4f %9.3f\n", argv[f], uwmp_status_name(st),
                   ga_mm, a.length_mm, a.shortcut_mm, a.ok && ga_mm > 0 ? ga_mm / a.length_mm : 0.0,
                   a.ok && ga_mm > 0 ? ga_mm / a.shortcut_mm : 0.0, a.ms);
    }
    if (tty)
        fputs("\r\033[K", stderr);
    qsort(ratio, (size_t)nratio, sizeof *ratio, cmp_double);
    qsort(ratio_sc, (size_t)nratio, sizeof *ratio_sc, cmp_double);
    if (!jsonl && nratio) {
        long within = 0;
        for (long i = 0; i < nratio; i++)
            within += ratio[i] <= 1.10;
        printf("\n%ld files: GA path ok %ld, A* ok %ld (%ld A* paths with an edge nearer than the "
               "clearance)\n"
               "GA / A*: median %.4f, p90 %.4f, max %.4f, within 10%% %.1f%%; GA / shortened A*: median "
               "%.4f\n"
               "A* mean time %.3f ms\n",
               files, ga_ok, astar_ok, unclear_paths, ratio[nratio / 2],
               ratio[(long)((double)(nratio - 1) * 0.9)], ratio[nratio - 1], 100.0 * within / nratio,
               ratio_sc[nratio / 2], astar_ms_sum / (double)files);
    }
    free(ratio);
    free(ratio_sc);
    return 0;
}
