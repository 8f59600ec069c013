#ifndef BT_FEM_CONTACT_WARM_START_H
#define BT_FEM_CONTACT_WARM_START_H

// Warm start across substeps. A touching contact's impulse of one substep is fed into the next
// substep's implicit FEM solve as node forces (impulse / h), so a resting reaction is carried by
// the whole body's stiffness instead of being re-applied to the contact nodes alone every
// substep (which would leave the interior falling and jittering). The velocity stage then starts
// from that impulse and may withdraw it, so a push that is no longer needed is taken back.

#include "btFemContactTypes.h"

#include <unordered_map>
#include <vector>

class btFemContactWarmStart
{
public:
	/// Adds the stored impulses as substep forces to the FEM bodies that still exist. With
	/// springRatio > 0 the softer side of each contact gets a contact spring instead (stiffness
	/// springRatio x its step mass / h^2), so its implicit solve deforms the body around the contact.
	/// Each force is first capped so that alone it would move its contact point by at most
	/// reachFraction x the contact's element size in the step (btFemContactSettings::m_warmStartReach);
	/// the stored impulse is capped with it, so the velocity stage knows what was applied.
	void applyForces(const std::vector<btFemBody*>& bodies, double timeStep, double springRatio, double reachFraction);
	/// Gives detected contacts their stored impulse; stored contacts not found again are appended
	/// as take-back-only contacts (their rigid side gets its share of the impulse now). Returns
	/// the number of warm-started contacts.
	int match(std::vector<btFemContactBody>& bodies, std::vector<btFemContact>& contacts) const;
	/// Applies the warm impulses' reaction on rigid objects (their velocities were not in the FEM solve).
	static void applyRigidShare(std::vector<btFemContactBody>& bodies, const std::vector<btFemContact>& contacts);
	/// Stores the final impulses of contacts that carry load.
	void store(const std::vector<btFemContactBody>& bodies, const std::vector<btFemContact>& contacts, double factor);
	void clear() { m_entries.clear(); m_index.clear(); }
	/// Drops the stored contacts that involve `object`.
	void forget(const btCollisionObject* object);
	size_t size() const { return m_entries.size(); }

private:
	struct Entry
	{
		btFemContact m_contact;            ///< as solved (indices refer to the last substep's bodies)
		const btCollisionObject* m_a = nullptr;
		const btCollisionObject* m_b = nullptr;
		Eigen::Vector3d m_impulse = Eigen::Vector3d::Zero(); ///< on A (normal + friction)
		double m_scale = 0;                ///< element size of the contact (smaller mean edge of the FEM sides)
	};
	/// Caps e's impulse (see applyForces); b is null for a rigid partner.
	static void capImpulse(Entry& e, const btFemBody& a, const btFemBody* b, double h, double reachFraction);
	std::vector<Entry> m_entries;
	std::unordered_map<btFemContactKey, int, btFemContactKeyHash> m_index;
};

#endif
