/* IK with theta3 fixed: round trips, exactness, limits, branch tags, the
 * singular poses, errors, and the DLS solver as a cross-check. */
#include <math.h>
#include <stdint.h>
#include <string.h>

#include "support/uwmp_test.h"

#include "uwmp/arm.h"
#include "uwmp/ik.h"
#include "uwmp/rng.h"

#define PI 3.14159265358979323846
#define RECOVER_TOL_RAD 1e-9 /* the round-trip tolerance */
#define EXACT_TOL_MM 1e-9    /* the pose tolerance */
#define EXACT_TOL_RAD 1e-12  /* rotation of a reproduced pose */
#define DLS_MATCH_RAD 1e-7   /* a converged DLS answer vs the closed form */
#define ATAN2_TOL 1e-15
#define ROUND_TRIPS 20000

static uwmp_arm_t arm;

static int setup(void **state)
{
    (void)state;
    uwmp_arm_default_pa10(&arm);
    return 0;
}

static void random_q(uwmp_rng_t *rng, const uwmp_arm_t *a, double q[7])
{
    for (int i = 0; i < 7; i++)
        q[i] = a->lower_rad[i] + (a->upper_rad[i] - a->lower_rad[i]) * uwmp_rng_uniform(rng);
}

static double joint_distance(const double a[7], const double b[7])
{
    double d = 0.0;
    for (int i = 0; i < 7; i++)
        d = fmax(d, fabs(a[i] - b[i]));
    return d;
}

/* The closest solution to q (index), its distance in *dist. */
static int closest(const uwmp_ik_result_t *r, const double q[7], double *dist)
{
    int best = -1;
    *dist = INFINITY;
    for (int s = 0; s < r->count; s++) {
        const double d = joint_distance(r->solution[s].joints_rad, q);
        if (d < *dist)
            *dist = d, best = s;
    }
    return best;
}

/* Every solution: within limits, joint 3 as asked, the pose reproduced,
 * tagged as uwmp_ik_branch_of says, tags ascending. */
static void assert_solutions_exact(const uwmp_arm_t *a, const uwmp_pose_t *pose, double theta3,
                                   const uwmp_ik_result_t *r, int check_tags)
{
    for (int s = 0; s < r->count; s++) {
        const double *q = r->solution[s].joints_rad;
        assert_int_equal(uwmp_arm_first_outside_limits(a, q), -1);
        assert_double_equal(q[2], theta3, 0);
        uwmp_pose_t p;
        uwmp_arm_fk_tool(a, q, &p);
        double e_mm, e_rad;
        uwmp_pose_error(&p, pose, &e_mm, &e_rad);
        assert_double_equal(e_mm, 0.0, EXACT_TOL_MM);
        assert_double_equal(e_rad, 0.0, EXACT_TOL_RAD);
        if (check_tags)
            assert_int_equal(uwmp_ik_branch_of(a, q), r->solution[s].branch);
        if (s)
            assert_true(r->solution[s - 1].branch <= r->solution[s].branch);
        assert_true(r->solution[s].branch < UWMP_IK_NUM_BRANCHES);
    }
}

static void test_round_trip_random(void **state)
{
    (void)state;
    uwmp_rng_t rng;
    uwmp_rng_seed(&rng, 2024);
    int recovered = 0;
    for (int k = 0; k < ROUND_TRIPS; k++) {
        double q[7];
        random_q(&rng, &arm, q);
        uwmp_pose_t pose;
        uwmp_arm_fk_tool(&arm, q, &pose);
        uwmp_ik_result_t r;
        assert_int_equal(uwmp_ik_solve(&arm, &pose, q[2], NULL, &r), UWMP_OK);
        assert_true(r.count >= 1);
        assert_solutions_exact(&arm, &pose, q[2], &r, 1);
        double d;
        const int s = closest(&r, q, &d);
        if (d <= RECOVER_TOL_RAD) {
            recovered++;
            /* The original's own branch is the tag it comes back with. */
            assert_int_equal(r.solution[s].branch, uwmp_ik_branch_of(&arm, q));
        }
    }
    /* The target is >= 99.99 %; random vectors miss exact
     * singularities, so in practice every one comes back. */
    assert_true(recovered >= ROUND_TRIPS - ROUND_TRIPS / 10000);
}

static void test_all_eight_branches(void **state)
{
    (void)state;
    /* Limits of +-pi on every joint: one value per angle, so a generic pose
     * has exactly the eight branches, each once. */
    uwmp_arm_t wide = arm;
    for (int i = 0; i < 7; i++)
        wide.lower_rad[i] = -PI, wide.upper_rad[i] = PI;
    const double q[7] = {0.3, 0.4, 0.2, 0.9, 0.5, 0.7, 0.1};
    uwmp_pose_t pose;
    uwmp_arm_fk_tool(&wide, q, &pose);
    uwmp_ik_result_t r;
    assert_int_equal(uwmp_ik_solve(&wide, &pose, q[2], NULL, &r), UWMP_OK);
    assert_int_equal(r.count, 8);
    assert_int_equal(r.flags, 0);
    for (int s = 0; s < 8; s++)
        assert_int_equal(r.solution[s].branch, (uint32_t)s);
    assert_solutions_exact(&wide, &pose, q[2], &r, 1);
    /* Branch 0 is this q (theta4 > 0, theta6 > 0, wrist in front). */
    assert_int_equal(uwmp_ik_branch_of(&wide, q), 0);
    assert_true(joint_distance(r.solution[0].joints_rad, q) <= RECOVER_TOL_RAD);
    /* The wrist flip: theta5 + pi, -theta6, theta7 + pi. */
    const double *w = r.solution[UWMP_IK_BRANCH_WRIST].joints_rad;
    assert_double_equal(w[5], -q[5], RECOVER_TOL_RAD);
    assert_double_equal(w[4], q[4] - PI, RECOVER_TOL_RAD);
    assert_double_equal(w[6], q[6] - PI, RECOVER_TOL_RAD);
    /* The elbow flip negates theta4. */
    assert_double_equal(r.solution[UWMP_IK_BRANCH_ELBOW].joints_rad[3], -q[3], RECOVER_TOL_RAD);
    /* The eight are distinct joint vectors. */
    for (int a = 0; a < 8; a++)
        for (int b = a + 1; b < 8; b++)
            assert_true(joint_distance(r.solution[a].joints_rad, r.solution[b].joints_rad) > 1e-3);
}

