#include "BulletFEM/btFemSharedSettings.h"
#include "BulletFEM/btFemError.h"

#include <Eigen/LU>
#include <algorithm>
#include <sstream>

namespace
{
Eigen::Vector3d toEigen(const btVector3& v) { return Eigen::Vector3d(v.x(), v.y(), v.z()); }

/// Shape-function gradients of a linear tet: rows of Dm^-1 for nodes 1..3, node 0 = -(sum).
Eigen::Matrix<double, 3, 4> shapeGradients(const std::vector<Eigen::Vector3d>& rest, const std::array<int, 4>& t)
{
	Eigen::Matrix3d Dm;
	for (int k = 0; k < 3; ++k) Dm.col(k) = rest[size_t(t[size_t(k + 1)])] - rest[size_t(t[0])];
	const Eigen::Matrix3d inv = Dm.inverse();
	Eigen::Matrix<double, 3, 4> g;
	for (int k = 0; k < 3; ++k) g.col(k + 1) = inv.row(k).transpose();
	g.col(0) = -(g.col(1) + g.col(2) + g.col(3));
	return g;
}

btFemSparsityPattern buildPattern(int numNodes, const std::vector<btFemTetRestData>& tets)
{
	std::vector<std::vector<int>> neighbours(static_cast<size_t>(numNodes));
	for (const btFemTetRestData& t : tets)
		for (int a : t.m_nodes)
			for (int b : t.m_nodes) neighbours[size_t(a)].push_back(b);
	btFemSparsityPattern p;
	p.m_rowStart.assign(size_t(numNodes) + 1, 0);
	p.m_diagonal.assign(size_t(numNodes), -1);
	for (int i = 0; i < numNodes; ++i)
	{
		std::vector<int>& row = neighbours[size_t(i)];
		row.push_back(i);  // isolated nodes still get a diagonal block
		std::sort(row.begin(), row.end());
		row.erase(std::unique(row.begin(), row.end()), row.end());
		p.m_rowStart[size_t(i) + 1] = p.m_rowStart[size_t(i)] + int(row.size());
		for (int c : row)
		{
			if (c == i) p.m_diagonal[size_t(i)] = int(p.m_column.size());
			p.m_column.push_back(c);
		}
	}
	p.m_tetSlots.resize(tets.size());
	for (size_t e = 0; e < tets.size(); ++e)
		for (int a = 0; a < 4; ++a)
			for (int b = 0; b < 4; ++b)
			{
				const int row = tets[e].m_nodes[size_t(a)], col = tets[e].m_nodes[size_t(b)];
				const auto begin = p.m_column.begin() + p.m_rowStart[size_t(row)];
				const auto end = p.m_column.begin() + p.m_rowStart[size_t(row) + 1];
				p.m_tetSlots[e][size_t(a * 4 + b)] = int(std::lower_bound(begin, end, col) - p.m_column.begin());
			}
	return p;
}
}  // namespace

std::shared_ptr<const btFemSharedSettings> btFemSharedSettings::create(const btFemTetMesh& mesh, const btFemMaterial& material)
{
	return create(mesh, std::vector<btFemMaterial>{material}, std::vector<int>(size_t(mesh.getNumTets()), 0));
}

std::shared_ptr<const btFemSharedSettings> btFemSharedSettings::create(const btFemTetMesh& mesh, const std::vector<btFemMaterial>& materials,
																	   const std::vector<int>& tetMaterial)
{
	if (mesh.getNumTets() == 0) throw btFemError("btFemSharedSettings: mesh '" + mesh.getSource() + "' is empty");
	if (materials.empty()) throw btFemError("btFemSharedSettings: no material given");
	for (size_t m = 0; m < materials.size(); ++m) materials[m].validate("material " + std::to_string(m));
	if (tetMaterial.size() != size_t(mesh.getNumTets()))
		throw btFemError("btFemSharedSettings: " + std::to_string(tetMaterial.size()) + " material indices for " +
						 std::to_string(mesh.getNumTets()) + " tets");

	auto s = std::make_shared<btFemSharedSettings>();
	s->m_mesh = mesh;
	s->m_materials = materials;
	s->m_tetMaterial = tetMaterial;
	const int numNodes = mesh.getNumNodes();
	s->m_restPositions.resize(size_t(numNodes));
	for (int i = 0; i < numNodes; ++i) s->m_restPositions[size_t(i)] = toEigen(mesh.getNode(i));
	s->m_nodeMass.assign(size_t(numNodes), 0.0);
	s->m_nodeMassDamping.assign(size_t(numNodes), 0.0);
	s->m_nodeStiffness.assign(size_t(numNodes), 0.0);
	s->m_nodeStiffnessDamping.assign(size_t(numNodes), 0.0);
	s->m_tets.resize(size_t(mesh.getNumTets()));
	for (int e = 0; e < mesh.getNumTets(); ++e)
	{
		const int m = tetMaterial[size_t(e)];
		if (m < 0 || m >= int(materials.size()))
			throw btFemError("btFemSharedSettings: tet " + std::to_string(e) + " has material index " + std::to_string(m) + " out of range");
		const btFemMaterial& mat = materials[size_t(m)];
		btFemTetRestData& t = s->m_tets[size_t(e)];
		t.m_nodes = mesh.getTet(e);
		t.m_volume = mesh.getTetVolume(e);
		t.m_gradients = shapeGradients(s->m_restPositions, t.m_nodes);
		t.m_lambda = mat.lameLambda();
		t.m_mu = mat.lameMu();
		t.m_stiffnessDamping = mat.m_stiffnessDamping;
		t.m_model = mat.m_model;
		t.m_toughness = mat.m_toughness;
		const double quarterMass = mat.m_density * t.m_volume / 4;
		for (int a = 0; a < 4; ++a)
		{
			const size_t n = size_t(t.m_nodes[size_t(a)]);
			s->m_nodeMass[n] += quarterMass;
			s->m_nodeMassDamping[n] += mat.m_massDamping * quarterMass;
			// trace(K_aa) = V |b_a|^2 (lambda + 4 mu): the block is rotation-invariant in trace.
			const double stiffness = t.m_volume * t.m_gradients.col(a).squaredNorm() * (t.m_lambda + 4 * t.m_mu) / 3;
			s->m_nodeStiffness[n] += stiffness;
			s->m_nodeStiffnessDamping[n] += t.m_stiffnessDamping * stiffness;
		}
		s->m_restVolume += t.m_volume;
	}
	for (int i = 0; i < numNodes; ++i)
	{
		if (s->m_nodeMass[size_t(i)] <= 0)
			throw btFemError("btFemSharedSettings: mesh '" + mesh.getSource() + "': node " + std::to_string(i) +
							 " belongs to no tet (remove unreferenced nodes)");
		s->m_totalMass += s->m_nodeMass[size_t(i)];
	}
	s->m_pattern = buildPattern(numNodes, s->m_tets);
	return s;
}
