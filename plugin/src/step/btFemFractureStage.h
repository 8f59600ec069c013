#ifndef BT_FEM_FRACTURE_STAGE_H
#define BT_FEM_FRACTURE_STAGE_H

// The substep's last FEM stage: fracture (btFemFracture.h). It runs on the committed state, after
// contact and the volume constraint, so the stress it reads is the one the substep ended with.

#include "BulletFEM/btFemBody.h"
#include "BulletFEM/btFemFracture.h"

#include <vector>

/// Checks every body that can fracture (in id order) and splits those whose tets reached their
/// toughness, at most btFemSolverSettings::m_maxFracturesPerSubstep times a body. Appends an event
/// per split to `events`; returns the bodies whose topology changed (their contact caches are stale).
std::vector<btFemBody*> btFemFractureBodies(const std::vector<btFemBody*>& bodies, double time, long substep, std::vector<btFemFractureEvent>& events);

#endif
