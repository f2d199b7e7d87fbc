/* uwmp-bench ik: the closed-form IK with theta3 fixed (paper §4), measured.
 *
 * Round trip: random joint vectors within the limits -> FK -> IK with that
 * vector's own theta3; the original must be among the solutions (1e-9 rad)
 * in >= 99.99 % of cases, and every solution must reproduce the pose within
 * 1e-9 mm. Time per call (all branches), median over repetitions. Peer:
 * KDL's LMA solver on the same arm and poses (tools/peers/kdl_ik.cpp), run
 * in the same invocation; without the peer binary, uwmp alone. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "bench.h"
#include "util.h"
#include "uwmp/uwmp.h"

#define MAX_POSES 200000
#define MAX_REPS 101
#define RECOVER_TOL_RAD 1e-9
#define EXACT_TOL_MM 1e-9
#define NEAR_SINGULAR 1e-6      /* |sin theta4|, |sin theta6|, axis distance (mm) */
#define TARGET_NS 350.0         /* issue 13: all branches, pose part included */
#define TARGET_ONE_FRACTION 0.5 /* issue 13: one branch below half of that */
#define TARGET_RECOVERED 0.9999

static double joints[MAX_POSES][UWMP_MAX_JOINTS];
static uwmp_pose_t poses[MAX_POSES];
static double per_call_ns[MAX_POSES];
static double kdl_ns[MAX_POSES];
static uwmp_ik_pose_t prepared[MAX_POSES];
static uwmp_ik_theta3_t theta3s[MAX_POSES];
static uint32_t own_branch[MAX_POSES];

typedef enum {
    CALL_WHOLE,       /* uwmp_ik_solve: the pose, all branches */
    CALL_PREPARED,    /* uwmp_ik_solve_prepared: all branches from the pose part (posture stage) */
    CALL_BRANCH,      /* uwmp_ik_solve_branch: the vector's own branch from the pose part */
    CALL_BRANCH_WHOLE /* uwmp_ik_prepare + uwmp_ik_solve_branch: one branch from the pose */
} call_t;

static int call_ik(const uwmp_arm_t *arm, call_t call, long k, uwmp_ik_result_t *res)
{
    switch (call) {
    case CALL_WHOLE: uwmp_ik_solve(arm, &poses[k], joints[k][2], NULL, res); break;
    case CALL_PREPARED: uwmp_ik_solve_prepared(arm, &prepared[k], &theta3s[k], NULL, res); break;
    case CALL_BRANCH:
        uwmp_ik_solve_branch(arm, &prepared[k], &theta3s[k], own_branch[k], NULL, res);
        break;
    case CALL_BRANCH_WHOLE: {
        uwmp_ik_pose_t pose;
        uwmp_ik_prepare(arm, &poses[k], &pose);
        uwmp_ik_solve_branch(arm, &pose, &theta3s[k], own_branch[k], NULL, res);
        break;
    }
    }
    return res->count;
}
static double kdl_ok_ns[MAX_POSES];

static void usage(FILE *out)
{
    fputs("usage: uwmp-bench ik [--poses N] [--reps R] [--seed S] [--peer PATH]\n"
          "                     [--peer-poses M]\n"
          "\n"
          "N random joint vectors of the PA-10 7C within its limits (default 100000,\n"
          "seed 1); FK, then IK with each vector's own theta3. Prints the round-trip\n"
          "rate (original recovered within 1e-9 rad), the worst pose error of any\n"
          "solution, and the time per IK call (all branches, from the pose): median\n"
          "over R repetitions (default 5) of N calls each, plus single-call p99; then\n"
          "what the posture stage calls: all branches and one branch from the pose\n"
          "part worked out once per waypoint (the four kinds' repetitions\n"
          "interleaved).\n"
          "\n"
          "Peer: KDL's ChainIkSolverPos_LMA on the first M poses (default 2000), same\n"
          "arm, theta3 fixed, seeded at zero, run now; the ratio is KDL / uwmp on those\n"
          "poses. PATH defaults to uwmp-kdl-ik next to uwmp-bench (`make bench-ik`\n"
          "builds it); without it uwmp is measured alone.\n"
          "\n"
          "Exit status 0, or 1 when the round-trip or exactness target is missed.\n",
          out);
}

