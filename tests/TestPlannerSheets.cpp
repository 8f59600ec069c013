// Issue 31, staggered plates: thin sheets (btFemFindSheets). A robot gets past a sheet thinner
// than itself only round an edge within its reach, so a sheet's inside (farther than the robot's
// contact radius from every edge) is solid for its centre; and a path that pushes a sheet's edge
// must not then turn back over the sheet. Checked against the geometry: distances to the plate's
// rim computed here, volumes of the strips by hand.
#include <BulletFEM/BulletFEM.h>
#include <BulletFEM/BulletFEMPlanner.h>
#include <BulletFEM/btFemSheetCrossing.h>
#include "PlannerTestScenes.h"

#include <Eigen/Geometry>
#include <gtest/gtest.h>
#include <algorithm>
#include <array>
#include <cmath>
#include <memory>
#include <vector>

namespace
{
struct RestMesh
{
	explicit RestMesh(const btFemTetMesh& mesh)
	{
		for (int i = 0; i < mesh.getNumNodes(); ++i) m_nodes.emplace_back(mesh.getNode(i).x(), mesh.getNode(i).y(), mesh.getNode(i).z());
		for (int t = 0; t < mesh.getNumTets(); ++t) m_tets.push_back(mesh.getTet(t));
	}
	Eigen::Vector3d at(const btFemTetPiece& piece, int corner) const
	{
		Eigen::Vector3d p = Eigen::Vector3d::Zero();
		for (int k = 0; k < 4; ++k) p += piece.m_corners[size_t(corner)][k] * m_nodes[size_t(m_tets[size_t(piece.m_tet)][size_t(k)])];
		return p;
	}
	Eigen::Vector3d centre(const btFemTetPiece& piece) const { return 0.25 * (at(piece, 0) + at(piece, 1) + at(piece, 2) + at(piece, 3)); }
	double volume(const btFemTetPiece& piece) const
	{
		return std::abs((at(piece, 1) - at(piece, 0)).dot((at(piece, 2) - at(piece, 0)).cross(at(piece, 3) - at(piece, 0)))) / 6;
	}
	double volume(const std::vector<btFemTetPiece>& pieces) const
	{
		double v = 0;
		for (const btFemTetPiece& p : pieces) v += volume(p);
		return v;
	}
	double size(const btFemTetPiece& piece) const
	{
		double longest = 0;
		for (int a = 0; a < 4; ++a)
			for (int b = a + 1; b < 4; ++b) longest = std::max(longest, (at(piece, a) - at(piece, b)).norm());
		return longest;
	}
	std::vector<Eigen::Vector3d> m_nodes;
	std::vector<std::array<int, 4>> m_tets;
};
}  // namespace

// A plate 1 x 0.04 x 0.6 (half extents 0.5, 0.02, 0.3) and a robot of contact radius 0.1: all of
// it is thin; its inside is the plate less a strip of width 0.1 along the rim, up to the pieces'
// size; the strip is the rest.
TEST(PlannerSheets, APlatesInsideIsThePlateLessAStripOfTheRadiusAlongItsRim)
{
	const double r = 0.1, hx = 0.5, ht = 0.02, hz = 0.3;
	const RestMesh mesh(btFemTetMesh::box(btVector3(btScalar(hx), btScalar(ht), btScalar(hz)), {10, 1, 6}));
	const btFemSheetPieces sheets = btFemFindSheets(mesh.m_nodes, mesh.m_tets, {}, r);
	ASSERT_FALSE(sheets.m_inside.empty());
	ASSERT_FALSE(sheets.m_edges.empty());
	const double plate = 8 * hx * ht * hz;
	EXPECT_NEAR(mesh.volume(sheets.m_inside) + mesh.volume(sheets.m_edges), plate, 1e-6 * plate);  // all of it is thin (nodes in float)
	const double inside = (2 * hx - 2 * r) * 2 * ht * (2 * hz - 2 * r);
	EXPECT_NEAR(mesh.volume(sheets.m_inside), inside, 0.15 * inside);
	// Every piece is on its side of the line, to within its own size.
	for (const btFemTetPiece& p : sheets.m_inside)
	{
		const Eigen::Vector3d c = mesh.centre(p);
		EXPECT_GE(std::min(hx - std::abs(c.x()), hz - std::abs(c.z())), r - mesh.size(p)) << c.transpose();
	}
	for (const btFemTetPiece& p : sheets.m_edges)
	{
		const Eigen::Vector3d c = mesh.centre(p);
		EXPECT_LE(std::min(hx - std::abs(c.x()), hz - std::abs(c.z())), r + mesh.size(p)) << c.transpose();
	}
}

// Material thicker than the robot is no sheet: a block 0.5 m on a side, robot radius 0.1.
TEST(PlannerSheets, ABlockThickerThanTheRobotIsNoSheet)
{
	const RestMesh mesh(btFemTetMesh::box(btVector3(0.25f, 0.25f, 0.25f), 5));
	const btFemSheetPieces sheets = btFemFindSheets(mesh.m_nodes, mesh.m_tets, {}, 0.1);
	EXPECT_TRUE(sheets.m_inside.empty());
	// Only its rim is thin (a line of length 0.2 through a point near an edge can leave at both
	// ends): at most the material within 0.1 of two faces at once.
	const double rim = 12 * 0.5 * 0.1 * 0.1;
	EXPECT_LE(mesh.volume(sheets.m_edges), rim);
}

