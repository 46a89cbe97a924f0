#pragma once
/// Skinning: a posed skeleton moves the mesh bound to it. Linear blend skinning (LBS),
///   v' = sum_k w_k M_k v,  M_k = W_k * inverse(restWorld_k)  (animate/pose.h: skinMatrices),
/// or dual-quaternion skinning (DQS, Kavan, Collins, Zara and O'Sullivan 2007, "Skinning with
/// dual quaternions"), which blends the rigid motions as unit dual quaternions and so keeps
/// the volume of twisted and bent joints that LBS collapses.
///
/// The plant's per-frame path: skin the subdivision cage (a few thousand vertices), map it to
/// the refined mesh through the refinement's stencils (turtle::applyStencils), recompute the
/// refined normals, and move the organs rigidly with their bones. The caller owns every buffer
/// and reuses it across frames: nothing here allocates once the buffers have their size.

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "animate/pose.h"
#include "animate/transform.h"
#include "turtle/plant.h"
#include "turtle/subdivide.h"

namespace sylva::animate {

/// How skin influences are blended.
enum class SkinMethod : uint8_t {
    Linear,          ///< linear blend skinning (the glTF and game-engine default)
    DualQuaternion,  ///< dual-quaternion skinning (scale blended linearly, applied first)
};

/// The skin of one vertex set: rest positions (and optionally normals) with up to four
/// influences a vertex, as in turtle::Cage and turtle::SkinnedMesh. Views, not owners.
struct SkinInput {
    std::span<const turtle::Vec3> positions;
    std::span<const turtle::Vec3> normals;  ///< may be empty: no normals are skinned
    std::span<const std::array<uint16_t, 4>> joints;
    std::span<const std::array<float, 4>> weights;
};

/// Linear blend skinning of `in` by `skin` (one matrix per bone, skinMatrices), into
/// `positions` (and `normals`, rotated by the blended matrix and renormalised, when `in` has
/// normals; the blended matrix's inverse transpose is not taken: for similarity transforms
/// and their blends in a joint region the difference is below the mesh's normal error).
/// Parallel over vertex blocks; the output has in.positions.size() entries.
void skinLinear(const SkinInput& in, std::span<const Affine> skin,
                std::span<turtle::Vec3> positions, std::span<turtle::Vec3> normals = {});

/// Unit dual quaternions of the skinning transforms (rotation and translation; the scale of
/// each transform is kept beside it), for skinDualQuaternion.
struct DualQuaternions {
    std::vector<glm::quat> real;  ///< rotation
    std::vector<glm::quat> dual;  ///< 0.5 * (0, translation) * real
    std::vector<float> scale;     ///< uniform scale, blended linearly
};

/// The dual quaternions of skinning transforms (skinTransforms), into `out` (resized).
void toDualQuaternions(std::span<const Similarity> skin, DualQuaternions& out);

/// Dual-quaternion skinning of `in` (the blend's signs made consistent with each vertex's first
/// influence, so antipodal quaternions do not cancel). Parallel; as skinLinear.
void skinDualQuaternion(const SkinInput& in, const DualQuaternions& skin,
                        std::span<turtle::Vec3> positions, std::span<turtle::Vec3> normals = {});

/// What posing a built plant reads, built once per topology: the tube cage and its refinement
/// (both may be absent for a plant without tubes) and the organ mesh. Views, not owners.
struct PlantSkin {
    const turtle::Cage* cage = nullptr;
    const turtle::Refinement* refinement = nullptr;
    const turtle::SkinnedMesh* organs = nullptr;  ///< rest organ mesh (rigid: one influence)
};

/// Buffers of a posed plant, reused across frames. `positions` and `normals` have the layout
/// of the built plant's mesh (refined tubes, then organs), ready for render::Scene::updatePose.
struct PosedPlant {
    std::vector<turtle::Vec3> cage;       ///< posed cage vertices
    std::vector<turtle::Vec3> positions;  ///< posed mesh vertices
    std::vector<turtle::Vec3> normals;    ///< posed mesh normals
    std::vector<Affine> matrices;         ///< per-bone skinning matrices
    std::vector<Similarity> transforms;   ///< per-bone skinning transforms (DQS)
    DualQuaternions dualQuaternions;      ///< DQS only
    turtle::NormalWorkspace normalWork;   ///< refinedNormals' scratch arrays
};

/// Poses a plant's mesh from its bones' world transforms: skins the cage, applies the
/// stencils (parallel over vertex ranges), recomputes the refined normals, and skins the
/// organs (rigidly, by their one bone). Sizes `out`'s buffers on the first call and reuses
/// them after.
void posePlant(const Rig& rig, const PlantSkin& plant, std::span<const Similarity> world,
               SkinMethod method, PosedPlant& out);

}  // namespace sylva::animate
