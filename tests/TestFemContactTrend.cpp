// A body in a lasting contact starts the coupled solve from the trend of its last solutions and
// skips its own solve (btFemContactSettings::m_startFromTrend). The coupled solve's minimiser does
// not depend on its start, so the motion must be that of the same world solving every body's own
// step first, up to the Newton tolerance; and a body whose contact ends is solved alone after all.
#include "FemContactTestUtil.h"

#include <BulletCollision/CollisionShapes/btBoxShape.h>
#include <algorithm>
#include <cstdio>
#include <memory>

namespace
{
const btScalar kH = btScalar(1.0 / 60);

struct BallOnBox
{
	FemTestWorld m_world{btVector3(0, 0, -9.81f)};
	btBoxShape m_shape{btVector3(0.5f, 0.5f, 0.05f)};
	btRigidBody m_ground{btRigidBody::btRigidBodyConstructionInfo(0, nullptr, &m_shape)};
	std::unique_ptr<btFemBody> m_ball;
	bool m_groundIn = true;

	explicit BallOnBox(bool startFromTrend)
	{
		m_ground.setWorldTransform(btTransform(btQuaternion::getIdentity(), btVector3(0, 0, -0.05f)));
		m_world.m_world.addRigidBody(&m_ground);
		m_ball = makeBall(0.1f, 3, btFemMaterial(1e5f, 0.3f, 1000, 0.5f, 0.0f), btVector3(0, 0, 0.102f), "ball");
		m_world.m_world.addFemBody(m_ball.get());
		m_world.m_world.getContactSettings().m_startFromTrend = startFromTrend;
	}
	~BallOnBox()
	{
		if (m_groundIn) m_world.m_world.removeRigidBody(&m_ground);
	}
	void removeGround()
	{
		m_world.m_world.removeRigidBody(&m_ground);
		m_groundIn = false;
	}
	/// The automatic dhat: m_distanceRatio times the mean boundary edge at rest.
	double dhat() const
	{
		double sum = 0;
		int count = 0;
		for (const btFemTetMesh::Triangle& t : m_ball->getMesh().getBoundaryTriangles())
			for (int k = 0; k < 3; ++k, ++count) sum += double((m_ball->getMesh().getNode(t[size_t(k)]) - m_ball->getMesh().getNode(t[size_t((k + 1) % 3)])).length());
		return m_world.m_world.getContactSettings().m_distanceRatio * sum / count;
	}
};

double maxNodeDistance(const btFemBody& a, const btFemBody& b)
{
	double d = 0;
	for (int i = 0; i < a.getNumNodes(); ++i) d = std::max(d, double((a.getNodePosition(i) - b.getNodePosition(i)).length()));
	return d;
}
}  // namespace

TEST(FemContactTrend, RestingBallMovesAsIfItsOwnStepWereSolvedFirst)
{
	BallOnBox trend(true), own(false);
	const double tolerance = trend.m_world.m_world.getContactSettings().m_newtonTolerance * trend.dhat();
	int skipped = 0;
	double worst = 0;
	for (int step = 0; step < 180; ++step)
	{
		trend.m_world.step(1, kH);
		own.m_world.step(1, kH);
		skipped += trend.m_ball->getLastStepStats().m_startedFromTrend ? 1 : 0;
		EXPECT_FALSE(own.m_ball->getLastStepStats().m_startedFromTrend);
		worst = std::max(worst, maxNodeDistance(*trend.m_ball, *own.m_ball));
	}
	std::printf("resting ball: own solve skipped in %d of 180 substeps; largest node distance to the own-solve run %.3g m (Newton tolerance %.3g m)\n",
				skipped, worst, tolerance);
	EXPECT_GT(skipped, 150) << "the ball rests on the box from the first substeps on";
	EXPECT_LT(worst, 10 * tolerance) << "the same minimiser, up to the Newton tolerance of each substep";
	EXPECT_LE(penetration(trend.m_world.m_world), 0.0);
}

TEST(FemContactTrend, BallWhoseGroundIsRemovedFallsFreely)
{
	BallOnBox trend(true), own(false);
	for (int step = 0; step < 60; ++step)
	{
		trend.m_world.step(1, kH);
		own.m_world.step(1, kH);
	}
	trend.removeGround();
	own.removeGround();
	const double z0 = double(trend.m_ball->getCenterOfMass().z());
	const double tolerance = trend.m_world.m_world.getContactSettings().m_newtonTolerance * trend.dhat();
	for (int step = 0; step < 30; ++step)
	{
		trend.m_world.step(1, kH);
		own.m_world.step(1, kH);
		// The first substep without its ground: solved alone after all (its trend would keep it resting on nothing).
		if (step == 0) EXPECT_FALSE(trend.m_ball->getLastStepStats().m_startedFromTrend) << "solved alone";
	}
	const double fallen = z0 - double(trend.m_ball->getCenterOfMass().z());
	const double t = 30 * double(kH);
	// Backward Euler free fall with mass damping 0.5 /s: between the damped and undamped drops.
	std::printf("ground removed: fell %.4f m in %.2f s (undamped %.4f m); node distance to the own-solve run %.3g m\n", fallen, t, 0.5 * 9.81 * t * t,
				maxNodeDistance(*trend.m_ball, *own.m_ball));
	EXPECT_GT(fallen, 0.8 * 0.5 * 9.81 * t * t);
	EXPECT_LT(fallen, 1.05 * 0.5 * 9.81 * t * (t + double(kH)));
	EXPECT_LT(maxNodeDistance(*trend.m_ball, *own.m_ball), 10 * tolerance);
}
