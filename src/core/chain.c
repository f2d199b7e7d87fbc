/* The arm-aware search over (point, cube, theta3 sample, IK solution):
 * complete, greedy-first (see chain.h). */
#include <math.h>
#include <stddef.h>
#include <string.h>

#include "uwmp/chain.h"
#include "uwmp/drag.h"
#include "uwmp/tool_pose.h"

enum { NODE_BOUNDED = 0, NODE_VALID = 1, NODE_INVALID = 2 };
enum { SEGMENT_UNKNOWN = 0, SEGMENT_CLEAR = 1, SEGMENT_BLOCKED = 2 };

/* Static bound on the work of one search; the budget is the real one. */
#define CHAIN_MAX_ITERATIONS (1L << 30)
#define NEXT_LATE (-2)
#define NEXT_FULL (-3)

static bool out_of_time(const uwmp_chain_t *c)
{
    return c->ctx->budget && uwmp_budget_spent(c->ctx->budget);
}

/* (key, node) after (last_key, last_node) in the search order. */
static bool after(double key, int32_t node, double last_key, int32_t last_node)
{
    return key > last_key || (key == last_key && node > last_node);
}

void uwmp_chain_point_pose(const uwmp_path_t *path, const uwmp_request_t *r, int32_t i,
                           const int32_t cube[3], uwmp_pose_t *tool_in_w)
{
    const int32_t n = path->num_points;
    uwmp_tool_rotation(r->start_rpy, r->goal_rpy, n > 1 ? (double)i / (n - 1) : 0.0, tool_in_w->r);
    if (i == 0)
        memcpy(tool_in_w->t_mm, r->start_mm, sizeof tool_in_w->t_mm);
    else if (i == n - 1)
        memcpy(tool_in_w->t_mm, r->goal_mm, sizeof tool_in_w->t_mm);
    else
        uwmp_ws_cube_centre_mm(path->ws, cube, tool_in_w->t_mm);
}

/* ---- sites: (point, cube) ---- */

static uint32_t site_hash(int32_t point, const int32_t cube[3])
{
    uint64_t h = (uint64_t)(uint32_t)point * 0x9e3779b97f4a7c15ULL;
    for (int k = 0; k < 3; k++)
        h = (h ^ (uint32_t)cube[k]) * 0xff51afd7ed558ccdULL;
    return (uint32_t)(h >> 32) & (UWMP_CHAIN_HASH - 1);
}

/* The site of (point, cube), made when new (from parent: -1 for the
 * start); -1 when the table is full. */
static int32_t site_of(uwmp_chain_t *c, int32_t point, const int32_t cube[3], int32_t parent)
{
    uint32_t h = site_hash(point, cube);
    for (int32_t probe = 0; probe < UWMP_CHAIN_HASH; probe++, h = (h + 1) & (UWMP_CHAIN_HASH - 1)) {
        const int32_t id = c->hash[h];
        if (id < 0)
            break;
        const uwmp_chain_site_t *s = &c->site[id];
        if (s->point == point && !memcmp(s->cube, cube, sizeof s->cube))
            return id;
    }
    if (c->num_sites >= UWMP_CHAIN_MAX_SITES || c->hash[h] >= 0)
        return -1;
    const int32_t id = c->num_sites++;
    c->hash[h] = id;
    uwmp_chain_site_t *s = &c->site[id];
    s->point = point;
    memcpy(s->cube, cube, sizeof s->cube);
    s->rank = 0;
    s->cost = 0.0;
    s->table = -1;
    s->num_next = -1;
    uwmp_pose_t w;
    uwmp_chain_point_pose(c->path, c->request, point, cube, &w);
    uwmp_pose_mul(&c->ctx->w_in_base, &w, &s->tool_in_b);
    s->tip_velocity_mps[0] = s->tip_velocity_mps[1] = s->tip_velocity_mps[2] = 0.0;
    if (parent < 0) { /* the start: the drag of the motion toward the goal (as the paper's g3 assumes) */
        double dt_s;
        uwmp_drag_tip_motion(c->request->start_mm, c->request->goal_mm,
                             c->request->settings.tip_speed_mps, s->tip_velocity_mps, &dt_s);
    } else {
        uwmp_pose_t from;
        double dt_s;
        uwmp_chain_point_pose(c->path, c->request, c->site[parent].point, c->site[parent].cube, &from);
        uwmp_drag_tip_motion(from.t_mm, w.t_mm, c->request->settings.tip_speed_mps, s->tip_velocity_mps,
                             &dt_s);
    }
    return id;
}

