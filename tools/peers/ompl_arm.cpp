// uwmp-ompl-arm: OMPL peers of the whole arm (issue 12; benchmark only,
// built by `make bench`, never by `make` or `make test`).
//
// For each problem file: the same world as uwmp (tools/peers/arm_world.h:
// uwmp's parser, workspace, PA-10 model and FK; the obstacle cubes as FCL
// boxes in a dynamic AABB tree; the links as FCL capsules), the same start
// and goal postures as uwmp's plan, and one of
//
//   --mode rrt       OMPL RRTConnect (defaults) in the 7-D joint space
//                    (RealVectorStateSpace bounded by the joint limits), then
//                    PathSimplifier::simplifyMax (SimpleSetup::simplifySolution());
//                    motions checked by OMPL's DiscreteMotionValidator every
//                    --resolution-deg (0.5) of joint-space (L2) motion.
//   --mode tooldown  the same with the tool axis held straight down: an
//                    ompl::base::Constraint of 2 equations (the x and y
//                    components of the tool z axis in W are 0; analytic
//                    Jacobian), tolerance --tolerance (1e-4 rad), on a
//                    ProjectedStateSpace + ConstrainedSpaceInformation,
//                    RRTConnect, simplifyMax; manifold steps (delta) of
//                    --resolution-deg, each step checked.
//   --mode eval      no planning: uwmp's own plan (its joints_rad, linear in
//                    joint space between waypoints) measured with the same
//                    yardstick as the peers.
//
// Validity: every link capsule inflated by --margin-mm (default 10) is clear
// of every box. Start and goal: the first and last waypoints' joints_rad of
// uwmp's plan (--plan FILE.json, or --plans DIR holding STEM.json for each
// STEM.problem; `uwmp-plan --json` output) when its status is ok; otherwise
// (or with --ends ik) by uwmp's closed-form IK at the start and goal cubes'
// centres with start_rpy/goal_rpy: theta3 swept in 1 degree steps from 0
// outwards (0, +1, -1, +2, ...), the start is the first solution within the
// limits and valid with the margin (or start_joints when the problem gives
// them), the goal the valid solution nearest to it in joint space.
//
// --range R sets RRTConnect's range (rad; 0, the default, keeps OMPL's
// 0.2 x the space's extent). --self-test N checks the checker instead of
// planning: FCL distances against exact segment-to-box distances, valid()
// against them, and the constraint's rotation-only FK against uwmp's FK, on
// N random postures.
//
// Runs: --seeds K runs per file with seeds seed0 .. seed0 + K - 1; before each
// run ompl::RNG::setSeed(seed) and a fresh SimpleSetup, planner and
// simplifier, so a run depends on its seed only. Time = wall time of
// solve() + simplifySolution() (--time-limit S for solve, default 1 s).
//
// stdout: one JSON line per run:
//   {"peer", "scene", "mode", "margin_mm", "seed", "ends": "uwmp"|"ik",
//    "ok", "status", "time_ms", "solve_ms", "simplify_ms", "joint_path_rad",
//    "raw_joint_path_rad", "path_states", "min_clearance_mm",
//    "max_tool_tilt_deg", "path_valid", "checks"}
// where the last five are measured on the final path sampled every
// --resolution-deg (PathGeometric::interpolate(): OMPL's own motion states,
// manifold geodesics for tooldown): joint_path_rad the sum of the joint-space
// (L2) steps, min_clearance_mm the smallest FCL distance from a link capsule
// (own radius) to a box, max_tool_tilt_deg the largest angle of the tool axis
// from straight down, path_valid whether every sample is valid with the
// margin. A run that fails has "ok": false, a "reason" and nulls.
//
// usage: uwmp-ompl-arm [--mode rrt|tooldown|eval] [--margin-mm M] [--time-limit S]
//                      [--seeds K] [--seed0 S] [--resolution-deg D] [--tolerance T]
//                      [--range R] [--plan FILE.json | --plans DIR] [--ends uwmp|ik]
//                      [--self-test N] FILE.problem...
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <ompl/base/Constraint.h>
#include <ompl/base/ConstrainedSpaceInformation.h>
#include <ompl/base/spaces/RealVectorStateSpace.h>
#include <ompl/base/spaces/constraint/ProjectedStateSpace.h>
#include <ompl/geometric/PathSimplifier.h>
#include <ompl/geometric/SimpleSetup.h>
#include <ompl/geometric/planners/rrt/RRTConnect.h>
#include <ompl/util/Console.h>
#include <ompl/util/RandomNumbers.h>

