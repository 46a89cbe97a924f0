// Growth between derivation steps (animate/growth.h). Checks, with their tolerances:
// - matching through provenance: on `A --> F[+A]F A` (and through a homomorphism I --> F F)
//   the bones of step k+1 that continue step-k bones are exactly those whose module's origin
//   in step k's derived string is an F (an I), counted independently by scanning the derived
//   strings; those bones keep their geometry in this grammar, so their rest transforms are
//   equal in both steps (1e-6: the turtle's float round-off differs between the strings);
//   organs likewise;
// - at fraction 1 a frame equals step k+1's mesh built as a still is built (buildTubes,
//   buildRefinement, refine, buildOrgans, organs after the tubes): positions to 1e-5, normals
//   to 1e-4 against the still's refinedNormals, for a parametric grammar with organs and for
//   the default tree (examples/default_tree.lsys);
// - at fraction 0 the matched bones have step k's geometry (rest transform 1e-5, length and
//   radii exact), new bones have zero length at their attachment point (the parent's tip at
//   step k, 1e-5), new axes zero width, new organs zero size (their mesh vertices at their
//   attachment point, 1e-5) and matched organs step k's frames (1e-5);
// - the frame at fraction 0 covers step k's still's box (1e-4), on the growing grammar and
//   on the default tree, whose dying leaves shrink out over the step (without that fade they
//   are missing at fraction 0 and the box is smaller);
// - joints stay joined in between (every child's base at its parent's tip, 1e-5, at
//   fraction 0.37) and the steps join: fraction 1 of step k equals fraction 0 of step k+1
//   for every bone of plant k+1 (1e-5);
// - buildTubes' topology (faces, face materials, vertex count, u) is the same for the
//   interpolated skeleton at fractions 0, 0.3, 1 as for plant k+1 (exactly); a triangle
//   limit stops a step before it is built;
// - the topology is built once per step: many frames of each step, in any order, leave
//   topologyBuilds() equal to the number of steps; a released step is rebuilt and counted;
// - easing: smoothstep 3f^2 - 2f^3 (exact at 0, 1/4, 1/2, 1) and linear.

#include "animate/growth.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <span>
#include <string>
#include <vector>

#include "lsystem/derive.h"
#include "lsystem/parse.h"
#include "turtle/export_gltf.h"
#include "turtle/organs.h"
#include "turtle/skeleton.h"
#include "turtle/subdivide.h"
#include "turtle/tubes.h"

