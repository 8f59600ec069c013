// Contact inside the implicit step (issue 12): bodies resting under gravity settle and stay, a
// stack stays stacked, nothing penetrates, and no body gains elastic energy once contact ends.
// Each run is 30 s of simulated time at h = 1/60 s; "after settling" is the last 10 s.
#include "FemContactTestUtil.h"
#include "ReleasePassOnly.h"

#include <BulletCollision/CollisionShapes/btBoxShape.h>
#include <BulletCollision/CollisionShapes/btStaticPlaneShape.h>
#include <algorithm>
#include <cstdio>

namespace
{
const btScalar kH = btScalar(1.0 / 60);
const double kG = 9.81;

struct RestRun
{
	double m_maxSpeed = 0;       ///< largest node speed after settling (m/s)
	double m_maxKinetic = 0;     ///< largest kinetic energy after settling (J)
	double m_maxPenetration = 0; ///< deepest node, whole run (m)
};

/// Steps 30 s; speed and kinetic energy over the bodies in `watch` during the last 10 s.
RestRun rest(FemTestWorld& w, const std::vector<btFemBody*>& watch)
{
	RestRun r;
	for (int step = 0; step < 1800; ++step)
	{
		w.step(1, kH);
		r.m_maxPenetration = std::max(r.m_maxPenetration, penetration(w.m_world));
		if (step < 1200) continue;
		for (btFemBody* b : watch)
		{
			r.m_maxKinetic = std::max(r.m_maxKinetic, double(b->getKineticEnergy()));
			for (int i = 0; i < b->getNumNodes(); ++i) r.m_maxSpeed = std::max(r.m_maxSpeed, double(b->getNodeVelocity(i).length()));
		}
	}
	return r;
}

void expectAtRest(const RestRun& r, double mass, double size, const char* what)
{
	std::printf("%s: after settling max node speed %.3g m/s, max KE %.3g J (bound %.3g J); max penetration %.3g m (bound %.3g m)\n", what,
				r.m_maxSpeed, r.m_maxKinetic, 1e-4 * mass * kG * size, r.m_maxPenetration, 1e-3 * size);
	EXPECT_LT(r.m_maxSpeed, 0.01) << what;
	EXPECT_LT(r.m_maxKinetic, 1e-4 * mass * kG * size) << what;
	EXPECT_LE(r.m_maxPenetration, 1e-3 * size) << what;
}

struct StaticShape
{
	std::unique_ptr<btCollisionShape> m_shape;
	btRigidBody m_body;
	StaticShape(btCollisionShape* shape, const btVector3& position)
		: m_shape(shape), m_body(btRigidBody::btRigidBodyConstructionInfo(0, nullptr, shape))
	{
		m_body.setWorldTransform(btTransform(btQuaternion::getIdentity(), position));
	}
};

btFemMaterial undamped(double E) { return btFemMaterial(btScalar(E), 0.3f, 1000, 0.0f, 0.0f); }

void ballOnStatic(double radius, bool box)
{
	FemTestWorld w(btVector3(0, 0, btScalar(-kG)));
	StaticShape ground(box ? static_cast<btCollisionShape*>(new btBoxShape(btVector3(btScalar(3 * radius), btScalar(3 * radius), btScalar(0.5 * radius))))
						   : new btStaticPlaneShape(btVector3(0, 0, 1), 0),
					   box ? btVector3(0, 0, btScalar(-0.5 * radius)) : btVector3(0, 0, 0));
	RigidInWorld keep(w.m_world, &ground.m_body);
	auto ball = makeBall(btScalar(radius), 3, undamped(1e6), btVector3(0, 0, btScalar(1.02 * radius)), "ball");
	w.m_world.addFemBody(ball.get());
	const RestRun r = rest(w, {ball.get()});
	char what[96];
	std::snprintf(what, sizeof(what), "ball r = %g m (E = 1e6 Pa, undamped) on a static %s", radius, box ? "box" : "plane");
	expectAtRest(r, ball->getTotalMass(), 2 * radius, what);
}
}  // namespace

TEST(FemContactInSolve, SmallBallRestsOnAStaticPlane) { ballOnStatic(0.1, false); }
TEST(FemContactInSolve, SmallBallRestsOnAStaticBox) { ballOnStatic(0.1, true); }
TEST(FemContactInSolve, LargeBallRestsOnAStaticPlane) { ballOnStatic(1.0, false); }
TEST(FemContactInSolve, LargeBallRestsOnAStaticBox) { ballOnStatic(1.0, true); }

