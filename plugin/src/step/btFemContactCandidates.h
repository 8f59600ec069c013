#ifndef BT_FEM_CONTACT_CANDIDATES_H
#define BT_FEM_CONTACT_CANDIDATES_H

// Candidate barrier terms of a motion: every primitive pair of the context's body pairs whose
// bounds, swept from the iterate x to x + displacement and grown by the pair's dhat, overlap.
// Any pair that comes within dhat anywhere along the motion is among them, so a line search on
// the motion never meets a pair it has not seen.

#include "contact/btFemContactPrimitive.h"

#include <vector>

/// Fills `out` (sorted by kind, bodies, features: the same motion gives the same list).
/// `displacement` has one entry per stage body (empty: the body does not move).
void btFemFindCandidates(btFemStepContext& ctx, const std::vector<Eigen::VectorXd>& displacement, std::vector<btFemContactPrimitive>& out);

#endif
