/* The tool's orientation along the path: spherical linear interpolation
 * from start_rpy to goal_rpy (the shortest way), and the rpy triple of a
 * waypoint written back the way it was asked for. Rotation matrices are
 * row-major; rpy is URDF roll-pitch-yaw (arm.h), rad. */
#ifndef UWMP_TOOL_POSE_H
#define UWMP_TOOL_POSE_H

#include "uwmp/arm.h"

/* Rotation (row-major) <-> unit quaternion (w, x, y, z). */
void uwmp_quat_of_rotation(const double r[9], double q[4]);
void uwmp_rotation_of_quat(const double q[4], double r[9]);

/* The tool rotation at fraction s in [0, 1] of the path: slerp from the
 * rotation of start_rpy to that of goal_rpy, so the tool turns at a
 * constant rate per waypoint. */
void uwmp_tool_rotation(const double start_rpy[3], const double goal_rpy[3], double s, double rot[9]);

/* The rpy of pose's rotation, as the one of its two equivalent triples,
 * each angle wrapped, nearest the straight blend of start_rpy and goal_rpy
 * at s: a constant posture comes back exactly as it was given. */
void uwmp_tool_rpy_near(const uwmp_pose_t *pose, const double start_rpy[3], const double goal_rpy[3],
                        double s, double rpy[3]);

#endif /* UWMP_TOOL_POSE_H */
