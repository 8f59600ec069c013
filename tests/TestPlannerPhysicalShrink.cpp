// Physically based shrinking (issue 14): the core from FEM probes against beam theory and the
// boundary conditions, its dependence on E, the ring's hole, the cache and the bad-input errors.
#include <BulletFEM/BulletFEM.h>
#include <BulletFEM/BulletFEMPlanner.h>
#include <BulletFEM/btFemHeuristicDeformationField.h>
#include <BulletFEM/btFemObstacleProbes.h>
#include <BulletFEM/btFemProbeDeformationField.h>

#include <gtest/gtest.h>
#include <cmath>
#include <cstdio>
#include <memory>
#include <utility>

namespace
{
// The cantilever: length 1 along x (root at x = -0.5), thickness t = 0.03 along y, width 0.06
// along z; 40 x 2 x 1 cells (0.025 m long, two through the thickness for the bending).
const double kLength = 1.0, kThickness = 0.03, kWidth = 0.06;
const double kProbeRadius = 0.1, kSpacing = 0.025, kCoarse = 0.05;

struct Cantilever
{
	std::unique_ptr<btFemBody> m_robot, m_plate;

	explicit Cantilever(double plateE, bool fixEverything = false, double robotE = 1e5)
	{
		m_robot = std::make_unique<btFemBody>(btFemTetMesh::sphere(btScalar(kProbeRadius), 3), btFemMaterial(btScalar(robotE), 0.3f, 1000));
		m_robot->setName("robot");
		m_robot->transform(btTransform(btQuaternion::getIdentity(), btVector3(0, 0.6f, 0)));
		m_plate = std::make_unique<btFemBody>(btFemTetMesh::box(btVector3(btScalar(kLength / 2), btScalar(kThickness / 2), btScalar(kWidth / 2)), {40, 2, 1}),
											  btFemMaterial(btScalar(plateE), 0.3f, 1000));
		m_plate->setName("plate");
		for (int i = 0; i < m_plate->getNumNodes(); ++i)
			if (fixEverything || m_plate->getNodePosition(i).x() < -kLength / 2 + 1e-6) m_plate->fixNode(i);
	}

	/// `spacing`: the probe grid; the beam-theory test needs the fine one, the others get the default r/2.
	btFemGuidePathPlanner planner(double maxStrain, double maxForce = 0, double spacing = kSpacing) const
	{
		btFemGuidePathSettings settings;
		settings.m_shrinkMethod = btFemShrinkMethod::Physical;
		settings.m_physical.m_maxStrain = maxStrain;
		settings.m_physical.m_maxVolumeChange = 1.0;  // only the strain (and force) limits here
		settings.m_physical.m_probeRadius = kProbeRadius;
		settings.m_physical.m_probeSpacing = spacing;
		settings.m_physical.m_maxForce = maxForce;
		return btFemGuidePathPlanner(m_robot.get(), {m_plate.get()}, btVector3(-1, -1, -1), btVector3(1, 1, 1), settings);
	}
};

/// Distance from the root of the farthest blocked point on the plate's centre line that is
/// reached from the root through blocked points only (the core's extent), sampled every 1 mm.
double coreExtent(const btFemGuidePathPlanner& planner)
{
	double extent = 0;
	for (double a = 0; a <= kLength + kProbeRadius; a += 1e-3)
	{
		if (planner.isPointFree(btVector3(btScalar(-kLength / 2 + a), 0, 0))) break;
		extent = a;
	}
	return extent;
}
}  // namespace

