#include "btFemContactWarmStart.h"
#include "btFemContactKinematics.h"

using namespace btFemContactKinematics;

namespace
{
/// How far a unit impulse at the weighted point moves it within one step (0 for fixed nodes).
double sideCompliance(const btFemBody& body, const std::array<int, 3>& nodes, const std::array<double, 3>& w, int count, double h)
{
	double sum = 0;
	for (int k = 0; k < count; ++k)
	{
		const int node = nodes[size_t(k)];
		if (!body.isNodeFixed(node)) sum += w[size_t(k)] * w[size_t(k)] / body.getSharedSettings().stepMass(size_t(node), h);
	}
	return sum;
}

void addForces(btFemBody& body, const std::array<int, 3>& nodes, const std::array<double, 3>& w, int count, const Eigen::Vector3d& f)
{
	for (int k = 0; k < count; ++k)
		if (!body.isNodeFixed(nodes[size_t(k)])) body.addNodeForceForSubstep(nodes[size_t(k)], toBullet(w[size_t(k)] * f));
}

/// A spring holding the weighted point on the `normal` side of the other surface, `plane` now
/// and moving at `planeSpeed` along the normal during the step (the other body's predicted
/// motion, so a body pushed by a moving one makes room for it). It never pushes the point out
/// of a penetration it already has: that is the position projection's job, done without velocity.
/// Returns whether the spring is predicted to push (the other side then receives the reaction).
bool addSpring(btFemBody& body, const std::array<int, 3>& nodes, const std::array<double, 3>& w, int count, const Eigen::Vector3d& normal,
			   double plane, double planeSpeed, double ratio, double h, const Eigen::Vector3d& force)
{
	const double compliance = sideCompliance(body, nodes, w, count, h);
	if (!(compliance > 0)) return false;
	btFemContactSpring spring;
	spring.m_nodes = nodes;
	spring.m_weights = w;
	spring.m_count = count;
	spring.m_normal = normal;
	spring.m_offset = std::min(plane, normal.dot(weightedPoint(body.getPositions(), nodes, w, count))) + h * planeSpeed;
	spring.m_stiffness = ratio / (compliance * h * h);  // h^2 k = ratio x the point's step mass
	spring.m_preload = std::max(0.0, normal.dot(force));
	body.addContactSpringForSubstep(spring);
	// Friction is not part of the spring: it stays a plain force.
	addForces(body, nodes, w, count, force - normal.dot(force) * normal);
	const Eigen::Vector3d p = weightedPoint(body.getPositions(), nodes, w, count) + h * weightedPoint(body.getVelocities(), nodes, w, count);
	return normal.dot(p) - spring.m_offset < spring.m_preload / spring.m_stiffness;
}
}  // namespace

void btFemContactWarmStart::capImpulse(Entry& e, const btFemBody& a, const btFemBody* b, double h, double reachFraction)
{
	const btFemContact& c = e.m_contact;
	double compliance = sideCompliance(a, c.m_nodeA, c.m_wA, c.m_countA, h);
	if (b) compliance += sideCompliance(*b, c.m_nodeB, c.m_wB, c.m_countB, h);
	if (!(compliance > 0) || !(e.m_scale > 0)) return;
	// An impulse P (the force P / h over the step) moves the point by |P| h compliance.
	const double limit = reachFraction * e.m_scale / (h * compliance);
	const double size = e.m_impulse.norm();
	if (size > limit) e.m_impulse *= limit / size;
}

void btFemContactWarmStart::applyForces(const std::vector<btFemBody*>& bodies, double timeStep, double springRatio, double reachFraction)
{
	if (m_entries.empty() || !(timeStep > 0)) return;
	std::unordered_map<const btCollisionObject*, btFemBody*> alive;
	for (btFemBody* b : bodies) alive[b] = b;
	for (Entry& e : m_entries)
	{
		auto a = alive.find(e.m_a);
		if (a == alive.end()) continue;
		const btFemContact& c = e.m_contact;
		auto b = alive.find(e.m_b);
		const bool rigid = c.m_type == btFemContactType::NodeRigid;
		if (!rigid && b == alive.end()) continue;
		btFemBody& A = *a->second;
		capImpulse(e, A, rigid ? nullptr : b->second, timeStep, reachFraction);
		const Eigen::Vector3d f = e.m_impulse / timeStep;
		// Edge-edge normals follow the edges' directions, which turn as the bodies deform: a spring on
		// them would push the wrong way. They stay plain forces.
		if (springRatio > 0 && c.m_type != btFemContactType::EdgeEdge)
		{
			// The softer side carries the contact as a spring in its own solve (it deforms around
			// it); the stiffer side, and a rigid object, receive the last substep's reaction.
			const double h = timeStep;
			const double cA = sideCompliance(A, c.m_nodeA, c.m_wA, c.m_countA, h);
			if (rigid)
			{
				const btCollisionObject* object = static_cast<const btCollisionObject*>(e.m_b);
				const Eigen::Vector3d pB = toEigen(object->getWorldTransform() * toBullet(c.m_rigidLocal));
				const btRigidBody* body = btRigidBody::upcast(object);
				const double speed = body ? c.m_normal.dot(toEigen(body->getVelocityInLocalPoint(toBullet(pB) - object->getWorldTransform().getOrigin()))) : 0.0;
				addSpring(A, c.m_nodeA, c.m_wA, c.m_countA, c.m_normal, c.m_normal.dot(pB) + c.m_thickness, speed, springRatio, h, f);
				continue;
			}
			btFemBody& B = *b->second;
			const double cB = sideCompliance(B, c.m_nodeB, c.m_wB, c.m_countB, h);
			const Eigen::Vector3d pA = weightedPoint(A.getPositions(), c.m_nodeA, c.m_wA, c.m_countA);
			const Eigen::Vector3d pB = weightedPoint(B.getPositions(), c.m_nodeB, c.m_wB, c.m_countB);
			if (cA >= cB)
			{
				const double speed = c.m_normal.dot(weightedPoint(B.getVelocities(), c.m_nodeB, c.m_wB, c.m_countB));
				if (addSpring(A, c.m_nodeA, c.m_wA, c.m_countA, c.m_normal, c.m_normal.dot(pB) + c.m_thickness, speed, springRatio, h, f))
					addForces(B, c.m_nodeB, c.m_wB, c.m_countB, -f);
			}
			else
			{
				const double speed = -c.m_normal.dot(weightedPoint(A.getVelocities(), c.m_nodeA, c.m_wA, c.m_countA));
				if (addSpring(B, c.m_nodeB, c.m_wB, c.m_countB, -c.m_normal, -c.m_normal.dot(pA) + c.m_thickness, speed, springRatio, h, -f))
					addForces(A, c.m_nodeA, c.m_wA, c.m_countA, f);
			}
			continue;
		}
		addForces(A, c.m_nodeA, c.m_wA, c.m_countA, f);
		if (!rigid) addForces(*b->second, c.m_nodeB, c.m_wB, c.m_countB, -f);
	}
}

