#ifndef SCENE_PROFILE_H
#define SCENE_PROFILE_H

#include <nlohmann/json.hpp>

class btFemDynamicsWorld;

/// metrics.json's `simulation.stages` (femplan run --profile, issue 33): where a run's physics
/// time went, from the world's profile (btFemDynamicsWorld::getProfile, summed over the run's
/// substeps). `seconds` splits `physics` (the stepSimulation calls' wall time) into stages that
/// do not overlap; `counts` has the work behind them; `per_substep` the same divided by the
/// substeps. ownCgIterations: the bodies' own CG iterations summed over the run.
nlohmann::json sceneStageProfile(const btFemDynamicsWorld& world, double physicsSeconds, long ownCgIterations);

#endif
