// Issue 14: the heuristic deformation field against contact and beam theory, the energy-aware
// objective (it takes the soft way, its simplification keeps the cost), and the follower's work
// against the work-energy theorem.
#include "PlannerTestScenes.h"

#include <btBulletDynamicsCommon.h>
#include <gtest/gtest.h>

#include <cmath>
#include <memory>

namespace
{
Eigen::Vector3d toEigen(const btVector3& v) { return Eigen::Vector3d(v.x(), v.y(), v.z()); }

/// A plate along x from 0 to `length`, thin along y (thickness t), wide along z (width w),
/// clamped at x = 0 (every node there fixed).
std::unique_ptr<btFemBody> clampedPlate(double length, double t, double w, double youngsModulus)
{
	auto plate = std::make_unique<btFemBody>(btFemTetMesh::box(btVector3(btScalar(length / 2), btScalar(t / 2), btScalar(w / 2)), {10, 1, 4}),
											 btFemMaterial(btScalar(youngsModulus), btScalar(0.3), btScalar(1000)));
	plate->setName("plate");
	plate->transform(btTransform(btQuaternion::getIdentity(), btVector3(btScalar(length / 2), 0, 0)));
	for (int n = 0; n < plate->getNumNodes(); ++n)
		if (plate->getNodePosition(n).x() < 1e-6) plate->fixNode(n);
	return plate;
}

std::unique_ptr<btFemBody> ball(double radius, double youngsModulus, const btVector3& at)
{
	auto b = std::make_unique<btFemBody>(btFemTetMesh::sphere(btScalar(radius), 3), btFemMaterial(btScalar(youngsModulus), btScalar(0.3), btScalar(1000)));
	b->setName("robot");
	b->transform(btTransform(btQuaternion::getIdentity(), at));
	return b;
}

/// (1 / L_ref) * integral of the summed fields along the path, by a fine midpoint rule of its own.
double pathEnergyIntegral(const btFemGuidePathPlanner& planner, const std::vector<btVector3>& path)
{
	double sum = 0;
	for (size_t i = 1; i < path.size(); ++i)
	{
		const Eigen::Vector3d a = toEigen(path[i - 1]), b = toEigen(path[i]);
		const int n = std::max(1, int(std::ceil((b - a).norm() / 0.002)));
		for (int k = 0; k < n; ++k)
			for (int o = 0; o < planner.getNumObstacles(); ++o)
				sum += planner.getDeformationField(o).energyAt(a + ((k + 0.5) / n) * (b - a)) * (b - a).norm() / n;
	}
	return sum / (2 * planner.getRobotRadius());
}

/// The x at which the path crosses the plane y = h (first crossing).
double crossingX(const std::vector<btVector3>& path, double h)
{
	for (size_t i = 1; i < path.size(); ++i)
		if ((path[i - 1].y() - h) * (path[i].y() - h) <= 0 && path[i].y() != path[i - 1].y())
		{
			const double t = (h - path[i - 1].y()) / (path[i].y() - path[i - 1].y());
			return double(path[i - 1].x()) + t * double(path[i].x() - path[i - 1].x());
		}
	return NAN;
}
}  // namespace

// Hertz: F = (4/3) E* sqrt(r) delta^(3/2), U = integral of F; at delta = r the contact radius
// sqrt(r delta) reaches r, and a flat punch of radius r (Sneddon: stiffness 2 E* r) takes over.
TEST(PlannerEnergy, ContactEnergyIsHertzThenAFlatPunch)
{
	const double eStar = 2e6, r = 0.1;
	for (double delta : {0.001, 0.01, 0.05, 0.1})
		EXPECT_NEAR(btFemHeuristicDeformationField::contactForce(eStar, r, delta), 4.0 / 3.0 * eStar * std::sqrt(r * delta * delta * delta), 1e-9 * eStar);
	// The energy is the integral of the force, across delta = r too (trapezoid, 20000 pieces).
	for (double delta : {0.05, 0.1, 0.15, 0.3})
	{
		double work = 0;
		const int n = 20000;
		for (int i = 0; i < n; ++i)
			work += 0.5 * (btFemHeuristicDeformationField::contactForce(eStar, r, delta * i / n) +
						   btFemHeuristicDeformationField::contactForce(eStar, r, delta * (i + 1) / n)) * delta / n;
		EXPECT_NEAR(btFemHeuristicDeformationField::contactEnergy(eStar, r, delta), work, 1e-5 * work) << delta;
	}
	// Beyond r the stiffness is the flat punch's 2 E* r.
	const double k = (btFemHeuristicDeformationField::contactForce(eStar, r, 0.25) - btFemHeuristicDeformationField::contactForce(eStar, r, 0.2)) / 0.05;
	EXPECT_NEAR(k, 2 * eStar * r, 1e-9 * k);
	EXPECT_EQ(btFemHeuristicDeformationField::contactEnergy(eStar, r, -0.01), 0);
}

