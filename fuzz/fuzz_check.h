/* Shared by the fuzz targets: an independent collision check of a
 * trajectory against the scene itself (boxes clipped to the bounds, and the
 * explicit cubes), by brute force over capsule-versus-box distances, as
 * tests/test_planner.c does against the workspace's cubes. It uses only the
 * arm's forward kinematics and the scene, none of the planner's collision
 * code. Header-only: included by one translation unit per fuzzer. */
#ifndef UWMP_FUZZ_CHECK_H
#define UWMP_FUZZ_CHECK_H

#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#include "uwmp/planner.h"

/* Squared distance from segment p0-p1 to box [lo, hi]: ternary search on
 * the convex function of t (100 iterations: far below a micrometre). */
static double fz_seg_box_d2(const double p0[3], const double p1[3], const double lo[3],
                            const double hi[3])
{
    double a = 0, b = 1, best = 1e300;
    for (int it = 0; it < 60; it++) {
        const double m[2] = {a + (b - a) / 3, b - (b - a) / 3};
        double f[2];
        for (int k = 0; k < 2; k++) {
            double s = 0;
            for (int ax = 0; ax < 3; ax++) {
                const double x = p0[ax] + m[k] * (p1[ax] - p0[ax]);
                const double g = x < lo[ax] ? lo[ax] - x : (x > hi[ax] ? x - hi[ax] : 0);
                s += g * g;
            }
            f[k] = s;
            if (s < best)
                best = s;
        }
        if (f[0] < f[1])
            b = m[1];
        else
            a = m[0];
    }
    return best;
}

/* The obstacle boxes the scene really holds: each box clipped to the
 * bounds (a box wholly outside marks nothing, README), each explicit cube. */
typedef struct {
    int n;
    double lo[UWMP_MAX_SCENE_BOXES + 256][3], hi[UWMP_MAX_SCENE_BOXES + 256][3];
} fz_obstacles_t;

static void fz_obstacles(const uwmp_scene_t *s, fz_obstacles_t *o)
{
    o->n = 0;
    for (int32_t b = 0; b < s->num_boxes; b++) {
        double lo[3], hi[3];
        int empty = 0;
        for (int a = 0; a < 3; a++) {
            lo[a] = fmax(s->boxes[b].min_mm[a], s->bounds_min_mm[a]);
            hi[a] = fmin(s->boxes[b].max_mm[a], s->bounds_max_mm[a]);
            if (!(lo[a] < hi[a]))
                empty = 1; /* touching a face marks nothing */
        }
        if (empty)
            continue;
        for (int a = 0; a < 3; a++) {
            o->lo[o->n][a] = lo[a];
            o->hi[o->n][a] = hi[a];
        }
        o->n++;
    }
    for (int32_t c = 0; c < s->num_cubes && o->n < (int)(sizeof o->lo / sizeof o->lo[0]); c++) {
        for (int a = 0; a < 3; a++) {
            o->lo[o->n][a] = s->cubes[c][a] * s->cube_mm;
            o->hi[o->n][a] = o->lo[o->n][a] + s->cube_mm;
        }
        o->n++;
    }
}

/* Smallest link-surface clearance of the arm at q (mm; <= 0 is contact). */
static double fz_arm_clearance(const uwmp_arm_t *arm, const uwmp_pose_t *base, const fz_obstacles_t *o,
                               const double q[7])
{
    uwmp_fk_t fk;
    uwmp_arm_fk(arm, q, base, &fk);
    double worst = 1e300;
    for (int m = 0; m < UWMP_ARM_LINKS; m++)
        for (int k = 0; k < o->n; k++) {
            const double c = sqrt(
                                 fz_seg_box_d2(fk.point_mm[m], fk.point_mm[m + 1], o->lo[k], o->hi[k])) -
                             arm->link_radius_mm[m];
            if (c < worst)
                worst = c;
        }
    return worst;
}

#define FZ_FAIL(...)                                        \
    do {                                                    \
        fprintf(stderr, "fuzz check failed: " __VA_ARGS__); \
        fputc('\n', stderr);                                \
        abort();                                            \
    } while (0)

/* Every waypoint finite, within the joint limits and contact-free; the
 * motion between consecutive waypoints contact-free at `steps` postures. */
static void fz_check_trajectory(const uwmp_planner_t *pl, const uwmp_scene_t *scene,
                                const uwmp_trajectory_t *t, int steps)
{
    static fz_obstacles_t obs;
    fz_obstacles(scene, &obs);
    uwmp_pose_t base;
    uwmp_pose_from_xyz_rpy(&base, scene->base_pose, scene->base_pose + 3);
    if (t->num_waypoints < 1 || t->num_waypoints > UWMP_MAX_PLANES)
        FZ_FAIL("OK with %d waypoints", (int)t->num_waypoints);
    for (int32_t i = 0; i < t->num_waypoints; i++) {
        const uwmp_waypoint_t *w = &t->waypoint[i];
        for (int j = 0; j < 7; j++)
            if (!isfinite(w->joints_rad[j]))
                FZ_FAIL("waypoint %d joint %d is not finite", (int)i, j);
        for (int a = 0; a < 3; a++)
            if (!isfinite(w->tip_mm[a]))
                FZ_FAIL("waypoint %d tip is not finite", (int)i);
        if (uwmp_arm_first_outside_limits(&pl->arm, w->joints_rad) != -1)
            FZ_FAIL("waypoint %d outside the joint limits", (int)i);
        const double c = fz_arm_clearance(&pl->arm, &base, &obs, w->joints_rad);
        if (c <= 0.0)
            FZ_FAIL("waypoint %d touches an obstacle (%.3f mm)", (int)i, c);
        if (i == 0)
            continue;
        const double *q0 = t->waypoint[i - 1].joints_rad, *q1 = w->joints_rad;
        for (int s = 1; s < steps; s++) {
            double q[7];
            for (int j = 0; j < 7; j++)
                q[j] = q0[j] + (q1[j] - q0[j]) * s / (double)steps;
            const double cs = fz_arm_clearance(&pl->arm, &base, &obs, q);
            if (cs <= 0.0)
                FZ_FAIL("motion %d -> %d touches an obstacle at step %d/%d (%.3f mm)", (int)i - 1,
                        (int)i, s, steps, cs);
        }
    }
}

#endif /* UWMP_FUZZ_CHECK_H */