namespace sylva::animate {
namespace {

lsys::Grammar parse(const std::string& text) {
    lsys::Result<lsys::Grammar> g = lsys::parseGrammarString(text, "growth_test");
    EXPECT_TRUE(g.ok()) << (g.diagnostics.empty() ? "" : g.diagnostics[0].message);
    return std::move(*g.value);
}

lsys::Grammar parseFile(const std::string& path) {
    lsys::Result<lsys::Grammar> g = lsys::parseGrammarFile(path);
    EXPECT_TRUE(g.ok()) << path;
    return std::move(*g.value);
}

GrowthSequence sequence(const lsys::Grammar& g, GrowthOptions options = {}) {
    lsys::Result<std::vector<GrowthStep>> steps = deriveGrowthSteps(g);
    EXPECT_TRUE(steps.ok()) << (steps.diagnostics.empty() ? "" : steps.diagnostics[0].message);
    lsys::Result<GrowthSequence> s = GrowthSequence::create(std::move(*steps.value), options);
    EXPECT_TRUE(s.ok());
    return std::move(*s.value);
}

double distance(turtle::Vec3 a, turtle::Vec3 b) {
    return std::sqrt(double(a.x - b.x) * (a.x - b.x) + double(a.y - b.y) * (a.y - b.y) +
                     double(a.z - b.z) * (a.z - b.z));
}

turtle::Vec3 tipOf(const turtle::Skeleton& s, size_t b) {
    return turtle::transformPoint(s.restWorld[b], {0, s.length[b], 0});
}

// Same rotation (q or -q) and translation.
double rigidDifference(const turtle::Rigid& a, const turtle::Rigid& b) {
    const double dot = double(a.rotation.x) * b.rotation.x + double(a.rotation.y) * b.rotation.y +
                       double(a.rotation.z) * b.rotation.z + double(a.rotation.w) * b.rotation.w;
    return std::max(1 - std::abs(dot), distance(a.translation, b.translation));
}

// The still of a plant, built as studio/plant_build.cpp builds it, with the normals the
// per-frame path computes (refinedNormals on the stencils' positions).
struct Still {
    turtle::SkinnedMesh mesh;
    std::vector<turtle::Vec3> frameNormals;
};

Still buildStill(const turtle::Plant& plant, const GrowthOptions& o) {
    Still still;
    const turtle::Cage cage = turtle::buildTubes(plant, o.tubes);
    if (cage.faceCount() > 0) {
        lsys::Result<turtle::Refinement> r = turtle::buildRefinement(cage, o.subdivisionLevel);
        EXPECT_TRUE(r.ok());
        still.mesh = turtle::refine(cage, *r.value);
        still.frameNormals.resize(still.mesh.vertexCount());
        turtle::refinedNormals(*r.value, still.mesh.positions.data(), still.frameNormals.data());
    }
    const turtle::SkinnedMesh organs = turtle::buildOrgans(plant, o.organs);
    still.frameNormals.insert(still.frameNormals.end(), organs.normals.begin(),
                              organs.normals.end());
    turtle::appendMesh(still.mesh, organs);
    return still;
}

constexpr const char* kBranching = R"(lsystem: branching
derivation length: 4
angle increment: 30
axiom: A
A --> F[+A]F A
endlsystem
)";

constexpr const char* kThroughHomomorphism = R"(lsystem: homomorphism
derivation length: 4
angle increment: 30
axiom: A
A --> I[+A]I A
homomorphism
I --> F F
A --> @O(0.3)
endlsystem
)";

// Elongating internodes, thickening widths, a leaf on every internode and a sphere at every
// apex (through the homomorphism).
constexpr const char* kGrowing = R"(lsystem: growing
derivation length: 4
angle increment: 35
axiom: !(0.1)A(1)
A(l) --> !(0.06)F(l)[+A(l*0.6)][-~l(0.5)]/(90)F(l)A(l*0.7)
F(l) --> F(l*1.2)
!(w) --> !(w*1.3)
homomorphism
A(l) --> @O(0.15)
endlsystem
)";

// Expected matches by scanning the derived strings: the bones drawn by each module of step
// k+1 (`per` bones per drawing symbol) continue the bones of the step-k module they come from
// when that module is also a drawing symbol.
std::vector<int32_t> expectedBoneMatch(const lsys::LString& from, const lsys::LString& to,
                                       uint32_t drawing, int per) {
    std::vector<int32_t> firstBone(from.size(), -1);
    int32_t bones = 0;
    for (size_t i = 0; i < from.size(); ++i)
        if (from.sym[i] == drawing) {
            firstBone[i] = bones;
            bones += per;
        }
    std::vector<int32_t> match;
    for (size_t i = 0; i < to.size(); ++i) {
        if (to.sym[i] != drawing) continue;
        const int32_t f = firstBone[to.origin[i]];
        for (int j = 0; j < per; ++j) match.push_back(f < 0 ? -1 : f + j);
    }
    return match;
}

