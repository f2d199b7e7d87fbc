/* Planner invariants as properties over many generated scenes (issue 17,
 * part 1), checked by tests/support/check_plan.c: FK and exact
 * segment-to-box distances over the scene's own obstacle cubes, never the
 * planner's collision code.
 *
 * Scenes: UWMP_PROP_SCENES (default 210) from a deterministic generator,
 * the families of tools/gen_scenes.py (sparse, clutter, wall) with 1-4
 * boxes near the start-goal line, and random requests: start and goal at
 * cube centres within reach, the tool pointing down (rpy 0 pi 0), random
 * seeds, theta3_samples 12..72, max_joint_step_rad 0.35..0.8,
 * link_clearance_min_mm 0, 5 or 10. Each scene is solvable: its request
 * planned OK without obstacles first (the reference), and every box keeps
 * at least 30 mm from every link capsule of the reference at every
 * waypoint and along every motion (the test checks that claim too). Every
 * third round of the three families is "tight": its boxes keep only 12 mm
 * from the reference, and half of its sparse/clutter boxes are put right
 * against a reference link (3-13 mm beyond those 12 mm), so that plans
 * come near them and the link margin is put to the test; the 90 % bar applies to the 30 mm scenes, both kinds
 * are checked alike.
 *
 * The clock is a fake one (1 us per read, a 10 s budget), so a run is the
 * same on every machine. UWMP_PROP_SEED changes the scenes;
 * UWMP_PROP_ONLY=i plans scene i alone (to debug a failure).
 *
 * What makes it fail (each named in the report it prints):
 *   - an OK trajectory breaking any property of check_plan.h: a joint step
 *     g1 over max_joint_step_rad, a joint outside its limits, a link capsule
 *     nearer an obstacle cube than link_clearance_min_mm at a waypoint
 *     (exact) or along the joint-space motion (sampled every 0.5 mm of
 *     point motion, 0.5 mm slack), a reported clearance_mm more than 0.1 mm
 *     off the exact one (below the 200 mm field range), a tip off the start,
 *     goal or cube centres, a tip-path segment nearer than clearance_min_mm,
 *     more fallbacks than max_fallbacks per attempt, a waypoint count that
 *     is not one per plane;
 *   - the same request planned twice giving different waypoint bytes;
 *   - fewer than 90 % of the scenes planning OK;
 *   - a status that blames the scene (START_BLOCKED, GOAL_BLOCKED,
 *     UNREACHABLE) or BAD_REQUEST / INTERNAL on a scene the reference solves;
 *   - the generator's own claim (the reference clears the boxes) failing;
 *   - the checker missing faults planted into a valid trajectory. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "support/check_plan.h"
#include "support/uwmp_test.h"
#include "uwmp/planner.h"
#include "uwmp/problem_io.h"

#define GEN_MARGIN_MM 30.0   /* the brief's solvable scenes */
#define TIGHT_MARGIN_MM 12.0 /* every third family round: boxes nearer, so the 10 mm margin is tested */
#define FAKE_STEP_NS 1000    /* 1 us per clock read */
#define FAKE_DEADLINE_US 10000000 /* 10 s of fake time: 10 million reads */

static uwmp_planner_t planner;
static uwmp_scene_t scene;
static uwmp_request_t request;
static uwmp_trajectory_t reference, first;
static chk_obstacles_t obs;
static chk_report_t report, ref_report;
static uwmp_problem_t problem;

static long env_long(const char *name, long dflt)
{
    const char *v = getenv(name);
    return v && *v ? strtol(v, NULL, 10) : dflt;
}

static void copy_traj(uwmp_trajectory_t *dst, const uwmp_trajectory_t *src)
{
    memcpy(dst, src, offsetof(uwmp_trajectory_t, waypoint));
    memcpy(dst->waypoint, src->waypoint, (size_t)src->num_waypoints * sizeof src->waypoint[0]);
}

