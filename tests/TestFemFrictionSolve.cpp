// Lagged Coulomb friction inside the contact solve, against its closed forms: a block launched
// along a plane stops after v^2 / (2 mu g), a block on a plane steeper than its friction angle
// slides down at g (sin theta - mu cos theta), one on a gentler plane sticks. Each case also
// counts the solve's Newton iterations: a contact that stops and one that keeps sliding must
// both converge in a few.
#include "FemContactTestUtil.h"
#include "FemIoTestUtil.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace
{
const btScalar kH = btScalar(1.0 / 60);
const double kG = 9.81;

struct Slide
{
	double m_travel = 0;        ///< centroid displacement along x (m)
	double m_speed = 0;         ///< centroid speed along x at the end (m/s)
	double m_newtonPerSolve = 0; ///< mean Newton iterations of the contact solves
	int m_unconverged = 0;      ///< solves that ended at the Newton cap
	double m_penetration = 0;   ///< deepest node (m)
};

/// The Newton iterations of the contact solves over a run, one substep at a time.
struct NewtonTally
{
	long m_newton = 0;      ///< Newton iterations, all solves
	long m_solves = 0;      ///< substeps that ran the contact solve
	int m_maxNewton = 0;    ///< most Newton iterations of one solve
	int m_unconverged = 0;  ///< solves that ended at the Newton cap
	void add(const btFemContactStats& c)
	{
		if (c.m_newtonIterations <= 0) return;
		++m_solves;
		m_newton += c.m_newtonIterations;
		m_maxNewton = std::max(m_maxNewton, c.m_newtonIterations);
		m_unconverged += c.m_converged ? 0 : 1;
	}
	double perSolve() const { return double(m_newton) / double(std::max(1L, m_solves)); }
};

double centroidX(const btFemBody& b)
{
	double sum = 0;
	for (int n = 0; n < b.getNumNodes(); ++n) sum += double(b.getNodePosition(n).x());
	return sum / b.getNumNodes();
}

double centroidVx(const btFemBody& b)
{
	double sum = 0;
	for (int n = 0; n < b.getNumNodes(); ++n) sum += double(b.getNodeVelocity(n).x());
	return sum / b.getNumNodes();
}

/// A stiff 10 cm block (no mass damping: no drag beside friction) on a static plane y = 0 (friction coefficients 1 and mu: their product),
/// gravity tilted by theta about z (a slope along x), launched at v0 along x.
Slide slide(double mu, double theta, double v0, int steps)
{
	FemTestWorld w(btVector3(btScalar(kG * std::sin(theta)), btScalar(-kG * std::cos(theta)), 0));
	btStaticPlaneShape planeShape(btVector3(0, 1, 0), 0);
	btRigidBody plane(0, nullptr, &planeShape);
	plane.setFriction(1);
	RigidInWorld inWorld(w.m_world, &plane);
	auto block = makeBox(btVector3(0.05f, 0.05f, 0.05f), {{3, 3, 3}}, btFemMaterial(1e7f, 0.3f, 1000, 0.0f), btVector3(0, 0.0505f, 0), "block");
	block->setFriction(btScalar(mu));
	w.m_world.addFemBody(block.get());
	// Settle on the plane first (no slope, no launch), so the launch starts from a resting contact.
	const btVector3 g = w.m_world.getGravity();
	w.m_world.setGravity(btVector3(0, btScalar(-kG), 0));
	for (int i = 0; i < 20; ++i) w.step(1, kH);
	w.m_world.setGravity(g);
	block->setLinearVelocity(btVector3(btScalar(v0), 0, 0));
	Slide s;
	const double x0 = centroidX(*block);
	NewtonTally tally;
	for (int i = 0; i < steps; ++i)
	{
		w.step(1, kH);
		tally.add(w.m_world.getContactStats());
		s.m_penetration = std::max(s.m_penetration, penetration(w.m_world));
	}
	s.m_travel = centroidX(*block) - x0;
	s.m_speed = centroidVx(*block);
	s.m_newtonPerSolve = tally.perSolve();
	s.m_unconverged = tally.m_unconverged;
	return s;
}
}  // namespace

TEST(FemFrictionSolve, LaunchedBlockStopsAtTheCoulombDistance)
{
	const double mu = 0.4, v0 = 1.0;
	const Slide s = slide(mu, 0, v0, 30);  // 0.5 s; it stops after v0 / (mu g) = 0.25 s
	const double expected = v0 * v0 / (2 * mu * kG);
	std::printf("launched: travel %.4f m (Coulomb %.4f), end speed %.2g m/s, %.2f Newton iterations a solve, %d at the cap, penetration %.3g\n", s.m_travel,
				expected, s.m_speed, s.m_newtonPerSolve, s.m_unconverged, s.m_penetration);
	// Measured 11 % short of Coulomb's distance (0.113 m against 0.127 m); the friction Hessian
	// variant tried on this branch gave 8 % short, so part of it is how far Newton converges the
	// lagged friction. Twice mu would stop it at half the distance.
	EXPECT_NEAR(s.m_travel, expected, 0.15 * expected);
	EXPECT_LT(std::abs(s.m_speed), 0.02);
	EXPECT_EQ(s.m_unconverged, 0);
	EXPECT_LT(s.m_newtonPerSolve, 8.0);
	EXPECT_EQ(s.m_penetration, 0.0);
}

