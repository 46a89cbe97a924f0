/// animate_bench, keyframes: evaluating the rotation tracks of 100,000 bones a frame (the
/// target: under 5 ms on one core). Each bone has one orientation track of 8 keys about 1 s
/// apart (each bone's keys offset by its own fraction of a second, so the bones change segment
/// on different frames), interpolated by slerp or by the C1 spherical spline (squad), written
/// into a Pose:
///   - Coherent: ClipPlayer at 60 frames a second (one cursor per track: no search, one
///     interval step a second per bone);
///   - Random: evaluate(clip, t, pose) at a random t each frame (a binary search and the
///     interval's set-up per track: the cost of rendering frames out of order).
/// Plus the same per-track work on one track of 8 keys (ns per evaluation).

#include <benchmark/benchmark.h>

#include <random>

#include "animate/track.h"

namespace sylva::animate {
namespace {

constexpr uint32_t kBones = 100'000;
constexpr int kKeys = 8;

Clip makeClip(Interpolation interpolation, uint32_t bones) {
    std::mt19937_64 rng(8);
    std::normal_distribution<float> g;
    std::uniform_real_distribution<double> offset(0, 1);
    Clip clip;
    clip.rotation.reserve(bones);
    clip.rotationBone.reserve(bones);
    for (uint32_t b = 0; b < bones; ++b) {
        QuatTrack track = makeQuatTrack(interpolation);
        const double start = offset(rng);
        glm::quat q(1, 0, 0, 0);
        for (int k = 0; k < kKeys; ++k) {
            const glm::vec3 axis = glm::normalize(glm::vec3(g(rng), g(rng), g(rng)));
            q = glm::normalize(glm::angleAxis(0.6f, axis) * q);
            track.add(start + k, q);
        }
        clip.addRotation(b, std::move(track));
    }
    return clip;
}

const Clip& clipFor(Interpolation interpolation) {
    static const Clip slerp = makeClip(Interpolation::Slerp, kBones);
    static const Clip spline = makeClip(Interpolation::Spline, kBones);
    return interpolation == Interpolation::Spline ? spline : slerp;
}

Interpolation interpolationOf(const benchmark::State& state) {
    return state.range(0) ? Interpolation::Spline : Interpolation::Slerp;
}

void BM_TracksCoherent(benchmark::State& state) {
    const Clip& clip = clipFor(interpolationOf(state));
    ClipPlayer player(clip);
    Pose pose = Pose::identity(kBones);
    int64_t frame = 0;
    for (auto _ : state) {
        // 1 .. 7 s at 60 frames a second, then back to 1 s (one search a loop per track).
        const double t = 1.0 + double(frame % 360) / 60.0;
        player.evaluate(t, pose);
        benchmark::DoNotOptimize(pose.rotation.data());
        ++frame;
    }
    state.SetItemsProcessed(state.iterations() * kBones);
}
BENCHMARK(BM_TracksCoherent)->ArgName("spline")->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

void BM_TracksRandom(benchmark::State& state) {
    const Clip& clip = clipFor(interpolationOf(state));
    Pose pose = Pose::identity(kBones);
    std::mt19937_64 rng(9);
    std::uniform_real_distribution<double> time(0, 8);
    for (auto _ : state) {
        evaluate(clip, time(rng), pose);
        benchmark::DoNotOptimize(pose.rotation.data());
    }
    state.SetItemsProcessed(state.iterations() * kBones);
}
BENCHMARK(BM_TracksRandom)->ArgName("spline")->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

// One track, many evaluations: the per-track cost without the memory traffic of 100k tracks.
void BM_TrackSingle(benchmark::State& state) {
    const Clip& clip = clipFor(interpolationOf(state));
    const QuatTrack& track = clip.rotation[0];
    const bool coherent = state.range(1) != 0;
    TrackCursor<glm::quat> cursor;
    double t = 1.0;
    for (auto _ : state) {
        t = t >= 7 ? 1.0 : t + 1.0 / 60;
        benchmark::DoNotOptimize(coherent ? evaluate(track, cursor, t) : evaluate(track, t));
    }
    state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_TrackSingle)->ArgNames({"spline", "coherent"})->ArgsProduct({{0, 1}, {0, 1}});

}  // namespace
}  // namespace sylva::animate
