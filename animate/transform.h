#pragma once
/// Similarity transforms, the currency of animate/: a bone's rest, local and world transforms
/// are each a rotation, a translation and a uniform scale, composed in that form (cheaper
/// than 4x4 products, and exactly rigid when the scale is 1). GLM is animate/'s vector and
/// quaternion math and appears in its public headers as vocabulary types (see
/// docs/architecture.md, animate/).

#include <glm/ext/quaternion_float.hpp>
#include <glm/ext/quaternion_geometric.hpp>
#include <glm/gtc/quaternion.hpp>
#include <glm/mat4x4.hpp>
#include <glm/vec3.hpp>
#include <glm/vec4.hpp>

#include "turtle/plant.h"

namespace sylva::animate {

/// p -> translation + scale * rotation(p). `rotation` is a unit quaternion.
struct Similarity {
    glm::quat rotation{1, 0, 0, 0};  ///< GLM's constructor order is (w, x, y, z)
    glm::vec3 translation{0, 0, 0};
    float scale = 1;
};

/// The transform applied to a point.
inline glm::vec3 apply(const Similarity& s, glm::vec3 p) {
    return s.translation + s.scale * (s.rotation * p);
}

/// a after b: the transform that applies b, then a.
inline Similarity compose(const Similarity& a, const Similarity& b) {
    return {a.rotation * b.rotation, a.translation + a.scale * (a.rotation * b.translation),
            a.scale * b.scale};
}

/// The inverse transform (scale must not be 0).
inline Similarity inverse(const Similarity& s) {
    const glm::quat r = glm::conjugate(s.rotation);
    const float k = 1 / s.scale;
    return {r, -(k * (r * s.translation)), k};
}

/// Row-major 3x4 affine matrix: p' = (dot(row[0], (p,1)), dot(row[1], (p,1)), dot(row[2], (p,1))).
/// The form skinning blends, 12 floats a matrix.
struct Affine {
    glm::vec4 row[3]{{1, 0, 0, 0}, {0, 1, 0, 0}, {0, 0, 1, 0}};
};

/// The matrix of a similarity.
inline Affine toAffine(const Similarity& s) {
    const glm::quat& q = s.rotation;
    const float xx = q.x * q.x, yy = q.y * q.y, zz = q.z * q.z;
    const float xy = q.x * q.y, xz = q.x * q.z, yz = q.y * q.z;
    const float wx = q.w * q.x, wy = q.w * q.y, wz = q.w * q.z;
    const float k = s.scale;
    Affine a;
    a.row[0] = {k * (1 - 2 * (yy + zz)), k * 2 * (xy - wz), k * 2 * (xz + wy), s.translation.x};
    a.row[1] = {k * 2 * (xy + wz), k * (1 - 2 * (xx + zz)), k * 2 * (yz - wx), s.translation.y};
    a.row[2] = {k * 2 * (xz - wy), k * 2 * (yz + wx), k * (1 - 2 * (xx + yy)), s.translation.z};
    return a;
}

/// The matrix applied to a point.
inline glm::vec3 apply(const Affine& a, glm::vec3 p) {
    const glm::vec4 h(p, 1);
    return {glm::dot(a.row[0], h), glm::dot(a.row[1], h), glm::dot(a.row[2], h)};
}

/// The column-major 4x4 matrix of a similarity (GLM's and glTF's layout).
inline glm::mat4 toMat4(const Similarity& s) {
    const Affine a = toAffine(s);
    glm::mat4 m(1.0f);
    for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 4; ++c) m[c][r] = a.row[r][c];
    return m;
}

/// turtle's rigid transform as a similarity of scale 1.
inline Similarity fromRigid(const turtle::Rigid& r) {
    return {glm::quat(r.rotation.w, r.rotation.x, r.rotation.y, r.rotation.z),
            glm::vec3(r.translation.x, r.translation.y, r.translation.z), 1.0f};
}

/// GLM <-> turtle vectors.
inline glm::vec3 toGlm(turtle::Vec3 v) { return {v.x, v.y, v.z}; }
/// GLM <-> turtle vectors.
inline turtle::Vec3 toTurtle(glm::vec3 v) { return {v.x, v.y, v.z}; }

}  // namespace sylva::animate
