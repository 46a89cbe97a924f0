// Poses and forward kinematics (animate/pose.h): a hand-built three-bone chain against matrices
// multiplied out by hand with GLM (T * R products) and against the closed-form tip of a planar
// chain; the identity pose reproduces the rest transforms; translation and scale channels;
// worldTransformOf agrees with the forward pass. Tolerance 1e-5 on unit-sized chains.

#include "animate/pose.h"

#include <gtest/gtest.h>

#include <cmath>
#include <glm/gtc/matrix_transform.hpp>
#include <random>
#include <vector>

#include "fixtures.h"

namespace sylva::animate {
namespace {

constexpr float kTol = 1e-5f;
const float kPi = 3.14159265358979f;

glm::quat aboutZ(float degrees) {
    return glm::angleAxis(glm::radians(degrees), glm::vec3(0, 0, 1));
}

// Three bones straight up +Y from (1, 0, 2), lengths 1, 2 and 1.5, each a child of the last.
Rig threeBoneChain() {
    const glm::quat up(1, 0, 0, 0);
    return buildRig(test::handSkeleton(
        {{-1, up, {1, 0, 2}, 1.0f}, {0, up, {1, 1, 2}, 2.0f}, {1, up, {1, 3, 2}, 1.5f}}));
}

void expectMatrixNear(const glm::mat4& a, const glm::mat4& b, float tol) {
    for (int c = 0; c < 4; ++c)
        for (int r = 0; r < 4; ++r)
            EXPECT_NEAR(a[c][r], b[c][r], tol) << "m[" << c << "][" << r << "]";
}

TEST(ForwardKinematics, ThreeBoneChainEqualsHandMatrices) {
    Rig rig = threeBoneChain();
    Pose pose = Pose::identity(3);
    pose.rotation = {aboutZ(30), aboutZ(45), aboutZ(-20)};
    std::vector<Similarity> world(3);
    worldTransforms(rig, pose, world);

    // W0 = T(1,0,2) Rz(30); W1 = W0 T(0,1,0) Rz(45); W2 = W1 T(0,2,0) Rz(-20).
    const glm::mat4 I(1.0f);
    const glm::vec3 z(0, 0, 1);
    const glm::mat4 w0 = glm::rotate(glm::translate(I, {1, 0, 2}), glm::radians(30.0f), z);
    const glm::mat4 w1 = glm::rotate(glm::translate(w0, {0, 1, 0}), glm::radians(45.0f), z);
    const glm::mat4 w2 = glm::rotate(glm::translate(w1, {0, 2, 0}), glm::radians(-20.0f), z);
    expectMatrixNear(toMat4(world[0]), w0, kTol);
    expectMatrixNear(toMat4(world[1]), w1, kTol);
    expectMatrixNear(toMat4(world[2]), w2, kTol);

    // The tip in closed form: +Y turned by a about +Z is (-sin a, cos a); the angles add up.
    const float a0 = 30 * kPi / 180, a1 = 75 * kPi / 180, a2 = 55 * kPi / 180;
    const glm::vec3 tip(1 - std::sin(a0) - 2 * std::sin(a1) - 1.5f * std::sin(a2),
                        std::cos(a0) + 2 * std::cos(a1) + 1.5f * std::cos(a2), 2);
    const glm::vec3 got = apply(world[2], glm::vec3(0, 1.5f, 0));
    EXPECT_NEAR(got.x, tip.x, kTol);
    EXPECT_NEAR(got.y, tip.y, kTol);
    EXPECT_NEAR(got.z, tip.z, kTol);
}

TEST(ForwardKinematics, IdentityPoseIsTheRestPose) {
    test::TestPlant t = test::buildTestPlant(
        "angle increment: 22\naxiom: A\nderivation length: 4\nA --> F[+A][-/(40)A]&FA\n", 0);
    ASSERT_GT(t.rig.size(), 40u);
    std::vector<Similarity> world(t.rig.size());
    worldTransforms(t.rig, Pose::identity(t.rig.size()), world);
    for (size_t b = 0; b < t.rig.size(); ++b) {
        EXPECT_LT(glm::length(world[b].translation - t.rig.restWorld[b].translation), kTol) << b;
        EXPECT_GT(std::abs(glm::dot(world[b].rotation, t.rig.restWorld[b].rotation)), 1 - 1e-6f);
        EXPECT_NEAR(world[b].scale, 1.0f, 1e-6f);
    }
}

TEST(ForwardKinematics, TranslationAndScaleAreInTheBoneFrame) {
    Rig rig = threeBoneChain();
    Pose pose = Pose::identity(3);
    // P = T(t) R(q) S(s), as glTF's TRS: t is in the bone's rest frame, before its rotation.
    // Bone 0 turned 90 degrees about Z (its +Y now points to -X) and lifted by (0, 0.5, 0) of
    // its rest frame (world +Y here); bone 1 scaled by 0.5 halves bone 2's offset (2 -> 1)
    // and bone 2's own length.
    pose.rotation[0] = aboutZ(90);
    pose.translation[0] = {0, 0.5f, 0};
    pose.scale[1] = 0.5f;
    std::vector<Similarity> world(3);
    worldTransforms(rig, pose, world);
    const glm::vec3 base0 = apply(world[0], glm::vec3(0));
    EXPECT_NEAR(base0.x, 1, kTol);
    EXPECT_NEAR(base0.y, 0.5f, kTol);
    const glm::vec3 base2 = apply(world[2], glm::vec3(0));
    EXPECT_NEAR(base2.x, 1 - 1 - 0.5f * 2, kTol);  // bone 0 (1) + half of bone 1 (2), along -X
    EXPECT_NEAR(base2.y, 0.5f, kTol);
    EXPECT_NEAR(world[2].scale, 0.5f, kTol);
    const glm::vec3 tip2 = apply(world[2], glm::vec3(0, 1.5f, 0));
    EXPECT_NEAR(glm::length(tip2 - base2), 0.75f, kTol);
}

TEST(ForwardKinematics, WorldTransformOfEqualsTheForwardPass) {
    test::TestPlant t = test::buildTestPlant(
        "angle increment: 30\naxiom: A\nderivation length: 3\nA --> F[+A]/(90)F[-A]A\n", 0);
    std::mt19937 rng(7);
    std::uniform_real_distribution<float> u(-1, 1);
    Pose pose = Pose::identity(t.rig.size());
    for (size_t b = 0; b < pose.size(); ++b) {
        pose.rotation[b] =
            glm::normalize(glm::quat(1, 0.3f * u(rng), 0.3f * u(rng), 0.3f * u(rng)));
        pose.translation[b] = 0.05f * glm::vec3(u(rng), u(rng), u(rng));
        pose.scale[b] = 1 + 0.1f * u(rng);
    }
    std::vector<Similarity> world(t.rig.size());
    worldTransforms(t.rig, pose, world);
    for (size_t b = 0; b < t.rig.size(); ++b) {
        const Similarity w = worldTransformOf(t.rig, pose, b);
        EXPECT_LT(glm::length(w.translation - world[b].translation), kTol) << b;
        EXPECT_GT(std::abs(glm::dot(w.rotation, world[b].rotation)), 1 - 1e-6f) << b;
        EXPECT_NEAR(w.scale, world[b].scale, 1e-6f) << b;
    }
}

TEST(Similarity, ComposeInverseAndMatrixAgree) {
    const Similarity a{glm::normalize(glm::quat(0.9f, 0.1f, -0.3f, 0.2f)), {1, -2, 0.5f}, 1.5f};
    const Similarity b{glm::normalize(glm::quat(0.2f, 0.7f, 0.1f, -0.4f)), {-0.3f, 0.2f, 4}, 0.8f};
    expectMatrixNear(toMat4(compose(a, b)), toMat4(a) * toMat4(b), 1e-5f);
    expectMatrixNear(toMat4(inverse(a)), glm::inverse(toMat4(a)), 1e-5f);
    const glm::vec3 p(0.3f, -1, 2);
    const glm::vec4 q = toMat4(a) * glm::vec4(p, 1);
    EXPECT_LT(glm::length(apply(a, p) - glm::vec3(q)), 1e-5f);
    EXPECT_LT(glm::length(apply(toAffine(a), p) - glm::vec3(q)), 1e-5f);
}

}  // namespace
}  // namespace sylva::animate
