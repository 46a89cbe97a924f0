#include "animate/rotation.h"

#include <cmath>
#include <glm/geometric.hpp>
#include <glm/gtc/quaternion.hpp>

namespace sylva::animate {
namespace {

// The axes of an order, first letter first, and whether the order is an even permutation of
// XYZ (XYZ, YZX, ZXY) or an odd one (XZY, YXZ, ZYX).
struct OrderAxes {
    int axis[3];
    bool even;
};

OrderAxes axesOf(EulerOrder order) {
    switch (order) {
        case EulerOrder::XYZ:
            return {{0, 1, 2}, true};
        case EulerOrder::XZY:
            return {{0, 2, 1}, false};
        case EulerOrder::YXZ:
            return {{1, 0, 2}, false};
        case EulerOrder::YZX:
            return {{1, 2, 0}, true};
        case EulerOrder::ZXY:
            return {{2, 0, 1}, true};
        case EulerOrder::ZYX:
            return {{2, 1, 0}, false};
    }
    return {{0, 1, 2}, true};
}

// The rotation by `angle` about coordinate axis `axis` (0 = X). GLM matrices are indexed
// m[column][row].
glm::dmat3 axisRotation(int axis, double angle) {
    const double c = std::cos(angle), s = std::sin(angle);
    const int i = (axis + 1) % 3, j = (axis + 2) % 3;  // the plane turned: i toward j
    glm::dmat3 m(1.0);
    m[i][i] = c;
    m[j][j] = c;
    m[i][j] = s;   // row j, column i: e_i -> c e_i + s e_j
    m[j][i] = -s;  // row i, column j: e_j -> -s e_i + c e_j
    return m;
}

glm::dvec3 unitAxis(int axis) {
    glm::dvec3 e(0.0);
    e[axis] = 1;
    return e;
}

// Any unit vector perpendicular to the unit vector v: v crossed with the coordinate axis least
// aligned with it.
glm::dvec3 perpendicular(glm::dvec3 v) {
    const glm::dvec3 a = glm::abs(v);
    const glm::dvec3 e = a.x <= a.y && a.x <= a.z ? glm::dvec3(1, 0, 0)
                         : a.y <= a.z             ? glm::dvec3(0, 1, 0)
                                                  : glm::dvec3(0, 0, 1);
    return glm::normalize(glm::cross(v, e));
}

template <class Q>
Q positiveW(Q q) {
    return q.w < 0 ? -q : q;
}

template <class Q, class T>
Q slerpImpl(const Q& a, Q b, T u, T nearlyEqual) {
    if (glm::dot(a, b) < 0) b = -b;
    // The arc angle between a and b on the unit sphere of R^4: |a - b| = 2 sin(phi/2),
    // |a + b| = 2 cos(phi/2); exact to rounding for close keys, unlike acos(dot).
    const T phi = 2 * std::atan2(glm::length(a - b), glm::length(a + b));
    if (phi < nearlyEqual) return glm::normalize(a * (1 - u) + b * u);
    const T inv = 1 / std::sin(phi);
    return a * (std::sin((1 - u) * phi) * inv) + b * (std::sin(u * phi) * inv);
}

template <class Q, class V>
void swingTwistImpl(Q q, V axis, Q& swing, Q& twist, typename V::value_type tiny) {
    using T = typename V::value_type;
    const T axisLength = glm::length(axis);
    if (!(axisLength > 0)) {
        swing = q;
        twist = Q(1, 0, 0, 0);
        return;
    }
    const V n = axis / axisLength;
    q = positiveW(q);
    // Projection of q onto the quaternions (w, s n): the rotations about n (Dobrowolski 2015,
    // "Swing-twist decomposition in Clifford algebra").
    const T p = glm::dot(V(q.x, q.y, q.z), n);
    const T len = std::sqrt(q.w * q.w + p * p);
    if (len < tiny) {
        twist = Q(1, 0, 0, 0);
    } else {
        twist = Q(q.w / len, n * (p / len));
    }
    swing = q * glm::conjugate(twist);
}

}  // namespace

std::optional<EulerOrder> parseEulerOrder(std::string_view text) {
    if (text.size() != 3) return std::nullopt;
    char up[3];
    for (int k = 0; k < 3; ++k) {
        const char c = text[k];
        up[k] = c >= 'a' && c <= 'z' ? static_cast<char>(c - 'a' + 'A') : c;
    }
    const std::string_view s(up, 3);
    if (s == "XYZ") return EulerOrder::XYZ;
    if (s == "XZY") return EulerOrder::XZY;
    if (s == "YXZ") return EulerOrder::YXZ;
    if (s == "YZX") return EulerOrder::YZX;
    if (s == "ZXY") return EulerOrder::ZXY;
    if (s == "ZYX") return EulerOrder::ZYX;
    return std::nullopt;
}

std::string_view eulerOrderName(EulerOrder order) {
    switch (order) {
        case EulerOrder::XYZ:
            return "XYZ";
        case EulerOrder::XZY:
            return "XZY";
        case EulerOrder::YXZ:
            return "YXZ";
        case EulerOrder::YZX:
            return "YZX";
        case EulerOrder::ZXY:
            return "ZXY";
        case EulerOrder::ZYX:
            return "ZYX";
    }
    return "XYZ";
}

glm::dmat3 eulerToMatrix(glm::dvec3 angles, EulerOrder order) {
    const OrderAxes o = axesOf(order);
    return axisRotation(o.axis[0], angles[0]) * axisRotation(o.axis[1], angles[1]) *
           axisRotation(o.axis[2], angles[2]);
}

glm::dvec3 matrixToEuler(const glm::dmat3& m, EulerOrder order) {
    // Relabel the axes so that the order reads XYZ: N[r][c] = M[p[r]][p[c]] (row, column) is
    // P M Pᵀ for the permutation P taking axis p[r] to axis r. P is a rotation for an even
    // order, and then N = Rx(a) Ry(b) Rz(c); for an odd one it is a reflection, which reverses
    // every angle: N = Rx(-a) Ry(-b) Rz(-c).
    const OrderAxes o = axesOf(order);
    double n[3][3];  // n[row][column]
    for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c) n[r][c] = m[o.axis[c]][o.axis[r]];
    // Rx(a) Ry(b) Rz(c) = | cb cc              -cb sc              sb     |
    //                     | ca sc + sa sb cc   ca cc - sa sb sc   -sa cb  |
    //                     | sa sc - ca sb cc   sa cc + ca sb sc    ca cb  |
    const double cb = std::hypot(n[0][0], n[0][1]);
    const double b = std::atan2(n[0][2], cb);
    double a, c;
    if (cb < 1e-12) {
        // Gimbal lock: with c = 0 the matrix is Rx(a) Ry(b), whose middle row is (0, ca, -sa cb)
        // and last row (.., sa, ..).
        a = std::atan2(n[2][1], n[1][1]);
        c = 0;
    } else {
        a = std::atan2(-n[1][2], n[2][2]);
        // c from Rx(-a) N = Ry(b) Rz(c), whose middle row is (sc, cc, 0): computed from the a just
        // found rather than from the first row, so that the three angles reproduce N even when
        // a is poorly determined (near the lock).
        const double ca = std::cos(a), sa = std::sin(a);
        c = std::atan2(ca * n[1][0] + sa * n[2][0], ca * n[1][1] + sa * n[2][1]);
    }
    const glm::dvec3 angles(a, b, c);
    return o.even ? angles : -angles;
}

