// Orientation conversions (animate/rotation.h), each against an independent derivation:
//  - axis-angle against the right-hand rule (+X by +90 degrees about +Z is +Y) and against the
//    vector form of Rodrigues' formula v cos a + (k × v) sin a + k (k·v)(1 - cos a);
//  - Euler angles in all six orders against elementary matrices written out in this file and
//    multiplied in the order's sequence, and against the closed form of Rx Ry Rz;
//  - round trips in double over random rotations (fixed seed 8) and on the edge cases
//    (angles near 0 and 180 degrees, trace -1, gimbal lock): 1e-9;
//  - quaternions from matrices against (cos a/2, sin a/2 k) for known axes and angles;
//  - composition, swing-twist, shortest arc and slerp (float: 1e-6; unit length and equal
//    angles for equal steps of u to 1e-6).

#include "animate/rotation.h"

#include <gtest/gtest.h>

#include <cmath>
#include <glm/geometric.hpp>
#include <random>
#include <vector>

namespace sylva::animate {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kTol = 1e-9;

const EulerOrder kOrders[] = {EulerOrder::XYZ, EulerOrder::XZY, EulerOrder::YXZ,
                              EulerOrder::YZX, EulerOrder::ZXY, EulerOrder::ZYX};

// A matrix from its rows (GLM stores columns).
glm::dmat3 rows(glm::dvec3 r0, glm::dvec3 r1, glm::dvec3 r2) {
    glm::dmat3 m;
    for (int c = 0; c < 3; ++c) {
        m[c][0] = r0[c];
        m[c][1] = r1[c];
        m[c][2] = r2[c];
    }
    return m;
}

// The right-handed elementary rotations, written out.
glm::dmat3 rx(double a) {
    return rows({1, 0, 0}, {0, std::cos(a), -std::sin(a)}, {0, std::sin(a), std::cos(a)});
}
glm::dmat3 ry(double a) {
    return rows({std::cos(a), 0, std::sin(a)}, {0, 1, 0}, {-std::sin(a), 0, std::cos(a)});
}
glm::dmat3 rz(double a) {
    return rows({std::cos(a), -std::sin(a), 0}, {std::sin(a), std::cos(a), 0}, {0, 0, 1});
}
glm::dmat3 elementary(char axis, double a) {
    return axis == 'X' ? rx(a) : axis == 'Y' ? ry(a) : rz(a);
}

double maxDiff(const glm::dmat3& a, const glm::dmat3& b) {
    double d = 0;
    for (int c = 0; c < 3; ++c)
        for (int r = 0; r < 3; ++r) d = std::max(d, std::abs(a[c][r] - b[c][r]));
    return d;
}

// |a - b| up to the sign of the quaternion (q and -q are one rotation).
double quatDiff(const glm::dquat& a, const glm::dquat& b) {
    const double plus = glm::length(glm::dvec4(a.x - b.x, a.y - b.y, a.z - b.z, a.w - b.w));
    const double minus = glm::length(glm::dvec4(a.x + b.x, a.y + b.y, a.z + b.z, a.w + b.w));
    return std::min(plus, minus);
}

glm::dvec3 rotateRodrigues(glm::dvec3 k, double a, glm::dvec3 v) {
    return v * std::cos(a) + glm::cross(k, v) * std::sin(a) +
           k * glm::dot(k, v) * (1 - std::cos(a));
}

glm::dquat randomQuat(std::mt19937_64& rng) {
    std::normal_distribution<double> g;
    glm::dquat q(g(rng), g(rng), g(rng), g(rng));
    return glm::normalize(q);
}

glm::dvec3 randomUnit(std::mt19937_64& rng) {
    std::normal_distribution<double> g;
    return glm::normalize(glm::dvec3(g(rng), g(rng), g(rng)));
}

TEST(RotationAxisAngle, RightHandRule) {
    // +X by +90 degrees about +Z is +Y; +Y about +X is +Z; +Z about +Y is +X.
    const glm::dmat3 z = axisAngleToMatrix({0, 0, 1}, kPi / 2);
    const glm::dvec3 y = z * glm::dvec3(1, 0, 0);
    EXPECT_NEAR(y.x, 0, 1e-15);
    EXPECT_NEAR(y.y, 1, 1e-15);
    EXPECT_NEAR(y.z, 0, 1e-15);
    const glm::dvec3 zz = axisAngleToMatrix({1, 0, 0}, kPi / 2) * glm::dvec3(0, 1, 0);
    EXPECT_NEAR(zz.z, 1, 1e-15);
    const glm::dvec3 xx = axisAngleToMatrix({0, 1, 0}, kPi / 2) * glm::dvec3(0, 0, 1);
    EXPECT_NEAR(xx.x, 1, 1e-15);
    // The quaternion form agrees.
    const glm::dvec3 yq = axisAngleToQuat({0, 0, 1}, kPi / 2) * glm::dvec3(1, 0, 0);
    EXPECT_NEAR(yq.y, 1, 1e-15);
    EXPECT_NEAR(yq.x, 0, 1e-15);
}

TEST(RotationAxisAngle, MatrixEqualsRodriguesVectorForm) {
    std::mt19937_64 rng(8);
    std::uniform_real_distribution<double> angle(-kPi, kPi);
    for (int n = 0; n < 200; ++n) {
        const glm::dvec3 k = randomUnit(rng);
        const double a = angle(rng);
        const glm::dmat3 m = axisAngleToMatrix(k, a);
        for (int e = 0; e < 3; ++e) {
            glm::dvec3 v(0.0);
            v[e] = 1;
            const glm::dvec3 expected = rotateRodrigues(k, a, v);
            EXPECT_LT(glm::length(m * v - expected), 1e-14);
        }
        EXPECT_LT(maxDiff(m, quatToMatrix(axisAngleToQuat(k, a))), 1e-14);
    }
}

TEST(RotationAxisAngle, RoundTripsRandomAndEdgeAngles) {
    std::mt19937_64 rng(8);
    std::uniform_real_distribution<double> angle(0, kPi);
    std::vector<double> angles;
    for (int n = 0; n < 300; ++n) angles.push_back(angle(rng));
    // Near 0 and near 180 degrees.
    for (double e : {1e-12, 1e-9, 1e-6, 1e-3}) {
        angles.push_back(e);
        angles.push_back(kPi - e);
    }
    for (double a : angles) {
        const glm::dvec3 k = randomUnit(rng);
        const AxisAngle fromQuat = quatToAxisAngle(axisAngleToQuat(k, a));
        EXPECT_NEAR(fromQuat.angle, a, kTol);
        EXPECT_LT(glm::length(fromQuat.axis - k), kTol) << "angle " << a;
        const AxisAngle fromMatrix = matrixToAxisAngle(axisAngleToMatrix(k, a));
        EXPECT_NEAR(fromMatrix.angle, a, kTol);
        // A matrix holds the axis to ~1e-16 / sin(a): near 0 the axis is that poorly
        // determined, so it is compared through the rotation it makes (a k).
        EXPECT_LT(glm::length(fromMatrix.axis * fromMatrix.angle - k * a), kTol) << "angle " << a;
    }
    // Exactly 180 degrees: the axis is defined up to sign.
    const glm::dvec3 k = glm::normalize(glm::dvec3(1, 2, -2));
    const AxisAngle half = matrixToAxisAngle(axisAngleToMatrix(k, kPi));
    EXPECT_NEAR(half.angle, kPi, kTol);
    EXPECT_NEAR(std::abs(glm::dot(half.axis, k)), 1, kTol);
    // The identity: angle 0 and the documented +X axis.
    const AxisAngle zero = matrixToAxisAngle(glm::dmat3(1.0));
    EXPECT_EQ(zero.angle, 0);
    EXPECT_EQ(zero.axis, glm::dvec3(1, 0, 0));
}

TEST(RotationEuler, ParseAndName) {
    EXPECT_EQ(parseEulerOrder("ZXY"), EulerOrder::ZXY);
    EXPECT_EQ(parseEulerOrder("zxy"), EulerOrder::ZXY);
    EXPECT_EQ(parseEulerOrder("XYZ"), EulerOrder::XYZ);
    EXPECT_EQ(parseEulerOrder("yzx"), EulerOrder::YZX);
    EXPECT_FALSE(parseEulerOrder("XXY"));
    EXPECT_FALSE(parseEulerOrder("XY"));
    EXPECT_FALSE(parseEulerOrder("XYZW"));
    EXPECT_FALSE(parseEulerOrder(""));
    for (EulerOrder o : kOrders) EXPECT_EQ(parseEulerOrder(eulerOrderName(o)), o);
}

TEST(RotationEuler, OrdersMatchHandMultipliedMatrices) {
    const glm::dvec3 angles(0.3, -1.1, 2.4);
    for (EulerOrder o : kOrders) {
        const std::string_view name = eulerOrderName(o);
        const glm::dmat3 expected = elementary(name[0], angles[0]) *
                                    elementary(name[1], angles[1]) * elementary(name[2], angles[2]);
        EXPECT_LT(maxDiff(eulerToMatrix(angles, o), expected), 1e-15) << name;
        EXPECT_LT(maxDiff(quatToMatrix(eulerToQuat(angles, o)), expected), 1e-15) << name;
    }
    // The closed form of XYZ, multiplied out by hand.
    const double a = angles[0], b = angles[1], c = angles[2];
    const double ca = std::cos(a), sa = std::sin(a), cb = std::cos(b), sb = std::sin(b),
                 cc = std::cos(c), sc = std::sin(c);
    const glm::dmat3 xyz =
        rows({cb * cc, -cb * sc, sb}, {ca * sc + sa * sb * cc, ca * cc - sa * sb * sc, -sa * cb},
             {sa * sc - ca * sb * cc, sa * cc + ca * sb * sc, ca * cb});
    EXPECT_LT(maxDiff(eulerToMatrix(angles, EulerOrder::XYZ), xyz), 1e-15);
    // ZXY, as a BVH channel list "Zrotation Xrotation Yrotation": Z of 90 degrees applied last,
    // so +X (untouched by the Y of 0 and the X turn) ends on +Y.
    const glm::dvec3 v = eulerToMatrix({kPi / 2, 0, 0}, EulerOrder::ZXY) * glm::dvec3(1, 0, 0);
    EXPECT_NEAR(v.y, 1, 1e-15);
}

TEST(RotationEuler, RoundTripsRandomAngles) {
    std::mt19937_64 rng(8);
    std::uniform_real_distribution<double> outer(-kPi + 1e-6, kPi);
    std::uniform_real_distribution<double> middle(-kPi / 2 + 1e-6, kPi / 2 - 1e-6);
    for (EulerOrder o : kOrders) {
        for (int n = 0; n < 300; ++n) {
            const glm::dvec3 angles(outer(rng), middle(rng), outer(rng));
            const glm::dvec3 back = matrixToEuler(eulerToMatrix(angles, o), o);
            EXPECT_LT(glm::length(back - angles), kTol) << eulerOrderName(o);
            const glm::dvec3 viaQuat = quatToEuler(eulerToQuat(angles, o), o);
            EXPECT_LT(glm::length(viaQuat - angles), kTol) << eulerOrderName(o);
        }
        // And from random rotations: angles back to the same matrix.
        for (int n = 0; n < 300; ++n) {
            const glm::dmat3 m = quatToMatrix(randomQuat(rng));
            const glm::dvec3 e = matrixToEuler(m, o);
            EXPECT_LE(std::abs(e[1]), kPi / 2);
            EXPECT_LT(maxDiff(eulerToMatrix(e, o), m), kTol);
        }
    }
}

TEST(RotationEuler, GimbalLock) {
    for (EulerOrder o : kOrders) {
        for (double b : {kPi / 2, -kPi / 2}) {
            // At lock and just off it (the middle angle within 1e-13 .. 1e-5 of +-90 degrees),
            // the angles found rebuild the matrix.
            for (double off : {0.0, 1e-13, 1e-10, 1e-8, 1e-5}) {
                const double middle = b > 0 ? b - off : b + off;
                const glm::dmat3 m = eulerToMatrix({0.7, middle, -0.4}, o);
                const glm::dvec3 e = matrixToEuler(m, o);
                EXPECT_TRUE(std::isfinite(e.x) && std::isfinite(e.y) && std::isfinite(e.z));
                EXPECT_LT(maxDiff(eulerToMatrix(e, o), m), kTol)
                    << eulerOrderName(o) << " middle " << middle;
            }
            // At exact lock the last angle is 0 and the middle is +-90 degrees.
            const glm::dvec3 e = matrixToEuler(eulerToMatrix({0.7, b, -0.4}, o), o);
            EXPECT_EQ(e.z, 0) << eulerOrderName(o);
            EXPECT_NEAR(e.y, b, 1e-7) << eulerOrderName(o);
        }
    }
    // XYZ at +90 degrees: Rx(a) Ry(90) Rz(c) = Rx(a + c) Ry(90); at -90: Rx(a - c) Ry(-90).
    EXPECT_NEAR(
        matrixToEuler(eulerToMatrix({0.7, kPi / 2, -0.4}, EulerOrder::XYZ), EulerOrder::XYZ).x, 0.3,
        kTol);
    EXPECT_NEAR(
        matrixToEuler(eulerToMatrix({0.7, -kPi / 2, -0.4}, EulerOrder::XYZ), EulerOrder::XYZ).x,
        1.1, kTol);
}

TEST(RotationQuaternion, FromMatrixMatchesHalfAngleForm) {
    // (cos a/2, sin a/2 k) for known axes and angles, including the half turns (trace -1),
    // which the trace formula alone cannot convert.
    const glm::dvec3 axes[] = {{1, 0, 0},
                               {0, 1, 0},
                               {0, 0, 1},
                               glm::normalize(glm::dvec3(1, 1, 0)),
                               glm::normalize(glm::dvec3(-1, 2, 3))};
    for (glm::dvec3 k : axes) {
        for (double a : {0.0, 1e-9, 0.5, 2.0, kPi - 1e-9, kPi - 1e-6, kPi}) {
            const glm::dmat3 m = axisAngleToMatrix(k, a);
            const glm::dquat expected(std::cos(a / 2), std::sin(a / 2) * k);
            const glm::dquat q = matrixToQuat(m);
            EXPECT_LT(quatDiff(q, expected), kTol) << "angle " << a;
            EXPECT_GE(q.w, 0);
            EXPECT_NEAR(glm::length(q), 1, 1e-15);
        }
    }
    // The trace of a half turn is -1 whatever the axis: 1 + 2 cos(pi).
    const glm::dmat3 half = axisAngleToMatrix(glm::normalize(glm::dvec3(1, 1, 0)), kPi);
    EXPECT_NEAR(half[0][0] + half[1][1] + half[2][2], -1, 1e-15);
}

TEST(RotationQuaternion, MatrixRoundTrips) {
    std::mt19937_64 rng(8);
    for (int n = 0; n < 1000; ++n) {
        const glm::dquat q = randomQuat(rng);
        EXPECT_LT(quatDiff(matrixToQuat(quatToMatrix(q)), q), kTol);
    }
    // Near the identity and near half turns about each axis (w near 0 with one of x, y, z
    // largest: every branch of the conversion).
    for (double e : {0.0, 1e-12, 1e-8, 1e-4}) {
        for (int axis = 0; axis < 3; ++axis) {
            glm::dvec3 v(e, 0.5 * e, -0.25 * e);
            v[axis] = 1;
            const glm::dquat nearHalf = glm::normalize(glm::dquat(e, v));
            EXPECT_LT(quatDiff(matrixToQuat(quatToMatrix(nearHalf)), nearHalf), kTol);
        }
        const glm::dquat nearIdentity = glm::normalize(glm::dquat(1, e, -e, 2 * e));
        EXPECT_LT(quatDiff(matrixToQuat(quatToMatrix(nearIdentity)), nearIdentity), kTol);
    }
    // Float: 1e-6.
    for (int n = 0; n < 200; ++n) {
        const glm::quat q(randomQuat(rng));
        const glm::quat back = matrixToQuat(quatToMatrix(q));
        EXPECT_LT(quatDiff(glm::dquat(back), glm::dquat(q)), 1e-6);
    }
}

TEST(RotationQuaternion, CompositionAppliesRightFirst) {
    // 90 degrees about Z, then 90 about X: +X -> +Y -> +Z.
    const glm::dquat z = axisAngleToQuat({0, 0, 1}, kPi / 2);
    const glm::dquat x = axisAngleToQuat({1, 0, 0}, kPi / 2);
    const glm::dvec3 v = compose(x, z) * glm::dvec3(1, 0, 0);
    EXPECT_LT(glm::length(v - glm::dvec3(0, 0, 1)), 1e-15);
    std::mt19937_64 rng(8);
    for (int n = 0; n < 200; ++n) {
        const glm::dquat a = randomQuat(rng), b = randomQuat(rng);
        EXPECT_LT(maxDiff(quatToMatrix(compose(a, b)), quatToMatrix(a) * quatToMatrix(b)), 1e-14);
    }
}

TEST(RotationQuaternion, LogExpRoundTrip) {
    std::mt19937_64 rng(8);
    for (int n = 0; n < 200; ++n) {
        const glm::dquat q = randomQuat(rng);
        EXPECT_LT(quatDiff(quatExp(quatLog(q)), q), kTol);
        // |log q| is half the rotation angle.
        EXPECT_NEAR(2 * glm::length(quatLog(q)), quatToAxisAngle(q).angle, kTol);
    }
    EXPECT_EQ(quatLog(glm::dquat(1, 0, 0, 0)), glm::dvec3(0.0));
}

TEST(RotationSwingTwist, RecoversBuiltParts) {
    // q = swing * twist with the twist about +Y and the swing about an axis in the XZ plane.
    const glm::quat twist = glm::angleAxis(0.7f, glm::vec3(0, 1, 0));
    const glm::quat swing = glm::angleAxis(0.4f, glm::normalize(glm::vec3(1, 0, 2)));
    glm::quat s, t;
    swingTwist(swing * twist, glm::vec3(0, 3, 0), s, t);
    EXPECT_LT(quatDiff(glm::dquat(s), glm::dquat(swing)), 1e-6);
    EXPECT_LT(quatDiff(glm::dquat(t), glm::dquat(twist)), 1e-6);
}

TEST(RotationSwingTwist, RandomRotations) {
    std::mt19937_64 rng(8);
    for (int n = 0; n < 500; ++n) {
        const glm::quat q(randomQuat(rng));
        const glm::vec3 axis(randomUnit(rng));
        glm::quat s, t;
        swingTwist(q, axis, s, t);
        EXPECT_LT(quatDiff(glm::dquat(s * t), glm::dquat(q)), 1e-6);
        // The twist turns about the axis, the swing about a perpendicular axis.
        EXPECT_LT(glm::length(glm::cross(glm::vec3(t.x, t.y, t.z), axis)), 1e-6);
        EXPECT_LT(std::abs(glm::dot(glm::vec3(s.x, s.y, s.z), axis)), 1e-6);
        // So the swing alone moves the axis where q does.
        EXPECT_LT(glm::length(s * axis - q * axis), 1e-5);
        EXPECT_GE(s.w, 0);
        EXPECT_GE(t.w, 0);
    }
}

TEST(RotationSwingTwist, EdgeCases) {
    glm::quat s, t;
    // A half turn about a perpendicular axis has no twist.
    const glm::quat half = glm::angleAxis(3.14159265f, glm::vec3(1, 0, 0));
    swingTwist(half, glm::vec3(0, 1, 0), s, t);
    EXPECT_LT(quatDiff(glm::dquat(t), glm::dquat(1, 0, 0, 0)), 1e-6);
    EXPECT_LT(quatDiff(glm::dquat(s), glm::dquat(half)), 1e-6);
    // A pure twist has no swing.
    const glm::quat pure = glm::angleAxis(-2.5f, glm::vec3(0, 0, 1));
    swingTwist(pure, glm::vec3(0, 0, 1), s, t);
    EXPECT_LT(quatDiff(glm::dquat(s), glm::dquat(1, 0, 0, 0)), 1e-6);
    EXPECT_LT(quatDiff(glm::dquat(t), glm::dquat(pure)), 1e-6);
    // A zero axis: everything is swing.
    swingTwist(pure, glm::vec3(0), s, t);
    EXPECT_LT(quatDiff(glm::dquat(s), glm::dquat(pure)), 1e-6);
}

TEST(RotationBetween, ShortestArcOnRandomDirections) {
    std::mt19937_64 rng(8);
    for (int n = 0; n < 500; ++n) {
        const glm::vec3 from(randomUnit(rng) * 2.0), to(randomUnit(rng) * 0.5);
        const glm::quat q = rotationBetween(from, to);
        const glm::vec3 f = glm::normalize(from), t = glm::normalize(to);
        EXPECT_LT(glm::length(q * f - t), 1e-6);
        EXPECT_NEAR(glm::length(q), 1, 1e-6);
        // Shortest: the angle is the one between the directions, the axis perpendicular to both.
        const double expected = std::acos(std::clamp(double(glm::dot(f, t)), -1.0, 1.0));
        EXPECT_NEAR(quatToAxisAngle(glm::dquat(q)).angle, expected, 1e-5);
        EXPECT_LT(std::abs(glm::dot(glm::vec3(q.x, q.y, q.z), f)), 1e-6);
    }
}

TEST(RotationBetween, OppositeAndNearlyOpposite) {
    const glm::vec3 x(1, 0, 0);
    for (glm::vec3 to : {glm::vec3(-1, 0, 0), glm::vec3(-1, 1e-7f, 0), glm::vec3(-1, 1e-4f, 1e-4f),
                         glm::vec3(-1, 0.3f, 0)}) {
        const glm::quat q = rotationBetween(x, to);
        EXPECT_LT(glm::length(q * x - glm::normalize(to)), 1e-6) << to.y;
        EXPECT_NEAR(glm::length(q), 1, 1e-6);
    }
    // Exactly opposite: a half turn about an axis perpendicular to `from`.
    const glm::vec3 d = glm::normalize(glm::vec3(1, 2, 3));
    const glm::quat q = rotationBetween(d, -d);
    EXPECT_NEAR(q.w, 0, 1e-6);
    EXPECT_LT(std::abs(glm::dot(glm::vec3(q.x, q.y, q.z), d)), 1e-6);
    EXPECT_LT(glm::length(q * d + d), 1e-6);
    // Equal directions and zero vectors: the identity.
    EXPECT_LT(quatDiff(glm::dquat(rotationBetween(d, 3.0f * d)), glm::dquat(1, 0, 0, 0)), 1e-7);
    EXPECT_EQ(rotationBetween(glm::vec3(0), d), glm::quat(1, 0, 0, 0));
}

TEST(RotationSlerp, UnitLengthAndEqualAnglesForEqualSteps) {
    std::mt19937_64 rng(8);
    for (int n = 0; n < 100; ++n) {
        const glm::quat a(randomQuat(rng)), b(randomQuat(rng));
        const double total = angleBetween(glm::dquat(a), glm::dquat(b));
        constexpr int kSteps = 16;
        glm::quat prev = slerpShortest(a, b, 0.0f);
        for (int k = 1; k <= kSteps; ++k) {
            const glm::quat q = slerpShortest(a, b, float(k) / kSteps);
            EXPECT_NEAR(glm::length(q), 1, 1e-6);
            // Constant angular velocity: each step turns total / 16.
            EXPECT_NEAR(angleBetween(glm::dquat(prev), glm::dquat(q)), total / kSteps, 1e-6);
            prev = q;
        }
        // The shorter arc, and the ends reached.
        EXPECT_LE(total, kPi + 1e-9);
        EXPECT_LT(quatDiff(glm::dquat(prev), glm::dquat(b)), 1e-6);
    }
}

TEST(RotationSlerp, CloseKeysKeepEqualSteps) {
    // Keys 2e-4 rad apart (the arc angle phi = 1e-4 is above the lerp fallback): the steps stay
    // equal to 1e-6.
    const glm::quat a = glm::angleAxis(0.3f, glm::vec3(0, 0, 1));
    const glm::quat b = glm::angleAxis(0.3002f, glm::vec3(0, 0, 1));
    const double total = angleBetween(glm::dquat(a), glm::dquat(b));
    glm::quat prev = a;
    for (int k = 1; k <= 4; ++k) {
        const glm::quat q = slerpShortest(a, b, k / 4.0f);
        EXPECT_NEAR(angleBetween(glm::dquat(prev), glm::dquat(q)), total / 4, 1e-6);
        prev = q;
    }
}

TEST(RotationSlerp, DoubleMatchesAxisAngleInterpolation) {
    // Between rotations about one axis, slerp is the rotation by the interpolated angle.
    const glm::dvec3 k = glm::normalize(glm::dvec3(1, -1, 2));
    const glm::dquat a = axisAngleToQuat(k, 0.2), b = axisAngleToQuat(k, 2.6);
    for (double u : {0.0, 0.25, 0.5, 0.9, 1.0}) {
        const glm::dquat q = slerpShortest(a, b, u);
        EXPECT_LT(quatDiff(q, axisAngleToQuat(k, 0.2 + u * 2.4)), 1e-12);
    }
}

}  // namespace
}  // namespace sylva::animate
