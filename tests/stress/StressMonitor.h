#ifndef FEM_STRESS_MONITOR_H
#define FEM_STRESS_MONITOR_H

// The invariants of a stress case, checked after every step (docs/robustness.md):
//   finite      every FEM node and rigid body state is finite;
//   energy      E(t) <= E(0) + W(t) + margin, where E = kinetic + elastic + gravitational
//               potential of every FEM and rigid body and W the work of the case's node forces.
//               Backward Euler, Rayleigh damping (alpha, beta >= 0), inelastic contact and Bullet's
//               rigid solver only remove energy, so the bound holds up to the linearisation of the
//               corotated forces; margin = tolerance * (the energy the case has in play).
//               A start off the bodies' own constraints is physically impossible: a tet inverted,
//               or a volume-constrained body away from its rest volume (flattened, stretched,
//               folded). The volume projection then moves the body back onto its constraint and
//               does work no force accounts for; E0 and W are re-taken after every step until the
//               state is possible again, and the energy is judged from there (reported per case);
//   penetration btFemMeasurePenetration(world) <= limit (a fraction of the smallest body size);
//   volume      |V / V0 - 1| <= max(tolerance, its value at the start) for bodies with the volume
//               constraint on (a body that starts flattened or inverted is recovering).
#include "StressScenario.h"

#include <map>
#include <vector>
#include <string>

struct StressLimits
{
	double m_energyTolerance = 0.05;       ///< margin as a fraction of the energy in play
	double m_penetrationFraction = 1e-3;   ///< limit as a fraction of the smallest body size
};

/// Worst values of one case (or of many, with merge()).
struct StressWorst
{
	double m_energyExcess = 0;      ///< max (E - E0 - W) / energy in play
	double m_penetration = 0;       ///< max depth / smallest body size
	double m_volumeError = 0;       ///< max |V / V0 - 1| of constrained bodies that started within tolerance
	int m_maxCgIterations = 0;      ///< largest CG iteration count of a step
	long m_cgNotConverged = 0;      ///< solves that hit the CG cap
	long m_steps = 0;               ///< steps taken
	long m_impossibleStarts = 0;    ///< cases that started off their constraints (energy judged from the first possible state)
	int m_energyJudgedFrom = 0;     ///< first step whose energy was judged (0 for a possible start)
	void merge(const StressWorst& o);
};

class StressMonitor
{
public:
	StressMonitor(StressScenario& scenario, const StressLimits& limits);
	/// Runs the case; returns "" when every invariant held, else what failed first (step, value).
	std::string run();
	const StressWorst& worst() const { return m_worst; }

private:
	double energy() const;
	/// True when no tet is inverted and every volume-constrained body is within its tolerance.
	bool statePossible() const;
	/// Per tet: det F <= 0 at the body's current positions.
	static std::vector<unsigned char> invertedTets(const btFemBody& body);
	/// E0, the potential, the work and the energy in play re-taken at the current state.
	void takeEnergyBaseline();
	std::string check(int step);
	std::string checkEnergy(int step);
	std::string checkPenetration(int step);

	StressScenario& m_scenario;
	StressLimits m_limits;
	double m_energy0 = 0, m_work = 0, m_inPlay = 0, m_potential0 = 0;
	std::map<const btFemBody*, double> m_volumeError0;  ///< |V / V0 - 1| at the start
	double m_penetration0 = 0;  ///< depth / smallest body size at the start (an overlapping start may not get deeper)
	std::map<const btFemBody*, std::vector<unsigned char>> m_invertedAtStart; ///< bodies that start with inverted tets: which
	StressWorst m_worst;
	bool m_judgingEnergy = true;  ///< false while the state is off its constraints
};

#endif
