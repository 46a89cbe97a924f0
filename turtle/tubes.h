#pragma once
/// The tube cage: every branch axis of a Plant's skeleton becomes one closed generalized
/// cylinder (quads on the sides, quad caps at both ends), skinned to its bones. The cage is the
/// input of subdivision; computeSmoothNormals serves the triangle meshes built here.

#include <cstddef>
#include <cstdint>
#include <vector>

#include "turtle/plant.h"

namespace sylva::turtle {

/// How buildTubes shapes the cage.
struct TubeOptions {
    int sides = 8;            ///< vertices per ring (k), at least 3
    int segmentsPerBone = 1;  ///< rings per bone: 1 puts rings at the joints only
    /// Length over which a joint's ring vertices blend from one bone to the next (smoothstep,
    /// centred on the joint). 0: blendFraction times the shorter of the two bones.
    float blendLength = 0.0f;
    float blendFraction = 0.5f;  ///< used when blendLength is 0; at most 1 (clamped)
    /// Height of the tip cap's centre above the last ring, as a fraction of its radius (0: a
    /// flat cap; the default domes it slightly so the subdivided tip is rounded).
    float tipCapHeight = 0.5f;
    float baseCapHeight = 0.0f;  ///< the same for the base cap (below the first ring)
    float minRadius = 1e-4f;     ///< radii are clamped up to this so no ring collapses
    /// A joint ring lies in the plane bisecting the two bones; it is stretched along the turn by
    /// 1/cos(half the turn angle), so the tube keeps its thickness through the bend (a miter),
    /// by at most this factor (2: turns up to 120 degrees are exact; 1: no miter).
    float miterLimit = 2.0f;
};

/// Builds the tube cage of a plant (uses Skeleton::restWorld, length, radiusBase/Tip, order,
/// parent, material).
///
/// Axes: a bone continues its parent's axis when it is the parent's first child (in creation
/// order) with the same branching order; every other bone, and every root, starts an axis. An
/// axis of n bones with s = segmentsPerBone gets n*s + 1 rings of k vertices (its first ring at
/// the base of its first bone — for a child axis that is the branching joint, on the parent's
/// centre line, so the child starts inside its parent), then a base-cap centre and a tip-cap
/// centre vertex. Vertices are stored axis after axis in that order (ring after ring, vertex j
/// of a ring at angle 2*pi*j/k about the tangent from the ring's frame vector), axes in the
/// order of their first bone.
///
/// Frames: a rotation-minimising frame by the double reflection method (Wang, Juttler, Zheng
/// and Liu 2008, "Computation of rotation minimizing frames", ACM TOG 27(1), section 4),
/// started from the first bone's local X axis; tangents at joints bisect the two bones
/// (and joint rings are mitered, see TubeOptions::miterLimit).
///
/// Faces: quads on the sides wound outward; each cap is a fan of quads (centre, r[2m],
/// r[2m+1], r[2m+2]) plus one triangle when k is odd, so the cage is all quads for even k and
/// every axis is a closed, consistently oriented 2-manifold.
///
/// UVs: u = j/k in [0,1) around, v = arc length from the axis base. Seam vertices are NOT
/// duplicated (a duplicated seam would open the cage for Catmull-Clark), so the faces of the
/// last column go from u = (k-1)/k back to 0: a consumer that textures the refined mesh
/// should unwrap u across the seam (add 1 where a face's u jumps down by more than 0.5).
/// Cap centres have u = 0 and v just outside the ends (-baseCapHeight*r and length +
/// tipCapHeight*r).
///
/// Skin: a ring at arc length a along bone i with the joint to bone i+1 at arc length J gets
/// weight smoothstep(-h, h, a - J) on bone i+1 and the rest on bone i (h = half the joint's
/// blend length; likewise with the joint to bone i-1); blend lengths are capped by the shorter
/// bone so at most two bones influence a vertex. A joint ring (a = J) is half and half. The
/// axis's first ring and base cap follow its first bone, its last ring and tip cap its last
/// bone. faceMaterial is the material of the bone a face lies on (caps: the end bones). Bones
/// past kMaxJoint are bound through jointIndices.
Cage buildTubes(const Plant& plant, const TubeOptions& options = {});

/// The same into `cage`, whose arrays are emptied and refilled: rebuilt for a plant of the
/// same topology (a growth frame), they keep their capacity and nothing is allocated for them.
void buildTubes(const Plant& plant, const TubeOptions& options, Cage& cage);

/// Each bone's continuation along its branch axis: its first child (in creation order) with
/// the same branching order, or -1. A bone that is its parent's continuation continues the
/// parent's axis; every other bone, and every root, starts one. The axes of buildTubes, and of
/// the bone names of animate/'s Rig and its growth.
std::vector<int32_t> axisContinuations(const Skeleton& skeleton);

/// The largest bone index a vertex can name (Cage and SkinnedMesh joints are uint16, as glTF's
/// JOINTS_0).
constexpr size_t kMaxJoint = 65535;

/// The joint each bone's vertices are bound to: the bone itself up to kMaxJoint; beyond that
/// (joints are 16-bit) its nearest ancestor within range, so the vertices follow that ancestor
/// rigidly, or 0 for a root beyond range. Used by buildTubes and buildOrgans.
std::vector<uint16_t> jointIndices(const Skeleton& skeleton);

/// Replaces mesh.normals by smooth, area-weighted vertex normals of its triangles (a vertex
/// used by no triangle, or whose triangles have no area, gets (0, 1, 0)).
void computeSmoothNormals(SkinnedMesh& mesh);

}  // namespace sylva::turtle