void checkMatching(const char* text, const char* drawingSymbol, int per) {
    const lsys::Grammar g = parse(text);
    lsys::DeriveOptions o;
    o.provenance = true;
    lsys::Result<std::vector<lsys::LString>> strings = lsys::deriveAllSteps(g, o);
    ASSERT_TRUE(strings.ok());
    const uint32_t drawing = uint32_t(g.symbolId(drawingSymbol));
    GrowthSequence s = sequence(g);
    ASSERT_EQ(s.stepCount(), 4u);
    for (size_t k = 0; k < s.stepCount(); ++k) {
        const std::vector<int32_t> expected =
            expectedBoneMatch((*strings.value)[k], (*strings.value)[k + 1], drawing, per);
        EXPECT_EQ(s.match(k).bone, expected) << "step " << k;
        // Bones at step k: 2 per (2^k - 1) apexes; matched: all of them.
        const size_t before = s.plant(k).plant.skeleton.size();
        EXPECT_EQ(before, size_t(per) * 2 * ((1u << k) - 1));
        EXPECT_EQ(size_t(std::count_if(expected.begin(), expected.end(),
                                       [](int32_t m) { return m >= 0; })),
                  before);
        // This grammar never moves a drawn segment: a continued bone keeps its transform.
        const turtle::Skeleton& a = s.plant(k).plant.skeleton;
        const turtle::Skeleton& b = s.plant(k + 1).plant.skeleton;
        for (size_t i = 0; i < b.size(); ++i)
            if (expected[i] >= 0) {
                EXPECT_LE(rigidDifference(a.restWorld[size_t(expected[i])], b.restWorld[i]), 1e-6)
                    << "step " << k << " bone " << i;
            }
    }
}

TEST(Growth, MatchesBonesThroughProvenance) { checkMatching(kBranching, "F", 1); }

TEST(Growth, MatchesBonesThroughAHomomorphism) {
    checkMatching(kThroughHomomorphism, "I", 2);
    // Organs: each step-k apex sphere (from A) is continued by the first of the two A's it
    // becomes (the bracketed one), the other is new: step k has 2^k spheres, k+1 has 2^(k+1).
    const lsys::Grammar g = parse(kThroughHomomorphism);
    GrowthSequence s = sequence(g);
    for (size_t k = 0; k < s.stepCount(); ++k) {
        const std::vector<int32_t>& organ = s.match(k).organ;
        ASSERT_EQ(organ.size(), size_t(2) << k);
        const size_t matched =
            size_t(std::count_if(organ.begin(), organ.end(), [](int32_t m) { return m >= 0; }));
        EXPECT_EQ(matched, size_t(1) << k) << k;
    }
}

void checkFractionOne(GrowthSequence& s, size_t k) {
    const Still still = buildStill(s.plant(k + 1).plant, s.options());
    ASSERT_TRUE(s.prepare(k).empty());
    // The frame starts with the still's layout; the dying organs (if any) follow.
    ASSERT_EQ(s.builtVertexCount(k), still.mesh.vertexCount());
    ASSERT_GE(s.stepMesh(k).indices.size(), still.mesh.indices.size());
    EXPECT_TRUE(std::equal(still.mesh.indices.begin(), still.mesh.indices.end(),
                           s.stepMesh(k).indices.begin()));
    std::vector<turtle::Vec3> positions(s.vertexCount(k)), normals(s.vertexCount(k));
    ASSERT_TRUE(s.frame(k, 1.0, positions, normals).empty());
    double worstPosition = 0, worstNormal = 0;
    for (size_t v = 0; v < still.mesh.vertexCount(); ++v) {
        worstPosition = std::max(worstPosition, distance(positions[v], still.mesh.positions[v]));
        worstNormal = std::max(worstNormal, distance(normals[v], still.frameNormals[v]));
    }
    EXPECT_LE(worstPosition, 1e-5) << "step " << k;
    EXPECT_LE(worstNormal, 1e-4) << "step " << k;
}

TEST(Growth, FractionOneIsTheNextStepsMesh) {
    const lsys::Grammar g = parse(kGrowing);
    GrowthSequence s = sequence(g);
    for (size_t k = 0; k < s.stepCount(); ++k) checkFractionOne(s, k);
}

TEST(Growth, FractionOneIsTheNextStepsMeshOnTheDefaultTree) {
    const lsys::Grammar g = parseFile(SYLVA_EXAMPLES_DIR "/default_tree.lsys");
    GrowthSequence s = sequence(g);
    ASSERT_EQ(s.stepCount(), 6u);
    checkFractionOne(s, 3);
    checkFractionOne(s, 5);
    EXPECT_EQ(s.plant(6).plant.skeleton.size(), 367u);
}