/* The site's sample entries, on first use; false when the table is full. */
static bool reserve(uwmp_chain_t *c, uwmp_chain_site_t *s)
{
    if (s->table >= 0)
        return true;
    if (c->table_used + (int64_t)c->samples > UWMP_CHAIN_MAX_SAMPLE_REFS)
        return false;
    s->table = c->table_used;
    for (int32_t k = 0; k < c->samples; k++)
        c->sample[s->table + k] = UWMP_CHAIN_UNSOLVED;
    c->table_used += c->samples;
    return true;
}

/* The ranked cubes of the next plane after site id (once); false when the
 * site table is full. */
static bool rank_next(uwmp_chain_t *c, int32_t id)
{
    uwmp_chain_site_t *s = &c->site[id];
    if (s->num_next >= 0)
        return true;
    int32_t cubes[UWMP_MAX_ALTERNATIVES][3];
    double costs[UWMP_MAX_ALTERNATIVES];
    const int32_t n = uwmp_path_rank_after(c->path, s->point + 1, s->cube, cubes, costs,
                                           UWMP_MAX_ALTERNATIVES);
    c->stats.dead_ends += n == 0;
    int32_t kept = 0;
    for (int32_t a = 0; a < n; a++) {
        const int32_t next = site_of(c, s->point + 1, cubes[a], id);
        if (next < 0)
            return false;
        c->site[next].rank = a;
        c->site[next].cost = costs[a];
        c->site[id].segment[kept] = SEGMENT_UNKNOWN;
        c->site[id].next[kept++] = next;
    }
    c->site[id].num_next = kept;
    return true;
}

/* ---- nodes ---- */

/* The bins of q (chain.h: uwmp_chain_node_t.bins). */
static uint32_t joint_bins(const uwmp_chain_t *c, const double q[])
{
    uint32_t bins = 0;
    for (int b = 0; b < UWMP_MAX_JOINTS - 1; b++) {
        const double at = (q[c->bin_joint[b]] - c->bin_lower_rad[b]) * c->bin_scale[b];
        const uint32_t bin = at >= 0.0 ? (at < UWMP_CHAIN_BINS ? (uint32_t)at : UWMP_CHAIN_BINS - 1) : 0;
        bins |= bin << (b * UWMP_CHAIN_BIN_BITS);
    }
    return bins;
}

/* The lower bounds of bin_lb2 (chain.h). Two joint values in bins d >= 2
 * apart are more than (d - 1) widths apart (a value near a bin's edge may
 * land in the bin next to it by rounding: 1e-15 of the range, well inside
 * the 1e-9 taken off). */
static void bin_bounds(uwmp_chain_t *c)
{
    const uwmp_arm_t *arm = c->ctx->arm;
    memset(c->bin_lb2, 0, sizeof c->bin_lb2);
    for (int b = 0; b < UWMP_MAX_JOINTS - 1; b++) { /* an arm of fewer joints: the rest in bin 0 */
        c->bin_joint[b] = 0;
        c->bin_lower_rad[b] = 0.0;
        c->bin_scale[b] = 0.0;
    }
    int b = 0;
    for (int j = 0; j < arm->num_joints && j < UWMP_MAX_JOINTS; j++) {
        if (j == arm->redundant_joint)
            continue;
        c->bin_joint[b] = j;
        c->bin_lower_rad[b] = arm->lower_rad[j];
        c->bin_scale[b] = UWMP_CHAIN_BINS / (arm->upper_rad[j] - arm->lower_rad[j]);
        const double width = (arm->upper_rad[j] - arm->lower_rad[j]) / UWMP_CHAIN_BINS;
        for (int i = 0; i < 2 * UWMP_CHAIN_BINS - 1; i++) {
            const int d = i > UWMP_CHAIN_BINS - 1 ? i - (UWMP_CHAIN_BINS - 1) : UWMP_CHAIN_BINS - 1 - i;
            const double gap = d >= 2 ? (d - 1) * width * (1.0 - 1e-9) : 0.0;
            c->bin_lb2[b][i] = c->ctx->weight[j] * gap * gap;
        }
        b++;
    }
}

/* The rows of bin_lb2 for a node with bins `bins`: row[b][q] bounds the
 * b-th binned joint's part of g1^2 from it to a node whose bin there is q. */
typedef struct {
    const double *row[UWMP_MAX_JOINTS - 1];
} bin_rows_t;

static void bin_rows(const uwmp_chain_t *c, uint32_t bins, bin_rows_t *rows)
{
    for (int b = 0; b < UWMP_MAX_JOINTS - 1; b++)
        rows->row[b] = &c->bin_lb2[b][UWMP_CHAIN_BINS - 1 -
                                      (int)(bins >> (b * UWMP_CHAIN_BIN_BITS) & (UWMP_CHAIN_BINS - 1))];
}

