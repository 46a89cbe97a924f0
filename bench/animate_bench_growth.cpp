/// animate_bench (growth and wind): growth sequences of the default tree
/// (examples/default_tree.lsys, 6 steps) and ABOP Fig 2.8 (examples/abop/fig2_8.lsys, 6
/// steps): the setup of a step (its cage, refinement and mesh, built once) and an in-between
/// frame (interpolated skeleton, tubes, stencils, normals, organs), with the builds counted
/// (`builds` must equal `steps`: no frame rebuilds a refinement); and wind evaluated on the
/// default tree's rig and on ABOP Fig 2.6a at n = 20 (1,048,575 bones).
///   build/bench/animate_bench --benchmark_filter='Growth|Wind'
/// Figures: bench/README.md.

#include <benchmark/benchmark.h>

#include <cstdio>
#include <cstdlib>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "animate/growth.h"
#include "animate/pose.h"
#include "animate/rig.h"
#include "animate/wind.h"
#include "lsystem/derive.h"
#include "lsystem/parse.h"
#include "turtle/tubes.h"
#include "turtle/turtle.h"

namespace {

using namespace sylva;

lsys::Grammar loadGrammar(const std::string& file) {
    lsys::Result<lsys::Grammar> g =
        lsys::parseGrammarFile(std::string(SYLVA_EXAMPLES_DIR) + "/" + file);
    if (!g.ok()) {
        std::fprintf(stderr, "animate_bench: cannot parse %s\n", file.c_str());
        std::exit(1);
    }
    return std::move(*g.value);
}

// The steps of a grammar, derived once per program.
const std::vector<animate::GrowthStep>& growthSteps(const std::string& file) {
    static std::map<std::string, std::vector<animate::GrowthStep>> cache;
    auto it = cache.find(file);
    if (it == cache.end()) {
        const lsys::Grammar g = loadGrammar(file);
        lsys::Result<std::vector<animate::GrowthStep>> steps = animate::deriveGrowthSteps(g);
        if (!steps.ok()) {
            std::fprintf(stderr, "animate_bench: cannot derive %s\n", file.c_str());
            std::exit(1);
        }
        it = cache.emplace(file, std::move(*steps.value)).first;
    }
    return it->second;
}

animate::GrowthSequence makeSequence(const std::string& file) {
    lsys::Result<animate::GrowthSequence> s = animate::GrowthSequence::create(growthSteps(file));
    if (!s.ok()) std::exit(1);
    return std::move(*s.value);
}

// Setting up every step of the sequence (cage, refinement, mesh), per step.
void growthSetup(benchmark::State& state, const std::string& file) {
    animate::GrowthSequence s = makeSequence(file);
    for (auto _ : state) {
        for (size_t k = 0; k < s.stepCount(); ++k) {
            if (!s.prepare(k).empty()) std::exit(1);
        }
        state.PauseTiming();
        for (size_t k = 0; k < s.stepCount(); ++k) s.release(k);
        state.ResumeTiming();
    }
    state.SetItemsProcessed(int64_t(state.iterations() * s.stepCount()));  // steps/s
    state.counters["steps"] = double(s.stepCount());
    state.counters["builds/iteration"] = double(s.topologyBuilds()) / double(state.iterations());
}

// In-between frames, playing the whole sequence forward at `framesPerStep` frames a step, one
// frame an iteration (wrapping around), or the last step's only; the setup of each step
// happens once, untimed, and the builds are counted.
void growthFrame(benchmark::State& state, const std::string& file, bool lastStepOnly = false) {
    animate::GrowthSequence s = makeSequence(file);
    for (size_t k = 0; k < s.stepCount(); ++k)
        if (!s.prepare(k).empty()) std::exit(1);
    const size_t buildsBefore = s.topologyBuilds();
    std::vector<turtle::Vec3> positions, normals;
    const int framesPerStep = 24;
    size_t frame = 0, vertices = 0, largest = 0;
    for (auto _ : state) {
        const size_t k = lastStepOnly ? s.stepCount() - 1 : (frame / framesPerStep) % s.stepCount();
        const double f = double(frame % framesPerStep + 1) / (framesPerStep + 1);
        const size_t n = s.vertexCount(k);
        if (positions.size() != n) {
            state.PauseTiming();
            positions.resize(n);
            normals.resize(n);
            state.ResumeTiming();
        }
        if (!s.frame(k, f, positions, normals).empty()) std::exit(1);
        benchmark::DoNotOptimize(positions.data());
        vertices += n;
        largest = std::max(largest, n);
        ++frame;
    }
    state.SetItemsProcessed(int64_t(vertices));  // vertices/s
    state.counters["steps"] = double(s.stepCount());
    state.counters["builds"] = double(s.topologyBuilds());
    state.counters["builds_in_frames"] = double(s.topologyBuilds() - buildsBefore);
    state.counters["last_step_vertices"] = double(largest);
}

void BM_GrowthSetup_DefaultTree(benchmark::State& state) {
    growthSetup(state, "default_tree.lsys");
}
void BM_GrowthFrame_DefaultTree(benchmark::State& state) {
    growthFrame(state, "default_tree.lsys");
}
void BM_GrowthSetup_Fig2_8(benchmark::State& state) { growthSetup(state, "abop/fig2_8.lsys"); }
void BM_GrowthFrame_Fig2_8(benchmark::State& state) { growthFrame(state, "abop/fig2_8.lsys"); }
// Frames of the last step only (step n-1 -> n: the full-size plant's topology).
void BM_GrowthFrameLastStep_DefaultTree(benchmark::State& state) {
    growthFrame(state, "default_tree.lsys", true);
}
void BM_GrowthFrameLastStep_Fig2_8(benchmark::State& state) {
    growthFrame(state, "abop/fig2_8.lsys", true);
}
// The buildTubes share of a frame: the cage of the last plant, as each frame builds it.
void growthTubes(benchmark::State& state, const std::string& file) {
    const turtle::Plant& plant = growthSteps(file).back().plant;
    for (auto _ : state) {
        turtle::Cage cage = turtle::buildTubes(plant);
        benchmark::DoNotOptimize(cage.positions.data());
    }
    state.counters["bones"] = double(plant.skeleton.size());
}
void BM_GrowthTubesLastStep_DefaultTree(benchmark::State& state) {
    growthTubes(state, "default_tree.lsys");
}
void BM_GrowthTubesLastStep_Fig2_8(benchmark::State& state) {
    growthTubes(state, "abop/fig2_8.lsys");
}
BENCHMARK(BM_GrowthTubesLastStep_DefaultTree)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_GrowthTubesLastStep_Fig2_8)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_GrowthSetup_DefaultTree)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_GrowthFrameLastStep_DefaultTree)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_GrowthFrameLastStep_Fig2_8)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_GrowthFrame_DefaultTree)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_GrowthSetup_Fig2_8)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_GrowthFrame_Fig2_8)->Unit(benchmark::kMillisecond);

