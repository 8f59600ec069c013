// Volume preservation: linear elasticity loses volume when squeezed; the constraint keeps it.
#include "FemTestUtil.h"

#include "btFemImplicitIntegrator.h"
#include "btFemVolumeConstraint.h"

#include <gtest/gtest.h>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>

namespace
{
/// Squeezes a cube between its clamped bottom face and its top face, which is driven down by
/// 30 % of the height; the side faces are free to bulge. Returns the final volume ratio.
struct SqueezeResult
{
	double m_volumeRatio;      ///< V / V0 of the whole body
	double m_worstRegion;      ///< max |V_r / V_r0 - 1| over the constraint regions
	double m_heightRatio;      ///< achieved compression
	bool m_finite;             ///< no NaN
};

SqueezeResult squeeze(double poisson, bool constrained, int regions)
{
	FemTestWorld world;
	btFemBody body(btFemTetMesh::box(btVector3(0.1f, 0.1f, 0.1f), 4), btFemMaterial(1e5f, btScalar(poisson), 1000, 5.0f));
	if (constrained) body.setVolumeConstraint(true, regions, 1e-4);
	body.fixNodesInAabb(btVector3(-1, -0.1001f, -1), btVector3(1, -0.0999f, 1));
	std::vector<int> top;
	for (int i = 0; i < body.getNumNodes(); ++i)
		if (body.getNodeRestPosition(i).y() > 0.0999f)
		{
			body.fixNode(i);
			top.push_back(i);
		}
	world.m_world.addFemBody(&body);
	const btScalar h = btScalar(1.0 / 60), speed = btScalar(0.06 / 1.0);  // 6 cm in 1 s
	for (int step = 0; step < 120; ++step)
	{
		for (int n : top) body.setNodeVelocity(n, btVector3(0, step < 60 ? -speed : 0, 0));
		world.step(1, h);
	}
	SqueezeResult r{};
	r.m_volumeRatio = body.getVolume() / body.getRestVolume();
	r.m_heightRatio = (body.getNodePosition(top[0]).y() + 0.1) / 0.2;
	r.m_finite = body.getPositions().allFinite();
	r.m_worstRegion = 0;
	if (constrained)
	{
		btFemVolumeConstraint regionsOf(body.getSharedSettings(), regions, 1e-4);
		for (int k = 0; k < regionsOf.getNumRegions(); ++k)
		{
			double v = 0, v0 = 0;
			for (int e : regionsOf.getRegionTets(k))
			{
				const std::array<int, 4>& t = body.getSharedSettings().m_tets[size_t(e)].m_nodes;
				const btVector3 p0 = body.getNodePosition(t[0]);
				v += (body.getNodePosition(t[1]) - p0).dot((body.getNodePosition(t[2]) - p0).cross(body.getNodePosition(t[3]) - p0)) / 6.0;
				v0 += body.getSharedSettings().m_tets[size_t(e)].m_volume;
			}
			r.m_worstRegion = std::max(r.m_worstRegion, std::abs(v / v0 - 1));
		}
	}
	std::printf("squeeze nu=%.2f constrained=%d regions=%d: height %.3f, V/V0 %.4f, worst region error %.4f\n", poisson, int(constrained), regions,
				r.m_heightRatio, r.m_volumeRatio, r.m_worstRegion);
	return r;
}
}  // namespace

TEST(FemVolume, LinearElasticityAloneLosesVolume)
{
	// Small-strain theory: dV/V = -(1 - 2 nu) eps, i.e. ~12 % at 30 % compression for nu = 0.3.
	const SqueezeResult r = squeeze(0.3, false, 1);
	ASSERT_TRUE(r.m_finite);
	EXPECT_NEAR(r.m_heightRatio, 0.7, 0.01);
	EXPECT_LT(r.m_volumeRatio, 0.95);
}

TEST(FemVolume, ConstraintKeepsTotalVolumeWithinOnePercent)
{
	const SqueezeResult r = squeeze(0.3, true, 1);
	ASSERT_TRUE(r.m_finite);
	EXPECT_NEAR(r.m_heightRatio, 0.7, 0.01);
	EXPECT_NEAR(r.m_volumeRatio, 1.0, 0.01);
}

TEST(FemVolume, RegionConstraintsKeepEachRegionWithinOnePercent)
{
	const SqueezeResult r = squeeze(0.3, true, 8);
	ASSERT_TRUE(r.m_finite);
	EXPECT_NEAR(r.m_volumeRatio, 1.0, 0.01);
	EXPECT_LT(r.m_worstRegion, 0.01);
}