/* Whether a node with bins `bins` is certainly more than max_joint_step_rad
 * (g1) from the posture of `rows`: theta3_term is the redundant joint's
 * exact w (theta3 - from's)^2 (a node's theta3 is its sample's). limit2 is
 * taken 1e-9 above the limit^2, so that the g1 computed in doubles is over
 * it too: only nodes the search would skip for g1 are skipped. */
static bool certainly_over_step(const bin_rows_t *rows, uint32_t bins, double theta3_term, double limit2)
{
    _Static_assert(UWMP_MAX_JOINTS - 1 == 6, "six binned joints, below");
#define BIN_AT(b) rows->row[b][bins >> ((b)*UWMP_CHAIN_BIN_BITS) & (UWMP_CHAIN_BINS - 1)]
    const double lb2 = (theta3_term + BIN_AT(0)) + (BIN_AT(1) + BIN_AT(2)) + (BIN_AT(3) + BIN_AT(4)) +
                       BIN_AT(5);
#undef BIN_AT
    return lb2 > limit2;
}

static void cache_put(uwmp_chain_t *c, int32_t id, const double q[])
{
    const int32_t slot = id & (UWMP_CHAIN_JOINT_CACHE - 1);
    c->cache_node[slot] = id;
    memcpy(c->cache_rad[slot], q, sizeof c->cache_rad[slot]);
}

/* The first node of a solved sample entry and how many. */
static int32_t entry_nodes(uint32_t entry, int32_t *first)
{
    *first = (int32_t)(entry & ((1u << UWMP_CHAIN_SAMPLE_NODE_BITS) - 1u));
    return (int32_t)(entry >> UWMP_CHAIN_SAMPLE_NODE_BITS);
}

/* The IK solutions of sample k of site s, as sample_nodes takes them:
 * how many (at most UWMP_CHAIN_SOLUTIONS). */
static int32_t solve_site_sample(uwmp_chain_t *c, const uwmp_chain_site_t *s, int32_t k,
                                 uwmp_ik_result_t *ik)
{
    const int32_t n = uwmp_posture_solve_sample(c->ctx, &s->tool_in_b, k, ik);
    return n > UWMP_CHAIN_SOLUTIONS ? UWMP_CHAIN_SOLUTIONS : n;
}

/* The joints of node id: cached, or re-derived by the call that solved
 * them (uwmp_posture_solve_sample is deterministic: the same bits), with
 * the rest of its sample. Not counted as IK calls: the search's figures
 * stay what they are without the cache. */
static const double *node_joints(uwmp_chain_t *c, int32_t id)
{
    const int32_t slot = id & (UWMP_CHAIN_JOINT_CACHE - 1);
    if (c->cache_node[slot] == id)
        return c->cache_rad[slot];
    const uwmp_chain_node_t *n = &c->node[id];
    const uwmp_chain_site_t *s = &c->site[n->site];
    if (s->point == 0 && c->fixed_start) { /* the given start_joints */
        cache_put(c, id, c->start_rad);
        return c->cache_rad[slot];
    }
    int32_t first;
    const int32_t count = entry_nodes(c->sample[s->table + (int32_t)n->sample], &first);
    uwmp_ik_result_t ik;
    const int32_t solved = solve_site_sample(c, s, (int32_t)n->sample, &ik);
    for (int32_t j = 0; j < count && j < solved; j++)
        cache_put(c, first + j, ik.solution[j].joints_rad);
    if (c->cache_node[slot] != id && id - first < solved) /* a cache smaller than the sample */
        cache_put(c, id, ik.solution[id - first].joints_rad);
    return c->cache_rad[slot];
}

void uwmp_chain_node_joints(uwmp_chain_t *c, int32_t id, double joints_rad[])
{
    memcpy(joints_rad, node_joints(c, id), sizeof c->cache_rad[0]);
}

static void init_node(uwmp_chain_t *c, int32_t site, int32_t k, int32_t id, const double q[],
                      uint32_t branch)
{
    uwmp_chain_node_t *n = &c->node[id];
    n->site = (unsigned)site;
    n->sample = (unsigned)k;
    n->branch = branch & (UWMP_IK_NUM_BRANCHES - 1);
    n->state = NODE_BOUNDED;
    n->closed = 0;
    n->goal_reach = -1;
    n->bins = joint_bins(c, q);
    /* A lower bound until scored (g2', g3' >= 0): the joint-limit term alone, no FK. */
    n->node_cost = c->request->settings.k_limit * uwmp_posture_limit_term(c->ctx->arm, q);
    cache_put(c, id, q); /* the search is about to read them */
}

