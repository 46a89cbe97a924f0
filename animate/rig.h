#pragma once
/// The rig: a plant's skeleton as an animator knows it. turtle::Skeleton stays plain data; the
/// Rig lives beside it and adds what animation needs: a name per bone that a person can type,
/// the children of each bone, rest transforms relative to the parent, a bending stiffness,
/// rotation limits and IK roles. Bones keep the skeleton's indices and creation order.

#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "animate/transform.h"
#include "turtle/plant.h"

namespace sylva::animate {

/// How far a bone may turn from its rest orientation relative to its parent (radians). The
/// swing is the angle between the posed and the rest direction of the bone (+Y of its local
/// frame), the twist the rotation about the bone's own axis (swing-twist decomposition).
struct JointLimits {
    float swing = 3.14159265f;  ///< cone half-angle; pi: free
    float twist = 3.14159265f;  ///< |twist| at most this; pi: free
};

/// A bone's part in an inverse-kinematics chain.
enum class IkRole : uint8_t {
    None,         ///< in no chain
    ChainStart,   ///< the chain's first bone (nearest the root)
    Middle,       ///< between the start and the end effector
    EndEffector,  ///< the chain's last bone, whose tip reaches for the target
};

/// Per-bone animation data, indices as in the skeleton it was built from.
///
/// Names: a branch axis is a run of bones, each the first same-order child of the one before
/// (the axes of turtle::buildTubes). The roots' axes are `r0`, `r1`, ... in creation order; bone
/// k (0-based from the axis base) of axis A is `A.k`; the j-th axis (0-based, creation order)
/// that branches off bone B is `Bbj`. So `r0.3` is the fourth bone of the first stem and
/// `r0.3b1.0` the first bone of the second branch growing from it. A name depends only on the
/// bones between it and its root, so branches added elsewhere, or later in the same axis, or
/// beyond the tip, leave it unchanged.
struct Rig {
    std::vector<std::string> name;      ///< path name, see above
    std::vector<int32_t> parent;        ///< as Skeleton::parent (-1 for a root)
    std::vector<uint32_t> childStart;   ///< size()+1 offsets into `children`
    std::vector<uint32_t> children;     ///< each bone's children, in creation order
    std::vector<Similarity> restLocal;  ///< rest transform relative to the parent (roots: world)
    std::vector<Similarity> restWorld;  ///< rest transform, bone space to world space
    std::vector<float> length;          ///< segment length (world units)
    std::vector<float> radius;          ///< tube radius at the base (world units)
    /// Bending stiffness relative to the stiffest bone, (r / r_max)^4: a beam's bending
    /// stiffness is E I with I = pi r^4 / 4, so the trunk bends least. In (0, 1].
    std::vector<float> stiffness;
    std::vector<JointLimits> limits;  ///< free by default
    std::vector<IkRole> role;         ///< None by default; set by markIkChain
    std::vector<uint16_t> order;      ///< branching order (Skeleton::order)
    std::vector<uint32_t> depth;      ///< bones up to the root (Skeleton::depth)

    /// Number of bones.
    size_t size() const { return parent.size(); }
    /// The children of bone b.
    std::span<const uint32_t> childrenOf(size_t b) const {
        return {children.data() + childStart[b], childStart[b + 1] - childStart[b]};
    }
    /// The bone called `boneName`, if any (binary search over a sorted index).
    std::optional<uint32_t> find(std::string_view boneName) const;
    /// World position of bone b's tip at rest.
    glm::vec3 restTip(size_t b) const { return apply(restWorld[b], glm::vec3(0, length[b], 0)); }

    std::vector<uint32_t> byName;  ///< bone indices sorted by name (for find)
};

/// Builds the rig of a skeleton: names, children, rest transforms, stiffness from the radii;
/// limits free, no IK roles.
Rig buildRig(const turtle::Skeleton& skeleton);

/// The bone whose rest tip is nearest `point` (ties: the lowest index); none for an empty rig.
std::optional<uint32_t> nearestTip(const Rig& rig, glm::vec3 point);

/// The chain of `count` bones ending at `end`, from the one nearest the root to `end` (fewer
/// when the root is reached first).
std::vector<uint32_t> chainTo(const Rig& rig, uint32_t end, size_t count);

/// Marks `chain` (root side first) as an IK chain: ChainStart, Middle..., EndEffector.
void markIkChain(Rig& rig, std::span<const uint32_t> chain);

}  // namespace sylva::animate