/* The KDL peer: next to this program (the build tree, build/bin/), else in
 * ../libexec/uwmp/ beside its bin/ directory (an installed uwmp). */
static void default_peer_path(char *path, size_t size)
{
    char exe[2048];
    const ssize_t n = readlink("/proc/self/exe", exe, sizeof exe - 1);
    if (n <= 0) {
        snprintf(path, size, "build/bin/uwmp-kdl-ik");
        return;
    }
    exe[n] = '\0';
    char *slash = strrchr(exe, '/');
    if (slash)
        *slash = '\0';
    snprintf(path, size, "%s/uwmp-kdl-ik", exe);
    if (access(path, X_OK) != 0)
        snprintf(path, size, "%s/../libexec/uwmp/uwmp-kdl-ik", exe);
}

static int cmp_double(const void *a, const void *b)
{
    const double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

/* One timed pass of `count` calls over poses [0, count): ns per call. */
static double time_pass(const uwmp_arm_t *arm, call_t call, long count, long *sink)
{
    const int64_t t0 = uwmp_now_ns();
    for (long k = 0; k < count; k++) {
        uwmp_ik_result_t res;
        *sink += call_ik(arm, call, k, &res);
    }
    return (double)(uwmp_now_ns() - t0) / (double)count;
}

/* Time `count` IK calls over poses [0, count), reps times; median ns/call. */
static double time_ik(const uwmp_arm_t *arm, call_t call, long count, int reps, long *sink)
{
    double rep_ns[MAX_REPS] = {0};
    (void)time_pass(arm, call, count, sink); /* warm-up pass, untimed */
    for (int r = 0; r < reps; r++)
        rep_ns[r] = time_pass(arm, call, count, sink);
    qsort(rep_ns, (size_t)reps, sizeof rep_ns[0], cmp_double);
    return rep_ns[reps / 2];
}

/* The same for `num` kinds of call at once, their repetitions interleaved
 * (kind 0, 1, ..., then again), so that a busy moment of a shared machine
 * weighs on all of them alike and their ratios (one branch against the
 * whole call) stay meaningful: median ns/call of each in median_ns[]. */
static void time_ik_interleaved(const uwmp_arm_t *arm, const call_t calls[], int num, long count,
                                int reps, long *sink, double median_ns[])
{
    static double rep_ns[4][MAX_REPS];
    for (int c = 0; c < num; c++)
        (void)time_pass(arm, calls[c], count, sink); /* warm-up passes, untimed */
    for (int r = 0; r < reps; r++)
        for (int c = 0; c < num; c++)
            rep_ns[c][r] = time_pass(arm, calls[c], count, sink);
    for (int c = 0; c < num; c++) {
        qsort(rep_ns[c], (size_t)reps, sizeof rep_ns[c][0], cmp_double);
        median_ns[c] = rep_ns[c][reps / 2];
    }
}

/* Run the KDL peer on poses [0, m). Returns the number of poses it answered
 * (m), or -1 when it could not run. */
static long run_peer(const char *peer, const uwmp_arm_t *arm, long m, long *converged, long *in_limits,
                     double *mean_ns, double *median_ns, double *median_ok_ns)
{
    char in_path[] = "/tmp/uwmp-bench-ik-XXXXXX";
    const int fd = mkstemp(in_path);
    if (fd < 0)
        return -1;
    FILE *in = fdopen(fd, "w");
    if (!in) {
        close(fd);
        unlink(in_path);
        return -1;
    }
    fprintf(in, "chain %d %d\n", arm->num_joints, arm->redundant_joint);
    for (int i = 0; i < arm->num_joints; i++)
        fprintf(in, "dh %.17g %.17g %.17g\n", arm->dh[i].alpha_rad, arm->dh[i].a_mm, arm->dh[i].d_mm);
    fprintf(in, "tool");
    for (int i = 0; i < 9; i++)
        fprintf(in, " %.17g", arm->tool.r[i]);
    for (int i = 0; i < 3; i++)
        fprintf(in, " %.17g", arm->tool.t_mm[i]);
    fprintf(in, "\nposes %ld\n", m);
    for (long k = 0; k < m; k++) {
        for (int i = 0; i < 9; i++)
            fprintf(in, "%.17g ", poses[k].r[i]);
        for (int i = 0; i < 3; i++)
            fprintf(in, "%.17g ", poses[k].t_mm[i]);
        fprintf(in, "%.17g\n", joints[k][arm->redundant_joint]);
    }
    if (fclose(in) != 0) {
        unlink(in_path);
        return -1;
    }
    char cmd[8400];
    snprintf(cmd, sizeof cmd, "'%s' < '%s'", peer, in_path);
    FILE *out = popen(cmd, "r");
    if (!out) {
        unlink(in_path);
        return -1;
    }
    long got = 0, nok = 0;
    *converged = *in_limits = 0;
    double sum = 0.0;
    for (; got < m; got++) {
        int rc;
        long long ns;
        double q[UWMP_MAX_JOINTS];
        if (fscanf(out, "%d %lld", &rc, &ns) != 2)
            break;
        int ok = 1;
        for (int i = 0; i < arm->num_joints; i++)
            ok = ok && fscanf(out, "%lf", &q[i]) == 1;
        if (!ok)
            break;
        kdl_ns[got] = (double)ns;
        sum += (double)ns;
        if (rc == 0) {
            (*converged)++;
            kdl_ok_ns[nok++] = (double)ns;
            if (uwmp_arm_first_outside_limits(arm, q) < 0)
                (*in_limits)++;
        }
    }
    const int status = pclose(out);
    unlink(in_path);
    if (got != m || status != 0)
        return -1;
    *mean_ns = m ? sum / (double)m : 0.0;
    qsort(kdl_ns, (size_t)m, sizeof kdl_ns[0], cmp_double);
    *median_ns = m ? kdl_ns[m / 2] : 0.0;
    qsort(kdl_ok_ns, (size_t)nok, sizeof kdl_ok_ns[0], cmp_double);
    *median_ok_ns = nok ? kdl_ok_ns[nok / 2] : 0.0;
    return got;
}

int uwmp_bench_ik(int argc, char **argv)
{
    long n = 100000, peer_poses = 2000;
    int reps = 5;
    unsigned long long seed = 1;
    char peer[4096] = "";
    const uwmp_bench_option_t opts[] = {{"poses", UWMP_BENCH_LONG, &n, 1, MAX_POSES, 0},
                                        {"reps", UWMP_BENCH_INT, &reps, 1, MAX_REPS, 0},
                                        {"seed", UWMP_BENCH_U64, &seed, 0, INT64_MAX, 0},
                                        {"peer", UWMP_BENCH_STRING, peer, 0, 0, sizeof peer},
                                        {"peer-poses", UWMP_BENCH_LONG, &peer_poses, 0, MAX_POSES, 0},
                                        {NULL, 0, NULL, 0, 0, 0}};
    const int parsed = uwmp_bench_options(argc, argv, opts, usage);
    if (parsed)
        return UWMP_BENCH_OPTIONS_EXIT(parsed);
    if (n < 1 || n > MAX_POSES || reps < 1 || reps > MAX_REPS || peer_poses < 0 || optind != argc) {
        fprintf(stderr, "uwmp-bench ik: --poses 1..%d, --reps 1..%d, --peer-poses >= 0\n", MAX_POSES,
                MAX_REPS);
        return 2;
    }
    if (peer_poses > n)
        peer_poses = n;
    if (!peer[0])
        default_peer_path(peer, sizeof peer);

    uwmp_arm_t arm;
    uwmp_arm_default_pa10(&arm);
    uwmp_fault_t fault;
    if (uwmp_arm_validate(&arm, &fault) != UWMP_OK) {
        fprintf(stderr, "uwmp-bench ik: arm: %s: %s\n", fault.field, fault.message);
        return 3;
    }
    uwmp_rng_t rng;
    uwmp_rng_seed(&rng, seed);
    for (long k = 0; k < n; k++) {
        for (int i = 0; i < arm.num_joints; i++)
            joints[k][i] = arm.lower_rad[i] +
                           (arm.upper_rad[i] - arm.lower_rad[i]) * uwmp_rng_uniform(&rng);
        uwmp_arm_fk_tool(&arm, joints[k], &poses[k]);
        uwmp_ik_prepare(&arm, &poses[k], &prepared[k]);
        uwmp_ik_theta3(joints[k][2], &theta3s[k]);
        own_branch[k] = uwmp_ik_branch_of(&arm, joints[k]);
    }

    /* ---- round trip and exactness (untimed) ---- */
    long recovered = 0, missed_near_singular = 0, total_solutions = 0, outside = 0, tag_mismatch = 0,
         min_sol = UWMP_IK_MAX_SOLUTIONS, max_sol = 0;
    double worst_mm = 0.0, worst_rad = 0.0, worst_miss = 0.0;
    for (long k = 0; k < n; k++) {
        uwmp_ik_result_t res;
        if (uwmp_ik_solve(&arm, &poses[k], joints[k][2], NULL, &res) != UWMP_OK) {
            fprintf(stderr, "uwmp-bench ik: pose %ld: solver error\n", k);
            return 3;
        }
        total_solutions += res.count;
        min_sol = res.count < min_sol ? res.count : min_sol;
        max_sol = res.count > max_sol ? res.count : max_sol;
        double best = INFINITY;
        for (int s = 0; s < res.count; s++) {
            const double *q = res.solution[s].joints_rad;
            double d = 0.0;
            for (int i = 0; i < arm.num_joints; i++)
                d = fmax(d, fabs(q[i] - joints[k][i]));
            best = fmin(best, d);
            uwmp_pose_t p;
            uwmp_arm_fk_tool(&arm, q, &p);
            double e_mm, e_rad;
            uwmp_pose_error(&p, &poses[k], &e_mm, &e_rad);
            worst_mm = fmax(worst_mm, e_mm);
            worst_rad = fmax(worst_rad, e_rad);
            outside += uwmp_arm_first_outside_limits(&arm, q) >= 0;
            tag_mismatch += uwmp_ik_branch_of(&arm, q) != res.solution[s].branch;
        }
        if (best <= RECOVER_TOL_RAD) {
            recovered++;
        } else {
            worst_miss = fmax(worst_miss, best);
            const double *q = joints[k];
            uwmp_fk_t fk;
            uwmp_arm_fk(&arm, q, NULL, &fk);
            const double axis = hypot(fk.point_mm[3][0], fk.point_mm[3][1]);
            if (fabs(sin(q[3])) < NEAR_SINGULAR || fabs(sin(q[5])) < NEAR_SINGULAR ||
                axis < NEAR_SINGULAR)
                missed_near_singular++;
        }
    }

    /* ---- time ---- */
    long sink = 0;
    static const call_t kinds[4] = {CALL_WHOLE, CALL_PREPARED, CALL_BRANCH, CALL_BRANCH_WHOLE};
    double kind_ns[4];
    time_ik_interleaved(&arm, kinds, 4, n, reps, &sink, kind_ns);
    const double median_ns = kind_ns[0], prepared_ns = kind_ns[1], branch_ns = kind_ns[2],
                 branch_whole_ns = kind_ns[3];
    for (long k = 0; k < n; k++) {
        uwmp_ik_result_t res;
        const int64_t t0 = uwmp_now_ns();
        uwmp_ik_solve(&arm, &poses[k], joints[k][2], NULL, &res);
        per_call_ns[k] = (double)(uwmp_now_ns() - t0);
        sink += res.count;
    }
    const uwmp_stats_t single = uwmp_stats(per_call_ns, (size_t)n);

    const double rate = (double)recovered / (double)n;
    printf("uwmp-bench ik: %s, theta3 fixed at each pose's own value; %ld random joint vectors "
           "within the limits (seed %llu)\n",
           arm.name, n, seed);
    printf("round trip   %ld / %ld recovered within %g rad (%.4f %%, target >= %.2f %%): %s\n",
           recovered, n, RECOVER_TOL_RAD, 100.0 * rate, 100.0 * TARGET_RECOVERED,
           rate >= TARGET_RECOVERED ? "met" : "NOT MET");
    if (recovered < n)
        printf("             misses: %ld, %ld of them near a singularity; worst miss %.3g rad\n",
               n - recovered, missed_near_singular, worst_miss);
    printf("exactness    %ld solutions (%.2f per call, %ld..%ld); worst pose error %.3g mm, "
           "%.3g rad (target %g mm): %s\n",
           total_solutions, (double)total_solutions / (double)n, min_sol, max_sol, worst_mm, worst_rad,
           EXACT_TOL_MM, worst_mm <= EXACT_TOL_MM ? "met" : "NOT MET");
    printf("             %ld solutions outside the limits, %ld branch-tag mismatches\n", outside,
           tag_mismatch);
    printf("time         %.1f ns per call, all branches (median of %d repetitions x %ld calls; "
           "target <= %.0f ns: %s)\n",
           median_ns, reps, n, TARGET_NS, median_ns <= TARGET_NS ? "met" : "NOT MET");
    printf("             single calls: median %.0f ns, p99 %.0f ns, max %.0f ns (clock read "
           "included)\n",
           single.median, single.p99, single.max);
    printf("             posture stage, from the pose part (uwmp_ik_prepare, once per waypoint): all "
           "branches %.1f ns; one branch (the vector's own) %.1f ns, %.0f %% of the whole call "
           "(target < %.0f %%: %s); one branch with the pose part %.1f ns\n",
           prepared_ns, branch_ns, 100.0 * branch_ns / median_ns, 100.0 * TARGET_ONE_FRACTION,
           branch_ns < TARGET_ONE_FRACTION * median_ns ? "met" : "NOT MET", branch_whole_ns);

    /* ---- peer ---- */
    if (peer_poses > 0) {
        if (access(peer, X_OK) != 0) {
            printf("peer         KDL peer not built (%s): uwmp alone. `make bench-ik` builds it.\n",
                   peer);
        } else {
            long conv = 0, lim = 0;
            double mean_kdl = 0, med_kdl = 0, med_ok_kdl = 0;
            const long got = run_peer(peer, &arm, peer_poses, &conv, &lim, &mean_kdl, &med_kdl,
                                      &med_ok_kdl);
            if (got < 0) {
                printf("peer         %s failed to run: uwmp alone\n", peer);
            } else {
                /* As many calls in total as the main measurement (small sets are
                 * noisy): more repetitions, up to MAX_REPS. */
                long reps_same = (long)reps * n / peer_poses;
                reps_same = reps_same < reps ? reps : reps_same > MAX_REPS ? MAX_REPS : reps_same;
                long sink2 = 0;
                const double uwmp_same = time_ik(&arm, CALL_WHOLE, peer_poses, (int)reps_same, &sink2);
                sink += sink2;
                printf("peer         KDL ChainIkSolverPos_LMA (defaults, seeded at zero, theta3 "
                       "fixed) on the first %ld poses, this run:\n",
                       peer_poses);
                printf("  KDL        converged %.1f %% (%.1f %% with every joint within the "
                       "limits); mean %.1f us, median %.1f us per call (median %.1f us when "
                       "converged)\n",
                       100.0 * (double)conv / (double)peer_poses,
                       100.0 * (double)lim / (double)peer_poses, mean_kdl / 1e3, med_kdl / 1e3,
                       med_ok_kdl / 1e3);
                printf("  uwmp       %.1f ns per call on the same poses (median of %ld "
                       "repetitions; all branches; original recovered on %.4f %% of all poses)\n",
                       uwmp_same, reps_same, 100.0 * rate);
                printf("  ratio      KDL / uwmp time per call: %.0fx (KDL mean), %.0fx (KDL "
                       "median)\n",
                       mean_kdl / uwmp_same, med_kdl / uwmp_same);
            }
        }
    }
    if (sink == -1)
        printf("\n"); /* keeps the timed calls from being optimised away */
    return (rate >= TARGET_RECOVERED && worst_mm <= EXACT_TOL_MM && outside == 0) ? 0 : 1;
}