/* The checker finds faults planted into a valid plan (Table I): the
 * properties test is only as good as this. Fails if any planted fault goes
 * unreported. */
static void test_checker_catches_planted_faults(void **state)
{
    (void)state;
    uwmp_parse_error_t err;
    if (uwmp_problem_load("tools/scenes/table1.problem", &problem, &err) != 0)
        fail_msg("%s:%ld: %s", err.file, err.line, err.message);
    uwmp_fault_t f;
    assert_int_equal(uwmp_planner_init(&planner, NULL, &f), UWMP_OK);
    assert_int_equal(uwmp_planner_set_scene(&planner, &problem.scene, &f), UWMP_OK);
    problem.request.deadline_us = 10000000;
    problem.request.settings.link_clearance_min_mm = 0.0; /* the planted faults are judged from 0 */
    const uwmp_status_t st = uwmp_planner_plan(&planner, &problem.request, NULL);
    if (st != UWMP_STATUS_OK)
        fail_msg("table1: %s: %s", uwmp_status_name(st), planner.traj.message);
    copy_traj(&first, &planner.traj);
    assert_true(chk_obstacles(&problem.scene, &obs));
    /* the scene as the checker reads it: 2 boxes, 48 cubes (the file says so) */
    assert_int_equal(obs.n, 2);
    assert_int_equal(chk_obstacle_cubes(&obs), 48);
    chk_model_t m;
    chk_model_init(&m, &planner.arm, &problem.scene, &obs);
    chk_options_t opt;
    chk_options_default(&opt);
    opt.check_reported = false; /* judged in the properties test, not here */

    chk_report_t r;
    chk_report_init(&r);
    const int64_t clean = chk_trajectory(&m, &opt, &problem.request, &first, "table1", &r);
    if (clean) {
        chk_report_print(&r, stderr);
        fail_msg("the unmodified Table I plan has %lld violations", (long long)clean);
    }
    const int32_t mid = first.num_waypoints / 2;

    /* 1. a joint step too large (and the joints then no longer FK's tip) */
    copy_traj(&planner.traj, &first);
    planner.traj.waypoint[mid].joints_rad[0] += 0.6;
    chk_report_init(&r);
    chk_trajectory(&m, &opt, &problem.request, &planner.traj, "step", &r);
    assert_true(r.violations[CHK_STEP] >= 1);
    assert_true(r.violations[CHK_CENTRES] >= 1);

    /* 2. a joint outside its limit */
    copy_traj(&planner.traj, &first);
    planner.traj.waypoint[mid].joints_rad[1] = planner.arm.upper_rad[1] + 1e-6;
    chk_report_init(&r);
    chk_trajectory(&m, &opt, &problem.request, &planner.traj, "limit", &r);
    assert_true(r.violations[CHK_LIMITS] >= 1);

    /* 3. an obstacle cube on the elbow at a waypoint */
    static uwmp_scene_t s2;
    memcpy(&s2, &problem.scene, sizeof s2);
    static chk_obstacles_t o2;
    const double *elbow = first.waypoint[mid].link_points_mm[2];
    s2.cubes[s2.num_cubes][0] = (int32_t)floor(elbow[0] / 10);
    s2.cubes[s2.num_cubes][1] = (int32_t)floor(elbow[1] / 10);
    s2.cubes[s2.num_cubes][2] = (int32_t)floor(elbow[2] / 10);
    s2.num_cubes++;
    assert_true(chk_obstacles(&s2, &o2));
    chk_model_t m2;
    chk_model_init(&m2, &planner.arm, &s2, &o2);
    chk_report_init(&r);
    chk_trajectory(&m2, &opt, &problem.request, &first, "elbow", &r);
    assert_true(r.violations[CHK_WAYPOINT_CLEAR] >= 1);
    assert_int_equal(r.violations[CHK_ORACLE], 0);

    /* 4. an obstacle only between two waypoints: a cube at the elbow of the
     * posture half way through the largest motion, and not at its ends. */
    int32_t best = 1;
    double most = 0;
    for (int32_t i = 1; i < first.num_waypoints; i++) {
        const double b = chk_motion_bound_mm(&m, first.waypoint[i - 1].joints_rad,
                                             first.waypoint[i].joints_rad);
        if (b > most) {
            most = b;
            best = i;
        }
    }
    double q[7], pts[UWMP_ARM_POINTS][3];
    for (int j = 0; j < 7; j++)
        q[j] = 0.5 * (first.waypoint[best - 1].joints_rad[j] + first.waypoint[best].joints_rad[j]);
    chk_points(&m, q, pts);
    memcpy(&s2, &problem.scene, sizeof s2);
    /* a point 0.1 mm inside the forearm capsule's surface, beside the
     * middle of the forearm: the motion passes through it */
    s2.num_cubes = 0;
    s2.num_boxes = 0;
    double mp[3];
    for (int k = 0; k < 3; k++)
        mp[k] = 0.5 * (pts[2][k] + pts[3][k]);
    uwmp_box_t *b = &s2.boxes[s2.num_boxes++];
    for (int k = 0; k < 3; k++) {
        b->min_mm[k] = mp[k] - 0.01;
        b->max_mm[k] = mp[k] + 0.01;
    }
    assert_true(chk_obstacles(&s2, &o2));
    chk_model_init(&m2, &planner.arm, &s2, &o2);
    const double c0 = chk_arm_clearance(&m2, first.waypoint[best - 1].joints_rad, false, NULL);
    const double c1 = chk_arm_clearance(&m2, first.waypoint[best].joints_rad, false, NULL);
    if (c0 > 0 && c1 > 0) { /* the ends clear: only the motion can find it */
        chk_report_init(&r);
        chk_trajectory(&m2, &opt, &problem.request, &first, "motion", &r);
        assert_true(r.violations[CHK_MOTION_CLEAR] >= 1);
    }

    /* 5. a tip off its cube centre, and off the goal */
    copy_traj(&planner.traj, &first);
    planner.traj.waypoint[mid].cube[0] += 1;
    planner.traj.waypoint[first.num_waypoints - 1].tip_mm[2] += 2;
    chk_report_init(&r);
    chk_trajectory(&m, &opt, &problem.request, &planner.traj, "tip", &r);
    assert_true(r.violations[CHK_CENTRES] >= 2);
    problem.request.goal_mm[0] += 1.5;
    chk_report_init(&r);
    chk_trajectory(&m, &opt, &problem.request, &first, "goal", &r);
    assert_true(r.violations[CHK_ENDS] >= 1);
    problem.request.goal_mm[0] -= 1.5;

    /* 6. a reported clearance 0.2 mm off */
    copy_traj(&planner.traj, &first);
    opt.check_reported = true;
    chk_report_init(&r);
    chk_trajectory(&m, &opt, &problem.request, &planner.traj, "reported", &r);
    const int64_t before = r.violations[CHK_REPORTED];
    planner.traj.waypoint[mid].clearance_mm = chk_arm_clearance(&m, first.waypoint[mid].joints_rad,
                                                                false, NULL) +
                                              0.2;
    chk_report_init(&r);
    chk_trajectory(&m, &opt, &problem.request, &planner.traj, "reported", &r);
    assert_true(r.violations[CHK_REPORTED] >= 1);
    (void)before;
    opt.check_reported = false;

    /* 7. a missing waypoint, a tip segment through the obstacles, too many fallbacks */
    copy_traj(&planner.traj, &first);
    planner.traj.num_waypoints--;
    planner.traj.fallbacks = problem.request.settings.max_fallbacks * 2 *
                                 (planner.traj.start_retries + 1) +
                             1;
    chk_report_init(&r);
    chk_trajectory(&m, &opt, &problem.request, &planner.traj, "count", &r);
    assert_true(r.violations[CHK_COUNT] >= 1);
    assert_true(r.violations[CHK_FALLBACKS] >= 1);
    problem.request.settings.clearance_min_mm = 1000.0;
    chk_report_init(&r);
    chk_trajectory(&m, &opt, &problem.request, &first, "tip path", &r);
    assert_true(r.violations[CHK_TIP_PATH] >= 1);
}

