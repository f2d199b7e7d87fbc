#include <math.h>
#include <stddef.h>

#include "fault.h"
#include "uwmp/request.h"

#define PI 3.14159265358979323846

void uwmp_ga_options_paper(uwmp_ga_options_t *ga)
{
    ga->elitism = false;
    ga->seed_near_fraction = 0.0;
    ga->refine = false;
    ga->stall_generations = 0;
    ga->rescue_scan = false;
}

void uwmp_ga_options_tuned(uwmp_ga_options_t *ga)
{
    ga->elitism = true;
    ga->seed_near_fraction = 0.25;
    ga->refine = true;
    ga->stall_generations = 5;
    ga->rescue_scan = true;
}

void uwmp_settings_default(uwmp_settings_t *s)
{
    s->population = UWMP_DEFAULT_POPULATION;
    s->generations = UWMP_DEFAULT_GENERATIONS;
    s->crossover_p = UWMP_DEFAULT_CROSSOVER_P;
    s->mutation_p = UWMP_DEFAULT_MUTATION_P;
    for (int i = 0; i < 3; i++) {
        s->alpha[i] = UWMP_DEFAULT_ALPHA;
        s->k[i] = UWMP_DEFAULT_K;
    }
    s->fitness_stop = UWMP_DEFAULT_FITNESS_STOP;
    s->theta3_samples = UWMP_DEFAULT_THETA3_SAMPLES;
    s->clearance_min_mm = UWMP_DEFAULT_CLEARANCE_MIN_MM;
    s->link_clearance_min_mm = UWMP_DEFAULT_LINK_CLEARANCE_MIN_MM;
    s->max_joint_step_rad = UWMP_DEFAULT_MAX_JOINT_STEP_RAD;
    s->sweep_axis = UWMP_SWEEP_Y;
    s->path_mode = UWMP_PATH_GA;
    uwmp_ga_options_tuned(&s->ga);
    s->max_backtracks = UWMP_DEFAULT_MAX_BACKTRACKS;
    s->guide = UWMP_GUIDE_AUTO;
    s->drag_model = UWMP_DRAG_PAPER;
    s->tip_speed_mps = UWMP_DEFAULT_TIP_SPEED_MPS;
    s->evaluation_max = 0.0;
    s->max_fallbacks = UWMP_DEFAULT_MAX_FALLBACKS;
    s->k_limit = UWMP_DEFAULT_K_LIMIT;
    s->posture_beam = UWMP_DEFAULT_POSTURE_BEAM;
    s->posture_search = UWMP_SEARCH_AUTO;
}

void uwmp_request_default(uwmp_request_t *r)
{
    for (int a = 0; a < 3; a++) {
        r->start_mm[a] = r->goal_mm[a] = 0.0;
        /* Tool pointing straight down: rpy (0, pi, 0). */
        r->start_rpy[a] = r->goal_rpy[a] = (a == 1) ? PI : 0.0;
    }
    r->has_start_joints = false;
    for (int j = 0; j < UWMP_MAX_JOINTS; j++)
        r->start_joints[j] = 0.0;
    r->seed = UWMP_DEFAULT_SEED;
    r->deadline_us = UWMP_DEFAULT_DEADLINE_US;
    uwmp_settings_default(&r->settings);
}

static uwmp_err_t check_count(uwmp_fault_t *fault, const char *field, int32_t v, int32_t lo,
                              int32_t hi, const char *capacity)
{
    if (v < lo || v > hi)
        return uwmp_fault(fault, v > hi ? UWMP_ERR_CAPACITY : UWMP_ERR_RANGE, field, -1,
                          "%ld is outside %ld..%ld%s%s", (long)v, (long)lo, (long)hi,
                          capacity ? " " : "", capacity ? capacity : "");
    return UWMP_OK;
}

static uwmp_err_t check_weights(uwmp_fault_t *fault, const char *field, const double w[3])
{
    for (int i = 0; i < 3; i++) {
        uwmp_err_t e = uwmp_check_range(fault, field, -1, w[i], 0.0, 1.0e9);
        if (e)
            return e;
    }
    return UWMP_OK;
}

