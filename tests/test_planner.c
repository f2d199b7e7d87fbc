/* The whole plan: Table I end to end, checked independently of the
 * planner's own collision code (brute-force capsule-versus-cube distances
 * over every posture and the interpolated motion between them), the
 * fallback to the next-best cube, determinism, the failure statuses. */
#include <stdlib.h>
#include <string.h>

#include "support/load_problem.h"
#include "support/uwmp_test.h"
#include "support/check_plan.h"
#include "uwmp/planner.h"
#include "uwmp/problem_io.h"

static uwmp_problem_t problem;
static uwmp_planner_t planner;
static uwmp_trajectory_t first;

static void load(const char *path)
{
    test_load_problem(path, &problem, &planner);
}

static void load_text(const char *text)
{
    FILE *in = fmemopen((void *)text, strlen(text), "r");
    uwmp_parse_error_t err;
    if (uwmp_problem_read(in, "test", &problem, &err) != 0)
        fail_msg("line %ld: %s: %s", err.line, err.key, err.message);
    fclose(in);
    uwmp_fault_t f;
    assert_int_equal(uwmp_planner_init(&planner, NULL, &f), UWMP_OK);
    assert_int_equal(uwmp_planner_set_scene(&planner, &problem.scene, &f), UWMP_OK);
}

/* Independent: squared distance from segment p0-p1 to a box, ternary
 * search on the convex function of t. */
static double seg_box_d2(const double p0[3], const double p1[3], const double lo[3], const double hi[3])
{
    double a = 0, b = 1;
    double best = 1e300;
    for (int it = 0; it < 100; it++) {
        double f[2];
        const double m[2] = {a + (b - a) / 3, b - (b - a) / 3};
        for (int k = 0; k < 2; k++) {
            double s = 0;
            for (int ax = 0; ax < 3; ax++) {
                const double x = p0[ax] + m[k] * (p1[ax] - p0[ax]);
                const double g = x < lo[ax] ? lo[ax] - x : (x > hi[ax] ? x - hi[ax] : 0);
                s += g * g;
            }
            f[k] = s;
            best = s < best ? s : best;
        }
        if (f[0] < f[1])
            b = m[1];
        else
            a = m[0];
    }
    return best;
}

/* Smallest surface clearance of the arm at q over every obstacle cube. */
static double arm_clearance(const double q[7])
{
    uwmp_fk_t fk;
    uwmp_pose_t base;
    uwmp_pose_from_xyz_rpy(&base, problem.scene.base_pose, problem.scene.base_pose + 3);
    uwmp_arm_fk(&planner.arm, q, &base, &fk);
    const uwmp_workspace_t *ws = &planner.ws;
    double worst = 1e300;
    for (int m = 0; m < UWMP_ARM_LINKS; m++)
        for (int32_t k = 0; k < ws->num_cubes; k++) {
            int32_t o[3];
            uwmp_ws_field_cube(ws, ws->cubes[k], o);
            const double lo[3] = {o[0] * ws->cube_mm, o[1] * ws->cube_mm, o[2] * ws->cube_mm};
            const double hi[3] = {lo[0] + ws->cube_mm, lo[1] + ws->cube_mm, lo[2] + ws->cube_mm};
            const double c = sqrt(seg_box_d2(fk.point_mm[m], fk.point_mm[m + 1], lo, hi)) -
                             planner.arm.link_radius_mm[m];
            worst = c < worst ? c : worst;
        }
    return worst;
}