TEST(FemContactInSolve, VerySoftCubeRestsOnABox)
{
	FemTestWorld w(btVector3(0, 0, btScalar(-kG)));
	StaticShape ground(new btBoxShape(btVector3(1, 1, 0.1f)), btVector3(0, 0, -0.1f));
	RigidInWorld keep(w.m_world, &ground.m_body);
	auto cube = makeBox(btVector3(0.1f, 0.1f, 0.1f), {{3, 3, 3}}, btFemMaterial(2e4f, 0.3f, 1000, 1.0f), btVector3(0, 0, 0.102f), "cube");
	w.m_world.addFemBody(cube.get());
	expectAtRest(rest(w, {cube.get()}), cube->getTotalMass(), 0.2, "cube 0.2 m, E = 2e4 Pa, on a static box");
}

/// A 0.6 x 0.6 x 0.1 m slab fixed at its base (top at z = 0) and a 0.1 m ball just above it, both in w.
struct BallOnSlab
{
	std::unique_ptr<btFemBody> m_slab, m_ball;
	BallOnSlab(FemTestWorld& w, const btFemMaterial& slab, const btFemMaterial& ball, btScalar gap)
	{
		m_slab = makeBox(btVector3(0.3f, 0.3f, 0.05f), {{6, 6, 2}}, slab, btVector3(0, 0, -0.05f), "slab");
		fixPlane(*m_slab, 2, -0.1f);
		w.m_world.addFemBody(m_slab.get());
		m_ball = makeBall(0.1f, 3, ball, btVector3(0.013f, 0.007f, 0.1f + gap), "ball");
		w.m_world.addFemBody(m_ball.get());
	}
};

TEST(FemContactInSolve, SoftBallRestsOnASoftSlabFixedAtItsBase)
{
	BULLETFEM_RELEASE_PASS_ONLY("FemContact.SoftCubeComesToRestOnSoftSlab (FEM on FEM, fixed slab)");
	FemTestWorld w(btVector3(0, 0, btScalar(-kG)));
	const BallOnSlab bodies(w, btFemMaterial(1e5f, 0.3f, 1000, 1.0f), btFemMaterial(1e5f, 0.3f, 1000, 1.0f), 0.002f);
	btFemBody* slab = bodies.m_slab.get();
	btFemBody* ball = bodies.m_ball.get();
	ASSERT_GT(slab->getNumFixedNodes(), 0);
	const RestRun r = rest(w, {ball, slab});
	expectAtRest(r, ball->getTotalMass(), 0.2, "soft ball (1e5 Pa) on a soft slab (1e5 Pa) fixed at its base");
	// It rests on the slab, not in it: its lowest node is within a few cm of the slab's sag.
	EXPECT_GT(ball->getCenterOfMass().z(), 0.05f);
}

TEST(FemContactInSolve, StackOfThreeSoftCubesStaysStacked)
{
	BULLETFEM_RELEASE_PASS_ONLY("FemContact.ThreeStackedSoftCubesStayStackedWithoutJitter (the same stack, shorter)");
	FemTestWorld w(btVector3(0, 0, btScalar(-kG)));
	StaticShape ground(new btStaticPlaneShape(btVector3(0, 0, 1), 0), btVector3(0, 0, 0));
	RigidInWorld keep(w.m_world, &ground.m_body);
	std::vector<std::unique_ptr<btFemBody>> cubes;
	std::vector<btFemBody*> watch;
	for (int i = 0; i < 3; ++i)
	{
		const char* names[] = {"bottom", "middle", "top"};
		cubes.push_back(makeBox(btVector3(0.1f, 0.1f, 0.1f), {{3, 3, 3}}, btFemMaterial(1e5f, 0.3f, 1000, 1.0f), btVector3(0, 0, btScalar(0.102 + 0.204 * i)), names[i]));
		w.m_world.addFemBody(cubes.back().get());
		watch.push_back(cubes.back().get());
	}
	const RestRun r = rest(w, watch);
	expectAtRest(r, 3 * cubes[0]->getTotalMass(), 0.6, "stack of three 0.2 m cubes (1e5 Pa) on a plane");
	for (int i = 0; i < 3; ++i)
	{
		const btVector3 c = cubes[size_t(i)]->getCenterOfMass();
		std::printf("  cube %d centre (%.4f, %.4f, %.4f)\n", i, double(c.x()), double(c.y()), double(c.z()));
		EXPECT_LT(std::abs(c.x()), 0.02f);  // stays stacked: no cube slid off or toppled
		EXPECT_LT(std::abs(c.y()), 0.02f);
		EXPECT_NEAR(c.z(), 0.1f + 0.2f * i, 0.03f);
	}
}

