// uwmp-kdl-ik: the KDL peer of `uwmp-bench ik` (benchmark only; built by
// `make bench-ik`, never by `make` or `make test`).
//
// Reads the arm and the poses on stdin, in the text protocol that
// src/cli/bench_ik.c writes, and solves each pose with KDL's
// ChainIkSolverPos_LMA (default settings), the fixed joint baked into the
// chain at that pose's value, seeded at zero. Times each CartToJnt call.
//
// stdin:
//   chain N FIXED             N joints, FIXED = 0-based index of the fixed joint
//   dh ALPHA_RAD A_MM D_MM    N lines, standard DH: Rz(q) Tz(d) Tx(a) Rx(alpha)
//   tool R00 .. R22 TX TY TZ  tool frame in the last DH frame (mm)
//   poses M
//   R00 .. R22 TX TY TZ Q     M lines: tool pose in B (mm), value of the fixed joint
// stdout, one line per pose:
//   RC NS Q1 .. QN            KDL's return code (0 = converged), ns, joints (rad)
#include <chrono>
#include <cstdio>
#include <vector>

#include <kdl/chain.hpp>
#include <kdl/chainiksolverpos_lma.hpp>
#include <kdl/frames.hpp>
#include <kdl/jntarray.hpp>

namespace
{

KDL::Frame read_frame(FILE *in, bool &ok)
{
    double r[9], t[3];
    for (double &x : r)
        ok = ok && std::fscanf(in, "%lf", &x) == 1;
    for (double &x : t)
        ok = ok && std::fscanf(in, "%lf", &x) == 1;
    // KDL works in metres here, like every KDL user: the LMA's default
    // tolerance (1e-5) and weights assume it.
    return KDL::Frame(KDL::Rotation(r[0], r[1], r[2], r[3], r[4], r[5], r[6], r[7], r[8]),
                      KDL::Vector(t[0] * 1e-3, t[1] * 1e-3, t[2] * 1e-3));
}

} // namespace

int main()
{
    int n = 0, fixed = -1;
    if (std::scanf(" chain %d %d", &n, &fixed) != 2 || n < 1 || n > 16) {
        std::fprintf(stderr, "uwmp-kdl-ik: expected 'chain N FIXED'\n");
        return 2;
    }
    std::vector<double> alpha(n), a(n), d(n);
    for (int i = 0; i < n; i++)
        if (std::scanf(" dh %lf %lf %lf", &alpha[i], &a[i], &d[i]) != 3) {
            std::fprintf(stderr, "uwmp-kdl-ik: expected 'dh ALPHA A D' (joint %d)\n", i + 1);
            return 2;
        }
    bool ok = std::scanf(" tool") == 0;
    const KDL::Frame tool = read_frame(stdin, ok);
    long m = 0;
    if (!ok || std::scanf(" poses %ld", &m) != 1 || m < 0) {
        std::fprintf(stderr, "uwmp-kdl-ik: expected 'tool ...' and 'poses M'\n");
        return 2;
    }
    const int free_joints = fixed >= 0 ? n - 1 : n;
    for (long k = 0; k < m; k++) {
        ok = true;
        const KDL::Frame target = read_frame(stdin, ok);
        double qf = 0;
        ok = ok && std::scanf("%lf", &qf) == 1;
        if (!ok) {
            std::fprintf(stderr, "uwmp-kdl-ik: pose %ld: expected 13 numbers\n", k + 1);
            return 2;
        }
        KDL::Chain chain;
        for (int i = 0; i < n; i++) {
            const KDL::Frame fixed_part(KDL::Rotation::RotX(alpha[i]),
                                        KDL::Vector(a[i] * 1e-3, 0.0, d[i] * 1e-3));
            if (i == fixed)
                chain.addSegment(KDL::Segment(KDL::Joint(KDL::Joint::None),
                                              KDL::Frame(KDL::Rotation::RotZ(qf)) * fixed_part));
            else
                chain.addSegment(KDL::Segment(KDL::Joint(KDL::Joint::RotZ), fixed_part));
        }
        chain.addSegment(KDL::Segment(KDL::Joint(KDL::Joint::None), tool));
        KDL::ChainIkSolverPos_LMA solver(chain);
        KDL::JntArray seed(free_joints), out(free_joints);
        const auto t0 = std::chrono::steady_clock::now();
        const int rc = solver.CartToJnt(seed, target, out);
        const auto t1 = std::chrono::steady_clock::now();
        std::printf("%d %lld", rc,
                    (long long)std::chrono::duration_cast<std::chrono::nanoseconds>(t1 - t0).count());
        for (int i = 0, j = 0; i < n; i++)
            std::printf(" %.17g", i == fixed ? qf : out(j++));
        std::printf("\n");
    }
    return 0;
}