#include "arm_world.h"

namespace ob = ompl::base;
namespace og = ompl::geometric;
using arm_world::kJoints;
using arm_world::kPi;
using Joints = std::vector<double>;

namespace
{

uwmp_problem_t problem;
uwmp_workspace_t workspace;

double now_ms()
{
    using namespace std::chrono;
    return duration<double, std::milli>(steady_clock::now().time_since_epoch()).count();
}

// ---- uwmp's plan JSON (uwmp-plan --json): just what we need ----------------

struct Plan {
    bool loaded = false;
    std::string status;
    double plan_us = -1;
    std::vector<Joints> joints; // per waypoint
};

bool read_text(const std::string &path, std::string &out)
{
    std::ifstream in(path);
    if (!in)
        return false;
    std::stringstream ss;
    ss << in.rdbuf();
    out = ss.str();
    return true;
}

Plan parse_plan(const std::string &text)
{
    Plan p;
    p.loaded = true;
    size_t k = text.find("\"status\"");
    if (k != std::string::npos) {
        size_t q0 = text.find('"', text.find(':', k) + 1);
        size_t q1 = q0 == std::string::npos ? q0 : text.find('"', q0 + 1);
        if (q1 != std::string::npos)
            p.status = text.substr(q0 + 1, q1 - q0 - 1);
    }
    k = text.find("\"plan_us\"");
    if (k != std::string::npos)
        p.plan_us = std::strtod(text.c_str() + text.find(':', k) + 1, nullptr);
    for (size_t at = text.find("\"joints_rad\""); at != std::string::npos;
         at = text.find("\"joints_rad\"", at + 1)) {
        size_t b = text.find('[', at);
        size_t e = text.find(']', b);
        if (b == std::string::npos || e == std::string::npos)
            break;
        Joints q;
        const char *s = text.c_str() + b + 1;
        const char *end = text.c_str() + e;
        while (s < end) {
            char *next;
            double v = std::strtod(s, &next);
            if (next == s)
                break;
            q.push_back(v);
            s = next;
            while (s < end && (*s == ',' || *s == ' ' || *s == '\n'))
                s++;
        }
        if ((int)q.size() == kJoints)
            p.joints.push_back(q);
    }
    return p;
}

// ---- JSON output ----------------------------------------------------------

std::string jnum(double v, int digits = 6)
{
    if (!std::isfinite(v))
        return "null";
    char b[64];
    std::snprintf(b, sizeof b, "%.*g", digits, v);
    return b;
}

std::string jstr(const std::string &s)
{
    std::string o = "\"";
    for (char c : s) {
        if (c == '"' || c == '\\')
            o += '\\';
        o += c;
    }
    return o + "\"";
}

struct Record {
    std::string peer, scene, mode, ends, status, reason;
    double margin_mm = 0;
    unsigned seed = 0;
    bool ok = false;
    double time_ms = NAN, solve_ms = NAN, simplify_ms = NAN;
    double joint_path_rad = NAN, raw_joint_path_rad = NAN, min_clearance_mm = NAN, max_tilt_deg = NAN;
    long path_states = 0, checks = 0;
    int path_valid = -1;

