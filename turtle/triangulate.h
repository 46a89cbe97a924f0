#pragma once
/// Polygon triangulation and closed-mesh checks. CGAL stays inside triangulate.cpp: this header
/// shows only our own types.

#include <cstdint>
#include <vector>

#include "turtle/plant.h"

namespace sylva::turtle {

/// Triangulates a planar or nearly planar polygon (possibly concave, given as its boundary in
/// order, without repeating the first vertex) by a constrained Delaunay triangulation of the
/// polygon projected onto its best-fit plane (Newell's normal). Returns 3 indices into
/// `polygon` per triangle, only triangles inside the polygon, each wound like the polygon (so
/// the triangles' normals agree with the polygon's Newell normal). Duplicate vertices are
/// merged (the first index is kept). A self-intersecting polygon, which CDT cannot constrain
/// without new vertices (edges crossing or overlapping), falls back to a fan from vertex 0
/// without its zero-area triangles. Fewer than 3 vertices or a
/// degenerate (zero-area) polygon give an empty result.
std::vector<uint32_t> triangulatePolygon(const std::vector<Vec3>& polygon);

/// What checkTriangleMesh found.
struct MeshCheck {
    bool valid = false;    ///< builds as a polygon mesh (no edge used twice in one direction)
    bool closed = false;   ///< no border edge
    bool outward = false;  ///< closed and its faces wound outward (positive volume)
    double volume = 0;     ///< enclosed volume (signed sum over triangles), when closed
    double area = 0;       ///< total surface area
    int components = 0;    ///< connected components
};

/// Checks a triangle mesh with CGAL's Polygon_mesh_processing (is_closed, volume,
/// is_outward_oriented, connected_components): for tests and `--stats`.
MeshCheck checkTriangleMesh(const std::vector<Vec3>& positions,
                            const std::vector<uint32_t>& triangles);

}  // namespace sylva::turtle
