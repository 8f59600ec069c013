#ifndef BT_FEM_GROUP_FACTORIZATION_H
#define BT_FEM_GROUP_FACTORIZATION_H

// The Newton matrix of one contact group (every body of the coupled solve) as a single sparse
// matrix over the free DOFs of all its bodies, the contact couplings between bodies included,
// and its LDL^T. As the PCG preconditioner it is exact at the iterate it was built at: a barrier
// between two bodies couples them with a stiffness many times their own, and a preconditioner
// of each body alone (block Jacobi over bodies) leaves that mode to CG, which then needs
// hundreds of iterations per Newton step (measured: 135 on a torus resting on a box).
// The world keeps one between substeps: contacts and the bodies' linearisations change little
// from one substep to the next, so last substep's factorisation is usually still a good
// preconditioner, and the solve refactorises only when PCG says it is not.

#include "btFemBlockLdlt.h"
#include "btFemBlockMatrix.h"
#include "btFemLowRankUpdate.h"
#include "contact/btFemContactPrimitive.h"

#include <array>
#include <vector>

struct btFemStepBody;

class btFemGroupFactorization
{
public:
	/// Points the factorisation in hand at this substep's stage indices of `group`. True when it
	/// is valid for these bodies (same ids, node counts and fixed nodes as when it was built).
	bool bind(const std::vector<btFemStepBody>& bodies, const std::vector<size_t>& group, const std::vector<size_t>& rigids);
	/// Starts a new assembly over `group` (indices into bodies). False, and nothing to factorise,
	/// when the group has more than maxNodes free nodes (the caller keeps its per-body preconditioner).
	/// `rigids`: the vector entries of rigid bodies moving with the solve (six unknowns each).
	bool begin(const std::vector<btFemStepBody>& bodies, const std::vector<size_t>& group, const std::vector<size_t>& rigids, int maxNodes);
	/// Adds a body's A (its stored lower triangle, free rows only).
	void addBody(size_t body, const btFemBlockMatrix& A);
	/// Adds a rigid body's 6x6 mass matrix (entry as in begin()).
	void addRigid(size_t entry, const Eigen::Matrix<double, 6, 6>& M);
	/// Ends the bodies' own blocks (addBody, addRigid) of an assembly: what is added after it are
	/// the contact terms, which update() can later replace without refactorising.
	void beginTerms();
	/// Adds J^T H J for one contact, J its relative position's Jacobian: c_i I on each term's node,
	/// the rigid term's jacobian() on the rigid body's unknowns.
	void addTerms(const std::array<btFemContactTerm, 4>& terms, int count, const btFemRigidTerm& rigid, const Eigen::Matrix3d& H);
	/// Adds H at (rigid entry a's rows, rigid entry b's columns) (entries as in begin()); like
	/// addNodeBlock, the caller adds both (a, b) and (b, a).
	void addRigidBlock(size_t entryA, size_t entryB, const Eigen::Matrix<double, 6, 6>& H);
	/// Adds H at (node a, node b) of one body, a symmetric pair's lower half (the caller adds both
	/// (a, b) and (b, a); the one above the diagonal is dropped).
	void addNodeBlock(int body, int nodeA, int nodeB, const Eigen::Matrix3d& H);
	/// Factorises what was added; false if it is not positive definite (then valid() is false).
	bool factorize();
	/// Starts collecting this iterate's contact terms (addTerms, addNodeBlock) for update(), on
	/// the factorisation in hand, instead of a new assembly.
	void beginUpdate();
	/// Makes apply() exact for the terms collected since beginUpdate() in place of those the
	/// factorisation was built with (btFemLowRankUpdate: the bodies' blocks are taken as they
	/// were). False, leaving the factorisation as it was built, where refactorising is cheaper
	/// or the factorisation does not know its terms (assembled without beginTerms()).
	bool update();
	/// z = M^-1 r on the group's bodies (z = 0 on fixed nodes).
	void apply(const std::vector<Eigen::VectorXd>& r, std::vector<Eigen::VectorXd>& z);
	bool valid() const { return m_valid; }
	/// PCG iterations with the factorisation in hand that cost as much as refactorising: one
	/// iteration applies it (a solve) and the Newton matrix (about its blocks); 0 before any.
	double factorizationInIterations() const;
	int numFactorizations() const { return m_numFactorizations; }

private:
	int dof(int body, int node) const;  ///< first free DOF of the node, -1 if fixed or outside the group
	/// Adds `block` at DOF (row, col), a multiple of 3 each: its 3x3 blocks on or below the diagonal.
	void add(int row, int col, const Eigen::MatrixXd& block);

	std::vector<size_t> m_group;                   ///< stage indices of the group's bodies (this substep's)
	std::vector<int> m_position;                   ///< stage index -> position in the group, -1 outside it
	std::vector<unsigned long> m_ids;              ///< ids of the bodies it was built for, in group order
	std::vector<std::vector<unsigned char>> m_fixed; ///< their fixed flags then
	std::vector<std::vector<int>> m_freeDof;        ///< per group position: node -> first free DOF, -1 if fixed
	std::vector<size_t> m_rigids;                  ///< vector entries of the rigid bodies in the assembly
	std::vector<int> m_rigidDof;                   ///< their first DOF (after every body's)
	int m_numDofs = 0;                             ///< free DOFs of the group
	std::vector<btFemBlockTriplet> m_triplets;     ///< lower-triangle blocks added since begin()
	std::vector<btFemBlockTriplet>* m_target = &m_triplets; ///< where additions go (m_updateTerms while updating)
	size_t m_termsBegin = 0;                       ///< first contact term in m_triplets (beginTerms()), kNoTerms if unmarked
	std::vector<btFemBlockTriplet> m_factorTerms;  ///< the contact terms of the factorisation in hand
	std::vector<btFemBlockTriplet> m_updateTerms;  ///< this iterate's contact terms (beginUpdate())
	btFemLowRankUpdate m_update;                   ///< the factorisation's correction to them
	std::vector<btFemBlockLdlt::Entry> m_entries;  ///< their pattern, duplicates summed
	std::vector<unsigned long long> m_keys;        ///< (column, row) of each addition of the last factorisation, in order
	std::vector<unsigned long long> m_keyScratch;  ///< the same for this one
	std::vector<int> m_entryOf;                    ///< addition -> its entry in m_entries
	btFemBlockLdlt m_ldlt;                         ///< the factorisation (analysed for the last pattern)
	Eigen::VectorXd m_rhs, m_solution;             ///< gathered r, M^-1 r
	bool m_valid = false;                          ///< a factorisation is there to apply
	int m_numFactorizations = 0;                   ///< numeric factorisations so far (statistics)
};

#endif
