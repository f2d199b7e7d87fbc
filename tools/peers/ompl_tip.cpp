// uwmp-ompl-tip: the OMPL peer of the tip path (issue 8; benchmark only,
// built by `make bench`, never by `make` or `make test`).
//
// For each problem file: the same cube world as uwmp, built by uwmp's own
// parser and workspace (linked from build/lib/libuwmp_io.a, libuwmp.a), and
// OMPL's RRTConnect (default settings) for the tool tip alone, followed by
// OMPL's path simplification (SimpleSetup::simplifySolution(), i.e.
// PathSimplifier::simplifyMax).
//
//   state space   R^3, bounded by the centres of the grid's outermost cubes
//   start, goal   the centres of uwmp's start and goal cubes
//   state valid   the point's cube is in the grid and free by uwmp's rule:
//                 uwmp_ws_d2q(ws, c) >= uwmp_ws_d2q_threshold(ws, clearance_min_mm)
//   motion valid  OMPL's DiscreteMotionValidator, states every cube_mm / 2
//                 along the motion (setLongestValidSegmentFraction); it is
//                 the discrete checker at half-cube resolution, not
//                 uwmp_segment_clear (OMPL's states are not cube centres)
//
// Time is wall time of solve() + simplifySolution() after the scene is
// loaded (the load is uwmp's and is reported by `uwmp-bench record`).
//
// usage: uwmp-ompl-tip [--runs N] [--time-limit S] [--seed S] FILE.problem...
// stdout: one JSON object per file.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include <ompl/base/spaces/RealVectorStateSpace.h>
#include <ompl/geometric/SimpleSetup.h>
#include <ompl/geometric/planners/rrt/RRTConnect.h>
#include <ompl/util/Console.h>
#include <ompl/util/RandomNumbers.h>

// uwmp's headers are C11 without C++ guards (include/ is not ours to edit):
// map C11's _Static_assert to C++'s and give them C linkage here.
#define _Static_assert static_assert
extern "C" {
#include "uwmp/uwmp.h"
}
#undef _Static_assert

namespace ob = ompl::base;
namespace og = ompl::geometric;

namespace
{

uwmp_problem_t problem;
uwmp_workspace_t workspace;

double now_ms()
{
    using namespace std::chrono;
    return duration<double, std::milli>(steady_clock::now().time_since_epoch()).count();
}

void print_array(const char *name, const std::vector<double> &v)
{
    std::printf(",\"%s\":[", name);
    for (size_t i = 0; i < v.size(); i++)
        std::printf("%s%.4f", i ? "," : "", v[i]);
    std::printf("]");
}

} // namespace

