/* The arm-aware search as the planner's default strategy (chain.h):
 * posture_search chain / auto. */
#include <string.h>

#include "plan_internal.h"

/* The chain search's chain into postures[] and the path's cubes, with
 * every figure as the greedy choice reports it. */
static void take_chain(uwmp_planner_t *pl)
{
    int32_t nodes[UWMP_MAX_PLANES];
    const int32_t n = uwmp_chain_best(&pl->chain, nodes);
    for (int32_t i = 0; i < n; i++)
        memcpy(pl->path.cube[i], pl->chain.site[pl->chain.node[nodes[i]].site].cube,
               sizeof pl->path.cube[i]);
    pl->path.depth = n;
    for (int32_t i = 0; i < n; i++) {
        uwmp_posture_stats_t stats = {0};
        double v[3];
        (void)uwmp_budget_spent(
            &pl->budget); /* read the clock as the work goes (write_trajectory stops) */
        const double dt = uwmp_plan_tip_motion(pl, i, v);
        uwmp_posture_describe(&pl->posture, uwmp_chain_best_joints(&pl->chain, i),
                              i > 0 ? &pl->postures[i - 1] : NULL, v, dt, &pl->postures[i], &stats);
        pl->postures[i].branch = pl->chain.node[nodes[i]].branch;
    }
}

static void count_chain(uwmp_planner_t *pl)
{
    const uwmp_chain_stats_t *c = &pl->chain.stats;
    uwmp_trajectory_t *t = &pl->traj;
    t->nodes_entered += c->entered;
    t->nodes_scored += c->scored;
    t->motions_blocked += c->motion_blocked;
    t->ik_calls += c->ik_calls;
    t->collision_checks += c->collision_checks;
    t->fallbacks += (int32_t)c->fallbacks;
    t->backtracks += (int32_t)c->dead_ends;
}

/* The arena (planner.h): the chain's state lives in the storage of the
 * guide's build queue and of the posture candidates, so neither may have
 * been used since uwmp_chain_begin (their counters, outside the arena,
 * taken then). */
typedef struct {
    uint32_t guide_builds;
    int64_t rank_calls;
} arena_mark_t;

static arena_mark_t arena_mark(const uwmp_planner_t *pl)
{
    return (arena_mark_t){pl->path.guide.builds, pl->posture.rank_calls};
}

static bool arena_intact(const uwmp_planner_t *pl, arena_mark_t mark)
{
    return pl->path.guide.builds == mark.guide_builds && pl->posture.rank_calls == mark.rank_calls;
}

static uwmp_status_t arena_broken(uwmp_planner_t *pl)
{
    return uwmp_plan_finish(pl, UWMP_STATUS_INTERNAL,
                            "the planner's arena was used by a guide build or a posture ranking "
                            "during the chain search (planner.h)");
}

/* The complete search (chain.h), with the straight-line f1 first and, when
 * the guide is auto and that search is exhausted, once more with the
 * obstacle-aware one. */
uwmp_status_t uwmp_plan_chain(uwmp_planner_t *pl, const uwmp_clock_t *clock)
{
    const uwmp_settings_t *s = &pl->request.settings;
    uwmp_chain_stats_t last = {0}; /* of the last search: the guide's build may overwrite the chain */
    for (int pass = 0; pass < 2; pass++) {
        const arena_mark_t mark = arena_mark(pl);
        uwmp_chain_begin(&pl->chain, &pl->posture, &pl->path, &pl->request);
        const int64_t t0 = uwmp_clock_now(clock), ranked0 = pl->path.rank_ns;
        const uwmp_chain_result_t r = uwmp_chain_search(&pl->chain);
        const int64_t ranked_ns = pl->path.rank_ns - ranked0;
        pl->traj.path_us += ranked_ns / 1000;
        pl->traj.posture_us += (uwmp_clock_now(clock) - t0 - ranked_ns) / 1000;
        if (!arena_intact(pl, mark))
            return arena_broken(pl);
        count_chain(pl);
        last = pl->chain.stats;
        const uwmp_chain_stats_t *c = &last;
        if (r == UWMP_CHAIN_REACHED) {
            take_chain(pl);
            return arena_intact(pl, mark) ? UWMP_STATUS_OK : arena_broken(pl);
        }
        if (r == UWMP_CHAIN_LATE)
            return uwmp_plan_finish(pl, UWMP_STATUS_DEADLINE,
                                    "deadline reached after %lld postures of the search",
                                    (long long)c->entered);
        if (r == UWMP_CHAIN_FULL)
            return uwmp_plan_finish(pl, UWMP_STATUS_NO_POSTURE,
                                    "the search ran out of room (UWMP_CHAIN_MAX_NODES %ld, "
                                    "UWMP_CHAIN_MAX_SITES %d, "
                                    "UWMP_CHAIN_MAX_SAMPLE_REFS %ld) after %lld postures: not proven; "
                                    "fewer "
                                    "theta3_samples need less",
                                    (long)UWMP_CHAIN_MAX_NODES, UWMP_CHAIN_MAX_SITES,
                                    (long)UWMP_CHAIN_MAX_SAMPLE_REFS, (long long)c->entered);
        if (c->entered == 0)
            return uwmp_plan_finish(pl, UWMP_STATUS_START_BLOCKED,
                                    "no posture at the start (%d theta3 samples, every IK branch) keeps "
                                    "link_clearance_min_mm (%.1f mm) from every obstacle",
                                    s->theta3_samples, s->link_clearance_min_mm);
        if (pl->chain.goal_known && pl->chain.num_goal == 0)
            return uwmp_plan_finish(pl, UWMP_STATUS_GOAL_BLOCKED,
                                    "no posture at the goal (%d theta3 samples, every IK branch) keeps "
                                    "link_clearance_min_mm (%.1f mm) from every obstacle",
                                    s->theta3_samples, s->link_clearance_min_mm);
        if (pass == 0 && !pl->path.use_guide && s->guide == UWMP_GUIDE_AUTO &&
            uwmp_path_use_guide(&pl->path) == UWMP_STATUS_OK)
            continue;
        break;
    }
    const uwmp_chain_stats_t *c = &last;
    return uwmp_plan_finish(
        pl, UWMP_STATUS_NO_POSTURE,
        "no chain of postures reaches the goal: searched to the end (%lld postures entered, %lld "
        "scored, %lld within link_clearance_min_mm, %lld motions blocked, %lld out of the goal's "
        "reach, %lld cubes without a next cube)%s",
        (long long)c->entered, (long long)c->scored, (long long)c->invalid, (long long)c->motion_blocked,
        (long long)c->pruned, (long long)c->dead_ends,
        c->capped ? "; next-best cubes were left untried: max_fallbacks reached" : "");
}