TEST(Growth, FractionZeroKeepsStepKAndCollapsesWhatIsNew) {
    const lsys::Grammar g = parse(kGrowing);
    GrowthSequence s = sequence(g);
    for (size_t k = 1; k < s.stepCount(); ++k) {
        const turtle::Plant& a = s.plant(k).plant;
        const turtle::Plant& b = s.plant(k + 1).plant;
        const StepMatch& match = s.match(k);
        turtle::Plant p;
        s.interpolatedPlant(k, 0.0, p);
        ASSERT_EQ(p.skeleton.size(), b.skeleton.size());
        size_t matched = 0, fresh = 0;
        for (size_t i = 0; i < b.skeleton.size(); ++i) {
            const int32_t m = match.bone[i];
            if (m >= 0) {
                ++matched;
                EXPECT_LE(rigidDifference(p.skeleton.restWorld[i], a.skeleton.restWorld[m]), 1e-5);
                EXPECT_EQ(p.skeleton.length[i], a.skeleton.length[m]);
                EXPECT_EQ(p.skeleton.radiusBase[i], a.skeleton.radiusBase[m]);
                EXPECT_EQ(p.skeleton.radiusTip[i], a.skeleton.radiusTip[m]);
                continue;
            }
            ++fresh;
            EXPECT_EQ(p.skeleton.length[i], 0.0f);
            const int32_t parent = b.skeleton.parent[i];
            ASSERT_GE(parent, 0);
            EXPECT_LE(distance(p.skeleton.restWorld[i].translation, tipOf(p.skeleton, parent)),
                      1e-5);
            // Where the parent existed at step k, that is its step-k tip.
            if (match.bone[parent] >= 0) {
                EXPECT_LE(distance(p.skeleton.restWorld[i].translation,
                                   tipOf(a.skeleton, size_t(match.bone[parent]))),
                          1e-5);
            }
            // A new axis starts at zero width.
            if (b.skeleton.order[i] != b.skeleton.order[parent]) {
                EXPECT_EQ(p.skeleton.radiusBase[i], 0.0f);
            }
        }
        EXPECT_GT(matched, 0u);
        EXPECT_GT(fresh, 0u);
        // Organs: matched ones at their step-k frame, new ones at zero size.
        size_t newOrgans = 0;
        for (size_t o = 0; o < b.organs.size(); ++o) {
            const int32_t m = match.organ[o];
            if (m >= 0) {
                EXPECT_LE(rigidDifference(p.organs.frame[o], a.organs.frame[m]), 1e-5);
                EXPECT_NEAR(p.organs.scale[o].x, a.organs.scale[m].x, 1e-6);
            } else {
                ++newOrgans;
                EXPECT_EQ(p.organs.scale[o].x, 0.0f);
            }
        }
        EXPECT_GT(newOrgans, 0u);
        // The mesh: every vertex of a new organ sits at its organ's frame origin, which is
        // its bone's tip at step k.
        ASSERT_TRUE(s.prepare(k).empty());
        std::vector<turtle::Vec3> positions(s.vertexCount(k)), normals(s.vertexCount(k));
        ASSERT_TRUE(s.frame(k, 0.0, positions, normals).empty());
        const turtle::SkinnedMesh organs = turtle::buildOrgans(b, s.options().organs);
        const size_t tubes = s.builtVertexCount(k) - organs.vertexCount();
        // Organ vertices in order: find each organ's by walking buildOrgans' per-organ meshes.
        size_t v = tubes;
        for (size_t o = 0; o < b.organs.size(); ++o) {
            turtle::Plant one = b;
            one.organs = turtle::Organs{};
            auto copy = [&](auto& dst, const auto& src) { dst.push_back(src[o]); };
            copy(one.organs.kind, b.organs.kind);
            copy(one.organs.bone, b.organs.bone);
            copy(one.organs.frame, b.organs.frame);
            copy(one.organs.scale, b.organs.scale);
            copy(one.organs.material, b.organs.material);
            copy(one.organs.module, b.organs.module);
            copy(one.organs.surface, b.organs.surface);
            one.organs.vertexStart = {0, 0};
            const size_t count = turtle::buildOrgans(one, s.options().organs).vertexCount();
            if (match.organ[o] < 0) {
                const turtle::Vec3 origin = p.organs.frame[o].translation;
                for (size_t i = v; i < v + count; ++i) {
                    EXPECT_LE(distance(positions[i], origin), 1e-5) << "organ " << o;
                }
            }
            v += count;
        }
        EXPECT_EQ(v, s.builtVertexCount(k));
        EXPECT_EQ(s.vertexCount(k), s.builtVertexCount(k)) << "nothing dies in this grammar";
        // The tube cage: vertices bound to a new axis's bones only lie within the minimum
        // radius (times the miter) of its attachment point, or the tip cap above it.
        const turtle::Cage cage = turtle::buildTubes(p, s.options().tubes);
        const float reach = 2 * s.options().tubes.minRadius *
                            (1 + s.options().tubes.tipCapHeight + s.options().tubes.miterLimit);
        for (size_t c = 0; c < cage.vertexCount(); ++c) {
            const uint16_t j = cage.joints[c][0];
            if (cage.weights[c][0] < 1 || match.bone[j] >= 0) continue;
            const int32_t parent = b.skeleton.parent[j];
            if (b.skeleton.order[j] == b.skeleton.order[parent]) continue;  // continuation
            EXPECT_LE(distance(cage.positions[c], p.skeleton.restWorld[j].translation), reach);
        }
    }
}

