// A whole scene at one moment -> one .vtu (FEM tets, rigid surfaces, polylines).
#include "BulletFEM/btFemVtkFrame.h"
#include "BulletFEM/btFemBody.h"
#include "BulletFEM/btFemError.h"
#include "io/btFemVtuWriter.h"

#include <Eigen/Geometry>

namespace
{
enum Field
{
	kVelocity,
	kDisplacement,
	kFixed
};
enum CellField
{
	kPart,
	kEnergyDensity,
	kEnergy,
	kVolumeRatio,
	kCutFaces
};

double tetVolume(const Eigen::VectorXd& x, const btFemTetMesh::Tet& t)
{
	const Eigen::Vector3d a = x.segment<3>(3 * t[0]);
	return (x.segment<3>(3 * t[1]) - a).dot((x.segment<3>(3 * t[2]) - a).cross(x.segment<3>(3 * t[3]) - a)) / 6.0;
}
}  // namespace

btFemVtkFrame::btFemVtkFrame() : m_data(new btFemVtuData)
{
	m_data->m_pointFields = {{"velocity", 3, {}}, {"displacement", 3, {}}, {"fixed", 1, {}}};
	m_data->m_cellFields = {{"part", 1, {}}, {"strain_energy_density", 1, {}}, {"strain_energy", 1, {}}, {"volume_ratio", 1, {}}, {"cut_faces", 1, {}}};
	m_data->m_comment = "BulletFEM scene frame.";
}

int btFemVtkFrame::addPart(const std::string& name)
{
	m_data->m_comment += " part " + std::to_string(m_names.size()) + ": " + name + ";";
	m_names.push_back(name);
	return int(m_names.size()) - 1;
}

btFemVtkFrame::~btFemVtkFrame() = default;

void btFemVtkFrame::addPoint(const btVector3& x, const btVector3& velocity, const btVector3& displacement, bool fixed)
{
	m_data->m_points.emplace_back(x.x(), x.y(), x.z());
	for (int k = 0; k < 3; ++k)
	{
		m_data->m_pointFields[kVelocity].m_values.push_back(double(velocity[k]));
		m_data->m_pointFields[kDisplacement].m_values.push_back(double(displacement[k]));
	}
	m_data->m_pointFields[kFixed].m_values.push_back(fixed ? 1.0 : 0.0);
}

void btFemVtkFrame::addCellValues(int part, double energyDensity, double energy, double volumeRatio)
{
	m_data->m_cellFields[kPart].m_values.push_back(part);
	m_data->m_cellFields[kEnergyDensity].m_values.push_back(energyDensity);
	m_data->m_cellFields[kEnergy].m_values.push_back(energy);
	m_data->m_cellFields[kVolumeRatio].m_values.push_back(volumeRatio);
	m_data->m_cellFields[kCutFaces].m_values.push_back(0);
}

int btFemVtkFrame::addBody(const btFemBody& body)
{
	// Cells are written tets first: a body added after a surface would break that order.
	if (!m_data->m_triangles.empty() || !m_data->m_polylines.empty())
		throw btFemError("btFemVtkFrame::addBody('" + body.getName() + "'): add every FEM body before surfaces and polylines");
	const int part = addPart(body.getName()), first = int(m_data->m_points.size());
	const btFemTetMesh& mesh = body.getMesh();
	for (int i = 0; i < body.getNumNodes(); ++i)
		addPoint(body.getNodePosition(i), body.getNodeVelocity(i), body.getNodePosition(i) - mesh.getNode(i), body.isNodeFixed(i));
	std::vector<double> energies;
	body.computeTetEnergies(energies);
	const Eigen::VectorXd& x = body.getPositions();
	for (int t = 0; t < mesh.getNumTets(); ++t)
	{
		btFemTetMesh::Tet tet = mesh.getTet(t);
		const double restVolume = mesh.getTetVolume(t), ratio = tetVolume(x, tet) / restVolume;
		for (int& n : tet) n += first;
		m_data->m_tets.push_back(tet);
		addCellValues(part, energies[size_t(t)] / restVolume, energies[size_t(t)], ratio);
	}
	// Fracture (docs/fracture.md): how many of each tet's faces are cut, to find the cracks.
	std::vector<double>& cut = m_data->m_cellFields[kCutFaces].m_values;
	const size_t firstCell = cut.size() - size_t(mesh.getNumTets());
	for (const std::pair<int, int>& pair : body.getCutFaces())
	{
		cut[firstCell + size_t(pair.first)] += 1;
		cut[firstCell + size_t(pair.second)] += 1;
	}
	return part;
}

