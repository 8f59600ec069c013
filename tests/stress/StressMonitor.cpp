#include "StressMonitor.h"

#include <cstdio>
#include <cstdlib>
#include "btFemBodyAccess.h"
#include "btFemTetKernels.h"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace
{
Eigen::Vector3d toEigen(const btVector3& v) { return Eigen::Vector3d(v.x(), v.y(), v.z()); }

bool finite(const btVector3& v) { return std::isfinite(v.x()) && std::isfinite(v.y()) && std::isfinite(v.z()); }

/// -sum m_i g . x_i of an FEM body (gravitational potential, zero at the origin).
double femPotential(const btFemBody& body, const Eigen::Vector3d& g)
{
	const Eigen::VectorXd& x = body.getPositions();
	double sum = 0;
	for (int i = 0; i < body.getNumNodes(); ++i) sum -= body.getSharedSettings().m_nodeMass[size_t(i)] * g.dot(x.segment<3>(3 * i));
	return sum;
}

double rigidKinetic(const btRigidBody& body)
{
	const double m = 1.0 / double(body.getInvMass());
	const btVector3 w = body.getAngularVelocity();
	const btVector3 Iw = body.getInvInertiaTensorWorld().inverse() * w;
	return 0.5 * m * double(body.getLinearVelocity().length2()) + 0.5 * double(w.dot(Iw));
}
}  // namespace

void StressWorst::merge(const StressWorst& o)
{
	m_energyExcess = std::max(m_energyExcess, o.m_energyExcess);
	m_penetration = std::max(m_penetration, o.m_penetration);
	m_volumeError = std::max(m_volumeError, o.m_volumeError);
	m_maxCgIterations = std::max(m_maxCgIterations, o.m_maxCgIterations);
	m_cgNotConverged += o.m_cgNotConverged;
	m_steps += o.m_steps;
	m_impossibleStarts += o.m_impossibleStarts;
	m_energyJudgedFrom = std::max(m_energyJudgedFrom, o.m_energyJudgedFrom);
}

StressMonitor::StressMonitor(StressScenario& scenario, const StressLimits& limits) : m_scenario(scenario), m_limits(limits) {}

double StressMonitor::energy() const
{
	const Eigen::Vector3d g = toEigen(m_scenario.world().getGravity());
	double e = 0;
	for (const auto& body : m_scenario.femBodies())
		e += double(body->getKineticEnergy()) + double(body->getElasticEnergy()) + femPotential(*body, g);
	for (const btRigidBody* body : m_scenario.rigidBodies())
		e += rigidKinetic(*body) - g.dot(toEigen(body->getCenterOfMassPosition())) / double(body->getInvMass());
	return e;
}

std::vector<unsigned char> StressMonitor::invertedTets(const btFemBody& body)
{
	const btFemSharedSettings& shared = body.getSharedSettings();
	std::vector<unsigned char> inverted(shared.m_tets.size(), 0);
	for (size_t e = 0; e < shared.m_tets.size(); ++e)
		inverted[e] = btFemTetKernels::deformationGradient(shared.m_tets[e], body.getPositions()).determinant() <= 0;
	return inverted;
}

bool StressMonitor::statePossible() const
{
	for (const auto& body : m_scenario.femBodies())
	{
		if (body->isVolumeConstraintEnabled() && std::abs(double(body->getVolume()) / double(body->getRestVolume()) - 1) > m_scenario.volumeTolerance())
			return false;
		// Only the tets the case started inverted: a tet that inverts later is the simulation's doing.
		const auto start = m_invertedAtStart.find(body.get());
		if (start == m_invertedAtStart.end()) continue;
		const std::vector<unsigned char> now = invertedTets(*body);
		for (size_t e = 0; e < now.size(); ++e)
			if (start->second[e] && now[e]) return false;
	}
	return true;
}