/* The nodes of sample k of a site (solved on first use): how many, and
 * the first one's index in *first; -1 when the node pool is full. */
static int32_t sample_nodes(uwmp_chain_t *c, int32_t site, int32_t k, int32_t *first)
{
    const uwmp_chain_site_t *s = &c->site[site];
    const int32_t e = s->table + k;
    if (c->sample[e] != UWMP_CHAIN_UNSOLVED)
        return entry_nodes(c->sample[e], first);
    uwmp_ik_result_t ik;
    int32_t n = 0;
    const double *q[UWMP_CHAIN_SOLUTIONS];
    uint32_t branch[UWMP_CHAIN_SOLUTIONS];
    if (s->point == 0 && c->fixed_start) {
        if (k == 0) { /* the given start_joints: the one node of the start */
            q[0] = c->start_rad;
            branch[0] = uwmp_ik_branch_of(c->ctx->arm, c->start_rad);
            n = 1;
        }
    } else {
        c->stats.ik_calls++;
        n = uwmp_posture_solve_sample(c->ctx, &s->tool_in_b, k, &ik);
        if (n > UWMP_CHAIN_SOLUTIONS) {
            c->stats.truncated += n - UWMP_CHAIN_SOLUTIONS; /* counted, never silent */
            n = UWMP_CHAIN_SOLUTIONS;
        }
        for (int32_t j = 0; j < n; j++) {
            q[j] = ik.solution[j].joints_rad;
            branch[j] = ik.solution[j].branch;
        }
    }
    if (c->pool_used + n > UWMP_CHAIN_MAX_NODES)
        return -1;
    *first = c->pool_used;
    c->sample[e] = (uint32_t)c->pool_used | (uint32_t)n << UWMP_CHAIN_SAMPLE_NODE_BITS;
    c->pool_used += n;
    for (int32_t j = 0; j < n; j++)
        init_node(c, site, k, *first + j, q[j], branch[j]);
    return n;
}

/* Score a bounded node: its links against the margin, and g2' and g3'. */
static void score_node(uwmp_chain_t *c, int32_t id)
{
    uwmp_chain_node_t *n = &c->node[id];
    uwmp_posture_stats_t ps = {0};
    double terms;
    c->stats.scored++;
    const uwmp_chain_site_t *s = &c->site[n->site];
    const bool given = s->point == 0 && c->fixed_start; /* the start_joints, not an IK solution */
    double q[UWMP_MAX_JOINTS];
    uwmp_chain_node_joints(c, id, q);
    const bool ok = uwmp_posture_node_score(c->ctx, given ? NULL : &s->tool_in_b, q, n->branch,
                                            s->tip_velocity_mps, &terms, &ps);
    c->stats.collision_checks += ps.collision_checks;
    if (ok) {
        n->state = NODE_VALID;
        n->node_cost += terms;
    } else {
        n->state = NODE_INVALID;
        c->stats.invalid++;
    }
}

/* ---- the goal's postures, for the exact pruning ---- */

static void find_goal_postures(uwmp_chain_t *c)
{
    c->goal_known = true;
    c->num_goal = 0;
    for (int32_t k = 0; k < c->samples && c->num_goal < UWMP_CHAIN_MAX_GOAL; k++) {
        if ((k & 3) == 3 && out_of_time(c))
            return; /* the search reports LATE at its next check */
        uwmp_ik_result_t ik;
        c->stats.ik_calls++;
        const int32_t n = uwmp_posture_solve_sample(c->ctx, &c->goal_in_b, k, &ik);
        for (int32_t j = 0; j < n && j < UWMP_CHAIN_SOLUTIONS && c->num_goal < UWMP_CHAIN_MAX_GOAL;
             j++) {
            uwmp_posture_stats_t ps = {0};
            if (uwmp_posture_node_valid(c->ctx, &c->goal_in_b, ik.solution[j].joints_rad,
                                        ik.solution[j].branch, &ps))
                memcpy(c->goal_rad[c->num_goal++], ik.solution[j].joints_rad, sizeof c->goal_rad[0]);
            c->stats.collision_checks += ps.collision_checks;
        }
    }
    for (int j = 0; j < UWMP_MAX_JOINTS; j++) {
        c->goal_lo[j] = INFINITY;
        c->goal_hi[j] = -INFINITY;
        for (int32_t g = 0; g < c->num_goal; g++) {
            c->goal_lo[j] = fmin(c->goal_lo[j], c->goal_rad[g][j]);
            c->goal_hi[j] = fmax(c->goal_hi[j], c->goal_rad[g][j]);
        }
    }
}

