/* The arm-aware search (paper §4 and §6): one cube and one posture per
 * plane, consecutive cubes joined by clear tip segments, consecutive
 * postures within max_joint_step_rad of each other, every posture and every
 * motion between them keeping link_clearance_min_mm.
 *
 * The paper decides each posture after the path, greedily, and names the
 * open problem (§6): "an algorithm to decide J certainly". This module
 * decides it: a depth-first search over nodes (point i, cube c of its
 * plane, theta3 sample k, IK solution s), complete over that
 * discretisation: the cubes of a plane are the ranked candidates that the
 * plane's GA (path.h, uwmp_path_rank_after) gives after the cube before,
 * at most UWMP_MAX_ALTERNATIVES. If a chain exists, it is found (within the
 * budget); NO_POSTURE means every node reachable from the start was
 * visited.
 *
 * Order: the paper's, made complete. From a node, the successors are the
 * postures of the plane's best cube in order of
 *   key = k1 g1' + k2 g2' + k3 g3' + k_limit g4'   (E, posture.h),
 * then those of its next-best cube (the paper's fallback, Fig. 10), and so
 * on. With no dead end the first chain is exactly the paper's greedy choice
 * on the paper's path. g2' costs collision checks, so it is added lazily (a
 * node is scored only when its lower bound is the least left: branch and
 * bound). Motions are lazy too: the search enters nodes on the step limit
 * and their own clearance (a superset of the true edges, so whatever it
 * proves unreachable is), and the motions of a chain are checked once it
 * reaches the goal; a blocked one sends the search back to that point.
 *
 * Completeness: a node is entered at most once (closed), and every node it
 * can reach is explored before the search leaves it, so when the search
 * has tried every root, every reachable node has been closed.
 *
 * Pruning (exact): g1 is a weighted Euclidean norm, so a node at point i
 * can still reach the goal only if some valid goal posture g has
 * g1(q, g) <= (n - 1 - i) max_joint_step_rad. The goal's valid postures are
 * found at the first dead end (plans without one never pay for it).
 *
 * Memory: fixed. A (point, cube) pair is a site; a site takes one entry
 * per theta3 sample when first expanded, and a sample takes node records
 * (one per IK solution) when first solved: IK is solved per sample, only
 * for samples within reach of the node being expanded. A node record does
 * not keep its joints: a node is solution j of (its site's tool pose, its
 * theta3 sample), and the IK is deterministic, so the same call gives the
 * same bits again. The joints of the nodes on the stack are in their
 * frames; those of the others in a small direct-mapped cache (one IK call
 * fills a whole sample), re-derived on a miss: the cache changes the
 * speed, never a result. Before a node's joints are needed, a coarse
 * record of them (each joint's bin of its range) rules out, exactly, most
 * of the nodes beyond max_joint_step_rad of the node being expanded.
 * Time: every loop has a static bound; the budget is read at every node and
 * in every motion check. */
#ifndef UWMP_CHAIN_H
#define UWMP_CHAIN_H

#include <stdbool.h>
#include <stdint.h>

#include "uwmp/path.h"
#include "uwmp/posture.h"

#ifndef UWMP_CHAIN_MAX_NODES
#define UWMP_CHAIN_MAX_NODES (1L << 18) /* node records of one plan */
#endif
#ifndef UWMP_CHAIN_MAX_SITES
#define UWMP_CHAIN_MAX_SITES 8192 /* (point, cube) pairs of one plan */
#endif
#ifndef UWMP_CHAIN_MAX_SAMPLE_REFS
#define UWMP_CHAIN_MAX_SAMPLE_REFS (1L << 20) /* (site, theta3 sample) entries of one plan */
#endif
#ifndef UWMP_CHAIN_JOINT_CACHE
#define UWMP_CHAIN_JOINT_CACHE 4096 /* joint vectors cached (a power of two; 1 works, slowly) */
#endif
#ifndef UWMP_CHAIN_FIRST_BUDGET
#define UWMP_CHAIN_FIRST_BUDGET 16 /* next-best cubes a start posture may take in the first round */
#endif
#ifndef UWMP_CHAIN_FIRST_ENTRIES
#define UWMP_CHAIN_FIRST_ENTRIES \
    4 /* postures a start posture may enter in the first round, per path point */