/* Table I (tools/scenes/table1.problem: its boxes sit on the straight
 * start-goal line, so the arm must pass near them) at link margins 0, 5 and
 * 10 mm and three seeds, through the same checker. Fails on any property
 * violation of an OK plan, or if Table I does not plan OK at margin 0 (it
 * always has). At 10 mm the margin is tight here: the drag term k3 pulls
 * the arm toward the boxes (README: 0.6 mm least clearance before the
 * margin existed). */
static void test_properties_table1(void **state)
{
    (void)state;
    uwmp_parse_error_t err;
    if (uwmp_problem_load("tools/scenes/table1.problem", &problem, &err) != 0)
        fail_msg("%s:%ld: %s", err.file, err.line, err.message);
    uwmp_fault_t f;
    assert_int_equal(uwmp_planner_init(&planner, NULL, &f), UWMP_OK);
    assert_int_equal(uwmp_planner_set_scene(&planner, &problem.scene, &f), UWMP_OK);
    assert_true(chk_obstacles(&problem.scene, &obs));
    chk_model_t m;
    chk_model_init(&m, &planner.arm, &problem.scene, &obs);
    chk_options_t opt;
    chk_options_default(&opt);
    chk_report_t r;
    chk_report_init(&r);
    static const double margins[3] = {0.0, 5.0, 10.0};
    int ok = 0, ok_at_0 = 0;
    char statuses[256] = "";
    for (int k = 0; k < 3; k++)
        for (uint64_t seed = 1; seed <= 3; seed++) {
            uwmp_request_t rq = problem.request;
            rq.deadline_us = 10000000;
            rq.seed = seed;
            rq.settings.link_clearance_min_mm = margins[k];
            const uwmp_status_t st = uwmp_planner_plan(&planner, &rq, NULL);
            char tag[64];
            snprintf(tag, sizeof tag, "table1 margin %.0f seed %d", margins[k], (int)seed);
            snprintf(statuses + strlen(statuses), sizeof statuses - strlen(statuses), " %.0f/%d:%s",
                     margins[k], (int)seed, uwmp_status_name(st));
            if (st != UWMP_STATUS_OK)
                continue;
            ok++;
            ok_at_0 += k == 0;
            copy_traj(&first, &planner.traj);
            chk_trajectory(&m, &opt, &rq, &first, tag, &r);
        }
    printf("properties: Table I (margin/seed:status)%s\n", statuses);
    chk_report_print(&r, stdout);
    fflush(stdout);
    assert_int_equal(ok_at_0, 3);
    if (chk_report_total(&r))
        fail_msg("%lld property violations in Table I plans (listed above)",
                 (long long)chk_report_total(&r));
}

