// arm_world.h: the arm and its obstacles for the whole-arm peers (issue 12;
// benchmark only, used by tools/peers/ompl_arm.cpp).
//
// The same world as uwmp's: the problem file is read by uwmp's own parser,
// the obstacle cubes are those of uwmp's workspace (uwmp_ws_build: a box
// marks every cube whose interior it overlaps; boxes outside the grid mark
// nothing), and the arm is uwmp's PA-10 model (uwmp_arm_default_pa10: DH,
// joint limits, link radii) with uwmp's forward kinematics.
//
//   obstacles  the obstacle cubes, merged greedily into disjoint axis-aligned
//              boxes (runs along x, then rows along y, then slabs along z;
//              the union is exactly the cube set), one fcl::Box each, in a
//              fcl::DynamicAABBTreeCollisionManager
//   arm        the model's four link vectors as fcl::Capsule (segment between
//              consecutive link points, the model's radius)
//   valid(q)   no link capsule, inflated by margin_mm, touches a box; i.e.
//              every link surface keeps more than margin_mm from every cube
//   clearance  the smallest FCL distance from a link capsule (own radius) to
//              a box, mm (<= 0 when in contact)
//   tilt       the angle between the tool z axis and world -z
#ifndef UWMP_TOOLS_ARM_WORLD_H
#define UWMP_TOOLS_ARM_WORLD_H

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <memory>
#include <vector>

#include <Eigen/Geometry>
#include <fcl/broadphase/broadphase_dynamic_AABB_tree.h>
#include <fcl/broadphase/default_broadphase_callbacks.h>
#include <fcl/geometry/shape/box.h>
#include <fcl/geometry/shape/capsule.h>
#include <fcl/narrowphase/collision_object.h>

// uwmp's headers are C11 without C++ guards (include/ is not ours to edit):
// map C11's _Static_assert to C++'s and give them C linkage here.
#define _Static_assert static_assert
extern "C" {
#include "uwmp/uwmp.h"
}
#undef _Static_assert

namespace arm_world
{

constexpr double kPi = 3.14159265358979323846;
constexpr int kJoints = 7;
constexpr int kLinks = UWMP_ARM_LINKS;

struct Box {
    double lo[3], hi[3]; // W, mm
};

// Greedy merge of the workspace's obstacle cubes into disjoint boxes whose
// union is exactly the cube set.
inline std::vector<Box> obstacle_boxes(const uwmp_workspace_t *ws)
{
    std::vector<Box> out;
    const int32_t nx = ws->field_dims[0], ny = ws->field_dims[1], nz = ws->field_dims[2];
    if (nx <= 0 || ny <= 0 || nz <= 0 || ws->num_cubes == 0)
        return out;
    const int64_t cells = (int64_t)nx * ny * nz;
    std::vector<uint8_t> todo((size_t)cells, 0);
    for (int64_t i = 0; i < cells; i++)
        todo[(size_t)i] = uwmp_ws_cell_is_obstacle(ws->cell[i]);
    auto at = [&](int32_t x, int32_t y, int32_t z) -> uint8_t & {
        return todo[(size_t)(((int64_t)z * ny + y) * nx + x)];
    };
    const double c = ws->cube_mm;
    for (int32_t z = 0; z < nz; z++)
        for (int32_t y = 0; y < ny; y++)
            for (int32_t x = 0; x < nx; x++) {
                if (!at(x, y, z))
                    continue;
                int32_t x1 = x;
                while (x1 + 1 < nx && at(x1 + 1, y, z))
                    x1++;
                int32_t y1 = y;
                for (;;) {
                    if (y1 + 1 >= ny)
                        break;
                    bool full = true;
                    for (int32_t i = x; i <= x1 && full; i++)
                        full = at(i, y1 + 1, z);
                    if (!full)
                        break;
                    y1++;
                }
                int32_t z1 = z;
                for (;;) {
                    if (z1 + 1 >= nz)
                        break;
                    bool full = true;
                    for (int32_t j = y; j <= y1 && full; j++)
                        for (int32_t i = x; i <= x1 && full; i++)
                            full = at(i, j, z1 + 1);
                    if (!full)
                        break;
                    z1++;
                }
                for (int32_t k = z; k <= z1; k++)
                    for (int32_t j = y; j <= y1; j++)
                        for (int32_t i = x; i <= x1; i++)
                            at(i, j, k) = 0;
                const int32_t lo[3] = {ws->field_lo[0] + x, ws->field_lo[1] + y, ws->field_lo[2] + z};
                const int32_t hi[3] = {ws->field_lo[0] + x1, ws->field_lo[1] + y1, ws->field_lo[2] + z1};
                Box b;
                for (int a = 0; a < 3; a++) {
                    b.lo[a] = lo[a] * c;
                    b.hi[a] = (hi[a] + 1) * c;
                }
                out.push_back(b);
            }
    return out;
}

// Distance from point p to a box, mm.
inline double point_box_distance(const double p[3], const Box &b)
{
    double s = 0.0;
    for (int a = 0; a < 3; a++) {
        const double g = p[a] < b.lo[a] ? b.lo[a] - p[a] : (p[a] > b.hi[a] ? p[a] - b.hi[a] : 0.0);
        s += g * g;
    }
    return std::sqrt(s);
}

// Segment-to-box distance by golden-section search on the (convex) distance
// along the segment: an FCL-independent reference for --self-test.
inline double segment_box_distance(const double p0[3], const double p1[3], const Box &b)
{
    auto d = [&](double t) {
        const double p[3] = {p0[0] + t * (p1[0] - p0[0]), p0[1] + t * (p1[1] - p0[1]),
                             p0[2] + t * (p1[2] - p0[2])};
        return point_box_distance(p, b);
    };
    const double g = (std::sqrt(5.0) - 1.0) / 2.0;
    double lo = 0.0, hi = 1.0, x1 = hi - g * (hi - lo), x2 = lo + g * (hi - lo);
    double f1 = d(x1), f2 = d(x2);
    for (int it = 0; it < 90; it++) {
        if (f1 < f2) {
            hi = x2;
            x2 = x1;
            f2 = f1;
            x1 = hi - g * (hi - lo);
            f1 = d(x1);
        } else {
            lo = x1;
            x1 = x2;
            f1 = f2;
            x2 = lo + g * (hi - lo);
            f2 = d(x2);
        }
    }
    return std::min({d(0.0), d(1.0), f1, f2});
}

class World
{
  public:
    uwmp_arm_t arm;
    uwmp_pose_t base_in_w, w_in_base;
    std::vector<Box> boxes;
    double margin_mm = 0.0;
    long checks = 0;                            // valid() calls
    long distances = 0;                         // clearance() calls
    fcl::GJKSolverType solver = fcl::GST_INDEP; // of the distance queries

