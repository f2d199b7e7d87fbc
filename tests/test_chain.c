/* The chain search's node records (chain.h): a node keeps no joints, they
 * are re-derived by the IK call that solved them. Every node of a search,
 * re-derived with the joints cache emptied (every lookup a miss) and again
 * from the cache, has the bits of an independent uwmp_ik_solve of its
 * site's pose at its theta3 sample (solution j of the sample, its branch
 * tag), or of the given start_joints; its bins are its joints' bins; the
 * bins' bound never exceeds g1^2; the chain's joints are the waypoints'.
 * (Plans with a one-slot cache, every lookup but the last a miss, give the
 * bytes of the default build: tests/test_builds.sh, gcc-jcache1.) */
#include <math.h>
#include <string.h>

#include "support/load_problem.h"
#include "support/uwmp_test.h"
#include "uwmp/planner.h"
#include "uwmp/problem_io.h"

static uwmp_problem_t problem;
static uwmp_planner_t planner;

static void load(const char *path)
{
    test_load_problem(path, &problem, &planner);
    problem.request.deadline_us = 10000000;
    problem.request.settings.posture_search = UWMP_SEARCH_CHAIN;
}

static void empty_cache(uwmp_chain_t *c)
{
    for (int32_t e = 0; e < UWMP_CHAIN_JOINT_CACHE; e++)
        c->cache_node[e] = -1;
}

/* The bins of q, as chain.h defines them (independently of chain.c). */
static uint32_t bins_of(const uwmp_arm_t *arm, const double q[])
{
    uint32_t bins = 0;
    int b = 0;
    for (int j = 0; j < arm->num_joints; j++) {
        if (j == arm->redundant_joint)
            continue;
        double bin = floor((q[j] - arm->lower_rad[j]) *
                           (UWMP_CHAIN_BINS / (arm->upper_rad[j] - arm->lower_rad[j])));
        bin = bin < 0 ? 0 : (bin > UWMP_CHAIN_BINS - 1 ? UWMP_CHAIN_BINS - 1 : bin);
        bins |= (uint32_t)bin << (b++ * UWMP_CHAIN_BIN_BITS);
    }
    return bins;
}

/* Every node of the last search against the IK; returns how many. */
static int32_t check_nodes(void)
{
    uwmp_chain_t *c = &planner.chain;
    const uwmp_arm_t *arm = &planner.arm;
    int32_t checked = 0;
    for (int32_t id = 0; id < c->pool_used; id++) {
        const uwmp_chain_node_t *n = &c->node[id];
        const uwmp_chain_site_t *s = &c->site[n->site];
        const uint32_t entry = c->sample[s->table + (int32_t)n->sample];
        assert_true(entry != UWMP_CHAIN_UNSOLVED);
        const int32_t first = (int32_t)(entry & ((1u << UWMP_CHAIN_SAMPLE_NODE_BITS) - 1u));
        const int32_t count = (int32_t)(entry >> UWMP_CHAIN_SAMPLE_NODE_BITS);
        const int32_t j = id - first;
        assert_true(j >= 0 && j < count);
        double want[UWMP_MAX_JOINTS];
        uint32_t branch;
        if (s->point == 0 && c->fixed_start) {
            memcpy(want, problem.request.start_joints, sizeof want);
            branch = uwmp_ik_branch_of(arm, want);
        } else {
            static uwmp_ik_result_t ik;
            assert_int_equal(uwmp_ik_solve(arm, &s->tool_in_b,
                                           uwmp_posture_theta3(&planner.posture, (int32_t)n->sample),
                                           NULL, &ik),
                             UWMP_OK);
            assert_true(j < ik.count);
            memcpy(want, ik.solution[j].joints_rad, sizeof want);
            branch = ik.solution[j].branch;
        }
        double miss[UWMP_MAX_JOINTS], hit[UWMP_MAX_JOINTS];
        if (id % 7 == 0)
            empty_cache(c); /* a miss, whole samples re-derived from here */
        c->cache_node[id & (UWMP_CHAIN_JOINT_CACHE - 1)] = -1; /* this one a miss in any case */
        uwmp_chain_node_joints(c, id, miss);
        uwmp_chain_node_joints(c, id, hit);
        assert_memory_equal(miss, want, sizeof want);
        assert_memory_equal(hit, want, sizeof want);
        assert_int_equal(n->branch, branch & 7u);
        assert_int_equal(n->bins, bins_of(arm, want));
        checked++;
    }
    return checked;
}