TEST(FemVolume, ConstraintNeverAddsKineticEnergy)
{
	// A spinning, wobbling free body: projecting positions and removing dV/dt from velocities
	// are mass-weighted projections, so kinetic energy can only fall.
	FemTestWorld world;
	btFemBody body(btFemTetMesh::sphere(0.1f, 4), btFemMaterial(1e4f, 0.3f, 1000));
	body.setVolumeConstraint(true, 4, 1e-4);
	for (int i = 0; i < body.getNumNodes(); ++i)
	{
		const btVector3 p = body.getNodeRestPosition(i);
		body.setNodeVelocity(i, btVector3(0, 5, 0).cross(p) + 2 * p);  // spin + expansion
	}
	world.m_world.addFemBody(&body);
	double previous = body.getKineticEnergy() + body.getElasticEnergy();
	for (int step = 0; step < 60; ++step)
	{
		world.step(1, btScalar(1.0 / 60));
		const double energy = body.getKineticEnergy() + body.getElasticEnergy();
		EXPECT_LE(energy, previous * (1 + 1e-6)) << step;
		EXPECT_LT(body.getLastStepStats().m_volumeError, 2e-4);
		previous = energy;
	}
}

TEST(FemVolume, BadRegionCountIsAnError)
{
	btFemBody body(btFemTetMesh::box(btVector3(1, 1, 1), 1), btFemMaterial());
	EXPECT_THROW(body.setVolumeConstraint(true, 0), btFemError);
	EXPECT_THROW(body.setVolumeConstraint(true, 7), btFemError);
	EXPECT_THROW(body.setVolumeConstraint(true, 1, -1), btFemError);
}

namespace
{
/// Elastic energy of `body`'s mesh at positions x, after the volume projection of a uniform
/// compression to 95 % of the rest volume, in the metric of a step of length h (or of the mass).
struct CompressedProjection
{
	double m_compressedEnergy;  ///< strain energy of the compressed start
	double m_projectedEnergy;   ///< after the projection
	double m_volumeError;       ///< |V / V0 - 1| after it
};

CompressedProjection projectCompressed(const btFemBody& body, double h, bool inStepMetric)
{
	const btFemSharedSettings& shared = body.getSharedSettings();
	const int n = body.getNumNodes();
	Eigen::VectorXd x(3 * n), v = Eigen::VectorXd::Zero(3 * n), forces = Eigen::VectorXd::Zero(3 * n);
	const double scale = std::cbrt(0.95);
	for (int i = 0; i < n; ++i) x.segment<3>(3 * i) = scale * shared.m_restPositions[size_t(i)];
	std::vector<unsigned char> fixed(size_t(n), 0);
	std::vector<Eigen::Matrix3d> rotations(shared.m_tets.size(), Eigen::Matrix3d::Identity());
	btFemImplicitIntegrator integrator(shared);
	btFemStepStats stats;
	Eigen::VectorXd xStep = x;
	integrator.prepare(btFemBodyStateView{xStep, v, forces, fixed, rotations}, h, Eigen::Vector3d::Zero(), btFemSolverSettings(), stats);
	CompressedProjection r{};
	r.m_compressedEnergy = integrator.elasticEnergy(x, rotations);
	btFemVolumeConstraint constraint(shared, 1, 1e-4);
	constraint.project(x, v, fixed, inStepMetric ? &integrator.getMatrix() : nullptr);
	integrator.updateRotations(x, rotations);
	r.m_projectedEnergy = integrator.elasticEnergy(x, rotations);
	double volume = 0;
	for (const btFemTetRestData& t : shared.m_tets)
	{
		const Eigen::Vector3d p0 = x.segment<3>(3 * t.m_nodes[0]);
		volume += (x.segment<3>(3 * t.m_nodes[1]) - p0).dot((x.segment<3>(3 * t.m_nodes[2]) - p0).cross(x.segment<3>(3 * t.m_nodes[3]) - p0)) / 6;
	}
	r.m_volumeError = std::abs(volume / shared.m_restVolume - 1);
	std::printf("compressed to 95 %%, h = %g, %s metric: strain energy %.4g J -> %.4g J, volume error %.2g\n", h, inStepMetric ? "step" : "mass",
				r.m_compressedEnergy, r.m_projectedEnergy, r.m_volumeError);
	return r;
}
}  // namespace

TEST(FemVolume, ProjectionRestoresAUniformlyCompressedBodyByUniformExpansion)
{
	// Theory: the consistent nodal load of a uniform pressure on a linear-tet mesh is p dV/dx, and
	// a uniform dilation is in the element space (patch test), so K^-1 dV/dx is that dilation. A
	// projection in the metric of A = M (1 + h alpha) + h^2 K, with h large enough that h^2 K
	// dominates, must therefore undo a uniform compression by a uniform expansion: no strain left.
	// The mass metric moves only the surface nodes (dV/dx is zero inside) and strains the body.
	btFemBody body(btFemTetMesh::sphere(0.1f, 4), btFemMaterial(1e4f, 0.3f, 1000));
	const CompressedProjection step = projectCompressed(body, 1.0, true);
	const CompressedProjection mass = projectCompressed(body, 1.0, false);
	EXPECT_LT(step.m_volumeError, 1e-4);
	EXPECT_LT(mass.m_volumeError, 1e-4);
	EXPECT_LT(step.m_projectedEnergy, 1e-2 * step.m_compressedEnergy);
	EXPECT_GT(mass.m_projectedEnergy, 0.1 * mass.m_compressedEnergy);  // why the step metric is used (measured: 47 % left)
}