    // ws and scene must outlive nothing here: the boxes are copied.
    void build(const uwmp_workspace_t *ws, const uwmp_scene_t *scene, double margin)
    {
        uwmp_arm_default_pa10(&arm);
        uwmp_pose_from_xyz_rpy(&base_in_w, scene->base_pose, scene->base_pose + 3);
        uwmp_pose_inverse(&base_in_w, &w_in_base);
        margin_mm = margin;
        boxes = obstacle_boxes(ws);
        objects_.clear();
        manager_ = std::make_unique<fcl::DynamicAABBTreeCollisionManagerd>();
        for (const Box &b : boxes) {
            auto shape = std::make_shared<fcl::Boxd>(b.hi[0] - b.lo[0], b.hi[1] - b.lo[1],
                                                     b.hi[2] - b.lo[2]);
            fcl::Transform3d tf = fcl::Transform3d::Identity();
            tf.translation() = Eigen::Vector3d(0.5 * (b.lo[0] + b.hi[0]), 0.5 * (b.lo[1] + b.hi[1]),
                                               0.5 * (b.lo[2] + b.hi[2]));
            objects_.push_back(std::make_unique<fcl::CollisionObjectd>(shape, tf));
        }
        std::vector<fcl::CollisionObjectd *> raw;
        for (auto &o : objects_)
            raw.push_back(o.get());
        manager_->registerObjects(raw);
        manager_->setup();
        // The link lengths are those of the zero pose (rigid links).
        const double q0[kJoints] = {0, 0, 0, 0, 0, 0, 0};
        uwmp_fk_t fk;
        uwmp_arm_fk(&arm, q0, &base_in_w, &fk);
        for (int m = 0; m < kLinks; m++) {
            const double *a = fk.point_mm[m], *b = fk.point_mm[m + 1];
            length_[m] = std::sqrt((b[0] - a[0]) * (b[0] - a[0]) + (b[1] - a[1]) * (b[1] - a[1]) +
                                   (b[2] - a[2]) * (b[2] - a[2]));
            auto inflated = std::make_shared<fcl::Capsuled>(arm.link_radius_mm[m] + margin_mm,
                                                            length_[m]);
            auto own = std::make_shared<fcl::Capsuled>(arm.link_radius_mm[m], length_[m]);
            check_[m] = std::make_unique<fcl::CollisionObjectd>(inflated);
            dist_[m] = std::make_unique<fcl::CollisionObjectd>(own);
        }
    }

    void fk(const double q[kJoints], uwmp_fk_t *out) const
    {
        uwmp_arm_fk(&arm, q, &base_in_w, out);
    }

    bool within_limits(const double q[kJoints]) const
    {
        return uwmp_arm_first_outside_limits(&arm, q) < 0;
    }

    bool valid(const double q[kJoints])
    {
        checks++;
        uwmp_fk_t f;
        fk(q, &f);
        return valid_fk(f);
    }

