// The linalg shim (include/uwmp/linalg.h): fixed-size Eigen behind a C
// wall. Only fixed-size types appear here, so no code path can reach
// Eigen's allocator; EIGEN_RUNTIME_NO_MALLOC makes a stray one abort in the
// tests instead of passing silently, and `make check-nomalloc` proves the
// library references no allocator symbol at all.
#define EIGEN_RUNTIME_NO_MALLOC 1
#define EIGEN_NO_IO 1

#include <cmath>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <Eigen/LU>
#include <Eigen/SVD>

#include "uwmp/linalg.h"

namespace
{

template <int R, int C>
using MatR = Eigen::Matrix<double, R, C, (C == 1 ? Eigen::ColMajor : Eigen::RowMajor)>;
template <int R, int C> using Map = Eigen::Map<MatR<R, C>>;
template <int R, int C> using CMap = Eigen::Map<const MatR<R, C>>;

template <int N> void mul(const double *a, const double *b, double *out)
{
    // Products may alias: evaluate into a fixed-size temporary first.
    const CMap<N, N> ma(a), mb(b);
    const MatR<N, N> p = ma * mb;
    Map<N, N> mo(out);
    mo = p;
}

template <int N> int solve(const double *a, const double *b, double *x)
{
    const CMap<N, N> ma(a);
    const CMap<N, 1> mb(b);
    // Partial-pivot LU: FullPivLU's solve works on rank-sized (dynamic)
    // blocks, which would pull Eigen's allocator into the core. Singular to
    // working precision = a pivot below n * eps of the largest entry.
    const Eigen::PartialPivLU<MatR<N, N>> lu(ma);
    const double scale = ma.cwiseAbs().maxCoeff();
    const double pivot = lu.matrixLU().diagonal().cwiseAbs().minCoeff();
    if (!(scale > 0.0) || !(pivot > N * Eigen::NumTraits<double>::epsilon() * scale))
        return -1;
    const MatR<N, 1> s = lu.solve(mb);
    Map<N, 1> mx(x);
    mx = s;
    return 0;
}

} // namespace

extern "C" {

void uwmp_la_mat3_mul(const double a[9], const double b[9], double out[9])
{
    mul<3>(a, b, out);
}

void uwmp_la_mat3_mul_vec(const double a[9], const double v[3], double out[3])
{
    const CMap<3, 3> ma(a);
    const CMap<3, 1> mv(v);
    const MatR<3, 1> p = ma * mv;
    Map<3, 1> mo(out);
    mo = p;
}

void uwmp_la_mat4_mul(const double a[16], const double b[16], double out[16])
{
    mul<4>(a, b, out);
}

void uwmp_la_mat6_mul(const double a[36], const double b[36], double out[36])
{
    mul<6>(a, b, out);
}

void uwmp_la_mat67_mul_vec(const double j[42], const double v[7], double out[6])
{
    const CMap<6, 7> mj(j);
    const CMap<7, 1> mv(v);
    const MatR<6, 1> p = mj * mv;
    Map<6, 1> mo(out);
    mo = p;
}

int uwmp_la_mat3_solve(const double a[9], const double b[3], double x[3])
{
    return solve<3>(a, b, x);
}

int uwmp_la_mat6_solve(const double a[36], const double b[6], double x[6])
{
    return solve<6>(a, b, x);
}

// GCC 12 reports a false "may be used uninitialized" inside Eigen's
// JacobiSVD at -O2 (its singular-value vector is written before use);
// silenced for this one function only.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif
void uwmp_la_svd67(const double j[42], double sigma[6])
{
    // Singular values only. A 6x7 JacobiSVD would run a QR preconditioner
    // whose Householder blocks are dynamic (allocating code, kept alive in
    // unoptimised and sanitizer builds); pad J with a zero row instead: the
    // square 7x7 needs no preconditioner, and its singular values are J's
    // six plus a zero, sorted largest first.
    MatR<7, 7> square = MatR<7, 7>::Zero();
    square.topRows<6>() = CMap<6, 7>(j);
    const Eigen::JacobiSVD<MatR<7, 7>, Eigen::NoQRPreconditioner> svd(square);
    Map<6, 1> ms(sigma);
    ms = svd.singularValues().head<6>();
}
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic pop
#endif

int uwmp_la_dls67(const double j[42], const double e[6], double lambda, double dq[7])
{
    const CMap<6, 7> J(j);
    MatR<6, 6> a = J * J.transpose();
    a.diagonal().array() += lambda * lambda;
    // J J^T + lambda^2 I is symmetric positive semi-definite: LDL^T.
    const Eigen::LDLT<MatR<6, 6>> ldlt(a);
    if (ldlt.info() != Eigen::Success || !(ldlt.vectorD().array().abs() > 0.0).all())
        return -1;
    const CMap<6, 1> me(e);
    const MatR<6, 1> y = ldlt.solve(me);
    const MatR<7, 1> step = J.transpose() * y;
    if (!step.allFinite())
        return -1;
    Map<7, 1> mq(dq);
    mq = step;
    return 0;
}

void uwmp_la_rpy_to_rot(const double rpy[3], double r[9])
{
    // URDF: R = Rz(yaw) * Ry(pitch) * Rx(roll).
    const Eigen::Matrix3d m = (Eigen::AngleAxisd(rpy[2], Eigen::Vector3d::UnitZ()) *
                               Eigen::AngleAxisd(rpy[1], Eigen::Vector3d::UnitY()) *
                               Eigen::AngleAxisd(rpy[0], Eigen::Vector3d::UnitX()))
                                  .toRotationMatrix();
    Map<3, 3> mr(r);
    mr = m;
}

void uwmp_la_rot_to_rpy(const double r[9], double rpy[3])
{
    const CMap<3, 3> m(r);
    // Yaw from the first column; then pitch and roll from Rz(-yaw) * R,
    // which keeps the three consistent near the gimbal lock (where the
    // first column vanishes and any yaw will do: take 0).
    const double n = m(0, 0) * m(0, 0) + m(1, 0) * m(1, 0);
    const double yaw = n > 1e-30 ? std::atan2(m(1, 0), m(0, 0)) : 0.0;
    const double cy = std::cos(yaw), sy = std::sin(yaw);
    // cy R00 + sy R10 = sqrt(n) for this yaw; sqrt(n) keeps it >= 0.
    const double pitch = std::atan2(-m(2, 0), std::sqrt(n));
    const double roll = std::atan2(sy * m(0, 2) - cy * m(1, 2), cy * m(1, 1) - sy * m(0, 1));
    rpy[0] = roll;
    rpy[1] = pitch;
    rpy[2] = yaw;
}

bool uwmp_la_set_malloc_allowed(bool allowed)
{
    const bool before = Eigen::internal::is_malloc_allowed();
    Eigen::internal::set_is_malloc_allowed(allowed);
    return before;
}

} // extern "C"