glm::dquat eulerToQuat(glm::dvec3 angles, EulerOrder order) {
    const OrderAxes o = axesOf(order);
    return glm::angleAxis(angles[0], unitAxis(o.axis[0])) *
           glm::angleAxis(angles[1], unitAxis(o.axis[1])) *
           glm::angleAxis(angles[2], unitAxis(o.axis[2]));
}

glm::dvec3 quatToEuler(const glm::dquat& q, EulerOrder order) {
    return matrixToEuler(quatToMatrix(q), order);
}

glm::dmat3 axisAngleToMatrix(glm::dvec3 axis, double angle) {
    const double c = std::cos(angle), s = std::sin(angle);
    // R = P + (I - P) cos a - Q sin a with P = axis axisᵀ and Q v = v × axis; row r, column k
    // stored at m[k][r].
    const double q[3][3] = {{0, axis.z, -axis.y}, {-axis.z, 0, axis.x}, {axis.y, -axis.x, 0}};
    glm::dmat3 m;
    for (int r = 0; r < 3; ++r)
        for (int k = 0; k < 3; ++k) {
            const double p = axis[r] * axis[k];
            m[k][r] = p + ((r == k ? 1.0 : 0.0) - p) * c - q[r][k] * s;
        }
    return m;
}

AxisAngle matrixToAxisAngle(const glm::dmat3& m) { return quatToAxisAngle(matrixToQuat(m)); }

glm::dquat axisAngleToQuat(glm::dvec3 axis, double angle) { return glm::angleAxis(angle, axis); }

AxisAngle quatToAxisAngle(const glm::dquat& q) {
    const glm::dquat p = positiveW(q);
    const glm::dvec3 v(p.x, p.y, p.z);
    const double s = glm::length(v);
    if (!(s > 0)) return {{1, 0, 0}, 0};
    return {v / s, 2 * std::atan2(s, p.w)};
}

glm::dmat3 quatToMatrix(const glm::dquat& q) { return glm::mat3_cast(q); }
glm::mat3 quatToMatrix(const glm::quat& q) { return glm::mat3_cast(q); }