static void check_trajectory(const uwmp_trajectory_t *t)
{
    const double max_step = problem.request.settings.max_joint_step_rad;
    for (int32_t i = 0; i < t->num_waypoints; i++) {
        const uwmp_waypoint_t *w = &t->waypoint[i];
        assert_int_equal(uwmp_arm_first_outside_limits(&planner.arm, w->joints_rad), -1);
        /* The tip is where the waypoint says, the link points are FK's. */
        uwmp_fk_t fk;
        uwmp_arm_fk(&planner.arm, w->joints_rad, NULL, &fk);
        for (int k = 0; k < 3; k++) {
            assert_double_equal(fk.point_mm[4][k], w->tip_mm[k], 1e-6);
            assert_double_equal(w->link_points_mm[2][k], fk.point_mm[2][k], 1e-9);
        }
        const double c = arm_clearance(w->joints_rad);
        if (c <= 0.0)
            fail_msg("waypoint %d touches an obstacle (%.3f mm)", i, c);
        /* Reported: exact within two cubes, else a lower bound at most
         * (sqrt 3 + 1/2) cubes below min(exact, R of g2). */
        assert_true(w->clearance_mm <= c + 1e-6);
        if (w->clearance_mm < 2 * planner.ws.cube_mm)
            assert_double_equal(w->clearance_mm, c, 1e-3);
        else
            assert_true(w->clearance_mm >=
                        fmin(c, UWMP_LINK_INFLUENCE_MM) - (sqrt(3.0) + 0.5) * planner.ws.cube_mm - 1e-6);
        if (i == 0)
            continue;
        /* The motion from the previous posture: 50 interpolated postures. */
        const double *q0 = t->waypoint[i - 1].joints_rad, *q1 = w->joints_rad;
        double g1 = 0;
        for (int s = 1; s < 50; s++) {
            double q[7];
            for (int j = 0; j < 7; j++)
                q[j] = q0[j] + (q1[j] - q0[j]) * s / 50.0;
            const double cs = arm_clearance(q);
            if (cs <= 0.0)
                fail_msg("motion %d -> %d touches an obstacle at step %d (%.3f mm)", i - 1, i, s, cs);
        }
        for (int j = 0; j < 7; j++)
            g1 += fabs(q1[j] - q0[j]);
        assert_true(g1 < 7 * max_step);
    }
}

static void test_table1_end_to_end(void **state)
{
    (void)state;
    load("tools/scenes/table1.problem");
    problem.request.deadline_us = 10000000;
    const uwmp_status_t st = uwmp_planner_plan(&planner, &problem.request, NULL);
    if (st != UWMP_STATUS_OK)
        fail_msg("%s: %s", uwmp_status_name(st), planner.traj.message);
    const uwmp_trajectory_t *t = &planner.traj;
    assert_int_equal(t->num_waypoints, 51);
    assert_double_equal(t->waypoint[0].tip_mm[0], 405, 1e-9);
    assert_double_equal(t->waypoint[50].tip_mm[2], 155, 1e-9);
    assert_double_equal(t->waypoint[25].rpy[1], 3.14159265358979, 1e-12);
    check_trajectory(t);
}

/* Both strategies: the chain search (default) and the paper's greedy
 * choice at a margin it can meet give valid plans; every step within the
 * limit; the greedy chain is never better in total E than... (E is not
 * what the chain search optimises, so only validity is asserted). A
 * posture_beam other than 1 is refused (the beam was removed). */
static void test_strategies(void **state)
{
    (void)state;
    load("tools/scenes/table1.problem");
    problem.request.deadline_us = 10000000;
    static const uwmp_posture_search_t modes[] = {UWMP_SEARCH_CHAIN, UWMP_SEARCH_GREEDY};
    for (int m = 0; m < 2; m++) {
        problem.request.settings.posture_search = modes[m];
        problem.request.settings.link_clearance_min_mm = m == 0 ? 10.0 : 0.0;
        const uwmp_status_t st = uwmp_planner_plan(&planner, &problem.request, NULL);
        if (st != UWMP_STATUS_OK)
            fail_msg("mode %d: %s: %s", m, uwmp_status_name(st), planner.traj.message);
        check_trajectory(&planner.traj);
        /* every point after the start solved at least one theta3 sample, and the
         * trajectory's count sums every search's (uwmp_plan_count, count_chain) */
        assert_true(planner.traj.ik_calls >= planner.traj.num_waypoints - 1);
        for (int32_t i = 1; i < planner.traj.num_waypoints; i++) {
            const double g1 = uwmp_posture_g1(&planner.posture, planner.traj.waypoint[i].joints_rad,
                                              planner.traj.waypoint[i - 1].joints_rad);
            assert_true(g1 <= problem.request.settings.max_joint_step_rad + 1e-12);
        }
    }
    problem.request.settings.posture_beam = 2;
    assert_int_equal(uwmp_planner_plan(&planner, &problem.request, NULL), UWMP_STATUS_BAD_REQUEST);
    assert_non_null(strstr(planner.traj.message, "posture_beam"));
}

