// buildTubes (closed manifold tubes, volumes, rotation-minimising frames, skin weights),
// computeSmoothNormals and buildOrgans, on plants built by hand.

#include "turtle/tubes.h"

#include <gtest/gtest.h>

#include <cmath>
#include <glm/geometric.hpp>
#include <glm/gtc/matrix_transform.hpp>
#include <glm/mat4x4.hpp>
#include <map>
#include <set>
#include <utility>

#include "lsystem/derive.h"
#include "lsystem/grammar.h"
#include "lsystem/parse.h"
#include "turtle/organs.h"
#include "turtle/skeleton.h"
#include "turtle/triangulate.h"
#include "turtle/turtle.h"

namespace sylva::turtle {
namespace {

using glm::dmat4;
using glm::dvec3;
using glm::dvec4;

dvec3 d3(const Vec3& v) { return dvec3(v.x, v.y, v.z); }

dmat4 toMat(const Transform& t) {
    dmat4 m;
    for (int c = 0; c < 4; ++c)
        for (int r = 0; r < 4; ++r) m[c][r] = t.m[4 * c + r];
    return m;
}

Transform toTransform(const dmat4& m) {
    Transform t;
    for (int c = 0; c < 4; ++c)
        for (int r = 0; r < 4; ++r) t.m[4 * c + r] = float(m[c][r]);
    return t;
}

// A bone frame: +Y along `heading`, +X the part of `xHint` across it (of +Z when `xHint` is
// along the heading), +Z = X x Y.
dmat4 boneFrame(dvec3 base, dvec3 heading, dvec3 xHint) {
    const dvec3 y = glm::normalize(heading);
    dvec3 across = xHint - glm::dot(xHint, y) * y;
    if (glm::length(across) < 1e-9) across = dvec3(0, 0, 1) - y.z * y;
    const dvec3 x = glm::normalize(across);
    const dvec3 z = glm::cross(x, y);
    dmat4 m(1.0);
    m[0] = dvec4(x, 0), m[1] = dvec4(y, 0), m[2] = dvec4(z, 0), m[3] = dvec4(base, 1);
    return m;
}

// Appends a bone to a hand-built skeleton, filling every array as the turtle would.
int addBone(Plant& plant, int parent, dvec3 base, dvec3 tip, double rBase, double rTip, int order,
            int material = 0, dvec3 xHint = dvec3(1, 0, 0)) {
    Skeleton& s = plant.skeleton;
    const dmat4 world = boneFrame(base, tip - base, xHint);
    s.parent.push_back(parent);
    s.restWorld.push_back(toRigid(toTransform(world)));
    s.length.push_back(float(glm::length(tip - base)));
    s.radiusBase.push_back(float(rBase));
    s.radiusTip.push_back(float(rTip));
    s.order.push_back(uint16_t(order));
    s.depth.push_back(parent < 0 ? 0 : s.depth[parent] + 1);
    s.material.push_back(uint16_t(material));
    s.module.push_back(uint32_t(s.parent.size()));
    return int(s.parent.size()) - 1;
}

// A straight vertical chain of `n` bones of length `len` from the origin.
Plant straightChain(int n, double len, double rBase, double rTip) {
    Plant plant;
    for (int i = 0; i < n; ++i) {
        const double r0 = rBase + (rTip - rBase) * i / n, r1 = rBase + (rTip - rBase) * (i + 1) / n;
        addBone(plant, i - 1, dvec3(0, i * len, 0), dvec3(0, (i + 1) * len, 0), r0, r1, 0);
    }
    return plant;
}

std::vector<uint32_t> fanTriangles(const Cage& cage) {
    std::vector<uint32_t> tris;
    size_t at = 0;
    for (uint32_t size : cage.faceSize) {
        for (uint32_t i = 1; i + 1 < size; ++i)
            tris.insert(tris.end(), {cage.faceIndices[at], cage.faceIndices[at + i],
                                     cage.faceIndices[at + i + 1]});
        at += size;
    }
    return tris;
}

// Every directed edge appears once and its reverse once: each edge is shared by exactly two
// faces with opposite orientation (closed, oriented 2-manifold along edges); no face repeats
// a vertex.
void expectClosedManifold(const Cage& cage) {
    std::map<std::pair<uint32_t, uint32_t>, int> directed;
    size_t at = 0;
    for (size_t f = 0; f < cage.faceCount(); ++f) {
        const uint32_t size = cage.faceSize[f];
        ASSERT_GE(size, 3u);
        std::set<uint32_t> seen;
        for (uint32_t i = 0; i < size; ++i) {
            const uint32_t a = cage.faceIndices[at + i], b = cage.faceIndices[at + (i + 1) % size];
            ASSERT_LT(a, cage.vertexCount());
            EXPECT_TRUE(seen.insert(a).second) << "face " << f << " repeats vertex " << a;
            ++directed[{a, b}];
        }
        at += size;
    }
    EXPECT_EQ(at, cage.faceIndices.size());
    for (const auto& [edge, count] : directed) {
        EXPECT_EQ(count, 1) << "edge " << edge.first << "->" << edge.second;
        auto reverse = directed.find({edge.second, edge.first});
        EXPECT_TRUE(reverse != directed.end() && reverse->second == 1)
            << "edge " << edge.first << "->" << edge.second << " has no opposite";
    }
}

// k-gon prism volume: k/2 r^2 sin(2 pi/k) h (exact for the flat-capped cage).
double polygonArea(int k, double r) { return 0.5 * k * r * r * std::sin(2 * M_PI / k); }

TEST(Tubes, SingleBoneIsAClosedPrismOfExactVolume) {
    const Plant plant = straightChain(1, 2.0, 0.25, 0.25);
    TubeOptions o;
    o.sides = 16;
    o.tipCapHeight = 0;
    o.baseCapHeight = 0;
    const Cage cage = buildTubes(plant, o);
    EXPECT_EQ(cage.vertexCount(), 2u * 16 + 2);
    EXPECT_EQ(cage.faceCount(), 16u + 2 * 8);  // sides, and two caps of 8 quads
    for (uint32_t size : cage.faceSize) EXPECT_EQ(size, 4u);
    expectClosedManifold(cage);
    const MeshCheck c = checkTriangleMesh(cage.positions, fanTriangles(cage));
    EXPECT_TRUE(c.valid);
    EXPECT_TRUE(c.closed);
    EXPECT_TRUE(c.outward);
    EXPECT_EQ(c.components, 1);
    const double prism = polygonArea(16, 0.25) * 2.0;
    EXPECT_NEAR(c.volume, prism, 1e-5 * prism);
    // Against the true cylinder, the 16-gon is 2.6% short.
    const double cylinder = M_PI * 0.25 * 0.25 * 2.0;
    EXPECT_NEAR(c.volume, cylinder, 0.03 * cylinder);
}

TEST(Tubes, TaperedChainIsAFrustumOfExactVolume) {
    // Three bones tapering linearly from radius 0.3 to 0.1 over height 3: a 16-gon frustum,
    // volume h/3 (A0 + A1 + sqrt(A0 A1)).
    const Plant plant = straightChain(3, 1.0, 0.3, 0.1);
    TubeOptions o;
    o.sides = 16;
    o.tipCapHeight = 0;
    const Cage cage = buildTubes(plant, o);
    expectClosedManifold(cage);
    const MeshCheck c = checkTriangleMesh(cage.positions, fanTriangles(cage));
    ASSERT_TRUE(c.closed);
    const double a0 = polygonArea(16, 0.3), a1 = polygonArea(16, 0.1);
    const double frustum = 3.0 / 3 * (a0 + a1 + std::sqrt(a0 * a1));
    EXPECT_NEAR(c.volume, frustum, 1e-5 * frustum);
    const double trueFrustum = M_PI * 3.0 / 3 * (0.09 + 0.01 + 0.03);
    EXPECT_NEAR(c.volume, trueFrustum, 0.03 * trueFrustum);
}

TEST(Tubes, DomedCapsAddTheirPyramids) {
    const Plant plant = straightChain(2, 0.5, 0.2, 0.2);
    TubeOptions o;
    o.sides = 16;
    o.tipCapHeight = 0.5;
    o.baseCapHeight = 0.25;
    const Cage cage = buildTubes(plant, o);
    expectClosedManifold(cage);
    const MeshCheck c = checkTriangleMesh(cage.positions, fanTriangles(cage));
    ASSERT_TRUE(c.closed);
    // The cap quads fan from the centre, so each cap is a pyramid on the 16-gon.
    const double a = polygonArea(16, 0.2);
    const double expected = a * 1.0 + a * (0.5 * 0.2 + 0.25 * 0.2) / 3;
    EXPECT_NEAR(c.volume, expected, 1e-5 * expected);
}

TEST(Tubes, OddSideCountsStayClosed) {
    for (int k : {3, 5, 7}) {
        SCOPED_TRACE(k);
        TubeOptions o;
        o.sides = k;
        const Cage cage = buildTubes(straightChain(2, 1.0, 0.2, 0.1), o);
        expectClosedManifold(cage);
        int triangles = 0;
        for (uint32_t size : cage.faceSize) triangles += size == 3;
        EXPECT_EQ(triangles, 2);  // one per cap
        EXPECT_TRUE(checkTriangleMesh(cage.positions, fanTriangles(cage)).outward);
    }
}

// F [ + F F ] F : bone 1 (order 1) is the first child of bone 0 but of a higher order; bone 3
// (order 0) continues bone 0's axis.
Plant branchingPlant() {
    Plant plant;
    addBone(plant, -1, dvec3(0, 0, 0), dvec3(0, 1, 0), 0.1, 0.09, 0, 0);
    const dvec3 d = glm::normalize(dvec3(-1, 1, 0));
    addBone(plant, 0, dvec3(0, 1, 0), dvec3(0, 1, 0) + 0.5 * d, 0.05, 0.045, 1, 2);
    addBone(plant, 1, dvec3(0, 1, 0) + 0.5 * d, dvec3(0, 1, 0) + 1.0 * d, 0.045, 0.04, 1, 2);
    addBone(plant, 0, dvec3(0, 1, 0), dvec3(0, 2, 0), 0.09, 0.08, 0, 1);
    return plant;
}

TEST(Tubes, BranchingPlantHasOneClosedTubePerAxis) {
    const Plant plant = branchingPlant();
    TubeOptions o;  // k = 8
    const Cage cage = buildTubes(plant, o);
    // Axis {0, 3}: 3 rings; axis {1, 2}: 3 rings; 2 cap centres each.
    EXPECT_EQ(cage.vertexCount(), 2u * (3 * 8 + 2));
    EXPECT_EQ(cage.faceCount(), 2u * (2 * 8 + 2 * 4));
    expectClosedManifold(cage);
    const MeshCheck c = checkTriangleMesh(cage.positions, fanTriangles(cage));
    EXPECT_TRUE(c.closed);
    EXPECT_EQ(c.components, 2);

    // The first axis runs straight up through bone 3: its middle ring is at y = 1, its last at 2.
    for (int j = 0; j < 8; ++j) {
        EXPECT_NEAR(cage.positions[8 + j].y, 1.0, 1e-6);
        EXPECT_NEAR(cage.positions[16 + j].y, 2.0, 1e-6);
        EXPECT_NEAR(std::hypot(cage.positions[16 + j].x, cage.positions[16 + j].z), 0.08, 1e-6);
    }
    // The branch starts inside its parent: its first ring's centre is on the parent's axis,
    // and every vertex of that ring within the branch's base radius of the branching point.
    const uint32_t branch = 3 * 8 + 2;
    for (int j = 0; j < 8; ++j) {
        const dvec3 p = d3(cage.positions[branch + j]);
        EXPECT_NEAR(glm::length(p - dvec3(0, 1, 0)), 0.05, 1e-6);
        EXPECT_LT(std::hypot(p.x, p.z), 0.1);  // inside the parent's radius at y = 1
    }
    // Materials: the main axis's lower faces from bone 0, upper from bone 3, branch from 2.
    std::map<int, int> byMaterial;
    for (uint16_t m : cage.faceMaterial) ++byMaterial[m];
    EXPECT_EQ(byMaterial[0], 8 + 4);      // sides of bone 0 and the base cap
    EXPECT_EQ(byMaterial[1], 8 + 4);      // sides of bone 3 and the tip cap
    EXPECT_EQ(byMaterial[2], 2 * 8 + 8);  // the whole branch
}

TEST(Tubes, UvsGoAroundAndAlong) {
    const Cage cage = buildTubes(straightChain(2, 0.75, 0.1, 0.1));
    for (int ring = 0; ring < 3; ++ring)
        for (int j = 0; j < 8; ++j) {
            EXPECT_FLOAT_EQ(cage.uvs[ring * 8 + j][0], j / 8.0f);
            EXPECT_FLOAT_EQ(cage.uvs[ring * 8 + j][1], 0.75f * ring);
        }
    for (const auto& uv : cage.uvs) {
        EXPECT_GE(uv[0], 0.0f);
        EXPECT_LT(uv[0], 1.0f);
    }
}

TEST(Tubes, HelixFramesDoNotTwist) {
    // A helix of radius 1 and pitch 2 (0.32 per radian) sampled by 60 bones, each bone's own X
    // axis rolled by 37 degrees more than the last: the tube must ignore those rolls and follow
    // a rotation-minimising frame. Between consecutive rings we take the first ring's frame
    // vector (centre to vertex 0) through the minimal rotation from one tangent to the next
    // and measure the remaining angle about the tangent.
    Plant plant;
    const int n = 60;
    const double c = 2.0 / (2 * M_PI), step = 4 * M_PI / n;
    auto helix = [&](double t) { return dvec3(std::cos(t), c * t, std::sin(t)); };
    for (int i = 0; i < n; ++i) {
        const dvec3 a = helix(i * step), b = helix((i + 1) * step);
        const dvec3 y = glm::normalize(b - a);
        const dvec3 x0 = glm::normalize(glm::cross(y, dvec3(0, 0, 1)));
        const double roll = glm::radians(37.0 * i);
        const dvec3 x = std::cos(roll) * x0 + std::sin(roll) * glm::cross(y, x0);
        addBone(plant, i - 1, a, b, 0.05, 0.05, 0, 0, x);
    }
    TubeOptions o;
    o.sides = 8;
    const Cage cage = buildTubes(plant, o);
    expectClosedManifold(cage);
    // The exact rotation-minimising frame of this helix turns against its Frenet frame at
    // minus the torsion: angle(s) = angle(0) - tau s, with tau = (r' x r'').r''' / |r' x r''|^2
    // = -c / (1 + c^2) (the helix is left-handed in these axes). Each ring's frame vector
    // (centre to vertex 0), measured against the Frenet normal N = (-cos t, 0, -sin t) about
    // the helix tangent, is compared with that law.
    const double tau = -c / (1 + c * c), ds = step * std::sqrt(1 + c * c);
    double first = 0, worst = 0, frenetTotal = 0;
    for (int m = 0; m <= n; ++m) {
        const double t = m * step;
        const dvec3 T = glm::normalize(dvec3(-std::sin(t), c, std::cos(t)));
        const dvec3 N(-std::cos(t), 0, -std::sin(t));
        const dvec3 B = glm::cross(T, N);
        dvec3 centre(0);
        for (int j = 0; j < 8; ++j) centre += d3(cage.positions[m * 8 + j]) / 8.0;
        EXPECT_NEAR(glm::length(centre - helix(t)), 0, 1e-5);
        // The ring's angle: the circular mean over its vertices of their angle less 2 pi j/k
        // (joint rings are mitered, stretched along the turn; the mean cancels that).
        double sx = 0, sy = 0;
        for (int j = 0; j < 8; ++j) {
            const dvec3 f = d3(cage.positions[m * 8 + j]) - centre;
            const double a = std::atan2(glm::dot(f, B), glm::dot(f, N)) - 2 * M_PI * j / 8;
            sx += std::cos(a), sy += std::sin(a);
        }
        const double angle = std::atan2(sy, sx);
        if (m == 0) first = angle;
        // Deviation from the exact frame, wrapped to (-pi, pi].
        const double dev = std::remainder(angle - (first - tau * m * ds), 2 * M_PI);
        worst = std::max(worst, std::abs(dev));
        frenetTotal = std::abs(tau * m * ds);
    }
    // Two turns: a Frenet frame would roll 208 degrees against the exact frame (3.5 per ring),
    // the bones' own X axes 37 degrees per bone. The cage stays within a fifth of a degree of
    // the exact frame at every ring (measured: 0.074, at the end rings, whose tangents are the
    // end chords rather than the helix's).
    EXPECT_GT(glm::degrees(frenetTotal), 200.0);
    EXPECT_LT(glm::degrees(worst), 0.2);
}

void expectValidWeights(const Cage& cage, size_t bones) {
    for (size_t v = 0; v < cage.vertexCount(); ++v) {
        double sum = 0;
        int nonzero = 0;
        for (int i = 0; i < 4; ++i) {
            const float w = cage.weights[v][i];
            EXPECT_GE(w, 0.0f);
            EXPECT_LE(w, 1.0f);
            EXPECT_LT(cage.joints[v][i], bones);
            sum += w;
            nonzero += w > 0;
        }
        EXPECT_NEAR(sum, 1.0, 1e-6) << "vertex " << v;
        EXPECT_LE(nonzero, 4);
        EXPECT_GE(nonzero, 1);
    }
}

double weightOn(const Cage& cage, size_t v, int bone) {
    double w = 0;
    for (int i = 0; i < 4; ++i)
        if (cage.joints[v][i] == bone) w += cage.weights[v][i];
    return w;
}

TEST(Tubes, WeightsSumToOneAndBlendByASmoothstepAtJoints) {
    // Two bones of length 1; blend length 0.5 x the shorter bone: a smoothstep over
    // [J - 0.25, J + 0.25] around the joint J = 1. With 8 rings per bone the rings sit at
    // 0.125 steps: at 0.875 the second bone has smoothstep(0.25) = 0.15625, at 1 one half, at
    // 1.125 0.84375, elsewhere 0 or 1.
    TubeOptions o;
    o.segmentsPerBone = 8;
    const Cage cage = buildTubes(straightChain(2, 1.0, 0.1, 0.05), o);
    expectValidWeights(cage, 2);
    expectClosedManifold(cage);
    const double expected[17] = {0, 0, 0, 0, 0, 0, 0, 0.15625, 0.5, 0.84375, 1, 1, 1, 1, 1, 1, 1};
    for (int ring = 0; ring <= 16; ++ring)
        for (int j = 0; j < 8; ++j)
            EXPECT_NEAR(weightOn(cage, ring * 8 + j, 1), expected[ring], 1e-6) << "ring " << ring;
    EXPECT_EQ(weightOn(cage, 17 * 8, 0), 1.0);      // base cap centre
    EXPECT_EQ(weightOn(cage, 17 * 8 + 1, 1), 1.0);  // tip cap centre

    // The branching plant: every vertex valid, at most two bones anywhere.
    const Cage branched = buildTubes(branchingPlant());
    expectValidWeights(branched, 4);
    for (const auto& w : branched.weights) EXPECT_EQ(w[2] + w[3], 0.0f);
}

TEST(Tubes, AbsoluteBlendLengthIsCappedByTheShorterBone) {
    TubeOptions o;
    o.segmentsPerBone = 4;
    o.blendLength = 10;  // capped to 1: smoothstep over [0.5, 1.5]
    const Cage cage = buildTubes(straightChain(2, 1.0, 0.1, 0.1), o);
    expectValidWeights(cage, 2);
    // Rings at 0, 0.25, ..., 2: weight on bone 1 is smoothstep((a - 0.5) / 1).
    for (int ring = 0; ring <= 8; ++ring) {
        const double a = ring * 0.25, s = std::clamp(a - 0.5, 0.0, 1.0);
        const double w = ring == 8 ? 1.0 : s * s * (3 - 2 * s);
        EXPECT_NEAR(weightOn(cage, ring * 8, 1), w, 1e-6) << "ring " << ring;
    }
}

// Linear blend skinning: sum of w_i * world_i * inverseBind_i applied to the rest position.
dvec3 skinVertex(const Cage& cage, size_t v, const std::vector<dmat4>& world, const Skeleton& sk) {
    dvec4 p(d3(cage.positions[v]), 1.0), out(0.0);
    for (int i = 0; i < 4; ++i) {
        const float w = cage.weights[v][i];
        if (w == 0) continue;
        const int b = cage.joints[v][i];
        out += double(w) * (world[b] * toMat(toMatrix(inverse(sk.restWorld[b]))) * p);
    }
    return dvec3(out);
}

TEST(Tubes, VertexBoundToOneBoneMovesRigidlyWithIt) {
    // Bend bone 1 of a two-bone chain by 60 degrees about its base (and move it): vertices
    // bound only to bone 1 move by exactly that rigid motion, so their pairwise distances are
    // kept; vertices bound only to bone 0 do not move; the joint ring goes half way.
    const Plant plant = straightChain(2, 1.0, 0.1, 0.1);
    TubeOptions o;
    o.segmentsPerBone = 4;
    const Cage cage = buildTubes(plant, o);
    const Skeleton& sk = plant.skeleton;
    const dmat4 motion = glm::translate(dmat4(1.0), dvec3(0.3, -0.2, 0.1)) *
                         glm::translate(dmat4(1.0), dvec3(0, 1, 0)) *
                         glm::rotate(dmat4(1.0), glm::radians(60.0), dvec3(0, 0, 1)) *
                         glm::translate(dmat4(1.0), dvec3(0, -1, 0));
    std::vector<dmat4> world{toMat(toMatrix(sk.restWorld[0])),
                             motion * toMat(toMatrix(sk.restWorld[1]))};
    std::vector<size_t> rigid;
    int still = 0;
    for (size_t v = 0; v < cage.vertexCount(); ++v) {
        const dvec3 rest = d3(cage.positions[v]);
        const dvec3 posed = skinVertex(cage, v, world, sk);
        if (weightOn(cage, v, 1) == 1.0) {
            rigid.push_back(v);
            const dvec3 expected = dvec3(motion * dvec4(rest, 1.0));
            EXPECT_NEAR(glm::length(posed - expected), 0.0, 1e-5);
        } else if (weightOn(cage, v, 0) == 1.0) {
            ++still;
            EXPECT_NEAR(glm::length(posed - rest), 0.0, 1e-6);
        }
    }
    ASSERT_GE(rigid.size(), 8u * 3);
    EXPECT_GE(still, 8 * 3);
    for (size_t a = 0; a < rigid.size(); ++a)
        for (size_t b = a + 1; b < rigid.size(); ++b) {
            const double before =
                glm::length(d3(cage.positions[rigid[a]]) - d3(cage.positions[rigid[b]]));
            const double after = glm::length(skinVertex(cage, rigid[a], world, sk) -
                                             skinVertex(cage, rigid[b], world, sk));
            EXPECT_NEAR(after, before, 1e-5);
        }
}

TEST(Tubes, JointRingsAreMiteredToKeepTheThickness) {
    // F+F at 90 degrees with radius 0.2: every vertex of the joint ring (in the bisector plane)
    // is 0.2 from both bones' axis lines, as on a mitered elbow; without the miter the vertices
    // along the turn are only 0.2 cos 45 = 0.141 from them.
    Plant plant;
    addBone(plant, -1, dvec3(0, 0, 0), dvec3(0, 1, 0), 0.2, 0.2, 0);
    addBone(plant, 0, dvec3(0, 1, 0), dvec3(-1, 1, 0), 0.2, 0.2, 0);
    auto distanceToLine = [](dvec3 p, dvec3 a, dvec3 d) {
        const dvec3 q = p - a;
        return glm::length(q - glm::dot(q, d) * d);
    };
    TubeOptions o;
    o.sides = 16;
    const Cage mitered = buildTubes(plant, o);
    expectClosedManifold(mitered);
    for (int j = 0; j < 16; ++j) {
        const dvec3 p = d3(mitered.positions[16 + j]);
        EXPECT_NEAR(distanceToLine(p, dvec3(0, 0, 0), dvec3(0, 1, 0)), 0.2, 1e-6) << j;
        EXPECT_NEAR(distanceToLine(p, dvec3(0, 1, 0), dvec3(-1, 0, 0)), 0.2, 1e-6) << j;
    }
    o.miterLimit = 1;
    const Cage plain = buildTubes(plant, o);
    double nearest = 1;
    for (int j = 0; j < 16; ++j)
        nearest = std::min(nearest,
                           distanceToLine(d3(plain.positions[16 + j]), dvec3(0), dvec3(0, 1, 0)));
    EXPECT_NEAR(nearest, 0.2 * std::sqrt(0.5), 1e-6);
}

TEST(Tubes, BonesPast16BitJointsFollowTheirNearestAncestorInRange) {
    // Joints are uint16: bone 70000 of a chain binds to bone 65535; a root past the range to 0.
    Skeleton sk;
    for (int b = 0; b < 70000; ++b) sk.parent.push_back(b - 1);
    sk.parent[66000] = -1;
    const std::vector<uint16_t> joint = jointIndices(sk);
    EXPECT_EQ(joint[12345], 12345);
    EXPECT_EQ(joint[65535], 65535);
    EXPECT_EQ(joint[65536], 65535);
    EXPECT_EQ(joint[65999], 65535);
    EXPECT_EQ(joint[66000], 0);
    EXPECT_EQ(joint[69999], 0);
}

TEST(Tubes, EmptyPlantGivesAnEmptyCage) {
    const Cage cage = buildTubes(Plant{});
    EXPECT_EQ(cage.vertexCount(), 0u);
    EXPECT_EQ(cage.faceCount(), 0u);
}

TEST(SmoothNormals, CylinderNormalsPointOutward) {
    const Cage cage = buildTubes(straightChain(2, 1.0, 0.2, 0.2));
    SkinnedMesh mesh;
    mesh.positions = cage.positions;
    mesh.indices = fanTriangles(cage);
    computeSmoothNormals(mesh);
    ASSERT_EQ(mesh.normals.size(), mesh.positions.size());
    for (const Vec3& n : mesh.normals) EXPECT_NEAR(glm::length(d3(n)), 1.0, 1e-6);
    // The middle ring's normals are radial (their quads are symmetric about the ring).
    for (int j = 0; j < 8; ++j) {
        const dvec3 p = d3(mesh.positions[8 + j]);
        const dvec3 radial = glm::normalize(dvec3(p.x, 0, p.z));
        EXPECT_NEAR(glm::dot(d3(mesh.normals[8 + j]), radial), 1.0, 1e-5);
    }
    // The tip centre's normal is +Y.
    EXPECT_NEAR(mesh.normals[3 * 8 + 1].y, 1.0, 1e-6);
}

// ---- organs -------------------------------------------------------------------------------

Rigid frameAt(dvec3 origin, dvec3 heading, dvec3 xHint) {
    return toRigid(toTransform(boneFrame(origin, heading, xHint)));
}

void addOrgan(Plant& plant, OrganKind kind, int bone, const Rigid& frame, Vec3 scale,
              uint16_t material, std::vector<Vec3> polygon = {}, uint32_t surface = 0) {
    Organs& o = plant.organs;
    if (o.vertexStart.empty()) o.vertexStart.push_back(0);
    o.kind.push_back(kind);
    o.bone.push_back(bone);
    o.frame.push_back(frame);
    o.scale.push_back(scale);
    o.material.push_back(material);
    o.module.push_back(0);
    o.surface.push_back(surface);
    o.polygonVertices.insert(o.polygonVertices.end(), polygon.begin(), polygon.end());
    o.vertexStart.push_back(uint32_t(o.polygonVertices.size()));
}

double triangleArea(const SkinnedMesh& m, size_t t, dvec3* normal = nullptr) {
    const dvec3 a = d3(m.positions[m.indices[3 * t]]), b = d3(m.positions[m.indices[3 * t + 1]]),
                c = d3(m.positions[m.indices[3 * t + 2]]);
    const dvec3 n = glm::cross(b - a, c - a);
    if (normal) *normal = n;
    return 0.5 * glm::length(n);
}

void expectRigidlyBound(const SkinnedMesh& m, int bone) {
    ASSERT_EQ(m.joints.size(), m.vertexCount());
    ASSERT_EQ(m.weights.size(), m.vertexCount());
    ASSERT_EQ(m.normals.size(), m.vertexCount());
    ASSERT_EQ(m.uvs.size(), m.vertexCount());
    ASSERT_EQ(m.triangleMaterial.size(), m.triangleCount());
    for (size_t v = 0; v < m.vertexCount(); ++v) {
        EXPECT_EQ(m.joints[v][0], bone);
        EXPECT_EQ(m.weights[v][0], 1.0f);
        EXPECT_EQ(m.weights[v][1] + m.weights[v][2] + m.weights[v][3], 0.0f);
        EXPECT_NEAR(glm::length(d3(m.normals[v])), 1.0, 1e-5);
    }
}

TEST(Organs, ConcavePolygonLeafIsTwoSidedWithItsArea) {
    // An L-shaped leaf of area 3 in the plane z = 0.5, on bone 1.
    Plant plant = straightChain(2, 1.0, 0.1, 0.1);
    const std::vector<Vec3> l{{0, 0, 0.5}, {2, 0, 0.5}, {2, 1, 0.5},
                              {1, 1, 0.5}, {1, 2, 0.5}, {0, 2, 0.5}};
    addOrgan(plant, OrganKind::Polygon, 1,
             frameAt(dvec3(0, 0, 0.5), dvec3(0, 1, 0), dvec3(1, 0, 0)), Vec3{1, 1, 1}, 3, l);
    OrganOptions o;
    o.sideSeparation = 0;
    const SkinnedMesh m = buildOrgans(plant, o);
    expectRigidlyBound(m, 1);
    ASSERT_EQ(m.triangleCount(), 2u * 4);
    ASSERT_EQ(m.vertexCount(), 2u * 6);
    double front = 0, back = 0;
    for (size_t t = 0; t < m.triangleCount(); ++t) {
        dvec3 n;
        const double a = triangleArea(m, t, &n);
        // Each triangle's winding agrees with its vertices' normals.
        EXPECT_GT(glm::dot(n, d3(m.normals[m.indices[3 * t]])), 0);
        (n.z > 0 ? front : back) += a;
        EXPECT_EQ(m.triangleMaterial[t], 3);
    }
    EXPECT_NEAR(front, 3.0, 3e-6);
    EXPECT_NEAR(back, 3.0, 3e-6);
    for (const auto& uv : m.uvs) {
        EXPECT_GE(uv[0], 0.0f);
        EXPECT_LE(uv[0], 1.0f);
        EXPECT_GE(uv[1], 0.0f);
        EXPECT_LE(uv[1], 1.0f);
    }
}

TEST(Organs, SidesAreSeparatedAlongTheirNormals) {
    Plant plant = straightChain(1, 1.0, 0.1, 0.1);
    addOrgan(plant, OrganKind::Disc, 0, frameAt(dvec3(0, 1, 0), dvec3(0, 1, 0), dvec3(1, 0, 0)),
             Vec3{2, 2, 2}, 0);
    OrganOptions o;  // separation 1e-3 of the disc's diagonal (2 sqrt 2)
    const SkinnedMesh m = buildOrgans(plant, o);
    const double half = 0.5 * 1e-3 * 2 * std::sqrt(2.0);
    for (size_t v = 0; v < m.vertexCount(); ++v)
        EXPECT_NEAR(m.positions[v].z, m.normals[v].z * half, 1e-7);
}

TEST(Organs, SphereHasItsDiameterAndFacesOutward) {
    Plant plant = straightChain(1, 1.0, 0.1, 0.1);
    const dvec3 centre(0.5, 1, -0.25);
    addOrgan(plant, OrganKind::Sphere, 0, frameAt(centre, dvec3(1, 1, 0), dvec3(0, 0, 1)),
             Vec3{0.6f, 0.6f, 0.6f}, 1);
    OrganOptions o;
    const SkinnedMesh m = buildOrgans(plant, o);
    expectRigidlyBound(m, 0);
    EXPECT_EQ(m.triangleCount(), size_t(2 * o.sphereSlices * (o.sphereStacks - 1)));
    for (size_t v = 0; v < m.vertexCount(); ++v) {
        const dvec3 r = d3(m.positions[v]) - centre;
        EXPECT_NEAR(glm::length(r), 0.3, 1e-6);
        EXPECT_NEAR(glm::dot(glm::normalize(r), d3(m.normals[v])), 1.0, 1e-5);
    }
    double area = 0;
    for (size_t t = 0; t < m.triangleCount(); ++t) {
        dvec3 n;
        area += triangleArea(m, t, &n);
        const dvec3 a = d3(m.positions[m.indices[3 * t]]);
        EXPECT_GT(glm::dot(n, a - centre), 0) << "triangle " << t << " faces inward";
    }
    // A 12 x 6 UV sphere has a little less area than the sphere (4 pi r^2).
    EXPECT_NEAR(area, 4 * M_PI * 0.09, 0.1 * 4 * M_PI * 0.09);
    EXPECT_LT(area, 4 * M_PI * 0.09);
}

TEST(Organs, DiscLiesInTheHLPlaneWithThePolygonArea) {
    Plant plant;
    addBone(plant, -1, dvec3(0), dvec3(0, 1, 0), 0.1, 0.1, 0);
    // Heading +X, frame X axis +Z: the disc's plane is spanned by +X and +Z, normal -Y... so
    // with X = +Z and Y = +X, Z = X x Y = Z x X = +Y.
    addOrgan(plant, OrganKind::Disc, 0, frameAt(dvec3(0, 1, 0), dvec3(1, 0, 0), dvec3(0, 0, 1)),
             Vec3{0.5f, 0.5f, 0.5f}, 0);
    OrganOptions o;
    o.sideSeparation = 0;
    const SkinnedMesh m = buildOrgans(plant, o);
    expectRigidlyBound(m, 0);
    double front = 0;
    for (size_t t = 0; t < m.triangleCount(); ++t) {
        dvec3 n;
        const double a = triangleArea(m, t, &n);
        if (n.y > 0) front += a;
    }
    for (const Vec3& p : m.positions) EXPECT_NEAR(p.y, 1.0, 1e-7);
    EXPECT_NEAR(front, polygonArea(o.discSides, 0.25), 1e-6);
    EXPECT_EQ(m.triangleCount(), size_t(2 * o.discSides));
}

TEST(Organs, PredefinedSurfacesArePlacedAndScaled) {
    for (std::string_view name : surfaceNames()) {
        SCOPED_TRACE(std::string(name));
        const SurfaceMesh* s = findSurface(name);
        ASSERT_NE(s, nullptr);
        ASSERT_GT(s->indices.size(), 0u);
        // Every triangle faces +Z (counter-clockwise seen from U) and has area.
        for (size_t t = 0; t < s->indices.size(); t += 3) {
            const dvec3 a = d3(s->positions[s->indices[t]]),
                        b = d3(s->positions[s->indices[t + 1]]),
                        c = d3(s->positions[s->indices[t + 2]]);
            const dvec3 n = glm::cross(b - a, c - a);
            EXPECT_GT(n.z, 1e-8) << "triangle " << t / 3;
        }
        double yMax = 0;
        for (const Vec3& p : s->positions) yMax = std::max(yMax, double(p.y));
        EXPECT_NEAR(yMax, 1.0, 1e-6);

        Plant plant;
        addBone(plant, -1, dvec3(0), dvec3(0, 1, 0), 0.1, 0.1, 0);
        plant.surfaceNames = {"unused", std::string(name)};
        const dvec3 origin(0, 1, 0);
        const Rigid frame = frameAt(origin, dvec3(0, 0, 1), dvec3(1, 0, 0));  // heading +Z
        addOrgan(plant, OrganKind::Surface, 0, frame, Vec3{2, 3, 2}, 5, {}, 1);
        OrganOptions o;
        o.sideSeparation = 0;
        const SkinnedMesh m = buildOrgans(plant, o);
        expectRigidlyBound(m, 0);
        ASSERT_EQ(m.vertexCount(), 2 * s->positions.size());
        ASSERT_EQ(m.triangleCount(), 2 * s->indices.size() / 3);
        // Local (x, y, z) goes to world origin + 2x X + 3y Z + 2z (X x Z = -Y).
        for (size_t v = 0; v < s->positions.size(); ++v) {
            const Vec3 p = s->positions[v];
            const dvec3 expected = origin + dvec3(2 * p.x, -2 * p.z, 3 * p.y);
            EXPECT_NEAR(glm::length(d3(m.positions[v]) - expected), 0, 1e-6);
            EXPECT_LT(m.normals[v].y, 0);  // the front faces the frame's +Z = world -Y
        }
    }
    EXPECT_EQ(findSurface("no-such-surface"), nullptr);
}

TEST(Organs, OrganBeforeAnyBoneIsBoundToBoneZero) {
    Plant plant;
    addBone(plant, -1, dvec3(0), dvec3(0, 1, 0), 0.1, 0.1, 0);
    plant.surfaceNames = {"mystery"};  // unknown: drawn as the leaf
    addOrgan(plant, OrganKind::Surface, -1, frameAt(dvec3(0), dvec3(0, 1, 0), dvec3(1, 0, 0)),
             Vec3{1, 1, 1}, 0, {}, 0);
    const SkinnedMesh m = buildOrgans(plant);
    expectRigidlyBound(m, 0);
    EXPECT_EQ(m.vertexCount(), 2 * findSurface("leaf")->positions.size());
}

}  // namespace
}  // namespace sylva::turtle

