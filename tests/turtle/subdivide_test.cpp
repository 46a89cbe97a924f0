// Catmull-Clark refinement of hand-built cages: counts, positions against hand computation,
// closedness, influences through refinement, the UV seam, and the stencils on posed cages.

#include "turtle/subdivide.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <map>
#include <tuple>

#include "tests/turtle/cage_fixtures.h"

namespace sylva::turtle {
namespace {

using testing::tube;
using testing::unitCube;

Refinement build(const Cage& c, int level) {
    lsys::Result<Refinement> r = buildRefinement(c, level);
    EXPECT_TRUE(r.ok()) << (r.diagnostics.empty() ? "" : r.diagnostics[0].message);
    return r.ok() ? std::move(*r.value) : Refinement();
}

/// Vertices welded by exact position (the seam's duplicates share a position).
std::vector<uint32_t> weld(const SkinnedMesh& m, size_t* unique = nullptr) {
    std::map<std::tuple<float, float, float>, uint32_t> ids;
    std::vector<uint32_t> out;
    for (const Vec3& p : m.positions)
        out.push_back(ids.emplace(std::make_tuple(p.x, p.y, p.z), uint32_t(ids.size()))
                          .first->second);
    if (unique) *unique = ids.size();
    return out;
}

/// Every undirected edge in exactly two triangles, with opposite directions (closed,
/// consistently oriented 2-manifold), after welding the seam.
void expectClosedManifold(const SkinnedMesh& m) {
    std::vector<uint32_t> id = weld(m);
    std::map<std::pair<uint32_t, uint32_t>, int> directed;
    for (size_t t = 0; t < m.triangleCount(); ++t)
        for (int k = 0; k < 3; ++k) {
            uint32_t a = id[m.indices[3 * t + k]], b = id[m.indices[3 * t + (k + 1) % 3]];
            ASSERT_NE(a, b) << "degenerate triangle " << t;
            ++directed[{a, b}];
        }
    for (const auto& [e, n] : directed) {
        EXPECT_EQ(n, 1) << "edge " << e.first << "-" << e.second << " used " << n << " times";
        auto back = directed.find({e.second, e.first});
        EXPECT_TRUE(back != directed.end() && back->second == 1)
            << "edge " << e.first << "-" << e.second << " has no opposite";
    }
}

void expectInfluencesValid(const SkinnedMesh& m, float tol = 1e-6f) {
    for (size_t v = 0; v < m.vertexCount(); ++v) {
        float sum = 0;
        for (int j = 0; j < 4; ++j) {
            EXPECT_GE(m.weights[v][j], 0.0f);
            EXPECT_LE(m.weights[v][j], 1.0f);
            sum += m.weights[v][j];
        }
        EXPECT_NEAR(sum, 1.0f, tol) << "vertex " << v;
    }
}

TEST(Subdivide, CubeLevel1Has26VerticesAnd24Quads) {
    Cage c = unitCube();
    Refinement r = build(c, 1);
    SkinnedMesh m = refine(c, r);
    EXPECT_EQ(m.vertexCount(), 26u);
    EXPECT_EQ(m.triangleCount(), 48u);  // 24 quads, 2 triangles each
    EXPECT_EQ(r.refinedTriangleCount(), 48u);
    EXPECT_EQ(refinedTriangleCount(c, 1), 48u);
    expectClosedManifold(m);
}

TEST(Subdivide, CubeLevel1PointsMatchCatmullClarkByHand) {
    // Corner (valence 3): (Q + 2R) / 3 with Q the mean of the face points (1/3,1/3,1/3)
    // and R the mean of the edge midpoints (1/6,1/6,1/6): (2/9, 2/9, 2/9).
    // Edge 0-1: mean of its ends and its two face points: (1/2, 1/8, 1/8).
    // Face -z: its centroid (1/2, 1/2, 0).
    Cage c = unitCube();
    SkinnedMesh m = refine(c, build(c, 1));
    auto has = [&](Vec3 q) {
        return std::any_of(m.positions.begin(), m.positions.end(), [&](const Vec3& p) {
            return std::abs(p.x - q.x) < 1e-6f && std::abs(p.y - q.y) < 1e-6f &&
                   std::abs(p.z - q.z) < 1e-6f;
        });
    };
    EXPECT_TRUE(has({2.f / 9, 2.f / 9, 2.f / 9}));
    EXPECT_TRUE(has({7.f / 9, 7.f / 9, 7.f / 9}));
    EXPECT_TRUE(has({0.5f, 0.125f, 0.125f}));
    EXPECT_TRUE(has({0.5f, 0.5f, 0.0f}));
}

TEST(Subdivide, CubeLevel0IsTheTriangulatedCage) {
    Cage c = unitCube();
    SkinnedMesh m = refine(c, build(c, 0));
    EXPECT_EQ(m.vertexCount(), 8u);
    EXPECT_EQ(m.triangleCount(), 12u);
    expectClosedManifold(m);
    // Flat faces: a corner's normal is the mean of its three face normals.
    const float s = 1.0f / std::sqrt(3.0f);
    EXPECT_NEAR(m.normals[0].x, -s, 1e-6f);
    EXPECT_NEAR(m.normals[7].z, s, 1e-6f);
}

TEST(Subdivide, CountsFollowTheFaceSizes) {
    Cage c = tube(8, 5);
    for (int level = 0; level <= kMaxSubdivisionLevel; ++level) {
        Refinement r = build(c, level);
        EXPECT_EQ(r.refinedTriangleCount(), refinedTriangleCount(c, level)) << level;
    }
    // Sides 32 quads, two octagon caps: level 2 has 32*16 + 2*8*4 quads.
    EXPECT_EQ(refinedTriangleCount(c, 2), 2u * (32 * 16 + 2 * 8 * 4));
}

TEST(Subdivide, LimitPositionsStayInsideTheCageHull) {
    Cage c = unitCube();
    for (int level = 1; level <= 3; ++level) {
        SkinnedMesh m = refine(c, build(c, level));
        float lo = 1, hi = 0;
        for (const Vec3& p : m.positions)
            for (float x : {p.x, p.y, p.z}) lo = std::min(lo, x), hi = std::max(hi, x);
        EXPECT_GE(lo, 0.0f) << level;
        EXPECT_LE(hi, 1.0f) << level;
        // Level 1 keeps the face points on the faces; from level 2 on every point lies
        // strictly inside (each is a positive blend including points off the faces).
        if (level >= 2) {
            EXPECT_GT(lo, 0.0f) << level;
            EXPECT_LT(hi, 1.0f) << level;
        }
    }
}

TEST(Subdivide, TubeStaysClosedAndManifoldAtEveryLevel) {
    Cage c = tube(8, 4);
    for (int level = 0; level <= 3; ++level) {
        SkinnedMesh m = refine(c, build(c, level));
        SCOPED_TRACE(level);
        expectClosedManifold(m);
        // Normals point away from the axis on the sides (outward winding).
        for (size_t v = 0; v < m.vertexCount(); ++v) {
            const Vec3 p = m.positions[v], n = m.normals[v];
            if (p.y > 0.5f && p.y < 2.5f) {
                EXPECT_GT(p.x * n.x + p.z * n.z, 0.0f) << v;
            }
            EXPECT_NEAR(n.x * n.x + n.y * n.y + n.z * n.z, 1.0f, 1e-5f);
        }
    }
}

TEST(Subdivide, OneBoneWithWeightOneRefinesToWeightOneEverywhere) {
    Cage c = tube(6, 3);
    for (auto& j : c.joints) j = {3, 0, 0, 0};
    for (auto& w : c.weights) w = {1, 0, 0, 0};
    SkinnedMesh m = refine(c, build(c, 2));
    for (size_t v = 0; v < m.vertexCount(); ++v) {
        EXPECT_EQ(m.joints[v][0], 3);
        EXPECT_EQ(m.weights[v][0], 1.0f);
        EXPECT_EQ(m.weights[v][1] + m.weights[v][2] + m.weights[v][3], 0.0f);
    }
}

TEST(Subdivide, InfluencesStayAtMostFourAndSumToOne) {
    // Every cube corner i has four bones (i, 8+i, 16+i, 24+i) weighted .4 .3 .2 .1: a face
    // point mixes 16 influences and keeps the four .1's of the corners' first bones.
    Cage c = unitCube();
    for (uint16_t i = 0; i < 8; ++i) {
        c.joints[i] = {i, uint16_t(8 + i), uint16_t(16 + i), uint16_t(24 + i)};
        c.weights[i] = {0.4f, 0.3f, 0.2f, 0.1f};
    }
    for (int level = 1; level <= 3; ++level) {
        SkinnedMesh m = refine(c, build(c, level));
        expectInfluencesValid(m);
        for (size_t v = 0; v < m.vertexCount(); ++v)
            for (int j = 1; j < 4; ++j)
                if (m.weights[v][j] > 0) {
                    EXPECT_LE(m.weights[v][j], m.weights[v][j - 1]);
                    EXPECT_NE(m.joints[v][j], m.joints[v][j - 1]);
                }
    }
    SkinnedMesh m = refine(c, build(c, 1));
    // The -z face's point (1/2, 1/2, 0): corners 0, 1, 2, 3 each with bone i at .4 / 4.
    for (size_t v = 0; v < m.vertexCount(); ++v) {
        const Vec3 p = m.positions[v];
        if (std::abs(p.x - 0.5f) < 1e-6f && std::abs(p.y - 0.5f) < 1e-6f && p.z == 0.0f) {
            std::array<uint16_t, 4> j = m.joints[v];
            std::sort(j.begin(), j.end());
            EXPECT_EQ(j, (std::array<uint16_t, 4>{0, 1, 2, 3}));
            for (float w : m.weights[v]) EXPECT_NEAR(w, 0.25f, 1e-6f);
        }
    }
}

TEST(Subdivide, TubeInfluencesBlendAcrossTheJoints) {
    Cage c = tube(8, 4);
    SkinnedMesh m = refine(c, build(c, 2));
    expectInfluencesValid(m);
    // Varying (bilinear) interpolation: halfway between the ring at y=1 (bones 0 and 1, half
    // each) and the ring at y=0 (bone 0): bone 0 at 3/4.
    for (size_t v = 0; v < m.vertexCount(); ++v) {
        if (std::abs(m.uvs[v][1] - 0.5f) > 1e-5f) continue;
        EXPECT_EQ(m.joints[v][0], 0);
        EXPECT_NEAR(m.weights[v][0], 0.75f, 1e-5f);
    }
}

TEST(Subdivide, UvSeamSplitsVerticesAndNoTriangleWrapsAround) {
    Cage c = tube(8, 3);
    SkinnedMesh m = refine(c, build(c, 2));
    size_t unique = 0;
    weld(m, &unique);
    EXPECT_GT(m.vertexCount(), unique);  // the seam's vertices appear twice
    bool sawZero = false, sawOne = false;
    for (const auto& uv : m.uvs) {
        EXPECT_GE(uv[0], -1e-6f);
        EXPECT_LE(uv[0], 1.0f + 1e-6f);
        sawZero |= std::abs(uv[0]) < 1e-6f;
        sawOne |= std::abs(uv[0] - 1.0f) < 1e-6f;
    }
    EXPECT_TRUE(sawZero);
    EXPECT_TRUE(sawOne);
    for (size_t t = 0; t < m.triangleCount(); ++t) {
        if (m.triangleMaterial[t] != 1) continue;  // the caps' UVs are degenerate by nature
        float lo = 2, hi = -1;
        for (int k = 0; k < 3; ++k) {
            float u = m.uvs[m.indices[3 * t + k]][0];
            lo = std::min(lo, u), hi = std::max(hi, u);
        }
        EXPECT_LT(hi - lo, 0.2f) << "triangle " << t;
    }
    // Away from the caps v follows the height (Catmull-Clark reproduces the cage's linear
    // v and, on a straight tube, its linear heights).
    Cage longer = tube(8, 6);
    SkinnedMesh l = refine(longer, build(longer, 2));
    for (size_t v = 0; v < l.vertexCount(); ++v) {
        if (l.positions[v].y > 1.0f && l.positions[v].y < 4.0f) {
            EXPECT_NEAR(l.uvs[v][1], l.positions[v].y, 1e-5f) << v;
        }
    }
}

TEST(Subdivide, TrianglesKeepTheirCageFaceMaterial) {
    Cage c = tube(8, 3);
    SkinnedMesh m = refine(c, build(c, 2));
    size_t sides = 0, caps = 0;
    for (uint16_t mat : m.triangleMaterial) (mat == 1 ? sides : caps)++;
    EXPECT_EQ(sides, 16u * 16 * 2);
    EXPECT_EQ(caps, 2u * 8 * 4 * 2);
}

TEST(Subdivide, ApplyStencilsOfTheRestCageEqualsRefine) {
    Cage c = tube(8, 4);
    Refinement r = build(c, 2);
    SkinnedMesh m = refine(c, r);
    ASSERT_EQ(r.refinedVertexCount(), m.vertexCount());
    ASSERT_EQ(r.cageVertexCount(), c.vertexCount());
    std::vector<Vec3> out(r.refinedVertexCount());
    applyStencils(r, c.positions.data(), out.data());
    for (size_t v = 0; v < out.size(); ++v) {
        EXPECT_EQ(out[v].x, m.positions[v].x);
        EXPECT_EQ(out[v].y, m.positions[v].y);
        EXPECT_EQ(out[v].z, m.positions[v].z);
    }
}

TEST(Subdivide, StencilsCommuteWithARigidMotionOfTheCage) {
    // Stencil weights sum to 1, so refining a rotated and translated cage rotates and
    // translates the refined mesh (to float rounding, 1e-5 here).
    Cage c = tube(8, 4);
    Refinement r = build(c, 2);
    SkinnedMesh m = refine(c, r);
    const float a = 0.7f, ca = std::cos(a), sa = std::sin(a);
    auto move = [&](Vec3 p) { return Vec3{ca * p.x - sa * p.y + 3, sa * p.x + ca * p.y - 1, p.z + 2}; };
    std::vector<Vec3> posed(c.positions.size()), out(r.refinedVertexCount());
    std::transform(c.positions.begin(), c.positions.end(), posed.begin(), move);
    applyStencils(r, posed.data(), out.data());
    for (size_t v = 0; v < out.size(); ++v) {
        Vec3 q = move(m.positions[v]);
        EXPECT_NEAR(out[v].x, q.x, 1e-5f);
        EXPECT_NEAR(out[v].y, q.y, 1e-5f);
        EXPECT_NEAR(out[v].z, q.z, 1e-5f);
    }
}

TEST(Subdivide, BadCagesGiveMessages) {
    Cage c = unitCube();
    c.faceIndices[5] = 99;
    lsys::Result<Refinement> r = buildRefinement(c, 2);
    ASSERT_FALSE(r.ok());
    EXPECT_NE(r.diagnostics[0].message.find("past the 8 vertices"), std::string::npos)
        << r.diagnostics[0].message;

    Cage d = unitCube();
    d.faceSize[0] = 5;
    r = buildRefinement(d, 1);
    ASSERT_FALSE(r.ok());
    EXPECT_NE(r.diagnostics[0].message.find("add up to"), std::string::npos);

    r = buildRefinement(unitCube(), 5);
    ASSERT_FALSE(r.ok());
    EXPECT_NE(r.diagnostics[0].message.find("outside 0..4"), std::string::npos);

    Cage e = unitCube();
    e.weights.pop_back();
    EXPECT_FALSE(buildRefinement(e, 1).ok());
}

}  // namespace
}  // namespace sylva::turtle
