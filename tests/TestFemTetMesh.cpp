// btFemTetMesh: generators, validation, boundary extraction.
#include <BulletFEM/btFemError.h>
#include <BulletFEM/btFemTetMesh.h>

#include <gtest/gtest.h>
#include <cmath>
#include <set>
#include <string>

namespace
{
/// Volume enclosed by the boundary by the divergence theorem: sum of (c . n) A / 3 over
/// triangles. It equals the tet volume only if every boundary triangle faces outward.
double enclosedVolume(const btFemTetMesh& mesh)
{
	double sum = 0;
	for (const auto& tri : mesh.getBoundaryTriangles())
	{
		const btVector3 a = mesh.getNode(tri[0]), b = mesh.getNode(tri[1]), c = mesh.getNode(tri[2]);
		sum += double(a.dot(b.cross(c))) / 6.0;
	}
	return sum;
}

void expectErrorContaining(const std::vector<btVector3>& nodes, const std::vector<btFemTetMesh::Tet>& tets, const std::string& fragment)
{
	try
	{
		btFemTetMesh::fromArrays(nodes, tets, "unit");
		FAIL() << "expected btFemError containing '" << fragment << "'";
	}
	catch (const btFemError& e)
	{
		EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
	}
}

const std::vector<btVector3> kCorners = {btVector3(0, 0, 0), btVector3(1, 0, 0), btVector3(0, 1, 0), btVector3(0, 0, 1), btVector3(1, 1, 1)};
}  // namespace

TEST(FemTetMesh, BoxCountsVolumeAndBoundary)
{
	const btFemTetMesh mesh = btFemTetMesh::box(btVector3(1.0f, 0.5f, 0.25f), 4, 3, 2);
	EXPECT_EQ(mesh.getNumNodes(), 5 * 4 * 3);
	EXPECT_EQ(mesh.getNumTets(), 6 * 4 * 3 * 2);
	EXPECT_NEAR(mesh.computeVolume(), 2.0 * 1.0 * 0.5, 1e-5);
	// Two triangles per boundary quad.
	EXPECT_EQ(int(mesh.getBoundaryTriangles().size()), 2 * 2 * (4 * 3 + 3 * 2 + 4 * 2));
	EXPECT_NEAR(enclosedVolume(mesh), 1.0, 1e-5);
	for (int i = 0; i < mesh.getNumTets(); ++i) EXPECT_GT(mesh.getTetVolume(i), 0);
	EXPECT_EQ(mesh.getNumReorientedTets(), 0);
}

TEST(FemTetMesh, SphereIsAClosedConformingBall)
{
	const double r = 0.5;
	const btFemTetMesh mesh = btFemTetMesh::sphere(btScalar(r), 8);
	const double ball = 4.0 / 3.0 * M_PI * r * r * r;
	EXPECT_NEAR(mesh.computeVolume() / ball, 1.0, 0.03);
	EXPECT_NEAR(enclosedVolume(mesh), mesh.computeVolume(), 1e-5);
	double minVolume = 1e30;
	for (int i = 0; i < mesh.getNumTets(); ++i) minVolume = std::min(minVolume, mesh.getTetVolume(i));
	EXPECT_GT(minVolume, 1e-3 * mesh.computeVolume() / mesh.getNumTets());  // no slivers
	for (const auto& tri : mesh.getBoundaryTriangles())
		for (int n : tri) EXPECT_NEAR(mesh.getNode(n).length(), r, 1e-5);
	// A closed 2-manifold of genus 0: V - E + F = 2 on the boundary.
	std::set<std::pair<int, int>> edges;
	std::set<int> vertices;
	for (const auto& tri : mesh.getBoundaryTriangles())
		for (int k = 0; k < 3; ++k)
		{
			vertices.insert(tri[size_t(k)]);
			edges.insert(std::minmax(tri[size_t(k)], tri[size_t((k + 1) % 3)]));
		}
	EXPECT_EQ(int(vertices.size()) - int(edges.size()) + int(mesh.getBoundaryTriangles().size()), 2);
}

