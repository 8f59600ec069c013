#ifndef BT_FEM_CONTACT_PRIMITIVE_H
#define BT_FEM_CONTACT_PRIMITIVE_H

// One barrier term of the coupled contact solve: a point against a triangle (or a rigid shape),
// with the unsigned distance d, its gradient (a normal n and one coefficient per FEM node:
// dd/dx_node = coeff n) and what the barrier and the lagged friction need.

#include "step/btFemStepContext.h"

#include <Eigen/Core>
#include <array>
#include <vector>

enum class btFemPrimitiveKind : unsigned char
{
	VertexFace = 0,     ///< FEM vertex against an FEM face of another body
	VertexShape = 1,    ///< FEM vertex against a rigid shape with a signed distance (plane, convex)
	VertexTriangle = 2, ///< FEM vertex against a triangle of a concave rigid shape
	CornerFace = 3,     ///< corner of a polyhedral rigid shape against an FEM face
	EdgeEdge = 4,       ///< FEM boundary edge against an FEM boundary edge of another body
	RigidCorner = 5,    ///< corner of a rigid body moving with the solve against a static / kinematic shape (btFemRigidCorner.h)
	ShapeFace = 6,      ///< surface of a convex rigid shape other than a box (sphere, capsule, cylinder, cone, hull) against an FEM face (btFemConvexDistance.h)
	RigidEdge = 7       ///< FEM boundary edge against an edge of a rigid box (m_static[0], [1] in the box's frame)
};

/// Kinds whose point side is the rigid object (the FEM side is a face): n points from the face to it.
inline bool btFemRigidIsPointSide(btFemPrimitiveKind k) { return k == btFemPrimitiveKind::CornerFace || k == btFemPrimitiveKind::ShapeFace; }

/// ShapeFace: m_child of a shape that is itself convex (not a compound's child).
constexpr int kFemWholeShape = -1;

/// dd/dx_node = m_coeff * n for FEM node m_node of stage body m_body.
struct btFemContactTerm
{
	int m_body = -1;     ///< stage body
	int m_node = -1;     ///< node of that body
	double m_coeff = 0;  ///< +1 for the vertex, -w_j for face node j
};

/// The rigid side of a contact when the rigid body moves with the solve: the relative position
/// gets m_coeff (dt + dtheta x m_arm) from its unknowns (dt, dtheta), i.e. m_coeff [I, -[arm]x].
struct btFemRigidTerm
{
	int m_unknown = -1;                  ///< entry among the solve's unknowns, -1: none
	double m_coeff = 0;                  ///< -1 for a vertex against the body, +1 for its corner
	Eigen::Vector3d m_arm = Eigen::Vector3d::Zero(); ///< contact point minus the centre of mass
	/// The 3x6 Jacobian of the relative position in (linear, angular).
	Eigen::Matrix<double, 3, 6> jacobian() const
	{
		Eigen::Matrix<double, 3, 6> J;
		J.leftCols<3>() = m_coeff * Eigen::Matrix3d::Identity();
		J.rightCols<3>() << 0, m_arm.z(), -m_arm.y(), -m_arm.z(), 0, m_arm.x(), m_arm.y(), -m_arm.x(), 0;
		J.rightCols<3>() *= m_coeff;
		return J;
	}
};

struct btFemContactPrimitive
{
	btFemPrimitiveKind m_kind = btFemPrimitiveKind::VertexFace;
	int m_pair = -1;                     ///< stage pair (gives dhat and friction)
	int m_bodyA = -1, m_nodeA = -1;      ///< the FEM vertex (VertexFace, VertexShape, VertexTriangle)
	int m_bodyB = -1;                    ///< the FEM face's body (VertexFace, CornerFace)
	std::array<int, 3> m_face{{0, 0, 0}}; ///< the FEM face's nodes (EdgeEdge: edge B in [0], [1])
	std::array<int, 2> m_edgeA{{0, 0}};  ///< EdgeEdge: edge A of body m_bodyA
	int m_rigid = -1;                    ///< stage rigid object (rigid kinds; RigidCorner: the moving body)
	int m_rigidPair = -1;                ///< RigidCorner: its btFemRigidPair (ctx.m_rigidPairs)
	int m_child = kFemWholeShape;        ///< ShapeFace: the convex child of a compound, or kFemWholeShape
	std::array<Eigen::Vector3d, 3> m_static{{Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()}}; ///< rigid geometry: the triangle, or the corner in [0] (world) and [1] (body frame)
	bool m_signed = false;               ///< CornerFace: the corner started on the inner side of the face (a round-off inside): its distance is signed, to the face's plane, less m_offset (< 0), so it may not go deeper and is pushed out
	double m_offset = 0;                 ///< VertexShape, RigidCorner, ShapeFace, signed CornerFace: a point that starts inside keeps d - offset > 0 (and is pushed out); RigidCorner: plus its radius
	double m_radius = 0;                 ///< RigidCorner: radius of a round corner (a sphere's centre, a capsule's segment end)
	double m_dhat = 0;                   ///< barrier activation distance (m)
	double m_kappa = 0;                  ///< barrier stiffness (N/m)
	double m_friction = 0;               ///< Coulomb coefficient