// GLM 0.9.9's quat_cast already branches on the largest of 4w²-1, 4x²-1, 4y²-1, 4z²-1
// (Shepperd's method), so it is used as is; the sign is fixed to w >= 0 and the result
// renormalised (a matrix that is orthonormal only to rounding gives a quaternion that is unit
// only to rounding).
glm::dquat matrixToQuat(const glm::dmat3& m) {
    return positiveW(glm::normalize(glm::quat_cast(m)));
}
glm::quat matrixToQuat(const glm::mat3& m) { return positiveW(glm::normalize(glm::quat_cast(m))); }

glm::dquat compose(const glm::dquat& a, const glm::dquat& b) { return glm::normalize(a * b); }
glm::quat compose(const glm::quat& a, const glm::quat& b) { return glm::normalize(a * b); }

double angleBetween(const glm::dquat& a, const glm::dquat& b) {
    const glm::dquat d = glm::conjugate(a) * b;
    return 2 * std::atan2(glm::length(glm::dvec3(d.x, d.y, d.z)), std::abs(d.w));
}
float angleBetween(const glm::quat& a, const glm::quat& b) {
    const glm::quat d = glm::conjugate(a) * b;
    return 2 * std::atan2(glm::length(glm::vec3(d.x, d.y, d.z)), std::abs(d.w));
}

glm::quat slerpShortest(const glm::quat& a, const glm::quat& b, float u) {
    return SlerpArc::between(a, b).at(u);
}
glm::dquat slerpShortest(const glm::dquat& a, const glm::dquat& b, double u) {
    return slerpImpl(a, b, u, 1e-12);
}

glm::dvec3 quatLog(const glm::dquat& q) {
    const glm::dquat p = positiveW(q);
    const glm::dvec3 v(p.x, p.y, p.z);
    const double s = glm::length(v);
    if (!(s > 0)) return glm::dvec3(0.0);
    return v * (std::atan2(s, p.w) / s);
}
glm::dquat quatExp(glm::dvec3 v) {
    const double a = glm::length(v);
    if (!(a > 0)) return glm::dquat(1, 0, 0, 0);
    return glm::dquat(std::cos(a), v * (std::sin(a) / a));
}
glm::vec3 quatLog(const glm::quat& q) {
    const glm::quat p = positiveW(q);
    const glm::vec3 v(p.x, p.y, p.z);
    const float s = glm::length(v);
    if (!(s > 0)) return glm::vec3(0.0f);
    return v * (std::atan2(s, p.w) / s);
}
glm::quat quatExp(glm::vec3 v) {
    const float a = glm::length(v);
    if (!(a > 0)) return glm::quat(1, 0, 0, 0);
    return glm::quat(std::cos(a), v * (std::sin(a) / a));
}

void swingTwist(glm::quat q, glm::vec3 axis, glm::quat& swing, glm::quat& twist) {
    swingTwistImpl(q, axis, swing, twist, 1e-9f);
}
void swingTwist(const glm::dquat& q, glm::dvec3 axis, glm::dquat& swing, glm::dquat& twist) {
    swingTwistImpl(q, axis, swing, twist, 1e-15);
}

glm::dquat rotationBetween(glm::dvec3 from, glm::dvec3 to) {
    const double lf = glm::length(from), lt = glm::length(to);
    if (!(lf > 0) || !(lt > 0)) return glm::dquat(1, 0, 0, 0);
    const glm::dvec3 f = from / lf, t = to / lt;
    const double d = glm::dot(f, t);
    if (d >= -0.5) {
        // (1 + cos, sin axis) = 2 cos(h) (cos h, sin h axis) for the half angle h: well
        // conditioned while the angle is at most 120 degrees.
        return positiveW(glm::normalize(glm::dquat(1 + d, glm::cross(f, t))));
    }
    // Near opposite, f × t is small and its direction inaccurate. A half turn H about a unit n
    // exactly perpendicular to f takes f to -f exactly; the small turn from -f to t is well
    // conditioned; their product takes f to t. With n along f × t (the turn's axis, when
    // defined) it is the shortest arc: pi about n, then (pi - angle) back about n.
    glm::dvec3 n = glm::cross(f, t);
    n -= glm::dot(n, f) * f;
    const double ln = glm::length(n);
    n = ln > 1e-300 ? n / ln : perpendicular(f);
    const glm::dquat half(0, n);
    const glm::dvec3 g = -f;
    const glm::dquat small = glm::normalize(glm::dquat(1 + glm::dot(g, t), glm::cross(g, t)));
    return positiveW(glm::normalize(small * half));
}

glm::quat rotationBetween(glm::vec3 from, glm::vec3 to) {
    return glm::quat(rotationBetween(glm::dvec3(from), glm::dvec3(to)));
}

}  // namespace sylva::animate
