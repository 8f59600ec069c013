#ifndef BT_FEM_CONTACT_IMPACT_H
#define BT_FEM_CONTACT_IMPACT_H

// Body-level stages for fast approach:
// - Rollback: a pair whose contact would need a node correction larger than a fraction of the
//   element size (a fast body that went deep or through in one substep) is moved back along its
//   own substep motion to just before the time of impact, so it keeps its shape instead of being
//   squashed onto the surface.
// - Impact / rigid-mode contact: a pair whose best-fit rigid motions approach faster than a threshold at the contact
//   collides as bodies: one rigid-mode impulse (translation + rotation of each body's velocity
//   field, so no strain) with the pair's restitution. The split of kinetic energy into the rigid
//   mode and the rest makes this exact: the rigid part changes as in a rigid collision with
//   e <= 1, the deformation part not at all, so no energy is added. Bodies with fixed nodes
//   have no rigid mode and count as infinitely heavy..

#include "btFemContactPairs.h"
#include "btFemContactTypes.h"

#include <vector>

/// Rolls back bodies with deep crossing contacts; returns how many bodies moved. A pair that
/// already touched at the start of the substep (time of impact near 0) is projected instead.
int btFemRollbackDeepContacts(std::vector<btFemContactBody>& bodies, const std::vector<btFemContact>& contacts, double rollbackRatio);

/// Body-level impacts (one rigid-mode impulse per pair that approaches faster than the
/// threshold, with the pair's restitution; not carried into the next solve). Returns their number.
int btFemApplyImpacts(std::vector<btFemContactBody>& bodies, const std::vector<btFemContact>& contacts, const std::vector<btFemBodyPair>& pairs,
					  double velocityThreshold);

/// Sequential impulses on the bodies' rigid modes: every contact as between rigid bodies
/// (inelastic normal, accumulated impulse >= 0, Coulomb friction), continuing the contacts'
/// accumulators. This carries a sustained reaction through the whole body at once (the node
/// stage then handles what deformation adds), and its impulses become next substep's warm
/// forces. Returns the sweeps used.
int btFemSolveRigidModeContacts(std::vector<btFemContactBody>& bodies, std::vector<btFemContact>& contacts, int iterations);

#endif
