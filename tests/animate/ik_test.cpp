// Tests of animate/ik: the five IK solvers on hand-built chains and on a chain derived from a
// grammar. What is checked, and to what tolerance:
// - reachable targets: targets are the tips of random poses inside the joint limits (fixed seed),
//   so each is reachable by construction; from the rest pose every solver ends within 1e-3 of
//   its target (measured by forward kinematics through animate/pose, not by the solver) within
//   the iteration bound stated per solver in iterationBound (finite differences 2000, CCD 5000,
//   Jacobian transpose 2000, DLS 200, FABRIK 500); CCD and the Jacobian transpose must reach
//   95% of the targets, FABRIK 99%, the others all; the shares are printed for the report.
// - limits: the swing (angle from +Y to q +Y) and twist (2 atan2(q_y, q_w)) of every solved bone
//   rotation stay within the bone's limits + 1e-4 rad, also for targets the limits forbid.
// - unreachable targets (twice the chain's length away, no limits): every bone points along the
//   line from the chain's base to the target within 1e-4 rad (the closed-form answer every
//   solver gives by default); how far iterating alone gets is printed for the report.
// - stiffness: on a chain whose base half is 2x thicker (16x stiffer), the thick bones turn less
//   in total than the thin ones; with the thick half at the tip the order reverses.
// - the three uses: a tip following a moving target frame after frame (warm-started: each frame
//   within 1e-3, no bone turning more than 0.1 rad between frames while the target moves 0.01
//   a frame); a flower head following the sun (aim within 1e-3 rad, its tip within 1e-3); a
//   branch pushed aside by a sphere moving through it (the tip outside the sphere, on its
//   surface + margin within 1e-3).
// - an invalid chain (not parent to child) is reported and leaves the pose alone.

#include "animate/ik.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include "animate/pose.h"
#include "animate/rig.h"
#include "lsystem/derive.h"
#include "lsystem/parse.h"
#include "turtle/turtle.h"

