// Wind (animate/wind.h) on hand-built rigs. Checks, with their tolerances:
// - zero strength (or a zero direction) leaves any pose unchanged bit for bit;
// - a steady wind (no gusts, no turbulence) on a vertical chain under a horizontal wind gives
//   each bone the analytic deflection D_b = c tanh(strength reach_b / c), reach_b the chain's
//   cumulative length / sqrt(stiffness) over the tip's (1e-6 rad), growing toward the tip, and
//   in a plane the tip's world direction turns by exactly D_tip (1e-5 rad);
// - the bend is capped: at 100x the strength no deflection reaches maxBend and the tip stays
//   upwind of the wind direction;
// - the tip moves downwind; a stiffer sibling bends less than a thinner one;
// - on the default tree (367 bones) at 10x strength with full gusts every deflection is
//   finite, non-negative and within its cap, and every posed rotation is unit (1e-5);
// - continuity: between frames dt apart each deflection changes by at most B dt and each
//   bone's own rotation by at most 2 B dt, B = windDeflectionSpeedBound (stated formula),
//   over 2000 random times (and the bound is not vacuous: the largest change seen is > 5% of
//   it);
// - periodic on request: the pose at t and t + period agree to 1e-6 per quaternion component;
// - the same seed gives the same pose bit for bit, a different seed a different pose; the
//   parallel path (>= 16384 bones) equals the single-threaded path bit for bit.

#include "animate/wind.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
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

// Appends a bone to a skeleton: world frame `q` (x, y, z, w) at `base`.
void addBone(turtle::Skeleton& s, int32_t parent, turtle::Quat q, turtle::Vec3 base, float length,
             float radius, uint16_t order) {
    s.parent.push_back(parent);
    s.restWorld.push_back({q, base});
    s.length.push_back(length);
    s.radiusBase.push_back(radius);
    s.radiusTip.push_back(radius);
    s.order.push_back(order);
    s.depth.push_back(parent < 0 ? 0 : s.depth[size_t(parent)] + 1);
    s.material.push_back(0);
    s.module.push_back(uint32_t(s.module.size()));
}

// A vertical chain of `n` unit bones along +Y, radii 0.1 (1 - 0.12 i).
turtle::Skeleton verticalChain(int n, float x = 0) {
    turtle::Skeleton s;
    for (int i = 0; i < n; ++i)
        addBone(s, i - 1, {0, 0, 0, 1}, {x, float(i), 0}, 1.0f, 0.1f * (1 - 0.12f * i), 0);
    return s;
}

Wind steadyWind() {
    Wind w;
    w.direction = {1, 0, 0};
    w.strength = 0.3f;
    w.gustiness = 0;
    w.turbulence = 0;
    return w;
}

// Angle of a unit quaternion's rotation.
double angleOf(glm::quat q) {
    return 2 * std::atan2(double(glm::length(glm::vec3(q.x, q.y, q.z))), std::abs(double(q.w)));
}

// Angle of the rotation from a to b.
double angleBetween(glm::quat a, glm::quat b) { return angleOf(glm::conjugate(a) * b); }

bool sameBits(const Pose& a, const Pose& b) {
    return a.size() == b.size() &&
           std::memcmp(a.rotation.data(), b.rotation.data(), a.size() * sizeof(glm::quat)) == 0 &&
           std::memcmp(a.translation.data(), b.translation.data(), a.size() * sizeof(glm::vec3)) ==
               0 &&
           std::memcmp(a.scale.data(), b.scale.data(), a.size() * sizeof(float)) == 0;
}

Pose windPose(const Rig& rig, const WindRig& bound, const Wind& wind, double t) {
    Pose p = Pose::identity(rig.size());
    applyWind(rig, bound, wind, t, p);
    return p;
}