	// Evaluated at the current iterate (btFemEvaluatePrimitive).
	double m_d = 0;                      ///< distance the barrier keeps > 0 (m)
	Eigen::Vector3d m_normal = Eigen::Vector3d::UnitZ(); ///< unit, dd/d(vertex)
	Eigen::Vector3d m_rigidPoint = Eigen::Vector3d::Zero(); ///< closest point on the rigid object (reaction)
	int m_numTerms = 0;
	std::array<btFemContactTerm, 4> m_terms;
	btFemRigidTerm m_rigidTerm;          ///< the rigid side, when it moves with the solve (m_unknown >= 0)

	// Lagged friction (frozen within one Newton iteration).
	double m_lambda = 0;                 ///< normal force magnitude kappa |b'(d)| (N)
	Eigen::Vector3d m_frictionNormal = Eigen::Vector3d::UnitZ(); ///< normal the tangent plane is taken from
};

/// Positions of the iterate plus alpha * displacement (per stage body; an empty vector: no motion).
struct btFemIterateView
{
	const std::vector<btFemStepBody>* m_bodies = nullptr;
	const std::vector<Eigen::VectorXd>* m_displacement = nullptr;
	double m_alpha = 0;
	/// Position of a node at this iterate (inline: the CCD and barrier evaluations call it per vertex).
	Eigen::Vector3d node(int body, int node) const
	{
		const btFemStepBody& b = (*m_bodies)[size_t(body)];
		Eigen::Vector3d x = b.m_x.segment<3>(3 * node);
		if (m_alpha != 0 && m_displacement && (*m_displacement)[size_t(body)].size()) x += m_alpha * (*m_displacement)[size_t(body)].segment<3>(3 * node);
		return x;
	}
};

/// T moved by d: its origin (a btRigidBody's centre of mass) by d.head(3), its rotation by the
/// rotation vector d.tail(3) about that origin.
btTransform btFemDisplaceRigid(const btTransform& T, const Eigen::Matrix<double, 6, 1>& d);
/// Rotation vector (axis times angle, the short way round) of `to * from^-1`, in double: Bullet's
/// float getAngle() (2 acos w) is quantised to ~7e-4 rad near zero, 0.04 rad/s over a 1/60 s step.
Eigen::Vector3d btFemRotationVector(const btQuaternion& to, const btQuaternion& from);
/// A rigid object's pose at the view: its current pose, moved by alpha times its displacement
/// when it is an unknown of the solve.
btTransform btFemRigidFrame(const btFemStepContext& ctx, const btFemIterateView& at, int rigid);

/// Distance, normal and terms of `p` at the view's positions; false if it has none (degenerate).
bool btFemEvaluatePrimitive(const btFemStepContext& ctx, const btFemIterateView& at, btFemContactPrimitive& p);

/// A step length alpha in [0, 1] along the view's displacement that the primitive survives: its
/// distance stays above `keep` times its current value at alpha, and it never reaches zero before
/// (convex shapes: the tangent line of the convex signed distance; point-triangle: additive CCD,
/// then 0.8 of the exact crossing time of the coplanarity cubic when that allows more).
double btFemPrimitiveStepBound(const btFemStepContext& ctx, const btFemIterateView& from, const btFemContactPrimitive& p, double keep);

/// Relative velocity of the contact point (vertex minus face / rigid), at end velocities v0 + dv.
Eigen::Vector3d btFemPrimitiveRelativeVelocity(const btFemStepContext& ctx, const btFemContactPrimitive& p);

#endif
