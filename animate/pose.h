#pragma once
/// Poses and forward kinematics. A Pose holds one local transform per bone, relative to the
/// bone's rest local transform and expressed in the bone's own frame (origin at its base, +Y
/// along it), so the identity pose is the rest pose. A bone's world transform is
///   W_i = W_parent(i) * restLocal_i * P_i,   P_i: p -> t_i + s_i R(q_i) p,
/// composed from the roots in one forward pass over bones in creation order. P is glTF's TRS
/// order: the translation is in the bone's rest frame, not turned by its own rotation. In
/// float, each composition rounds by about 1e-7 of the distance from the origin, so a chain of
/// depth d reproduces its rest transforms to about 1e-7 sqrt(d) of the plant's reach.

#include <cstddef>
#include <span>
#include <vector>

#include "animate/rig.h"
#include "animate/transform.h"

namespace sylva::animate {

/// One local transform per bone, as flat arrays (rotation, translation, uniform scale).
struct Pose {
    std::vector<glm::quat> rotation;     ///< unit quaternions, bone frame
    std::vector<glm::vec3> translation;  ///< bone frame, world units
    std::vector<float> scale;            ///< uniform, about the bone's base

    /// Number of bones.
    size_t size() const { return rotation.size(); }
    /// Resizes to `bones` bones and sets every bone to the identity (the rest pose).
    void setIdentity(size_t bones);
    /// The identity pose of `bones` bones.
    static Pose identity(size_t bones) {
        Pose p;
        p.setIdentity(bones);
        return p;
    }
    /// Bone b's pose transform P_b.
    Similarity local(size_t b) const { return {rotation[b], translation[b], scale[b]}; }
};

/// World transforms of every bone: `world` receives rig.size() transforms. One forward pass,
/// no allocation. `pose` must have rig.size() bones.
void worldTransforms(const Rig& rig, const Pose& pose, std::span<Similarity> world);

/// Skinning transforms M_k = W_k * inverse(restWorld_k), which take a rest-pose world point
/// bound to bone k to its posed world position. `skin` receives rig.size() transforms.
void skinTransforms(const Rig& rig, std::span<const Similarity> world, std::span<Similarity> skin);

/// The same as 3x4 matrices, the form linear blend skinning blends.
void skinMatrices(const Rig& rig, std::span<const Similarity> world, std::span<Affine> skin);

/// World transform of one bone, composed up its ancestors (O(depth)); for IK and tests.
Similarity worldTransformOf(const Rig& rig, const Pose& pose, size_t bone);

}  // namespace sylva::animate