int main(int argc, char **argv)
{
    int runs = 20;
    double time_limit = 1.0;
    unsigned long seed = 1;
    std::vector<const char *> files;
    for (int i = 1; i < argc; i++) {
        if (!std::strcmp(argv[i], "--runs") && i + 1 < argc)
            runs = std::atoi(argv[++i]);
        else if (!std::strcmp(argv[i], "--time-limit") && i + 1 < argc)
            time_limit = std::atof(argv[++i]);
        else if (!std::strcmp(argv[i], "--seed") && i + 1 < argc)
            seed = std::strtoul(argv[++i], nullptr, 10);
        else if (!std::strcmp(argv[i], "-h") || !std::strcmp(argv[i], "--help")) {
            std::puts("usage: uwmp-ompl-tip [--runs N] [--time-limit S] [--seed S] FILE.problem...");
            return 0;
        } else
            files.push_back(argv[i]);
    }
    if (files.empty() || runs < 1) {
        std::fputs("usage: uwmp-ompl-tip [--runs N] [--time-limit S] [--seed S] FILE.problem...\n",
                   stderr);
        return 2;
    }
    ompl::msg::setLogLevel(ompl::msg::LOG_NONE);
    ompl::RNG::setSeed(seed);

    for (const char *file : files) {
        uwmp_parse_error_t perr;
        if (uwmp_problem_load(file, &problem, &perr) != 0) {
            char msg[600];
            uwmp_parse_error_format(&perr, msg, sizeof msg);
            std::fprintf(stderr, "%s\n", msg);
            return 2;
        }
        uwmp_fault_t fault;
        if (uwmp_ws_build(&workspace, &problem.scene, nullptr, &fault) != UWMP_OK) {
            std::fprintf(stderr, "%s: %s: %s\n", file, fault.field, fault.message);
            return 2;
        }
        const uwmp_workspace_t *ws = &workspace;
        const double c = ws->cube_mm;
        const double clearance = problem.request.settings.clearance_min_mm;
        const uint32_t need = uwmp_ws_d2q_threshold(ws, clearance);
        int32_t sc[3], gc[3];
        if (!uwmp_ws_cube_of_point(ws, problem.request.start_mm, sc) ||
            !uwmp_ws_cube_of_point(ws, problem.request.goal_mm, gc)) {
            std::fprintf(stderr, "%s: start or goal outside the grid\n", file);
            return 2;
        }
        double sp[3], gp[3];
        uwmp_ws_cube_centre_mm(ws, sc, sp);
        uwmp_ws_cube_centre_mm(ws, gc, gp);

        auto space = std::make_shared<ob::RealVectorStateSpace>(3);
        ob::RealVectorBounds bounds(3);
        double extent2 = 0.0;
        for (int a = 0; a < 3; a++) {
            bounds.setLow(a, (ws->grid_lo[a] + 0.5) * c);
            bounds.setHigh(a, (ws->grid_hi[a] + 0.5) * c);
            const double e = (ws->grid_hi[a] - ws->grid_lo[a]) * c;
            extent2 += e * e;
        }
        space->setBounds(bounds);
        // Motions are checked every half cube.
        space->setLongestValidSegmentFraction(0.5 * c / std::sqrt(extent2));

        og::SimpleSetup ss(space);
        ss.setStateValidityChecker([ws, need](const ob::State *s) {
            const auto *v = s->as<ob::RealVectorStateSpace::StateType>();
            const double p[3] = {v->values[0], v->values[1], v->values[2]};
            int32_t cube[3];
            return uwmp_ws_cube_of_point(ws, p, cube) && uwmp_ws_d2q(ws, cube) >= need;
        });
        ob::ScopedState<ob::RealVectorStateSpace> start(space), goal(space);
        for (int a = 0; a < 3; a++) {
            start[a] = sp[a];
            goal[a] = gp[a];
        }
        ss.setStartAndGoalStates(start, goal);
        ss.setPlanner(std::make_shared<og::RRTConnect>(ss.getSpaceInformation()));
        ss.setup();

        std::vector<double> total_ms, plan_ms, simplify_ms, length_mm, raw_length_mm;
        int ok = 0;
        for (int r = 0; r < runs; r++) {
            ss.clear();
            const double t0 = now_ms();
            const ob::PlannerStatus st = ss.solve(time_limit);
            const double t1 = now_ms();
            const bool exact = st == ob::PlannerStatus::EXACT_SOLUTION;
            double raw = 0.0;
            if (exact) {
                raw = ss.getSolutionPath().length();
                ss.simplifySolution();
            }
            const double t2 = now_ms();
            total_ms.push_back(t2 - t0);
            plan_ms.push_back(t1 - t0);
            simplify_ms.push_back(t2 - t1);
            if (exact) {
                ok++;
                raw_length_mm.push_back(raw);
                length_mm.push_back(ss.getSolutionPath().length());
            }
        }
        const double dx = gp[0] - sp[0], dy = gp[1] - sp[1], dz = gp[2] - sp[2];
        std::printf("{\"file\":\"%s\",\"runs\":%d,\"ok\":%d,\"time_limit_s\":%g,\"straight_mm\":%.3f",
                    file, runs, ok, time_limit, std::sqrt(dx * dx + dy * dy + dz * dz));
        print_array("ms", total_ms);
        print_array("solve_ms", plan_ms);
        print_array("simplify_ms", simplify_ms);
        print_array("raw_length_mm", raw_length_mm);
        print_array("length_mm", length_mm);
        std::printf("}\n");
        std::fflush(stdout);
    }
    return 0;
}
