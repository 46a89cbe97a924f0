#pragma once
/// Catmull-Clark refinement of the tube cage with OpenSubdiv's Far API (uniform refinement).
///
/// The refinement (topology and stencil tables) is built once per cage topology; `refine`
/// then produces the triangulated, skinned mesh of the rest pose, and `applyStencils` maps
/// any pose of the cage's vertices to the refined mesh's vertices (the per-frame hot path of
/// animation: skin the cage, then apply the stencils).
///
/// UVs: the cage stores one u per vertex, in [0, 1) around the tube, with no seam vertices.
/// A face whose u values span more than half a turn crosses the seam; its corners with
/// u < 0.5 take u + 1 instead, when that brings the face within half a turn (a cap polygon
/// holding the whole ring keeps its values: its UVs are degenerate in any case). These (vertex, shifted) pairs become a face-varying channel, so
/// the refined mesh splits its vertices along the seam: a vertex on the seam appears twice,
/// once with u = 0 and once with u = 1, with the same position, normal and influences. The
/// refined mesh's vertices are therefore the refined face-varying values; `applyStencils`
/// writes the same layout, so its output is directly the positions of `refine`'s mesh.

#include <cstdint>
#include <memory>
#include <vector>

#include "lsystem/diagnostic.h"
#include "turtle/plant.h"

namespace sylva::turtle {

/// Highest uniform refinement level accepted by buildRefinement.
inline constexpr int kMaxSubdivisionLevel = 4;

/// A refinement of one cage topology. Opaque: it holds OpenSubdiv's topology refiner and the
/// stencil tables behind a pointer. Move-only.
class Refinement {
public:
    Refinement();
    ~Refinement();
    Refinement(Refinement&&) noexcept;
    Refinement& operator=(Refinement&&) noexcept;

    /// Refinement level (0 = the cage itself, triangulated).
    int level() const;
    /// Number of cage vertices the stencils read.
    size_t cageVertexCount() const;
    /// Number of vertices of the refined mesh (seam vertices counted twice), which is the
    /// number of positions applyStencils writes.
    size_t refinedVertexCount() const;
    /// Number of triangles of the refined mesh.
    size_t refinedTriangleCount() const;
    /// Number of (control vertex, weight) entries in the vertex stencil table.
    size_t stencilEntryCount() const;

    struct Impl;
    /// Internal state (OpenSubdiv objects); not usable outside subdivide.cpp.
    const Impl& impl() const { return *impl_; }

private:
    explicit Refinement(std::unique_ptr<Impl> impl);
    friend lsys::Result<Refinement> buildRefinement(const Cage& cage, int level);
    std::unique_ptr<Impl> impl_;
};

/// Triangles the refined cage will have at `level`, computed from the face sizes alone (a
/// quad gives 2 * 4^level triangles, an n-gon n * 4^(level-1) quads at level >= 1 and n - 2
/// triangles at level 0), so a size limit can be checked before anything is allocated.
uint64_t refinedTriangleCount(const Cage& cage, int level);

/// Builds the topology refiner and the stencil tables of `cage` at `level` (0..4). Checks
/// the cage's arrays for consistency and reports OpenSubdiv's errors (installed once as the
/// Far error callback) as diagnostics.
lsys::Result<Refinement> buildRefinement(const Cage& cage, int level);

/// The refined, triangulated mesh of the cage's rest pose: positions through the vertex
/// stencils, UVs through the face-varying channel, influences through the varying stencils
/// (merged per bone, the 4 largest kept, renormalised), smooth area-weighted normals of the
/// refined surface, and the material of each triangle's cage face. `cage` must be the cage
/// (or a cage with the same topology) the refinement was built from.
SkinnedMesh refine(const Cage& cage, const Refinement& r);

/// Refined positions of a posed cage: `cagePositions` holds r.cageVertexCount() positions,
/// `refinedPositions` receives r.refinedVertexCount() positions in the layout of refine's
/// mesh. Single-threaded; no allocation.
void applyStencils(const Refinement& r, const Vec3* cagePositions, Vec3* refinedPositions);

/// The refined positions [begin, end) only (a slice of applyStencils' output, for callers that
/// split the work across threads); no allocation.
void applyStencils(const Refinement& r, const Vec3* cagePositions, Vec3* refinedPositions,
                   size_t begin, size_t end);

/// Scratch arrays for refinedNormals, kept by a caller that recomputes normals every frame.
struct NormalWorkspace {
    std::vector<Vec3> positions;  ///< one per refined vertex (seam copies merged)
    std::vector<Vec3> sums;       ///< summed face normals per refined vertex
};

/// Smooth unit normals of a refined mesh whose positions were (re)computed by applyStencils:
/// area-weighted face normals summed over the refined vertex (across the UV seam too).
/// `normals` receives r.refinedVertexCount() normals.
void refinedNormals(const Refinement& r, const Vec3* refinedPositions, Vec3* normals);

/// The same with the caller's scratch arrays: no allocation once they have their size.
void refinedNormals(const Refinement& r, const Vec3* refinedPositions, Vec3* normals,
                    NormalWorkspace& work);

}  // namespace sylva::turtle