TEST(Growth, JointsStayJoinedAndStepsJoin) {
    const lsys::Grammar g = parse(kGrowing);
    GrowthSequence s = sequence(g);
    for (size_t k = 0; k < s.stepCount(); ++k) {
        turtle::Plant p;
        s.interpolatedPlant(k, 0.37, p);
        for (size_t i = 0; i < p.skeleton.size(); ++i) {
            const int32_t parent = p.skeleton.parent[i];
            if (parent >= 0) {
                EXPECT_LE(distance(p.skeleton.restWorld[i].translation,
                                   tipOf(p.skeleton, size_t(parent))),
                          1e-5);
            }
        }
        if (k + 1 == s.stepCount()) continue;
        turtle::Plant end, start;
        s.interpolatedPlant(k, 1.0, end);
        s.interpolatedPlant(k + 1, 0.0, start);
        const StepMatch& next = s.match(k + 1);
        for (size_t i = 0; i < start.skeleton.size(); ++i) {
            const int32_t m = next.bone[i];
            if (m < 0) continue;
            EXPECT_LE(rigidDifference(start.skeleton.restWorld[i], end.skeleton.restWorld[m]),
                      1e-5);
            EXPECT_NEAR(start.skeleton.length[i], end.skeleton.length[m], 1e-6);
        }
    }
}

TEST(Growth, MidStepInterpolatesLengths) {
    const lsys::Grammar g = parse(kGrowing);
    GrowthOptions o;
    o.easing = Easing::Linear;
    GrowthSequence s = sequence(g, o);
    const size_t k = 2;
    turtle::Plant p;
    s.interpolatedPlant(k, 0.5, p);
    const turtle::Skeleton& a = s.plant(k).plant.skeleton;
    const turtle::Skeleton& b = s.plant(k + 1).plant.skeleton;
    for (size_t i = 0; i < b.size(); ++i) {
        const int32_t m = s.match(k).bone[i];
        const double from = m >= 0 ? a.length[m] : 0.0;
        EXPECT_NEAR(p.skeleton.length[i], 0.5 * (from + b.length[i]), 1e-6) << i;
        // F(l) --> F(l*1.2): a continued internode is 1.2 times longer a step later.
        if (m >= 0) {
            EXPECT_NEAR(b.length[i], 1.2 * a.length[m], 1e-5);
        }
    }
}

