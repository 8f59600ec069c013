#ifndef BULLETFEM_DEMOS_SCENE_START_CHECK_H
#define BULLETFEM_DEMOS_SCENE_START_CHECK_H

#include "SceneWorld.h"

/// Throws btFemError naming the scene file, the robot and the other body when the robot starts
/// inside another body: one of its nodes more than `tolerance` (m) inside an FEM obstacle or a
/// rigid body, or an obstacle's node that deep inside the robot. Planning and simulating such
/// a start would only report the symptoms (a blocked start, a deep penetration) afterwards.
void checkRobotStartsFree(SceneWorld& world, double tolerance);

/// The robot's size for the penetration check: the diagonal of its rest shape's bounding box,
/// which no deformation during the run changes.
double robotRestSize(const btFemBody& robot);

/// The penetration limit of a scene (m): 1e-3 of the smallest robot's rest size, since it must
/// hold for each robot. The start check's tolerance and a run's penetration check.
double scenePenetrationLimit(SceneWorld& world);

#endif
