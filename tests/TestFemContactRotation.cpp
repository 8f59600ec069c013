// A fast-spinning stiff body in the coupled contact solve (issue 12, docs/contact.md "Rotations
// inside the Newton solve"). The solve's quadratic model is linearised at each tet's rotation at
// the substep's start; a displacement that is skew in that frame costs nothing in it, though it
// rotates the tet and stretches it. When the model was re-linearised only at Newton's
// convergence, the iterates of a spinning body pressed by contact drifted along those free
// directions, and the body left the substep strained and off its volume with energy no force
// put in (stress seed 762: a 9.7 MPa bunny went 0.016 -> 277 J elastic, 12.6 % off its volume,
// in one substep). Without gravity, damping or external forces, backward Euler and conservative
// barrier forces can only lose mechanical energy: the pair may not end a substep with more.
#include "FemContactTestUtil.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace
{
/// Kinetic + elastic energy of both bodies.
double mechanicalEnergy(const btFemBody& a, const btFemBody& b)
{
	return double(a.getKineticEnergy() + a.getElasticEnergy() + b.getKineticEnergy() + b.getElasticEnergy());
}

/// Sets a rigid spin omega about the body's centre of mass, plus a translation velocity.
void spin(btFemBody& body, const btVector3& omega, const btVector3& velocity)
{
	const btVector3 c = body.getCenterOfMass();
	for (int i = 0; i < body.getNumNodes(); ++i) body.setNodeVelocity(i, velocity + omega.cross(body.getNodePosition(i) - c));
}

/// A 10 MPa ball spinning at `spinRate` rad/s about z meets a ball of `softE` Pa at 1 m/s, no
/// gravity, no damping, h = 1/30 s: each of its tets turns spinRate / 30 rad a substep, far beyond
/// the 0.05 rotation lag at which a step is re-linearised (btFemSolverSettings::m_maxRotationLag).
void spinningBallMeetsSoftBall(double spinRate, double softE)
{
	FemTestWorld w(btVector3(0, 0, 0));
	const btScalar h = btScalar(1.0 / 30);
	auto stiff = makeBall(0.1f, 3, btFemMaterial(1e7f, 0.4f, 1600, 0.0f, 0.0f), btVector3(-0.13f, 0, 0), "stiff");
	auto soft = makeBall(0.1f, 3, btFemMaterial(btScalar(softE), 0.35f, 1600, 0.0f, 0.0f), btVector3(0.13f, 0.03f, 0), "soft");
	spin(*stiff, btVector3(0, 0, btScalar(spinRate)), btVector3(1, 0, 0));
	w.m_world.addFemBody(stiff.get());
	w.m_world.addFemBody(soft.get());
	const double e0 = mechanicalEnergy(*stiff, *soft);
	const double v0 = double(stiff->getVolume());
	double worstGain = 0, worstVolume = 0, worstPenetration = 0;
	bool touched = false;
	for (int step = 0; step < 30; ++step)
	{
		const double before = mechanicalEnergy(*stiff, *soft);
		w.step(1, h);
		touched = touched || w.m_world.getContactStats().m_numContacts > 0;
		worstGain = std::max(worstGain, (mechanicalEnergy(*stiff, *soft) - before) / e0);
		worstVolume = std::max(worstVolume, std::abs(double(stiff->getVolume()) / v0 - 1));
		worstPenetration = std::max(worstPenetration, penetration(w.m_world));
	}
	std::printf("  %g rad/s against %g Pa: E0 %.4g J, worst gain in a substep %.3g of E0, stiff ball %.3g off its volume, penetration %.3g m\n",
				spinRate, softE, e0, worstGain, worstVolume, worstPenetration);
	EXPECT_TRUE(touched);
	// The barriers' own energy is not in the sum, and Newton stops at a tolerance: 1 %.
	EXPECT_LE(worstGain, 0.01);
	EXPECT_LE(worstVolume, 0.02);  // a 10 MPa ball barely strains under this impact
	EXPECT_LE(worstPenetration, 2e-4);  // 1e-3 of its size
}
}  // namespace

// Measured with the re-linearisation at convergence only: the pair gained 167 E0 (30 rad/s,
// 4 kPa) and 1.3 E0 (80 rad/s, 40 kPa) in one substep, the stiff ball 26 % and 6 % off its volume.
TEST(FemContactRotation, BallSpinningOneRadianASubstepIntoAVerySoftBallGainsNoEnergy) { spinningBallMeetsSoftBall(30, 4e3); }
TEST(FemContactRotation, BallSpinningAtEightyRadiansASecondIntoASoftBallGainsNoEnergy) { spinningBallMeetsSoftBall(80, 4e4); }