/* Node n cannot reach any valid goal posture in the steps left: none
 * within (n - 1 - i) max_joint_step_rad of it in g1 (relative 1e-9 for
 * rounding). Decided once per node, the box of the goal postures first. */
static bool cannot_reach_goal(uwmp_chain_t *c, int32_t id)
{
    uwmp_chain_node_t *n = &c->node[id];
    if (!c->goal_known)
        return false;
    if (n->goal_reach < 0) {
        double q_rad[UWMP_MAX_JOINTS];
        uwmp_chain_node_joints(c, id, q_rad);
        const int32_t i = c->site[n->site].point;
        const double allowance = (c->num_points - 1 - i) * c->request->settings.max_joint_step_rad *
                                     (1.0 + 1e-9) +
                                 1e-9;
        const double *w = c->ctx->weight;
        double near2 = 0.0, far2 = 0.0;
        for (int j = 0; j < c->ctx->arm->num_joints; j++) {
            const double q = q_rad[j], lo = c->goal_lo[j], hi = c->goal_hi[j];
            const double gap = q < lo ? lo - q : (q > hi ? q - hi : 0.0);
            const double span = fmax(fabs(q - lo), fabs(q - hi));
            near2 += w[j] * gap * gap;
            far2 += w[j] * span * span;
        }
        bool reach = c->num_goal > 0 && sqrt(far2) <= allowance;
        for (int32_t g = 0; g < c->num_goal && !reach && sqrt(near2) <= allowance; g++)
            reach = uwmp_posture_g1(c->ctx, q_rad, c->goal_rad[g]) <= allowance;
        n->goal_reach = reach;
        c->stats.pruned += !reach;
    }
    return n->goal_reach == 0;
}

/* ---- choosing the next node ---- */

/* Samples within reach of theta3 = t (all when t is NAN), one of slack on
 * each side (g1 decides exactly). */
static void sample_window(const uwmp_chain_t *c, double t, int32_t *k0, int32_t *k1)
{
    *k0 = 0;
    *k1 = c->samples - 1;
    const double reach = uwmp_posture_theta3_reach(c->ctx);
    if (isnan(t) || !isfinite(reach))
        return;
    const int r = c->ctx->arm->redundant_joint;
    const double lo = c->ctx->arm->lower_rad[r], hi = c->ctx->arm->upper_rad[r];
    const double step = (hi - lo) / c->samples;
    const double a = ceil((t - reach - lo) / step - 0.5) - 1.0,
                 b = floor((t + reach - lo) / step - 0.5) + 1.0;
    *k0 = a > 0.0 ? (int32_t)a : 0;
    *k1 = b < c->samples - 1 ? (int32_t)b : c->samples - 1;
}

/* The nodes of a site that a chain ending in frame `from` (NULL: the
 * site is the start) may take: not invalid, not closed, within
 * max_joint_step_rad (the bins first, then g1 itself), with their g1 part
 * of the key (0 at the start), in the order of the samples k0..k1 and of
 * their solutions. How many, or NEXT_LATE / NEXT_FULL. */
static int32_t gather_options(uwmp_chain_t *c, int32_t site, const uwmp_chain_frame_t *from)
{
    const uwmp_settings_t *s = &c->request->settings;
    const int r = c->ctx->arm->redundant_joint;
    const double *from_q = from ? from->joints_rad : NULL;
    bin_rows_t rows;
    bin_rows(c, from ? c->node[from->node].bins : 0, &rows);
    const double limit2 = s->max_joint_step_rad * s->max_joint_step_rad * (1.0 + 1e-9);
    int32_t k0, k1, count = 0;
    sample_window(c, from ? from_q[r] : NAN, &k0, &k1);
    for (int32_t k = k0; k <= k1; k++) {
        if (((k - k0) & 7) == 7 && out_of_time(c))
            return NEXT_LATE;
        int32_t first;
        const int32_t n = sample_nodes(c, site, k, &first);
        if (n < 0)
            return NEXT_FULL;
        double theta3_term = 0.0; /* the sample's exact part of g1^2 */
        if (from) {
            const double d = uwmp_posture_theta3(c->ctx, k) - from_q[r];
            theta3_term = c->ctx->weight[r] * d * d;
        }
        /* never cut: a window holds at most theta3_samples (<= UWMP_MAX_THETA3_SAMPLES)
         * samples of at most UWMP_CHAIN_SOLUTIONS nodes (chain.h) */
        for (int32_t j = 0; j < n && count < UWMP_CHAIN_MAX_OPTIONS; j++) {
            const int32_t id = first + j;
            const uwmp_chain_node_t *nd = &c->node[id];
            if (nd->state == NODE_INVALID || nd->closed)
                continue;
            double g1_term = 0.0;
            if (from) {
                if (certainly_over_step(&rows, nd->bins, theta3_term, limit2))
                    continue; /* g1 > max_joint_step_rad, known without the joints */
                const double g1 = uwmp_posture_g1(c->ctx, from_q, node_joints(c, id));
                if (g1 > s->max_joint_step_rad)
                    continue;
                g1_term = s->k[0] * g1 / s->max_joint_step_rad;
            }
            c->option_node[count] = id;
            c->option_g1[count++] = g1_term;
        }
    }
    return count;
}