// A washer (a ring 0.02 thick, hole radius 0.1, outer radius 0.5): its inside keeps the robot's
// radius from the hole and from the outer rim.
TEST(PlannerSheets, AWashersInsideKeepsTheRadiusFromTheHole)
{
	const double r = 0.1, inner = 0.1, outer = 0.5;
	const RestMesh mesh(btFemTetMesh::ring(btScalar(inner), btScalar(outer), 0.01f, 32, 8, 1));
	const btFemSheetPieces sheets = btFemFindSheets(mesh.m_nodes, mesh.m_tets, {}, r);
	ASSERT_FALSE(sheets.m_inside.empty());
	for (const btFemTetPiece& p : sheets.m_inside)
	{
		const Eigen::Vector3d c = mesh.centre(p);
		// The ring's axis: the thin direction (the generator's: z).
		const double radial = std::hypot(c.x(), c.y());
		EXPECT_GE(radial - inner, r - mesh.size(p));
		EXPECT_GE(outer - radial, r - mesh.size(p));
	}
}

namespace
{
std::unique_ptr<btFemBody> plate(const std::string& name, double halfLength, double centreX, double y, double wallX)
{
	auto body = std::make_unique<btFemBody>(btFemTetMesh::box(btVector3(btScalar(halfLength), 0.02f, 0.15f), {6, 1, 2}),
											btFemMaterial(btScalar(1e5), 0.3f, 1000));
	body->setName(name);
	body->transform(btTransform(btQuaternion::getIdentity(), btVector3(btScalar(centreX), btScalar(y), 0)));
	for (int i = 0; i < body->getNumNodes(); ++i)
		if (std::abs(double(body->getNodePosition(i).x()) - wallX) < 1e-4) body->fixNode(i);
	return body;
}
}  // namespace

// staggered_plates at the planner: three levels of soft plates (10 times softer than the robot),
// each with a gap wider than the robot, alternating sides. The straight way would push each
// level's plate tip up and turn back over the plate; the robot then carries the tip into the next
// level and is pinned (docs/results.md). The path keeps the robot's body off the tips instead:
// each level is crossed at least the robot's contact radius beyond the nearest tip.
TEST(PlannerSheets, StaggeredPlatesArePassedThroughTheGapsClearOfTheTips)
{
	auto robot = std::make_unique<btFemBody>(btFemTetMesh::sphere(0.1f, 3), btFemMaterial(btScalar(1e6), 0.3f, 1000));
	robot->setName("robot");
	// Gaps 0.25 wide at x = 0.25, -0.25, 0.25 (tips at 0.125 / 0.375, -0.375 / -0.125, ...).
	std::vector<std::unique_ptr<btFemBody>> plates;
	const double levels[3] = {0.3, 0.65, 1.0};
	for (int k = 0; k < 3; ++k)
	{
		const bool gapRight = k != 1;
		const double y = levels[k];
		if (gapRight)
		{
			plates.push_back(plate("long", 0.3625, -0.2375, y, -0.6));
			plates.push_back(plate("short", 0.1125, 0.4875, y, 0.6));
		}
		else
		{
			plates.push_back(plate("short", 0.1125, -0.4875, y, -0.6));
			plates.push_back(plate("long", 0.3625, 0.2375, y, 0.6));
		}
	}
	std::vector<btFemBody*> obstacles;
	for (auto& p : plates) obstacles.push_back(p.get());
	btFemGuidePathSettings settings;
	settings.m_physical.m_pushAcceleration = 3;
	settings.m_timeLimit = 10;
	btFemGuidePathPlanner planner(robot.get(), obstacles, btVector3(-0.6f, -0.3f, -0.05f), btVector3(0.6f, 1.55f, 0.05f), settings);
	const btFemGuidePathResult result = planner.plan(btVector3(0, 1.3f, 0));
	ASSERT_TRUE(result.found) << result.error;
	EXPECT_TRUE(result.keptOffSheetEdges);
	const double contact = planner.getBodyRadius() - planner.getRobotSqueeze();  // what it keeps from held material
	for (int k = 0; k < 3; ++k)
	{
		const bool gapRight = k != 1;
		const double tipA = gapRight ? 0.125 : -0.375, tipB = gapRight ? 0.375 : -0.125;
		for (size_t i = 1; i < result.path.size(); ++i)
		{
			const double a = result.path[i - 1].y() - levels[k], b = result.path[i].y() - levels[k];
			if (a * b > 0) continue;
			const double t = a == b ? 0 : a / (a - b);
			const double x = result.path[i - 1].x() + t * (result.path[i].x() - result.path[i - 1].x());
			EXPECT_GE(std::min(x - tipA, tipB - x), contact * 0.99) << "level " << k << " crossed at x = " << x;
		}
	}
}

// The paper's parallel plates (a gap half the robot's width between two soft plates' tips, no way
// round): pushing both tips apart and going straight on is the way, and stays so. The path crosses
// between the tips, not kept off them.
TEST(PlannerSheets, TheParallelPlatesGapIsStillSqueezedThrough)
{
	PlannerScene scene = makeParallelPlates();
	btFemGuidePathSettings settings;
	settings.m_timeLimit = 10;
	btFemGuidePathPlanner planner = scene.makePlanner(settings);
	const btFemGuidePathResult result = planner.plan(scene.m_goal);
	ASSERT_TRUE(result.found) << result.error;
	EXPECT_FALSE(result.keptOffSheetEdges);
	bool between = false;
	for (size_t i = 1; i < result.path.size(); ++i)
	{
		const double a = result.path[i - 1].y() - 1.0, b = result.path[i].y() - 1.0;
		if (a * b > 0) continue;
		const double t = a == b ? 0 : a / (a - b);
		between = between || std::abs(result.path[i - 1].x() + t * (result.path[i].x() - result.path[i - 1].x())) < 0.1;
	}
	EXPECT_TRUE(between);
	EXPECT_LT(result.length, 1.15 * (scene.m_goal - scene.m_robot->getNodePosition(planner.getControlNode())).length());
}
