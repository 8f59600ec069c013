#ifndef BT_FEM_VTK_WRITER_H
#define BT_FEM_VTK_WRITER_H

#include <string>
#include <vector>

class btFemBody;
class btFemDynamicsWorld;
class btFemVtkFrame;

/// Writes the current state of FEM bodies for ParaView: node positions with the fields
/// `displacement` (x - X), `velocity` and `fixed`, and per tet `strain_energy` (J) and
/// `volume_ratio` (current / rest volume, 1 = no volume change).
class btFemVtkWriter
{
public:
	/// .vtu (VTK XML) or .vtk (legacy), by extension. Throws btFemError on other extensions
	/// or write failures.
	static void writeBody(const btFemBody& body, const std::string& path);
};

/// A ParaView time series: `series.pvd` plus one .vtu a body a step in `series_data/`.
/// The .pvd is rewritten after every step, so a run that stops early still opens.
class btFemPvdSeries
{
public:
	/// `pvdPath` ends in .pvd; its folder must exist (the data folder is created).
	explicit btFemPvdSeries(const std::string& pvdPath);
	/// Writes every body's state at `time` (seconds); bodies are the .pvd's parts, in order.
	void writeStep(double time, const std::vector<const btFemBody*>& bodies);
	void writeStep(double time, const btFemDynamicsWorld& world);
	/// Writes a whole-scene frame (one .vtu, `frame_NNNNNN.vtu`) at `time`, as the series' only part.
	void writeFrame(double time, const btFemVtkFrame& frame);
	int getNumSteps() const { return m_numSteps; }
	const std::string& getDataDirectory() const { return m_dataDir; }

private:
	struct Entry
	{
		double m_time;
		int m_part;
		std::string m_file;  ///< relative to the .pvd
		std::string m_name;  ///< body name
	};
	void writePvd() const;

	std::string m_pvdPath;
	std::string m_dataDir;      ///< absolute or as given
	std::string m_dataDirName;  ///< relative to the .pvd's folder
	std::vector<Entry> m_entries;
	int m_numSteps = 0;
};

#endif