/* The next node of a site after (*last_key, *last_node), for a chain that
 * ends in the node of frame `from` (NULL: the site is the start, key = the
 * node's own cost). Scores lazily: the least key is taken; a node only
 * bounded so far is scored (its key grows by k2 g2', or it drops out) and
 * the least is looked for again. Returns the node, -1 when none is left,
 * NEXT_LATE or NEXT_FULL. */
static int32_t next_in_site(uwmp_chain_t *c, int32_t site, const uwmp_chain_frame_t *from,
                            double *last_key, int32_t *last_node, double *key_out)
{
    const uwmp_settings_t *s = &c->request->settings;
    const double threshold = s->evaluation_max > 0.0 ? s->evaluation_max : INFINITY;
    const int32_t count = gather_options(c, site, from);
    if (count < 0)
        return count;
    /* Each pass either returns or scores one node: at most every option + 1. */
    for (int32_t pass = 0; pass <= count; pass++) {
        if (out_of_time(c))
            return NEXT_LATE;
        int32_t best = -1, decided = 0;
        double best_key = INFINITY;
        for (int32_t o = 0; o < count; o++) {
            if ((o & 1023) == 1023 && out_of_time(c))
                return NEXT_LATE;
            const int32_t id = c->option_node[o];
            if (c->node[id].state == NODE_INVALID)
                continue;
            double key = c->node[id].node_cost;
            if (from) {
                key += c->option_g1[o];
                if (key >= threshold)
                    continue; /* the paper's E threshold (§4 end) */
            }
            if (!after(key, id, *last_key, *last_node) ||
                !(key < best_key || (key == best_key && id < best)))
                continue;
            /* deciding the goal's reach scans every goal posture: the clock is read as they go */
            if (c->node[id].goal_reach < 0 && c->goal_known && (++decided & 3) == 0 && out_of_time(c))
                return NEXT_LATE;
            if (cannot_reach_goal(c, id))
                continue;
            best = id;
            best_key = key;
        }
        if (best < 0)
            return -1;
        if (c->node[best].state == NODE_BOUNDED) {
            score_node(c, best); /* its key grows by k2 g2' (or it drops out) */
            continue;
        }
        *last_key = best_key;
        *last_node = best;
        *key_out = best_key;
        return best;
    }
    return -1;
}

/* The next successor of frame f: the postures of its site's best next
 * cube, then of the next-best, ... Returns the node, -1, NEXT_LATE or
 * NEXT_FULL. */
static int32_t next_successor(uwmp_chain_t *c, uwmp_chain_frame_t *f)
{
    const int32_t from_site = c->node[f->node].site;
    if (!rank_next(c, from_site))
        return NEXT_FULL;
    for (; f->alt < c->site[from_site].num_next; f->alt++) {
        const int32_t site = c->site[from_site].next[f->alt];
        uint8_t *seg = &c->site[from_site].segment[f->alt];
        if (*seg == SEGMENT_UNKNOWN) /* the tip segment, checked when first needed */
            *seg = uwmp_path_segment_ok(c->path, c->site[from_site].cube, c->site[site].cube)
                       ? SEGMENT_CLEAR
                       : SEGMENT_BLOCKED;
        if (*seg == SEGMENT_BLOCKED)
            continue;
        if (!reserve(c, &c->site[site]))
            return NEXT_FULL;
        double key;
        if (f->alt > 0 && c->root_fallbacks >= c->fallback_budget) {
            c->round_capped = true; /* this round's budget is spent: a later round goes on */
            if (c->fallback_budget >= c->request->settings.max_fallbacks)
                c->stats.capped++;
            return -1;
        }
        const int32_t r = next_in_site(c, site, f, &f->last_key, &f->last_node, &key);
        if (r >= 0 && f->alt > 0) {
            c->root_fallbacks++; /* a next-best cube taken for want of a posture (Fig. 10) */
            c->stats.fallbacks_total++;
        }
        if (r != -1)
            return r;
        f->last_key = -INFINITY;
        f->last_node = -1;
    }
    return -1;
}