TEST(FemTetMesh, InvertedTetIsReorientedAndCounted)
{
	const btFemTetMesh mesh = btFemTetMesh::fromArrays(kCorners, {{0, 2, 1, 3}}, "unit");
	EXPECT_EQ(mesh.getNumReorientedTets(), 1);
	EXPECT_NEAR(mesh.getTetVolume(0), 1.0 / 6.0, 1e-7);
	EXPECT_NEAR(enclosedVolume(mesh), 1.0 / 6.0, 1e-7);
}

TEST(FemTetMesh, InvalidInputNamesTheTet)
{
	expectErrorContaining(kCorners, {{0, 1, 2, 3}, {0, 1, 2, 7}}, "tet 1: node index 7 out of range");
	expectErrorContaining(kCorners, {{0, 1, 2, -1}}, "tet 0: node index -1 out of range");
	expectErrorContaining(kCorners, {{0, 1, 2, 3}, {3, 2, 1, 0}}, "tet 1: duplicates tet 0");
	expectErrorContaining(kCorners, {{0, 1, 1, 3}}, "tet 0: repeats a node");
	// Nodes 0, 1, 2 and (1,1,0) are coplanar.
	std::vector<btVector3> flat = kCorners;
	flat.push_back(btVector3(1, 1, 0));
	expectErrorContaining(flat, {{0, 1, 2, 3}, {0, 1, 2, 5}}, "tet 1: zero volume");
	expectErrorContaining(kCorners, {}, "no tets");
	std::vector<btVector3> bad = kCorners;
	bad[2].setY(std::nanf(""));
	expectErrorContaining(bad, {{0, 1, 2, 3}}, "node 2 has a non-finite coordinate");
}

TEST(FemTetMesh, GeneratorArgumentsAreChecked)
{
	EXPECT_THROW(btFemTetMesh::box(btVector3(1, 1, 1), 0, 1, 1), btFemError);
	EXPECT_THROW(btFemTetMesh::box(btVector3(1, -1, 1), 2), btFemError);
	EXPECT_THROW(btFemTetMesh::sphere(-1, 4), btFemError);
	EXPECT_THROW(btFemTetMesh::sphere(1, 1), btFemError);
}

// Issue 14: the ring generator closes on itself. Its volume is the polygonal annulus, N/2 sin(2 pi/N)
// (b^2 - a^2), times the thickness; the boundary encloses the same volume (a seam left open would
// add inner faces there), and it has the boundary of a solid torus: V - E + F = 0 on its surface.
TEST(FemTetMesh, RingIsAClosedAnnulus)
{
	const int around = 24;
	const btFemTetMesh mesh = btFemTetMesh::ring(0.09f, 0.3f, 0.03f, around, 4, 2);
	EXPECT_EQ(mesh.getNumNodes(), around * 5 * 3);
	EXPECT_EQ(mesh.getNumTets(), 6 * around * 4 * 2);
	const double annulus = 0.5 * around * std::sin(2 * M_PI / around) * (0.3 * 0.3 - 0.09 * 0.09);
	EXPECT_NEAR(mesh.computeVolume(), annulus * 0.06, 1e-5);
	EXPECT_NEAR(enclosedVolume(mesh), mesh.computeVolume(), 1e-5);
	for (int i = 0; i < mesh.getNumTets(); ++i) EXPECT_GT(mesh.getTetVolume(i), 0);
	std::set<std::pair<int, int>> edges;
	std::set<int> vertices;
	for (const btFemTetMesh::Triangle& t : mesh.getBoundaryTriangles())
		for (int k = 0; k < 3; ++k)
		{
			vertices.insert(t[size_t(k)]);
			edges.insert(std::minmax(t[size_t(k)], t[size_t((k + 1) % 3)]));
		}
	EXPECT_EQ(int(vertices.size()) - int(edges.size()) + int(mesh.getBoundaryTriangles().size()), 0);
	EXPECT_THROW(btFemTetMesh::ring(0.3f, 0.1f, 0.03f, 24, 4, 2), btFemError);
	EXPECT_THROW(btFemTetMesh::ring(0.1f, 0.3f, 0.03f, 2, 4, 2), btFemError);
}