/* The arena (planner.h): the chain search's state, the guide's build
 * queue and the posture candidates share one storage. Each user takes its
 * turn (a guide build with guide on, rank calls in greedy only), and a
 * chain plan after a greedy one that used the same storage for the other
 * two gives the same waypoints byte for byte as the first chain plan. */
static void test_arena_takes_turns(void **state)
{
    (void)state;
    static uwmp_waypoint_t before[UWMP_MAX_PLANES];
    load("tools/scenes/table1.problem");
    problem.request.deadline_us = 10000000;
    problem.request.settings.guide = UWMP_GUIDE_ON;
    problem.request.settings.posture_search = UWMP_SEARCH_CHAIN;
    uint32_t builds = planner.path.guide.builds;
    int64_t ranks = planner.posture.rank_calls;
    assert_int_equal(uwmp_planner_plan(&planner, &problem.request, NULL), UWMP_STATUS_OK);
    assert_int_equal(planner.path.guide.builds, builds + 1);
    assert_true(planner.posture.rank_calls == ranks); /* the chain search never ranks */
    const int32_t n = planner.traj.num_waypoints;
    memcpy(before, planner.traj.waypoint, (size_t)n * sizeof before[0]);

    problem.request.settings.posture_search = UWMP_SEARCH_GREEDY; /* as test_strategies */
    problem.request.settings.link_clearance_min_mm = 0.0;
    problem.request.settings.guide = UWMP_GUIDE_AUTO;
    assert_int_equal(uwmp_planner_plan(&planner, &problem.request, NULL), UWMP_STATUS_OK);
    assert_true(planner.posture.rank_calls > ranks);

    load("tools/scenes/table1.problem"); /* the same request again, chain */
    problem.request.deadline_us = 10000000;
    problem.request.settings.guide = UWMP_GUIDE_ON;
    assert_int_equal(uwmp_planner_plan(&planner, &problem.request, NULL), UWMP_STATUS_OK);
    assert_int_equal(planner.traj.num_waypoints, n);
    assert_memory_equal(before, planner.traj.waypoint, (size_t)n * sizeof before[0]);
}

/* A plan does not depend on what the arena held before it: every byte of
 * the shared storage set to a pattern, then a chain plan that stops at
 * once (no start posture: a box around the arm's base, guide on) and one
 * that succeeds
 * give what they give from a zeroed arena, fallbacks and search counters
 * included (the chain's root_fallbacks was once read before it was set). */
static void test_plan_ignores_arena_contents(void **state)
{
    (void)state;
    static char json_zero[2][1 << 16],
        json_poison[2][1 << 16]; /* status, counters, joint 1 of each waypoint */
    for (int poison = 0; poison < 2; poison++)
        for (int which = 0; which < 2; which++) {
            load("tools/scenes/table1.problem");
            problem.request.deadline_us = 10000000;
            problem.request.settings.guide = UWMP_GUIDE_ON;
            problem.request.settings.posture_search = UWMP_SEARCH_CHAIN;
            if (which == 0) { /* a box around the arm's base: the tip's cubes are free, no posture is */
                uwmp_box_t *b = &problem.scene.boxes[problem.scene.num_boxes++];
                for (int a = 0; a < 3; a++) {
                    b->min_mm[a] = -150.0;
                    b->max_mm[a] = 150.0;
                }
                uwmp_fault_t f;
                assert_int_equal(uwmp_planner_set_scene(&planner, &problem.scene, &f), UWMP_OK);
            }
            memset(&planner.chain, poison ? 0xa5 : 0, sizeof planner.chain);
            const uwmp_status_t st = uwmp_planner_plan(&planner, &problem.request, NULL);
            assert_int_equal(st, which == 0 ? UWMP_STATUS_START_BLOCKED : UWMP_STATUS_OK);
            if (which == 0)
                assert_int_equal(planner.traj.fallbacks, 0);
            char *out = poison ? json_poison[which] : json_zero[which];
            snprintf(out, sizeof json_zero[0], "%d %lld %lld %lld %lld %d", (int)st,
                     (long long)planner.traj.fallbacks, (long long)planner.traj.backtracks,
                     (long long)planner.traj.nodes_entered, (long long)planner.traj.nodes_scored,
                     planner.traj.num_waypoints);
            for (int32_t i = 0; i < planner.traj.num_waypoints; i++) {
                const size_t len = strlen(out);
                snprintf(out + len, sizeof json_zero[0] - len, " %.17g",
                         planner.traj.waypoint[i].joints_rad[0]);
            }
        }
    for (int which = 0; which < 2; which++)
        assert_string_equal(json_zero[which], json_poison[which]);
}

