#pragma once
/// Operations on rigid transforms (turtle/plant.h: Quat, Rigid) and the transforms derived
/// from a skeleton's stored rest pose (Skeleton::restWorld): each bone's rest transform
/// relative to its parent, and the inverse bind matrices. Each derived transform depends only
/// on the bone and its parent, so round-off does not build up with depth. Computed in double,
/// stored in float.

#include <cstddef>
#include <vector>

#include "turtle/plant.h"

namespace sylva::turtle {

/// r applied to the point p: rotation(p) + translation.
Vec3 transformPoint(const Rigid& r, Vec3 p);
/// The rotation q applied to the direction v.
Vec3 rotate(const Quat& q, Vec3 v);
/// The transform that applies b, then a (the matrix product A B).
Rigid compose(const Rigid& a, const Rigid& b);
/// The inverse transform.
Rigid inverse(const Rigid& r);
/// The column-major 4x4 matrix of r (glTF's layout), the last row exactly (0, 0, 0, 1).
Transform toMatrix(const Rigid& r);
/// The rigid transform of a matrix whose upper 3x3 is a rotation (orthonormal, determinant +1;
/// other matrices give the nearest quaternion of Shepperd's method, not a decomposition).
Rigid toRigid(const Transform& m);

/// Bone `b`'s rest transform relative to its parent's (its world transform for a root):
/// inverse(restWorld[parent]) * restWorld[b].
Rigid restLocal(const Skeleton& s, size_t b);
/// Every bone's restLocal, in bone order, into `out` (resized to s.size()).
void restLocalTransforms(const Skeleton& s, std::vector<Rigid>& out);
/// Every bone's inverse bind matrix, the inverse of its rest world transform, in bone order,
/// into `out` (resized to s.size()); affine with the last row exactly (0, 0, 0, 1), as glTF's
/// skin.inverseBindMatrices requires.
void inverseBindMatrices(const Skeleton& s, std::vector<Transform>& out);

}  // namespace sylva::turtle