// Depth = r - distance to the surface outside, r + distance inside; a body held nowhere holds no
// energy (it is pushed aside, not deformed).
TEST(PlannerEnergy, DepthIsTheSpheresReachIntoTheSurface)
{
	btFemBody block(btFemTetMesh::box(btVector3(0.3f, 0.05f, 0.3f), {6, 2, 6}), btFemMaterial(1e5f, 0.3f, 1000));
	block.setName("block");
	const auto robot = ball(0.1, 1e6, btVector3(0, -1, 0));
	const btFemHeuristicDeformationField field(block, *robot, 0.1);
	EXPECT_NEAR(field.depthAt(Eigen::Vector3d(0.05, 0.08, 0.02)), 0.1 - 0.03, 1e-6);  // 0.03 above the top face
	EXPECT_NEAR(field.depthAt(Eigen::Vector3d(0.05, 0.02, 0.02)), 0.1 + 0.03, 1e-6);  // 0.03 inside it
	EXPECT_NEAR(field.depthAt(Eigen::Vector3d(0.36, 0, 0)), 0.1 - 0.06, 1e-6);        // beside the x face
	EXPECT_LE(field.depthAt(Eigen::Vector3d(0, 0.2, 0)), 0);
	EXPECT_EQ(field.energyAt(Eigen::Vector3d(0.05, 0.08, 0.02)), 0);  // no fixed node
	EXPECT_EQ(field.getName(), "block");
}

// A soft cantilever: its stiffness at the tip is beam theory's 3 E I / L^3 (I = w t^3 / 12), and
// as the contact is far stiffer than the bending, the energy is (1/2) k delta^2.
TEST(PlannerEnergy, ClampedPlateFollowsBeamTheory)
{
	const double L = 0.5, t = 0.02, w = 0.4, E = 1e5, r = 0.1;
	const auto plate = clampedPlate(L, t, w, E);
	const auto robot = ball(r, 1e6, btVector3(0, -1, 0));
	const btFemHeuristicDeformationField field(*plate, *robot, r);
	const double I = w * t * t * t / 12;
	EXPECT_NEAR(field.getSecondMoment(), I, 1e-5 * I);  // from float node positions
	const double kTip = 3 * E * I / (L * L * L);
	// Pushed on the top face at the tip, then half way: the clamped node (0, t/2, 0) is L, L/2 away.
	EXPECT_NEAR(field.bendingStiffnessAt(Eigen::Vector3d(L, t / 2, 0)), kTip, 1e-4 * kTip);
	EXPECT_NEAR(field.bendingStiffnessAt(Eigen::Vector3d(L / 2, t / 2, 0)), 8 * kTip, 8e-4 * kTip);  // L^-3
	int clamped = 0;
	while (!plate->isNodeFixed(clamped)) ++clamped;
	EXPECT_TRUE(std::isinf(field.bendingStiffnessAt(toEigen(plate->getNodePosition(clamped)))));  // at the clamp
	// The robot 0.01 m into the plate's top face near the tip: the contact point is right below it.
	const Eigen::Vector3d p(L - 0.01, t / 2 + r - 0.01, 0);
	Eigen::Vector3d contact;
	EXPECT_NEAR(field.depthAt(p, &contact), 0.01, 1e-6);
	EXPECT_NEAR((contact - Eigen::Vector3d(L - 0.01, t / 2, 0)).norm(), 0, 1e-6);
	const double k = 3 * E * I / std::pow(L - 0.01, 3);
	EXPECT_NEAR(field.bendingStiffnessAt(contact), k, 1e-4 * k);
	// The contact takes a little of the depth (Hertz is soft at tiny forces, F ~ d^1.5): 1 %.
	EXPECT_NEAR(field.energyAt(p), 0.5 * k * 0.01 * 0.01, 1e-2 * 0.5 * k * 0.01 * 0.01);
	// Twice the modulus, twice the energy (the bending is linear in E).
	const auto stiffer = clampedPlate(L, t, w, 2 * E);
	EXPECT_NEAR(btFemHeuristicDeformationField(*stiffer, *robot, r).energyAt(p), 2 * field.energyAt(p), 2e-3 * field.energyAt(p));
}