    void print() const
    {
        std::string o = "{\"peer\":" + jstr(peer) + ",\"scene\":" + jstr(scene) +
                        ",\"mode\":" + jstr(mode) + ",\"margin_mm\":" + jnum(margin_mm) +
                        ",\"seed\":" + std::to_string(seed) + ",\"ends\":" + jstr(ends) +
                        ",\"ok\":" + (ok ? "true" : "false") + ",\"status\":" + jstr(status);
        if (!reason.empty())
            o += ",\"reason\":" + jstr(reason);
        o += ",\"time_ms\":" + jnum(time_ms) + ",\"solve_ms\":" + jnum(solve_ms) +
             ",\"simplify_ms\":" + jnum(simplify_ms) + ",\"joint_path_rad\":" + jnum(joint_path_rad) +
             ",\"raw_joint_path_rad\":" + jnum(raw_joint_path_rad) +
             ",\"path_states\":" + std::to_string(path_states) +
             ",\"min_clearance_mm\":" + jnum(min_clearance_mm) +
             ",\"max_tool_tilt_deg\":" + jnum(max_tilt_deg) + ",\"path_valid\":" +
             (path_valid < 0 ? "null"
              : path_valid   ? "true"
                             : "false") +
             ",\"checks\":" + std::to_string(checks) + "}";
        std::puts(o.c_str());
        std::fflush(stdout);
    }
};

double joint_distance(const double *a, const double *b)
{
    double s = 0.0;
    for (int j = 0; j < kJoints; j++)
        s += (a[j] - b[j]) * (a[j] - b[j]);
    return std::sqrt(s);
}

// Measures a path given as states every <= resolution (the caller's job).
void measure(arm_world::World &w, const std::vector<Joints> &states, Record &r)
{
    r.path_states = (long)states.size();
    r.joint_path_rad = 0.0;
    r.min_clearance_mm = INFINITY;
    r.max_tilt_deg = 0.0;
    bool valid = true;
    for (size_t i = 0; i < states.size(); i++) {
        if (i)
            r.joint_path_rad += joint_distance(states[i - 1].data(), states[i].data());
        r.min_clearance_mm = std::min(r.min_clearance_mm, w.clearance(states[i].data()));
        r.max_tilt_deg = std::max(r.max_tilt_deg, w.tilt_rad(states[i].data()) * 180.0 / kPi);
        valid = valid && w.within_limits(states[i].data()) && w.valid(states[i].data());
    }
    r.path_valid = valid;
}

// Linear in joint space, states every <= res rad (uwmp's trajectory).
std::vector<Joints> densify(const std::vector<Joints> &wp, double res)
{
    std::vector<Joints> out;
    for (size_t i = 0; i < wp.size(); i++) {
        if (i == 0) {
            out.push_back(wp[0]);
            continue;
        }
        const int n = std::max(1, (int)std::ceil(joint_distance(wp[i - 1].data(), wp[i].data()) / res));
        for (int k = 1; k <= n; k++) {
            Joints q(kJoints);
            for (int j = 0; j < kJoints; j++)
                q[j] = wp[i - 1][j] + (wp[i][j] - wp[i - 1][j]) * k / n;
            out.push_back(q);
        }
    }
    return out;
}

// ---- tool axis straight down ------------------------------------------------

class ToolDown : public ob::Constraint
{
  public:
    ToolDown(const arm_world::World *w, double tol) : ob::Constraint(kJoints, 2, tol), w_(w) {}

    void function(const Eigen::Ref<const Eigen::VectorXd> &x,
                  Eigen::Ref<Eigen::VectorXd> out) const override
    {
        eval(x.data());
        out[0] = z_[0];
        out[1] = z_[1];
    }

    // d z_tool / d q_j = axis_j x z_tool, axis_j the z axis of frame j - 1 (W).
    void jacobian(const Eigen::Ref<const Eigen::VectorXd> &x,
                  Eigen::Ref<Eigen::MatrixXd> out) const override
    {
        eval(x.data());
        for (int j = 0; j < kJoints; j++) {
            const double *a = axis_[j];
            out(0, j) = a[1] * z_[2] - a[2] * z_[1];
            out(1, j) = a[2] * z_[0] - a[0] * z_[2];
        }
    }

