// Organ meshes and the predefined surfaces.

#include "turtle/organs.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <glm/geometric.hpp>
#include <glm/vec3.hpp>

#include "turtle/skeleton.h"
#include "turtle/triangulate.h"
#include "turtle/tubes.h"

namespace sylva::turtle {
namespace {

using glm::dvec3;

dvec3 toD(const Vec3& v) { return dvec3(v.x, v.y, v.z); }
Vec3 toVec3(const dvec3& v) { return Vec3{float(v.x), float(v.y), float(v.z)}; }
dvec3 column(const Transform& t, int c) {
    return dvec3(t.m[4 * c], t.m[4 * c + 1], t.m[4 * c + 2]);
}
dvec3 normalizeOr(const dvec3& v, const dvec3& fallback) {
    const double l = glm::length(v);
    return l > 1e-20 ? v / l : fallback;
}

// A surface swept along +Y: rows at v = r/rows with half-width halfWidth(v) (a row of zero
// width is one vertex, for pointed tips) and height z(x, v) for curl and cupping.
SurfaceMesh sweptSurface(int rows, int columns, double maxHalfWidth,
                         const std::function<double(double)>& halfWidth,
                         const std::function<double(double, double)>& height) {
    SurfaceMesh m;
    std::vector<uint32_t> rowStart, rowSize;
    for (int r = 0; r <= rows; ++r) {
        const double v = double(r) / rows;
        const double w = halfWidth(v);
        rowStart.push_back(uint32_t(m.positions.size()));
        const int count = w > 0 ? columns : 1;
        rowSize.push_back(uint32_t(count));
        for (int c = 0; c < count; ++c) {
            const double x = count == 1 ? 0.0 : w * (2.0 * c / (count - 1) - 1);
            m.positions.push_back(Vec3{float(x), float(v), float(height(x, v))});
            m.uvs.push_back({float(0.5 + 0.5 * x / maxHalfWidth), float(v)});
        }
    }
    for (int r = 0; r < rows; ++r) {
        const uint32_t a = rowStart[r], b = rowStart[r + 1];
        if (rowSize[r] > 1 && rowSize[r + 1] > 1) {
            for (uint32_t c = 0; c + 1 < rowSize[r]; ++c)
                m.indices.insert(m.indices.end(),
                                 {a + c, a + c + 1, b + c + 1, a + c, b + c + 1, b + c});
        } else if (rowSize[r] > 1) {  // narrowing to a point
            for (uint32_t c = 0; c + 1 < rowSize[r]; ++c)
                m.indices.insert(m.indices.end(), {a + c, a + c + 1, b});
        } else if (rowSize[r + 1] > 1) {  // widening from a point
            for (uint32_t c = 0; c + 1 < rowSize[r + 1]; ++c)
                m.indices.insert(m.indices.end(), {a, b + c + 1, b + c});
        }
    }
    return m;
}

struct Surfaces {
    SurfaceMesh leaf, petal, blade;
    Surfaces() {
        // Leaf: a short petiole width, widest just below the middle, a pointed tip; folded
        // slightly along the midrib and curling down toward the tip.
        leaf = sweptSurface(
            8, 5, 0.25,
            [](double v) {
                return v >= 1 ? 0.0
                              : 0.02 + 0.23 * std::pow(std::sin(M_PI * std::pow(v, 0.8)), 0.9);
            },
            [](double x, double v) { return 0.2 * std::abs(x) - 0.12 * v * v; });
        // Petal: narrow claw at the base, broad rounded blade, cupped upward across.
        petal = sweptSurface(
            6, 7, 0.35,
            [](double v) {
                return 0.04 + 0.31 * std::sin(M_PI * std::min(1.0, 0.15 + 0.85 * v) * 0.95);
            },
            [](double x, double v) { return 0.6 * x * x + 0.05 * v; });
        // Blade: a flat grass blade tapering to a point, one unit long and 0.08 wide.
        blade = sweptSurface(
            6, 2, 0.04, [](double v) { return v >= 1 ? 0.0 : 0.04 * (1 - v * v); },
            [](double, double) { return 0.0; });
    }
};

const Surfaces& surfaces() {
    static const Surfaces s;
    return s;
}

// Appends the vertices and triangles of one organ side by side.
struct Builder {
    SkinnedMesh& mesh;
    std::array<uint16_t, 4> joints;
    uint16_t material;