TEST(Growth, TheTopologyIsBuiltOncePerStep) {
    const lsys::Grammar g = parse(kGrowing);
    GrowthSequence s = sequence(g);
    EXPECT_EQ(s.topologyBuilds(), 0u);
    std::vector<turtle::Vec3> positions, normals;
    // Forward, then backward, then at sequence times: never a second build of a step.
    for (int pass = 0; pass < 2; ++pass)
        for (size_t i = 0; i < s.stepCount(); ++i) {
            const size_t k = pass == 0 ? i : s.stepCount() - 1 - i;
            for (int f = 0; f <= 8; ++f) {
                if (!s.prepared(k)) {
                    ASSERT_TRUE(s.prepare(k).empty());
                }
                positions.resize(s.vertexCount(k));
                normals.resize(s.vertexCount(k));
                ASSERT_TRUE(s.frame(k, f / 8.0, positions, normals).empty());
            }
        }
    for (double t = 0; t <= double(s.stepCount()); t += 0.3) {
        const size_t k = s.stepAt(t);
        positions.resize(s.vertexCount(k));
        normals.resize(s.vertexCount(k));
        ASSERT_TRUE(s.frameAt(t, positions, normals).empty());
    }
    EXPECT_EQ(s.topologyBuilds(), s.stepCount());
    // A released step is built again, and counted.
    s.release(1);
    EXPECT_FALSE(s.prepared(1));
    positions.assign(1, {});
    EXPECT_FALSE(s.frame(1, 0.5, positions, normals).empty()) << "wrong buffer size";
    EXPECT_EQ(s.topologyBuilds(), s.stepCount() + 1);
}

void checkExtentAtZero(const lsys::Grammar& g, bool fade, bool expectEqual) {
    GrowthOptions options;
    options.fadeDyingOrgans = fade;
    GrowthSequence s = sequence(g, options);
    auto bounds = [](std::span<const turtle::Vec3> p) {
        std::array<float, 6> b{1e30f, 1e30f, 1e30f, -1e30f, -1e30f, -1e30f};
        for (const turtle::Vec3& v : p) {
            b[0] = std::min(b[0], v.x), b[1] = std::min(b[1], v.y), b[2] = std::min(b[2], v.z);
            b[3] = std::max(b[3], v.x), b[4] = std::max(b[4], v.y), b[5] = std::max(b[5], v.z);
        }
        return b;
    };
    for (size_t k = 1; k < s.stepCount(); ++k) {
        const Still still = buildStill(s.plant(k).plant, s.options());
        ASSERT_TRUE(s.prepare(k).empty());
        std::vector<turtle::Vec3> positions(s.vertexCount(k)), normals(s.vertexCount(k));
        ASSERT_TRUE(s.frame(k, 0.0, positions, normals).empty());
        const std::array<float, 6> a = bounds(still.mesh.positions), b = bounds(positions);
        double worst = 0;
        for (int i = 0; i < 6; ++i) worst = std::max(worst, std::abs(double(a[i]) - b[i]));
        if (expectEqual) {
            EXPECT_LE(worst, 1e-4) << "step " << k;
        } else if (k == 1) {
            EXPECT_GT(worst, 1e-2) << "the dying leaves are missing at step 1";
        }
        if (!fade) {
            EXPECT_EQ(s.vertexCount(k), s.builtVertexCount(k));
            continue;
        }
        // The dying organs at fraction 0 are step k's: each vertex is one of the still's
        // (1e-5); at fraction 1 each has shrunk to one point (runs of equal positions, at most
        // one run per dying organ).
        const std::vector<int32_t>& organ = s.match(k).organ;
        const size_t dying =
            s.plant(k).plant.organs.size() -
            size_t(std::count_if(organ.begin(), organ.end(), [](int32_t m) { return m >= 0; }));
        const size_t stillOrgans =
            still.mesh.vertexCount() -
            turtle::buildOrgans(s.plant(k).plant, s.options().organs).vertexCount();
        for (size_t v = s.builtVertexCount(k); v < s.vertexCount(k); ++v) {
            bool found = false;
            for (size_t i = stillOrgans; i < still.mesh.vertexCount() && !found; ++i)
                found = distance(still.mesh.positions[i], positions[v]) <= 1e-5;
            EXPECT_TRUE(found) << "step " << k << " vertex " << v;
        }
        ASSERT_TRUE(s.frame(k, 1.0, positions, normals).empty());
        size_t runs = 0;
        for (size_t v = s.builtVertexCount(k); v < s.vertexCount(k); ++v)
            runs += v == s.builtVertexCount(k) || distance(positions[v], positions[v - 1]) > 1e-6;
        EXPECT_LE(runs, dying) << "step " << k;
        EXPECT_EQ(runs > 0, dying > 0);
    }
}