  private:
    const arm_world::World *w_;
    mutable double q_[kJoints] = {NAN};
    mutable double z_[3], axis_[kJoints][3];

    // The rotations only (arm_world::World::tool_rotation), cached for the
    // last x: OMPL's projection asks for function and jacobian at one x.
    void eval(const double *x) const
    {
        if (std::equal(x, x + kJoints, q_))
            return;
        std::copy(x, x + kJoints, q_);
        w_->tool_axis(x, z_, axis_);
    }
};

// ---- endpoints ---------------------------------------------------------------

// Valid IK solutions at the tool pose (W), theta3 from 0 outwards in 1 degree steps.
std::vector<Joints> ik_solutions(arm_world::World &w, const double tip_w[3], const double rpy[3])
{
    uwmp_pose_t tool_w, tool_b;
    uwmp_pose_from_xyz_rpy(&tool_w, tip_w, rpy);
    uwmp_pose_mul(&w.w_in_base, &tool_w, &tool_b);
    const int r = w.arm.redundant_joint;
    const double step = kPi / 180.0;
    std::vector<double> t3s = {0.0};
    for (int k = 1; k <= 360; k++)
        for (double sgn : {1.0, -1.0})
            if (sgn * k * step >= w.arm.lower_rad[r] && sgn * k * step <= w.arm.upper_rad[r])
                t3s.push_back(sgn * k * step);
    std::vector<Joints> out;
    for (double t3 : t3s) {
        uwmp_ik_result_t res;
        if (uwmp_ik_solve(&w.arm, &tool_b, t3, nullptr, &res) != UWMP_OK)
            continue;
        for (int s = 0; s < res.count; s++) {
            const double *q = res.solution[s].joints_rad;
            if (w.within_limits(q) && w.valid(q))
                out.emplace_back(q, q + kJoints);
        }
    }
    return out;
}

bool ik_ends(arm_world::World &w, Joints &start, Joints &goal, std::string &why)
{
    const uwmp_request_t &rq = problem.request;
    int32_t sc[3], gc[3];
    if (!uwmp_ws_cube_of_point(&workspace, rq.start_mm, sc) ||
        !uwmp_ws_cube_of_point(&workspace, rq.goal_mm, gc)) {
        why = "start or goal outside the grid";
        return false;
    }
    double sp[3], gp[3];
    uwmp_ws_cube_centre_mm(&workspace, sc, sp);
    uwmp_ws_cube_centre_mm(&workspace, gc, gp);
    if (rq.has_start_joints) {
        start.assign(rq.start_joints, rq.start_joints + kJoints);
    } else {
        std::vector<Joints> s = ik_solutions(w, sp, rq.start_rpy);
        if (s.empty()) {
            why = "no valid IK solution at the start";
            return false;
        }
        start = s[0];
    }
    std::vector<Joints> g = ik_solutions(w, gp, rq.goal_rpy);
    if (g.empty()) {
        why = "no valid IK solution at the goal";
        return false;
    }
    size_t best = 0;
    for (size_t i = 1; i < g.size(); i++)
        if (joint_distance(g[i].data(), start.data()) < joint_distance(g[best].data(), start.data()))
            best = i;
    goal = g[best];
    return true;
}

// ---- one planning run -----------------------------------------------------------

struct Options {
    std::string mode = "rrt";
    double margin_mm = 10.0, time_limit = 1.0, resolution_deg = 0.5, tolerance = 1e-4, range = 0.0;
    int seeds = 3;
    unsigned seed0 = 1;
};

void plan_once(arm_world::World &w, const Options &o, const Joints &qs, const Joints &qg, Record &r)
{
    const double res = o.resolution_deg * kPi / 180.0;
    const bool constrained = o.mode == "tooldown";
    ompl::RNG::setSeed(r.seed);
    auto rvss = std::make_shared<ob::RealVectorStateSpace>(kJoints);
    ob::RealVectorBounds bounds(kJoints);
    for (int j = 0; j < kJoints; j++) {
        bounds.setLow(j, w.arm.lower_rad[j]);
        bounds.setHigh(j, w.arm.upper_rad[j]);
    }
    rvss->setBounds(bounds);
    ob::SpaceInformationPtr si;
    ob::StateSpacePtr space;
    std::shared_ptr<ob::ProjectedStateSpace> css;
    if (constrained) {
        auto con = std::make_shared<ToolDown>(&w, o.tolerance);
        css = std::make_shared<ob::ProjectedStateSpace>(rvss, con);
        css->setDelta(res);
        si = std::make_shared<ob::ConstrainedSpaceInformation>(css);
        space = css;
    } else {
        // Motions checked every res of joint-space (L2) motion.
        rvss->setLongestValidSegmentFraction(res / rvss->getMaximumExtent());
        si = std::make_shared<ob::SpaceInformation>(rvss);
        space = rvss;
    }
    auto values = [constrained](const ob::State *s, double q[kJoints]) {
        if (constrained) {
            const auto &x = *s->as<ob::ConstrainedStateSpace::StateType>();
            for (int j = 0; j < kJoints; j++)
                q[j] = x[j];
        } else {
            const double *v = s->as<ob::RealVectorStateSpace::StateType>()->values;
            for (int j = 0; j < kJoints; j++)
                q[j] = v[j];
        }
    };
    og::SimpleSetup ss(si);
    ss.setStateValidityChecker([&w, values, si](const ob::State *s) {
        double q[kJoints];
        values(s, q);
        return si->satisfiesBounds(s) && w.valid(q);
    });
    ob::ScopedState<> start(space), goal(space);
    if (constrained) {
        Eigen::Map<const Eigen::VectorXd> a(qs.data(), kJoints), b(qg.data(), kJoints);
        start->as<ob::ConstrainedStateSpace::StateType>()->copy(a);
        goal->as<ob::ConstrainedStateSpace::StateType>()->copy(b);
    } else {
        for (int j = 0; j < kJoints; j++) {
            start[j] = qs[j];
            goal[j] = qg[j];
        }
    }
    ss.setStartAndGoalStates(start, goal);
    auto planner = std::make_shared<og::RRTConnect>(si);
    if (o.range > 0)
        planner->setRange(o.range);
    ss.setPlanner(planner);
    ss.setup();
    const long checks0 = w.checks;
    const double t0 = now_ms();
    const ob::PlannerStatus st = ss.solve(o.time_limit);
    const double t1 = now_ms();
    const bool exact = st == ob::PlannerStatus::EXACT_SOLUTION;
    if (exact) {
        r.raw_joint_path_rad = ss.getSolutionPath().length();
        ss.simplifySolution();
    }
    const double t2 = now_ms();
    r.checks = w.checks - checks0;
    r.solve_ms = t1 - t0;
    r.simplify_ms = t2 - t1;
    r.time_ms = t2 - t0;
    r.status = st.asString();
    r.ok = exact;
    if (!exact) {
        r.reason = "no exact solution within the time limit";
        return;
    }
    og::PathGeometric path = ss.getSolutionPath();
    path.interpolate(); // OMPL's motion states: every res (geodesic steps of delta for tooldown)
    std::vector<Joints> states;
    for (ob::State *s : path.getStates()) {
        Joints q(kJoints);
        values(s, q.data());
        states.push_back(q);
    }
    measure(w, states, r);
    if (!r.path_valid) {
        r.ok = false;
        r.reason = "a sample of the final path is invalid";
    }
}

void self_test(arm_world::World &w, int n)
{
    ompl::RNG rng(12345);
    double worst = 0.0, worst_near = 0.0, worst_axis = 0.0;
    int disagree = 0, tested = 0;
    for (int i = 0; i < n; i++) {
        double q[kJoints];
        for (int j = 0; j < kJoints; j++)
            q[j] = rng.uniformReal(w.arm.lower_rad[j], w.arm.upper_rad[j]);
        // The rotation-only FK of the constraint against uwmp's FK.
        uwmp_fk_t f;
        w.fk(q, &f);
        double z[3], axis[kJoints][3], zf[3];
        w.tool_axis(q, z, axis);
        w.tool_z(f, zf);
        for (int k = 0; k < 3; k++) {
            worst_axis = std::max(worst_axis, std::fabs(z[k] - zf[k]));
            for (int j = 0; j < kJoints; j++)
                worst_axis = std::max(worst_axis, std::fabs(axis[j][k] - f.frame[j].r[3 * k + 2]));
        }
        const double a = w.clearance(q), b = w.clearance_reference(q);
        if (b > 200.0)
            continue;
        tested++;
        const double e = std::fabs(std::max(a, 0.0) - std::max(b, 0.0));
        worst = std::max(worst, e);
        if (b < 30.0)
            worst_near = std::max(worst_near, e);
        if ((b > w.margin_mm + 1e-6) != w.valid(q) && std::fabs(b - w.margin_mm) > 1e-3)
            disagree++;
    }
    std::printf("{\"self_test\":true,\"boxes\":%zu,\"postures\":%d,\"within_200mm\":%d,\"fcl_vs_exact_"
                "max_mm\":%.6f,"
                "\"fcl_vs_exact_max_mm_below_30\":%.6f,\"valid_disagreements\":%d,\"tool_axis_vs_fk_"
                "max\":%.3g}\n",
                w.boxes.size(), n, tested, worst, worst_near, disagree, worst_axis);
}

std::string stem_json(const std::string &dir, const std::string &file)
{
    std::string base = file.substr(
        file.find_last_of('/') == std::string::npos ? 0 : file.find_last_of('/') + 1);
    if (base.size() > 8 && base.compare(base.size() - 8, 8, ".problem") == 0)
        base = base.substr(0, base.size() - 8);
    return dir + "/" + base + ".json";
}

const char *kUsage = "usage: uwmp-ompl-arm [--mode rrt|tooldown|eval] [--margin-mm M] [--time-limit S] "
                     "[--seeds K] [--seed0 S]\n"
                     "                     [--resolution-deg D] [--tolerance T] [--range R] [--plan "
                     "FILE.json | --plans DIR]\n"
                     "                     [--ends uwmp|ik] [--self-test N] FILE.problem...\n";

} // namespace

