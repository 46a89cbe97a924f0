#pragma once
/// Orientations and their conversions: Euler angles in the six Tait-Bryan orders, axis-angle,
/// unit quaternions and rotation matrices, composition, the swing-twist decomposition, the
/// shortest arc between two directions and slerp. Conversions are in double (glm::dquat,
/// glm::dmat3, glm::dvec3) so that round trips hold to 1e-9; the float forms are the ones the
/// hot paths (tracks, IK) use. Conventions, once for the whole file:
///  - right-handed rotations acting on column vectors: R v; a positive angle about +Z takes +X
///    toward +Y;
///  - GLM quaternions are stored (x, y, z, w) but constructed glm::quat(w, x, y, z); a unit
///    quaternion q rotates v as q v q*; q and -q are the same rotation, and the conversions
///    from a matrix, the shortest arc and the swing-twist parts return the one with w >= 0;
///  - composition: a * b (and compose(a, b)) applies b first, then a, like the matrices A B.

#include <cmath>
#include <cstdint>
#include <glm/ext/quaternion_double.hpp>
#include <glm/ext/quaternion_float.hpp>
#include <glm/ext/quaternion_geometric.hpp>
#include <glm/gtc/quaternion.hpp>
#include <glm/mat3x3.hpp>
#include <glm/vec3.hpp>
#include <optional>
#include <string_view>

namespace sylva::animate {

/// The order of three Euler angles. XYZ means R = Rx(a0) * Ry(a1) * Rz(a2): angle k of the
/// triple is about the order's k-th letter, and the rightmost rotation acts first on a vector
/// (intrinsic X, then the new Y, then the newer Z; or extrinsic Z, Y, X). BVH channel lists read
/// the same way: "Zrotation Xrotation Yrotation" is ZXY with the angles in the listed order.
enum class EulerOrder : uint8_t { XYZ, XZY, YXZ, YZX, ZXY, ZYX };

/// The order named by three letters, "XYZ" .. "ZYX" (case-insensitive); none for anything else.
std::optional<EulerOrder> parseEulerOrder(std::string_view text);

/// The three letters of an order ("XYZ").
std::string_view eulerOrderName(EulerOrder order);

/// The rotation of Euler angles (radians, in the order's letter order) as a matrix.
glm::dmat3 eulerToMatrix(glm::dvec3 angles, EulerOrder order);

/// The Euler angles of a rotation matrix: the middle angle in [-pi/2, pi/2], the outer ones in
/// (-pi, pi]. At gimbal lock (|cos(middle)| < 1e-12, the first and last axes aligned) only their
/// sum or difference is defined: the last angle is then 0 and the first carries the rotation.
/// eulerToMatrix of the result reproduces the matrix at every angle, lock included.
glm::dvec3 matrixToEuler(const glm::dmat3& m, EulerOrder order);

/// The rotation of Euler angles as a unit quaternion (the product of the three axis turns).
glm::dquat eulerToQuat(glm::dvec3 angles, EulerOrder order);

/// The Euler angles of a unit quaternion (as matrixToEuler of its matrix).
glm::dvec3 quatToEuler(const glm::dquat& q, EulerOrder order);

/// An axis (unit vector) and an angle (radians, right-handed about the axis).
struct AxisAngle {
    glm::dvec3 axis{1, 0, 0};  ///< unit length
    double angle = 0;          ///< radians; from the conversions below, in [0, pi]
};

/// The matrix of a rotation by `angle` about the unit vector `axis` (Rodrigues):
///   R = P + (I - P) cos a - Q sin a,  P = axis axisᵀ,  Q v = v × axis,
/// i.e. Q = -[axis]x, the transpose of the cross-product matrix [axis]x v = axis × v. With this
/// sign a positive angle turns counterclockwise seen from the tip of the axis (the right-hand
/// rule): +X by +90 degrees about +Z gives +Y. (Written with Q = [axis]x the formula needs
/// "+ Q sin a"; with "- [axis]x sin a" it would turn the other way.)
glm::dmat3 axisAngleToMatrix(glm::dvec3 axis, double angle);

/// The axis and angle of a rotation matrix, angle in [0, pi]. Through the quaternion, so that
/// angles near pi (trace near -1, where the skew part vanishes) keep their axis. At angle 0 the
/// axis is +X.
AxisAngle matrixToAxisAngle(const glm::dmat3& m);

/// The unit quaternion (cos(a/2), sin(a/2) axis); `axis` must be a unit vector.
glm::dquat axisAngleToQuat(glm::dvec3 axis, double angle);

/// The axis and angle of a unit quaternion, angle = 2 atan2(|v|, |w|) in [0, pi] (atan2
/// rather than acos(w), which loses half the digits near 0 and pi). At angle 0 the axis is +X.
AxisAngle quatToAxisAngle(const glm::dquat& q);

/// The rotation matrix of a unit quaternion (GLM's mat3_cast).
glm::dmat3 quatToMatrix(const glm::dquat& q);
/// The rotation matrix of a unit quaternion (GLM's mat3_cast).
glm::mat3 quatToMatrix(const glm::quat& q);

/// The unit quaternion (w >= 0) of a rotation matrix, by the branch on the largest of
/// w², x², y², z² (Shepperd 1978), accurate at every angle; the trace formula alone divides by
/// ~0 when the trace nears -1 (angles near pi).
glm::dquat matrixToQuat(const glm::dmat3& m);
/// The unit quaternion (w >= 0) of a rotation matrix (as above, in float).
glm::quat matrixToQuat(const glm::mat3& m);

/// a after b: the rotation that applies b, then a (the quaternion product a b, renormalised).
glm::dquat compose(const glm::dquat& a, const glm::dquat& b);
/// a after b, in float.
glm::quat compose(const glm::quat& a, const glm::quat& b);

/// The rotation angle between two unit quaternions (radians, in [0, pi]): the angle of
/// a* b, the shortest way (q and -q are one rotation). Accurate near 0 and near pi.
double angleBetween(const glm::dquat& a, const glm::dquat& b);
/// The rotation angle between two unit quaternions, in float.
float angleBetween(const glm::quat& a, const glm::quat& b);

/// A slerp with its arc precomputed, for evaluating one arc at many u (the tracks' segments):
///   slerp(a, b; u) = (sin((1 - u) phi) a + sin(u phi) b) / sin(phi)   (Shoemake 1985)
///                  = cos(u phi) a + sin(u phi) e,   e = (b - cos(phi) a) / sin(phi),
/// the second form (e the unit quaternion orthogonal to a in the plane of a and b) costing one
/// sine-cosine pair a point. b is taken on a's hemisphere (the shorter arc); with d = a·b and
/// the orthogonal part r = b - d a, |r| = sin(phi), so phi = atan2(|r|, d) (every digit for close
/// keys, unlike acos(d)) and e = r / |r|. For close keys e carries an error of ~1e-7 / phi along
/// a, which sin(u phi) scales back to ~1e-7: no lerp fallback is needed; equal keys give e = 0.
struct SlerpArc {
    glm::quat a{1, 0, 0, 0};  ///< start (u = 0)
    glm::quat e{0, 0, 0, 0};  ///< unit, orthogonal to a, toward b (0 when a = b)
    float angle = 0;          ///< phi, in [0, pi/2]

