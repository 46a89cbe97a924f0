#pragma once
// Hand-built cages, skeletons and meshes for the subdivision and export tests, so they do
// not depend on the turtle or the tube builder.

#include <cmath>
#include <numbers>

#include "turtle/plant.h"

namespace sylva::turtle::testing {

/// The unit cube [0,1]^3: vertex i at (i&1, (i>>1)&1, (i>>2)&1), six quads wound
/// counter-clockwise seen from outside, every vertex bound to bone 0 with weight 1, no UVs.
inline Cage unitCube() {
    Cage c;
    for (int i = 0; i < 8; ++i)
        c.positions.push_back({float(i & 1), float((i >> 1) & 1), float((i >> 2) & 1)});
    c.faceIndices = {0, 2, 3, 1, 4, 5, 7, 6, 0, 1, 5, 4, 2, 6, 7, 3, 0, 4, 6, 2, 1, 3, 7, 5};
    c.faceSize.assign(6, 4);
    c.faceMaterial.assign(6, 0);
    c.joints.assign(8, {0, 0, 0, 0});
    c.weights.assign(8, {1, 0, 0, 0});
    return c;
}

/// A closed tube along +Y: `rings` rings of `sides` vertices (radius `radius`, ring r at
/// y = r * segment), u = k / sides around, v = y along, closed by one n-gon cap at each end.
/// Ring r's vertices are bound to bone min(r, rings-2) with weight 1 - t and to the next
/// bone with t, blending over the middle rings; material 1 on the sides, 2 on the caps.
inline Cage tube(int sides, int rings, float radius = 0.1f, float segment = 1.0f) {
    Cage c;
    const int bones = rings - 1;
    for (int r = 0; r < rings; ++r)
        for (int k = 0; k < sides; ++k) {
            const float a = 2 * std::numbers::pi_v<float> * float(k) / float(sides);
            c.positions.push_back({radius * std::cos(a), float(r) * segment, -radius * std::sin(a)});
            c.uvs.push_back({float(k) / float(sides), float(r) * segment});
            // Ring r sits at the joint between bone r-1 and bone r.
            if (r == 0) {
                c.joints.push_back({0, 0, 0, 0});
                c.weights.push_back({1, 0, 0, 0});
            } else if (r == rings - 1) {
                c.joints.push_back({uint16_t(bones - 1), 0, 0, 0});
                c.weights.push_back({1, 0, 0, 0});
            } else {
                c.joints.push_back({uint16_t(r - 1), uint16_t(r), 0, 0});
                c.weights.push_back({0.5f, 0.5f, 0, 0});
            }
        }
    // Sides: counter-clockwise seen from outside (k increases counter-clockwise seen
    // from +Y, so (k, k+1, k+1 above, k above) faces outward).
    for (int r = 0; r + 1 < rings; ++r)
        for (int k = 0; k < sides; ++k) {
            const uint32_t a = uint32_t(r * sides + k), b = uint32_t(r * sides + (k + 1) % sides);
            c.faceIndices.insert(c.faceIndices.end(), {a, b, b + uint32_t(sides), a + uint32_t(sides)});
            c.faceSize.push_back(4);
            c.faceMaterial.push_back(1);
        }
    // Caps: the bottom one seen from -Y, the top one seen from +Y.
    for (int k = sides - 1; k >= 0; --k) c.faceIndices.push_back(uint32_t(k));
    c.faceSize.push_back(uint32_t(sides));
    c.faceMaterial.push_back(2);
    for (int k = 0; k < sides; ++k) c.faceIndices.push_back(uint32_t((rings - 1) * sides + k));
    c.faceSize.push_back(uint32_t(sides));
    c.faceMaterial.push_back(2);
    return c;
}

/// A chain of `bones` bones along +Y, each `segment` long, the first at the origin.
inline Plant chainPlant(int bones, float segment = 1.0f) {
    Plant p;
    Skeleton& s = p.skeleton;
    for (int b = 0; b < bones; ++b) {
        s.parent.push_back(b - 1);
        Rigid world;
        world.translation.y = float(b) * segment;
        s.restWorld.push_back(world);
        s.length.push_back(segment);
        s.radiusBase.push_back(0.1f);
        s.radiusTip.push_back(0.1f);
        s.order.push_back(0);
        s.depth.push_back(uint32_t(b));
        s.material.push_back(1);
        s.module.push_back(uint32_t(b));
    }
    p.boundsMin = {-0.1f, 0, -0.1f};
    p.boundsMax = {0.1f, float(bones) * segment, 0.1f};
    return p;
}

/// A two-sided square leaf (two triangles each side) at height y, bound rigidly to `bone`.
inline SkinnedMesh leafMesh(float y, uint16_t bone, uint16_t material) {
    SkinnedMesh m;
    const Vec3 corners[4] = {{0, y, 0}, {0.5f, y, 0}, {0.5f, y + 0.5f, 0}, {0, y + 0.5f, 0}};
    for (int side = 0; side < 2; ++side)
        for (int i = 0; i < 4; ++i) {
            m.positions.push_back(corners[i]);
            m.normals.push_back({0, 0, side == 0 ? 1.0f : -1.0f});
            m.uvs.push_back({float(i == 1 || i == 2), float(i >= 2)});
            m.joints.push_back({bone, 0, 0, 0});
            m.weights.push_back({1, 0, 0, 0});
        }
    m.indices = {0, 1, 2, 0, 2, 3, 4, 6, 5, 4, 7, 6};
    m.triangleMaterial.assign(4, material);
    return m;
}

}  // namespace sylva::turtle::testing
