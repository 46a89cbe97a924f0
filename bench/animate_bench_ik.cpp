/// animate_bench, IK part: each solver on a chain with joint limits, one solve a benchmark
/// iteration, cycling through 256 reachable targets (tips of random poses inside the limits,
/// fixed seed), each solve starting from the rest pose. Counters: iters (mean iterations a
/// solve), reached (share of targets reached within tolerance), fail_err (mean final error of
/// the others).
///   - BM_Ik/<method>/<bones>/<tolerance exponent>/<tapered>: 20 bones at tolerance 1e-3 is the
///     issue's target (FABRIK under 5 us, DLS under 30 us); 10 bones at 1e-2 compares with the
///     prototype's figures (FABRIK ~5 iterations 1.6 us, DLS ~18 iterations 11 us, CCD stalling
///     near full reach on 7% of targets). tapered = 1: the radius halves from base to tip, so
///     stiffness falls 16x and mobility is used; 0: one radius, every bone equally mobile.
///   - BM_IkNoLimits/<method>/<bones>/<tolerance exponent>: FABRIK and DLS without limits.
///   - BM_IkFarTargets/<method>: the 20-bone chain, targets beyond 90% of full reach (where CCD
///     and the Jacobian transpose are slow).
///   - BM_IkFollow/<method>: the 20-bone chain (one radius), warm-started: each solve starts from
///     the last one's pose, the target moving 0.01 a solve around a circle of radius 0.5 about a
///     point 0.6 below the rest tip (a tip following a moving target; FABRIK's closed-form curve,
///     used when the tip starts over 3% of the reach away, never enters).
/// The chain: bones of length 3 / n (reach 3), a rest bend of 0.05 rad a joint, limits: swing
/// 45 degrees, twist 20 degrees. Iteration cap 500 (FiniteDifference 2000).

#include <benchmark/benchmark.h>

#include <cmath>
#include <random>
#include <span>
#include <vector>

#include "animate/ik.h"
#include "animate/pose.h"
#include "animate/rig.h"

