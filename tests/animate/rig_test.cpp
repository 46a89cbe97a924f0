// The rig (animate/rig.h): path names written out by hand for a bracketed string, names that
// stay put when a later derivation step adds bones elsewhere, children, rest locals that
// compose back to the rest world transforms (1e-6), stiffness (r / r_max)^4 from line widths,
// the nearest tip, chains and IK roles.

#include "animate/rig.h"

#include <gtest/gtest.h>

#include <map>
#include <string>
#include <vector>

#include "animate/pose.h"
#include "fixtures.h"

namespace sylva::animate {
namespace {

using test::buildTestPlant;

std::vector<std::string> names(const Rig& rig) { return rig.name; }

TEST(RigNames, FollowTheBranchPath) {
    // Bones in creation order: F0 main, F1 branch of F0, F2 main, F3 branch of F2, F4 branch of
    // F3, F5 continues F3's branch, F6 main.
    test::TestPlant t = buildTestPlant("axiom: F[+F]F[-F[+F]F]F\n", 0);
    ASSERT_EQ(t.rig.size(), 7u);
    EXPECT_EQ(names(t.rig), (std::vector<std::string>{"r0.0", "r0.0b0.0", "r0.1", "r0.1b0.0",
                                                      "r0.1b0.0b0.0", "r0.1b0.1", "r0.2"}));
    EXPECT_EQ(t.rig.find("r0.1b0.1"), 5u);
    EXPECT_EQ(t.rig.find("r0.2"), 6u);
    EXPECT_FALSE(t.rig.find("r0.3").has_value());
    EXPECT_FALSE(t.rig.find("").has_value());
}

TEST(RigNames, SecondBranchAndSecondRoot) {
    // Two branches off the first bone, then a jump (f starts a new root).
    test::TestPlant t = buildTestPlant("axiom: F[+F][-F]FfF\n", 0);
    ASSERT_EQ(t.rig.size(), 5u);
    EXPECT_EQ(names(t.rig),
              (std::vector<std::string>{"r0.0", "r0.0b0.0", "r0.0b1.0", "r0.1", "r1.0"}));
}

TEST(RigNames, StableWhenLaterStepsAddBranches) {
    // A --> F[+A]A: each step adds bones after every apex. Every bone of step 3 keeps its name
    // in step 4, at the same rest position.
    const std::string g = "angle increment: 30\naxiom: A\nA --> F[+A]A\n";
    test::TestPlant before = buildTestPlant(g, 0, 3), after = buildTestPlant(g, 0, 4);
    ASSERT_EQ(before.rig.size(), 7u);  // 2^3 - 1
    ASSERT_EQ(after.rig.size(), 15u);
    for (size_t b = 0; b < before.rig.size(); ++b) {
        std::optional<uint32_t> same = after.rig.find(before.rig.name[b]);
        ASSERT_TRUE(same.has_value()) << before.rig.name[b];
        const glm::vec3 d =
            after.rig.restWorld[*same].translation - before.rig.restWorld[b].translation;
        EXPECT_LT(glm::length(d), 1e-6f) << before.rig.name[b];
    }
}

TEST(Rig, ChildrenInCreationOrder) {
    test::TestPlant t = buildTestPlant("axiom: F[+F]F[-F[+F]F]F\n", 0);
    const Rig& r = t.rig;
    auto kids = [&](size_t b) {
        auto c = r.childrenOf(b);
        return std::vector<uint32_t>(c.begin(), c.end());
    };
    EXPECT_EQ(kids(0), (std::vector<uint32_t>{1, 2}));
    EXPECT_EQ(kids(1), (std::vector<uint32_t>{}));
    EXPECT_EQ(kids(2), (std::vector<uint32_t>{3, 6}));
    EXPECT_EQ(kids(3), (std::vector<uint32_t>{4, 5}));
    EXPECT_EQ(r.childStart.back(), 6u);  // every bone but the root is someone's child
}

TEST(Rig, RestLocalsComposeToRestWorld) {
    // A deep, turning chain: composing the locals from the root reproduces restWorld.
    test::TestPlant t = buildTestPlant(
        "angle increment: 17\naxiom: A\nderivation length: 60\nA --> F+/(33)&(7)A\n", 0);
    ASSERT_EQ(t.rig.size(), 60u);
    // In float, composing adds a rounding of about 1e-7 of the distance from the origin each
    // bone: the tolerance is 1e-6 of the chain's reach (about 50 units here).
    float reach = 0;
    for (size_t b = 0; b < t.rig.size(); ++b)
        reach = std::max(reach, glm::length(t.rig.restWorld[b].translation));
    Similarity w = t.rig.restLocal[0];
    for (size_t b = 1; b < t.rig.size(); ++b) {
        w = compose(w, t.rig.restLocal[b]);
        const Similarity& rest = t.rig.restWorld[b];
        EXPECT_LT(glm::length(w.translation - rest.translation), 1e-6f * reach) << b;
        EXPECT_GT(std::abs(glm::dot(w.rotation, rest.rotation)), 1 - 1e-6f) << b;
    }
    // A child's rest local translation is its parent's tip: (0, length, 0) in the parent frame.
    for (size_t b = 1; b < t.rig.size(); ++b) {
        EXPECT_NEAR(t.rig.restLocal[b].translation.y, t.rig.length[b - 1], 1e-5f);
        EXPECT_NEAR(t.rig.restLocal[b].translation.x, 0, 1e-5f);
        EXPECT_NEAR(t.rig.restLocal[b].translation.z, 0, 1e-5f);
    }
}

TEST(Rig, StiffnessIsRadiusToTheFourth) {
    // Line widths 4, 2, 1 (radii 2, 1, 0.5): stiffness 1, 1/16, 1/256.
    test::TestPlant t = buildTestPlant("axiom: !(4)F!(2)F!(1)F\n", 0);
    ASSERT_EQ(t.rig.size(), 3u);
    EXPECT_FLOAT_EQ(t.rig.radius[0], 2.0f);
    EXPECT_FLOAT_EQ(t.rig.stiffness[0], 1.0f);
    EXPECT_FLOAT_EQ(t.rig.stiffness[1], 1.0f / 16);
    EXPECT_FLOAT_EQ(t.rig.stiffness[2], 1.0f / 256);
}

TEST(Rig, NearestTipChainsAndRoles) {
    // Main axis of 3 unit bones up +Y; the branch turns 90 degrees toward -X.
    test::TestPlant t = buildTestPlant("angle increment: 90\naxiom: F[+F]FF\n", 0);
    Rig& r = t.rig;
    ASSERT_EQ(r.size(), 4u);
    EXPECT_EQ(nearestTip(r, glm::vec3(0, 3.2f, 0)), 3u);
    EXPECT_EQ(nearestTip(r, glm::vec3(-0.9f, 1, 0)), 1u);  // the branch tip is (-1, 1, 0)
    EXPECT_EQ(chainTo(r, 3, 2), (std::vector<uint32_t>{2, 3}));
    EXPECT_EQ(chainTo(r, 3, 10), (std::vector<uint32_t>{0, 2, 3}));  // stops at the root
    const std::vector<uint32_t> chain = chainTo(r, 3, 3);
    markIkChain(r, chain);
    EXPECT_EQ(r.role[0], IkRole::ChainStart);
    EXPECT_EQ(r.role[1], IkRole::None);
    EXPECT_EQ(r.role[2], IkRole::Middle);
    EXPECT_EQ(r.role[3], IkRole::EndEffector);
    EXPECT_FALSE(nearestTip(Rig{}, glm::vec3(0)).has_value());
}

}  // namespace
}  // namespace sylva::animate