/* Obstacles far from everything the arm sweeps change nothing: Table I,
 * and Table I with its boxes moved, planned alone and again with 8, 9 and
 * 200 small boxes more than 300 mm from every point the arm passes (a
 * corner of the workspace, over a metre away), give the same waypoints
 * byte for byte, and no GA cut short by the deadline. Fails if any part of
 * the search depends on the number of domains or on far obstacles (as the
 * clearance bound's box shortcut did: more than 8 domains switched it off). */
static void test_far_obstacles_change_nothing(void **state)
{
    (void)state;
    static const int extra[] = {0, 8, 9, 200};
    static uwmp_waypoint_t first[UWMP_MAX_PLANES];
    for (int variant = 0; variant < 2; variant++) {
        int32_t first_n = -1;
        for (size_t e = 0; e < sizeof extra / sizeof extra[0]; e++) {
            load("tools/scenes/table1.problem");
            uwmp_scene_t *sc = &problem.scene;
            if (variant == 1) /* the boxes 40 mm lower: another scene of the same kind */
                for (int32_t b = 0; b < sc->num_boxes; b++) {
                    sc->boxes[b].min_mm[2] -= 40.0;
                    sc->boxes[b].max_mm[2] -= 40.0;
                }
            for (int k = 0; k < extra[e]; k++) {
                uwmp_box_t *b = &sc->boxes[sc->num_boxes++];
                const double x = -990.0 + 30.0 * (k % 10), y = 700.0 + 30.0 * ((k / 10) % 10),
                             z = 900.0 + 30.0 * (k / 100);
                b->min_mm[0] = x;
                b->min_mm[1] = y;
                b->min_mm[2] = z;
                b->max_mm[0] = x + 10.0;
                b->max_mm[1] = y + 10.0;
                b->max_mm[2] = z + 10.0;
            }
            uwmp_fault_t f;
            assert_int_equal(uwmp_planner_set_scene(&planner, sc, &f), UWMP_OK);
            assert_int_equal(planner.ws.num_domains, 2 + extra[e]);
            const uwmp_status_t st = uwmp_planner_plan(&planner, &problem.request, NULL);
            if (st != UWMP_STATUS_OK)
                fail_msg("variant %d, %d far boxes: %s: %s", variant, extra[e], uwmp_status_name(st),
                         planner.traj.message);
            assert_int_equal(planner.traj.planes_cut, 0);
            /* every arm point stays more than 300 mm from the far corner */
            for (int32_t i = 0; i < planner.traj.num_waypoints; i++)
                for (int p = 0; p < UWMP_ARM_POINTS; p++)
                    assert_true(planner.traj.waypoint[i].link_points_mm[p][0] > -990.0 + 300.0 + 300.0 ||
                                planner.traj.waypoint[i].link_points_mm[p][1] < 700.0 - 300.0 - 100.0);
            if (first_n < 0) {
                first_n = planner.traj.num_waypoints;
                memcpy(first, planner.traj.waypoint, sizeof first[0] * (size_t)first_n);
            } else {
                assert_int_equal(planner.traj.num_waypoints, first_n);
                if (memcmp(first, planner.traj.waypoint, sizeof first[0] * (size_t)first_n) != 0)
                    fail_msg("variant %d: %d far boxes changed the waypoints", variant, extra[e]);
            }
        }
    }
}

/* The same for generated scenes of every family (tests/support): far
 * boxes leave the waypoints byte for byte as they were. */