static void test_branches_continuous_along_a_path(void **state)
{
    (void)state;
    /* Along a short joint-space path, each tag's solution moves a little
     * per step: posture selection can stay on a branch. */
    uwmp_arm_t wide = arm;
    for (int i = 0; i < 7; i++)
        wide.lower_rad[i] = -PI, wide.upper_rad[i] = PI;
    const double q0[7] = {0.3, 0.4, 0.2, 0.9, 0.5, 0.7, 0.1};
    const double dq[7] = {0.01, -0.008, 0.0, 0.006, 0.01, -0.004, 0.01};
    uwmp_ik_result_t prev, cur;
    for (int step = 0; step <= 50; step++) {
        double q[7];
        for (int i = 0; i < 7; i++)
            q[i] = q0[i] + step * dq[i];
        uwmp_pose_t pose;
        uwmp_arm_fk_tool(&wide, q, &pose);
        assert_int_equal(uwmp_ik_solve(&wide, &pose, q[2], NULL, &cur), UWMP_OK);
        assert_int_equal(cur.count, 8);
        if (step)
            for (int s = 0; s < 8; s++)
                assert_true(joint_distance(cur.solution[s].joints_rad, prev.solution[s].joints_rad) <
                            0.2);
        prev = cur;
    }
}

static void test_joint_limits_drop_solutions(void **state)
{
    (void)state;
    const double q[7] = {0.3, 0.4, 0.2, 0.9, 0.5, 0.7, 0.1};
    uwmp_pose_t pose;
    uwmp_arm_fk_tool(&arm, q, &pose);
    uwmp_ik_result_t all, few;
    assert_int_equal(uwmp_ik_solve(&arm, &pose, q[2], NULL, &all), UWMP_OK);
    /* Narrow joint 2 around this q's value: the other shoulder branch goes. */
    uwmp_arm_t narrow = arm;
    narrow.lower_rad[1] = 0.3, narrow.upper_rad[1] = 0.5;
    assert_int_equal(uwmp_ik_solve(&narrow, &pose, q[2], NULL, &few), UWMP_OK);
    assert_true(few.count >= 1);
    assert_true(few.count < all.count);
    assert_true(few.num_outside_limits > all.num_outside_limits);
    assert_solutions_exact(&narrow, &pose, q[2], &few, 1);
    for (int s = 0; s < few.count; s++)
        assert_true(few.solution[s].joints_rad[1] >= 0.3 && few.solution[s].joints_rad[1] <= 0.5);
    /* Turns: joint 5 at 200 deg has its twin at -160 deg, both within +-255. */
    const double qt[7] = {0.3, 0.4, 0.2, 0.9, 200.0 * PI / 180.0, 0.7, 0.1};
    uwmp_arm_fk_tool(&arm, qt, &pose);
    assert_int_equal(uwmp_ik_solve(&arm, &pose, qt[2], NULL, &all), UWMP_OK);
    int twins = 0;
    for (int s = 0; s < all.count; s++)
        if (all.solution[s].branch == 0)
            twins++;
    assert_int_equal(twins, 2);
    double d;
    closest(&all, qt, &d);
    assert_true(d <= RECOVER_TOL_RAD);
}

static void test_singular_wrist(void **state)
{
    (void)state;
    /* theta6 = 0: joints 5 and 7 align; only theta5 + theta7 is defined. */
    const double q[7] = {0.3, 0.4, 0.2, 0.9, 0.5, 0.0, 0.1};
    uwmp_pose_t pose;
    uwmp_arm_fk_tool(&arm, q, &pose);
    uwmp_ik_result_t r;
    assert_int_equal(uwmp_ik_solve(&arm, &pose, q[2], q, &r), UWMP_OK);
    assert_true(r.flags & UWMP_IK_SINGULAR_WRIST);
    assert_true(r.count >= 1);
    assert_solutions_exact(&arm, &pose, q[2], &r, 0);
    /* The shoulder/elbow pair with theta6 = 0 has one wrist solution
     * (merged, wrist bit 0); the other pairs have theta6 != 0 and both. */
    int singular = 0;
    for (int s = 0; s < r.count; s++) {
        if (fabs(sin(r.solution[s].joints_rad[5])) > 1e-9)
            continue;
        singular++;
        const uint32_t b = r.solution[s].branch;
        assert_false(b & UWMP_IK_BRANCH_WRIST);
        for (int t = 0; t < r.count; t++)
            assert_true(r.solution[t].branch != (b | UWMP_IK_BRANCH_WRIST));
    }
    assert_true(singular >= 1);
    /* With the hint, theta5 keeps the hint and the original comes back. */
    double d;
    closest(&r, q, &d);
    assert_true(d <= RECOVER_TOL_RAD);
    /* Another hint: theta5 follows it, theta7 absorbs the difference. */
    double hint[7] = {0};
    hint[4] = 1.0;
    assert_int_equal(uwmp_ik_solve(&arm, &pose, q[2], hint, &r), UWMP_OK);
    assert_solutions_exact(&arm, &pose, q[2], &r, 0);
    const int s = closest(&r, q, &d);
    assert_double_equal(r.solution[s].joints_rad[4], 1.0, RECOVER_TOL_RAD);
    assert_double_equal(r.solution[s].joints_rad[4] + r.solution[s].joints_rad[6], q[4] + q[6],
                        RECOVER_TOL_RAD);
}

