// Skinning (animate/skin.h): the identity pose reproduces the rest mesh (1e-6 of the plant's
// size, both methods); a pose that moves every bone by one rigid motion moves the whole mesh
// and its normals by it (1e-5 of the size); a vertex bound to one bone moves with that bone's
// matrix W_k * inverse(restWorld_k), computed independently with GLM's 4x4 inverse; linear
// blending is the weighted sum of the bones' transformed points; and the volume a twisted and
// a bent joint keep under linear and dual-quaternion skinning (printed, and DQS keeps more).

#include "animate/skin.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <random>
#include <sstream>
#include <vector>

#include "fixtures.h"

namespace sylva::animate {
namespace {

std::string readFile(const std::string& path) {
    std::ifstream in(path);
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
}

float plantSize(const turtle::Plant& p) {
    return glm::length(toGlm(p.boundsMax) - toGlm(p.boundsMin));
}

// The default tree at 3 steps: tubes with leaves (organs), one root.
const test::TestPlant& smallTree() {
    static const test::TestPlant t = test::buildTestPlant(
        readFile(std::string(SYLVA_EXAMPLES_DIR) + "/default_tree.lsys"), 1, 3);
    return t;
}

std::vector<Similarity> worldOf(const Rig& rig, const Pose& pose) {
    std::vector<Similarity> world(rig.size());
    worldTransforms(rig, pose, world);
    return world;
}

TEST(Skin, IdentityPoseReproducesTheRestMesh) {
    const test::TestPlant& t = smallTree();
    ASSERT_GT(t.organs.vertexCount(), 0u);
    ASSERT_GT(t.rig.size(), 10u);
    const float tol = 1e-6f * plantSize(t.plant);
    for (SkinMethod method : {SkinMethod::Linear, SkinMethod::DualQuaternion}) {
        PosedPlant posed;
        posePlant(t.rig, t.skin(), worldOf(t.rig, Pose::identity(t.rig.size())), method, posed);
        ASSERT_EQ(posed.positions.size(), t.mesh.vertexCount());
        float worst = 0, worstNormal = 0;
        for (size_t v = 0; v < posed.positions.size(); ++v) {
            worst = std::max(worst,
                             glm::length(toGlm(posed.positions[v]) - toGlm(t.mesh.positions[v])));
            worstNormal = std::max(worstNormal,
                                   glm::length(toGlm(posed.normals[v]) - toGlm(t.mesh.normals[v])));
        }
        EXPECT_LT(worst, tol) << int(method);
        EXPECT_LT(worstNormal, 1e-4f) << int(method);  // float normals of small faces
    }
}

TEST(Skin, OneRigidMotionOfTheRootMovesEverythingRigidly) {
    const test::TestPlant& t = smallTree();
    const Rig& rig = t.rig;
    ASSERT_EQ(rig.parent[0], -1);
    for (size_t b = 1; b < rig.size(); ++b) ASSERT_GE(rig.parent[b], 0);  // one tree
    // Turn the root bone by R about its base and lift it by 0.3 (in its frame): every posed point
    // is base + R' (p - base) + lift, with R' the rotation in world space.
    Pose pose = Pose::identity(rig.size());
    const glm::quat r = glm::angleAxis(0.7f, glm::normalize(glm::vec3(0.3f, 0.2f, 1)));
    pose.rotation[0] = r;
    pose.translation[0] = {0, 0.3f, 0};
    const Similarity& rest = rig.restWorld[0];
    const glm::quat rWorld = rest.rotation * r * glm::conjugate(rest.rotation);
    const glm::vec3 lift = rest.rotation * glm::vec3(0, 0.3f, 0);
    const float tol = 1e-5f * plantSize(t.plant);
    for (SkinMethod method : {SkinMethod::Linear, SkinMethod::DualQuaternion}) {
        PosedPlant posed;
        posePlant(rig, t.skin(), worldOf(rig, pose), method, posed);
        float worst = 0, worstNormal = 0;
        for (size_t v = 0; v < posed.positions.size(); ++v) {
            const glm::vec3 p = toGlm(t.mesh.positions[v]);
            const glm::vec3 want = rest.translation + rWorld * (p - rest.translation) + lift;
            worst = std::max(worst, glm::length(toGlm(posed.positions[v]) - want));
            worstNormal = std::max(worstNormal, glm::length(toGlm(posed.normals[v]) -
                                                            rWorld * toGlm(t.mesh.normals[v])));
        }
        EXPECT_LT(worst, tol) << int(method);
        EXPECT_LT(worstNormal, 1e-4f) << int(method);
    }
}

TEST(Skin, VertexBoundToOneBoneMovesWithIt) {
    const test::TestPlant& t = smallTree();
    const Rig& rig = t.rig;
    std::mt19937 rng(11);
    std::uniform_real_distribution<float> u(-1, 1);
    Pose pose = Pose::identity(rig.size());
    for (size_t b = 0; b < rig.size(); ++b)
        pose.rotation[b] =
            glm::normalize(glm::quat(1, 0.2f * u(rng), 0.2f * u(rng), 0.2f * u(rng)));
    const std::vector<Similarity> world = worldOf(rig, pose);
    PosedPlant posed;
    posePlant(rig, t.skin(), world, SkinMethod::Linear, posed);
    // Organs: every vertex has one influence of weight 1.
    const size_t first = t.refinement->refinedVertexCount();
    size_t checked = 0;
    for (size_t v = 0; v < t.organs.vertexCount(); ++v) {
        ASSERT_EQ(t.organs.weights[v][0], 1.0f);
        const size_t k = t.organs.joints[v][0];
        const glm::mat4 m = toMat4(world[k]) * glm::inverse(toMat4(rig.restWorld[k]));
        const glm::vec3 want = glm::vec3(m * glm::vec4(toGlm(t.organs.positions[v]), 1));
        EXPECT_LT(glm::length(toGlm(posed.positions[first + v]) - want), 2e-5f) << v;
        ++checked;
    }
    EXPECT_GT(checked, 100u);
}

TEST(Skin, LinearBlendIsTheWeightedSumOfTheBonesPoints) {
    std::vector<Affine> m(2);
    m[0] = toAffine(Similarity{glm::angleAxis(0.5f, glm::vec3(0, 0, 1)), {1, 0, 0}, 1});
    m[1] = toAffine(Similarity{glm::angleAxis(-1.2f, glm::vec3(1, 0, 0)), {0, 2, -1}, 0.5f});
    const std::vector<turtle::Vec3> rest{{0.3f, 1.0f, -0.2f}};
    const std::vector<std::array<uint16_t, 4>> joints{{0, 1, 0, 0}};
    const std::vector<std::array<float, 4>> weights{{0.25f, 0.75f, 0, 0}};
    std::vector<turtle::Vec3> out(1);
    skinLinear(SkinInput{rest, {}, joints, weights}, m, out);
    const glm::vec3 p = toGlm(rest[0]);
    const glm::vec3 want = 0.25f * apply(m[0], p) + 0.75f * apply(m[1], p);
    EXPECT_LT(glm::length(toGlm(out[0]) - want), 1e-6f);
}

// Volume enclosed by a closed triangle mesh: (1/6) sum p0 . (p1 x p2) (divergence theorem).
double enclosedVolume(const std::vector<turtle::Vec3>& p, const std::vector<uint32_t>& tri,
                      size_t triangles) {
    double v = 0;
    for (size_t i = 0; i < triangles; ++i) {
        const glm::dvec3 a = toGlm(p[tri[3 * i]]), b = toGlm(p[tri[3 * i + 1]]),
                         c = toGlm(p[tri[3 * i + 2]]);
        v += glm::dot(a, glm::cross(b, c));
    }
    return v / 6;
}

TEST(Skin, TwistedAndBentJointsKeepMoreVolumeUnderDualQuaternions) {
    // Two bones of length 2 and radius 0.3 on one axis; the joint blends over its whole length
    // (blendFraction 1), so the twist and bend show in the skin between the bones.
    test::TestPlant t;
    t.plant.skeleton = test::handSkeleton({{-1, glm::quat(1, 0, 0, 0), {0, 0, 0}, 2.0f, 0.3f},
                                           {0, glm::quat(1, 0, 0, 0), {0, 2, 0}, 2.0f, 0.3f}});
    turtle::TubeOptions tubes;
    tubes.sides = 8;
    tubes.segmentsPerBone = 4;
    tubes.blendFraction = 1;
    t.cage = turtle::buildTubes(t.plant, tubes);
    t.refinement = std::move(*turtle::buildRefinement(t.cage, 2).value);
    t.mesh = turtle::refine(t.cage, *t.refinement);
    t.rig = buildRig(t.plant.skeleton);
    const size_t triangles = t.mesh.triangleCount();
    const double rest = enclosedVolume(t.mesh.positions, t.mesh.indices, triangles);
    ASSERT_GT(rest, 0.9 * 3.14159 * 0.09 * 4 * 0.8);  // about pi r^2 h, less the rounded caps

    struct Case {
        const char* name;
        glm::quat rotation;
    };
    const Case cases[] = {
        {"twist 90", glm::angleAxis(glm::radians(90.0f), glm::vec3(0, 1, 0))},
        {"twist 150", glm::angleAxis(glm::radians(150.0f), glm::vec3(0, 1, 0))},
        {"bend 90", glm::angleAxis(glm::radians(90.0f), glm::vec3(0, 0, 1))},
    };
    for (const Case& c : cases) {
        Pose pose = Pose::identity(2);
        pose.rotation[1] = c.rotation;
        double kept[2];
        for (SkinMethod method : {SkinMethod::Linear, SkinMethod::DualQuaternion}) {
            PosedPlant posed;
            posePlant(t.rig, t.skin(), worldOf(t.rig, pose), method, posed);
            kept[int(method)] = enclosedVolume(posed.positions, t.mesh.indices, triangles) / rest;
        }
        std::printf("[ volume   ] %-9s linear blend keeps %.3f, dual quaternions %.3f\n", c.name,
                    kept[0], kept[1]);
        EXPECT_GT(kept[1], kept[0]) << c.name;
        EXPECT_GT(kept[1], 0.9) << c.name;  // DQS: at most a tenth lost
    }
}

}  // namespace
}  // namespace sylva::animate