// Beam theory. A probe on the centre line at distance a from the root prescribes the nodes in its
// sphere: they are translated by delta = r + t/2 (out of the sphere across the plate) and not
// turned, so the free span between the root and the patch, L = a - c (c = sqrt(r^2 - (t/2)^2 -
// (w/2)^2), where the patch's outermost nodes start), is a cantilever with a guided end: root and
// patch edge carry M = 6 E I delta / L^2, the surface strain 3 delta t / L^2. The push is within
// eps_max where L >= L* = sqrt(3 delta t / eps_max): the core must end at a* = c + L*. Tolerance:
// one cell (0.025 m), which is how far the patch edge can sit from c on this mesh, plus the probe
// spacing, plus 10 % of L* for the linear tets' stiffer bending (two cells through t).
TEST(PlannerPhysicalShrink, CantileverCoreEndsWhereTheAllowableDeflectionEnds)
{
	const double delta = kProbeRadius + kThickness / 2;
	const double c = std::sqrt(kProbeRadius * kProbeRadius - kThickness * kThickness / 4 - kWidth * kWidth / 4);
	for (double maxStrain : {0.03, 0.06})
	{
		const Cantilever cantilever(1e4);
		const btFemGuidePathPlanner planner = cantilever.planner(maxStrain, 1e12);
		const double expected = c + std::sqrt(3 * delta * kThickness / maxStrain);
		const double tolerance = kLength / 40 + kSpacing + 0.1 * (expected - c);
		const double extent = coreExtent(planner);
		EXPECT_NEAR(extent, expected, tolerance) << "max strain " << maxStrain;
		std::printf("cantilever eps_max %.3f: core extent %.3f m, beam theory a* %.3f m (tolerance %.3f)\n", maxStrain, extent, expected, tolerance);
	}
}

// Every node fixed: no push can move anything, so every probe that touches the body is blocked and
// the core holds the whole body (and the robot's sphere around it). Fixing only the root frees the
// tip: the contrast shows the test can fail.
TEST(PlannerPhysicalShrink, FullyFixedBodyIsAllCore)
{
	const Cantilever glued(1e4, true);
	const btFemGuidePathPlanner planner = glued.planner(0.06, 1e12, kCoarse);
	const btFemSharedSettings& shared = glued.m_plate->getSharedSettings();
	for (const btFemTetRestData& tet : shared.m_tets)
	{
		btVector3 centroid(0, 0, 0);
		for (int n : tet.m_nodes) centroid += glued.m_plate->getNodePosition(n) / 4;
		ASSERT_FALSE(planner.isPointFree(centroid)) << "tet centroid (" << centroid.x() << ", " << centroid.y() << ", " << centroid.z() << ")";
	}
	// Half a probe radius off the plate's faces: closer than the robot's squeezed half-width to
	// immovable material (issue 31: the held tets, kept at radius - squeeze exactly).
	for (double x : {-0.45, 0.0, 0.45})
		for (double y : {-1.0, 1.0})
			EXPECT_FALSE(planner.isPointFree(btVector3(btScalar(x), btScalar(y * (kThickness / 2 + kProbeRadius / 2)), 0))) << x << " " << y;
	// Every tet of the plate is in the solid (its whole material, not probe cells).
	EXPECT_GE(planner.getShrunkObstacle(0).getVolume(), (1 - 1e-6) * kLength * kThickness * kWidth);
	EXPECT_FALSE(planner.isPointFree(btVector3(0.45f, 0, 0)));

	// With only the root fixed the tip can be pushed aside.
	const Cantilever cantilever(1e4);
	const btFemGuidePathPlanner rootOnly = cantilever.planner(0.06, 1e12, kCoarse);
	EXPECT_TRUE(rootOnly.isPointFree(btVector3(0.45f, 0, 0)));
}

