#ifndef BT_FEM_FRACTURE_H
#define BT_FEM_FRACTURE_H

// Fracture along tet faces (issue 36; docs/fracture.md). After every substep, a tet of a material
// with a toughness whose largest principal Cauchy stress reaches that toughness separates from its
// neighbours along its interior face most nearly normal to the principal direction: each node of
// that face is split in two by the face's plane (the tets about it on either side get a node of
// their own), so the face and the faces beside it that the plane crosses become boundary. Tets
// keep their indices and shapes: no tet is cut, none becomes degenerate; mass, momentum and the
// sum of volumes carry over.

#include <LinearMath/btScalar.h>
#include <LinearMath/btVector3.h>
#include <string>

/// One separation, as btFemDynamicsWorld::getFractureEvents() lists it.
struct btFemFractureEvent
{
	double m_time = 0;              ///< simulated time at the end of the substep (s, since the world's first substep)
	long m_substep = 0;             ///< the world's substep count at that time
	unsigned long m_bodyId = 0;     ///< btFemBody::getId() of the body that split
	std::string m_bodyName;         ///< its name
	int m_tet = -1;                 ///< the tet whose stress reached its toughness
	int m_face = -1;                ///< its face that separated (the one opposite local node m_face)
	btVector3 m_position{0, 0, 0};  ///< centre of that face (world, m)
	btVector3 m_normal{0, 0, 0};    ///< its unit normal, pointing out of m_tet
	double m_stress = 0;            ///< the tet's largest principal stress (Pa)
	double m_toughness = 0;         ///< its material's toughness (Pa)
	int m_newNodes = 0;             ///< nodes added by the split
	int m_separatedFaces = 0;       ///< interior faces that became boundary (each counted once)
	double m_newSurfaceArea = 0;    ///< rest area of the new boundary, both sides of each separated face (m^2)
	int m_components = 1;           ///< the body's connected pieces after the split
};

#endif
