#include <math.h>
#include <string.h>

#include "fault.h"
#include "uwmp/scene.h"

static const char *const axis_name = "xyz";

void uwmp_scene_default(uwmp_scene_t *scene)
{
    scene->cube_mm = UWMP_DEFAULT_CUBE_MM;
    for (int a = 0; a < 3; a++) {
        scene->bounds_min_mm[a] = 0.0;
        scene->bounds_max_mm[a] = 0.0;
        scene->current_mps[a] = 0.0;
    }
    for (int i = 0; i < 6; i++)
        scene->base_pose[i] = 0.0;
    scene->fluid_density = UWMP_DEFAULT_FLUID_DENSITY;
    scene->num_boxes = 0;
    scene->num_cubes = 0;
}

uwmp_err_t uwmp_scene_grid_range(const uwmp_scene_t *scene, int32_t lo[3], int32_t hi[3])
{
    const double c = scene->cube_mm;
    for (int a = 0; a < 3; a++) {
        /* Cubes whose interior (i*c, (i+1)*c) overlaps [min, max]. */
        const double first = floor(scene->bounds_min_mm[a] / c);
        const double last = ceil(scene->bounds_max_mm[a] / c) - 1.0;
        if (!(last - first + 1.0 <= UWMP_MAX_GRID_AXIS) || !(last >= first))
            return UWMP_ERR_CAPACITY;
        lo[a] = (int32_t)first;
        hi[a] = (int32_t)last;
    }
    return UWMP_OK;
}

static uwmp_err_t validate_frame(const uwmp_scene_t *s, uwmp_fault_t *fault)
{
    uwmp_err_t e;
    if ((e = uwmp_check_range(fault, "cube_mm", -1, s->cube_mm, UWMP_MIN_CUBE_MM, 1.0e5)))
        return e;
    if ((e = uwmp_check_finite(fault, "bounds_mm", -1, s->bounds_min_mm, 3)) ||
        (e = uwmp_check_finite(fault, "bounds_mm", -1, s->bounds_max_mm, 3)))
        return e;
    for (int a = 0; a < 3; a++) {
        if (fabs(s->bounds_min_mm[a]) > UWMP_MAX_COORD_MM ||
            fabs(s->bounds_max_mm[a]) > UWMP_MAX_COORD_MM)
            return uwmp_fault(fault, UWMP_ERR_RANGE, "bounds_mm", -1, "%c beyond +-%.0f mm",
                              axis_name[a], UWMP_MAX_COORD_MM);
        if (!(s->bounds_min_mm[a] < s->bounds_max_mm[a]))
            return uwmp_fault(fault, UWMP_ERR_EMPTY_BOX, "bounds_mm", -1,
                              "min %c (%.17g) must be below max %c (%.17g)", axis_name[a],
                              s->bounds_min_mm[a], axis_name[a], s->bounds_max_mm[a]);
    }
    int32_t lo[3], hi[3];
    if (uwmp_scene_grid_range(s, lo, hi) != UWMP_OK)
        return uwmp_fault(fault, UWMP_ERR_CAPACITY, "cube_mm", -1,
                          "bounds / cube_mm exceeds %d cubes on an axis (UWMP_MAX_GRID_AXIS)",
                          UWMP_MAX_GRID_AXIS);
    if ((e = uwmp_check_finite(fault, "base_pose", -1, s->base_pose, 6)) ||
        (e = uwmp_check_finite(fault, "current_mps", -1, s->current_mps, 3)))
        return e;
    for (int a = 0; a < 3; a++)
        if (fabs(s->base_pose[a]) > UWMP_MAX_COORD_MM)
            return uwmp_fault(fault, UWMP_ERR_RANGE, "base_pose", -1, "%c beyond +-%.0f mm",
                              axis_name[a], UWMP_MAX_COORD_MM);
    static const char *const angle_name[3] = {"roll", "pitch", "yaw"};
    for (int a = 0; a < 3; a++) /* as start_rpy / goal_rpy: within +-4 pi */
        if (fabs(s->base_pose[3 + a]) > 4.0 * 3.14159265358979323846)
            return uwmp_fault(fault, UWMP_ERR_RANGE, "base_pose", -1,
                              "%s %.17g rad is outside [-4 pi, 4 pi]", angle_name[a],
                              s->base_pose[3 + a]);
    for (int a = 0; a < 3; a++)
        if (fabs(s->current_mps[a]) > 100.0)
            return uwmp_fault(fault, UWMP_ERR_RANGE, "current_mps", -1,
                              "%c = %.17g m/s, expected |v| <= 100", axis_name[a], s->current_mps[a]);
    return uwmp_check_range(fault, "fluid_density", -1, s->fluid_density, 1.0, 1.0e4);
}

