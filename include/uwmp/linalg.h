/* The linalg shim: the few matrix operations the core needs, over Eigen's
 * fixed-size types (src/linalg/linalg.cpp), behind a C wall.
 *
 * Every matrix is a plain C array of doubles in row-major order: a 3x3 is
 * double[9], a homogeneous 4x4 double[16], a 6x6 double[36], a 6x7 (the arm
 * Jacobian, 6 rows by 7 joint columns) double[42]. Outputs may alias inputs.
 * Nothing here allocates (Eigen is built with EIGEN_RUNTIME_NO_MALLOC and the
 * tests forbid the heap around every call) and nothing throws.
 *
 * Angles follow URDF: R = Rz(yaw) * Ry(pitch) * Rx(roll), rpy = {roll,
 * pitch, yaw} in rad (../shared/docs/problem-format.md). */
#ifndef UWMP_LINALG_H
#define UWMP_LINALG_H

#include <stdbool.h>

#ifdef __cplusplus
extern "C" {
#endif

/* ---- products ---- */
void uwmp_la_mat3_mul(const double a[9], const double b[9], double out[9]);
void uwmp_la_mat3_mul_vec(const double a[9], const double v[3], double out[3]);
void uwmp_la_mat4_mul(const double a[16], const double b[16], double out[16]);
void uwmp_la_mat6_mul(const double a[36], const double b[36], double out[36]);
/* out = J v: a 6x7 Jacobian times 7 joint rates. */
void uwmp_la_mat67_mul_vec(const double j[42], const double v[7], double out[6]);

/* ---- solve ---- */
/* x = A^-1 b by partial-pivot LU. Returns 0, or -1 (x untouched) when A is
 * singular to working precision (a pivot below n * eps * max |A_ij|). */
int uwmp_la_mat3_solve(const double a[9], const double b[3], double x[3]);
int uwmp_la_mat6_solve(const double a[36], const double b[6], double x[6]);

/* ---- SVD and damped least squares on the 6x7 Jacobian ---- */
/* The six singular values of J, largest first (two-sided Jacobi SVD). */
void uwmp_la_svd67(const double j[42], double sigma[6]);

/* Damped least squares: dq = J^T (J J^T + lambda^2 I)^-1 e, lambda >= 0.
 * The minimum-norm step for e with damping lambda (Nakamura, Wampler).
 * Returns 0, or -1 (dq untouched) when J J^T + lambda^2 I is singular, which
 * only happens with lambda = 0 at a singular J. */
int uwmp_la_dls67(const double j[42], const double e[6], double lambda, double dq[7]);

/* ---- rotations (URDF rpy) ---- */
void uwmp_la_rpy_to_rot(const double rpy[3], double r[9]);
/* The rpy of a rotation matrix: pitch in [-pi/2, pi/2], roll and yaw in
 * (-pi, pi]. At the gimbal lock (pitch = +-pi/2) yaw is 0 and roll takes the
 * whole rotation about the vertical; rpy_to_rot(rot_to_rpy(R)) == R to
 * rounding for every rotation, the lock included. */
void uwmp_la_rot_to_rpy(const double r[9], double rpy[3]);

/* ---- for tests ---- */
/* Allow or forbid Eigen's heap (EIGEN_RUNTIME_NO_MALLOC). While forbidden,
 * any Eigen allocation aborts on an assertion. Returns the previous setting.
 * The flag is Eigen's own (one static bool inside Eigen); the core never
 * calls this, only the tests do. */
bool uwmp_la_set_malloc_allowed(bool allowed);

#ifdef __cplusplus
}
#endif

#endif /* UWMP_LINALG_H */