static void test_singular_elbow_full_extension(void **state)
{
    (void)state;
    const double q[7] = {0.3, 0.4, 0.2, 0.0, 0.5, 0.7, 0.1};
    uwmp_pose_t pose;
    uwmp_arm_fk_tool(&arm, q, &pose);
    uwmp_ik_result_t r;
    assert_int_equal(uwmp_ik_solve(&arm, &pose, q[2], NULL, &r), UWMP_OK);
    assert_true(r.flags & UWMP_IK_SINGULAR_ELBOW);
    assert_solutions_exact(&arm, &pose, q[2], &r, 0);
    for (int s = 0; s < r.count; s++) {
        assert_false(r.solution[s].branch & UWMP_IK_BRANCH_ELBOW);
        assert_double_equal(r.solution[s].joints_rad[3], 0.0, 0); /* exactly 0 */
    }
    double d;
    closest(&r, q, &d);
    assert_true(d <= RECOVER_TOL_RAD);
    /* Just beyond full reach: no solution, and a flag. */
    uwmp_pose_t far = pose;
    const double wx = far.t_mm[0], wy = far.t_mm[1], wz = far.t_mm[2] - 317.0;
    const double n = sqrt(wx * wx + wy * wy + wz * wz);
    for (int i = 0; i < 3; i++)
        far.t_mm[i] += (i == 0 ? wx : i == 1 ? wy : wz) / n * 1e-3; /* 1 um further */
    assert_int_equal(uwmp_ik_solve(&arm, &far, q[2], NULL, &r), UWMP_OK);
    assert_int_equal(r.count, 0);
}

static void test_wrist_centre_on_shoulder_axis(void **state)
{
    (void)state;
    /* theta3 = 0 and theta4 chosen so the wrist centre comes back to the
     * axis of joint 1: 450 sin(a) + 480 sin(a + b) = 0. */
    const double a = 0.5, b = -a - asin(450.0 * sin(a) / 480.0);
    const double q[7] = {0.7, a, 0.0, b, 0.4, 0.9, -0.3};
    uwmp_fk_t fk;
    uwmp_arm_fk(&arm, q, NULL, &fk);
    assert_double_equal(hypot(fk.point_mm[3][0], fk.point_mm[3][1]), 0.0, 1e-10);
    uwmp_ik_result_t r;
    assert_int_equal(uwmp_ik_solve(&arm, &fk.frame[8], q[2], q, &r), UWMP_OK);
    assert_true(r.flags & UWMP_IK_SINGULAR_AXIS);
    assert_true(r.count >= 1);
    assert_solutions_exact(&arm, &fk.frame[8], q[2], &r, 0);
    double d;
    closest(&r, q, &d);
    assert_true(d <= RECOVER_TOL_RAD); /* theta1 = the hint */
    for (int s = 0; s < r.count; s++)
        assert_double_equal(r.solution[s].joints_rad[0], 0.7, RECOVER_TOL_RAD);
    /* No hint: theta1 = 0, and the pose is still reproduced. */
    assert_int_equal(uwmp_ik_solve(&arm, &fk.frame[8], q[2], NULL, &r), UWMP_OK);
    assert_true(r.count >= 1);
    assert_solutions_exact(&arm, &fk.frame[8], q[2], &r, 0);
    for (int s = 0; s < r.count; s++)
        assert_double_equal(r.solution[s].joints_rad[0], 0.0, RECOVER_TOL_RAD);
    /* With theta3 != 0 the upper arm and forearm leave a plane through the
     * axis: this wrist centre is out of reach of that theta3. */
    assert_int_equal(uwmp_ik_solve(&arm, &fk.frame[8], 0.5, NULL, &r), UWMP_OK);
    assert_int_equal(r.count, 0);
    assert_true(r.flags & UWMP_IK_THETA3_UNREACHABLE);
}

static void test_zero_pose_every_singularity(void **state)
{
    (void)state;
    const double q[7] = {0};
    uwmp_pose_t pose;
    uwmp_arm_fk_tool(&arm, q, &pose);
    uwmp_ik_result_t r;
    assert_int_equal(uwmp_ik_solve(&arm, &pose, 0.0, NULL, &r), UWMP_OK);
    assert_true(r.flags & UWMP_IK_SINGULAR_WRIST);
    assert_true(r.flags & UWMP_IK_SINGULAR_ELBOW);
    assert_true(r.flags & UWMP_IK_SINGULAR_AXIS);
    assert_int_equal(r.count, 1);
    assert_true(joint_distance(r.solution[0].joints_rad, q) <= RECOVER_TOL_RAD);
}

static void test_out_of_reach_and_errors(void **state)
{
    (void)state;
    uwmp_pose_t pose;
    uwmp_pose_identity(&pose);
    pose.t_mm[0] = 2000.0;
    uwmp_ik_result_t r;
    assert_int_equal(uwmp_ik_solve(&arm, &pose, 0.0, NULL, &r), UWMP_OK);
    assert_int_equal(r.count, 0);
    assert_true(r.flags & UWMP_IK_OUT_OF_REACH);

    assert_int_equal(uwmp_ik_solve(NULL, &pose, 0.0, NULL, &r), UWMP_ERR_BAD_ARG);
    assert_int_equal(uwmp_ik_solve(&arm, NULL, 0.0, NULL, &r), UWMP_ERR_BAD_ARG);
    assert_int_equal(uwmp_ik_solve(&arm, &pose, 0.0, NULL, NULL), UWMP_ERR_BAD_ARG);
    assert_int_equal(uwmp_ik_solve(&arm, &pose, NAN, NULL, &r), UWMP_ERR_NOT_FINITE);
    pose.t_mm[1] = INFINITY;
    assert_int_equal(uwmp_ik_solve(&arm, &pose, 0.0, NULL, &r), UWMP_ERR_NOT_FINITE);
    pose.t_mm[1] = 0.0;
    assert_int_equal(uwmp_ik_solve(&arm, &pose, arm.upper_rad[2] + 1e-9, NULL, &r), UWMP_ERR_RANGE);

    /* An arm that is not S-R-S has no closed form; the check names why. */
    uwmp_arm_t off = arm;
    off.dh[2].a_mm = 30.0;
    uwmp_fault_t fault;
    assert_int_equal(uwmp_ik_closed_form_check(&off, &fault), UWMP_ERR_RANGE);
    assert_string_equal(fault.field, "dh");
    assert_int_equal(fault.index, 2);
    assert_int_equal(uwmp_ik_solve(&off, &pose, 0.0, NULL, &r), UWMP_ERR_BAD_ARG);
    off = arm;
    off.dh[3].alpha_rad = -PI / 2;
    assert_int_equal(uwmp_ik_closed_form_check(&off, &fault), UWMP_ERR_RANGE);
    assert_int_equal(uwmp_ik_closed_form_check(&arm, &fault), UWMP_OK);
}

