#ifndef BT_FEM_CONTACT_CANDIDATES_H
#define BT_FEM_CONTACT_CANDIDATES_H

// Candidate barrier terms of a motion: every primitive pair of the context's body pairs whose
// bounds, swept from the iterate x to x + displacement and grown by the pair's dhat, overlap.
// Any pair that comes within dhat anywhere along the motion is among them, so a line search on
// the motion never meets a pair it has not seen.

#include "contact/btFemContactPrimitive.h"

#include <vector>

/// Fills `out` (sorted by kind, bodies, features: the same motion gives the same list).
/// `displacement` has one entry per stage body (empty: the body does not move), then one per
/// stage rigid body (6: translation, rotation vector; empty: it does not move).
void btFemFindCandidates(btFemStepContext& ctx, const std::vector<Eigen::VectorXd>& displacement, std::vector<btFemContactPrimitive>& out);

/// Where every FEM node may be over the motions a candidate set is to cover: node i of stage
/// body b stays in [m_lo[b].segment<3>(3i), m_hi[b].segment<3>(3i)]. A set found for these
/// bounds holds every pair that comes within dhat anywhere inside them, so it serves any later
/// motion that stays inside (btFemBoundsCover), without a new search.
struct btFemCandidateBounds
{
	std::vector<Eigen::VectorXd> m_lo;  ///< per stage body: lower corner of each node's box (empty: the body's m_x)
	std::vector<Eigen::VectorXd> m_hi;  ///< per stage body: upper corner
};

/// Bounds of the motion x -> x + displacement of the bodies in contact, each node's box grown by
/// `margin` (m) on every side.
void btFemSweptBounds(const btFemStepContext& ctx, const std::vector<Eigen::VectorXd>& displacement, double margin, btFemCandidateBounds& out);

/// Whether the motion x -> x + displacement of every body in contact stays inside `bounds`.
bool btFemBoundsCover(const btFemStepContext& ctx, const btFemCandidateBounds& bounds, const std::vector<Eigen::VectorXd>& displacement);

/// A candidate set kept past the solve that searched it: it serves a later motion of the same
/// substep that stays inside its bounds, while the body pairs it indexes are the same.
struct btFemCandidateCache
{
	std::vector<btFemContactPrimitive> m_prims;     ///< every candidate inside m_bounds
	btFemCandidateBounds m_bounds;                  ///< what they cover
	std::vector<btFemStepPair> m_pairs;             ///< ctx.m_pairs they were found for
	std::vector<const btCollisionObject*> m_rigids; ///< ctx.m_rigids' objects, in order
};

/// Keeps `prims` (found for `bounds`) in ctx.m_lastCandidates.
void btFemKeepCandidates(btFemStepContext& ctx, const std::vector<btFemContactPrimitive>& prims, const btFemCandidateBounds& bounds);

/// The candidates of the motion x -> x + displacement: ctx.m_lastCandidates' when they cover it
/// and their pairs are still ctx's, a new search otherwise.
void btFemCandidatesOf(btFemStepContext& ctx, const std::vector<Eigen::VectorXd>& displacement, std::vector<btFemContactPrimitive>& out);

/// As btFemFindCandidates, for nodes anywhere inside `bounds` (the rigid entries of
/// `displacement` give the rigid bodies' motions).
void btFemFindCandidates(btFemStepContext& ctx, const btFemCandidateBounds& bounds, const std::vector<Eigen::VectorXd>& displacement, std::vector<btFemContactPrimitive>& out);

#endif