// With strains alone the core would not depend on E (a prescribed displacement gives the same
// linear strain at any modulus). What does: the robot can only push as hard as its own strain limit
// allows (pi r^2 E_robot eps_max), and the force a push needs is proportional to the obstacle's E.
// So as E falls the core shrinks, never grows, down to the strain-only core.
TEST(PlannerPhysicalShrink, CoreShrinksMonotonicallyAsEFalls)
{
	double previous = HUGE_VAL, first = 0, last = 0;
	for (double plateE : {1e8, 1e6, 1e5, 1e4, 1e3, 1e2})
	{
		const Cantilever cantilever(plateE);
		const double volume = cantilever.planner(0.06, 0, kCoarse).getShrunkObstacle(0).getVolume();
		EXPECT_LE(volume, previous) << "E = " << plateE;
		if (previous == HUGE_VAL) first = volume;
		previous = last = volume;
	}
	EXPECT_LT(last, 0.5 * first);
	// With the force limit off the robot is also squeezed to its strain limit (issue 31), so the
	// strain-only core is no larger than the softest plate's.
	const Cantilever soft(1e2);
	EXPECT_LE(soft.planner(0.06, 1e12, kCoarse).getShrunkObstacle(0).getVolume(), last);
}

// A ring held at its outer rim, the robot's sphere (radius 0.1) larger than the hole (0.08): the
// hole's centre is free when the ring is soft and the push within the limits, and closed when the
// ring is too stiff for the robot to open it. The radial push is what opens it (hoop strain
// (r - r_hole) / r_hole = 0.25).
TEST(PlannerPhysicalShrink, RingHoleOpensAsTheRingSoftens)
{
	auto holeFree = [](double ringE, double maxStrain) {
		btFemBody robot(btFemTetMesh::sphere(0.1f, 4), btFemMaterial(1e5f, 0.3f, 1000));
		robot.transform(btTransform(btQuaternion::getIdentity(), btVector3(0, 0, 0.5f)));
		btFemBody ring(btFemTetMesh::ring(0.08f, 0.25f, 0.03f, 24, 4, 2), btFemMaterial(btScalar(ringE), 0.3f, 1000));
		ring.setName("ring");
		for (int i = 0; i < ring.getNumNodes(); ++i)
		{
			const btVector3 p = ring.getNodePosition(i);
			if (std::hypot(double(p.x()), double(p.y())) > 0.25 - 1e-4) ring.fixNode(i);
		}
		btFemGuidePathSettings settings;
		settings.m_physical.m_maxStrain = maxStrain;
		settings.m_physical.m_maxVolumeChange = 0.3;
		const btFemGuidePathPlanner planner(&robot, {&ring}, btVector3(-0.3f, -0.3f, -0.6f), btVector3(0.3f, 0.3f, 0.6f), settings);
		EXPECT_NEAR(planner.getRobotRadius(), 0.1, 1e-6);
		return std::make_pair(planner.isPointFree(btVector3(0, 0, 0)), planner.getRobotSqueeze());
	};
	// Issue 31: the robot (pushing with its mass x 2 m/s^2) is itself squeezed by d, so the hole
	// must open to 0.1 - d: hoop strain (0.1 - d - 0.08) / 0.08.
	const double squeeze = holeFree(2e3, 0.3).second;
	const double hoop = (0.1 - squeeze - 0.08) / 0.08;
	ASSERT_GT(hoop, 0.05);
	// The linear tets of this coarse ring (24 around) strain more than the smooth ring's hoop
	// strain at the rim: twice it is enough, half is not.
	EXPECT_TRUE(holeFree(2e3, 2 * hoop).first);
	EXPECT_FALSE(holeFree(2e3, 0.5 * hoop).first);  // beyond this limit
	EXPECT_FALSE(holeFree(1e8, 0.3).first);  // 1000 times the robot's E: the robot cannot push that hard
}

