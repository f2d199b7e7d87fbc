/* The scene: what the vehicle controller knows about the workspace (the
 * content of scene_t in ../shared/docs/protocol.md and of a problem file's
 * scene keys). Units: mm, rad, m/s, kg/m^3. Frames: everything in W. */
#ifndef UWMP_SCENE_H
#define UWMP_SCENE_H

#include <stdint.h>

#include "uwmp/config.h"
#include "uwmp/error.h"

#define UWMP_DEFAULT_CUBE_MM 10.0         /* the paper's cube edge */
#define UWMP_DEFAULT_FLUID_DENSITY 1025.0 /* kg/m^3, sea water */
#define UWMP_MIN_CUBE_MM 0.1              /* below this a cube is degenerate */
#define UWMP_MAX_COORD_MM 1.0e7           /* |any position| (10 km) */

/* An axis-aligned obstacle box in W, mm. It marks every cube whose interior
 * it overlaps; touching a face marks nothing (problem-format.md). */
typedef struct {
    double min_mm[3];
    double max_mm[3];
} uwmp_box_t;

typedef struct {
    double cube_mm;          /* cube edge, mm */
    double bounds_min_mm[3]; /* the workspace box cut into cubes, W, mm */
    double bounds_max_mm[3];
    double base_pose[6];   /* B in W: x y z mm, roll pitch yaw rad (URDF) */
    double current_mps[3]; /* water current in W, m/s */
    double fluid_density;  /* kg/m^3 */
    int32_t num_boxes;
    uwmp_box_t boxes[UWMP_MAX_SCENE_BOXES];
    int32_t num_cubes;
    int32_t cubes[UWMP_MAX_SCENE_CUBES][3]; /* explicit obstacle cubes, indices */
} uwmp_scene_t;

/* An empty scene with the documented defaults; bounds are zero (unset). */
void uwmp_scene_default(uwmp_scene_t *scene);

/* Index range of the grid: cube i spans [i*c, (i+1)*c) mm and the grid holds
 * every cube whose interior overlaps the bounds box. lo/hi inclusive.
 * Fails with UWMP_ERR_CAPACITY when an axis exceeds UWMP_MAX_GRID_AXIS. */
uwmp_err_t uwmp_scene_grid_range(const uwmp_scene_t *scene, int32_t lo[3], int32_t hi[3]);

/* The one validation of a scene that every entry point calls (problem file,
 * LCM bridge, workspace build). On failure, fault names the field and, for
 * boxes and cubes, the entry index. */
uwmp_err_t uwmp_scene_validate(const uwmp_scene_t *scene, uwmp_fault_t *fault);

#endif /* UWMP_SCENE_H */