/* ---- the entries in parts: prepared pose, theta3 table, one branch, link points ---- */

static void assert_same_result(const uwmp_ik_result_t *a, const uwmp_ik_result_t *b)
{
    assert_int_equal(a->count, b->count);
    assert_int_equal(a->flags, b->flags);
    assert_int_equal(a->num_outside_limits, b->num_outside_limits);
    for (int s = 0; s < a->count; s++) {
        assert_int_equal(a->solution[s].branch, b->solution[s].branch);
        assert_memory_equal(a->solution[s].joints_rad, b->solution[s].joints_rad,
                            sizeof a->solution[s].joints_rad);
    }
}

/* For every branch, the one-branch entry gives exactly the all-branch
 * call's solutions of that tag, bit for bit and in order, and its elbow. */
static void assert_branches_match(const uwmp_arm_t *a, const uwmp_ik_pose_t *pose,
                                  const uwmp_ik_theta3_t *t3, const double *hint,
                                  const uwmp_ik_result_t *all)
{
    for (uint32_t b = 0; b < UWMP_IK_NUM_BRANCHES; b++) {
        uwmp_ik_result_t one;
        assert_int_equal(uwmp_ik_solve_branch(a, pose, t3, b, hint, &one), UWMP_OK);
        int k = 0;
        for (int s = 0; s < all->count; s++) {
            if (all->solution[s].branch != b)
                continue;
            assert_true(k < one.count);
            assert_int_equal(one.solution[k].branch, b);
            assert_memory_equal(one.solution[k].joints_rad, all->solution[s].joints_rad,
                                sizeof one.solution[k].joints_rad);
            k++;
        }
        assert_int_equal(one.count, k);
        assert_true((one.flags & ~all->flags) == 0); /* nothing the all-branch call did not meet */
        if (one.count)
            assert_memory_equal(one.elbow_mm[b & 3u], all->elbow_mm[b & 3u], sizeof one.elbow_mm[0]);
    }
}

static int truncated_seen;

/* uwmp_ik_solve == prepare + theta3 + solve_prepared, and each branch. */
static void assert_parts_match(const uwmp_arm_t *a, const uwmp_pose_t *pose, double theta3,
                               const double *hint)
{
    uwmp_ik_result_t whole, parts;
    const uwmp_err_t e = uwmp_ik_solve(a, pose, theta3, hint, &whole);
    uwmp_ik_pose_t pp;
    uwmp_ik_theta3_t t3;
    uwmp_ik_theta3(theta3, &t3);
    assert_int_equal(uwmp_ik_prepare(a, pose, &pp), UWMP_OK);
    assert_int_equal(uwmp_ik_solve_prepared(a, &pp, &t3, hint, &parts), e);
    if (e != UWMP_OK)
        return;
    assert_same_result(&whole, &parts);
    if (!(whole.flags & UWMP_IK_TRUNCATED)) /* a truncated call dropped some branches' solutions */
        assert_branches_match(a, &pp, &t3, hint, &whole);
    else
        truncated_seen++;
}

static void test_one_branch_equals_all_branch(void **state)
{
    (void)state;
    uwmp_rng_t rng;
    uwmp_rng_seed(&rng, 77);
    /* The PA-10; limits past pi each way on every joint (a second turn
     * for any of them); limits that reach past pi on one side only. */
    uwmp_arm_t arms[3] = {arm, arm, arm};
    for (int j = 0; j < 7; j++) {
        arms[1].lower_rad[j] = -1.05 * PI, arms[1].upper_rad[j] = 1.05 * PI;
        arms[2].lower_rad[j] = -200 * PI / 180, arms[2].upper_rad[j] = (j % 2 ? 100 : 250) * PI / 180;
    }
    for (int a = 0; a < 3; a++)
        for (int k = 0; k < 3000; k++) {
            double q[7];
            random_q(&rng, &arms[a], q);
            uwmp_pose_t pose;
            uwmp_arm_fk_tool(&arms[a], q, &pose);
            assert_parts_match(&arms[a], &pose, q[2], NULL);
            const double other = arms[a].lower_rad[2] +
                                 (arms[a].upper_rad[2] - arms[a].lower_rad[2]) * uwmp_rng_uniform(&rng);
            assert_parts_match(&arms[a], &pose, other, q); /* another theta3, a hint */
        }
    /* The singular poses: zero pose (wrist, elbow, axis), wrist flip, full extension. */
    const double special[3][7] = {{0},
                                  {0.3, -0.4, 0.5, 1.0, 0.7, 0.0, -0.2},
                                  {0.2, 0.5, 0.1, 0.0, 0.4, 0.8, 0.3}};
    for (int i = 0; i < 3; i++) {
        uwmp_pose_t pose;
        uwmp_arm_fk_tool(&arm, special[i], &pose);
        assert_parts_match(&arm, &pose, special[i][2], NULL);
        assert_parts_match(&arm, &pose, special[i][2], special[i]);
    }
    /* Out of reach: no solutions, the flag, from the pose part. */
    uwmp_pose_t far;
    uwmp_pose_identity(&far);
    far.t_mm[0] = 2000.0;
    assert_parts_match(&arm, &far, 0.0, NULL);
    assert_true(truncated_seen < 600); /* nearly all of the wide arm's 6000 calls were compared too */
}