    bool valid_fk(const uwmp_fk_t &f)
    {
        if (objects_.empty())
            return true;
        for (int m = 0; m < kLinks; m++) {
            place(check_[m].get(), f.point_mm[m], f.point_mm[m + 1]);
            fcl::DefaultCollisionData<double> data;
            manager_->collide(check_[m].get(), &data, fcl::DefaultCollisionFunction);
            if (data.result.isCollision())
                return false;
        }
        return true;
    }

    // Smallest link-surface-to-cube distance, mm (FCL distance, own radii);
    // 1e9 without obstacles. link_out: the link that attains it.
    double clearance(const double q[kJoints], int *link_out = nullptr)
    {
        distances++;
        uwmp_fk_t f;
        fk(q, &f);
        double best = 1e9;
        int link = -1;
        if (objects_.empty())
            return best;
        for (int m = 0; m < kLinks; m++) {
            place(dist_[m].get(), f.point_mm[m], f.point_mm[m + 1]);
            fcl::DefaultDistanceData<double> data;
            data.request.gjk_solver_type = solver;
            manager_->distance(dist_[m].get(), &data, fcl::DefaultDistanceFunction);
            const double d = std::max(0.0, data.result.min_distance); // FCL: -1 in contact
            if (d < best) {
                best = d;
                link = m;
            }
        }
        if (link_out)
            *link_out = link;
        return best;
    }

    // The same by exact segment-to-box distances (no FCL), for --self-test.
    double clearance_reference(const double q[kJoints])
    {
        uwmp_fk_t f;
        fk(q, &f);
        double best = 1e9;
        for (int m = 0; m < kLinks; m++)
            for (const Box &b : boxes)
                best = std::min(best, segment_box_distance(f.point_mm[m], f.point_mm[m + 1], b) -
                                          arm.link_radius_mm[m]);
        return best;
    }

    // The tool z axis in W.
    void tool_z(const uwmp_fk_t &f, double z[3]) const
    {
        const double *r = f.frame[f.num_frames - 1].r;
        z[0] = r[2];
        z[1] = r[5];
        z[2] = r[8];
    }

    // Angle of the tool axis from straight down, rad.
    double tilt_rad(const double q[kJoints]) const
    {
        uwmp_fk_t f;
        fk(q, &f);
        double z[3];
        tool_z(f, z);
        return std::acos(std::max(-1.0, std::min(1.0, -z[2])));
    }

    // The tool z axis in W and the joint axes in W (axis[j]: the z axis of
    // frame j, about which joint j + 1 turns), from the rotations alone:
    // R = R_base * prod(Rz(theta_i) Rx(alpha_i)) * R_tool (standard DH; the
    // translations do not turn anything).
    void tool_axis(const double q[kJoints], double z[3], double axis[kJoints][3]) const
    {
        double r[9];
        std::copy(base_in_w.r, base_in_w.r + 9, r);
        for (int j = 0; j < kJoints; j++) {
            axis[j][0] = r[2];
            axis[j][1] = r[5];
            axis[j][2] = r[8];
            const double ct = std::cos(q[j]), st = std::sin(q[j]);
            const double ca = std::cos(arm.dh[j].alpha_rad), sa = std::sin(arm.dh[j].alpha_rad);
            // Rz(t) Rx(a) = [ct, -st ca, st sa; st, ct ca, -ct sa; 0, sa, ca]
            const double m[9] = {ct, -st * ca, st * sa, st, ct * ca, -ct * sa, 0.0, sa, ca};
            mul3(r, m);
        }
        mul3(r, arm.tool.r);
        z[0] = r[2];
        z[1] = r[5];
        z[2] = r[8];
    }

  private:
    static void mul3(double a[9], const double b[9])
    {
        double o[9];
        for (int i = 0; i < 3; i++)
            for (int k = 0; k < 3; k++)
                o[3 * i + k] = a[3 * i] * b[k] + a[3 * i + 1] * b[3 + k] + a[3 * i + 2] * b[6 + k];
        std::copy(o, o + 9, a);
    }

    std::vector<std::unique_ptr<fcl::CollisionObjectd>> objects_;
    std::unique_ptr<fcl::DynamicAABBTreeCollisionManagerd> manager_;
    std::unique_ptr<fcl::CollisionObjectd> check_[kLinks], dist_[kLinks];
    double length_[kLinks] = {0, 0, 0, 0};

    // fcl::Capsule lies along its local z axis, centred at the origin.
    void place(fcl::CollisionObjectd *o, const double a[3], const double b[3]) const
    {
        const Eigen::Vector3d pa(a[0], a[1], a[2]), pb(b[0], b[1], b[2]);
        const Eigen::Vector3d d = pb - pa;
        fcl::Transform3d tf = fcl::Transform3d::Identity();
        tf.translation() = 0.5 * (pa + pb);
        const double n = d.norm();
        if (n > 1e-12)
            tf.linear() =
                Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), d / n).toRotationMatrix();
        o->setTransform(tf);
        o->computeAABB();
    }
};

} // namespace arm_world

#endif // UWMP_TOOLS_ARM_WORLD_H