namespace sylva::animate {
namespace {

constexpr float kPi = 3.14159265358979f;
// A solve that reports Reached is within 1e-3 of the target by the solver's own forward
// kinematics; measured again through worldTransformOf the float rounding differs by up to
// ~1e-7 relative, so checks of the tip allow 1e-3 + 1e-5.
constexpr float kReached = 1e-3f + 1e-5f;

// A chain of `n` bones of length `length`, bone k turned at rest by `bend` radians about an
// axis alternating between Z and X (so the rest chain is a gentle 3D curve), radii per bone.
turtle::Skeleton makeChain(int n, float length, float bend, const std::vector<float>& radius) {
    turtle::Skeleton s;
    glm::quat q(1, 0, 0, 0);
    glm::vec3 p(0);
    for (int k = 0; k < n; ++k) {
        if (k > 0) q = q * glm::angleAxis(bend, k % 2 ? glm::vec3(0, 0, 1) : glm::vec3(1, 0, 0));
        s.parent.push_back(k - 1);
        s.restWorld.push_back({turtle::Quat{q.x, q.y, q.z, q.w}, turtle::Vec3{p.x, p.y, p.z}});
        s.length.push_back(length);
        s.radiusBase.push_back(radius[size_t(k)]);
        s.radiusTip.push_back(radius[size_t(k)]);
        s.order.push_back(0);
        s.depth.push_back(uint32_t(k));
        s.material.push_back(0);
        s.module.push_back(uint32_t(k));
        p += q * glm::vec3(0, length, 0);
    }
    return s;
}

std::vector<uint32_t> wholeChain(const Rig& rig) {
    std::vector<uint32_t> c(rig.size());
    for (size_t k = 0; k < c.size(); ++k) c[k] = uint32_t(k);
    return c;
}

// Swing: the angle between +Y and q +Y.
float swingOf(glm::quat q) {
    const glm::vec3 y = q * glm::vec3(0, 1, 0);
    return std::acos(std::clamp(y.y / glm::length(y), -1.0f, 1.0f));
}

// Twist about +Y: for q = swing * twist with the swing's axis normal to Y, q_w = s_w t_w and
// q_y = s_w t_y, so the twist angle is 2 atan2(q_y, q_w) (w >= 0 chosen).
float twistOf(glm::quat q) {
    if (q.w < 0) q = -q;
    return 2 * std::atan2(q.y, q.w);
}

// A random rotation within `fraction` of the limits: a swing about a random axis normal to Y,
// then a twist about Y.
glm::quat randomWithin(std::mt19937& rng, const JointLimits& lim, float fraction) {
    std::uniform_real_distribution<float> u(0, 1);
    const float azimuth = 2 * kPi * u(rng);
    const glm::vec3 axis(std::cos(azimuth), 0, std::sin(azimuth));
    const float swing = fraction * lim.swing * u(rng);
    const float twist = fraction * lim.twist * (2 * u(rng) - 1);
    return glm::angleAxis(swing, axis) * glm::angleAxis(twist, glm::vec3(0, 1, 0));
}

glm::vec3 boneDirection(const Rig& rig, const Pose& pose, uint32_t b) {
    return glm::normalize(worldTransformOf(rig, pose, b).rotation * glm::vec3(0, 1, 0));
}

float angleBetween(glm::vec3 a, glm::vec3 b) {
    return std::atan2(glm::length(glm::cross(a, b)), glm::dot(a, b));
}

const IkMethod kMethods[] = {IkMethod::FiniteDifference, IkMethod::Ccd, IkMethod::JacobianTranspose,
                             IkMethod::DampedLeastSquares, IkMethod::Fabrik};

// Iteration bound per solver for the reachable-target test (6 bones, limits, tolerance 1e-3,
// stiffness falling 16x along the chain), and the share of the targets each must reach: CCD
// turns a stiff joint by a fraction of its best angle each sweep, so it converges slowly.
int iterationBound(IkMethod m) {
    switch (m) {
        case IkMethod::FiniteDifference:
            return 2000;
        case IkMethod::Ccd:
            return 5000;
        case IkMethod::JacobianTranspose:
            return 2000;
        case IkMethod::DampedLeastSquares:
            return 200;
        case IkMethod::Fabrik:
            return 500;
    }
    return 0;
}

// FABRIK, whose backward pass knows the limits only as cones, can lock against a limit short of
// a target (1 of the 200 here).
double requiredShare(IkMethod m) {
    if (m == IkMethod::Ccd || m == IkMethod::JacobianTranspose) return 0.95;
    return m == IkMethod::Fabrik ? 0.99 : 1.0;
}

class IkSolver : public ::testing::TestWithParam<IkMethod> {};

std::string methodName(const ::testing::TestParamInfo<IkMethod>& info) {
    std::string s = ikMethodName(info.param);
    for (char& ch : s)
        if (ch == '-') ch = '_';
    return s;
}

// Six bones of length 0.5, tapering radius (so stiffness varies 1 .. 0.5^4 along the chain),
// limits: swing 60 degrees, twist 30 degrees.
Rig limitedChain() {
    Rig rig = buildRig(makeChain(6, 0.5f, 0.15f, {0.1f, 0.095f, 0.09f, 0.08f, 0.065f, 0.05f}));
    for (auto& l : rig.limits) l = JointLimits{kPi / 3, kPi / 6};
    return rig;
}

TEST_P(IkSolver, ReachesRandomReachableTargetsWithinLimits) {
    const IkMethod method = GetParam();
    const Rig rig = limitedChain();
    const std::vector<uint32_t> chain = wholeChain(rig);
    std::mt19937 rng(20261215);
    IkWorkspace work;
    IkOptions options;
    options.maxIterations = iterationBound(method);
    const int targets = 200;
    int reached = 0, maxIterations = 0;
    long totalIterations = 0;
    for (int t = 0; t < targets; ++t) {
        Pose truth = Pose::identity(rig.size());
        for (uint32_t b : chain) truth.rotation[b] = randomWithin(rng, rig.limits[b], 0.95f);
        const glm::vec3 target = chainTip(rig, truth, chain);

        Pose pose = Pose::identity(rig.size());
        const IkResult r = solveIk(method, rig, chain, {target, {}}, options, pose, work);
        const float error = glm::length(chainTip(rig, pose, chain) - target);
        EXPECT_TRUE(r.reachable);
        EXPECT_NEAR(r.error, error, 1e-5f);  // the reported error is the real one
        EXPECT_LE(r.iterations, options.maxIterations);
        if (error <= kReached) {
            ++reached;
            EXPECT_EQ(r.status, IkStatus::Reached);
            totalIterations += r.iterations;
            maxIterations = std::max(maxIterations, r.iterations);
        }
        for (uint32_t b : chain) {
            EXPECT_LE(swingOf(pose.rotation[b]), rig.limits[b].swing + 1e-4f) << "bone " << b;
            EXPECT_LE(std::abs(twistOf(pose.rotation[b])), rig.limits[b].twist + 1e-4f)
                << "bone " << b;
        }
        // Bones are plant segments: only rotations change.
        for (size_t b = 0; b < rig.size(); ++b) {
            EXPECT_EQ(pose.translation[b], glm::vec3(0));
            EXPECT_EQ(pose.scale[b], 1.0f);
        }
    }
    const double share = double(reached) / targets;
    std::printf("[ik] %-18s reached %3d/%d (%.1f%%), iterations mean %.1f max %d (cap %d)\n",
                ikMethodName(method), reached, targets, 100 * share,
                reached ? double(totalIterations) / reached : 0.0, maxIterations,
                options.maxIterations);
    EXPECT_GE(share, requiredShare(method));
}

TEST_P(IkSolver, NeverExceedsTightLimits) {
    // Swing 20 degrees, twist 5 degrees, targets anywhere within reach (most forbidden by the
    // limits): the solved rotations stay inside the limits anyway.
    const IkMethod method = GetParam();
    Rig rig = buildRig(makeChain(5, 0.4f, 0.1f, {0.1f, 0.1f, 0.1f, 0.1f, 0.1f}));
    for (auto& l : rig.limits) l = JointLimits{kPi / 9, kPi / 36};
    const std::vector<uint32_t> chain = wholeChain(rig);
    std::mt19937 rng(7);
    std::uniform_real_distribution<float> u(-1, 1);
    IkWorkspace work;
    IkOptions options;
    options.maxIterations = 100;
    {
        // The workspace first serves the same chain without limits: what it keeps of that
        // solve must not leak into the limited ones.
        Rig free = rig;
        for (auto& l : free.limits) l = JointLimits{};
        Pose pose = Pose::identity(free.size());
        solveIk(method, free, chain, {glm::vec3(1, 0.5f, 0), {}}, options, pose, work);
    }
    for (int t = 0; t < 50; ++t) {
        const glm::vec3 target = 1.8f * glm::vec3(u(rng), u(rng), u(rng));
        Pose pose = Pose::identity(rig.size());
        solveIk(method, rig, chain, {target, {}}, options, pose, work);
        for (uint32_t b : chain) {
            EXPECT_LE(swingOf(pose.rotation[b]), kPi / 9 + 1e-4f);
            EXPECT_LE(std::abs(twistOf(pose.rotation[b])), kPi / 36 + 1e-4f);
        }
    }
}

TEST_P(IkSolver, UnreachableTargetLeavesChainStraightAndPointingAtIt) {
    const IkMethod method = GetParam();
    const Rig rig = buildRig(makeChain(5, 0.4f, 0.2f, {0.1f, 0.1f, 0.1f, 0.1f, 0.1f}));
    const std::vector<uint32_t> chain = wholeChain(rig);
    const float reach = 5 * 0.4f;
    std::mt19937 rng(11);
    std::uniform_real_distribution<float> u(-1, 1);
    IkWorkspace work;
    IkOptions options;
    options.maxIterations = method == IkMethod::FiniteDifference ? 2000 : 500;
    const float tolerance = 1e-4f;
    float rawWorst = 0;  // with straightenUnreachable off: how straight iterating alone gets
    for (int t = 0; t < 20; ++t) {
        glm::vec3 dir(u(rng), u(rng), u(rng));
        dir = glm::normalize(dir);
        const glm::vec3 target = 2 * reach * dir;  // the chain's base is the origin
        Pose pose = Pose::identity(rig.size());
        const IkResult r = solveIk(method, rig, chain, {target, {}}, options, pose, work);
        EXPECT_FALSE(r.reachable);
        EXPECT_NE(r.status, IkStatus::Reached);
        float worst = 0;
        for (uint32_t b : chain)
            worst = std::max(worst, angleBetween(boneDirection(rig, pose, b), dir));
        EXPECT_LE(worst, tolerance) << "target " << t;
        // Straight: the tip is the chain's length from the base, toward the target.
        EXPECT_NEAR(r.error, 2 * reach - reach, 1e-4f * reach);

        IkOptions raw = options;
        raw.straightenUnreachable = false;
        Pose iterated = Pose::identity(rig.size());
        solveIk(method, rig, chain, {target, {}}, raw, iterated, work);
        for (uint32_t b : chain)
            rawWorst = std::max(rawWorst, angleBetween(boneDirection(rig, iterated, b), dir));
    }
    std::printf("[ik] %-18s unreachable, iterating alone: worst bone %.4f rad off the line\n",
                ikMethodName(method), rawWorst);
}

TEST_P(IkSolver, StifferBonesTurnLess) {
    // Four bones; the thick pair (radius 0.1, stiffness 1) and the thin pair (0.05, 1/16).
    // The target, to the side, needs about 80 degrees of bending in all.
    const IkMethod method = GetParam();
    for (bool thickAtBase : {true, false}) {
        const std::vector<float> radius = thickAtBase
                                              ? std::vector<float>{0.1f, 0.1f, 0.05f, 0.05f}
                                              : std::vector<float>{0.05f, 0.05f, 0.1f, 0.1f};
        const Rig rig = buildRig(makeChain(4, 0.5f, 0.0f, radius));
        const std::vector<uint32_t> chain = wholeChain(rig);
        IkWorkspace work;
        IkOptions options;
        options.maxIterations = 2000;
        Pose pose = Pose::identity(rig.size());
        const IkResult r =
            solveIk(method, rig, chain, {glm::vec3(1.0f, 1.4f, 0.3f), {}}, options, pose, work);
        EXPECT_EQ(r.status, IkStatus::Reached) << (thickAtBase ? "thick base" : "thick tip");
        auto turn = [&](uint32_t b) {
            return 2 * std::acos(std::min(1.0f, std::abs(pose.rotation[b].w)));
        };
        const float base = turn(0) + turn(1), tip = turn(2) + turn(3);
        if (thickAtBase)
            EXPECT_LT(base, tip) << "thick base turned " << base << ", thin tip " << tip;
        else
            EXPECT_LT(tip, base) << "thick tip turned " << tip << ", thin base " << base;
    }
}

// A chain from a grammar: seven segments, each pitched 6 degrees and rolled 40 at rest.
Rig grammarChain() {
    const std::string text =
        "lsystem: 1\nderivation length: 7\naxiom: A\nA --> F(0.3)&(6)/(40)A\nendlsystem\n";
    lsys::Result<lsys::Grammar> g = lsys::parseGrammarString(text);
    EXPECT_TRUE(g.ok());
    lsys::Result<lsys::LString> s = lsys::derive(*g.value);
    EXPECT_TRUE(s.ok());
    lsys::Result<turtle::Plant> plant = turtle::interpret(*s.value, *g.value);
    EXPECT_TRUE(plant.ok());
    return buildRig(plant.value->skeleton);
}

TEST_P(IkSolver, TipFollowsMovingTargetContinuously) {
    const IkMethod method = GetParam();
    Rig rig = grammarChain();
    ASSERT_EQ(rig.size(), 7u);
    for (auto& l : rig.limits) l = JointLimits{kPi / 4, kPi / 8};
    const std::vector<uint32_t> chain = chainTo(rig, 6, 7);
    markIkChain(rig, chain);
    // The target circles at radius 0.4 around a point below the rest tip, 0.01 a frame.
    const glm::vec3 tip = rig.restTip(6);
    const glm::vec3 center = tip - glm::vec3(0, 0.3f, 0) - glm::vec3(0.4f, 0, 0);
    IkWorkspace work;
    IkOptions options;
    options.maxIterations = method == IkMethod::FiniteDifference ? 2000 : 500;
    Pose pose = Pose::identity(rig.size());
    Pose previous = pose;
    const int frames = 250;  // 2 pi 0.4 / 0.01 frames: about one turn
    for (int f = 0; f <= frames; ++f) {
        const float a = 0.01f * f / 0.4f;
        const glm::vec3 target = center + 0.4f * glm::vec3(std::cos(a), 0, std::sin(a));
        const IkResult r = solveIk(method, rig, chain, {target, {}}, options, pose, work);
        EXPECT_LE(glm::length(chainTip(rig, pose, chain) - target), kReached) << "frame " << f;
        if (f > 0) {
            for (uint32_t b : chain) {
                const float jump =
                    2 * std::acos(std::min(
                            1.0f, std::abs(glm::dot(pose.rotation[b], previous.rotation[b]))));
                EXPECT_LE(jump, 0.1f) << "frame " << f << " bone " << b;
            }
        }
        previous = pose;
        (void)r;
    }
}

TEST_P(IkSolver, FlowerFollowsTheSun) {
    // A stem of four bones and a flower head (the last bone, free to turn); the stem's top is
    // held 0.1 to the side of its rest position while the head points at the sun, which moves
    // from east to west over the sky in 60 frames.
    const IkMethod method = GetParam();
    Rig rig = buildRig(makeChain(5, 0.3f, 0.05f, {0.05f, 0.05f, 0.04f, 0.04f, 0.03f}));
    for (size_t b = 0; b + 1 < rig.size(); ++b) rig.limits[b] = JointLimits{kPi / 4, kPi / 8};
    const std::vector<uint32_t> chain = wholeChain(rig);
    IkWorkspace work;
    IkOptions options;
    options.maxIterations = method == IkMethod::FiniteDifference ? 2000 : 500;
    Pose pose = Pose::identity(rig.size());
    const glm::vec3 stemTop = rig.restWorld[4].translation + glm::vec3(0.1f, -0.05f, 0);
    for (int f = 0; f <= 60; ++f) {
        const float a = kPi * (0.1f + 0.8f * f / 60.0f);  // sun elevation along its arc
        const glm::vec3 sun = glm::normalize(glm::vec3(std::cos(a), std::sin(a), 0.3f));
        const glm::vec3 headTip = stemTop + 0.3f * sun;
        const IkResult r = solveIk(method, rig, chain, {headTip, sun}, options, pose, work);
        EXPECT_EQ(r.status, IkStatus::Reached) << "frame " << f;
        EXPECT_LE(angleBetween(boneDirection(rig, pose, 4), sun), 1e-3f) << "frame " << f;
        EXPECT_LE(glm::length(chainTip(rig, pose, chain) - headTip), kReached) << "frame " << f;
    }
}

TEST_P(IkSolver, BranchPushedAsideBySphere) {
    // A sphere of radius 0.3 sweeps through the rest position of a branch's tip; whenever the
    // tip would be inside, its target is the nearest point of the sphere's surface plus 0.01.
    const IkMethod method = GetParam();
    Rig rig = buildRig(makeChain(6, 0.3f, 0.1f, {0.06f, 0.055f, 0.05f, 0.045f, 0.04f, 0.035f}));
    for (auto& l : rig.limits) l = JointLimits{kPi / 3, kPi / 6};
    const std::vector<uint32_t> chain = wholeChain(rig);
    const glm::vec3 restTip = rig.restTip(5);
    const float radius = 0.3f;
    IkWorkspace work;
    IkOptions options;
    options.maxIterations = method == IkMethod::FiniteDifference ? 2000 : 500;
    Pose pose = Pose::identity(rig.size());
    int pushed = 0;
    for (int f = 0; f <= 80; ++f) {
        const glm::vec3 center = restTip + glm::vec3(-0.8f + 0.02f * f, 0.1f, 0.05f);
        glm::vec3 target = restTip;
        const glm::vec3 away = restTip - center;
        if (glm::length(away) < radius + 0.01f) {
            target = center + (radius + 0.01f) * glm::normalize(away);
            ++pushed;
        }
        solveIk(method, rig, chain, {target, {}}, options, pose, work);
        const glm::vec3 tip = chainTip(rig, pose, chain);
        EXPECT_GE(glm::length(tip - center), radius) << "frame " << f;
        EXPECT_LE(glm::length(tip - target), kReached) << "frame " << f;
    }
    EXPECT_GT(pushed, 20);  // the sphere did pass through the tip's place
}

INSTANTIATE_TEST_SUITE_P(Methods, IkSolver, ::testing::ValuesIn(kMethods), methodName);

TEST(Ik, InvalidChainIsReportedAndPoseUntouched) {
    const Rig rig = buildRig(makeChain(3, 1, 0, {1, 1, 1}));
    Pose pose = Pose::identity(rig.size());
    IkWorkspace work;
    const std::vector<uint32_t> skip = {0, 2};  // 2's parent is 1, not 0
    const IkResult r =
        solveIk(IkMethod::Fabrik, rig, skip, {glm::vec3(1, 1, 0), {}}, {}, pose, work);
    EXPECT_EQ(r.status, IkStatus::InvalidChain);
    for (size_t b = 0; b < rig.size(); ++b) EXPECT_EQ(pose.rotation[b], glm::quat(1, 0, 0, 0));
    const std::vector<uint32_t> empty;
    EXPECT_EQ(solveIk(IkMethod::Ccd, rig, empty, {}, {}, pose, work).status,
              IkStatus::InvalidChain);
}

TEST(Ik, ClampToLimitsKeepsRotationsInsideAndLeavesInsideOnesAlone) {
    // swing = 90 degrees about X, twist 60 about Y: clamped to (30, 20) degrees.
    const JointLimits lim{kPi / 6, kPi / 9};
    const glm::quat q =
        glm::angleAxis(kPi / 2, glm::vec3(1, 0, 0)) * glm::angleAxis(kPi / 3, glm::vec3(0, 1, 0));
    const glm::quat c = clampToLimits(q, lim);
    EXPECT_NEAR(swingOf(c), kPi / 6, 1e-5f);
    EXPECT_NEAR(twistOf(c), kPi / 9, 1e-5f);
    // The swing keeps its axis: +Y goes toward -Z... rotating +Y about +X by +angle gives
    // (0, cos, sin): the clamped direction is (0, cos 30, sin 30).
    const glm::vec3 y = c * glm::vec3(0, 1, 0);
    EXPECT_NEAR(y.x, 0, 1e-5f);
    EXPECT_NEAR(y.y, std::cos(kPi / 6), 1e-5f);
    EXPECT_NEAR(y.z, std::sin(kPi / 6), 1e-5f);
    const glm::quat inside = glm::angleAxis(0.2f, glm::normalize(glm::vec3(1, 0, 1)));
    const glm::quat same = clampToLimits(inside, lim);
    EXPECT_NEAR(std::abs(glm::dot(same, inside)), 1, 1e-6f);
}

}  // namespace
}  // namespace sylva::animate