int btFemContactWarmStart::match(std::vector<btFemContactBody>& bodies, std::vector<btFemContact>& contacts) const
{
	if (m_entries.empty()) return 0;
	std::vector<char> used(m_entries.size(), 0);
	int matched = 0;
	for (btFemContact& c : contacts)
	{
		auto it = m_index.find(c.m_key);
		if (it == m_index.end()) continue;
		const Entry& e = m_entries[size_t(it->second)];
		used[size_t(it->second)] = 1;
		// Keep the impulse as applied: split it on this substep's normal.
		c.m_warmN = std::max(0.0, c.m_normal.dot(e.m_impulse));
		c.m_warmT = e.m_impulse - c.m_normal.dot(e.m_impulse) * c.m_normal;
		++matched;
	}
	std::unordered_map<const btCollisionObject*, int> index;
	for (size_t i = 0; i < bodies.size(); ++i) index[bodies[i].m_object] = int(i);
	for (size_t i = 0; i < m_entries.size(); ++i)
	{
		if (used[i]) continue;
		const Entry& e = m_entries[i];
		auto a = index.find(e.m_a), b = index.find(e.m_b);
		if (a == index.end() || b == index.end()) continue;  // the other side is out of every pair now: nothing to take back against
		btFemContact c = e.m_contact;
		c.m_bodyA = a->second;
		c.m_bodyB = b->second;
		if (bodies[size_t(c.m_bodyB)].isFem() != (c.m_type != btFemContactType::NodeRigid)) continue;
		c.m_takeBackOnly = true;
		c.m_warmN = std::max(0.0, c.m_normal.dot(e.m_impulse));
		c.m_warmT = e.m_impulse - c.m_warmN * c.m_normal;
		contacts.push_back(c);
		++matched;
	}
	return matched;
}

void btFemContactWarmStart::applyRigidShare(std::vector<btFemContactBody>& bodies, const std::vector<btFemContact>& contacts)
{
	for (const btFemContact& c : contacts)
	{
		if (c.m_type != btFemContactType::NodeRigid) continue;
		const Eigen::Vector3d P = c.m_warmN * c.m_normal + c.m_warmT;
		if (P.squaredNorm() == 0) continue;
		btFemContactBody& b = bodies[size_t(c.m_bodyB)];
		if (b.rigidInvMass() > 0)
		{
			b.m_rigid->activate();
			b.m_rigid->applyImpulse(toBullet(-P), toBullet(rigidArm(b, pointB(bodies, c))));
		}
	}
}

void btFemContactWarmStart::store(const std::vector<btFemContactBody>& bodies, const std::vector<btFemContact>& contacts, double factor)
{
	clear();
	if (!(factor > 0)) return;
	for (const btFemContact& c : contacts)
	{
		if (!(c.m_lambdaN > 0) || c.m_takeBackOnly) continue;  // a contact no longer found carries nothing forward
		Entry e;
		e.m_contact = c;
		e.m_contact.m_takeBackOnly = false;
		e.m_a = bodies[size_t(c.m_bodyA)].m_object;
		e.m_b = bodies[size_t(c.m_bodyB)].m_object;
		e.m_impulse = factor * (c.m_lambdaN * c.m_normal + c.m_lambdaT);
		const btFemContactBody& A = bodies[size_t(c.m_bodyA)];
		const btFemContactBody& B = bodies[size_t(c.m_bodyB)];
		e.m_scale = B.isFem() ? std::min(A.m_meanEdge, B.m_meanEdge) : A.m_meanEdge;
		auto inserted = m_index.emplace(c.m_key, int(m_entries.size()));
		if (inserted.second)
			m_entries.push_back(e);
		else
			m_entries[size_t(inserted.first->second)].m_impulse += e.m_impulse;  // same feature pair twice: one force
	}
}

void btFemContactWarmStart::forget(const btCollisionObject* object)
{
	std::vector<Entry> kept;
	kept.reserve(m_entries.size());
	for (const Entry& e : m_entries)
		if (e.m_a != object && e.m_b != object) kept.push_back(e);
	if (kept.size() == m_entries.size()) return;
	m_entries.swap(kept);
	m_index.clear();
	for (size_t i = 0; i < m_entries.size(); ++i) m_index.emplace(m_entries[i].m_contact.m_key, int(i));
}