// The probes are cached per obstacle rest shape, fixed nodes, parameters and robot: a second planner
// (or a re-plan) reuses them, and the core then follows the obstacle's current pose.
TEST(PlannerPhysicalShrink, ProbesAreCachedAndFollowThePose)
{
	btFemObstacleProbes::clearCache();
	Cantilever cantilever(1e4);
	const int misses = btFemObstacleProbes::cacheMisses();
	btFemGuidePathPlanner first = cantilever.planner(0.06, 1e12, kCoarse);
	EXPECT_EQ(btFemObstacleProbes::cacheMisses(), misses + 1);
	const int hits = btFemObstacleProbes::cacheHits();
	ASSERT_FALSE(first.isPointFree(btVector3(-0.45f, 0, 0)));
	cantilever.m_plate->transform(btTransform(btQuaternion(btVector3(0, 0, 1), btScalar(M_PI / 2)), btVector3(0, 0, 0)));
	first.updateObstacles();
	EXPECT_EQ(btFemObstacleProbes::cacheHits(), hits + 1);
	EXPECT_EQ(btFemObstacleProbes::cacheMisses(), misses + 1);
	// The root (was at x = -0.45) is now at y = -0.45.
	EXPECT_TRUE(first.isPointFree(btVector3(-0.45f, 0, 0)));
	EXPECT_FALSE(first.isPointFree(btVector3(0, -0.45f, 0)));
	// Another limit is another entry.
	cantilever.planner(0.03, 1e12, kCoarse);
	EXPECT_EQ(btFemObstacleProbes::cacheMisses(), misses + 2);
}

// Same input, same output: two computations of one obstacle's probes agree bit for bit.
TEST(PlannerPhysicalShrink, ProbesAreReproducible)
{
	const Cantilever cantilever(1e4);
	btFemPhysicalShrinkParameters parameters;
	parameters.m_probeRadius = kProbeRadius;
	parameters.m_probeSpacing = 2 * kSpacing;
	const btFemObstacleProbes first(*cantilever.m_plate, parameters, kProbeRadius, 1e5), second(*cantilever.m_plate, parameters, kProbeRadius, 1e5);
	ASSERT_EQ(first.getNumProbes(), second.getNumProbes());
	int clearable = 0, blocked = 0;
	for (int p = 0; p < first.getNumProbes(); ++p)
	{
		ASSERT_EQ(first.getStatus(p), second.getStatus(p)) << p;
		ASSERT_EQ(first.getEnergy(p), second.getEnergy(p)) << p;
		clearable += first.getStatus(p) == btFemProbeStatus::Clearable;
		blocked += first.getStatus(p) == btFemProbeStatus::Blocked;
	}
	EXPECT_GT(clearable, 0);
	EXPECT_GT(blocked, 0);
	EXPECT_EQ(first.getCoreTets(), second.getCoreTets());
}

// The deformation field: 0 where the sphere does not reach the obstacle, positive on it, and
// larger near the root (stiffer) than near the tip.
TEST(PlannerPhysicalShrink, DeformationFieldFromTheProbes)
{
	const Cantilever cantilever(1e4);
	const btFemGuidePathPlanner planner = cantilever.planner(0.06, 1e12, kCoarse);
	const btFemDeformationField& field = planner.getDeformationField(0);
	EXPECT_EQ(field.getName(), "plate");
	EXPECT_EQ(field.energyAt(Eigen::Vector3d(0, 0.5, 0)), 0.0);
	const double tip = field.energyAt(Eigen::Vector3d(0.45, 0, 0)), middle = field.energyAt(Eigen::Vector3d(0.1, 0, 0));
	EXPECT_GT(tip, 0.0);
	EXPECT_GT(middle, tip);
	btFemGuidePathSettings heuristic;
	heuristic.m_shrinkMethod = btFemShrinkMethod::Heuristic;
	const btFemGuidePathPlanner other(cantilever.m_robot.get(), {cantilever.m_plate.get()}, btVector3(-1, -1, -1), btVector3(1, 1, 1), heuristic);
	// The heuristic shrink prices the same plate with its own field (Hertz and beam bending).
	EXPECT_NE(dynamic_cast<const btFemHeuristicDeformationField*>(&other.getDeformationField(0)), nullptr);
	EXPECT_EQ(dynamic_cast<const btFemProbeDeformationField*>(&other.getDeformationField(0)), nullptr);
	EXPECT_THROW(other.getDeformationField(1), btFemError);
}

