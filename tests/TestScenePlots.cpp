// plots.png and series.csv (issue 13, defect 8): a volume ratio that varies by 1e-7 must still be
// readable, and the panel's text must not overlap.
#include "render/Plot.h"
#include "scene/SceneRunner.h"
#include "scene/SceneWorld.h"

#include <Eigen/Geometry>
#include "SceneTestUtil.h"

#include <gtest/gtest.h>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <set>
#include <sstream>
#include <string>
#include <unistd.h>

namespace
{
/// Tick labels must tell the ticks apart and read back as their values.
void expectReadableTicks(double lo, double hi)
{
	const std::vector<PlotTick> ticks = plotTicks(lo, hi);
	ASSERT_GE(ticks.size(), 3u) << lo << " .. " << hi;
	const double step = ticks[1].m_value - ticks[0].m_value;
	std::set<std::string> distinct;
	for (const PlotTick& t : ticks)
	{
		distinct.insert(t.m_label);
		EXPECT_NEAR(std::strtod(t.m_label.c_str(), nullptr), t.m_value, 0.01 * step) << "label '" << t.m_label << "'";
	}
	EXPECT_EQ(distinct.size(), ticks.size()) << "ticks over " << lo << " .. " << hi << " share a label";
}
}  // namespace

TEST(ScenePlots, TickLabelsTellTinyVariationsApart)
{
	expectReadableTicks(1 - 1e-7, 1 + 1e-7);      // a volume ratio held by the constraint
	expectReadableTicks(0.9999, 1.0001);
	expectReadableTicks(1234.5, 1234.6);
	expectReadableTicks(0, 1);                     // ordinary ranges keep working
	expectReadableTicks(-3e-9, 5e-9);
}

TEST(ScenePlots, UnitLabelDoesNotOverlapTheTitle)
{
	for (int height : {300, 450, 900})
	{
		const PlotPanelLayout l = plotPanelLayout(0, 0, 700, height);
		// A line of text of size s occupies about [baseline - s, baseline + s/3] vertically; both
		// lines start at the panel's left edge, so they must be apart vertically.
		const int titleTop = l.m_titleBaseline - l.m_titleSize, titleBottom = l.m_titleBaseline + l.m_titleSize / 3;
		const int unitTop = l.m_unitBaseline - l.m_unitSize, unitBottom = l.m_unitBaseline + l.m_unitSize / 3;
		EXPECT_TRUE(unitTop >= titleBottom || unitBottom <= titleTop) << "title [" << titleTop << ", " << titleBottom << "], unit [" << unitTop << ", " << unitBottom << "]";
		EXPECT_LE(unitBottom, l.m_top) << "the unit label runs into the plot area";
		EXPECT_GE(titleTop, 0);
	}
}

namespace
{
/// Volume of a tet mesh's tets at node positions x (independent of btFemBody).
double meshVolume(const btFemTetMesh& mesh, const Eigen::VectorXd& x)
{
	double volume = 0;
	for (int t = 0; t < mesh.getNumTets(); ++t)
	{
		const btFemTetMesh::Tet& tet = mesh.getTet(t);
		const Eigen::Vector3d a = x.segment<3>(3 * tet[0]);
		volume += (x.segment<3>(3 * tet[1]) - a).dot((x.segment<3>(3 * tet[2]) - a).cross(x.segment<3>(3 * tet[3]) - a)) / 6;
	}
	return volume;
}

}  // namespace

// series.csv printed the volume ratio with six digits: "1" for a body the constraint holds to
// 1e-7. Its last row is the final state, so it must match the volume of the final positions.
TEST(ScenePlots, SeriesCsvResolvesTheVolumeChange)
{
	char dir[] = "/tmp/bulletfem_series_XXXXXX";
	ASSERT_NE(mkdtemp(dir), nullptr);
	// At 1 s the robot has pushed sphere_a, whose volume is then 1.2e-7 above its rest volume.
	const SceneDescription scene = loadSceneFile(std::string(BULLETFEM_SOURCE_DIR) + "/data/scenes/spheres.json");
	std::vector<Eigen::VectorXd> finalPositions;
	SceneRunOptions options;
	options.m_outDir = dir;
	options.m_render = false;
	options.m_quiet = true;
	options.m_duration = 1.0;
	options.m_finalPositions = &finalPositions;
	runScene(scene, options);
	std::ifstream in(std::string(dir) + "/series.csv");
	std::string header, line, last;
	ASSERT_TRUE(std::getline(in, header));
	while (std::getline(in, line)) last = line;
	const std::vector<std::string> names = splitCsv(header), values = splitCsv(last);
	ASSERT_EQ(names.size(), values.size());
	ASSERT_EQ(finalPositions.size(), scene.m_bodies.size());
	for (size_t b = 0; b < scene.m_bodies.size(); ++b)
	{
		const btFemTetMesh rest = SceneWorld::buildMesh(scene, b);
		Eigen::VectorXd x0(3 * rest.getNumNodes());
		for (int i = 0; i < rest.getNumNodes(); ++i) x0.segment<3>(3 * i) = Eigen::Vector3d(rest.getNode(i).x(), rest.getNode(i).y(), rest.getNode(i).z());
		const double ratio = meshVolume(rest, finalPositions[b]) / meshVolume(rest, x0);
		size_t column = 0;
		while (column < names.size() && names[column] != "volume_ratio_" + scene.m_bodies[b].m_name) ++column;
		ASSERT_LT(column, names.size()) << scene.m_bodies[b].m_name;
		EXPECT_NEAR(std::strtod(values[column].c_str(), nullptr), ratio, 1e-10)
			<< scene.m_bodies[b].m_name << ": series.csv says " << values[column] << ", the final positions " << ratio;
	}
	std::system((std::string("rm -rf '") + dir + "'").c_str());
}
