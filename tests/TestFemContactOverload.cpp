// Barrier stiffness under overload (issue 12, docs/contact.md "Barrier stiffness under
// overload"). A barrier holds a pair pressed with force F at about d = kappa dhat^2 / F; against
// a stiff body far from rest that gap can fall below round-off, and a Newton solve at its
// iteration cap then closes it one CCD-limited step after another. The case is stress seed 5
// started from the trend (btFemContactSettings::m_startFromTrend): a 13 kPa boot pressed between
// a 2.8 MPa sphere and the ground, whose contact gap shrank 5.7e-6 -> 6.6e-13 m in one substep
// and ended 4.8e-4 m (3.9e-3 of its size) inside the sphere. With the adaptive stiffness the
// barriers of that solve stiffen while the gap closes, and no node goes deeper than the stress
// bound. (With m_adaptiveBarrierStiffness = false the case fails as it did: measured, not
// asserted here, since a later change may make it pass for other reasons.)
#include "stress/StressMonitor.h"
#include "stress/StressScenario.h"
#include "ReleasePassOnly.h"

#include <gtest/gtest.h>

namespace
{
StressWorst runSeed(uint64_t seed, bool adaptive, std::string& failure, bool fromTrend = true)
{
	StressScenario scenario(seed, BULLETFEM_SOURCE_DIR "/data/meshes/bullet3");
	btFemContactSettings& s = scenario.world().getContactSettings();
	s.m_startFromTrend = fromTrend;
	s.m_adaptiveBarrierStiffness = adaptive;
	StressMonitor monitor(scenario, StressLimits());
	failure = monitor.run();
	return monitor.worst();
}
}  // namespace

TEST(FemContactOverload, ABootCrushedUnderAStiffSphereStaysOutOfIt)
{
	BULLETFEM_RELEASE_PASS_ONLY("FemStress.RandomCases.1 (seed 5, its own solve first) and FemContactTrend.*");
	std::string failure;
	const StressWorst worst = runSeed(5, true, failure);
	EXPECT_EQ(failure, "");
	EXPECT_LE(worst.m_penetration, 1e-3);  // of the smallest body's size (StressLimits)
	std::printf("  worst penetration %.3g of the smallest body size, energy excess %.3g\n", worst.m_penetration, worst.m_energyExcess);
}

TEST(FemContactOverload, AFlatTetOfASoftSphereUnderAFoldedStiffBoxDoesNotInvert)
{
	// Stress seed 845 (default settings): a 1.2 kPa sphere under a folded 4.8e7 Pa box. A sphere
	// tet starts a substep at J = 8.2e-8, below the inversion barrier's kDegenerateRatio (1e-4):
	// held by a step bound of a tenth of its J per Newton step, J closed geometrically to
	// round-off, crossed zero and inverted to J = -0.031 with a box node 3.1e-4 m (2.1e-3 of the
	// size) inside it. The step bound now holds such a tet above half its start J for the substep.
	std::string failure;
	const StressWorst worst = runSeed(845, true, failure, false);
	EXPECT_EQ(failure, "");
	EXPECT_LE(worst.m_penetration, 1e-3);  // of the smallest body's size (StressLimits)
	std::printf("  worst penetration %.3g of the smallest body size, energy excess %.3g\n", worst.m_penetration, worst.m_energyExcess);
}

TEST(FemContactOverload, ASoftSphereUnderAStiffBoxKeepsItsVolume)
{
	// Stress seed 344 (default settings): a 5.8 kPa volume-constrained sphere hit by a 61 MPa box
	// carrying 15 J. The volume term is a penalty scaled by the sphere's own modulus; against
	// this load the solve's minimiser lay 6.8 % (regions summed) off the rest volume, and the
	// projection, holding the 104 nodes in contact, restored it only to 2.4 % (limit 1 %). The
	// regions still off after five Newton steps, or at convergence, are now stiffened
	// (btFemVolumeTerm::stiffenViolated): 0.6 %. Without that it fails as it did (checked).
	std::string failure;
	const StressWorst worst = runSeed(344, true, failure);
	EXPECT_EQ(failure, "");
	EXPECT_LE(worst.m_volumeError, 0.01);
	std::printf("  worst volume error %.3g, penetration %.3g of the smallest body size\n", worst.m_volumeError, worst.m_penetration);
}

TEST(FemContactOverload, AFoldedStiffBoxRecoveringItsVolumeDoesNotPushIntoItsNeighbour)
{
	// Stress seed 289 (default settings): a folded 81 MPa box, far off its volume at the start,
	// on an inverted 1.2 kPa box. Its volume penalty already dominates its potential; stiffening
	// it as well (btFemVolumeTerm::stiffenViolated leaves regions that start a substep off their
	// volume alone) stored 4.9e9 J in the term and pushed a node 5 mm (1.5e-2 of the smallest
	// size) into the soft box. Fails without that rule (checked).
	std::string failure;
	const StressWorst worst = runSeed(289, true, failure);
	EXPECT_EQ(failure, "");
	EXPECT_LE(worst.m_penetration, 1e-3);  // of the smallest body's size (StressLimits)
	std::printf("  worst penetration %.3g of the smallest body size, energy excess %.3g\n", worst.m_penetration, worst.m_energyExcess);
}