// A block clamped everywhere does not bend: what is left is the Hertz contact, E* from both
// bodies, and the block holds its compliance's share.
TEST(PlannerEnergy, ClampedBlockHoldsItsShareOfTheHertzEnergy)
{
	btFemBody block(btFemTetMesh::box(btVector3(0.3f, 0.3f, 0.3f), {3, 3, 3}), btFemMaterial(2e5f, 0.25f, 1000));
	block.setName("block");
	for (int n = 0; n < block.getNumNodes(); ++n) block.fixNode(n);
	const double r = 0.05;
	const auto robot = ball(r, 1e6, btVector3(0, -1, 0));
	const btFemHeuristicDeformationField field(block, *robot, r);
	const double co = (1 - 0.25 * 0.25) / 2e5, cr = (1 - 0.3 * 0.3) / 1e6, eStar = 1 / (co + cr);
	EXPECT_NEAR(field.getCombinedModulus(), eStar, 1e-6 * eStar);
	const double delta = 0.004;
	const Eigen::Vector3d p(0.01, 0.3 + r - delta, 0.02);
	const double hertz = 8.0 / 15.0 * eStar * std::sqrt(r) * std::pow(delta, 2.5) * co / (co + cr);
	// The contact point is on a face of fixed nodes: nothing bends, the contact takes it all.
	EXPECT_NEAR(field.energyAt(p), hertz, 1e-4 * hertz);  // float node positions: the depth to ~1e-8 m
}

namespace
{
/// two_routes without the simulation: a stiff plate | gap | rigid pillar | gap | soft plate, wall
/// at y = 0.4, start below and goal above the left gap.
struct TwoRoutes
{
	std::unique_ptr<btFemBody> m_robot, m_stiff, m_soft;
	btBoxShape m_pillarShape{btVector3(0.19f, 0.02f, 0.25f)};
	btCollisionObject m_pillar;

	TwoRoutes()
	{
		m_robot = ball(0.1, 1e6, btVector3(0.25f, 0, 0));
		m_stiff = std::make_unique<btFemBody>(btFemTetMesh::box(btVector3(0.6f, 0.02f, 0.25f), {12, 1, 5}), btFemMaterial(1e6f, 0.3f, 1000));
		m_stiff->setName("stiff");
		m_stiff->transform(btTransform(btQuaternion::getIdentity(), btVector3(-0.6f, 0.4f, 0)));
		m_soft = std::make_unique<btFemBody>(btFemTetMesh::box(btVector3(0.4f, 0.02f, 0.25f), {8, 1, 5}), btFemMaterial(2e4f, 0.3f, 1000));
		m_soft->setName("soft");
		m_soft->transform(btTransform(btQuaternion::getIdentity(), btVector3(1.1f, 0.4f, 0)));
		m_stiff->fixNodesInAabb(btVector3(-1.21f, 0.3f, -0.3f), btVector3(-1.19f, 0.5f, 0.3f));
		m_soft->fixNodesInAabb(btVector3(1.49f, 0.3f, -0.3f), btVector3(1.51f, 0.5f, 0.3f));
		m_pillarShape.setMargin(0);
		m_pillar.setCollisionShape(&m_pillarShape);
		m_pillar.getWorldTransform().setOrigin(btVector3(0.35f, 0.4f, 0));
	}
	std::unique_ptr<btFemGuidePathPlanner> planner(btFemPlanningObjective objective, double weight)
	{
		btFemGuidePathSettings s;
		s.m_shrinkMethod = btFemShrinkMethod::Heuristic;  // as two_routes.json
		s.m_plannerName = "PRMstar";
		s.m_seed = 2;
		s.m_timeLimit = 5;
		s.m_objective = objective;
		s.m_energyWeight = weight;
		s.m_clearance = 0.1;  // the robot's radius, as two_routes.json
		auto p = std::make_unique<btFemGuidePathPlanner>(m_robot.get(), std::vector<btFemBody*>{m_stiff.get(), m_soft.get()},
														 btVector3(-0.8f, -0.3f, -0.2f), btVector3(0.8f, 1.0f, 0.2f), s);
		p->addRigidObstacle(&m_pillar, "pillar");
		return p;
	}
	const btVector3 m_goal{0.25f, 0.8f, 0};
};
}  // namespace

