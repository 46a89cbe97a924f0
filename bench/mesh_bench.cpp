/// mesh_bench: Catmull-Clark refinement and export speed (issue 3, section 7): the stencil
/// table applied to a posed cage (the per-frame path of animation), building the refinement,
/// the rest-pose refine with UVs and influences, and glb writing. The cage is a forest of
/// straight 8-sided tubes built here (rings of 8 at every joint, quad fans as caps, two bones
/// blended per ring), sized so level 2 gives about 290,000 refined vertices, the figure the
/// issue quotes. See bench/README.md.

#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <numbers>
#include <vector>

#include "turtle/export_gltf.h"
#include "turtle/plant.h"
#include "turtle/subdivide.h"

namespace {

using namespace sylva::turtle;

/// `tubes` tubes of `rings` rings of `sides` vertices, side by side on a grid, each ring at
/// a joint between two bones; caps as quad fans around a centre vertex. One bone per segment.
struct Forest {
    Plant plant;
    Cage cage;
};

Forest makeForest(int tubes, int rings, int sides = 8) {
    Forest f;
    Cage& c = f.cage;
    Skeleton& s = f.plant.skeleton;
    const int side = static_cast<int>(std::ceil(std::sqrt(double(tubes))));
    for (int t = 0; t < tubes; ++t) {
        const float x0 = float(t % side), z0 = float(t / side);
        const uint16_t bone0 = static_cast<uint16_t>(s.size() % 60000);
        for (int b = 0; b + 1 < rings; ++b) {
            s.parent.push_back(b == 0 ? -1 : int32_t(s.size() - 1));
            Rigid world;
            world.translation = {x0, 0.2f * float(b), z0};
            s.restWorld.push_back(world);
            s.length.push_back(0.2f);
            s.radiusBase.push_back(0.05f);
            s.radiusTip.push_back(0.05f);
            s.order.push_back(0);
            s.depth.push_back(uint32_t(b));
            s.material.push_back(0);
            s.module.push_back(0);
        }
        const uint32_t base = uint32_t(c.positions.size());
        for (int r = 0; r < rings; ++r)
            for (int k = 0; k < sides; ++k) {
                const float a = 2 * std::numbers::pi_v<float> * float(k) / float(sides);
                c.positions.push_back({x0 + 0.05f * std::cos(a), 0.2f * float(r),
                                       z0 - 0.05f * std::sin(a)});
                c.uvs.push_back({float(k) / float(sides), 0.2f * float(r)});
                const uint16_t lo = uint16_t(bone0 + std::max(0, std::min(r - 1, rings - 2)));
                const uint16_t hi = uint16_t(bone0 + std::min(r, rings - 2));
                c.joints.push_back({lo, hi, 0, 0});
                c.weights.push_back(lo == hi ? std::array<float, 4>{1, 0, 0, 0}
                                             : std::array<float, 4>{0.5f, 0.5f, 0, 0});
            }
        const uint32_t bottom = uint32_t(c.positions.size()), top = bottom + 1;
        c.positions.push_back({x0, -0.02f, z0});
        c.positions.push_back({x0, 0.2f * float(rings - 1) + 0.02f, z0});
        for (int e = 0; e < 2; ++e) {
            c.uvs.push_back({0, 0});
            c.joints.push_back({uint16_t(bone0 + (e ? rings - 2 : 0)), 0, 0, 0});
            c.weights.push_back({1, 0, 0, 0});
        }
        for (int r = 0; r + 1 < rings; ++r)
            for (int k = 0; k < sides; ++k) {
                const uint32_t a = base + uint32_t(r * sides + k);
                const uint32_t b = base + uint32_t(r * sides + (k + 1) % sides);
                c.faceIndices.insert(c.faceIndices.end(),
                                     {a, b, b + uint32_t(sides), a + uint32_t(sides)});
                c.faceSize.push_back(4);
                c.faceMaterial.push_back(0);
            }
        const uint32_t last = base + uint32_t((rings - 1) * sides);
        for (int m = 0; m < sides / 2; ++m) {
            auto ring = [&](uint32_t start, int j) { return start + uint32_t(j % sides); };
            c.faceIndices.insert(c.faceIndices.end(), {bottom, ring(base, 2 * m + 2),
                                                       ring(base, 2 * m + 1), ring(base, 2 * m)});
            c.faceIndices.insert(c.faceIndices.end(), {top, ring(last, 2 * m),
                                                       ring(last, 2 * m + 1), ring(last, 2 * m + 2)});
            c.faceSize.push_back(4);
            c.faceSize.push_back(4);
            c.faceMaterial.push_back(0);
            c.faceMaterial.push_back(0);
        }
    }
    return f;
}

/// About 290,000 refined vertices at level 2: 150 tubes of 15 rings (18,300 cage vertices).
const Forest& forest() {
    static const Forest f = makeForest(150, 15);
    return f;
}

void BM_ApplyStencils(benchmark::State& state) {
    const int level = static_cast<int>(state.range(0));
    const Cage& cage = forest().cage;
    auto r = buildRefinement(cage, level);
    if (!r.ok()) return state.SkipWithError(r.diagnostics[0].message.c_str());
    std::vector<Vec3> posed(cage.positions), out(r.value->refinedVertexCount());
    for (Vec3& p : posed) p.x += 0.1f * p.y;  // a sheared pose
    for (auto _ : state) {
        applyStencils(*r.value, posed.data(), out.data());
        benchmark::DoNotOptimize(out.data());
        benchmark::ClobberMemory();
    }
    state.SetItemsProcessed(int64_t(state.iterations()) * int64_t(out.size()));
    state.counters["cage_vertices"] = double(cage.vertexCount());
    state.counters["refined_vertices"] = double(out.size());
    state.counters["stencil_entries_per_vertex"] =
        double(r.value->stencilEntryCount()) / double(out.size());
    // Time per iteration is the time per frame (the cage posed, the stencils applied).
}
BENCHMARK(BM_ApplyStencils)->Arg(1)->Arg(2)->Arg(3)->Unit(benchmark::kMillisecond);

void BM_BuildRefinement(benchmark::State& state) {
    const Cage& cage = forest().cage;
    size_t refined = 0;
    for (auto _ : state) {
        auto r = buildRefinement(cage, 2);
        if (!r.ok()) return state.SkipWithError(r.diagnostics[0].message.c_str());
        refined = r.value->refinedVertexCount();
        benchmark::DoNotOptimize(r.value->stencilEntryCount());
    }
    state.SetItemsProcessed(int64_t(state.iterations()) * int64_t(refined));
    state.counters["refined_vertices"] = double(refined);
}
BENCHMARK(BM_BuildRefinement)->Unit(benchmark::kMillisecond);

void BM_Refine(benchmark::State& state) {
    const Cage& cage = forest().cage;
    auto r = buildRefinement(cage, 2);
    if (!r.ok()) return state.SkipWithError(r.diagnostics[0].message.c_str());
    for (auto _ : state) {
        SkinnedMesh m = refine(cage, *r.value);
        benchmark::DoNotOptimize(m.positions.data());
    }
    state.SetItemsProcessed(int64_t(state.iterations()) * int64_t(r.value->refinedVertexCount()));
}
BENCHMARK(BM_Refine)->Unit(benchmark::kMillisecond);

void BM_WriteGlb(benchmark::State& state) {
    const Forest& f = forest();
    auto r = buildRefinement(f.cage, 2);
    if (!r.ok()) return state.SkipWithError(r.diagnostics[0].message.c_str());
    const SkinnedMesh mesh = refine(f.cage, *r.value);
    const std::filesystem::path path =
        std::filesystem::temp_directory_path() / "sylva_mesh_bench.glb";
    uintmax_t bytes = 0;
    for (auto _ : state) {
        auto e = writeGltf(path, f.plant, mesh);
        if (!e.empty()) return state.SkipWithError(e[0].message.c_str());
        state.PauseTiming();
        bytes = std::filesystem::file_size(path);
        state.ResumeTiming();
    }
    std::filesystem::remove(path);
    state.SetBytesProcessed(int64_t(state.iterations()) * int64_t(bytes));
    state.counters["file_MB"] = double(bytes) / 1e6;
    state.counters["triangles"] = double(mesh.triangleCount());
}
BENCHMARK(BM_WriteGlb)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