TEST(Wind, OnTheDefaultTreeEveryBoneStaysWithinItsCap) {
    // A real plant (367 bones, drooping under tropism, some nearly along the wind): at a
    // strong, gusty wind every deflection is finite, at most min(maxBend, foldFraction *
    // alpha_b), and every posed rotation is a unit quaternion (1e-5).
    lsys::Result<lsys::Grammar> g =
        lsys::parseGrammarFile(std::string(SYLVA_EXAMPLES_DIR) + "/default_tree.lsys");
    ASSERT_TRUE(g.ok());
    lsys::Result<lsys::LString> derived = lsys::derive(*g.value);
    ASSERT_TRUE(derived.ok());
    lsys::Result<lsys::LString> s = lsys::applyHomomorphism(*g.value, *derived.value);
    ASSERT_TRUE(s.ok());
    lsys::Result<turtle::Plant> plant = turtle::interpret(*s.value, *g.value);
    ASSERT_TRUE(plant.ok());
    const Rig rig = buildRig(plant.value->skeleton);
    ASSERT_EQ(rig.size(), 367u);
    const WindRig bound = bindWind(rig);
    Wind wind;
    wind.strength = 3;
    wind.gustiness = 1;
    wind.turbulence = 1;
    wind.direction = {1, 0, 0.5f};
    const glm::vec3 w = glm::normalize(wind.direction);
    std::vector<float> scratch;
    for (double t : {0.0, 1.3, 7.7}) {
        Pose pose = Pose::identity(rig.size());
        applyWind(rig, bound, wind, t, pose, scratch);
        for (size_t b = 0; b < rig.size(); ++b) {
            const double alpha =
                std::acos(std::clamp(double(glm::dot(bound.direction[b], w)), -1.0, 1.0));
            const double d = windDeflection(rig, bound, wind, b, t);
            ASSERT_TRUE(std::isfinite(d)) << b;
            EXPECT_GE(d, 0.0);
            EXPECT_LE(d, std::min(double(wind.maxBend), wind.foldFraction * alpha) + 1e-6) << b;
            EXPECT_EQ(scratch[b], float(d));
            EXPECT_NEAR(glm::length(pose.rotation[b]), 1.0f, 1e-5f) << b;
        }
    }
}

TEST(Wind, ZeroStrengthIsTheIdentityExactly) {
    const Rig rig = buildRig(verticalChain(6));
    const WindRig bound = bindWind(rig);
    Wind wind;
    wind.strength = 0;
    // A non-trivial pose must come back unchanged too.
    Pose before = Pose::identity(rig.size());
    std::mt19937 rng(3);
    std::uniform_real_distribution<float> u(-1, 1);
    for (size_t b = 0; b < rig.size(); ++b)
        before.rotation[b] = glm::normalize(glm::quat(u(rng), u(rng), u(rng), u(rng)));
    Pose after = before;
    applyWind(rig, bound, wind, 1.7, after);
    EXPECT_TRUE(sameBits(before, after));
    wind.strength = 0.5f;
    wind.direction = {0, 0, 0};
    applyWind(rig, bound, wind, 1.7, after);
    EXPECT_TRUE(sameBits(before, after));
    Wind calm;
    calm.strength = 0;
    EXPECT_TRUE(sameBits(windPose(rig, bound, calm, 3.0), Pose::identity(6)));
}

TEST(Wind, SteadyWindGivesTheAnalyticDeflectionGrowingTowardTheTip) {
    const int n = 6;
    const Rig rig = buildRig(verticalChain(n));
    const WindRig bound = bindWind(rig);
    const Wind wind = steadyWind();
    // reach_b = sum_{i<=b} 1/sqrt(s_i) / sum_{i<n} 1/sqrt(s_i), s_i = (r_i / r_0)^4, so
    // 1/sqrt(s_i) = (r_0 / r_i)^2 = 1 / (1 - 0.12 i)^2 (unit lengths: length / mean = 1).
    std::vector<double> cumulative(n);
    double sum = 0;
    for (int i = 0; i < n; ++i) {
        sum += 1 / ((1 - 0.12 * i) * (1 - 0.12 * i));
        cumulative[i] = sum;
    }
    // The cap: min(maxBend = 1, 0.8 * pi/2) = 1 for a vertical bone in a horizontal wind.
    const double cap = 1.0;
    const Pose pose = windPose(rig, bound, wind, 2.5);
    double previous = 0;
    for (int i = 0; i < n; ++i) {
        const double reach = cumulative[i] / sum;
        const double expected = cap * std::tanh(wind.strength * reach / cap);
        EXPECT_NEAR(windDeflection(rig, bound, wind, size_t(i), 2.5), expected, 1e-6) << i;
        EXPECT_GT(expected, previous) << "the deflection grows toward the tip";
        // Own bend: D_i - D_{i-1}, about +Z's negative (Y x X = -Z): toward +X.
        EXPECT_NEAR(angleOf(pose.rotation[i]), expected - previous, 1e-6) << i;
        previous = expected;
    }
    // A steady wind does not move.
    EXPECT_TRUE(sameBits(pose, windPose(rig, bound, wind, 11.0)));
    // In a plane the bends add: the tip's world direction turns by D_tip.
    std::vector<Similarity> world(n);
    worldTransforms(rig, pose, world);
    const glm::vec3 tipDirection = world[n - 1].rotation * glm::vec3(0, 1, 0);
    EXPECT_NEAR(std::acos(double(tipDirection.y)), previous, 1e-5);
    EXPECT_GT(tipDirection.x, 0.0f) << "bends downwind";
}

