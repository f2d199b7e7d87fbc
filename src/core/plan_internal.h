/* What the planner's strategies share (planner.c, plan_greedy.c,
 * plan_chain.c); internal to the core. */
#ifndef UWMP_PLAN_INTERNAL_H
#define UWMP_PLAN_INTERNAL_H

#include "uwmp/planner.h"

/* Set the trajectory's status and message; returns the status. */
#if defined(__GNUC__)
__attribute__((format(printf, 3, 4)))
#endif
uwmp_status_t
uwmp_plan_finish(uwmp_planner_t *pl, uwmp_status_t st, const char *fmt, ...);

/* The tool pose (W) of path point i: the exact start and goal at the
 * ends, cube centres between, the tool turning by slerp. */
void uwmp_plan_point_pose(const uwmp_planner_t *pl, int32_t i, uwmp_pose_t *tool_in_w);

/* The tip's velocity arriving at point i (m/s; zero at the start);
 * returns the time of that segment, s. */
double uwmp_plan_tip_motion(const uwmp_planner_t *pl, int32_t i, double v_mps[3]);

void uwmp_plan_count(uwmp_trajectory_t *t, const uwmp_posture_stats_t *s);

/* The strategies of posture_search (planner.h). */
uwmp_status_t uwmp_plan_greedy(uwmp_planner_t *pl, const uwmp_clock_t *clock);
uwmp_status_t uwmp_plan_chain(uwmp_planner_t *pl, const uwmp_clock_t *clock);

#endif /* UWMP_PLAN_INTERNAL_H */