/* The bins' bound (chain.c, certainly_over_step) below g1^2 for pairs of
 * nodes: the theta3 term plus bin_lb2 of each binned joint. */
static void check_bound(void)
{
    uwmp_chain_t *c = &planner.chain;
    const uwmp_arm_t *arm = &planner.arm;
    const int r = arm->redundant_joint;
    int64_t near = 0;
    for (int32_t a = 0; a < c->pool_used; a += 13)
        for (int32_t b = 1; b < c->pool_used; b += 29) {
            double p[UWMP_MAX_JOINTS], q[UWMP_MAX_JOINTS];
            uwmp_chain_node_joints(c, a, p);
            uwmp_chain_node_joints(c, b, q);
            double lb2 = planner.posture.weight[r] * (p[r] - q[r]) * (p[r] - q[r]);
            for (int k = 0; k < UWMP_MAX_JOINTS - 1; k++) {
                const int pa = (int)(c->node[a].bins >> (k * UWMP_CHAIN_BIN_BITS) &
                                     (UWMP_CHAIN_BINS - 1));
                const int pb = (int)(c->node[b].bins >> (k * UWMP_CHAIN_BIN_BITS) &
                                     (UWMP_CHAIN_BINS - 1));
                lb2 += c->bin_lb2[k][UWMP_CHAIN_BINS - 1 + pa - pb];
            }
            const double g1 = uwmp_posture_g1(&planner.posture, p, q);
            if (!(lb2 <= g1 * g1 * (1.0 + 1e-12)))
                fail_msg("nodes %d, %d: bound %.17g over g1^2 %.17g", a, b, lb2, g1 * g1);
            near += g1 <= problem.request.settings.max_joint_step_rad;
        }
    assert_true(near > 0); /* pairs within a step were among them */
}

/* The chain's joints are the plan's waypoints, and a node re-derived with
 * the cache emptied gives them again. */
static void check_chain(void)
{
    uwmp_chain_t *c = &planner.chain;
    static int32_t nodes[UWMP_MAX_PLANES];
    const int32_t n = uwmp_chain_best(c, nodes);
    assert_int_equal(n, planner.traj.num_waypoints);
    for (int32_t i = 0; i < n; i++) {
        double q[UWMP_MAX_JOINTS];
        empty_cache(c);
        uwmp_chain_node_joints(c, nodes[i], q);
        assert_memory_equal(q, uwmp_chain_best_joints(c, i), sizeof q);
        assert_memory_equal(q, planner.traj.waypoint[i].joints_rad, sizeof q);
    }
}

static void test_nodes_are_their_ik_solutions(void **state)
{
    (void)state;
    load("tools/scenes/table1.problem");
    assert_int_equal(uwmp_planner_plan(&planner, &problem.request, NULL), UWMP_STATUS_OK);
    assert_true(planner.chain.stats.dead_ends + planner.chain.stats.fallbacks_total > 0); /* a search */
    assert_true(check_nodes() > 1000);
    check_bound();
    check_chain();
}

/* The fixed start: its one node is the given start_joints (no IK). */
static void test_fixed_start_node(void **state)
{
    (void)state;
    load("tools/scenes/table1.problem");
    assert_int_equal(uwmp_planner_plan(&planner, &problem.request, NULL), UWMP_STATUS_OK);
    problem.request.has_start_joints = true;
    memcpy(problem.request.start_joints, planner.traj.waypoint[0].joints_rad,
           sizeof problem.request.start_joints);
    assert_int_equal(uwmp_planner_plan(&planner, &problem.request, NULL), UWMP_STATUS_OK);
    assert_true(planner.chain.fixed_start);
    assert_true(check_nodes() > 1000);
    check_chain();
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_nodes_are_their_ik_solutions),
        cmocka_unit_test(test_fixed_start_node),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