namespace
{
/// A sphere's rest positions, its centre, and the `count` nodes farthest along +x (the free ones
/// of the tests below: every other node is held, as contact holds nodes in the world's projection).
struct FewFree
{
	Eigen::VectorXd m_x;
	std::vector<unsigned char> m_fixed;
	std::vector<int> m_free;
};

FewFree fewFreeNodes(const btFemBody& body, int count)
{
	FewFree f;
	f.m_x = body.getPositions();
	const int n = body.getNumNodes();
	std::vector<int> order(static_cast<size_t>(n));
	for (int i = 0; i < n; ++i) order[size_t(i)] = i;
	std::sort(order.begin(), order.end(), [&](int a, int b) { return f.m_x[3 * a] > f.m_x[3 * b]; });
	f.m_free.assign(order.begin(), order.begin() + count);
	f.m_fixed.assign(size_t(n), 1);
	for (int i : f.m_free) f.m_fixed[size_t(i)] = 0;
	return f;
}

double freeKinetic(const btFemBody& body, const FewFree& f, const Eigen::VectorXd& v)
{
	double e = 0;
	for (int i : f.m_free) e += 0.5 * double(body.getNodeMass(i)) * v.segment<3>(3 * i).squaredNorm();
	return e;
}
}  // namespace

// The held nodes' motion is prescribed; taking its share of dV/dt out through four free nodes
// alone needed speeds without bound (stress seed 162: 0.36 J of kinetic energy became 255 J).
// The velocity projection is an inelastic constraint: it may take kinetic energy out of the
// nodes it moves, never put it in.
TEST(FemVolume, VelocityProjectionPutsNoKineticEnergyIntoTheFreeNodes)
{
	btFemBody body(btFemTetMesh::sphere(0.1f, 3), btFemMaterial(1e4f, 0.3f, 1000));
	btFemVolumeConstraint constraint(body.getSharedSettings(), 1, 1e-3);
	FewFree f = fewFreeNodes(body, 4);
	const int n = body.getNumNodes();
	for (bool freeMove : {false, true})
	{
		// Every held node moves outward at 1 m/s (the volume grows); the free ones rest, or move
		// outward too.
		Eigen::VectorXd v(3 * n), x = f.m_x;
		for (int i = 0; i < n; ++i) v.segment<3>(3 * i) = f.m_x.segment<3>(3 * i).normalized();
		if (!freeMove)
			for (int i : f.m_free) v.segment<3>(3 * i).setZero();
		const double before = freeKinetic(body, f, v);
		constraint.project(x, v, f.m_fixed);
		ASSERT_TRUE(v.allFinite());
		EXPECT_LE(freeKinetic(body, f, v), before * (1 + 1e-12) + 1e-15) << (freeMove ? "free nodes moving" : "free nodes at rest");
		for (int i = 0; i < n; ++i)
			if (f.m_fixed[size_t(i)]) EXPECT_EQ(v.segment<3>(3 * i), f.m_x.segment<3>(3 * i).normalized()) << "held node " << i;
	}
}

// Newton on a region's volume (a cubic in x) along M^-1 grad V with four free nodes takes steps
// without bound: a body 120 % over its volume was thrown metres (stress seed 162: 0.475 m, then
// NaN). The mass projection moves no node further than a quarter of the region's size, and
// never leaves the volume further off than it found it.
TEST(FemVolume, MassProjectionWithFewFreeNodesMovesNoNodeFar)
{
	btFemBody body(btFemTetMesh::sphere(0.1f, 3), btFemMaterial(1e4f, 0.3f, 1000));
	btFemVolumeConstraint constraint(body.getSharedSettings(), 1, 1e-3);
	FewFree f = fewFreeNodes(body, 4);
	Eigen::VectorXd x = 1.3 * f.m_x, v = Eigen::VectorXd::Zero(f.m_x.size());  // the centre is the origin
	const Eigen::VectorXd start = x;
	const double restVolume = constraint.getRestVolume(0);
	const double errorBefore = std::abs(constraint.regionVolume(0, x) / restVolume - 1);
	const double error = constraint.project(x, v, f.m_fixed);
	ASSERT_TRUE(x.allFinite());
	double farthest = 0;
	for (int i = 0; i < body.getNumNodes(); ++i) farthest = std::max(farthest, (x.segment<3>(3 * i) - start.segment<3>(3 * i)).norm());
	std::printf("few free nodes: volume error %.3f -> %.3f, farthest move %.4f m (bound %.4f m)\n", errorBefore, error, farthest, 0.25 * std::cbrt(restVolume));
	EXPECT_LE(farthest, 0.25 * std::cbrt(restVolume) * (1 + 1e-12));
	EXPECT_LT(error, errorBefore);
	EXPECT_NEAR(error, std::abs(constraint.regionVolume(0, x) / restVolume - 1), 1e-12);  // the error it reports is where it left x
}