TEST(FemFrictionSolve, BlockSlidesDownASteepSlopeAtCoulombAcceleration)
{
	const double mu = 0.2, theta = 0.5;  // tan 0.5 = 0.55 > mu: it slides
	const int steps = 30;
	const Slide s = slide(mu, theta, 0, steps);
	const double t = steps * double(kH), a = kG * (std::sin(theta) - mu * std::cos(theta));
	std::printf("slope: travel %.4f m (Coulomb %.4f), speed %.3f m/s (Coulomb %.3f), %.2f Newton iterations a solve, %d at the cap\n", s.m_travel,
				0.5 * a * t * t, s.m_speed, a * t, s.m_newtonPerSolve, s.m_unconverged);
	EXPECT_NEAR(s.m_speed, a * t, 0.05 * a * t);
	EXPECT_NEAR(s.m_travel, 0.5 * a * t * t, 0.08 * 0.5 * a * t * t);
	EXPECT_EQ(s.m_unconverged, 0);
	EXPECT_LT(s.m_newtonPerSolve, 8.0);
	EXPECT_EQ(s.m_penetration, 0.0);
}

TEST(FemFrictionSolve, BlockSticksOnAGentleSlope)
{
	const double mu = 0.6, theta = 0.3;  // tan 0.3 = 0.31 < mu: it sticks
	const Slide s = slide(mu, theta, 0, 30);
	std::printf("gentle slope: travel %.3g m, speed %.3g m/s, %.2f Newton iterations a solve, %d at the cap\n", s.m_travel, s.m_speed, s.m_newtonPerSolve,
				s.m_unconverged);
	// The smoothed friction creeps below the smoothing velocity (btFemContactSettings::m_frictionVelocity).
	EXPECT_LT(std::abs(s.m_speed), 2e-3);
	EXPECT_LT(std::abs(s.m_travel), 2e-3);
	EXPECT_EQ(s.m_unconverged, 0);
	EXPECT_LT(s.m_newtonPerSolve, 8.0);
	EXPECT_EQ(s.m_penetration, 0.0);
}

namespace
{
struct Landing
{
	double m_newtonPerSolve = 0; ///< mean Newton iterations of the contact solves
	int m_maxNewton = 0;         ///< most Newton iterations of one solve
	int m_unconverged = 0;       ///< solves that ended at the Newton cap
	double m_penetration = 0;    ///< deepest node (m)
};

/// A soft body dropped from 1 mm onto a static plane with friction mu (the bench's contact
/// case): on impact its base spreads and its bottom nodes slide at up to tenths of a m/s, then
/// friction stops them within a few substeps: many contacts coming to stick at once, the case
/// that costs the contact solve its Newton iterations.
Landing land(std::unique_ptr<btFemBody> body, double mu, int steps)
{
	FemTestWorld w(btVector3(0, btScalar(-kG), 0));
	btStaticPlaneShape planeShape(btVector3(0, 1, 0), 0);
	btRigidBody plane(0, nullptr, &planeShape);
	plane.setFriction(1);
	RigidInWorld inWorld(w.m_world, &plane);
	btVector3 lo = body->getNodePosition(0), hi = lo;
	for (int n = 0; n < body->getNumNodes(); ++n)
	{
		lo.setMin(body->getNodePosition(n));
		hi.setMax(body->getNodePosition(n));
	}
	body->transform(btTransform(btQuaternion::getIdentity(), btVector3(-(lo.x() + hi.x()) / 2, btScalar(1e-3) - lo.y(), -(lo.z() + hi.z()) / 2)));
	body->setFriction(btScalar(mu));
	w.m_world.addFemBody(body.get());
	Landing l;
	NewtonTally tally;
	for (int i = 0; i < steps; ++i)
	{
		w.step(1, kH);
		tally.add(w.m_world.getContactStats());
		l.m_penetration = std::max(l.m_penetration, penetration(w.m_world));
	}
	l.m_newtonPerSolve = tally.perSolve();
	l.m_maxNewton = tally.m_maxNewton;
	l.m_unconverged = tally.m_unconverged;
	return l;
}
}  // namespace

TEST(FemFrictionSolve, LandingBunnysContactsComeToStickInFewNewtonIterations)
{
	// The bench's bunny (bench_vs_bullet mesh:bunny.node), its 40 steps.
	const Landing l = land(std::unique_ptr<btFemBody>(new btFemBody(btFemTetMesh::load(femMeshPath("bunny.node")), btFemMaterial(1e7f, 0.3f, 1000, 2.0f))), 0.5, 40);
	std::printf("landing: %.2f Newton iterations a solve, at most %d, %d at the cap, penetration %.3g\n", l.m_newtonPerSolve, l.m_maxNewton, l.m_unconverged,
				l.m_penetration);
	// Measured: 6.45 a solve, at most 12. With the exact friction Hessian alone (each step carrying
	// a stopping contact's slip past zero, the line search then cutting the whole step) it was
	// 21.45 a solve and 20 of the 40 solves ended at the cap of 30, unconverged.
	EXPECT_EQ(l.m_unconverged, 0);
	EXPECT_LT(l.m_newtonPerSolve, 10.0);
	EXPECT_EQ(l.m_penetration, 0.0);
}