static void test_theta3_table_equals_direct(void **state)
{
    (void)state;
    /* A table built once (theta3_k = lo + (k + 1/2)(hi - lo)/N, paper
     * eq. 2) gives the same solutions as computing each sine and cosine. */
    enum { N = 36 };
    uwmp_ik_theta3_t table[N];
    const double lo = arm.lower_rad[2], hi = arm.upper_rad[2];
    for (int k = 0; k < N; k++)
        uwmp_ik_theta3(lo + (k + 0.5) * (hi - lo) / N, &table[k]);
    uwmp_rng_t rng;
    uwmp_rng_seed(&rng, 5);
    for (int p = 0; p < 200; p++) {
        double q[7];
        random_q(&rng, &arm, q);
        uwmp_pose_t pose;
        uwmp_arm_fk_tool(&arm, q, &pose);
        uwmp_ik_pose_t pp;
        assert_int_equal(uwmp_ik_prepare(&arm, &pose, &pp), UWMP_OK);
        for (int k = 0; k < N; k++) {
            assert_double_equal(table[k].c, cos(table[k].rad), 0);
            assert_double_equal(table[k].s, sin(table[k].rad), 0);
            uwmp_ik_result_t direct, tabled;
            assert_int_equal(uwmp_ik_solve(&arm, &pose, lo + (k + 0.5) * (hi - lo) / N, q, &direct),
                             UWMP_OK);
            assert_int_equal(uwmp_ik_solve_prepared(&arm, &pp, &table[k], q, &tabled), UWMP_OK);
            assert_same_result(&direct, &tabled);
        }
    }
}

static void assert_points_match_fk(const uwmp_arm_t *a, const uwmp_pose_t *base_in_w, uwmp_rng_t *rng,
                                   int poses)
{
    int checked = 0;
    for (int p = 0; p < poses; p++) {
        double q[7];
        random_q(rng, a, q);
        uwmp_pose_t pose;
        uwmp_arm_fk_tool(a, q, &pose);
        uwmp_ik_pose_t pp;
        uwmp_ik_theta3_t t3;
        assert_int_equal(uwmp_ik_prepare(a, &pose, &pp), UWMP_OK);
        uwmp_ik_theta3(q[2], &t3);
        uwmp_ik_result_t r;
        assert_int_equal(uwmp_ik_solve_prepared(a, &pp, &t3, NULL, &r), UWMP_OK);
        for (int s = 0; s < r.count; s++) {
            double pts[UWMP_ARM_POINTS][3];
            uwmp_ik_link_points(a, &pp, &r, r.solution[s].branch, base_in_w, pts);
            uwmp_fk_t fk;
            uwmp_arm_fk(a, r.solution[s].joints_rad, base_in_w, &fk);
            for (int k = 0; k < UWMP_ARM_POINTS; k++)
                for (int i = 0; i < 3; i++)
                    assert_double_equal(pts[k][i], fk.point_mm[k][i], EXACT_TOL_MM);
            checked++;
        }
    }
    assert_true(checked >= poses); /* every pose has its own solution at least */
}

static void test_link_points_from_ik_equal_fk(void **state)
{
    (void)state;
    uwmp_rng_t rng;
    uwmp_rng_seed(&rng, 9);
    assert_points_match_fk(&arm, NULL, &rng, 2000); /* in B */
    uwmp_pose_t base;
    const double xyz[3] = {150.0, -320.0, 95.0}, rpy[3] = {0.3, PI - 0.2, -1.1};
    uwmp_pose_from_xyz_rpy(&base, xyz, rpy);
    assert_points_match_fk(&arm, &base, &rng, 2000); /* in W */
    /* A tool offset, a twist on the last joint, and link points at every
     * other kind of frame (2, 4, 6, 7 as well as the tool). */
    uwmp_arm_t other = arm;
    const double txyz[3] = {10.0, -20.0, 95.0}, trpy[3] = {0.2, -0.4, 0.9};
    uwmp_pose_from_xyz_rpy(&other.tool, txyz, trpy);
    other.dh[6].alpha_rad = 0.35;
    static const int frames[UWMP_ARM_POINTS] = {2, 4, 6, 7, 8};
    for (int k = 0; k < UWMP_ARM_POINTS; k++)
        other.point_frame[k] = frames[k];
    assert_int_equal(uwmp_arm_validate(&other, NULL), UWMP_OK);
    assert_points_match_fk(&other, &base, &rng, 2000);
}

static void test_parts_errors(void **state)
{
    (void)state;
    uwmp_pose_t pose;
    uwmp_pose_identity(&pose);
    pose.t_mm[2] = 900.0;
    uwmp_ik_pose_t pp;
    uwmp_ik_theta3_t t3;
    uwmp_ik_result_t r;
    uwmp_ik_theta3(0.1, &t3);
    assert_int_equal(uwmp_ik_prepare(NULL, &pose, &pp), UWMP_ERR_BAD_ARG);
    assert_int_equal(uwmp_ik_prepare(&arm, &pose, &pp), UWMP_OK);
    assert_int_equal(uwmp_ik_solve_branch(&arm, &pp, &t3, UWMP_IK_NUM_BRANCHES, NULL, &r),
                     UWMP_ERR_RANGE);
    assert_int_equal(uwmp_ik_solve_prepared(&arm, NULL, &t3, NULL, &r), UWMP_ERR_BAD_ARG);
    uwmp_ik_theta3(arm.upper_rad[2] + 1e-9, &t3);
    assert_int_equal(uwmp_ik_solve_prepared(&arm, &pp, &t3, NULL, &r), UWMP_ERR_RANGE);
    assert_int_equal(uwmp_ik_solve_branch(&arm, &pp, &t3, 0, NULL, &r), UWMP_ERR_RANGE);
    uwmp_ik_theta3(NAN, &t3);
    assert_int_equal(uwmp_ik_solve_prepared(&arm, &pp, &t3, NULL, &r), UWMP_ERR_NOT_FINITE);
    pose.r[4] = NAN;
    assert_int_equal(uwmp_ik_prepare(&arm, &pose, &pp), UWMP_ERR_NOT_FINITE);
    pose.r[4] = 1.0;
    pose.t_mm[0] = -INFINITY;
    assert_int_equal(uwmp_ik_prepare(&arm, &pose, &pp), UWMP_ERR_NOT_FINITE);
    uwmp_arm_t off = arm;
    off.dh[2].a_mm = 30.0;
    pose.t_mm[0] = 0.0;
    assert_int_equal(uwmp_ik_prepare(&off, &pose, &pp), UWMP_ERR_BAD_ARG);
}