    uint32_t vertex(const dvec3& p, const dvec3& n, std::array<float, 2> uv) {
        mesh.positions.push_back(toVec3(p));
        mesh.normals.push_back(toVec3(n));
        mesh.uvs.push_back(uv);
        mesh.joints.push_back(joints);
        mesh.weights.push_back({1, 0, 0, 0});
        return uint32_t(mesh.positions.size() - 1);
    }
    void triangle(uint32_t a, uint32_t b, uint32_t c) {
        mesh.indices.insert(mesh.indices.end(), {a, b, c});
        mesh.triangleMaterial.push_back(material);
    }
};

// Copies the vertices [firstVertex, end) and triangles [firstIndex, end) as a back side:
// reversed winding, reversed normals, both sides pushed apart along their normals.
void addBackSide(SkinnedMesh& mesh, uint32_t firstVertex, size_t firstIndex, double separation) {
    const uint32_t vertexEnd = uint32_t(mesh.positions.size());
    const size_t indexEnd = mesh.indices.size();
    const uint32_t shift = vertexEnd - firstVertex;
    for (uint32_t v = firstVertex; v < vertexEnd; ++v) {
        const dvec3 n = toD(mesh.normals[v]);
        const dvec3 p = toD(mesh.positions[v]);
        mesh.positions[v] = toVec3(p + 0.5 * separation * n);
        mesh.positions.push_back(toVec3(p - 0.5 * separation * n));
        mesh.normals.push_back(toVec3(-n));
        mesh.uvs.push_back(mesh.uvs[v]);
        mesh.joints.push_back(mesh.joints[v]);
        mesh.weights.push_back(mesh.weights[v]);
    }
    for (size_t t = firstIndex; t < indexEnd; t += 3) {
        mesh.indices.insert(
            mesh.indices.end(),
            {mesh.indices[t] + shift, mesh.indices[t + 2] + shift, mesh.indices[t + 1] + shift});
        mesh.triangleMaterial.push_back(mesh.triangleMaterial[t / 3]);
    }
}

// Area-weighted smooth normals over one organ's vertices and triangles.
void smoothNormals(SkinnedMesh& mesh, uint32_t firstVertex, size_t firstIndex, const dvec3& up) {
    std::vector<dvec3> sum(mesh.positions.size() - firstVertex, dvec3(0));
    for (size_t t = firstIndex; t < mesh.indices.size(); t += 3) {
        const uint32_t a = mesh.indices[t], b = mesh.indices[t + 1], c = mesh.indices[t + 2];
        const dvec3 pa = toD(mesh.positions[a]);
        const dvec3 n = glm::cross(toD(mesh.positions[b]) - pa, toD(mesh.positions[c]) - pa);
        sum[a - firstVertex] += n, sum[b - firstVertex] += n, sum[c - firstVertex] += n;
    }
    for (size_t i = 0; i < sum.size(); ++i)
        mesh.normals[firstVertex + i] = toVec3(normalizeOr(sum[i], up));
}

double extent(const SkinnedMesh& mesh, uint32_t firstVertex) {
    dvec3 lo(1e300), hi(-1e300);
    for (uint32_t v = firstVertex; v < mesh.positions.size(); ++v) {
        lo = glm::min(lo, toD(mesh.positions[v]));
        hi = glm::max(hi, toD(mesh.positions[v]));
    }
    return mesh.positions.size() > firstVertex ? glm::length(hi - lo) : 0.0;
}

}  // namespace

const SurfaceMesh* findSurface(std::string_view name) {
    const Surfaces& s = surfaces();
    if (name == "leaf" || name == "l") return &s.leaf;
    if (name == "petal" || name == "p") return &s.petal;
    if (name == "blade" || name == "b") return &s.blade;
    return nullptr;
}

std::vector<std::string_view> surfaceNames() { return {"leaf", "petal", "blade"}; }

SkinnedMesh buildOrgans(const Plant& plant, const OrganOptions& options) {
    const Organs& organs = plant.organs;
    SkinnedMesh mesh;
    const std::vector<uint16_t> joint = jointIndices(plant.skeleton);
    for (size_t o = 0; o < organs.size(); ++o) {
        const Transform frame = toMatrix(organs.frame[o]);
        const dvec3 origin = column(frame, 3), ax = column(frame, 0), ay = column(frame, 1),
                    az = column(frame, 2);
        auto place = [&](const dvec3& p) { return origin + p.x * ax + p.y * ay + p.z * az; };
        const int32_t bone = organs.bone[o];
        const uint16_t j = bone >= 0 && size_t(bone) < joint.size() ? joint[bone] : 0;
        Builder out{mesh, {j, 0, 0, 0}, organs.material[o]};
        const uint32_t firstVertex = uint32_t(mesh.positions.size());
        const size_t firstIndex = mesh.indices.size();
        const Vec3 scale = organs.scale[o];
        bool flat = true;

        switch (organs.kind[o]) {
            case OrganKind::Polygon: {
                const uint32_t begin = organs.vertexStart[o], end = organs.vertexStart[o + 1];
                std::vector<Vec3> polygon(organs.polygonVertices.begin() + begin,
                                          organs.polygonVertices.begin() + end);
                const std::vector<uint32_t> tris = triangulatePolygon(polygon);
                if (tris.empty()) break;
                dvec3 normal(0);  // Newell's, as triangulatePolygon winds the triangles
                for (size_t i = 0; i < polygon.size(); ++i)
                    normal += glm::cross(toD(polygon[i]), toD(polygon[(i + 1) % polygon.size()]));
                normal = normalizeOr(normal, az);
                double u0 = 1e300, u1 = -1e300, v0 = 1e300, v1 = -1e300;
                for (const Vec3& p : polygon) {
                    const dvec3 d = toD(p) - origin;
                    u0 = std::min(u0, glm::dot(d, ax)), u1 = std::max(u1, glm::dot(d, ax));
                    v0 = std::min(v0, glm::dot(d, ay)), v1 = std::max(v1, glm::dot(d, ay));
                }
                const double du = u1 > u0 ? u1 - u0 : 1, dv = v1 > v0 ? v1 - v0 : 1;
                for (const Vec3& p : polygon) {
                    const dvec3 d = toD(p) - origin;
                    out.vertex(
                        toD(p), normal,
                        {float((glm::dot(d, ax) - u0) / du), float((glm::dot(d, ay) - v0) / dv)});
                }
                for (size_t t = 0; t < tris.size(); t += 3)
                    out.triangle(firstVertex + tris[t], firstVertex + tris[t + 1],
                                 firstVertex + tris[t + 2]);
                break;
            }
            case OrganKind::Sphere: {
                flat = false;
                const double r = 0.5 * scale.x;
                const int slices = std::max(3, options.sphereSlices);
                const int stacks = std::max(2, options.sphereStacks);
                for (int i = 0; i <= stacks; ++i) {
                    const double phi = M_PI * i / stacks;
                    for (int j = 0; j <= slices; ++j) {
                        const double theta = 2 * M_PI * j / slices;
                        const dvec3 local(std::sin(phi) * std::cos(theta), std::cos(phi),
                                          std::sin(phi) * std::sin(theta));
                        const dvec3 n = local.x * ax + local.y * ay + local.z * az;
                        out.vertex(origin + r * n, n,
                                   {float(j) / slices, 1.0f - float(i) / stacks});
                    }
                }
                const uint32_t row = uint32_t(slices + 1);
                for (int i = 0; i < stacks; ++i) {
                    for (int j = 0; j < slices; ++j) {
                        const uint32_t a = firstVertex + i * row + j, b = a + 1, d = a + row,
                                       c = d + 1;
                        if (i > 0) out.triangle(a, b, d);  // the poles' quads are triangles
                        if (i + 1 < stacks) out.triangle(b, c, d);
                    }
                }
                break;
            }
            case OrganKind::Disc: {
                const double r = 0.5 * scale.x;
                const int sides = std::max(3, options.discSides);
                const uint32_t centre = out.vertex(origin, az, {0.5f, 0.5f});
                for (int j = 0; j < sides; ++j) {
                    const double theta = 2 * M_PI * j / sides;
                    const double c = std::cos(theta), s = std::sin(theta);
                    out.vertex(place(dvec3(r * c, r * s, 0)), az,
                               {float(0.5 + 0.5 * c), float(0.5 + 0.5 * s)});
                }
                for (int j = 0; j < sides; ++j)
                    out.triangle(centre, centre + 1 + j, centre + 1 + (j + 1) % sides);
                break;
            }
            case OrganKind::Surface: {
                const SurfaceMesh* surface = nullptr;
                if (organs.surface[o] < plant.surfaceNames.size())
                    surface = findSurface(plant.surfaceNames[organs.surface[o]]);
                if (!surface) surface = &surfaces().leaf;
                for (size_t v = 0; v < surface->positions.size(); ++v) {
                    const Vec3& p = surface->positions[v];
                    out.vertex(place(dvec3(p.x * scale.x, p.y * scale.y, p.z * scale.z)), az,
                               surface->uvs[v]);
                }
                for (size_t t = 0; t < surface->indices.size(); t += 3)
                    out.triangle(firstVertex + surface->indices[t],
                                 firstVertex + surface->indices[t + 1],
                                 firstVertex + surface->indices[t + 2]);
                smoothNormals(mesh, firstVertex, firstIndex, az);
                break;
            }
        }
        if (flat && options.twoSided && mesh.positions.size() > firstVertex)
            addBackSide(mesh, firstVertex, firstIndex,
                        options.sideSeparation * extent(mesh, firstVertex));
    }
    return mesh;
}

}  // namespace sylva::turtle
