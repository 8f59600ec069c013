#ifndef BULLET_FEM_PLANNER_H
#define BULLET_FEM_PLANNER_H

/// Umbrella header: the guide-path planner and the path follower (BulletFEM::Planner).
#include "btFemObstacleShrinker.h"
#include "btFemShrunkObstacle.h"
#include "btFemSheetCrossing.h"
#include "btFemObstacleProbes.h"
#include "btFemProbeDeformationField.h"
#include "btFemRigidObstacle.h"
#include "btFemPenaltyRegion.h"
#include "btFemControlNode.h"
#include "btFemGuidePath.h"
#include "btFemGuidePathPlanner.h"
#include "btFemHeuristicDeformationField.h"
#include "btFemPathFollower.h"
#include "btFemMultiRobotPlanner.h"

#endif