uwmp_err_t uwmp_settings_validate(const uwmp_settings_t *s, uwmp_fault_t *fault)
{
    uwmp_err_t e;
    if ((e = check_count(fault, "population", s->population, 2, UWMP_MAX_POPULATION,
                         "(UWMP_MAX_POPULATION)")) ||
        (e = check_count(fault, "generations", s->generations, 1, UWMP_MAX_GENERATIONS,
                         "(UWMP_MAX_GENERATIONS)")) ||
        (e = uwmp_check_range(fault, "crossover_p", -1, s->crossover_p, 0.0, 1.0)) ||
        (e = uwmp_check_range(fault, "mutation_p", -1, s->mutation_p, 0.0, 1.0)) ||
        (e = check_weights(fault, "alpha", s->alpha)) ||
        (e = uwmp_check_range(fault, "fitness_stop", -1, s->fitness_stop, 0.0, 1.0e9)) ||
        (e = check_count(fault, "theta3_samples", s->theta3_samples, 1, UWMP_MAX_THETA3_SAMPLES,
                         "(UWMP_MAX_THETA3_SAMPLES)")) ||
        (e = check_weights(fault, "k", s->k)) ||
        (e = uwmp_check_range(fault, "clearance_min_mm", -1, s->clearance_min_mm, 0.0, 1.0e4)) ||
        (e = uwmp_check_range(fault, "link_clearance_min_mm", -1, s->link_clearance_min_mm, 0.0,
                              UWMP_MAX_LINK_CLEARANCE_MM)))
        return e;
    if (!isfinite(s->max_joint_step_rad) || !(s->max_joint_step_rad > 0.0) ||
        s->max_joint_step_rad > 2.0 * PI)
        return uwmp_fault(fault, isfinite(s->max_joint_step_rad) ? UWMP_ERR_RANGE : UWMP_ERR_NOT_FINITE,
                          "max_joint_step_rad", -1, "%.17g, expected a value in (0, 2*pi]",
                          s->max_joint_step_rad);
    if ((unsigned)s->sweep_axis > UWMP_SWEEP_AUTO)
        return uwmp_fault(fault, UWMP_ERR_RANGE, "sweep_axis", -1, "expected x, y, z or auto");
    if ((unsigned)s->path_mode > UWMP_PATH_EXACT)
        return uwmp_fault(fault, UWMP_ERR_RANGE, "path_mode", -1, "expected ga or exact");
    if ((e = uwmp_check_range(fault, "ga_seed_near", -1, s->ga.seed_near_fraction, 0.0, 1.0)) ||
        (e = check_count(fault, "ga_stall", s->ga.stall_generations, 0, UWMP_MAX_GENERATIONS,
                         "(UWMP_MAX_GENERATIONS)")) ||
        (e = check_count(fault, "max_backtracks", s->max_backtracks, 0, UWMP_MAX_BACKTRACKS_LIMIT, NULL)) ||
        (e = check_count(fault, "max_fallbacks", s->max_fallbacks, 0, UWMP_MAX_BACKTRACKS_LIMIT, NULL)) ||
        (e = uwmp_check_range(fault, "tip_speed_mps", -1, s->tip_speed_mps, 1e-4, 10.0)) ||
        (e = uwmp_check_range(fault, "evaluation_max", -1, s->evaluation_max, 0.0, 1e9)) ||
        (e = uwmp_check_range(fault, "k_limit", -1, s->k_limit, 0.0, 1e9)) ||
        (e = check_count(fault, "posture_beam", s->posture_beam, 1, UWMP_MAX_POSTURE_BEAM,
                         "(UWMP_MAX_POSTURE_BEAM)")))
        return e;
    if ((unsigned)s->posture_search > UWMP_SEARCH_AUTO)
        return uwmp_fault(fault, UWMP_ERR_RANGE, "posture_search", -1, "expected greedy, chain or auto");
    if ((unsigned)s->guide > UWMP_GUIDE_AUTO)
        return uwmp_fault(fault, UWMP_ERR_RANGE, "guide", -1, "expected off, on or auto");
    if ((unsigned)s->drag_model > UWMP_DRAG_MOMENT)
        return uwmp_fault(fault, UWMP_ERR_RANGE, "drag_model", -1, "expected paper, morison or moment");
    return UWMP_OK;
}

static uwmp_err_t check_inside(uwmp_fault_t *fault, const char *field, const double p[3],
                               const uwmp_scene_t *scene)
{
    uwmp_err_t e = uwmp_check_finite(fault, field, -1, p, 3);
    if (e)
        return e;
    for (int a = 0; a < 3; a++)
        if (p[a] < scene->bounds_min_mm[a] || p[a] > scene->bounds_max_mm[a])
            return uwmp_fault(fault, UWMP_ERR_OUTSIDE, field, -1,
                              "(%.17g, %.17g, %.17g) mm is outside bounds_mm on %c", p[0], p[1],
                              p[2], "xyz"[a]);
    return UWMP_OK;
}

static uwmp_err_t check_angles(uwmp_fault_t *fault, const char *field, const double *v, int n)
{
    for (int i = 0; i < n; i++) {
        uwmp_err_t e = uwmp_check_range(fault, field, -1, v[i], -4.0 * PI, 4.0 * PI);
        if (e)
            return e;
    }
    return UWMP_OK;
}

uwmp_err_t uwmp_request_validate(const uwmp_request_t *r, const uwmp_scene_t *scene,
                                 uwmp_fault_t *fault)
{
    if (!r || !scene)
        return uwmp_fault(fault, UWMP_ERR_BAD_ARG, "request", -1, "no request or scene given");
    uwmp_err_t e;
    if ((e = check_inside(fault, "start", r->start_mm, scene)) ||
        (e = check_inside(fault, "goal", r->goal_mm, scene)) ||
        (e = check_angles(fault, "start_rpy", r->start_rpy, 3)) ||
        (e = check_angles(fault, "goal_rpy", r->goal_rpy, 3)))
        return e;
    if (r->has_start_joints && (e = check_angles(fault, "start_joints", r->start_joints, UWMP_MAX_JOINTS)))
        return e;
    if (r->deadline_us <= 0 || r->deadline_us > UWMP_MAX_DEADLINE_US)
        return uwmp_fault(fault, UWMP_ERR_RANGE, "deadline_ms", -1,
                          "%.3f ms, expected a value in (0, %d]", (double)r->deadline_us / 1000.0,
                          UWMP_MAX_DEADLINE_US / 1000);
    return uwmp_settings_validate(&r->settings, fault);
}