static void test_far_obstacles_families(void **state)
{
    (void)state;
    static uwmp_scene_t scene;
    static uwmp_request_t req;
    static uwmp_waypoint_t first[UWMP_MAX_PLANES];
    uwmp_fault_t f;
    assert_int_equal(uwmp_planner_init(&planner, NULL, &f), UWMP_OK);
    int planned = 0;
    for (int fam = 0; fam < 3; fam++)
        for (int32_t index = 0; index < 4; index++) {
            chk_gen_info_t info;
            if (!chk_generate(&planner, NULL, 4242, index, (chk_family_t)fam, 10.0, false, 50000, &scene,
                              &req, NULL, &info))
                continue;
            const int32_t boxes = scene.num_boxes;
            int32_t n = -1;
            for (int extra = 0; extra <= 9; extra += 9) {
                scene.num_boxes = boxes;
                for (int k = 0; k < extra; k++) { /* a corner of the workspace, far from the arm */
                    uwmp_box_t *b = &scene.boxes[scene.num_boxes++];
                    const double lo[3] = {scene.bounds_min_mm[0] + 10.0 + 30.0 * k,
                                          scene.bounds_max_mm[1] - 40.0, scene.bounds_max_mm[2] - 40.0};
                    for (int a = 0; a < 3; a++) {
                        b->min_mm[a] = lo[a];
                        b->max_mm[a] = lo[a] + 10.0;
                    }
                }
                assert_int_equal(uwmp_planner_set_scene(&planner, &scene, &f), UWMP_OK);
                if (uwmp_planner_plan(&planner, &req, NULL) != UWMP_STATUS_OK)
                    break;
                if (n < 0) {
                    n = planner.traj.num_waypoints;
                    memcpy(first, planner.traj.waypoint, sizeof first[0] * (size_t)n);
                    continue;
                }
                planned++;
                assert_int_equal(planner.traj.num_waypoints, n);
                if (memcmp(first, planner.traj.waypoint, sizeof first[0] * (size_t)n) != 0)
                    fail_msg("%s scene %d: far boxes changed the waypoints", chk_family_name[fam],
                             index);
            }
        }
    print_message("far obstacles: %d generated scenes compared\n", planned);
    assert_true(planned >= 8);
}

/* With no dead end, the chain search's first chain is exactly the paper's
 * greedy choice (chain.h): Table I without its boxes and with the exact
 * per-plane minimum of F (both strategies then see the same cubes), planned
 * by both, gives the same postures. Fails if the search orders successors
 * by anything but E (g1 scaled as in eq. 4, g2, g3, the limit term). */
static void test_chain_first_is_the_greedy_choice(void **state)
{
    (void)state;
    load("tools/scenes/table1.problem");
    problem.scene.num_boxes = 0;
    uwmp_fault_t f;
    assert_int_equal(uwmp_planner_set_scene(&planner, &problem.scene, &f), UWMP_OK);
    problem.request.settings.path_mode = UWMP_PATH_EXACT;
    problem.request.deadline_us = 10000000;
    static uwmp_waypoint_t chain[UWMP_MAX_PLANES];
    problem.request.settings.posture_search = UWMP_SEARCH_CHAIN;
    assert_int_equal(uwmp_planner_plan(&planner, &problem.request, NULL), UWMP_STATUS_OK);
    const int32_t n = planner.traj.num_waypoints;
    assert_int_equal(planner.traj.fallbacks, 0);
    memcpy(chain, planner.traj.waypoint, sizeof chain[0] * (size_t)n);
    problem.request.settings.posture_search = UWMP_SEARCH_GREEDY;
    assert_int_equal(uwmp_planner_plan(&planner, &problem.request, NULL), UWMP_STATUS_OK);
    assert_int_equal(planner.traj.num_waypoints, n);
    for (int32_t i = 0; i < n; i++) {
        assert_memory_equal(chain[i].cube, planner.traj.waypoint[i].cube, sizeof chain[i].cube);
        for (int j = 0; j < UWMP_MAX_JOINTS; j++)
            if (fabs(chain[i].joints_rad[j] - planner.traj.waypoint[i].joints_rad[j]) > 1e-9)
                fail_msg("waypoint %d joint %d: chain %.12f, greedy %.12f", i, j, chain[i].joints_rad[j],
                         planner.traj.waypoint[i].joints_rad[j]);
    }
}

static void test_deterministic(void **state)
{
    (void)state;
    load("tools/scenes/table1.problem");
    problem.request.deadline_us = 10000000;
    assert_int_equal(uwmp_planner_plan(&planner, &problem.request, NULL), UWMP_STATUS_OK);
    first = planner.traj;
    assert_int_equal(uwmp_planner_plan(&planner, &problem.request, NULL), UWMP_STATUS_OK);
    assert_int_equal(first.num_waypoints, planner.traj.num_waypoints);
    assert_memory_equal(first.waypoint, planner.traj.waypoint,
                        (size_t)first.num_waypoints * sizeof first.waypoint[0]);
    assert_int_equal(first.fallbacks, planner.traj.fallbacks);
    assert_int_equal(first.ik_calls, planner.traj.ik_calls);
}

