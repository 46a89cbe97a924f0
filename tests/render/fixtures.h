#pragma once
// Hand-built meshes with known silhouettes for the analytic render tests.

#include <cmath>

#include "turtle/plant.h"

namespace sylva::render::test {

/// A closed cylinder along +Y from y0 to y0 + length, radius r, `sides` facets, flat caps,
/// centred on (cx, cz); every vertex bound to bone 0, outward normals. (The renderer turns
/// geometric normals toward the viewer, so the winding only needs to be consistent.)
inline turtle::SkinnedMesh cylinder(float r, float length, int sides = 96, float y0 = 0,
                                    float cx = 0, float cz = 0) {
    turtle::SkinnedMesh m;
    const float kPi = 3.14159265358979f;
    auto add = [&](turtle::Vec3 p, turtle::Vec3 n) {
        m.positions.push_back(p);
        m.normals.push_back(n);
        m.uvs.push_back({0, 0});
        m.joints.push_back({0, 0, 0, 0});
        m.weights.push_back({1, 0, 0, 0});
        return static_cast<uint32_t>(m.positions.size() - 1);
    };
    auto tri = [&](uint32_t a, uint32_t b, uint32_t c) {
        m.indices.insert(m.indices.end(), {a, b, c});
        m.triangleMaterial.push_back(0);
    };
    std::vector<uint32_t> lo, hi, capLo, capHi;
    for (int i = 0; i < sides; ++i) {
        const float a = 2 * kPi * i / sides;
        const float x = std::cos(a), z = std::sin(a);
        lo.push_back(add({cx + r * x, y0, cz + r * z}, {x, 0, z}));
        hi.push_back(add({cx + r * x, y0 + length, cz + r * z}, {x, 0, z}));
        capLo.push_back(add({cx + r * x, y0, cz + r * z}, {0, -1, 0}));
        capHi.push_back(add({cx + r * x, y0 + length, cz + r * z}, {0, 1, 0}));
    }
    const uint32_t cLo = add({cx, y0, cz}, {0, -1, 0});
    const uint32_t cHi = add({cx, y0 + length, cz}, {0, 1, 0});
    for (int i = 0; i < sides; ++i) {
        const int j = (i + 1) % sides;
        tri(lo[i], hi[i], hi[j]);
        tri(lo[i], hi[j], lo[j]);
        tri(cHi, capHi[j], capHi[i]);
        tri(cLo, capLo[i], capLo[j]);
    }
    return m;
}

}  // namespace sylva::render::test