int btFemVtkFrame::addTets(const std::string& name, const std::vector<btVector3>& nodes, const std::vector<std::array<int, 4>>& tets)
{
	if (!m_data->m_triangles.empty() || !m_data->m_polylines.empty())
		throw btFemError("btFemVtkFrame::addTets('" + name + "'): add every tet part before surfaces and polylines");
	for (const auto& t : tets)
		for (int n : t)
			if (n < 0 || n >= int(nodes.size())) throw btFemError("btFemVtkFrame::addTets('" + name + "'): node index " + std::to_string(n) + " out of range");
	const int part = addPart(name), first = int(m_data->m_points.size());
	for (const btVector3& x : nodes) addPoint(x, btVector3(0, 0, 0), btVector3(0, 0, 0), false);
	for (const auto& t : tets)
	{
		m_data->m_tets.push_back({t[0] + first, t[1] + first, t[2] + first, t[3] + first});
		addCellValues(part, 0, 0, 1);
	}
	return part;
}

int btFemVtkFrame::addSurface(const std::string& name, const std::vector<btVector3>& vertices, const std::vector<std::array<int, 3>>& triangles,
							  const std::vector<btVector3>& velocities)
{
	if (!velocities.empty() && velocities.size() != vertices.size())
		throw btFemError("btFemVtkFrame::addSurface('" + name + "'): " + std::to_string(velocities.size()) + " velocities for " +
						 std::to_string(vertices.size()) + " vertices");
	const int part = addPart(name), first = int(m_data->m_points.size());
	for (size_t i = 0; i < vertices.size(); ++i) addPoint(vertices[i], velocities.empty() ? btVector3(0, 0, 0) : velocities[i], btVector3(0, 0, 0), false);
	for (const auto& t : triangles)
	{
		for (int n : t)
			if (n < 0 || n >= int(vertices.size())) throw btFemError("btFemVtkFrame::addSurface('" + name + "'): vertex index " + std::to_string(n) + " out of range");
		m_data->m_triangles.push_back({t[0] + first, t[1] + first, t[2] + first});
		addCellValues(part, 0, 0, 1);
	}
	return part;
}

int btFemVtkFrame::addPolyline(const std::string& name, const std::vector<btVector3>& points)
{
	if (points.size() < 2) throw btFemError("btFemVtkFrame::addPolyline('" + name + "'): needs at least two points");
	const int part = addPart(name), first = int(m_data->m_points.size());
	std::vector<int> line;
	for (size_t i = 0; i < points.size(); ++i)
	{
		addPoint(points[i], btVector3(0, 0, 0), btVector3(0, 0, 0), false);
		line.push_back(first + int(i));
	}
	m_data->m_polylines.push_back(line);
	addCellValues(part, 0, 0, 1);
	return part;
}

void btFemVtkFrame::addCellField(const std::string& name, const std::vector<double>& values)
{
	for (const btFemVtuField& f : m_data->m_cellFields)
		if (f.m_name == name) throw btFemError("btFemVtkFrame::addCellField('" + name + "'): a cell field of that name exists");
	if (values.size() != m_data->numCells())
		throw btFemError("btFemVtkFrame::addCellField('" + name + "'): " + std::to_string(values.size()) + " values for " +
						 std::to_string(m_data->numCells()) + " cells");
	m_data->m_cellFields.push_back({name, 1, values});
}

int btFemVtkFrame::getNumCells() const { return int(m_data->numCells()); }

void btFemVtkFrame::write(const std::string& path) const
{
	btFemWriteVtu(*m_data, path);
}