static uwmp_err_t validate_boxes(const uwmp_scene_t *s, uwmp_fault_t *fault)
{
    if (s->num_boxes < 0 || s->num_boxes > UWMP_MAX_SCENE_BOXES)
        return uwmp_fault(fault, UWMP_ERR_CAPACITY, "box_mm", -1,
                          "%ld boxes, capacity is %d (UWMP_MAX_SCENE_BOXES)", (long)s->num_boxes,
                          UWMP_MAX_SCENE_BOXES);
    for (int32_t i = 0; i < s->num_boxes; i++) {
        const uwmp_box_t *b = &s->boxes[i];
        uwmp_err_t e;
        if ((e = uwmp_check_finite(fault, "box_mm", i, b->min_mm, 3)) ||
            (e = uwmp_check_finite(fault, "box_mm", i, b->max_mm, 3)))
            return e;
        for (int a = 0; a < 3; a++) {
            if (fabs(b->min_mm[a]) > UWMP_MAX_COORD_MM || fabs(b->max_mm[a]) > UWMP_MAX_COORD_MM)
                return uwmp_fault(fault, UWMP_ERR_RANGE, "box_mm", i, "%c beyond +-%.0f mm",
                                  axis_name[a], UWMP_MAX_COORD_MM);
            if (b->min_mm[a] > b->max_mm[a])
                return uwmp_fault(fault, UWMP_ERR_EMPTY_BOX, "box_mm", i,
                                  "min %c (%.17g) > max %c (%.17g)", axis_name[a], b->min_mm[a],
                                  axis_name[a], b->max_mm[a]);
        }
    }
    return UWMP_OK;
}

static uwmp_err_t validate_cubes(const uwmp_scene_t *s, uwmp_fault_t *fault)
{
    if (s->num_cubes < 0 || s->num_cubes > UWMP_MAX_SCENE_CUBES)
        return uwmp_fault(fault, UWMP_ERR_CAPACITY, "cube", -1,
                          "%ld cubes, capacity is %ld (UWMP_MAX_SCENE_CUBES)", (long)s->num_cubes,
                          (long)UWMP_MAX_SCENE_CUBES);
    int32_t lo[3] = {0, 0, 0}, hi[3] = {0, 0, 0};
    uwmp_scene_grid_range(s, lo, hi); /* validate_frame checked it */
    for (int32_t i = 0; i < s->num_cubes; i++)
        for (int a = 0; a < 3; a++)
            if (s->cubes[i][a] < lo[a] || s->cubes[i][a] > hi[a])
                return uwmp_fault(fault, UWMP_ERR_OUTSIDE, "cube", i,
                                  "cube (%ld, %ld, %ld) is outside the bounds: %c index must be in "
                                  "%ld..%ld",
                                  (long)s->cubes[i][0], (long)s->cubes[i][1], (long)s->cubes[i][2],
                                  axis_name[a], (long)lo[a], (long)hi[a]);
    return UWMP_OK;
}

uwmp_err_t uwmp_scene_validate(const uwmp_scene_t *scene, uwmp_fault_t *fault)
{
    if (!scene)
        return uwmp_fault(fault, UWMP_ERR_BAD_ARG, "scene", -1, "no scene given");
    uwmp_err_t e;
    if ((e = validate_frame(scene, fault)) || (e = validate_boxes(scene, fault)) ||
        (e = validate_cubes(scene, fault)))
        return e;
    return UWMP_OK;
}