static void test_tool_offset_round_trip(void **state)
{
    (void)state;
    uwmp_arm_t tooled = arm;
    const double xyz[3] = {20, -10, 150}, rpy[3] = {0.3, -0.2, 0.5};
    uwmp_pose_from_xyz_rpy(&tooled.tool, xyz, rpy);
    tooled.dh[6].alpha_rad = 0.25; /* alpha7 is free too */
    uwmp_rng_t rng;
    uwmp_rng_seed(&rng, 77);
    for (int k = 0; k < 2000; k++) {
        double q[7];
        random_q(&rng, &tooled, q);
        uwmp_pose_t pose;
        uwmp_arm_fk_tool(&tooled, q, &pose);
        uwmp_ik_result_t r;
        assert_int_equal(uwmp_ik_solve(&tooled, &pose, q[2], NULL, &r), UWMP_OK);
        assert_solutions_exact(&tooled, &pose, q[2], &r, 1);
        double d;
        closest(&r, q, &d);
        assert_true(d <= RECOVER_TOL_RAD);
    }
}

static void test_dls_cross_checks_closed_form(void **state)
{
    (void)state;
    uwmp_dls_options_t opt;
    uwmp_dls_options_default(&opt, &arm);
    assert_int_equal(opt.fixed_joint, 2);
    uwmp_rng_t rng;
    uwmp_rng_seed(&rng, 31);
    int converged_far = 0;
    for (int k = 0; k < 200; k++) {
        double q[7], seed[7], out[7];
        random_q(&rng, &arm, q);
        uwmp_pose_t pose;
        uwmp_arm_fk_tool(&arm, q, &pose);
        uwmp_ik_result_t r;
        assert_int_equal(uwmp_ik_solve(&arm, &pose, q[2], NULL, &r), UWMP_OK);
        /* Near seed: DLS must land on the closed form's solution. */
        for (int i = 0; i < 7; i++)
            seed[i] = q[i] + (i == 2 ? 0.0 : 0.05 * (uwmp_rng_uniform(&rng) - 0.5));
        uwmp_dls_info_t info;
        assert_int_equal(uwmp_ik_dls(&arm, &pose, seed, &opt, out, &info), UWMP_OK);
        if (uwmp_arm_first_outside_limits(&arm, seed) < 0 || info.converged) {
            assert_true(info.converged);
            assert_true(info.err_mm <= opt.tol_mm);
            assert_double_equal(out[2], q[2], 0); /* held fixed */
            double d;
            closest(&r, out, &d);
            assert_true(d <= DLS_MATCH_RAD);
        }
        /* Far seed (zero, theta3 fixed): whatever DLS converges to within
         * the limits is one of the closed-form solutions. */
        double zero[7] = {0};
        zero[2] = q[2];
        assert_int_equal(uwmp_ik_dls(&arm, &pose, zero, &opt, out, &info), UWMP_OK);
        if (info.converged) {
            converged_far++;
            double d;
            closest(&r, out, &d);
            assert_true(d <= DLS_MATCH_RAD);
        }
    }
    assert_true(converged_far > 0);
}

static void test_dls_on_an_arm_without_closed_form(void **state)
{
    (void)state;
    uwmp_arm_t off = arm;
    off.dh[2].a_mm = 30.0; /* an elbow offset: not S-R-S any more */
    off.dh[4].a_mm = -15.0;
    uwmp_fault_t fault;
    assert_int_equal(uwmp_arm_validate(&off, &fault), UWMP_OK);
    uwmp_dls_options_t opt;
    uwmp_dls_options_default(&opt, &off);
    uwmp_rng_t rng;
    uwmp_rng_seed(&rng, 41);
    for (int k = 0; k < 50; k++) {
        double q[7], seed[7], out[7];
        random_q(&rng, &off, q);
        uwmp_pose_t pose;
        uwmp_arm_fk_tool(&off, q, &pose);
        for (int i = 0; i < 7; i++)
            seed[i] = q[i] + (i == 2 ? 0.0 : 0.1 * (uwmp_rng_uniform(&rng) - 0.5));
        for (int i = 0; i < 7; i++)
            seed[i] = fmin(fmax(seed[i], off.lower_rad[i]), off.upper_rad[i]);
        uwmp_dls_info_t info;
        assert_int_equal(uwmp_ik_dls(&off, &pose, seed, &opt, out, &info), UWMP_OK);
        assert_true(info.converged);
        assert_true(info.iterations <= opt.max_iterations);
        uwmp_pose_t p;
        uwmp_arm_fk_tool(&off, out, &p);
        double e_mm, e_rad;
        uwmp_pose_error(&p, &pose, &e_mm, &e_rad);
        assert_double_equal(e_mm, 0.0, EXACT_TOL_MM);
        assert_int_equal(uwmp_arm_first_outside_limits(&off, out), -1);
    }
    /* Unreachable: does not converge, stays bounded and within limits. */
    uwmp_pose_t far;
    uwmp_pose_identity(&far);
    far.t_mm[0] = 3000.0;
    double out[7], seed[7] = {0};
    uwmp_dls_info_t info;
    assert_int_equal(uwmp_ik_dls(&off, &far, seed, &opt, out, &info), UWMP_OK);
    assert_false(info.converged);
    assert_true(info.iterations <= opt.max_iterations);
    assert_int_equal(uwmp_arm_first_outside_limits(&off, out), -1);
    /* Bad options. */
    opt.fixed_joint = 9;
    assert_int_equal(uwmp_ik_dls(&off, &far, seed, &opt, out, &info), UWMP_ERR_RANGE);
}