void StressMonitor::takeEnergyBaseline()
{
	m_energy0 = energy();
	m_work = 0;
	double kinetic0 = 0, elastic0 = 0;
	for (const auto& body : m_scenario.femBodies()) kinetic0 += body->getKineticEnergy(), elastic0 += body->getElasticEnergy();
	for (const btRigidBody* body : m_scenario.rigidBodies()) kinetic0 += rigidKinetic(*body);
	m_potential0 = m_energy0 - kinetic0 - elastic0;
	m_inPlay = kinetic0 + elastic0;
}

std::string StressMonitor::run()
{
	for (const auto& body : m_scenario.femBodies())
		m_volumeError0[body.get()] = std::abs(double(body->getVolume()) / double(body->getRestVolume()) - 1);
	for (const auto& body : m_scenario.femBodies())
	{
		std::vector<unsigned char> inverted = invertedTets(*body);
		if (std::find(inverted.begin(), inverted.end(), 1) != inverted.end()) m_invertedAtStart[body.get()] = std::move(inverted);
	}
	// A start that already overlaps (a node of one body inside another's tets, which an inverted
	// or noisy start can give) is held to not getting deeper.
	m_penetration0 = btFemMeasurePenetration(m_scenario.world()).m_depth / m_scenario.smallestBodySize();
	takeEnergyBaseline();
	m_judgingEnergy = statePossible();
	if (!m_judgingEnergy) m_worst.m_impossibleStarts = 1;
	const btScalar h = btScalar(m_scenario.timeStep());
	for (int step = 0; step < m_scenario.numSteps(); ++step)
	{
		std::vector<Eigen::Vector3d> before;
		for (const StressNodeForce& f : m_scenario.nodeForces()) before.push_back(toEigen(f.m_body->getNodePosition(f.m_node)));
		m_scenario.applyForces();
		m_scenario.moveKinematicBodies(step);
		try
		{
			m_scenario.world().stepSimulation(h, 1, h);
		}
		catch (const btFemError& e)
		{
			return "step " + std::to_string(step) + ": " + e.what();
		}
		// Work of the constant node forces over the step: f . (x_after - x_before), exact for a constant force.
		for (size_t k = 0; k < before.size(); ++k)
		{
			const StressNodeForce& f = m_scenario.nodeForces()[k];
			m_work += toEigen(f.m_force).dot(toEigen(f.m_body->getNodePosition(f.m_node)) - before[k]);
		}
		const std::string failure = check(step);
		++m_worst.m_steps;
		if (!failure.empty()) return failure;
	}
	return "";
}

std::string StressMonitor::check(int step)
{
	std::ostringstream out;
	out.precision(4);
	// FEMSTRESS_TRACE=1: every body's kinetic and elastic energy and fractures after each step.
	if (std::getenv("FEMSTRESS_TRACE"))
	{
		std::printf("step %d judging %d:", step, int(m_judgingEnergy));
		for (const auto& body : m_scenario.femBodies())
			std::printf(" %s K %.4g U %.4g nodes %d fractures %d;", body->getName().c_str(), double(body->getKineticEnergy()), double(body->getElasticEnergy()),
						body->getNumNodes(), body->getNumFractures());
		std::printf("\n");
	}
	for (const auto& body : m_scenario.femBodies())
	{
		const int node = btFemBodyAccess::findNonFiniteStateNode(*body);
		if (node >= 0)
		{
			out << "step " << step << ": body '" << body->getName() << "' node " << node << " not finite";
			return out.str();
		}
		m_worst.m_maxCgIterations = std::max(m_worst.m_maxCgIterations, body->getLastStepStats().m_cgIterations);
		m_worst.m_cgNotConverged += body->getLastStepStats().m_cgConverged ? 0 : 1;
		if (body->isVolumeConstraintEnabled())
		{
			// A body that starts flattened or inverted cannot be back at its volume after one
			// projection; it must never get further off than it started.
			const double error = std::abs(double(body->getVolume()) / double(body->getRestVolume()) - 1);
			const double limit = std::max(m_scenario.volumeTolerance(), m_volumeError0[body.get()]);
			if (m_volumeError0[body.get()] <= m_scenario.volumeTolerance()) m_worst.m_volumeError = std::max(m_worst.m_volumeError, error);
			if (error > limit)
			{
				out << "step " << step << ": body '" << body->getName() << "' volume off by " << error * 100 << " % (limit " << limit * 100 << " %)";
				return out.str();
			}
		}
	}
	for (const btRigidBody* body : m_scenario.rigidBodies())
		if (!finite(body->getCenterOfMassPosition()) || !finite(body->getLinearVelocity()) || !finite(body->getAngularVelocity()))
			return "step " + std::to_string(step) + ": a rigid body's state is not finite";

	if (!m_judgingEnergy)
	{
		// Still off its constraints, or just back on them: the projection did work this step that
		// no force accounts for, so the baseline is this state.
		takeEnergyBaseline();
		if (statePossible())
		{
			m_judgingEnergy = true;
			m_worst.m_energyJudgedFrom = step + 1;
		}
	}
	else if (m_scenario.hasKinematicBodies())
		;  // a tool the case moves does work that no force of it accounts for
	else if (std::string energyFailure = checkEnergy(step); !energyFailure.empty())
		return energyFailure;
	return checkPenetration(step);
}

