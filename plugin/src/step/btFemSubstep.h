#ifndef BT_FEM_SUBSTEP_H
#define BT_FEM_SUBSTEP_H

// The FEM part of one substep as a list of stages over one btFemStepContext (the Box2D v3
// b2StepContext idea). btFemDynamicsWorld runs them in this order, checking for faults between
// them; data moves down the list only:
//
//   gatherBodies     start state of every stepped body
//   predict          each body's step system A dv = b and its own solution (no contact; with
//                    m_startFromTrend a body solved in contact last substep starts from its trend)
//   limitRigidMotion dynamic rigid bodies stop short of FEM surfaces (Bullet moved them first)
//   findBodyPairs    Bullet's broadphase over the swept motion: which bodies may touch
//   guardInversion   bodies whose own solution nearly inverts a tet join the solve too
//   solveContact     Newton with barriers over the bodies in contact (btFemContactNewton.h)
//   commit           v += dv, x += h v; the solution becomes the next warm start
//   constraints      volume projection, holding the nodes in contact
//
// The public API sees the world, bodies, settings and stats, never a stage.

#include "btFemStepContext.h"

#include <memory>
#include <unordered_map>

/// Boundary trees and solver scratch of the FEM bodies, kept across substeps, keyed by stable body id.
using btFemSurfaceCache = std::unordered_map<unsigned long, std::unique_ptr<btFemBodyContactCache>>;

void btFemGatherBodies(btFemStepContext& ctx, const std::vector<btFemBody*>& bodies, btFemSurfaceCache& surfaces);
void btFemPredict(btFemStepContext& ctx);
/// Fills ctx.m_pairs and m_rigids, marks the bodies in contact; returns true when the set of
/// bodies in contact grew (a later round after solveContact moved a body near a new one).
bool btFemFindBodyPairs(btFemStepContext& ctx);
/// Dynamic rigid bodies were integrated by Bullet before the FEM step, unaware of FEM bodies: each
/// one's motion from its start pose is cut short where it would bring an FEM surface node closer
/// than m_ccdKeep of its start distance (conservative advancement). Its velocity stays: the FEM
/// solve starts collision-free and the reaction impulse takes the approach out of it.
void btFemLimitRigidMotion(btFemStepContext& ctx, const std::vector<std::pair<btRigidBody*, btTransform>>& start);
/// Marks for the coupled solve every body whose own solution brings a tet near inversion
/// (btFemInversionBarrier.h): the solve's barrier keeps it from inverting, contact or not; and
/// every volume-constrained body it leaves far off its volume (btFemVolumeTerm.h).
/// Returns true when it marked one.
bool btFemGuardInversion(btFemStepContext& ctx);
/// The pose on the way from T0 to T1 where rb stops short of the FEM surface nodes and of the
/// static / kinematic objects of its btFemRigidPairs (conservative advancement, m_ccdKeep).
btTransform btFemLimitRigidPose(const btFemStepContext& ctx, const btRigidBody& rb, const btTransform& T0, const btTransform& T1);
/// A dynamic rigid body of the contact solve (in ctx.m_rigids) gets its contacts with static and
/// kinematic objects of convex shape solved there too (btFemRigidContacts.cpp): fills
/// ctx.m_rigidPairs, and for each pair new this substep takes Bullet's contact impulses of that
/// pair out of the body's velocity and pose and limits its motion again. True when a pair was added.
bool btFemTakeOverRigidContacts(btFemStepContext& ctx);
/// The objects rigid body rb may touch: its broadphase overlaps and the contact manifolds Bullet
/// made for it this substep, in world order.
std::vector<const btCollisionObject*> btFemRigidNeighbours(btDiscreteDynamicsWorld& world, const btRigidBody& rb);
/// Whether the contact of two dynamic rigid bodies can be a term of the solve
/// (btFemRigidRigidTerm.h): both collide, both have a convex signed distance, one has corner points.
bool btFemDynamicPairSolvable(const btRigidBody& a, const btRigidBody& b);
/// Smallest btFemRigidCornerMotionBound of rb's corners over its btFemRigidPairs; `normal` gets
/// the other object's outward normal at the limiting corner (the way back for the body).
double btFemRigidPairMotionBound(const btFemStepContext& ctx, const btRigidBody& rb, const btTransform& T0, const btTransform& T1, Eigen::Vector3d& normal);
/// btFemSolveContact (btFemContactNewton.h), repeated while a solved body reaches a new one.
void btFemSolveContactRounds(btFemStepContext& ctx);
void btFemCommit(btFemStepContext& ctx);
void btFemApplyConstraints(btFemStepContext& ctx);

#endif