#endif
/* IK solutions kept per theta3 sample: every one the IK returns (the PA-10
 * gives up to 18 with the +-2 pi copies its +-255 deg joints allow; keeping
 * fewer would make the search incomplete). */
#define UWMP_CHAIN_SOLUTIONS UWMP_IK_MAX_SOLUTIONS
#define UWMP_CHAIN_MAX_GOAL (UWMP_MAX_THETA3_SAMPLES * UWMP_CHAIN_SOLUTIONS)
#define UWMP_CHAIN_MAX_OPTIONS (UWMP_MAX_THETA3_SAMPLES * UWMP_CHAIN_SOLUTIONS) /* a site's nodes */
#define UWMP_CHAIN_HASH (2 * UWMP_CHAIN_MAX_SITES)

_Static_assert(UWMP_CHAIN_SOLUTIONS >= UWMP_IK_MAX_SOLUTIONS, "a sample keeps every IK solution "
                                                              "(complete search)");
_Static_assert(UWMP_CHAIN_MAX_NODES >= (long)UWMP_MAX_THETA3_SAMPLES * UWMP_CHAIN_SOLUTIONS * 2,
               "the node pool must hold at least two whole sites at the largest theta3_samples");
_Static_assert(UWMP_CHAIN_MAX_SAMPLE_REFS >= (long)UWMP_MAX_THETA3_SAMPLES * 64, "the sample table must "
                                                                                 "hold 64 sites at the "
                                                                                 "largest "
                                                                                 "theta3_samples");
_Static_assert(UWMP_CHAIN_MAX_NODES <= INT32_MAX, "node indices are int32");
_Static_assert(UWMP_CHAIN_MAX_OPTIONS >= (long)UWMP_MAX_THETA3_SAMPLES * UWMP_CHAIN_SOLUTIONS,
               "a site's options are every node of its samples (next_in_site never cuts them)");
_Static_assert((UWMP_CHAIN_HASH & (UWMP_CHAIN_HASH - 1)) == 0, "the site table is a power of two");
_Static_assert(UWMP_CHAIN_JOINT_CACHE >= 1 &&
                   (UWMP_CHAIN_JOINT_CACHE & (UWMP_CHAIN_JOINT_CACHE - 1)) == 0,
               "the joints cache is a power of two");

typedef enum {
    UWMP_CHAIN_REACHED = 0,   /* a chain to the goal is on the stack, motions checked */
    UWMP_CHAIN_EXHAUSTED = 1, /* every reachable node is closed: no chain exists */
    UWMP_CHAIN_LATE = 2,      /* the budget ran out first */
    UWMP_CHAIN_FULL = 3       /* the node pool or site table ran out: not proven, said so */
} uwmp_chain_result_t;

/* A node record: 16 bytes (the pool is most of the chain's memory). Its
 * joints are solution j of sample `sample` of its site, j its index among
 * the sample's nodes (the sample table below), or the given start_joints
 * (the start's one node when fixed): re-derived, not kept (chain.c,
 * node_joints). The node at the point before is the stack frame's, so none
 * is kept here either, nor g1' (recomputed from the frame's joints). */
#define UWMP_CHAIN_BIN_BITS 5 /* a joint's bin: 1/32 of its range */
#define UWMP_CHAIN_BINS (1 << UWMP_CHAIN_BIN_BITS)
typedef struct {
    double node_cost;          /* k3 g3' + k_limit g4', then + k2 g2' once scored (dimensionless) */
    unsigned site : 13;        /* its site's index in site[] */
    unsigned sample : 10;      /* its theta3 sample k (0 for the given start joints) */
    unsigned branch : 3;       /* IK branch tag */
    unsigned state : 2;        /* NODE_BOUNDED, NODE_VALID, NODE_INVALID (chain.c) */
    unsigned closed : 1;       /* on the stack, or left dead this round */
    signed int goal_reach : 2; /* -1 not known yet; 1 a valid goal posture is in reach; 0 none is */
    uint32_t bins;             /* UWMP_CHAIN_BIN_BITS per joint but the redundant one (lowest bits
                                   first, in joint order): floor((q - lower) 32 / (upper - lower)),
                                   clamped to 0..31 */
} uwmp_chain_node_t;