int main(int argc, char **argv)
{
    Options o;
    std::string plan_file, plans_dir, ends = "uwmp";
    int self_test_n = 0;
    std::vector<std::string> files;
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        const bool more = i + 1 < argc;
        if (!std::strcmp(a, "--mode") && more)
            o.mode = argv[++i];
        else if (!std::strcmp(a, "--margin-mm") && more)
            o.margin_mm = std::atof(argv[++i]);
        else if (!std::strcmp(a, "--time-limit") && more)
            o.time_limit = std::atof(argv[++i]);
        else if (!std::strcmp(a, "--seeds") && more)
            o.seeds = std::atoi(argv[++i]);
        else if (!std::strcmp(a, "--seed0") && more)
            o.seed0 = (unsigned)std::strtoul(argv[++i], nullptr, 10);
        else if (!std::strcmp(a, "--resolution-deg") && more)
            o.resolution_deg = std::atof(argv[++i]);
        else if (!std::strcmp(a, "--range") && more)
            o.range = std::atof(argv[++i]);
        else if (!std::strcmp(a, "--tolerance") && more)
            o.tolerance = std::atof(argv[++i]);
        else if (!std::strcmp(a, "--plan") && more)
            plan_file = argv[++i];
        else if (!std::strcmp(a, "--plans") && more)
            plans_dir = argv[++i];
        else if (!std::strcmp(a, "--ends") && more)
            ends = argv[++i];
        else if (!std::strcmp(a, "--self-test") && more)
            self_test_n = std::atoi(argv[++i]);
        else if (!std::strcmp(a, "-h") || !std::strcmp(a, "--help")) {
            std::fputs(kUsage, stdout);
            return 0;
        } else if (a[0] == '-' && a[1] == '-') {
            std::fprintf(stderr, "uwmp-ompl-arm: unknown option %s\n%s", a, kUsage);
            return 2;
        } else
            files.push_back(a);
    }
    if (files.empty() || o.seeds < 1 || o.seed0 < 1 || o.resolution_deg <= 0 || o.time_limit <= 0 ||
        (o.mode != "rrt" && o.mode != "tooldown" && o.mode != "eval") ||
        (ends != "uwmp" && ends != "ik") || (!plan_file.empty() && files.size() != 1)) {
        std::fputs(kUsage, stderr);
        return 2;
    }
    ompl::msg::setLogLevel(ompl::msg::LOG_NONE);
    const std::string peer = o.mode == "eval" ? "uwmp" : "ompl-" + o.mode;

    for (const std::string &file : files) {
        uwmp_parse_error_t perr;
        if (uwmp_problem_load(file.c_str(), &problem, &perr) != 0) {
            char msg[600];
            uwmp_parse_error_format(&perr, msg, sizeof msg);
            std::fprintf(stderr, "%s\n", msg);
            return 2;
        }
        uwmp_fault_t fault;
        if (uwmp_ws_build(&workspace, &problem.scene, nullptr, &fault) != UWMP_OK) {
            std::fprintf(stderr, "%s: %s: %s\n", file.c_str(), fault.field, fault.message);
            return 2;
        }
        arm_world::World w;
        w.build(&workspace, &problem.scene, o.margin_mm);
        if (self_test_n > 0) {
            self_test(w, self_test_n);
            continue;
        }
        Plan plan;
        const std::string pf = !plan_file.empty()   ? plan_file
                               : !plans_dir.empty() ? stem_json(plans_dir, file)
                                                    : "";
        std::string text;
        if (!pf.empty() && read_text(pf, text))
            plan = parse_plan(text);
        const bool uwmp_ok = plan.loaded && plan.status == "ok" && plan.joints.size() >= 2;

        Record base;
        base.peer = peer;
        base.scene = file;
        base.mode = o.mode;
        base.margin_mm = o.margin_mm;
        const double res = o.resolution_deg * kPi / 180.0;

        if (o.mode == "eval") {
            Record r = base;
            r.ends = "uwmp";
            r.seed = 0;
            r.status = plan.loaded ? plan.status : "no plan file";
            r.time_ms = plan.plan_us >= 0 ? plan.plan_us / 1000.0 : NAN;
            if (uwmp_ok) {
                measure(w, densify(plan.joints, res), r);
                r.ok = true;
            } else
                r.reason = plan.loaded ? "uwmp has no plan" : "no plan file";
            r.print();
            continue;
        }

        Joints qs, qg;
        std::string why;
        bool have = false;
        if (ends == "uwmp" && uwmp_ok) {
            qs = plan.joints.front();
            qg = plan.joints.back();
            base.ends = "uwmp";
            have = true;
        } else {
            base.ends = "ik";
            have = ik_ends(w, qs, qg, why);
        }
        if (have && !(w.within_limits(qs.data()) && w.valid(qs.data()))) {
            have = false;
            why = "start posture invalid with this margin";
        }
        if (have && !(w.within_limits(qg.data()) && w.valid(qg.data()))) {
            have = false;
            why = "goal posture invalid with this margin";
        }
        if (have && o.mode == "tooldown") {
            const double tol_deg = o.tolerance * 180.0 / kPi;
            if (w.tilt_rad(qs.data()) * 180.0 / kPi > tol_deg ||
                w.tilt_rad(qg.data()) * 180.0 / kPi > tol_deg) {
                have = false;
                why = "start or goal tool axis not straight down";
            }
        }
        for (int k = 0; k < o.seeds; k++) {
            Record r = base;
            r.seed = o.seed0 + (unsigned)k;
            if (!have) {
                r.status = "no ends";
                r.reason = why;
                r.print();
                continue;
            }
            plan_once(w, o, qs, qg, r);
            r.print();
        }
    }
    return 0;
}
