#ifndef BT_FEM_CONTACT_NEWTON_H
#define BT_FEM_CONTACT_NEWTON_H

// The coupled contact solve of one substep: Newton on the incremental potential of every body in
// contact at once,
//   Phi(dv) = sum_bodies (1/2 dv^T A dv - b^T dv) + sum_pairs kappa b(d(x)) + friction,
//   x = x0 + h (v0 + dv),
// where A dv = b is each body's backward Euler system (linearised at the start of
// the substep through each tet's material kernel; re-linearised where the iterate moves far from
// it) and b(d) the IPC log barrier on every vertex-face and vertex-rigid distance.
// Each Newton direction solves (A + h^2 sum kappa b'' J J^T + friction) delta = -grad Phi by a
// matrix-free PCG over the stacked unknowns of all bodies in contact (cross-body blocks come from
// the contact terms), and the line search is bounded by additive CCD on every candidate pair of
// the step, so no iterate ever has a pair at distance <= 0: intersection-free by construction.
// Friction is Coulomb, smoothed below m_frictionVelocity and lagged (normal force and tangent
// plane frozen per Newton iteration), as in IPC.

#include "btFemStepContext.h"

/// Solves every body with m_inContact together; writes their m_deltaV, m_x, m_contactNodes and
/// ctx.m_stats, and applies the reaction impulses to dynamic rigid bodies.
void btFemSolveContact(btFemStepContext& ctx);

#endif