// ---- from a grammar, through the interpreter -----------------------------------------------

namespace sylva::turtle {
namespace {

Plant interpretFile(const std::string& path, int steps) {
    lsys::Result<lsys::Grammar> g = lsys::parseGrammarFile(path);
    if (!g.ok()) {
        ADD_FAILURE() << "cannot parse " << path;
        return {};
    }
    lsys::DeriveOptions d;
    d.steps = steps;
    lsys::Result<lsys::LString> s = lsys::derive(*g.value, d);
    if (!s.ok()) {
        ADD_FAILURE() << "cannot derive " << path;
        return {};
    }
    lsys::Result<Plant> p = interpret(*s.value, *g.value);
    if (!p.ok()) {
        ADD_FAILURE() << "cannot interpret " << path;
        return {};
    }
    return std::move(*p.value);
}

Plant interpretAxiom(const std::string& axiom, const std::string& extra = "") {
    lsys::Result<lsys::Grammar> g =
        lsys::parseGrammarString("lsystem: 1\n" + extra + "axiom: " + axiom + "\nendlsystem\n");
    if (!g.ok()) {
        ADD_FAILURE() << "cannot parse axiom " << axiom;
        return {};
    }
    lsys::Result<Plant> p = interpret(g.value->axiom, *g.value);
    if (!p.ok()) {
        ADD_FAILURE() << "cannot interpret axiom " << axiom;
        return {};
    }
    return std::move(*p.value);
}

// Axes counted from the skeleton by the rule: roots, and bones that are not their parent's
// first child of the same order.
int countAxes(const Skeleton& sk) {
    std::vector<char> taken(sk.size(), 0);
    int axes = 0;
    for (size_t b = 0; b < sk.size(); ++b) {
        const int p = sk.parent[b];
        if (p >= 0 && !taken[p] && sk.order[b] == sk.order[p]) {
            taken[p] = 1;
        } else {
            ++axes;
        }
    }
    return axes;
}

TEST(TubesFromGrammar, Fig1_24aGivesOneClosedTubePerAxis) {
    // ABOP Fig 1.24a at n = 3: 125 bones; F[+F]F[-F]F puts two order+1 branches on each axis.
    const Plant plant = interpretFile(SYLVA_EXAMPLES_DIR "/abop/fig1_24a.lsys", 3);
    ASSERT_EQ(plant.skeleton.size(), 125u);
    const int axes = countAxes(plant.skeleton);
    EXPECT_EQ(axes, 1 + 2 + 2 * 5 + 2 * 25);  // the main axis, then the branches of 3 steps
    const Cage cage = buildTubes(plant);
    expectClosedManifold(cage);
    expectValidWeights(cage, plant.skeleton.size());
    const MeshCheck c = checkTriangleMesh(cage.positions, fanTriangles(cage));
    EXPECT_TRUE(c.valid);
    EXPECT_TRUE(c.closed);
    EXPECT_EQ(c.components, axes);
    // Rings + two cap centres per axis: 125 bones give 125 + axes rings.
    EXPECT_EQ(cage.vertexCount(), size_t(8 * (125 + axes) + 2 * axes));
}

TEST(TubesFromGrammar, Fig2_8TropismAndWidthsGiveClosedTubesAndBoundVertices) {
    // ABOP Fig 2.8 at n = 3: tropism bends the axes, widths grow by !(w*vr).
    const Plant plant = interpretFile(SYLVA_EXAMPLES_DIR "/abop/fig2_8.lsys", 3);
    ASSERT_GT(plant.skeleton.size(), 10u);
    TubeOptions o;
    o.sides = 6;
    o.segmentsPerBone = 2;
    const Cage cage = buildTubes(plant, o);
    expectClosedManifold(cage);
    expectValidWeights(cage, plant.skeleton.size());
    const MeshCheck c = checkTriangleMesh(cage.positions, fanTriangles(cage));
    EXPECT_TRUE(c.closed);
    EXPECT_EQ(c.components, countAxes(plant.skeleton));
    // The base ring of the trunk has the trunk's radius, half the width !(1) times vr at
    // step 1... read back from the skeleton rather than recomputed.
    for (int j = 0; j < 6; ++j)
        EXPECT_NEAR(glm::length(d3(cage.positions[j])), plant.skeleton.radiusBase[0], 1e-3);
}

TEST(OrgansFromGrammar, PolygonSphereDiscAndSurfaceFollowTheirBones) {
    // A stem with an L-shaped polygon leaf of area 3 in the HL plane (normal U = +Z), a
    // sphere, a disc and a leaf surface (cpfg's one-letter name ~l).
    const Plant plant =
        interpretAxiom("F[{.-f(2).+f.+f.-f.+f.}]F@O(0.5)F@c(0.4)F~l(2)", "angle increment: 90\n");
    ASSERT_EQ(plant.skeleton.size(), 4u);
    ASSERT_EQ(plant.organs.size(), 4u);
    OrganOptions o;
    o.sideSeparation = 0;
    const SkinnedMesh m = buildOrgans(plant, o);
    ASSERT_EQ(m.vertexCount(), m.joints.size());
    ASSERT_GT(m.triangleCount(), 0u);
    std::set<int> bones;
    for (size_t v = 0; v < m.vertexCount(); ++v) {
        EXPECT_EQ(m.weights[v][0], 1.0f);
        EXPECT_LT(m.joints[v][0], plant.skeleton.size());
        bones.insert(m.joints[v][0]);
    }
    EXPECT_EQ(bones, (std::set<int>{0, 1, 2, 3}));
    for (size_t t = 0; t < m.triangleCount(); ++t) EXPECT_GT(triangleArea(m, t), 0);
    // The polygon comes first: 4 front triangles, then 4 back ones.
    double front = 0;
    for (size_t t = 0; t < 4; ++t) {
        dvec3 n;
        front += triangleArea(m, t, &n);
        EXPECT_GT(n.z, 0);
    }
    EXPECT_NEAR(front, 3.0, 1e-5);
    // The leaf is scaled by 2: its tip is 2 along the heading from the top of the stem.
    double top = 0;
    for (const Vec3& p : m.positions) top = std::max(top, double(p.y));
    EXPECT_NEAR(top, 4.0 + 2.0, 1e-5);
}

}  // namespace
}  // namespace sylva::turtle