TEST(PlannerPhysicalShrink, BadParametersNameTheField)
{
	auto message = [](btFemPhysicalShrinkParameters p) {
		try
		{
			p.validate();
		}
		catch (const btFemError& e)
		{
			return std::string(e.what());
		}
		return std::string();
	};
	btFemPhysicalShrinkParameters p;
	p.m_maxStrain = -0.1;
	EXPECT_NE(message(p).find("m_maxStrain"), std::string::npos) << message(p);
	p = btFemPhysicalShrinkParameters();
	p.m_maxVolumeChange = 0;
	EXPECT_NE(message(p).find("m_maxVolumeChange"), std::string::npos) << message(p);
	p = btFemPhysicalShrinkParameters();
	p.m_probeRadius = NAN;
	EXPECT_NE(message(p).find("m_probeRadius"), std::string::npos) << message(p);
	EXPECT_EQ(message(btFemPhysicalShrinkParameters()), "");
}

// Its real neighbours: a plate with no fixed node can be pushed away whole, so on its own it has no
// core. Resting on a fixed block, the nodes on the block are held (they cannot be pushed into it):
// above the block the robot's sphere would have to push the plate through the block, which is
// core; over the plate's overhang it can still be pushed aside. With neighbours off, as alone.
TEST(PlannerPhysicalShrink, ANeighbourHoldsTheNodesThatRestOnIt)
{
	btFemBody robot(btFemTetMesh::sphere(0.1f, 4), btFemMaterial(1e5f, 0.3f, 1000));
	robot.transform(btTransform(btQuaternion::getIdentity(), btVector3(0, 0.8f, 0)));
	btFemBody plate(btFemTetMesh::box(btVector3(0.5f, 0.015f, 0.05f), {20, 2, 2}), btFemMaterial(1e4f, 0.3f, 1000));
	plate.setName("plate");
	btFemBody block(btFemTetMesh::box(btVector3(0.15f, 0.15f, 0.15f), {2, 2, 2}), btFemMaterial(1e4f, 0.3f, 1000));
	block.setName("block");
	// The plate's left end lies on the block's top face (y = 0), the rest overhangs.
	block.transform(btTransform(btQuaternion::getIdentity(), btVector3(-0.35f, -0.15f, 0)));
	plate.transform(btTransform(btQuaternion::getIdentity(), btVector3(0, 0.015f, 0)));
	for (int i = 0; i < block.getNumNodes(); ++i) block.fixNode(i);
	auto planner = [&](double supportDistance) {
		btFemGuidePathSettings settings;
		settings.m_physical.m_maxStrain = 0.06;
		settings.m_physical.m_maxVolumeChange = 1.0;
		settings.m_physical.m_maxForce = 1e12;
		settings.m_physical.m_supportDistance = supportDistance;
		return btFemGuidePathPlanner(&robot, {&plate, &block}, btVector3(-1, -1, -1), btVector3(1, 1, 1), settings);
	};
	// The robot's centre 0.085 m above the plate's top (y = 0.03): its sphere holds the plate's upper
	// nodes, not the held lower ones, and not the block (0.115 m away), whose own core ends at 0.075.
	// Over the block the push must squeeze the plate's 0.03 m thickness by 0.015 m: strain 0.5.
	// Issue 31: with the force limit off the robot is squeezed to 0.8 of its radius, so its centre
	// goes 0.06 m above the plate's top to hold the upper nodes (not the held lower ones, 0.09 m away).
	const btVector3 overBlock(-0.35f, 0.09f, 0), overhangTip(0.45f, 0.09f, 0);
	const btFemGuidePathPlanner resting = planner(0);
	EXPECT_FALSE(resting.isPointFree(overBlock));
	EXPECT_TRUE(resting.isPointFree(overhangTip));
	const btFemGuidePathPlanner alone = planner(-1);
	EXPECT_EQ(alone.getShrunkObstacle(0).getVolume(), 0.0);  // a free plate: nothing is core
	EXPECT_TRUE(alone.isPointFree(overBlock));
	EXPECT_TRUE(alone.isPointFree(overhangTip));
}
