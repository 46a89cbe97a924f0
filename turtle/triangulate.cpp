// Polygon triangulation (CGAL 2D constrained Delaunay) and closed-mesh checks (CGAL
// Polygon_mesh_processing). The only file of the turtle library that includes CGAL.

#include "turtle/triangulate.h"

#include <CGAL/Constrained_Delaunay_triangulation_2.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Polygon_mesh_processing/connected_components.h>
#include <CGAL/Polygon_mesh_processing/measure.h>
#include <CGAL/Polygon_mesh_processing/orientation.h>
#include <CGAL/Surface_mesh.h>
#include <CGAL/Triangulation_face_base_with_info_2.h>
#include <CGAL/Triangulation_vertex_base_with_info_2.h>
#include <CGAL/boost/graph/helpers.h>

#include <array>
#include <cmath>
#include <deque>
#include <utility>

namespace sylva::turtle {
namespace {

using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;

struct FaceInfo {
    int nesting = -1;  // -1: not yet visited
    bool inDomain() const { return nesting % 2 == 1; }
};

using Vb = CGAL::Triangulation_vertex_base_with_info_2<uint32_t, Kernel>;
using Fbi = CGAL::Triangulation_face_base_with_info_2<FaceInfo, Kernel>;
using Fb = CGAL::Constrained_triangulation_face_base_2<Kernel, Fbi>;
using Tds = CGAL::Triangulation_data_structure_2<Vb, Fb>;
// The default intersection tag throws on crossing constraints: a self-intersecting polygon is
// then handled by the caller's fallback instead of getting vertices that are not the input's.
using Cdt =
    CGAL::Constrained_Delaunay_triangulation_2<Kernel, Tds, CGAL::No_constraint_intersection_tag>;

// Nesting levels by flood fill across constrained edges, as in CGAL's "polygon_triangulation"
// example (CGAL 5.5 has no mark_domain_in_triangulation yet): faces at odd levels are inside.
void markDomains(Cdt& cdt) {
    for (auto f : cdt.all_face_handles()) f->info().nesting = -1;
    std::deque<std::pair<Cdt::Face_handle, int>> border;
    border.emplace_back(cdt.infinite_face(), 0);
    while (!border.empty()) {
        auto [start, level] = border.front();
        border.pop_front();
        if (start->info().nesting != -1) continue;
        std::deque<Cdt::Face_handle> queue{start};
        start->info().nesting = level;
        while (!queue.empty()) {
            Cdt::Face_handle f = queue.front();
            queue.pop_front();
            for (int i = 0; i < 3; ++i) {
                Cdt::Face_handle n = f->neighbor(i);
                if (n->info().nesting != -1) continue;
                if (cdt.is_constrained(Cdt::Edge(f, i))) {
                    border.emplace_back(n, level + 1);
                } else {
                    n->info().nesting = level;
                    queue.push_back(n);
                }
            }
        }
    }
}

// The fallback for polygons CDT cannot constrain: a fan from vertex 0 without its
// zero-area triangles (overlapping edges give those).
std::vector<uint32_t> fan(const std::vector<std::array<double, 2>>& p) {
    std::vector<uint32_t> out;
    for (uint32_t i = 1; i + 1 < p.size(); ++i) {
        const double area = (p[i][0] - p[0][0]) * (p[i + 1][1] - p[0][1]) -
                            (p[i][1] - p[0][1]) * (p[i + 1][0] - p[0][0]);
        if (area != 0) out.insert(out.end(), {0, i, i + 1});
    }
    return out;
}

}  // namespace

std::vector<uint32_t> triangulatePolygon(const std::vector<Vec3>& polygon) {
    const size_t n = polygon.size();
    if (n < 3) return {};
    // Newell's normal: robust for concave and slightly non-planar polygons, and its sign gives
    // the polygon's winding.
    double nx = 0, ny = 0, nz = 0, cx = 0, cy = 0, cz = 0;
    for (size_t i = 0; i < n; ++i) {
        const Vec3& a = polygon[i];
        const Vec3& b = polygon[(i + 1) % n];
        nx += (double(a.y) - b.y) * (double(a.z) + b.z);
        ny += (double(a.z) - b.z) * (double(a.x) + b.x);
        nz += (double(a.x) - b.x) * (double(a.y) + b.y);
        cx += a.x, cy += a.y, cz += a.z;
    }
    const double len = std::sqrt(nx * nx + ny * ny + nz * nz);
    if (!(len > 0)) return {};
    nx /= len, ny /= len, nz /= len;
    cx /= n, cy /= n, cz /= n;
    // An orthonormal basis (e1, e2) of the plane with e1 x e2 = normal, so that projected
    // coordinates keep the polygon counter-clockwise.
    double ax = 1, ay = 0, az = 0;
    if (std::abs(nx) > 0.9) ax = 0, ay = 1;
    double e1x = ay * nz - az * ny, e1y = az * nx - ax * nz, e1z = ax * ny - ay * nx;
    const double l1 = std::sqrt(e1x * e1x + e1y * e1y + e1z * e1z);
    e1x /= l1, e1y /= l1, e1z /= l1;
    const double e2x = ny * e1z - nz * e1y, e2y = nz * e1x - nx * e1z, e2z = nx * e1y - ny * e1x;

    Cdt cdt;
    std::vector<Cdt::Vertex_handle> handles(n);
    std::vector<std::array<double, 2>> projected(n);
    for (size_t i = 0; i < n; ++i) {
        const double px = polygon[i].x - cx, py = polygon[i].y - cy, pz = polygon[i].z - cz;
        projected[i] = {px * e1x + py * e1y + pz * e1z, px * e2x + py * e2y + pz * e2z};
        Kernel::Point_2 p(projected[i][0], projected[i][1]);
        const size_t before = cdt.number_of_vertices();
        handles[i] = cdt.insert(p);
        if (cdt.number_of_vertices() != before) handles[i]->info() = uint32_t(i);
    }
    try {
        for (size_t i = 0; i < n; ++i) {
            auto a = handles[i], b = handles[(i + 1) % n];
            if (a != b) cdt.insert_constraint(a, b);
        }
    } catch (const std::exception&) {
        return fan(projected);  // crossing or overlapping constraints: a self-intersecting polygon
    }
    markDomains(cdt);
    std::vector<uint32_t> out;
    out.reserve(3 * (n - 2));
    for (auto f : cdt.finite_face_handles()) {
        if (!f->info().inDomain()) continue;
        // CDT faces are counter-clockwise in the (e1, e2) plane, that is about the normal.
        for (int i = 0; i < 3; ++i) out.push_back(f->vertex(i)->info());
    }
    return out;
}

MeshCheck checkTriangleMesh(const std::vector<Vec3>& positions,
                            const std::vector<uint32_t>& triangles) {
    namespace PMP = CGAL::Polygon_mesh_processing;
    using K = CGAL::Simple_cartesian<double>;
    using Mesh = CGAL::Surface_mesh<K::Point_3>;
    MeshCheck result;
    Mesh mesh;
    std::vector<Mesh::Vertex_index> v;
    v.reserve(positions.size());
    for (const Vec3& p : positions) v.push_back(mesh.add_vertex(K::Point_3(p.x, p.y, p.z)));
    for (size_t t = 0; t + 2 < triangles.size(); t += 3) {
        if (triangles[t] >= v.size() || triangles[t + 1] >= v.size() ||
            triangles[t + 2] >= v.size())
            return result;
        auto f = mesh.add_face(v[triangles[t]], v[triangles[t + 1]], v[triangles[t + 2]]);
        if (f == Mesh::null_face()) return result;  // non-manifold or misoriented edge
    }
    result.valid = true;
    result.closed = CGAL::is_closed(mesh);
    result.area = PMP::area(mesh);
    auto componentMap = mesh.add_property_map<Mesh::Face_index, std::size_t>("f:cc").first;
    result.components = int(PMP::connected_components(mesh, componentMap));
    if (result.closed && !mesh.is_empty()) {
        result.volume = PMP::volume(mesh);
        result.outward = PMP::is_outward_oriented(mesh);
    }
    return result;
}

}  // namespace sylva::turtle