TEST(Wind, TheBendIsCappedSoNothingFoldsOver) {
    const int n = 12;
    const Rig rig = buildRig(verticalChain(n));
    const WindRig bound = bindWind(rig);
    Wind wind = steadyWind();
    wind.strength = 30;  // 100x
    wind.gustiness = 1;
    wind.turbulence = 1;
    const Pose pose = windPose(rig, bound, wind, 0.3);
    std::vector<Similarity> world(n);
    worldTransforms(rig, pose, world);
    for (int i = 0; i < n; ++i) {
        EXPECT_LT(windDeflection(rig, bound, wind, size_t(i), 0.3), wind.maxBend + 1e-6f);
        const glm::vec3 d = world[i].rotation * glm::vec3(0, 1, 0);
        // The direction stays within maxBend of vertical: never past horizontal (the wind).
        EXPECT_LT(std::acos(double(d.y)), double(wind.maxBend) + 1e-5) << i;
        EXPECT_GT(d.y, 0.0f) << i;
    }
}

TEST(Wind, TheTipMovesDownwind) {
    // A chain leaning 30 degrees toward +Z, wind along (1, 0, 1)/sqrt2 with gusts and sway:
    // at every sampled time the tip is displaced with a positive component along the wind.
    turtle::Skeleton s;
    const float h = float(std::sin(M_PI / 12)), c = float(std::cos(M_PI / 12));  // 30/2 deg
    const turtle::Quat lean{h, 0, 0, c};  // +30 degrees about +X: +Y turns toward +Z
    for (int i = 0; i < 5; ++i)
        addBone(s, i - 1, lean, {0, float(i * std::cos(M_PI / 6)), float(i * 0.5)}, 1.0f,
                0.1f - 0.015f * i, 0);
    const Rig rig = buildRig(s);
    const WindRig bound = bindWind(rig);
    Wind wind;
    wind.direction = {1, 0, 1};
    const glm::vec3 w = glm::normalize(wind.direction);
    std::vector<Similarity> world(rig.size());
    for (int k = 0; k < 50; ++k) {
        const double t = 0.37 * k;
        worldTransforms(rig, windPose(rig, bound, wind, t), world);
        const glm::vec3 tip = apply(world.back(), glm::vec3(0, rig.length.back(), 0));
        EXPECT_GT(glm::dot(tip - rig.restTip(rig.size() - 1), w), 0.0f) << t;
    }
}

TEST(Wind, AStifferBoneBendsLess) {
    // A trunk with two horizontal-free siblings pointing the same way (up), one twice as
    // thick: the same gusts and sway (no turbulence), so only the stiffness differs.
    turtle::Skeleton s;
    addBone(s, -1, {0, 0, 0, 1}, {0, 0, 0}, 1.0f, 0.2f, 0);
    addBone(s, 0, {0, 0, 0, 1}, {0, 1, 0}, 1.0f, 0.1f, 1);
    addBone(s, 0, {0, 0, 0, 1}, {0, 1, 0}, 1.0f, 0.05f, 1);
    const Rig rig = buildRig(s);
    ASSERT_GT(rig.stiffness[1], rig.stiffness[2]);
    const WindRig bound = bindWind(rig);
    Wind wind;
    wind.turbulence = 0;
    for (int k = 0; k < 20; ++k) {
        const Pose pose = windPose(rig, bound, wind, 0.5 * k);
        EXPECT_LT(angleOf(pose.rotation[1]), angleOf(pose.rotation[2])) << k;
        EXPECT_LT(windDeflection(rig, bound, wind, 1, 0.5 * k),
                  windDeflection(rig, bound, wind, 2, 0.5 * k));
    }
}

TEST(Wind, ChangeBetweenFramesIsBoundedByTheStrength) {
    turtle::Skeleton s = verticalChain(8);
    addBone(s, 3, {0.3826834f, 0, 0, 0.9238795f}, {0, 4, 0}, 0.6f, 0.02f, 1);  // a tip branch
    const Rig rig = buildRig(s);
    const WindRig bound = bindWind(rig);
    Wind wind;
    wind.gustiness = 0.8f;
    wind.turbulence = 0.6f;
    wind.frequency = 0.7f;
    const double dt = 1.0 / 60;
    std::mt19937 rng(11);
    std::uniform_real_distribution<double> time(0, 100);
    for (float strength : {0.1f, 0.4f}) {
        wind.strength = strength;
        const double b = windDeflectionSpeedBound(rig, wind);
        // The formula: strength 2 pi (gustiness fg (1 + tau) + (1 + gustiness) tau f_max).
        EXPECT_GT(b, 0);
        double largestSeen = 0;
        for (int k = 0; k < 2000; ++k) {
            const double t = time(rng);
            const Pose p0 = windPose(rig, bound, wind, t), p1 = windPose(rig, bound, wind, t + dt);
            for (size_t i = 0; i < rig.size(); ++i) {
                const double dd = std::abs(double(windDeflection(rig, bound, wind, i, t + dt)) -
                                           windDeflection(rig, bound, wind, i, t));
                EXPECT_LE(dd, b * dt + 1e-6);
                const double own = angleBetween(p0.rotation[i], p1.rotation[i]);
                EXPECT_LE(own, 2 * b * dt + 1e-5);
                largestSeen = std::max(largestSeen, dd);
            }
        }
        EXPECT_GT(largestSeen, 0.05 * b * dt) << "the bound is far from vacuous";
    }
    // The bound scales with the strength.
    wind.strength = 0.1f;
    const double b1 = windDeflectionSpeedBound(rig, wind);
    wind.strength = 0.4f;
    EXPECT_NEAR(windDeflectionSpeedBound(rig, wind), 4 * b1, 1e-9 * b1);
}