/* A cube 40 mm above the straight path at plane -45: the tool link (70 mm
 * up from the tip, radius 40 mm) meets it at the straight-line cube and
 * its neighbours, though the tip itself keeps clear; alpha2 = 0 so that
 * the GA does not steer around it. The plane's best cube has no posture. */
static void test_fallback_to_next_best_cube(void **state)
{
    (void)state;
    load_text("uwmp-problem 1\ncube_mm 10\nbounds_mm -1000 -1000 -200 1000 1000 1200\n"
              "start_cube 40 -30 50\ngoal_cube 40 -60 50\nalpha 1 0 1\nclearance_min_mm 30\n"
              "cube 40 -45 54\ndeadline_ms 10000\nmax_fallbacks 256\n");
    const uwmp_status_t st = uwmp_planner_plan(&planner, &problem.request, NULL);
    if (st != UWMP_STATUS_OK)
        fail_msg("%s: %s", uwmp_status_name(st), planner.traj.message);
    assert_true(planner.traj.fallbacks >= 1);
    const uwmp_waypoint_t *w = &planner.traj.waypoint[15]; /* plane -45 */
    assert_int_equal(w->cube[1], -45);
    assert_false(w->cube[0] == 40 && w->cube[2] == 50);
    check_trajectory(&planner.traj);
}

static void test_failure_statuses(void **state)
{
    (void)state;
    /* Outside the arm's reach. */
    load_text("uwmp-problem 1\nbounds_mm -1000 -1000 -200 1000 1000 1200\n"
              "start_mm 995 -995 -150\ngoal_mm 405 -295 605\n");
    assert_int_equal(uwmp_planner_plan(&planner, &problem.request, NULL), UWMP_STATUS_UNREACHABLE);
    assert_true(strlen(planner.traj.message) > 0);
    assert_int_equal(planner.traj.num_waypoints, 0);
    /* start_joints that do not put the tip at the start. */
    load_text("uwmp-problem 1\nbounds_mm -1000 -1000 -200 1000 1000 1200\n"
              "start_cube 40 -30 60\ngoal_cube 25 -80 15\nstart_joints 0 0 0 0 0 0 0\n");
    assert_int_equal(uwmp_planner_plan(&planner, &problem.request, NULL), UWMP_STATUS_BAD_REQUEST);
    assert_non_null(strstr(planner.traj.message, "start_joints"));
    /* No scene. */
    uwmp_fault_t f;
    assert_int_equal(uwmp_planner_init(&planner, NULL, &f), UWMP_OK);
    assert_int_equal(uwmp_planner_plan(&planner, &problem.request, NULL), UWMP_STATUS_STALE_SCENE);
}

/* The start posture given as start_joints is kept as waypoint 0. */
static void test_start_joints_are_kept(void **state)
{
    (void)state;
    load("tools/scenes/table1.problem");
    problem.request.deadline_us = 10000000;
    assert_int_equal(uwmp_planner_plan(&planner, &problem.request, NULL), UWMP_STATUS_OK);
    double q[7];
    memcpy(q, planner.traj.waypoint[0].joints_rad, sizeof q);
    problem.request.has_start_joints = true;
    memcpy(problem.request.start_joints, q, sizeof q);
    assert_int_equal(uwmp_planner_plan(&planner, &problem.request, NULL), UWMP_STATUS_OK);
    assert_memory_equal(planner.traj.waypoint[0].joints_rad, q, sizeof q);
    assert_int_equal(planner.traj.start_retries, 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_table1_end_to_end),
        cmocka_unit_test(test_strategies),
        cmocka_unit_test(test_arena_takes_turns),
        cmocka_unit_test(test_plan_ignores_arena_contents),
        cmocka_unit_test(test_deterministic),
        cmocka_unit_test(test_far_obstacles_change_nothing),
        cmocka_unit_test(test_chain_first_is_the_greedy_choice),
        cmocka_unit_test(test_far_obstacles_families),
        cmocka_unit_test(test_fallback_to_next_best_cube),
        cmocka_unit_test(test_failure_statuses),
        cmocka_unit_test(test_start_joints_are_kept),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