// Contact forces are conservative barrier forces and backward Euler dissipates: once two bodies
// separate, their mechanical energy (elastic + kinetic) never grows in a substep (no contact, no
// external work). Elastic energy alone may rise while a free body rings, at the kinetic
// energy's expense; the post-solve contact of earlier versions added 0.002 -> 4.5 J in one step.
TEST(FemContactInSolve, NoElasticEnergyGainedAfterContactEnds)
{
	FemTestWorld w;
	auto a = makeBall(0.1f, 3, btFemMaterial(2e4f, 0.3f, 1000, 0.0f), btVector3(-0.15f, 0, 0), "a");
	auto b = makeBall(0.1f, 3, btFemMaterial(1e6f, 0.3f, 1000, 0.0f), btVector3(0.15f, 0.02f, 0), "b");
	a->setLinearVelocity(btVector3(2, 0, 0));
	b->setLinearVelocity(btVector3(-2, 0, 0));
	w.m_world.addFemBody(a.get());
	w.m_world.addFemBody(b.get());
	int freeSteps = 0;
	bool touched = false;
	for (int step = 0; step < 120; ++step)
	{
		const double before = double(a->getElasticEnergy() + b->getElasticEnergy() + a->getKineticEnergy() + b->getKineticEnergy());
		w.step(1, kH);
		EXPECT_EQ(penetration(w.m_world), 0.0) << "step " << step;
		const bool contact = w.m_world.getContactStats().m_numContacts > 0;
		touched = touched || contact;
		if (touched && !contact)
		{
			++freeSteps;
			const double after = double(a->getElasticEnergy() + b->getElasticEnergy() + a->getKineticEnergy() + b->getKineticEnergy());
			EXPECT_LE(after, before * (1 + 1e-6) + 1e-12) << "mechanical energy grew without contact at step " << step;
		}
	}
	EXPECT_TRUE(touched);
	EXPECT_GT(freeSteps, 10);
}

// The coupled solve is preconditioned by the factorisation of the whole contact group's Newton
// matrix, the barrier couplings between bodies included: PCG then only corrects how stale that
// factorisation is, and every Newton step needs a handful of iterations. Preconditioning each
// body alone leaves the stiff barrier mode between the two bodies to CG (135 iterations per
// Newton step on a torus resting on a box, docs/results.md; 19 on this ball and slab, against
// 10 with the group's factorisation, which is refactorised once PCG needs more than 15).
TEST(FemContactInSolve, CoupledContactSolvesInFewCgIterationsPerNewtonStep)
{
	FemTestWorld w(btVector3(0, 0, btScalar(-kG)));
	const BallOnSlab bodies(w, btFemMaterial(1e7f, 0.3f, 1000, 1.0f), btFemMaterial(1e4f, 0.3f, 3000, 1.0f), 0.003f);
	ASSERT_GT(bodies.m_slab->getNumFixedNodes(), 0);
	long newton = 0, cg = 0, solves = 0, unconverged = 0;
	for (int step = 0; step < 120; ++step)
	{
		w.step(1, kH);
		const btFemContactStats& s = w.m_world.getContactStats();
		if (s.m_newtonIterations == 0) continue;
		++solves;
		newton += s.m_newtonIterations;
		cg += s.m_cgIterations;
		unconverged += s.m_converged ? 0 : 1;
	}
	std::printf("%ld contact solves (%ld at the Newton cap), %ld Newton steps, %ld PCG iterations (%.2f per Newton step)\n", solves, unconverged, newton, cg,
				double(cg) / double(std::max(1L, newton)));
	ASSERT_GT(solves, 60);
	// The impact substep may end at the Newton cap (still barrier-feasible: penetration 0 below).
	EXPECT_LE(unconverged, 2);
	EXPECT_LE(double(cg) / double(newton), 13.0);
	EXPECT_EQ(penetration(w.m_world), 0.0);
}