_Static_assert(UWMP_CHAIN_MAX_SITES <= 1 << 13, "a node's site fits its 13 bits");
_Static_assert(UWMP_MAX_THETA3_SAMPLES <= 1 << 10, "a node's theta3 sample fits its 10 bits");
_Static_assert(UWMP_IK_NUM_BRANCHES <= 1 << 3, "a node's IK branch tag fits its 3 bits");
_Static_assert((UWMP_IK_NUM_BRANCHES & (UWMP_IK_NUM_BRANCHES - 1)) == 0, "a branch tag is stored masked "
                                                                         "by UWMP_IK_NUM_BRANCHES - 1 "
                                                                         "(chain.c), so the count is a "
                                                                         "power of two");
_Static_assert((UWMP_MAX_JOINTS - 1) * UWMP_CHAIN_BIN_BITS <= 32, "a node's joint bins fit a uint32");
_Static_assert(sizeof(uwmp_chain_node_t) <= 16, "a node record is 16 bytes");

/* A sample's entry in the sample table: its first node (low 24 bits) and
 * how many (high 8), or UWMP_CHAIN_UNSOLVED before its IK is solved. */
#define UWMP_CHAIN_SAMPLE_NODE_BITS 24
#define UWMP_CHAIN_UNSOLVED UINT32_MAX
_Static_assert(UWMP_CHAIN_MAX_NODES <= (1L << UWMP_CHAIN_SAMPLE_NODE_BITS), "a sample's first node fits "
                                                                            "its 24 bits");
_Static_assert(UWMP_CHAIN_SOLUTIONS < UINT8_MAX, "a sample's count fits its 8 bits, never all ones");

typedef struct {
    int32_t point;
    int32_t cube[3];
    int32_t rank; /* its rank among the cubes of its plane after the parent site's */
    double cost;  /* F of eq. (1), mm */
    uwmp_pose_t tool_in_b;
    double tip_velocity_mps[3]; /* arriving from the site that first reached it */
    int32_t table;              /* its samples' entries in sample[]; -1 not yet */
    int32_t num_next;           /* ranked successor sites; -1: not ranked yet */
    int32_t next[UWMP_MAX_ALTERNATIVES];
    uint8_t segment[UWMP_MAX_ALTERNATIVES]; /* tip segment to next[a]: unknown, clear, blocked */
} uwmp_chain_site_t;

typedef struct {
    double joints_rad[UWMP_MAX_JOINTS]; /* the node's joints (the record does not keep them) */
    int32_t node;                       /* the node at this level */
    int32_t alt;                        /* successors come from next[alt] of its site */
    double last_key; /* of that site, (last_key, last_node) and below have been tried */
    int32_t last_node;
    bool motion_ok; /* the motion from the node below has been checked clear */
} uwmp_chain_frame_t;

typedef struct {
    int64_t entered, scored, invalid, pruned, motion_blocked, ik_calls, truncated;
    int64_t
        fallbacks; /* next-best cubes taken (the paper's fallback) from the last root, <= max_fallbacks */
    int64_t fallbacks_total;  /* the same over every root and round */
    int64_t capped;           /* next-best cubes not tried: max_fallbacks reached */
    int64_t rounds;           /* rounds of growing fallback budgets */
    int64_t collision_checks; /* link checks, motions included */
    int64_t dead_ends;        /* cubes with no usable cube after them */
} uwmp_chain_stats_t;