struct WindPlant {
    animate::Rig rig;
    animate::WindRig bound;
};

const WindPlant& windPlant(const std::string& file, std::optional<int> steps) {
    static std::map<std::string, std::unique_ptr<WindPlant>> cache;
    auto& slot = cache[file];
    if (!slot) {
        const lsys::Grammar g = loadGrammar(file);
        lsys::DeriveOptions o;
        o.steps = steps;
        lsys::Result<lsys::LString> s = lsys::derive(g, o);
        if (!s.ok()) std::exit(1);
        lsys::Result<lsys::LString> interpreted = lsys::applyHomomorphism(g, *s.value, o);
        if (!interpreted.ok()) std::exit(1);
        lsys::Result<turtle::Plant> plant = turtle::interpret(*interpreted.value, g);
        if (!plant.ok()) std::exit(1);
        slot = std::make_unique<WindPlant>();
        slot->rig = animate::buildRig(plant.value->skeleton);
        slot->bound = animate::bindWind(slot->rig);
    }
    return *slot;
}

// One wind evaluation (all bones) on a reset pose, per iteration; bones/s.
void wind(benchmark::State& state, const WindPlant& p) {
    animate::Pose pose = animate::Pose::identity(p.rig.size());
    const animate::Wind w;
    std::vector<float> scratch;
    double t = 0;
    for (auto _ : state) {
        state.PauseTiming();
        pose.setIdentity(p.rig.size());
        state.ResumeTiming();
        animate::applyWind(p.rig, p.bound, w, t, pose, scratch);
        benchmark::DoNotOptimize(pose.rotation.data());
        t += 1.0 / 30;
    }
    state.SetItemsProcessed(int64_t(state.iterations() * p.rig.size()));
    state.counters["bones"] = double(p.rig.size());
}

void BM_Wind_DefaultTree(benchmark::State& state) {
    wind(state, windPlant("default_tree.lsys", std::nullopt));
}
void BM_Wind_Fig2_6a_n20(benchmark::State& state) {
    wind(state, windPlant("abop/fig2_6a.lsys", 20));
}
BENCHMARK(BM_Wind_DefaultTree)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_Wind_Fig2_6a_n20)->Unit(benchmark::kMillisecond);

}  // namespace
