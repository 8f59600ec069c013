// Body state -> VTK (.vtu/.vtk) and ParaView .pvd time series.
#include "BulletFEM/btFemVtkWriter.h"
#include "BulletFEM/btFemBody.h"
#include "BulletFEM/btFemDynamicsWorld.h"
#include "BulletFEM/btFemVtkFrame.h"
#include "io/btFemOutputFile.h"
#include "io/btFemVtuWriter.h"

#include <Eigen/Geometry>
#include <cerrno>
#include <cstdio>
#include <sys/stat.h>

namespace
{
bool endsWith(const std::string& s, const std::string& suffix)
{
	return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

double tetVolume(const Eigen::VectorXd& x, const btFemTetMesh::Tet& t)
{
	const Eigen::Vector3d a = x.segment<3>(3 * t[0]);
	return (x.segment<3>(3 * t[1]) - a).dot((x.segment<3>(3 * t[2]) - a).cross(x.segment<3>(3 * t[3]) - a)) / 6.0;
}

btFemVtuData bodyData(const btFemBody& body)
{
	const btFemTetMesh& mesh = body.getMesh();
	const Eigen::VectorXd& x = body.getPositions();
	const Eigen::VectorXd& v = body.getVelocities();
	const int n = body.getNumNodes();
	btFemVtuData data;
	data.m_tets = mesh.getTets();
	btFemVtuField displacement{"displacement", 3, {}}, velocity{"velocity", 3, {}}, fixed{"fixed", 1, {}};
	for (int i = 0; i < n; ++i)
	{
		const Eigen::Vector3d p = x.segment<3>(3 * i);
		const btVector3& rest = mesh.getNode(i);
		data.m_points.push_back(p);
		for (int k = 0; k < 3; ++k)
		{
			displacement.m_values.push_back(p[k] - double(rest[k]));
			velocity.m_values.push_back(v[3 * i + k]);
		}
		fixed.m_values.push_back(body.isNodeFixed(i) ? 1.0 : 0.0);
	}
	data.m_pointFields = {displacement, velocity, fixed};
	btFemVtuField energy{"strain_energy", 1, {}}, ratio{"volume_ratio", 1, {}};
	body.computeTetEnergies(energy.m_values);
	for (int t = 0; t < mesh.getNumTets(); ++t) ratio.m_values.push_back(tetVolume(x, mesh.getTet(t)) / mesh.getTetVolume(t));
	data.m_cellFields = {energy, ratio};
	return data;
}

std::string xmlEscape(const std::string& s)
{
	std::string out;
	for (char c : s)
	{
		if (c == '&') out += "&amp;";
		else if (c == '<') out += "&lt;";
		else if (c == '>') out += "&gt;";
		else if (c == '"') out += "&quot;";
		else out += c;
	}
	return out;
}
}  // namespace

void btFemVtkWriter::writeBody(const btFemBody& body, const std::string& path)
{
	if (endsWith(path, ".vtu"))
		btFemWriteVtu(bodyData(body), path);
	else if (endsWith(path, ".vtk"))
		btFemWriteVtkLegacyData(bodyData(body), path);
	else
		throw btFemError(path + ": expected a .vtu or .vtk file name for a body's state");
}

btFemPvdSeries::btFemPvdSeries(const std::string& pvdPath) : m_pvdPath(pvdPath)
{
	if (!endsWith(pvdPath, ".pvd")) throw btFemError(pvdPath + ": expected a .pvd file name");
	const std::string stem = pvdPath.substr(0, pvdPath.size() - 4);
	const size_t slash = stem.find_last_of('/');
	m_dataDir = stem + "_data";
	m_dataDirName = (slash == std::string::npos ? stem : stem.substr(slash + 1)) + "_data";
	if (::mkdir(m_dataDir.c_str(), 0755) != 0 && errno != EEXIST) throw btFemError(m_dataDir + ": cannot create the data folder");
	writePvd();
}

void btFemPvdSeries::writeStep(double time, const std::vector<const btFemBody*>& bodies)
{
	for (size_t b = 0; b < bodies.size(); ++b)
	{
		char name[64];
		std::snprintf(name, sizeof name, "body%03zu_step%06d.vtu", b, m_numSteps);
		btFemVtkWriter::writeBody(*bodies[b], m_dataDir + "/" + name);
		m_entries.push_back({time, int(b), m_dataDirName + "/" + name, bodies[b]->getName()});
	}
	++m_numSteps;
	writePvd();
}

void btFemPvdSeries::writeStep(double time, const btFemDynamicsWorld& world)
{
	std::vector<const btFemBody*> bodies(world.getFemBodies().begin(), world.getFemBodies().end());
	writeStep(time, bodies);
}

void btFemPvdSeries::writeFrame(double time, const btFemVtkFrame& frame)
{
	char name[64];
	std::snprintf(name, sizeof name, "frame_%06d.vtu", m_numSteps);
	frame.write(m_dataDir + "/" + name);
	m_entries.push_back({time, 0, m_dataDirName + "/" + name, "scene"});
	++m_numSteps;
	writePvd();
}

void btFemPvdSeries::writePvd() const
{
	btFemOutputFile out(m_pvdPath);
	out.stream().precision(17);
	out << "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n  <Collection>\n";
	for (const Entry& e : m_entries)
		out << "    <DataSet timestep=\"" << e.m_time << "\" group=\"" << xmlEscape(e.m_name) << "\" part=\"" << e.m_part << "\" file=\"" << xmlEscape(e.m_file) << "\"/>\n";
	out << "  </Collection>\n</VTKFile>\n";
	out.close();
}