    /// The arc from a to b, the shorter way (inline: the spline's last slerp is in a hot loop).
    static SlerpArc between(const glm::quat& a, const glm::quat& b) {
        SlerpArc arc;
        arc.a = a;
        const float d = glm::dot(a, b);
        const glm::quat end = d < 0 ? -b : b;
        const glm::quat r = end - a * std::abs(d);  // |r| = sin(phi)
        const float s = glm::length(r);
        if (s > 0) {
            arc.angle = std::atan2(s, std::abs(d));
            arc.e = r * (1 / s);
        }
        return arc;
    }
    /// The point at u of the arc (u = 1: b to rounding).
    glm::quat at(float u) const {
        const float x = u * angle;
        return a * std::cos(x) + e * std::sin(x);
    }
};

/// Spherical linear interpolation along the shorter arc: at u = 0 a, at u = 1 b (or -b), at
/// constant angular velocity in u. u outside [0, 1] extrapolates along the same great circle.
/// GLM's slerp also takes the shorter arc; this one is SlerpArc's formula, shared with the
/// tracks (which precompute one arc per segment), with the angle from atan2 rather than acos.
glm::quat slerpShortest(const glm::quat& a, const glm::quat& b, float u);
/// Spherical linear interpolation along the shorter arc, in double.
glm::dquat slerpShortest(const glm::dquat& a, const glm::dquat& b, double u);

/// The quaternion logarithm of a unit quaternion: the pure vector (angle/2) axis, with w >= 0
/// chosen first (so |log| <= pi/2).
glm::dvec3 quatLog(const glm::dquat& q);
/// The unit quaternion exp(v) = (cos |v|, sin |v| v/|v|), the inverse of quatLog.
glm::dquat quatExp(glm::dvec3 v);
/// quatLog in float.
glm::vec3 quatLog(const glm::quat& q);
/// quatExp in float.
glm::quat quatExp(glm::vec3 v);

/// The swing-twist decomposition of q about `axis` (any nonzero length; normalised here):
/// q = swing * twist, twist a rotation about `axis` and swing a rotation about an axis
/// perpendicular to `axis` (so swing moves `axis` where q moves it, by the shortest arc). The
/// twist is the normalised projection of q onto the plane (1, axis) (Dobrowolski 2015); when
/// that projection vanishes (q a half turn about a perpendicular axis) the twist is the
/// identity. Both come back with w >= 0, the twist angle in [-pi, pi].
void swingTwist(glm::quat q, glm::vec3 axis, glm::quat& swing, glm::quat& twist);
/// The swing-twist decomposition in double.
void swingTwist(const glm::dquat& q, glm::dvec3 axis, glm::dquat& swing, glm::dquat& twist);

/// The shortest-arc rotation taking direction `from` to direction `to` (any nonzero lengths):
/// the rotation about from × to by the angle between them. For opposite directions, where that
/// axis is undefined, a half turn about an axis perpendicular to `from`; near them the result
/// is built as (small turn from -from to to) * (half turn), which stays accurate. w >= 0. Zero
/// vectors give the identity.
glm::quat rotationBetween(glm::vec3 from, glm::vec3 to);
/// The shortest-arc rotation in double.
glm::dquat rotationBetween(glm::dvec3 from, glm::dvec3 to);

}  // namespace sylva::animate
