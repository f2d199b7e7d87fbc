/* uwmp: the umbrella header. Each module has its own header; this one
 * includes them all. */
#ifndef UWMP_UWMP_H
#define UWMP_UWMP_H

#include "uwmp/config.h"
#include "uwmp/version.h"
#include "uwmp/error.h"
#include "uwmp/version.h"
#include "uwmp/rng.h"
#include "uwmp/scene.h"
#include "uwmp/request.h"
#include "uwmp/workspace.h"
#include "uwmp/clock.h"
#include "uwmp/ga.h"
#include "uwmp/path.h"
#include "uwmp/linalg.h"
#include "uwmp/arm.h"
#include "uwmp/ik.h"
#include "uwmp/urdf.h"
#include "uwmp/collide.h"
#include "uwmp/drag.h"
#include "uwmp/posture.h"
#include "uwmp/planner.h"
#include "uwmp/problem_io.h"
#include "uwmp/trajectory_json.h"

#endif /* UWMP_UWMP_H */
