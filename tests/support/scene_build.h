/* Shared by the tests: scenes built in code, box by box. */
#ifndef UWMP_TEST_SCENE_BUILD_H
#define UWMP_TEST_SCENE_BUILD_H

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

#endif