// Length goes through the stiff gap (left of the pillar, x < 0.16); a high energy weight takes
// the soft one (right of it, x > 0.54) for a fraction of the predicted energy. The reported cost
// is the definition's, integrated here independently.
TEST(PlannerEnergy, EnergyObjectiveTakesTheSoftGap)
{
	TwoRoutes scene;
	const auto lengthPlanner = scene.planner(btFemPlanningObjective::Length, 0);
	const btFemGuidePathResult length = lengthPlanner->plan(scene.m_goal);
	ASSERT_TRUE(length.found) << length.error;
	EXPECT_LT(crossingX(length.path, 0.4), 0.16);
	EXPECT_EQ(length.cost, length.length);

	const double w = 100;
	const auto energyPlanner = scene.planner(btFemPlanningObjective::Energy, w);
	const btFemGuidePathResult energy = energyPlanner->plan(scene.m_goal);
	ASSERT_TRUE(energy.found) << energy.error;
	EXPECT_GT(crossingX(energy.path, 0.4), 0.54);
	EXPECT_LT(energy.predictedEnergy, 0.5 * length.predictedEnergy);
	EXPECT_GT(length.predictedEnergy, 0);
	const double expected = energy.length + w * pathEnergyIntegral(*energyPlanner, energy.path);
	EXPECT_NEAR(energy.cost, expected, 0.02 * expected);
	EXPECT_TRUE(energyPlanner->isPathFree(energy.path));

	// Weight 0: the energy objective optimizes the length alone, through the stiff gap, and is
	// no longer than the first-solution path.
	const btFemGuidePathResult shortest = scene.planner(btFemPlanningObjective::Energy, 0)->plan(scene.m_goal);
	ASSERT_TRUE(shortest.found) << shortest.error;
	EXPECT_LT(crossingX(shortest.path, 0.4), 0.16);
	EXPECT_LE(shortest.length, length.length + 1e-6);

	// The milestone budget, not the clock, ends the search: the same seed gives the same path.
	const btFemGuidePathResult again = energyPlanner->plan(scene.m_goal);
	ASSERT_EQ(again.path.size(), energy.path.size());
	for (size_t i = 0; i < energy.path.size(); ++i) EXPECT_EQ(again.path[i], energy.path[i]) << i;
}

// A soft block clamped at two edges, shrunk by the heuristic to a small core, between start and
// goal. Length goes straight past the core, through the block's original volume; with a high
// weight the path goes round the block, and simplification (validity-only in OMPL) must not
// shortcut it back through.
TEST(PlannerEnergy, SimplificationKeepsTheEnergyPathOutOfTheSoftBlock)
{
	auto robot = ball(0.1, 1e6, btVector3(0.03f, -0.5f, 0));
	btFemBody block(btFemTetMesh::box(btVector3(0.2f, 0.05f, 0.2f), {4, 1, 4}), btFemMaterial(1e3f, 0.3f, 1000));
	block.setName("block");
	for (int n = 0; n < block.getNumNodes(); ++n) if (std::abs(block.getNodePosition(n).x()) > 0.199f) block.fixNode(n);
	btFemGuidePathSettings s;
	s.m_shrinkMethod = btFemShrinkMethod::Heuristic;  // the heuristic field prices the soft block
	s.m_plannerName = "PRMstar";
	s.m_objective = btFemPlanningObjective::Length;
	btFemGuidePathPlanner planner(robot.get(), {&block}, btVector3(-0.7f, -0.7f, -0.25f), btVector3(0.7f, 0.7f, 0.25f), s);
	const btVector3 goal(0.03f, 0.5f, 0);
	const btFemGuidePathResult length = planner.plan(goal);
	ASSERT_TRUE(length.found) << length.error;
	EXPECT_GT(length.predictedEnergy, 0.01);
	s.m_objective = btFemPlanningObjective::Energy;
	s.m_energyWeight = 1e4;
	planner.getSettings() = s;
	const btFemGuidePathResult energy = planner.plan(goal);
	ASSERT_TRUE(energy.found) << energy.error;
	// Round the block: the robot's sphere does not reach it anywhere, so nothing is predicted.
	EXPECT_LT(energy.predictedEnergy, 1e-3 * length.predictedEnergy);
	EXPECT_GT(energy.length, length.length);
}

