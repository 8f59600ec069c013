// Kinematic rigid bodies swept through the substep (issue 32, item 1): a tool the application
// moves pushes soft bodies ahead of it and never cuts into them. Depth is measured with the
// paddle's own box formula against every FEM node, not with the solver's distances.
#include "FemContactTestUtil.h"

#include "ReleasePassOnly.h"

#include <gtest/gtest.h>
#include <cstdio>

namespace
{
const btScalar kH = btScalar(1.0 / 60);

/// Deepest FEM node inside the box `half` at pose T (0: none).
double nodeDepthInBox(const btFemBody& body, const btTransform& T, const btVector3& half)
{
	double deepest = 0;
	const btTransform inv = T.inverse();
	for (int i = 0; i < body.getNumNodes(); ++i)
	{
		const btVector3 p = inv * body.getNodePosition(i);
		const double depth = std::min({double(half.x() - std::abs(p.x())), double(half.y() - std::abs(p.y())), double(half.z() - std::abs(p.z()))});
		deepest = std::max(deepest, depth);
	}
	return deepest;
}

/// Keeps a kinematic body's pose for Bullet to read each step (the usual way to drive one).
struct PoseMotionState : btMotionState
{
	btTransform m_pose;
	void getWorldTransform(btTransform& t) const override { t = m_pose; }
	void setWorldTransform(const btTransform&) override {}
};

struct PaddleResult
{
	double m_depth = 0;        ///< deepest node inside the paddle over the run (m)
	double m_pushed[2] = {0, 0}; ///< how far each cube's centre moved along the push (m)
	double m_lag = 0;          ///< the solve's largest kinematic lag (m)
};

/// A 4 cm thick kinematic paddle moving at 0.2 m/s along a static ground, pushing two soft cubes
/// (E 2e4 and 5e4 Pa, 10 cm) placed one behind the other, for 1.5 s. `motionState`: driven by a
/// motion state (else by setWorldTransform before each step); `substeps` per 1/60 s step.
PaddleResult pushCubes(bool motionState, int substeps)
{
	FemTestWorld w(btVector3(0, -9.81f, 0));
	btStaticPlaneShape groundShape(btVector3(0, 1, 0), 0);
	btRigidBody ground(0, nullptr, &groundShape);
	RigidInWorld groundInWorld(w.m_world, &ground);
	auto a = makeBox(btVector3(0.05f, 0.05f, 0.05f), {{4, 4, 4}}, btFemMaterial(2e4f, 0.3f, 1000, 1.0f), btVector3(0.0f, 0.0505f, 0), "soft");
	auto b = makeBox(btVector3(0.05f, 0.05f, 0.05f), {{4, 4, 4}}, btFemMaterial(5e4f, 0.3f, 1000, 1.0f), btVector3(0.12f, 0.0505f, 0), "stiffer");
	w.m_world.addFemBody(a.get());
	w.m_world.addFemBody(b.get());
	const btVector3 half(0.02f, 0.06f, 0.1f);
	btBoxShape paddleShape(half);
	PoseMotionState state;
	const btTransform start(btQuaternion::getIdentity(), btVector3(-0.075f, 0.065f, 0));
	state.m_pose = start;
	btRigidBody paddle(btRigidBody::btRigidBodyConstructionInfo(0, motionState ? &state : nullptr, &paddleShape));
	paddle.setWorldTransform(start);
	paddle.setInterpolationWorldTransform(start);
	paddle.setCollisionFlags(paddle.getCollisionFlags() | btCollisionObject::CF_KINEMATIC_OBJECT);
	paddle.setActivationState(DISABLE_DEACTIVATION);
	RigidInWorld paddleInWorld(w.m_world, &paddle);
	const double speed = 0.2;
	const double startX[2] = {double(a->getCenterOfMass().x()), double(b->getCenterOfMass().x())};
	PaddleResult r;
	for (int step = 0; step < 90; ++step)
	{
		btTransform pose = start;
		pose.setOrigin(start.getOrigin() + btVector3(btScalar(speed * (step + 1) * kH), 0, 0));
		if (motionState)
			state.m_pose = pose;
		else
			paddle.setWorldTransform(pose);
		w.m_world.stepSimulation(kH, substeps, kH / btScalar(substeps));
		EXPECT_NEAR(double(paddle.getWorldTransform().getOrigin().x()), double(pose.getOrigin().x()), 1e-6) << "the paddle ends each step where it was put";
		r.m_depth = std::max({r.m_depth, nodeDepthInBox(*a, paddle.getWorldTransform(), half), nodeDepthInBox(*b, paddle.getWorldTransform(), half)});
		r.m_lag = std::max(r.m_lag, w.m_world.getContactStats().m_maxKinematicLag);
	}
	r.m_pushed[0] = double(a->getCenterOfMass().x()) - startX[0];
	r.m_pushed[1] = double(b->getCenterOfMass().x()) - startX[1];
	std::printf("paddle (%s, %d substeps): deepest node %.3g m inside, cubes pushed %.3f and %.3f m, largest lag %.3g m\n", motionState ? "motion state" : "setWorldTransform",
				substeps, r.m_depth, r.m_pushed[0], r.m_pushed[1], r.m_lag);
	return r;
}
}  // namespace

TEST(FemContactKinematic, PaddleDrivenBySetWorldTransformPushesCubesWithoutCuttingIn)
{
	// Before: 19.7 mm deep, the depth growing by about the paddle's travel each frame.
	const PaddleResult r = pushCubes(false, 1);
	EXPECT_LT(r.m_depth, 1e-4);  // the limit (0.1 mm)
	// The paddle travels 0.3 m from 2.5 cm behind the first cube: both are pushed along.
	EXPECT_GT(r.m_pushed[0], 0.15);
	EXPECT_GT(r.m_pushed[1], 0.05);
}

TEST(FemContactKinematic, PaddleDrivenByAMotionStateWithSubstepsPushesCubesWithoutCuttingIn)
{
	BULLETFEM_RELEASE_PASS_ONLY("FemContactKinematic.PaddleDrivenBySetWorldTransformPushesCubesWithoutCuttingIn (the same sweep)");
	// Bullet reads a kinematic body's pose from its motion state once per stepSimulation call;
	// each of the call's substeps sweeps it through its share of the motion.
	const PaddleResult r = pushCubes(true, 3);
	EXPECT_LT(r.m_depth, 1e-4);
	EXPECT_GT(r.m_pushed[0], 0.15);
	EXPECT_GT(r.m_pushed[1], 0.05);
}