TEST(Growth, FractionZeroHasStepKsExtent) {
    // The frame at fraction 0 of step k (plant k+1's topology, new parts collapsed, dying
    // organs at full size) covers the same box as step k's still, to 1e-4. Nothing dies in the
    // growing grammar; in the default tree internode leaves die at age 2 (from step 1 to 2 they
    // hold the box's extent), so without the fade the box at step 1 is smaller.
    checkExtentAtZero(parse(kGrowing), true, true);
    const lsys::Grammar tree = parseFile(SYLVA_EXAMPLES_DIR "/default_tree.lsys");
    checkExtentAtZero(tree, true, true);
    checkExtentAtZero(tree, false, false);
}

TEST(Growth, TheCageTopologyDependsOnlyOnTheStructure) {
    // buildTubes on the interpolated skeleton at any fraction gives plant k+1's faces, face
    // materials, vertex count and uvs' u exactly: only positions (and v, weights) change.
    const lsys::Grammar g = parse(kGrowing);
    GrowthSequence s = sequence(g);
    for (size_t k = 0; k < s.stepCount(); ++k) {
        const turtle::Cage end = turtle::buildTubes(s.plant(k + 1).plant, s.options().tubes);
        for (double f : {0.0, 0.3, 1.0}) {
            turtle::Plant p;
            s.interpolatedPlant(k, f, p);
            const turtle::Cage c = turtle::buildTubes(p, s.options().tubes);
            ASSERT_EQ(c.vertexCount(), end.vertexCount());
            EXPECT_EQ(c.faceSize, end.faceSize);
            EXPECT_EQ(c.faceIndices, end.faceIndices);
            EXPECT_EQ(c.faceMaterial, end.faceMaterial);
            for (size_t v = 0; v < c.vertexCount(); ++v) EXPECT_EQ(c.uvs[v][0], end.uvs[v][0]);
        }
    }
}

TEST(Growth, ATriangleLimitStopsAStep) {
    const lsys::Grammar g = parse(kGrowing);
    GrowthOptions o;
    o.maxTriangles = 1000;
    GrowthSequence s = sequence(g, o);
    EXPECT_FALSE(s.prepare(s.stepCount() - 1).empty());
    EXPECT_FALSE(s.prepared(s.stepCount() - 1));
    EXPECT_EQ(s.topologyBuilds(), 0u);
}

TEST(Growth, Easing) {
    EXPECT_EQ(ease(Easing::Smoothstep, 0), 0.0);
    EXPECT_EQ(ease(Easing::Smoothstep, 1), 1.0);
    EXPECT_EQ(ease(Easing::Smoothstep, 0.5), 0.5);
    EXPECT_EQ(ease(Easing::Smoothstep, 0.25), 3.0 / 16 - 2.0 / 64);
    EXPECT_EQ(ease(Easing::Smoothstep, 2), 1.0);
    EXPECT_EQ(ease(Easing::Linear, 0.3), 0.3);
}

}  // namespace
}  // namespace sylva::animate