static void push(uwmp_chain_t *c, int32_t level, int32_t id)
{
    c->node[id].closed = 1;
    c->top = level;
    uwmp_chain_frame_t *f = &c->frame[level];
    uwmp_chain_node_joints(c, id, f->joints_rad);
    f->node = id;
    f->alt = 0;
    f->last_key = -INFINITY;
    f->last_node = -1;
    f->motion_ok = false;
    c->stats.entered++;
}

/* Lazy motions: once the stack reaches the goal, the motions of its chain
 * are checked, lowest first. A blocked motion parent -> n takes n and the
 * nodes above it off the stack and opens them again (they may be reachable
 * another way); the parent's successor order has already moved past n, so
 * that motion is never tried twice from it. */
static uwmp_chain_result_t verify_motions(uwmp_chain_t *c, bool *all_clear)
{
    *all_clear = true;
    for (int32_t l = 1; l <= c->top; l++) {
        uwmp_chain_frame_t *f = &c->frame[l];
        if (f->motion_ok)
            continue;
        if (out_of_time(c))
            return UWMP_CHAIN_LATE;
        uwmp_posture_stats_t ps = {0};
        const bool clear = uwmp_motion_clear(c->ctx, c->frame[l - 1].joints_rad, f->joints_rad, &ps);
        c->stats.collision_checks += ps.collision_checks;
        if (clear) {
            f->motion_ok = true;
            continue;
        }
        if (c->ctx->late)
            return UWMP_CHAIN_LATE;
        c->stats.motion_blocked++;
        for (int32_t k = l; k <= c->top; k++)
            c->node[c->frame[k].node].closed = 0;
        c->top = l - 1;
        *all_clear = false;
        break;
    }
    return UWMP_CHAIN_REACHED;
}

void uwmp_chain_begin(uwmp_chain_t *c, uwmp_posture_ctx_t *ctx, uwmp_path_t *path,
                      const uwmp_request_t *request)
{
    /* Every scalar of the search from zero: the chain shares its storage
     * with the guide's build queue and the posture candidates (planner.h),
     * so nothing may be left from whatever used it last. The big tables
     * (goal postures, frames, sites, samples, nodes) are written before
     * they are read (the joints cache is emptied here). */
    memset(c, 0, offsetof(uwmp_chain_t, goal_rad));
    c->ctx = ctx;
    c->path = path;
    c->request = request;
    c->num_points = path->num_points;
    c->samples = request->settings.theta3_samples;
    c->fixed_start = request->has_start_joints;
    if (c->fixed_start)
        memcpy(c->start_rad, request->start_joints, sizeof c->start_rad);
    c->top = -1;
    c->root_last_key = -INFINITY;
    c->root_last_node = -1;
    c->num_sites = 0;
    c->pool_used = 0;
    c->table_used = 0;
    c->goal_known = false;
    c->num_goal = 0;
    memset(&c->stats, 0, sizeof c->stats);
    for (int32_t h = 0; h < UWMP_CHAIN_HASH; h++)
        c->hash[h] = -1;
    for (int32_t e = 0; e < UWMP_CHAIN_JOINT_CACHE; e++)
        c->cache_node[e] = -1;
    bin_bounds(c);
    uwmp_pose_t goal;
    uwmp_chain_point_pose(path, request, path->num_points - 1, path->goal_cube, &goal);
    uwmp_pose_mul(&ctx->w_in_base, &goal, &c->goal_in_b);
    site_of(c, 0, path->start_cube, -1); /* site 0: the start */
}

/* One round: depth-first from every root in turn, at most fallback_budget
 * next-best cubes per root. */