static void test_properties_over_generated_scenes(void **state)
{
    (void)state;
    const long count = env_long("UWMP_PROP_SCENES", 210);
    const uint64_t seed = (uint64_t)env_long("UWMP_PROP_SEED", 17);
    const long only = env_long("UWMP_PROP_ONLY", -1);
    uwmp_fault_t f;
    assert_int_equal(uwmp_planner_init(&planner, NULL, &f), UWMP_OK);
    chk_fake_clock_t fake;
    uwmp_clock_t clock;
    chk_fake_clock(&fake, &clock, FAKE_STEP_NS, 0, 0);
    chk_options_t opt, ref_opt;
    chk_options_default(&opt);
    ref_opt = opt;
    ref_opt.check_reported = false; /* the reference was planned in the empty scene */
    ref_opt.per_cube = false;
    chk_report_init(&report);
    chk_report_init(&ref_report);

    int64_t status_count[UWMP_STATUS_COUNT_] = {0}, tight_n[2] = {0}, tight_ok[2] = {0};
    int64_t family_ok[3] = {0}, family_n[3] = {0}, not_generated = 0, nondeterministic = 0;
    int64_t blamed = 0, fallbacks_over_literal = 0, tries = 0, boxes = 0, margin_n[3] = {0};
    char blamed_msg[300] = "", nondet_msg[200] = "";
    const int64_t t0 = chk_real_ns();
    int64_t plan_ns = 0, check_ns = 0;
    for (long i = 0; i < count; i++) {
        if (only >= 0 && i != only)
            continue;
        const chk_family_t fam = (chk_family_t)(i % 3);
        const int tight = (i / 3) % 3 == 2;
        const double gen_margin = tight ? TIGHT_MARGIN_MM : GEN_MARGIN_MM;
        chk_gen_info_t info;
        if (!chk_generate(&planner, &clock, seed, (int32_t)i, fam, gen_margin, tight, FAKE_DEADLINE_US,
                          &scene, &request, &reference, &info)) {
            not_generated++;
            continue;
        }
        tries += info.reference_tries;
        boxes += scene.num_boxes;
        margin_n[(int)(request.settings.link_clearance_min_mm / 5.0 + 0.5)]++;
        char tag[64];
        snprintf(tag, sizeof tag, "scene %ld (%s%s)", i, chk_family_name[fam], tight ? ", tight" : "");
        assert_true(chk_obstacles(&scene, &obs));
        chk_model_t m;
        chk_model_init(&m, &planner.arm, &scene, &obs);
        /* the generator's claim: the reference solves the scene */
        chk_trajectory(&m, &ref_opt, &request, &reference, tag, &ref_report);
        if (info.reference_clearance_mm < gen_margin)
            fail_msg("%s: the reference keeps only %.3f mm from the boxes", tag,
                     info.reference_clearance_mm);

        assert_int_equal(uwmp_planner_set_scene(&planner, &scene, &f), UWMP_OK);
        int64_t a = chk_real_ns();
        const uwmp_status_t st = uwmp_planner_plan(&planner, &request, &clock);
        plan_ns += chk_real_ns() - a;
        status_count[st]++;
        family_n[fam]++;
        tight_n[tight]++;
        tight_ok[tight] += st == UWMP_STATUS_OK;
        if (only >= 0)
            printf("%s: %s %s (%d boxes, theta3 %d, step %.3f, margin %.0f, %d waypoints, fallbacks "
                   "%d)\n",
                   tag, uwmp_status_name(st), planner.traj.message, (int)scene.num_boxes,
                   (int)request.settings.theta3_samples, request.settings.max_joint_step_rad,
                   request.settings.link_clearance_min_mm, (int)planner.traj.num_waypoints,
                   (int)planner.traj.fallbacks);
        if (st == UWMP_STATUS_START_BLOCKED || st == UWMP_STATUS_GOAL_BLOCKED ||
            st == UWMP_STATUS_UNREACHABLE || st == UWMP_STATUS_BAD_REQUEST ||
            st == UWMP_STATUS_INTERNAL) {
            if (!blamed++)
                snprintf(blamed_msg, sizeof blamed_msg, "%s: %s: %s", tag, uwmp_status_name(st),
                         planner.traj.message);
        }
        if (st != UWMP_STATUS_OK)
            continue;
        family_ok[fam]++;
        copy_traj(&first, &planner.traj);
        fallbacks_over_literal += first.fallbacks > request.settings.max_fallbacks;
        /* determinism: the same request once more */
        a = chk_real_ns();
        const uwmp_status_t st2 = uwmp_planner_plan(&planner, &request, &clock);
        plan_ns += chk_real_ns() - a;
        if (st2 != st || planner.traj.num_waypoints != first.num_waypoints ||
            memcmp(planner.traj.waypoint, first.waypoint,
                   (size_t)first.num_waypoints * sizeof first.waypoint[0])) {
            if (!nondeterministic++)
                snprintf(nondet_msg, sizeof nondet_msg,
                         "%s: second plan %s with %d waypoints (first %d)", tag, uwmp_status_name(st2),
                         (int)planner.traj.num_waypoints, (int)first.num_waypoints);
        }
        a = chk_real_ns();
        chk_trajectory(&m, &opt, &request, &first, tag, &report);
        check_ns += chk_real_ns() - a;
    }
    const double secs = (double)(chk_real_ns() - t0) * 1e-9;
    int64_t planned = 0;
    for (int s = 0; s < UWMP_STATUS_COUNT_; s++)
        planned += status_count[s];
    printf("properties: %lld of %lld scenes OK (%.1f %%; sparse %lld/%lld, clutter %lld/%lld, wall "
           "%lld/%lld)",
           (long long)status_count[UWMP_STATUS_OK], (long long)planned,
           planned ? 100.0 * (double)status_count[UWMP_STATUS_OK] / (double)planned : 0.0,
           (long long)family_ok[0], (long long)family_n[0], (long long)family_ok[1],
           (long long)family_n[1], (long long)family_ok[2], (long long)family_n[2]);
    printf("; 30 mm scenes %lld/%lld OK, 12 mm scenes %lld/%lld; not OK:", (long long)tight_ok[0],
           (long long)tight_n[0], (long long)tight_ok[1], (long long)tight_n[1]);
    int64_t not_ok = 0;
    for (int s = 1; s < UWMP_STATUS_COUNT_; s++)
        if (status_count[s]) {
            printf(" %s %lld", uwmp_status_name((uwmp_status_t)s), (long long)status_count[s]);
            not_ok += status_count[s];
        }
    printf(
        "%s; %lld not generated; %.1f boxes a scene, %.2f requests drawn a scene; margins 0/5/10 mm: "
        "%lld/%lld/%lld; "
        "%.1f s (planning %.1f s, checking %.1f s)\n",
        not_ok ? "" : " none", (long long)not_generated, planned ? (double)boxes / (double)planned : 0.0,
        planned ? (double)tries / (double)planned : 0.0, (long long)margin_n[0], (long long)margin_n[1],
        (long long)margin_n[2], secs, (double)plan_ns * 1e-9, (double)check_ns * 1e-9);
    printf("properties: OK trajectories:\n");
    chk_report_print(&report, stdout);
    printf("properties: %lld OK plans had more fallbacks than max_fallbacks itself (allowed: it is per "
           "attempt)\n",
           (long long)fallbacks_over_literal);
    printf("properties: the references in their final scenes (the generator's claim):\n");
    chk_report_print(&ref_report, stdout);
    fflush(stdout);

    if (chk_report_total(&ref_report))
        fail_msg("the generator's references break their own scenes (%lld violations)",
                 (long long)chk_report_total(&ref_report));
    if (nondeterministic)
        fail_msg("%lld requests planned twice gave different waypoints; first: %s",
                 (long long)nondeterministic, nondet_msg);
    if (blamed)
        fail_msg("%lld solvable scenes got a status that blames the scene or the request; first: %s",
                 (long long)blamed, blamed_msg);
    if (chk_report_total(&report))
        fail_msg("%lld property violations in OK trajectories (listed above)",
                 (long long)chk_report_total(&report));
    if (only < 0) {
        assert_true(planned >= count * 9 / 10); /* the generator itself must work */
        if (tight_ok[0] * 10 < tight_n[0] * 9)
            fail_msg("only %lld of %lld solvable (30 mm) scenes planned OK (< 90 %%)",
                     (long long)tight_ok[0], (long long)tight_n[0]);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_checker_catches_planted_faults),
        cmocka_unit_test(test_properties_table1),
        cmocka_unit_test(test_properties_over_generated_scenes),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
