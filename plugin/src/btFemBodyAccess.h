#ifndef BT_FEM_BODY_ACCESS_H
#define BT_FEM_BODY_ACCESS_H

// The world-only part of btFemBody, for the substep's stages (plugin/src/step/) and for tests.
// Not installed: an application has no use for it.

#include "BulletFEM/btFemBody.h"
#include "btFemImplicitIntegrator.h"

struct btFemBodyAccess
{
	static void updateAabb(btFemBody& b) { b.updateAabb(); }
	static void prepareStep(btFemBody& b, double h, const btVector3& g, bool updateRotations = true) { b.prepareStep(h, g, updateRotations); }
	static std::vector<Eigen::Matrix3d>& rotations(btFemBody& b) { return b.m_rotations; }
	static void solveUnconstrained(btFemBody& b, double h) { b.solveUnconstrained(h); }
	static void startFromTrend(btFemBody& b, double h) { b.startFromTrend(h); }
	static void solveFromStart(btFemBody& b, double h) { b.solveFromStart(h); }
	static void relinearise(btFemBody& b, double h, const Eigen::VectorXd& x1) { b.relinearise(h, x1); }
	static void commitStep(btFemBody& b, double h, const Eigen::VectorXd& dv) { b.commitStep(h, dv); }
	static void projectVolume(btFemBody& b, const std::vector<unsigned char>* held, bool inStepMetric = true) { b.projectVolume(held, inStepMetric); }
	static int findNonFiniteStateNode(const btFemBody& b) { return b.findNonFiniteStateNode(); }
	static int findNonFiniteForceNode(const btFemBody& b) { return b.findNonFiniteForceNode(); }
	static void saveState(btFemBody& b) { b.saveState(); }
	static void restoreSavedState(btFemBody& b) { b.restoreSavedState(); }
	static const btFemImplicitIntegrator& integrator(const btFemBody& b) { return *b.m_integrator; }
	static const btFemVolumeConstraint* volumeConstraint(const btFemBody& b) { return b.m_volumeConstraint.get(); }
	static btFemStepStats& stats(btFemBody& b) { return b.m_stats; }
	static void replaceTopology(btFemBody& b, const std::vector<btFemTetMesh::Tet>& tets, const std::vector<int>& copiedFrom) { b.replaceTopology(tets, copiedFrom); }
	static std::set<std::pair<int, int>>& cutFaces(btFemBody& b) { return b.m_cutFaces; }
	static void recordFracture(btFemBody& b, int components) { ++b.m_numFractures; b.m_numComponents = components; }
	/// Writes positions and velocities directly (no AABB update, no fixed-node checks).
	static Eigen::VectorXd& positions(btFemBody& b) { return b.m_positions; }
	static Eigen::VectorXd& velocities(btFemBody& b) { return b.m_velocities; }
};

#endif