std::string StressMonitor::checkEnergy(int step)
{
	std::ostringstream out;
	out.precision(4);
	// Energy: the scale is what the case has in play, kinetic + elastic at the start plus the
	// potential and work exchanged so far (so a falling body is judged against its drop).
	const double e = energy();
	double kineticElastic = 0;
	for (const auto& body : m_scenario.femBodies()) kineticElastic += body->getKineticEnergy() + body->getElasticEnergy();
	for (const btRigidBody* body : m_scenario.rigidBodies()) kineticElastic += rigidKinetic(*body);
	const double potential = e - kineticElastic;
	m_inPlay = std::max(m_inPlay, m_energy0 - m_potential0 + std::abs(potential - m_potential0) + std::abs(m_work));
	const double scale = std::max(m_inPlay, 1e-12);
	const double excess = (e - m_energy0 - m_work) / scale;
	m_worst.m_energyExcess = std::max(m_worst.m_energyExcess, excess);
	if (!std::isfinite(e) || excess > m_limits.m_energyTolerance)
	{
		out << "step " << step << ": energy " << e << " J exceeds E0 + W = " << m_energy0 + m_work << " J by " << excess * 100
			<< " % of the energy in play " << scale << " J (limit " << m_limits.m_energyTolerance * 100 << " %)";
		return out.str();
	}
	return "";
}

std::string StressMonitor::checkPenetration(int step)
{
	std::ostringstream out;
	out.precision(4);
	const btFemPenetrationResult p = btFemMeasurePenetration(m_scenario.world());
	const double depth = p.m_depth / m_scenario.smallestBodySize();
	m_worst.m_penetration = std::max(m_worst.m_penetration, depth);
	if (depth > std::max(m_limits.m_penetrationFraction, m_penetration0))
	{
		const btFemBody* femOther = btFemBody::upcast(p.m_other);
		out << "step " << step << ": penetration " << p.m_depth << " m (inside " << (p.m_other ? (femOther ? std::string("FEM body '") + femOther->getName() + "'" : std::string("a rigid object, ") + p.m_other->getCollisionShape()->getName() + (p.m_other->isStaticObject() ? ", static" : "")) : std::string("?")) << ") of "
			<< (p.m_rigidInside ? std::string("a rigid ") + p.m_rigidInside->getCollisionShape()->getName() + (p.m_rigidInside->isStaticOrKinematicObject() ? " (static or kinematic)" : "")
								: "body '" + std::string(p.m_body ? p.m_body->getName() : "?") + "' node " + std::to_string(p.m_node))
			<< " = " << depth << " of the smallest body size (limit " << m_limits.m_penetrationFraction;
		if (m_penetration0 > 0) out << "; " << m_penetration0 << " at the start";
		out << ")";
		return out.str();
	}
	return "";
}
