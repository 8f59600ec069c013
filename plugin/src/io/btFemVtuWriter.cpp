// VTK unstructured-grid writers (XML .vtu and legacy .vtk) with point and cell fields.
#include "io/btFemVtuWriter.h"
#include "io/btFemOutputFile.h"

#include <sstream>

namespace
{
void checkField(const btFemVtuField& f, size_t count, const std::string& path)
{
	if (f.m_components < 1 || f.m_values.size() != count * size_t(f.m_components))
	{
		std::ostringstream msg;
		msg << path << ": field '" << f.m_name << "' has " << f.m_values.size() << " values, expected " << count << " x " << f.m_components;
		throw btFemError(msg.str());
	}
}

void writeXmlArray(btFemOutputFile& out, const btFemVtuField& f)
{
	out << "        <DataArray type=\"Float64\" Name=\"" << f.m_name << "\" NumberOfComponents=\"" << f.m_components << "\" format=\"ascii\">\n";
	for (size_t i = 0; i < f.m_values.size(); ++i) out << (i % size_t(f.m_components) == 0 ? "          " : " ") << f.m_values[i] << (i % size_t(f.m_components) == size_t(f.m_components - 1) ? "\n" : "");
	out << "        </DataArray>\n";
}

/// Calls cell(type, node indices) for every cell, in file order.
template <class F>
void forEachCell(const btFemVtuData& data, const F& cell)
{
	for (const auto& t : data.m_tets) cell(10, std::vector<int>{t[0], t[1], t[2], t[3]});
	for (const auto& t : data.m_triangles) cell(5, std::vector<int>{t[0], t[1], t[2]});
	for (const auto& p : data.m_polylines) cell(4, p);
}

std::string xmlComment(const std::string& text)
{
	std::string safe = text;
	for (size_t at; (at = safe.find("--")) != std::string::npos;) safe.replace(at, 2, "- -");  // "--" may not appear in a comment
	return safe.empty() ? "" : "<!-- " + safe + " -->\n";
}

void writeLegacyArray(btFemOutputFile& out, const btFemVtuField& f)
{
	if (f.m_components == 3)
		out << "VECTORS " << f.m_name << " double\n";
	else
		out << "SCALARS " << f.m_name << " double " << f.m_components << "\nLOOKUP_TABLE default\n";
	for (size_t i = 0; i < f.m_values.size(); ++i) out << f.m_values[i] << (i % size_t(f.m_components) == size_t(f.m_components - 1) ? "\n" : " ");
}
}  // namespace

void btFemWriteVtu(const btFemVtuData& data, const std::string& path)
{
	for (const auto& f : data.m_pointFields) checkField(f, data.m_points.size(), path);
	for (const auto& f : data.m_cellFields) checkField(f, data.numCells(), path);
	btFemOutputFile out(path);
	out.stream().precision(17);
	out << "<?xml version=\"1.0\"?>\n" << xmlComment(data.m_comment);
	out << "<VTKFile type=\"UnstructuredGrid\" version=\"0.1\" byte_order=\"LittleEndian\">\n  <UnstructuredGrid>\n";
	out << "    <Piece NumberOfPoints=\"" << data.m_points.size() << "\" NumberOfCells=\"" << data.numCells() << "\">\n";
	out << "      <Points>\n        <DataArray type=\"Float64\" NumberOfComponents=\"3\" format=\"ascii\">\n";
	for (const auto& p : data.m_points) out << "          " << p.x() << ' ' << p.y() << ' ' << p.z() << '\n';
	out << "        </DataArray>\n      </Points>\n      <Cells>\n        <DataArray type=\"Int64\" Name=\"connectivity\" format=\"ascii\">\n";
	std::vector<size_t> offsets;
	std::vector<int> types;
	size_t offset = 0;
	forEachCell(data, [&](int type, const std::vector<int>& nodes) {
		out << "         ";
		for (int n : nodes) out << ' ' << n;
		out << '\n';
		offsets.push_back(offset += nodes.size());
		types.push_back(type);
	});
	out << "        </DataArray>\n        <DataArray type=\"Int64\" Name=\"offsets\" format=\"ascii\">\n";
	for (size_t o : offsets) out << "          " << o << '\n';
	out << "        </DataArray>\n        <DataArray type=\"UInt8\" Name=\"types\" format=\"ascii\">\n";
	for (int t : types) out << "          " << t << '\n';
	out << "        </DataArray>\n      </Cells>\n      <PointData>\n";
	for (const auto& f : data.m_pointFields) writeXmlArray(out, f);
	out << "      </PointData>\n      <CellData>\n";
	for (const auto& f : data.m_cellFields) writeXmlArray(out, f);
	out << "      </CellData>\n    </Piece>\n  </UnstructuredGrid>\n</VTKFile>\n";
	out.close();
}

void btFemWriteVtkLegacyData(const btFemVtuData& data, const std::string& path)
{
	for (const auto& f : data.m_pointFields) checkField(f, data.m_points.size(), path);
	for (const auto& f : data.m_cellFields) checkField(f, data.numCells(), path);
	btFemOutputFile out(path);
	out.stream().precision(17);
	out << "# vtk DataFile Version 2.0\nBulletFEM body state\nASCII\nDATASET UNSTRUCTURED_GRID\nPOINTS " << data.m_points.size() << " double\n";
	for (const auto& p : data.m_points) out << p.x() << ' ' << p.y() << ' ' << p.z() << '\n';
	size_t size = 0;
	forEachCell(data, [&](int, const std::vector<int>& nodes) { size += 1 + nodes.size(); });
	out << "CELLS " << data.numCells() << ' ' << size << '\n';
	std::vector<int> types;
	forEachCell(data, [&](int type, const std::vector<int>& nodes) {
		out << nodes.size();
		for (int n : nodes) out << ' ' << n;
		out << '\n';
		types.push_back(type);
	});
	out << "CELL_TYPES " << data.numCells() << '\n';
	for (int t : types) out << t << '\n';
	if (!data.m_pointFields.empty()) out << "POINT_DATA " << data.m_points.size() << '\n';
	for (const auto& f : data.m_pointFields) writeLegacyArray(out, f);
	if (!data.m_cellFields.empty()) out << "CELL_DATA " << data.numCells() << '\n';
	for (const auto& f : data.m_cellFields) writeLegacyArray(out, f);
	out.close();
}
