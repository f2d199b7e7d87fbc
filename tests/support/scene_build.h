/* Shared by the tests: scenes built in code, box by box. */
#ifndef UWMP_TEST_SCENE_BUILD_H
#define UWMP_TEST_SCENE_BUILD_H

#include <stddef.h>
#include <string.h>

#include "uwmp/scene.h"

/* The box [x0, x1] x [y0, y1] x [z0, z1] mm. */
static inline void test_set_box(uwmp_box_t *b, double x0, double y0, double z0, double x1, double y1,
                                double z1)
{
    b->min_mm[0] = x0;
    b->min_mm[1] = y0;
    b->min_mm[2] = z0;
    b->max_mm[0] = x1;
    b->max_mm[1] = y1;
    b->max_mm[2] = z1;
}

/* The same box appended to s (the caller keeps within UWMP_MAX_SCENE_BOXES). */
static inline void test_add_box(uwmp_scene_t *s, double x0, double y0, double z0, double x1, double y1,
                                double z1)
{
    test_set_box(&s->boxes[s->num_boxes++], x0, y0, z0, x1, y1, z1);
}

/* src into dst, only the used part (a whole uwmp_scene_t is 1.6 MB): what a
 * planner's set_scene keeps (uwmp_planner_set_scene; the bridge's fakes). */
static inline void test_copy_scene(uwmp_scene_t *dst, const uwmp_scene_t *src)
{
    memcpy(dst, src, offsetof(uwmp_scene_t, boxes));
    dst->num_boxes = src->num_boxes;
    memcpy(dst->boxes, src->boxes, (size_t)src->num_boxes * sizeof src->boxes[0]);
    dst->num_cubes = src->num_cubes;
    memcpy(dst->cubes, src->cubes, (size_t)src->num_cubes * sizeof src->cubes[0]);
}

/* The used parts of a and b, bit for bit. */
static inline int test_scene_equal(const uwmp_scene_t *a, const uwmp_scene_t *b)
{
    return !memcmp(a, b, offsetof(uwmp_scene_t, boxes)) && a->num_boxes == b->num_boxes &&
           a->num_cubes == b->num_cubes &&
           !memcmp(a->boxes, b->boxes, (size_t)a->num_boxes * sizeof a->boxes[0]) &&
           !memcmp(a->cubes, b->cubes, (size_t)a->num_cubes * sizeof a->cubes[0]);
}

#endif
