#ifndef BT_FEM_VTK_FRAME_H
#define BT_FEM_VTK_FRAME_H

#include <LinearMath/btVector3.h>

#include <array>
#include <memory>
#include <string>
#include <vector>

class btFemBody;
struct btFemVtuData;

/// One moment of a whole scene as a single ParaView .vtu: FEM bodies as tets, rigid bodies as
/// triangle surfaces, paths as polylines. Parts are numbered in the order they are added; the
/// cell field `part` holds the number (threshold on it to show one part) and the file's header
/// comment lists "part N: name".
///
/// Point fields: `velocity` (m/s), `displacement` (x - X for FEM nodes, 0 elsewhere), `fixed`
/// (1 for a clamped FEM node). Cell fields: `part`, `strain_energy_density` (J/m^3, rest volume),
/// `strain_energy` (J), `volume_ratio` (current / rest volume), `cut_faces` (faces of the tet cut by
/// fracture, docs/fracture.md); 0, 0, 1 and 0 on triangles and lines;
/// and any added with addCellField.
class btFemVtkFrame
{
public:
	btFemVtkFrame();
	~btFemVtkFrame();
	btFemVtkFrame(const btFemVtkFrame&) = delete;
	btFemVtkFrame& operator=(const btFemVtkFrame&) = delete;

	/// The body's tets at its current state. Returns the part number.
	int addBody(const btFemBody& body);
	/// A region of tets given by corner positions (a planner's solid, femplan plan): no velocity,
	/// displacement or energy, volume ratio 1. Like addBody, before any surface or polyline.
	int addTets(const std::string& name, const std::vector<btVector3>& nodes, const std::vector<std::array<int, 4>>& tets);
	/// A triangle surface (world coordinates); `velocities`, if not empty, one per vertex.
	int addSurface(const std::string& name, const std::vector<btVector3>& vertices, const std::vector<std::array<int, 3>>& triangles,
				   const std::vector<btVector3>& velocities = {});
	/// An open polyline through `points` (at least two).
	int addPolyline(const std::string& name, const std::vector<btVector3>& points);

	/// An extra cell field, one value for each cell added so far (tets, triangles, polylines, in
	/// the order added): call it after the last part. Throws btFemError for a count that does not
	/// match or a name already taken.
	void addCellField(const std::string& name, const std::vector<double>& values);

	int getNumParts() const { return int(m_names.size()); }
	/// Cells added so far: tets, triangles and polylines.
	int getNumCells() const;
	const std::string& getPartName(int part) const { return m_names[size_t(part)]; }
	/// Writes the .vtu (XML); throws btFemError on failure.
	void write(const std::string& path) const;

private:
	int addPart(const std::string& name);
	void addPoint(const btVector3& x, const btVector3& velocity, const btVector3& displacement, bool fixed);
	void addCellValues(int part, double energyDensity, double energy, double volumeRatio);

	std::unique_ptr<btFemVtuData> m_data;
	std::vector<std::string> m_names; ///< part names
};

#endif