static void test_fast_atan2_matches_libm(void **state)
{
    (void)state;
    uwmp_rng_t rng;
    uwmp_rng_seed(&rng, 99);
    double worst = 0.0;
    for (int k = 0; k < 1000000; k++) {
        const double scale = pow(10.0, 12.0 * uwmp_rng_uniform(&rng) - 6.0);
        const double x = (uwmp_rng_uniform(&rng) - 0.5) * scale;
        const double y = (uwmp_rng_uniform(&rng) - 0.5) * (k % 3 ? 1.0 : scale * scale);
        worst = fmax(worst, fabs(uwmp_ik_atan2(y, x) - atan2(y, x)));
    }
    assert_double_equal(worst, 0.0, ATAN2_TOL);
    /* The special cases go to libm, signs included. */
    assert_double_equal(uwmp_ik_atan2(0.0, 0.0), 0.0, 0);
    assert_double_equal(uwmp_ik_atan2(0.0, -1.0), PI, 0);
    assert_double_equal(uwmp_ik_atan2(1.0, 0.0), PI / 2, 0);
    assert_double_equal(uwmp_ik_atan2(-1.0, -1.0), -0.75 * PI, ATAN2_TOL);
    assert_double_equal(uwmp_ik_atan2(INFINITY, 1.0), PI / 2, 0);
    assert_true(isnan(uwmp_ik_atan2(NAN, 1.0)));
}

/* ---- bit-identity guard ----
 * A digest of every output of the closed form (the pose part, all
 * branches, each branch alone, link points) over random tool poses, theta3
 * values and hints, for the PA-10 and for a variant whose limits take the
 * general code. The inputs use no libm (poses from unit quaternions, theta3
 * as a unit vector), so the digest depends on this solver's arithmetic
 * alone: any change of any bit of any output changes it. IK_DIGEST is what
 * the solver before issue 13's second speed-up gave (860,000 calls compared
 * against a frozen copy as well); a deliberate change of the results must
 * say so and update it. */
#define IK_DIGEST_CALLS 40000
#define IK_DIGEST UINT64_C(0x6bb0e847e29518d4)

static uint64_t fnv(uint64_t h, const void *p, size_t n)
{
    const unsigned char *b = p;
    for (size_t i = 0; i < n; i++)
        h = (h ^ b[i]) * UINT64_C(0x100000001b3);
    return h;
}

static uint64_t digest_result(uint64_t h, uwmp_err_t err, const uwmp_ik_result_t *r)
{
    const int head[3] = {(int)err, r->count, r->num_outside_limits};
    h = fnv(h, head, sizeof head);
    h = fnv(h, &r->flags, sizeof r->flags);
    for (int s = 0; s < r->count; s++) {
        h = fnv(h, r->solution[s].joints_rad, 7 * sizeof(double));
        h = fnv(h, &r->solution[s].branch, sizeof r->solution[s].branch);
        h = fnv(h, r->elbow_mm[r->solution[s].branch & 3u], sizeof r->elbow_mm[0]);
    }
    return h;
}

static uint64_t digest_pose(uint64_t h, uwmp_err_t err, const uwmp_ik_pose_t *p)
{
    const int head[2] = {(int)err, p->num_elbow};
    h = fnv(h, head, sizeof head);
    h = fnv(h, &p->flags, sizeof p->flags);
    if (err != UWMP_OK)
        return h;
    h = fnv(h, p->rp, sizeof p->rp);
    h = fnv(h, p->w_mm, sizeof p->w_mm);
    h = fnv(h, p->flange_mm, sizeof p->flange_mm);
    if (p->num_elbow > 0) {
        const double v[5] = {p->c4, p->s4_abs, p->t4_rad, p->r2, p->r};
        h = fnv(h, v, sizeof v);
    }
    return h;
}

static double uniform_in(uwmp_rng_t *rng, double lo, double hi)
{
    return lo + (hi - lo) * uwmp_rng_uniform(rng);
}

/* A unit vector of dimension n (n <= 4) by rejection, with sqrt only. */
static void unit_vector(uwmp_rng_t *rng, int n, double v[4])
{
    for (int attempt = 0; attempt < 64; attempt++) {
        double n2 = 0.0;
        for (int i = 0; i < n; i++) {
            v[i] = uniform_in(rng, -1.0, 1.0);
            n2 += v[i] * v[i];
        }
        if (n2 > 1e-4 && n2 <= 1.0) {
            const double len = sqrt(n2);
            for (int i = 0; i < n; i++)
                v[i] /= len;
            return;
        }
    }
    v[0] = 1.0;
    for (int i = 1; i < n; i++)
        v[i] = 0.0;
}