namespace {

using namespace sylva;
using animate::IkMethod;

constexpr float kPi = 3.14159265358979f;

animate::Rig benchChain(int bones, bool tapered, bool limited = true) {
    turtle::Skeleton s;
    const float length = 3.0f / float(bones);
    glm::quat q(1, 0, 0, 0);
    glm::vec3 p(0);
    for (int k = 0; k < bones; ++k) {
        if (k > 0) q = q * glm::angleAxis(0.05f, k % 2 ? glm::vec3(0, 0, 1) : glm::vec3(1, 0, 0));
        const float r = tapered ? 0.1f * (1 - 0.5f * float(k) / float(bones - 1)) : 0.1f;
        s.parent.push_back(k - 1);
        s.restWorld.push_back({turtle::Quat{q.x, q.y, q.z, q.w}, turtle::Vec3{p.x, p.y, p.z}});
        s.length.push_back(length);
        s.radiusBase.push_back(r);
        s.radiusTip.push_back(r);
        s.order.push_back(0);
        s.depth.push_back(uint32_t(k));
        s.material.push_back(0);
        s.module.push_back(uint32_t(k));
        p += q * glm::vec3(0, length, 0);
    }
    animate::Rig rig = animate::buildRig(s);
    if (limited)
        for (auto& l : rig.limits) l = animate::JointLimits{kPi / 4, kPi / 9};
    return rig;
}

// Tips of random poses within the limits; with minReach > 0 only those at least that far from
// the base (rejection sampling, the swings biased small so that far targets are common).
std::vector<glm::vec3> benchTargets(const animate::Rig& rig, std::span<const uint32_t> chain,
                                    float minReach) {
    std::mt19937 rng(1215);
    std::uniform_real_distribution<float> u(0, 1);
    std::vector<glm::vec3> targets;
    animate::Pose pose = animate::Pose::identity(rig.size());
    while (targets.size() < 256) {
        const float fraction = minReach > 0 ? 0.25f : 0.95f;
        for (uint32_t b : chain) {
            const float azimuth = 2 * kPi * u(rng);
            const glm::vec3 axis(std::cos(azimuth), 0, std::sin(azimuth));
            // Always the 45 / 20 degree limits, also for a chain built without them.
            pose.rotation[b] =
                glm::angleAxis(fraction * (kPi / 4) * u(rng), axis) *
                glm::angleAxis(fraction * (kPi / 9) * (2 * u(rng) - 1), glm::vec3(0, 1, 0));
        }
        const glm::vec3 tip = animate::chainTip(rig, pose, chain);
        if (glm::length(tip) >= minReach) targets.push_back(tip);
    }
    return targets;
}

void runSolves(benchmark::State& state, IkMethod method, int bones, float tolerance, bool tapered,
               float minReachFraction, bool limited = true) {
    const animate::Rig rig = benchChain(bones, tapered, limited);
    std::vector<uint32_t> chain(static_cast<size_t>(bones), 0u);
    for (int k = 0; k < bones; ++k) chain[size_t(k)] = uint32_t(k);
    const std::vector<glm::vec3> targets = benchTargets(rig, chain, minReachFraction * 3.0f);
    animate::IkOptions options;
    options.tolerance = tolerance;
    options.maxIterations = method == IkMethod::FiniteDifference ? 2000 : 500;
    animate::IkWorkspace work;
    animate::Pose pose = animate::Pose::identity(rig.size());
    size_t next = 0;
    double iterations = 0, reached = 0, failError = 0, solves = 0;
    for (auto _ : state) {
        for (uint32_t b : chain) pose.rotation[b] = glm::quat(1, 0, 0, 0);
        const animate::IkResult r =
            animate::solveIk(method, rig, chain, {targets[next], {}}, options, pose, work);
        benchmark::DoNotOptimize(pose.rotation.data());
        next = (next + 1) % targets.size();
        iterations += r.iterations;
        solves += 1;
        if (r.status == animate::IkStatus::Reached)
            reached += 1;
        else
            failError += r.error;
    }
    state.counters["iters"] = iterations / solves;
    state.counters["reached"] = reached / solves;
    state.counters["fail_err"] = solves > reached ? failError / (solves - reached) : 0.0;
}

void BM_Ik(benchmark::State& state) {
    runSolves(state, IkMethod(state.range(0)), int(state.range(1)),
              std::pow(10.0f, -float(state.range(2))), state.range(3) != 0, 0.0f);
    state.SetLabel(animate::ikMethodName(IkMethod(state.range(0))));
}

void BM_IkFarTargets(benchmark::State& state) {
    runSolves(state, IkMethod(state.range(0)), 20, 1e-3f, false, 0.9f);
    state.SetLabel(animate::ikMethodName(IkMethod(state.range(0))));
}

// The same chains without joint limits (targets still from poses inside the 45/20 degree
// limits): what the limits cost.
void BM_IkNoLimits(benchmark::State& state) {
    runSolves(state, IkMethod(state.range(0)), int(state.range(1)),
              std::pow(10.0f, -float(state.range(2))), false, 0.0f, false);
    state.SetLabel(animate::ikMethodName(IkMethod(state.range(0))));
}

void BM_IkFollow(benchmark::State& state) {
    const IkMethod method = IkMethod(state.range(0));
    const int bones = 20;
    const animate::Rig rig = benchChain(bones, false);
    std::vector<uint32_t> chain(static_cast<size_t>(bones), 0u);
    for (int k = 0; k < bones; ++k) chain[size_t(k)] = uint32_t(k);
    const glm::vec3 center =
        animate::chainTip(rig, animate::Pose::identity(rig.size()), chain) - glm::vec3(0, 0.6f, 0);
    const float radius = 0.5f;
    const int frames = int(2 * kPi * radius / 0.01f);
    auto targetAt = [&](int f) {
        const float a = 2 * kPi * float(f) / float(frames);
        return center + radius * glm::vec3(std::cos(a), 0, std::sin(a));
    };
    animate::IkOptions options;
    options.maxIterations = method == IkMethod::FiniteDifference ? 2000 : 500;
    animate::IkWorkspace work;
    animate::Pose pose = animate::Pose::identity(rig.size());
    animate::solveIk(method, rig, chain, {targetAt(0), {}}, options, pose, work);
    int frame = 1;
    double iterations = 0, reached = 0, solves = 0;
    for (auto _ : state) {
        const animate::IkResult r =
            animate::solveIk(method, rig, chain, {targetAt(frame), {}}, options, pose, work);
        benchmark::DoNotOptimize(pose.rotation.data());
        frame = (frame + 1) % frames;
        iterations += r.iterations;
        solves += 1;
        reached += r.status == animate::IkStatus::Reached ? 1 : 0;
    }
    state.counters["iters"] = iterations / solves;
    state.counters["reached"] = reached / solves;
    state.SetLabel(animate::ikMethodName(method));
}

void ikArgs(benchmark::internal::Benchmark* b) {
    for (int method = 0; method < 5; ++method) {
        b->Args({method, 20, 3, 0});
        b->Args({method, 20, 3, 1});
        b->Args({method, 10, 2, 0});
    }
}

}  // namespace

BENCHMARK(BM_Ik)->Apply(ikArgs)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_IkNoLimits)
    ->Args({4, 20, 3})
    ->Args({4, 10, 2})
    ->Args({3, 20, 3})
    ->Args({3, 10, 2})
    ->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_IkFarTargets)->DenseRange(0, 4)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_IkFollow)->Arg(4)->Arg(3)->Unit(benchmark::kMicrosecond);
