/* The tool's orientation along the path (tool_pose.h). */
#include <math.h>

#include "uwmp/tool_pose.h"

#define PI 3.14159265358979323846

/* Rotation matrix (row-major) to a unit quaternion (w, x, y, z). */
void uwmp_quat_of_rotation(const double r[9], double q[4])
{
    const double tr = r[0] + r[4] + r[8];
    if (tr > 0.0) {
        const double s = 2.0 * sqrt(tr + 1.0);
        q[0] = 0.25 * s;
        q[1] = (r[7] - r[5]) / s;
        q[2] = (r[2] - r[6]) / s;
        q[3] = (r[3] - r[1]) / s;
    } else if (r[0] > r[4] && r[0] > r[8]) {
        const double s = 2.0 * sqrt(1.0 + r[0] - r[4] - r[8]);
        q[0] = (r[7] - r[5]) / s;
        q[1] = 0.25 * s;
        q[2] = (r[1] + r[3]) / s;
        q[3] = (r[2] + r[6]) / s;
    } else if (r[4] > r[8]) {
        const double s = 2.0 * sqrt(1.0 + r[4] - r[0] - r[8]);
        q[0] = (r[2] - r[6]) / s;
        q[1] = (r[1] + r[3]) / s;
        q[2] = 0.25 * s;
        q[3] = (r[5] + r[7]) / s;
    } else {
        const double s = 2.0 * sqrt(1.0 + r[8] - r[0] - r[4]);
        q[0] = (r[3] - r[1]) / s;
        q[1] = (r[2] + r[6]) / s;
        q[2] = (r[5] + r[7]) / s;
        q[3] = 0.25 * s;
    }
}

void uwmp_rotation_of_quat(const double q[4], double r[9])
{
    const double w = q[0], x = q[1], y = q[2], z = q[3];
    r[0] = 1 - 2 * (y * y + z * z);
    r[1] = 2 * (x * y - w * z);
    r[2] = 2 * (x * z + w * y);
    r[3] = 2 * (x * y + w * z);
    r[4] = 1 - 2 * (x * x + z * z);
    r[5] = 2 * (y * z - w * x);
    r[6] = 2 * (x * z - w * y);
    r[7] = 2 * (y * z + w * x);
    r[8] = 1 - 2 * (x * x + y * y);
}

/* The tool posture at fraction s of the path: spherical linear
 * interpolation from the start rotation to the goal rotation (the
 * shortest way), so the tool turns at a constant rate per waypoint. */
void uwmp_tool_rotation(const double start_rpy[3], const double goal_rpy[3], double s, double rot[9])
{
    uwmp_pose_t a, b;
    static const double origin[3] = {0, 0, 0};
    uwmp_pose_from_xyz_rpy(&a, origin, start_rpy);
    uwmp_pose_from_xyz_rpy(&b, origin, goal_rpy);
    double qa[4], qb[4], q[4];
    uwmp_quat_of_rotation(a.r, qa);
    uwmp_quat_of_rotation(b.r, qb);
    double dot = qa[0] * qb[0] + qa[1] * qb[1] + qa[2] * qb[2] + qa[3] * qb[3];
    if (dot < 0.0) {
        dot = -dot;
        for (int k = 0; k < 4; k++)
            qb[k] = -qb[k];
    }
    double wa = 1.0 - s, wb = s;
    if (dot < 0.9995) {
        const double th = acos(dot);
        wa = sin((1.0 - s) * th) / sin(th);
        wb = sin(s * th) / sin(th);
    }
    double n = 0.0;
    for (int k = 0; k < 4; k++) {
        q[k] = wa * qa[k] + wb * qb[k];
        n += q[k] * q[k];
    }
    for (int k = 0; k < 4; k++)
        q[k] /= sqrt(n);
    uwmp_rotation_of_quat(q, rot);
}

static double wrap_near(double a, double ref)
{
    while (a - ref > PI)
        a -= 2.0 * PI;
    while (a - ref < -PI)
        a += 2.0 * PI;
    return a;
}

/* The rpy of a rotation, as the one of its two equivalent triples, each
 * angle wrapped, that lies nearest the straight blend of start_rpy and
 * goal_rpy: a constant posture comes back exactly as it was given. */
void uwmp_tool_rpy_near(const uwmp_pose_t *pose, const double start_rpy[3], const double goal_rpy[3],
                        double s, double rpy[3])
{
    double ref[3], a[3], b[3];
    for (int k = 0; k < 3; k++)
        ref[k] = start_rpy[k] + s * (goal_rpy[k] - start_rpy[k]);
    uwmp_pose_rpy(pose, a);
    b[0] = a[0] + PI;
    b[1] = PI - a[1];
    b[2] = a[2] + PI;
    double da = 0.0, db = 0.0;
    for (int k = 0; k < 3; k++) {
        a[k] = wrap_near(a[k], ref[k]);
        b[k] = wrap_near(b[k], ref[k]);
        da += fabs(a[k] - ref[k]);
        db += fabs(b[k] - ref[k]);
    }
    for (int k = 0; k < 3; k++) {
        const double v = da <= db ? a[k] : b[k];
        rpy[k] = fabs(v - ref[k]) < 1e-9 ? ref[k] : v;
    }
}
