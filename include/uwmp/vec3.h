/* The few 3-vector operations the core repeats (collide.c, drag.c, and
 * whoever needs them next), on plain double[3]; units are the caller's. */
#ifndef UWMP_VEC3_H
#define UWMP_VEC3_H

static inline double uwmp_dot3(const double a[3], const double b[3])
{
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

static inline void uwmp_sub3(const double a[3], const double b[3], double out[3])
{
    for (int k = 0; k < 3; k++)
        out[k] = a[k] - b[k];
}

static inline void uwmp_cross3(const double a[3], const double b[3], double out[3])
{
    const double x = a[1] * b[2] - a[2] * b[1], y = a[2] * b[0] - a[0] * b[2],
                 z = a[0] * b[1] - a[1] * b[0];
    out[0] = x;
    out[1] = y;
    out[2] = z;
}

#endif /* UWMP_VEC3_H */
