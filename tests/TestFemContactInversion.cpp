// Contact: the inversion barrier (btFemContactSettings::m_inversionBarrier). Corotated tets resist
// being flattened only with a finite energy, so a stiff body pressed hard into a very soft one
// turns the soft one's tets inside out; the surface folds and the stiff body's nodes end inside
// the inverted tets although no vertex ever crossed a face. With the barrier no tet's volume
// ratio J = det F reaches zero in any substep.
#include "FemContactTestUtil.h"
#include "step/btFemInversionBarrier.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace
{
const btScalar kH = btScalar(1.0 / 120);

/// Smallest det F over a body's tets (F from the rest shape functions' gradients).
double smallestVolumeRatio(const btFemBody& body)
{
	const btFemSharedSettings& shared = body.getSharedSettings();
	const Eigen::VectorXd& x = body.getPositions();
	double smallest = 1e30;
	for (const btFemTetRestData& tet : shared.m_tets)
	{
		Eigen::Matrix3d F = Eigen::Matrix3d::Zero();
		for (int a = 0; a < 4; ++a) F += x.segment<3>(3 * tet.m_nodes[size_t(a)]) * tet.m_gradients.col(a).transpose();
		smallest = std::min(smallest, F.determinant());
	}
	return smallest;
}

struct PressResult
{
	double m_smallestRatio = 1e30;  ///< over the run, of the soft slab
	double m_penetration = 0;       ///< deepest, over the run (m)
	double m_sink = 0;              ///< how far the block's bottom went below the slab's rest top (m)
};

/// A 0.1 m block of E = 1e7 Pa and 3 kg, pushed by a body acceleration into a 2 kPa slab fixed at its base.
PressResult pressStiffBlockIntoSoftSlab(bool barrier, int steps, btScalar push)
{
	FemTestWorld w;
	w.m_world.getContactSettings().m_inversionBarrier = barrier;
	auto slab = makeBox(btVector3(0.15f, 0.05f, 0.15f), {{6, 2, 6}}, btFemMaterial(2e3f, 0.3f, 1000, 1.0f), btVector3(0, 0, 0), "slab");
	fixPlane(*slab, 1, -0.05f);
	auto block = makeBox(btVector3(0.05f, 0.05f, 0.05f), {{2, 2, 2}}, btFemMaterial(1e7f, 0.3f, 3000, 1.0f), btVector3(0.013f, 0.1005f, 0.007f), "block");
	w.m_world.addFemBody(slab.get());
	w.m_world.addFemBody(block.get());
	PressResult r;
	for (int step = 0; step < steps; ++step)
	{
		block->addAccelerationForSubstep(btVector3(0, -push, 0));
		w.step(1, kH);
		r.m_smallestRatio = std::min(r.m_smallestRatio, smallestVolumeRatio(*slab));
		r.m_penetration = std::max(r.m_penetration, penetration(w.m_world));
		r.m_sink = std::max(r.m_sink, double(0.05f - (block->getCenterOfMass().y() - 0.05f)));
	}
	return r;
}
}  // namespace

TEST(FemContactInversion, StiffBlockPressedIntoSoftSlabInvertsNoTet)
{
	// 30 N on the block's 0.01 m^2 face: 3 kPa, 1.5 times the slab's Young's modulus, for 0.5 s.
	const PressResult with = pressStiffBlockIntoSoftSlab(true, 60, 10);
	const PressResult without = pressStiffBlockIntoSoftSlab(false, 60, 10);
	std::printf("pressed block: with the barrier smallest J %.3g, penetration %.3g m, sink %.3g m; without: smallest J %.3g, penetration %.3g m, sink %.3g m\n",
				with.m_smallestRatio, with.m_penetration, with.m_sink, without.m_smallestRatio, without.m_penetration, without.m_sink);
	// Without the barrier the slab's tets go through zero volume and the block's nodes end
	// inside them (no vertex crossed a face: the contact barrier held every pair).
	EXPECT_LT(without.m_smallestRatio, 0.0);
	EXPECT_GT(without.m_penetration, 1e-4);
	// With it, every tet keeps a positive volume at every step and nothing penetrates.
	EXPECT_GT(with.m_smallestRatio, 0.0);
	EXPECT_LT(with.m_penetration, 1e-6);
	// The slab still gives way: the block sinks most of the slab's thickness into it.
	EXPECT_GT(with.m_sink, 0.05);
}

TEST(FemContactInversion, StepBoundStopsATetAtTheKeptFractionOfItsVolume)
{
	// One tet, its apex moved straight down through the base: J falls linearly from 1 and is 0 at
	// alpha = 1 / 2 of the step (the apex travels twice its height). With a floor of 0.1 the bound
	// keeps J >= min(0.1, J0 / 10) = 0.1, so it is alpha = 0.9 / 2 exactly.
	const btFemTetMesh mesh = btFemTetMesh::fromArrays({btVector3(0, 0, 0), btVector3(1, 0, 0), btVector3(0, 1, 0), btVector3(0, 0, 1)}, {{{0, 1, 2, 3}}});
	auto shared = btFemSharedSettings::create(mesh, btFemMaterial(1e5f, 0.3f, 1000));
	Eigen::VectorXd x(12), disp = Eigen::VectorXd::Zero(12);
	for (int i = 0; i < 4; ++i) x.segment<3>(3 * i) = shared->m_restPositions[size_t(i)];
	disp(11) = -2.0;
	std::vector<int> limiting;
	EXPECT_NEAR(btFemInversionStepBound(*shared, x, disp, 0.1, &limiting), 0.45, 1e-9);
	EXPECT_EQ(limiting.size(), 1u);
	// A sideways shear keeps the volume: no bound.
	disp.setZero();
	disp(9) = 5.0;
	EXPECT_EQ(btFemInversionStepBound(*shared, x, disp, 0.1, &limiting), 1.0);
	EXPECT_TRUE(limiting.empty());
	// A motion whose determinant goes through zero and comes back within the step: the apex
	// falls through the base while the base shrinks, J(alpha) = (1 - 2 alpha)^2, zero at 1/2 and
	// 1 again at the end. The first crossing of the floor, not the end value, decides:
	// 1 - 2 alpha = sqrt(0.1).
	disp.setZero();
	disp(3) = -2.0;   // node 1, x: the base's edge shrinks to -1
	disp(11) = -2.0;  // node 3, z: the apex to -1
	EXPECT_NEAR(btFemInversionStepBound(*shared, x, disp, 0.1, &limiting), (1 - std::sqrt(0.1)) / 2, 1e-9);
}

TEST(FemContactInversion, FreeBodyIsNotSlowedByTheBarrier)
{
	// A body far from any contact and deformed well inside J = 0.1 nowhere: the barrier never
	// acts, so the body never joins the coupled solve (guardInversion) and no Newton step runs.
	FemTestWorld w(btVector3(0, -9.81f, 0));
	auto ball = makeBall(0.1f, 4, btFemMaterial(1e5f, 0.3f, 1000, 1.0f), btVector3(0, 1, 0), "ball");
	w.m_world.addFemBody(ball.get());
	for (int step = 0; step < 30; ++step)
	{
		w.step(1, kH);
		EXPECT_EQ(w.m_world.getContactStats().m_numBodiesInContact, 0);
		EXPECT_EQ(w.m_world.getContactStats().m_newtonIterations, 0);
	}
}
