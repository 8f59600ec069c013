#include "BulletFEM/btFemSheetCrossing.h"

#include "BulletFEM/btFemShrunkObstacle.h"

#include <Eigen/Geometry>
#include <cmath>
#include <functional>

namespace
{
/// Seven directions up to sign: the three axes and the four cube diagonals. A sheet of thickness t
/// leaves both ends of a line through it when the line's angle to its normal is below acos(t / 2r);
/// one of these is within 55 degrees of any normal.
std::vector<Eigen::Vector3d> lineDirections()
{
	std::vector<Eigen::Vector3d> out{Eigen::Vector3d::UnitX(), Eigen::Vector3d::UnitY(), Eigen::Vector3d::UnitZ()};
	for (int y : {-1, 1})
		for (int z : {-1, 1}) out.push_back(Eigen::Vector3d(1, y, z).normalized());
	return out;
}

class SheetTest
{
public:
	SheetTest(const btFemShrunkObstacle& material, double radius) : m_material(material), m_radius(radius), m_lines(lineDirections()) {}

	/// 0: not thin material; 1: a thin sheet's edge strip (crossable); 2: a sheet's uncrossable inside.
	int classify(const Eigen::Vector3d& c) const
	{
		Eigen::Vector3d normal;
		if (!thinAcross(c, normal)) return 0;
		return coveredAlong(c, normal) ? 2 : 1;
	}

private:
	bool inside(const Eigen::Vector3d& p) const { return m_material.contains(p); }

	/// Some line through c of half-length r leaves the material at both ends: the material is a
	/// sheet (or a rod) thinner than the robot there. `normal`: the mean of those lines, sign-aligned,
	/// which for a sheet points across it.
	bool thinAcross(const Eigen::Vector3d& c, Eigen::Vector3d& normal) const
	{
		Eigen::Vector3d sum = Eigen::Vector3d::Zero();
		for (const Eigen::Vector3d& d : m_lines)
		{
			if (inside(c + m_radius * d) || inside(c - m_radius * d)) continue;
			sum += sum.dot(d) < 0 ? -d : d;
		}
		if (sum.squaredNorm() == 0) return false;
		normal = sum.normalized();
		return true;
	}

	/// A circle of radius r about c, across `normal`, lies in the material (each of 24 points on
	/// it, or one offset along the normal by 0.2 r, for a sheet c is not central in or whose normal
	/// is estimated a little off).
	bool coveredAlong(const Eigen::Vector3d& c, const Eigen::Vector3d& normal) const
	{
		const Eigen::Vector3d u = normal.unitOrthogonal(), v = normal.cross(u);
		const int count = 24;
		for (int k = 0; k < count; ++k)
		{
			const double a = 2 * M_PI * k / count;
			const Eigen::Vector3d q = c + m_radius * (std::cos(a) * u + std::sin(a) * v);
			bool covered = false;
			for (double o : {0.0, 0.2, -0.2})
				if (!covered && inside(q + o * m_radius * normal)) covered = true;
			if (!covered) return false;  // an edge or a hole within reach: the sheet can slip off
		}
		return true;
	}

	const btFemShrunkObstacle& m_material;
	double m_radius;
	std::vector<Eigen::Vector3d> m_lines;
};

using Corners = std::array<Eigen::Vector4d, 4>;

/// Splits a tet into eight: four corner tets and the inner octahedron cut along one diagonal.
std::array<Corners, 8> split(const Corners& v)
{
	auto mid = [&](int a, int b) -> Eigen::Vector4d { return 0.5 * (v[size_t(a)] + v[size_t(b)]); };
	const Eigen::Vector4d m01 = mid(0, 1), m02 = mid(0, 2), m03 = mid(0, 3), m12 = mid(1, 2), m13 = mid(1, 3), m23 = mid(2, 3);
	return {{{v[0], m01, m02, m03}, {m01, v[1], m12, m13}, {m02, m12, v[2], m23}, {m03, m13, m23, v[3]},
			 {m01, m02, m03, m13}, {m01, m02, m12, m13}, {m02, m03, m13, m23}, {m02, m12, m13, m23}}};
}
}  // namespace

btFemSheetPieces btFemFindSheets(const std::vector<Eigen::Vector3d>& restNodes, const std::vector<std::array<int, 4>>& tets, const std::vector<bool>& skip,
								 double radius)
{
	btFemSheetPieces out;
	if (!(radius > 0) || tets.empty()) return out;
	const btFemShrunkObstacle material("rest", restNodes, tets);
	const SheetTest test(material, radius);
	const int maxDepth = 2;
	for (size_t t = 0; t < tets.size(); ++t)
	{
		if (t < skip.size() && skip[t]) continue;
		const std::array<int, 4>& n = tets[t];
		auto at = [&](const Eigen::Vector4d& b) -> Eigen::Vector3d {
			return b[0] * restNodes[size_t(n[0])] + b[1] * restNodes[size_t(n[1])] + b[2] * restNodes[size_t(n[2])] + b[3] * restNodes[size_t(n[3])];
		};
		std::function<void(const Corners&, int)> visit = [&](const Corners& piece, int depth) {
			// The centre and four points between it and the corners: all alike, or split.
			const Eigen::Vector4d centre = 0.25 * (piece[0] + piece[1] + piece[2] + piece[3]);
			std::array<int, 3> count{{0, 0, 0}};
			++count[size_t(test.classify(at(centre)))];
			for (const Eigen::Vector4d& corner : piece) ++count[size_t(test.classify(at(0.4 * corner + 0.6 * centre)))];
			double longest = 0;
			for (int a = 0; a < 4; ++a)
				for (int b = a + 1; b < 4; ++b) longest = std::max(longest, (at(piece[size_t(a)]) - at(piece[size_t(b)])).norm());
			const bool mixed = count[0] < 5 && count[1] < 5 && count[2] < 5;
			if (mixed && depth < maxDepth && longest > radius / 4)
			{
				for (const Corners& child : split(piece)) visit(child, depth + 1);
				return;
			}
			// Unsure at the finest level: the class most of it has, the more solid one on a tie of
			// thin material (conservative within a piece).
			if (count[2] >= 3) out.m_inside.push_back({int(t), piece});
			else if (count[1] + count[2] >= 3) out.m_edges.push_back({int(t), piece});
		};
		visit({Eigen::Vector4d(1, 0, 0, 0), Eigen::Vector4d(0, 1, 0, 0), Eigen::Vector4d(0, 0, 1, 0), Eigen::Vector4d(0, 0, 0, 1)}, 0);
	}
	return out;
}
