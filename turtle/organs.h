#pragma once
/// Organ meshes: polygons, predefined surfaces, spheres and discs as triangle meshes bound
/// rigidly to their bones, and the predefined surfaces (`~leaf`, `~petal`, `~blade`).

#include <string_view>
#include <vector>

#include "turtle/plant.h"

namespace sylva::turtle {

/// How buildOrgans shapes organs.
struct OrganOptions {
    int sphereSlices = 12;  ///< sphere vertices around (longitude)
    int sphereStacks = 6;   ///< sphere bands from pole to pole (latitude)
    int discSides = 16;     ///< disc rim vertices
    /// Flat organs (polygons, discs, surfaces) get a back side: the same triangles with the
    /// opposite winding on their own vertices (normals reversed), so no renderer needs a
    /// double-sided flag. Spheres are closed and never get one.
    bool twoSided = true;
    /// The two sides are moved apart by this fraction of the organ's size (its bounding-box
    /// diagonal), each half of it along its own normal, so a ray tracer never sees two
    /// coincident triangles; 0 keeps them coincident.
    float sideSeparation = 1e-3f;
};

/// A predefined surface: a small triangle mesh in organ space (+Y along the heading, from the
/// origin; +X = -L across; +Z = U, the side the normals face), about one unit long.
struct SurfaceMesh {
    std::vector<Vec3> positions;            ///< organ space
    std::vector<std::array<float, 2>> uvs;  ///< in [0,1]^2, v along the length
    std::vector<uint32_t> indices;          ///< triangles, counter-clockwise seen from +Z
};

/// The surface called `name`, or nullptr for an unknown name: "leaf", "petal", "blade", or by
/// their one-letter cpfg-style names "l", "p", "b" (the grammar spells a surface `~` and one
/// character, as cpfg does: `~l(2)`).
const SurfaceMesh* findSurface(std::string_view name);

/// Names of the predefined surfaces.
std::vector<std::string_view> surfaceNames();

/// Builds every organ of the plant as one triangle mesh, each vertex bound to the organ's bone
/// with weight 1 (an organ with bone -1 is bound to bone 0, which must then be a root at rest
/// as it is when the plant starts with an organ; bones past 65535 through jointIndices).
/// - Polygon: triangulatePolygon of its world-space vertices (concave polygons work); flat
///   normals along its Newell normal; uv the vertex's coordinates in the organ frame's X/Y,
///   scaled to [0,1] by the polygon's extent.
/// - Sphere: a UV sphere of diameter scale.x centred at the frame's origin, smooth normals,
///   u longitude and v latitude (seam and poles duplicated: organs are not subdivided).
/// - Disc: a fan of diameter scale.x in the frame's XY plane (the turtle's HL plane), centred
///   at its origin, facing +Z (U); uv the planar coordinates mapped to [0,1]^2.
/// - Surface: the predefined mesh (unknown names draw the leaf) scaled by scale (per organ
///   axis: x across, y along, z up) and placed at the frame; smooth normals.
/// triangleMaterial is the organ's material; front and back sides share it.
SkinnedMesh buildOrgans(const Plant& plant, const OrganOptions& options = {});

}  // namespace sylva::turtle