TEST(PlannerEnergy, BadSettingsNameTheField)
{
	auto expectError = [](const btFemGuidePathSettings& s, const std::string& field, const std::string& also) {
		try
		{
			s.validate();
			ADD_FAILURE() << "no error for " << field;
		}
		catch (const btFemError& e)
		{
			EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
			EXPECT_NE(std::string(e.what()).find(also), std::string::npos) << e.what();
		}
	};
	btFemGuidePathSettings s;
	s.m_objective = btFemPlanningObjective::Energy;  // with the default "PRM", which stops at its first path
	expectError(s, "m_objective", "'PRM'");
	s.m_plannerName = "RRTstar";
	EXPECT_NO_THROW(s.validate());
	s.m_energyWeight = -1;
	expectError(s, "m_energyWeight", "-1");
	s.m_energyWeight = NAN;
	expectError(s, "m_energyWeight", ">= 0");
	s.m_energyWeight = 1;
	s.m_energyMilestones = 0;
	expectError(s, "m_energyMilestones", "0");
	s.m_energyMilestones = 10;
	s.m_clearance = INFINITY;
	expectError(s, "m_clearance", "finite");
}

namespace
{
/// A Bullet world with the FEM extension, no gravity.
struct WorkWorld
{
	btDefaultCollisionConfiguration m_configuration;
	btCollisionDispatcher m_dispatcher{&m_configuration};
	btDbvtBroadphase m_broadphase;
	btSequentialImpulseConstraintSolver m_solver;
	btFemDynamicsWorld m_world{&m_dispatcher, &m_broadphase, &m_solver, &m_configuration};
	WorkWorld() { m_world.setGravity(btVector3(0, 0, 0)); }
};
}  // namespace

// Work-energy theorem of the discrete motion: the control forces' work equals the robot's kinetic
// plus elastic energy plus what backward Euler dissipates, sum of (1/2) m |dv|^2 per node and
// substep. No damping, no contact. Braking at the goal is negative work.
TEST(PlannerEnergy, FollowerWorkIsTheRobotsEnergyGain)
{
	WorkWorld w;
	btFemBody robot(btFemTetMesh::sphere(0.1f, 3), btFemMaterial(1e5f, 0.3f, 1000));
	robot.setName("ball");
	w.m_world.addFemBody(&robot);
	const std::vector<btVector3> path = {btVector3(0, 0, 0), btVector3(1, 0, 0)};
	btFemPathFollower follower(&robot, path, 0.05f, 2.0f, 0.5f);
	w.m_world.addAction(&follower);
	const btScalar h = btScalar(1.0 / 240);
	const std::vector<double>& mass = robot.getSharedSettings().m_nodeMass;
	Eigen::VectorXd v = robot.getVelocities();
	double dissipated = 0, peakWork = 0, peakKinetic = 0;
	for (int step = 0; step < 240 * 4; ++step)
	{
		w.m_world.stepSimulation(h, 1, h);
		const Eigen::VectorXd vNew = robot.getVelocities();
		for (int n = 0; n < robot.getNumNodes(); ++n) dissipated += 0.5 * mass[size_t(n)] * (vNew.segment<3>(3 * n) - v.segment<3>(3 * n)).squaredNorm();
		v = vNew;
		double kinetic = 0;
		for (int n = 0; n < robot.getNumNodes(); ++n) kinetic += 0.5 * mass[size_t(n)] * v.segment<3>(3 * n).squaredNorm();
		const double energy = kinetic + double(robot.getElasticEnergy()) + dissipated;
		ASSERT_NEAR(follower.getTotalWork(), energy, 1e-3 * std::max(energy, 1e-3)) << "step " << step;
		peakWork = std::max(peakWork, follower.getTotalWork());
		peakKinetic = std::max(peakKinetic, kinetic);
	}
	EXPECT_TRUE(follower.goalReached());
	// At 0.5 m/s the ball (4.2 kg) holds about 0.52 J; the work to get there is that and a few % more.
	EXPECT_GT(peakKinetic, 0.45);
	EXPECT_LT(peakWork, 1.1 * peakKinetic + 0.05);
	EXPECT_LT(follower.getTotalWork(), 0.5 * peakWork);  // braked to rest: the kinetic energy is taken back
	w.m_world.removeAction(&follower);
	w.m_world.removeFemBody(&robot);
}