static uint64_t ik_digest(const uwmp_arm_t *pa10, long calls)
{
    uwmp_arm_t general = *pa10; /* joint 5 within +-170 deg: the general code */
    general.lower_rad[4] = -170.0 * PI / 180.0, general.upper_rad[4] = 170.0 * PI / 180.0;
    const double d1 = pa10->dh[0].d_mm, d3 = pa10->dh[2].d_mm, d5 = pa10->dh[4].d_mm;
    const double d7 = pa10->dh[6].d_mm;
    uwmp_rng_t rng;
    uwmp_rng_seed(&rng, 13);
    uint64_t h = UINT64_C(0xcbf29ce484222325);
    for (long k = 0; k < calls; k++) {
        const uwmp_arm_t *a = k % 4 == 3 ? &general : pa10;
        double qu[4], dir[4], cs[4], hint[7];
        unit_vector(&rng, 4, qu);
        const double w = qu[0], x = qu[1], y = qu[2], z = qu[3];
        uwmp_pose_t pose = {{1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y),
                             2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x),
                             2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)},
                            {0, 0, 0}};
        /* The wrist centre mostly within reach, sometimes just beyond. */
        unit_vector(&rng, 3, dir);
        const double reach = uniform_in(&rng, fabs(d3 - d5) - 5.0, d3 + d5 + 5.0);
        for (int i = 0; i < 3; i++)
            pose.t_mm[i] = reach * dir[i] + (i == 2 ? d1 : 0.0) + d7 * pose.r[3 * i + 2];
        unit_vector(&rng, 2, cs);
        const uwmp_ik_theta3_t th = {uwmp_ik_atan2(cs[1], cs[0]), cs[0], cs[1]};
        for (int i = 0; i < 7; i++)
            hint[i] = uniform_in(&rng, -4.0, 4.0);
        const double *hp = k % 3 == 0 ? NULL : hint;

        uwmp_ik_pose_t pp;
        memset(&pp, 0, sizeof pp);
        const uwmp_err_t pe = uwmp_ik_prepare(a, &pose, &pp);
        h = digest_pose(h, pe, &pp);
        if (pe != UWMP_OK)
            continue;
        uwmp_ik_result_t res;
        h = digest_result(h, uwmp_ik_solve_prepared(a, &pp, &th, hp, &res), &res);
        if (res.count > 0) {
            double pts[UWMP_ARM_POINTS][3];
            uwmp_ik_link_points(a, &pp, &res, res.solution[k % res.count].branch, NULL, pts);
            h = fnv(h, pts, sizeof pts);
        }
        for (uint32_t b = (uint32_t)(k % 2); b < UWMP_IK_NUM_BRANCHES; b += 2) {
            uwmp_ik_result_t one;
            h = digest_result(h, uwmp_ik_solve_branch(a, &pp, &th, b, hp, &one), &one);
        }
    }
    return h;
}

static void test_outputs_bit_identical(void **state)
{
    (void)state;
    const uint64_t h = ik_digest(&arm, IK_DIGEST_CALLS);
    if (h != IK_DIGEST)
        print_error("IK digest 0x%016llx, expected 0x%016llx\n", (unsigned long long)h,
                    (unsigned long long)IK_DIGEST);
    assert_true(h == IK_DIGEST);
}

/* A pose prepared for one arm and solved with an arm of other limits
 * gives what the second arm's own preparation gives: the fast path checks
 * the limits it is solved with, not only those it was prepared with (a
 * PA-10 pose solved with a narrow joint 5 once kept solutions outside
 * joint 5's limits). */
static void test_prepared_pose_with_other_limits(void **state)
{
    (void)state;
    uwmp_arm_t narrow = arm;
    narrow.lower_rad[4] = -1.0, narrow.upper_rad[4] = 1.0;
    uwmp_rng_t rng;
    uwmp_rng_seed(&rng, 77);
    for (int p = 0; p < 2000; p++) {
        double q[7];
        random_q(&rng, &arm, q);
        uwmp_pose_t pose;
        uwmp_arm_fk_tool(&arm, q, &pose);
        uwmp_ik_pose_t pa10_pp, narrow_pp;
        assert_int_equal(uwmp_ik_prepare(&arm, &pose, &pa10_pp), UWMP_OK);
        assert_int_equal(uwmp_ik_prepare(&narrow, &pose, &narrow_pp), UWMP_OK);
        uwmp_ik_theta3_t t3;
        uwmp_ik_theta3(q[2], &t3);
        uwmp_ik_result_t mixed, own;
        assert_int_equal(uwmp_ik_solve_prepared(&narrow, &pa10_pp, &t3, NULL, &mixed), UWMP_OK);
        assert_int_equal(uwmp_ik_solve_prepared(&narrow, &narrow_pp, &t3, NULL, &own), UWMP_OK);
        assert_int_equal(mixed.count, own.count);
        for (int s = 0; s < own.count; s++) {
            assert_memory_equal(mixed.solution[s].joints_rad, own.solution[s].joints_rad,
                                sizeof own.solution[s].joints_rad);
            assert_true(own.solution[s].joints_rad[4] >= -1.0 && own.solution[s].joints_rad[4] <= 1.0);
        }
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup(test_prepared_pose_with_other_limits, setup),
        cmocka_unit_test_setup(test_round_trip_random, setup),
        cmocka_unit_test_setup(test_all_eight_branches, setup),
        cmocka_unit_test_setup(test_branches_continuous_along_a_path, setup),
        cmocka_unit_test_setup(test_joint_limits_drop_solutions, setup),
        cmocka_unit_test_setup(test_singular_wrist, setup),
        cmocka_unit_test_setup(test_singular_elbow_full_extension, setup),
        cmocka_unit_test_setup(test_wrist_centre_on_shoulder_axis, setup),
        cmocka_unit_test_setup(test_zero_pose_every_singularity, setup),
        cmocka_unit_test_setup(test_out_of_reach_and_errors, setup),
        cmocka_unit_test_setup(test_one_branch_equals_all_branch, setup),
        cmocka_unit_test_setup(test_theta3_table_equals_direct, setup),
        cmocka_unit_test_setup(test_link_points_from_ik_equal_fk, setup),
        cmocka_unit_test_setup(test_parts_errors, setup),
        cmocka_unit_test_setup(test_tool_offset_round_trip, setup),
        cmocka_unit_test_setup(test_dls_cross_checks_closed_form, setup),
        cmocka_unit_test_setup(test_dls_on_an_arm_without_closed_form, setup),
        cmocka_unit_test_setup(test_fast_atan2_matches_libm, setup),
        cmocka_unit_test_setup(test_outputs_bit_identical, setup),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