TEST(Wind, PeriodicWhenAsked) {
    turtle::Skeleton s = verticalChain(6);
    addBone(s, 2, {0.3826834f, 0, 0, 0.9238795f}, {0, 3, 0}, 0.6f, 0.03f, 1);
    const Rig rig = buildRig(s);
    const WindRig bound = bindWind(rig);
    Wind wind;
    wind.gustiness = 0.9f;
    wind.turbulence = 0.7f;
    wind.period = 7.5;
    for (double t : {0.0, 0.3, 2.9, 6.1, 40.2}) {
        const Pose a = windPose(rig, bound, wind, t), b = windPose(rig, bound, wind, t + 7.5);
        for (size_t i = 0; i < rig.size(); ++i)
            for (int c = 0; c < 4; ++c) EXPECT_NEAR(a.rotation[i][c], b.rotation[i][c], 1e-6);
    }
    // Every frequency a multiple of 1/period.
    EXPECT_DOUBLE_EQ(windFrequency(wind, 0.5), 4 / 7.5);
    EXPECT_DOUBLE_EQ(windFrequency(wind, 0.01), 1 / 7.5);
    // Without the period the same wind does not repeat after 7.5 s.
    wind.period.reset();
    const Pose a = windPose(rig, bound, wind, 0.3), b = windPose(rig, bound, wind, 7.8);
    double largest = 0;
    for (size_t i = 0; i < rig.size(); ++i)
        largest = std::max(largest, angleBetween(a.rotation[i], b.rotation[i]));
    EXPECT_GT(largest, 1e-4);
}

TEST(Wind, SameSeedSamePoseDifferentSeedDifferentPose) {
    turtle::Skeleton s = verticalChain(6);
    addBone(s, 2, {0.3826834f, 0, 0, 0.9238795f}, {0, 3, 0}, 0.6f, 0.03f, 1);
    const Rig rig = buildRig(s);
    const WindRig bound = bindWind(rig);
    Wind wind;
    wind.seed = 42;
    const Pose a = windPose(rig, bound, wind, 3.3);
    EXPECT_TRUE(sameBits(a, windPose(rig, bound, wind, 3.3)));
    wind.seed = 43;
    const Pose b = windPose(rig, bound, wind, 3.3);
    double largest = 0;
    for (size_t i = 0; i < rig.size(); ++i)
        largest = std::max(largest, angleBetween(a.rotation[i], b.rotation[i]));
    EXPECT_GT(largest, 1e-4);
}

TEST(Wind, TheParallelPathEqualsTheSingleThreadedOne) {
    // 1000 chains of 10 bones (10,000: one thread) and the same forest twice over (20,000:
    // parallel); the first copy's bones have the same inputs, so the same bits.
    turtle::Skeleton small, large;
    for (int copy = 0; copy < 2; ++copy)
        for (int c = 0; c < 1000; ++c) {
            for (turtle::Skeleton* s : {&small, &large}) {
                if (copy == 1 && s == &small) continue;
                const int32_t first = int32_t(s->size());
                for (int i = 0; i < 10; ++i)
                    addBone(*s, i == 0 ? -1 : first + i - 1, {0, 0, 0, 1},
                            {float(c % 40) + 100.0f * copy, float(i), float(c / 40)}, 1.0f,
                            0.1f * (1 - 0.08f * i), 0);
            }
        }
    const Rig rigSmall = buildRig(small), rigLarge = buildRig(large);
    const WindRig boundSmall = bindWind(rigSmall), boundLarge = bindWind(rigLarge);
    const Wind wind;
    const Pose a = windPose(rigSmall, boundSmall, wind, 5.25);
    const Pose b = windPose(rigLarge, boundLarge, wind, 5.25);
    ASSERT_EQ(b.size(), 2 * a.size());
    EXPECT_EQ(std::memcmp(a.rotation.data(), b.rotation.data(), a.size() * sizeof(glm::quat)), 0);
}

}  // namespace
}  // namespace sylva::animate