static uwmp_chain_result_t search_round(uwmp_chain_t *c)
{
    const int32_t goal = c->num_points - 1;
    for (long it = 0; it < CHAIN_MAX_ITERATIONS; it++) {
        if (out_of_time(c))
            return UWMP_CHAIN_LATE;
        if (c->top == goal) {
            bool clear;
            const uwmp_chain_result_t r = verify_motions(c, &clear);
            if (r != UWMP_CHAIN_REACHED || clear)
                return r;
            continue;
        }
        if (c->top < 0) { /* the next root: a posture of the start */
            if (!reserve(c, &c->site[0]))
                return UWMP_CHAIN_FULL;
            double key;
            const int32_t r = next_in_site(c, 0, NULL, &c->root_last_key, &c->root_last_node, &key);
            if (r == NEXT_LATE)
                return UWMP_CHAIN_LATE;
            if (r == NEXT_FULL)
                return UWMP_CHAIN_FULL;
            if (r < 0)
                return UWMP_CHAIN_EXHAUSTED;
            if (c->one_root_per_branch) { /* the first round: one start posture of each IK branch */
                const unsigned bit = 1u << (c->node[r].branch & 31u);
                if (c->branches_tried & bit) {
                    c->round_capped = true; /* roots left for the next round */
                    continue;
                }
                c->branches_tried |= bit;
            }
            c->root_fallbacks = 0;
            c->root_entered0 = c->stats.entered;
            push(c, 0, r);
            continue;
        }
        if (c->stats.entered - c->root_entered0 >= c->entry_budget) {
            c->round_capped = true; /* this start posture's share of the round is spent */
            c->top = -1;
            continue;
        }
        uwmp_chain_frame_t *f = &c->frame[c->top];
        const int32_t s = next_successor(c, f);
        if (s == NEXT_LATE)
            return UWMP_CHAIN_LATE;
        if (s == NEXT_FULL)
            return UWMP_CHAIN_FULL;
        if (s < 0) { /* a dead end: back one point */
            if (!c->goal_known)
                find_goal_postures(c); /* the first one: from now on, prune exactly */
            c->top--;
            continue;
        }
        push(c, c->top + 1, s);
    }
    return UWMP_CHAIN_FULL;
}

/* Rounds of growing budgets: in round r a start posture may take
 * 16 4^r next-best cubes (UWMP_CHAIN_FIRST_BUDGET, up to max_fallbacks) and
 * enter 4 n 4^r postures (n points; UWMP_CHAIN_FIRST_ENTRIES), the last
 * round (fallbacks at max_fallbacks) without the second limit; the first
 * round takes the best start posture of each IK branch only. So a start
 * posture of the wrong family (its arm meets an obstacle far down the path)
 * is left early, not after every combination of cubes and postures below
 * it, and every family gets its turn. Measured (postures entered): 400
 * solvable scenes 36.6k with fallback budgets 16 alone (34.7k with 8, 39.8k
 * with 32), 37.8k with the entry budget too; 11 hard random scenes and
 * Table I with the paper's GA 16.0k alone, 12.2k with it; entry budgets
 * alone (2n 4^r) 85k on the 400. A round that
 * never hit its budget has searched everything (the nodes it closed are
 * dead): the search is then complete and says EXHAUSTED. Scores, rankings
 * and IK solutions are kept from round to round; only the closed marks go. */
uwmp_chain_result_t uwmp_chain_search(uwmp_chain_t *c)
{
    const int32_t max = c->request->settings.max_fallbacks;
    int64_t budget = max < UWMP_CHAIN_FIRST_BUDGET ? max : UWMP_CHAIN_FIRST_BUDGET;
    int64_t entries = UWMP_CHAIN_FIRST_ENTRIES * (int64_t)c->num_points;
    for (int round = 0; round < 32;
         round++, entries = entries < INT64_MAX / 8 ? entries * 4 : INT64_MAX) {
        c->fallback_budget = budget;
        c->entry_budget = budget >= max ? INT64_MAX : entries; /* the last round is unlimited */
        c->round_capped = false;
        c->one_root_per_branch = round == 0 && budget < max;
        c->branches_tried = 0;
        c->top = -1;
        c->root_last_key = -INFINITY;
        c->root_last_node = -1;
        for (int32_t n = 0; n < c->pool_used; n++)
            c->node[n].closed = 0;
        const uwmp_chain_result_t r = search_round(c);
        c->stats.rounds++;
        if (r != UWMP_CHAIN_EXHAUSTED || !c->round_capped || budget >= max) {
            c->stats.fallbacks = c->root_fallbacks;
            return r;
        }
        budget = budget * 4 < max ? budget * 4 : max;
    }
    return UWMP_CHAIN_EXHAUSTED;
}

int32_t uwmp_chain_best(const uwmp_chain_t *c, int32_t nodes[])
{
    if (c->top < 0)
        return 0;
    for (int32_t i = 0; i <= c->top; i++)
        nodes[i] = c->frame[i].node;
    return c->top + 1;
}

const double *uwmp_chain_best_joints(const uwmp_chain_t *c, int32_t i)
{
    return c->frame[i].joints_rad;
}
