#ifndef BT_FEM_ATTACHMENT_H
#define BT_FEM_ATTACHMENT_H

#include <LinearMath/btVector3.h>

class btRigidBody;

/// One FEM node tied to a point of a rigid body (btFemBody::attachNodeToRigidBody): the node moves
/// with the rigid body and the rigid body feels the FEM body's force on it, both inside the
/// world's implicit contact solve (a stiff zero-length spring, solved together with the rigid
/// body's six unknowns and the rigid body's Bullet joints; docs/contact.md "Attachments").
struct btFemAttachment
{
	int m_node = -1;                       ///< the FEM node
	btRigidBody* m_rigidBody = nullptr;    ///< the rigid body it moves with (not owned: detach before deleting it)
	btVector3 m_localPoint{0, 0, 0};       ///< the point it is held at, in the rigid body's centre-of-mass frame
};

#endif
