/* Capacities of every fixed-size array in uwmp, in one place.
 *
 * Each one may be overridden at build time, e.g.
 *   make CPPFLAGS=-DUWMP_MAX_FIELD_CELLS=16777216
 * and the assertions at the end keep the combination consistent. Nothing in
 * the core is sized by anything else, so sizeof(the planner) is known at
 * compile time (see `uwmp-bench footprint`, later issues). */
#ifndef UWMP_CONFIG_H
#define UWMP_CONFIG_H

#include <limits.h>
#include <stdint.h>

/* Cubes per axis of the whole workspace grid (bounds_mm / cube_mm). */
#ifndef UWMP_MAX_GRID_AXIS
#define UWMP_MAX_GRID_AXIS 4096
#endif

/* Cubes per axis of the distance-field box: the box that holds every
 * obstacle cube, grown by the field range on each side (see workspace.h). */
#ifndef UWMP_MAX_FIELD_AXIS
#define UWMP_MAX_FIELD_AXIS 512
#endif

/* Cells of the distance-field box (its x*y*z). 2^23 = 8,388,608. */
#ifndef UWMP_MAX_FIELD_CELLS
#define UWMP_MAX_FIELD_CELLS (1L << 23)
#endif

/* Obstacle cubes after boxes are expanded (explicit cubes + box cubes). */
#ifndef UWMP_MAX_OBSTACLE_CUBES
#define UWMP_MAX_OBSTACLE_CUBES (1L << 18)
#endif

/* Obstacle domains (26-connected components of obstacle cubes). */
#ifndef UWMP_MAX_DOMAINS
#define UWMP_MAX_DOMAINS 4096
#endif

/* Entries of a scene: `box_mm` lines and explicit `cube` lines. */
#ifndef UWMP_MAX_SCENE_BOXES
#define UWMP_MAX_SCENE_BOXES 1024
#endif
#ifndef UWMP_MAX_SCENE_CUBES
#define UWMP_MAX_SCENE_CUBES (1L << 17)
#endif

/* Joints of the manipulator (the paper's arm has 7). */
#ifndef UWMP_MAX_JOINTS
#define UWMP_MAX_JOINTS 7
#endif

/* Planner settings bounded by capacities (GA population, generations,
 * theta3 samples per waypoint). */
#ifndef UWMP_MAX_POPULATION
#define UWMP_MAX_POPULATION 1024
#endif
#ifndef UWMP_MAX_GENERATIONS
#define UWMP_MAX_GENERATIONS 100000
#endif
#ifndef UWMP_MAX_THETA3_SAMPLES
#define UWMP_MAX_THETA3_SAMPLES 720
#endif

/* Ranked alternatives kept per plane: the best cube and the next-best
 * distinct feasible cubes (the paper's "second fitness value", §4). */
#ifndef UWMP_MAX_ALTERNATIVES
#define UWMP_MAX_ALTERNATIVES 8
#endif

/* Planes of one tip path (one per cube along the sweep axis). */
#ifndef UWMP_MAX_PLANES
#define UWMP_MAX_PLANES UWMP_MAX_GRID_AXIS
#endif

/* Longest line of a problem file, in bytes, newline excluded. */
#ifndef UWMP_MAX_LINE
#define UWMP_MAX_LINE 512
#endif

_Static_assert(UWMP_MAX_FIELD_AXIS >= 256, "the brief asks for at least 256 cubes per axis");
_Static_assert(UWMP_MAX_FIELD_CELLS >= 8000000L, "the brief asks for at least 8 million cells");
_Static_assert(UWMP_MAX_GRID_AXIS >= UWMP_MAX_FIELD_AXIS, "the field box lies inside the grid");
_Static_assert(UWMP_MAX_FIELD_CELLS <= INT32_MAX, "field cell indices are int32");
/* Squared distances are stored in quarter-cube units (see edt.h): the
 * largest is 3 * (2 * axis)^2, which must fit below the 'far' sentinel. */
_Static_assert(3LL * (2LL * UWMP_MAX_FIELD_AXIS) * (2LL * UWMP_MAX_FIELD_AXIS) < (1LL << 30),
               "field axis too large for uint32 squared distances");
_Static_assert((long long)UWMP_MAX_GRID_AXIS *UWMP_MAX_GRID_AXIS *UWMP_MAX_GRID_AXIS <= INT64_MAX / 4,
               "grid cell ids are int64");
_Static_assert(UWMP_MAX_DOMAINS < 65535, "domain labels are uint16, 0 meaning free");
_Static_assert(UWMP_MAX_OBSTACLE_CUBES <= UWMP_MAX_FIELD_CELLS, "obstacle cubes lie in the field box");
_Static_assert(UWMP_MAX_SCENE_CUBES <= UWMP_MAX_OBSTACLE_CUBES, "every explicit cube is an obstacle "
                                                                "cube");
_Static_assert(UWMP_MAX_ALTERNATIVES >= 2, "the paper needs at least the second-best cube");
_Static_assert(UWMP_MAX_PLANES >= 2 && UWMP_MAX_PLANES <= UWMP_MAX_GRID_AXIS, "planes lie in the grid");
_Static_assert(UWMP_MAX_GRID_AXIS <= 4096, "GA genotypes hold two 12-bit plane indices");
_Static_assert(UWMP_MAX_LINE >= 128, "problem lines need room");

#endif /* UWMP_CONFIG_H */