typedef struct {
    uwmp_posture_ctx_t *ctx;
    uwmp_path_t *path; /* planes, ends, and the ranking of cubes */
    const uwmp_request_t *request;
    int32_t num_points; /* start and goal included */
    int32_t samples;    /* theta3_samples */
    bool fixed_start;   /* the start is the given start_joints */
    double start_rad[UWMP_MAX_JOINTS];
    int32_t top; /* stack: frames [0 .. top]; -1: empty */
    double root_last_key;
    int32_t root_last_node;
    int64_t fallback_budget;  /* this round's next-best cubes per root */
    int64_t root_fallbacks;   /* taken from the current root */
    int64_t entry_budget;     /* this round's postures a start posture may enter */
    int64_t root_entered0;    /* stats.entered when the current start posture was taken */
    bool round_capped;        /* this round left some untried */
    bool one_root_per_branch; /* this round takes the best start posture of each IK branch only */
    uint32_t branches_tried;
    int32_t num_sites;
    int32_t pool_used;  /* node records */
    int32_t table_used; /* sample entries */
    bool goal_known;
    int32_t num_goal;
    uwmp_pose_t goal_in_b;
    double goal_lo[UWMP_MAX_JOINTS], goal_hi[UWMP_MAX_JOINTS]; /* the box of the goal postures */
    double goal_rad[UWMP_CHAIN_MAX_GOAL][UWMP_MAX_JOINTS];
    uwmp_chain_stats_t stats;
    /* The exact pruning by bins (next_in_site): bin_lb2[b][31 + d] is a
     * lower bound of w_j (q_j - p_j)^2 for the b-th binned joint j when
     * the bins of q and p differ by d (-31..31; 0 for |d| < 2). */
    double bin_lb2[UWMP_MAX_JOINTS - 1][2 * UWMP_CHAIN_BINS - 1];
    /* The b-th binned joint, its lower limit and 32 / its range (1/rad):
     * its bin is floor((q - bin_lower_rad) bin_scale), clamped to 0..31. */
    int32_t bin_joint[UWMP_MAX_JOINTS - 1];
    double bin_lower_rad[UWMP_MAX_JOINTS - 1], bin_scale[UWMP_MAX_JOINTS - 1];
    uwmp_chain_frame_t frame[UWMP_MAX_PLANES];
    /* The nodes of the site being chosen from (chain.c, next_in_site):
     * each one's index and its g1 part of the key, k1 g1' (its own cost
     * is read from its record, as scoring raises it). */
    int32_t option_node[UWMP_CHAIN_MAX_OPTIONS];
    double option_g1[UWMP_CHAIN_MAX_OPTIONS];
    /* The joints cache: slot id & (UWMP_CHAIN_JOINT_CACHE - 1) holds the
     * joints of node cache_node[slot] (-1: none). */
    int32_t cache_node[UWMP_CHAIN_JOINT_CACHE];
    double cache_rad[UWMP_CHAIN_JOINT_CACHE][UWMP_MAX_JOINTS];
    int32_t hash[UWMP_CHAIN_HASH]; /* site ids by (point, cube); -1 empty */
    uwmp_chain_site_t site[UWMP_CHAIN_MAX_SITES];
    uint32_t sample[UWMP_CHAIN_MAX_SAMPLE_REFS]; /* per (site, sample): first node and count, above */
    uwmp_chain_node_t node[UWMP_CHAIN_MAX_NODES];
} uwmp_chain_t;

/* A new search over the planes of `path` (begun: ends and axis known) for
 * request. start_joints: the fixed start posture, or NULL to choose among
 * every posture of the start. */
void uwmp_chain_begin(uwmp_chain_t *c, uwmp_posture_ctx_t *ctx, uwmp_path_t *path,
                      const uwmp_request_t *request);

/* Search until a chain reaches the goal. */
uwmp_chain_result_t uwmp_chain_search(uwmp_chain_t *c);

/* The chain on the stack, points 0..n-1: its node indices. Returns n. */
int32_t uwmp_chain_best(const uwmp_chain_t *c, int32_t nodes[]);

/* The joints of point i (0..n-1) of the chain on the stack. */
const double *uwmp_chain_best_joints(const uwmp_chain_t *c, int32_t i);

/* The joints of node id (0 <= id < pool_used), rad: from the cache, or
 * re-derived (the IK call that solved it) and cached. */
void uwmp_chain_node_joints(uwmp_chain_t *c, int32_t id, double joints_rad[]);

/* The tool pose (W) of point i at cube (start and goal exact at the ends,
 * cube centres between, the tool turning by slerp): shared with the
 * planner, so that both see the same poses. */
void uwmp_chain_point_pose(const uwmp_path_t *path, const uwmp_request_t *request, int32_t i,
                           const int32_t cube[3], uwmp_pose_t *tool_in_w);

#endif /* UWMP_CHAIN_H */
