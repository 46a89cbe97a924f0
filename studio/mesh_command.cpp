// `sylva mesh`: derive a grammar, build the plant, its subdivided tubes and organs, and write
// one skinned mesh as glTF 2.0 (.glb, .gltf) or OBJ.

#include <fmt/format.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "lsystem/derive.h"
#include "lsystem/parse.h"
#include "studio/commands.h"
#include "studio/grammar_input.h"
#include "studio/memory.h"
#include "turtle/export_gltf.h"
#include "turtle/export_obj.h"
#include "turtle/organs.h"
#include "turtle/subdivide.h"
#include "turtle/tubes.h"
#include "turtle/turtle.h"

namespace sylva::studio {

namespace {

struct MeshOptions {
    std::string file;
    std::string output;
    std::optional<int> steps;
    std::optional<uint64_t> seed;
    int subdiv = 2;
    int sides = 8;
    bool stats = false;
    uint64_t maxTriangles = 20'000'000;
    std::optional<double> widthScale;
};

int runMesh(const MeshOptions& o) {
    using Clock = std::chrono::steady_clock;
    std::vector<std::pair<std::string, double>> times;
    auto t = Clock::now();
    auto lap = [&](const char* stage) {
        auto now = Clock::now();
        times.emplace_back(stage, std::chrono::duration<double>(now - t).count());
        t = now;
    };

    const std::filesystem::path out(o.output);
    const std::string ext = out.extension().string();
    if (ext != ".glb" && ext != ".gltf" && ext != ".obj") {
        printError(o.output, "the output must end in .glb, .gltf or .obj");
        return kExitInput;
    }
    std::optional<lsys::Grammar> grammar = loadGrammar(o.file);
    if (!grammar) return kExitInput;
    const lsys::Grammar& g = *grammar;
    lap("parse");

    lsys::DeriveOptions opt;
    opt.steps = o.steps;
    opt.seed = o.seed;
    turtle::InterpretOptions interpretOptions;
    interpretOptions.lineWidthScale = o.widthScale;
    opt.queryHook = turtle::makeQueryHook(g, interpretOptions);
    // Stay well inside what the machine has (the mesh needs room after the string).
    opt.maxBytes = availableMemoryBytes() / 10 * 4;
    lsys::Result<lsys::Derivation> d = lsys::Derivation::begin(g, opt);
    if (!d.ok()) {
        printDiagnostics(d.diagnostics);
        return kExitRuntime;
    }
    while (d.value->stepsDone() < d.value->stepsTotal()) {
        std::vector<lsys::Diagnostic> e = d.value->step();
        if (!e.empty()) {
            printDiagnostics(e);
            return kExitRuntime;
        }
    }
    if (std::vector<lsys::Diagnostic> e = d.value->finish(); !e.empty()) {
        printDiagnostics(e);
        return kExitRuntime;
    }
    lsys::Result<lsys::LString> s = d.value->interpreted();
    if (!s.ok()) {
        printDiagnostics(s.diagnostics);
        return kExitRuntime;
    }
    lap("derive");

    lsys::Result<turtle::Plant> plant = turtle::interpret(*s.value, g, interpretOptions);
    if (!plant.ok()) {
        for (lsys::Diagnostic& e : plant.diagnostics)
            if (e.file.empty()) e.file = o.file;
        printDiagnostics(plant.diagnostics);
        return kExitRuntime;
    }
    lap("interpret");
    // glTF addresses joints with 16 bits: say so before the expensive stages, not after.
    if ((ext == ".glb" || ext == ".gltf") && plant.value->skeleton.size() > 65536) {
        printError(o.output,
                   fmt::format("the plant has {} bones; glTF skins address at most 65,536 "
                               "(write .obj, or derive fewer steps)",
                               plant.value->skeleton.size()));
        return kExitRuntime;
    }

    turtle::TubeOptions tubeOptions;
    tubeOptions.sides = o.sides;
    turtle::Cage cage = turtle::buildTubes(*plant.value, tubeOptions);
    lap("tubes");
    turtle::SkinnedMesh organs = turtle::buildOrgans(*plant.value);
    lap("organs");

    // The size limit is checked from the face sizes, before the refinement allocates.
    const uint64_t triangles =
        turtle::refinedTriangleCount(cage, o.subdiv) + organs.triangleCount();
    if (triangles > o.maxTriangles) {
        printError(o.output, fmt::format("the mesh would have {} triangles, over the limit of "
                                         "{} (--max-triangles; lower --subdiv or --sides)",
                                         triangles, o.maxTriangles));
        return kExitRuntime;
    }
    turtle::SkinnedMesh mesh;
    if (cage.faceCount() > 0) {
        lsys::Result<turtle::Refinement> r = turtle::buildRefinement(cage, o.subdiv);
        if (!r.ok()) {
            for (lsys::Diagnostic& e : r.diagnostics) e.file = o.output;
            printDiagnostics(r.diagnostics);
            return kExitRuntime;
        }
        lap("refinement");
        mesh = turtle::refine(cage, *r.value);
        lap("refine");
    }
    turtle::MeshExportOptions exportOptions;
    exportOptions.organTriangleStart = mesh.triangleCount();
    turtle::appendMesh(mesh, organs);

    std::vector<lsys::Diagnostic> e =
        ext == ".obj" ? turtle::writeObj(out, *plant.value, mesh, exportOptions)
                      : turtle::writeGltf(out, *plant.value, mesh, exportOptions);
    if (!e.empty()) {
        printDiagnostics(e);
        return kExitRuntime;
    }
    lap("write");

    if (o.stats) {
        std::string text;
        text += fmt::format("bones: {}\n", plant.value->skeleton.size());
        text += fmt::format("organs: {}\n", plant.value->organs.size());
        text += fmt::format("cage: {} vertices, {} faces\n", cage.vertexCount(),
                            cage.faceCount());
        text += fmt::format("mesh: {} vertices, {} triangles ({} on organs)\n",
                            mesh.vertexCount(), mesh.triangleCount(), organs.triangleCount());
        double total = 0;
        for (const auto& [stage, seconds] : times) {
            text += fmt::format("{}: {:.3f} ms\n", stage, seconds * 1e3);
            total += seconds;
        }
        text += fmt::format("total: {:.3f} ms\n", total * 1e3);
        text += fmt::format("process peak resident memory: {:.1f} MiB\n",
                            static_cast<double>(peakResidentBytes()) / (1 << 20));
        std::fputs(text.c_str(), stderr);
    }
    return kExitOk;
}

}  // namespace

void addMeshCommand(CLI::App& app, std::function<int()>& run) {
    auto o = std::make_shared<MeshOptions>();
    CLI::App* cmd = app.add_subcommand(
        "mesh", "Build a grammar's plant and write its skinned mesh (glTF 2.0 or OBJ)");
    cmd->add_option("file", o->file, "Grammar file (.lsys, cpfg syntax)")->required();
    cmd->add_option("-o,--output", o->output, "Output file: .glb, .gltf (with .bin) or .obj")
        ->required();
    cmd->add_option("-n,--steps", o->steps, "Derivation steps (overrides 'derivation length')")
        ->check(CLI::Range(0, 1000000000));
    cmd->add_option("--seed", o->seed, "Random seed (overrides the grammar's 'seed:')");
    cmd->add_option("--subdiv", o->subdiv, "Catmull-Clark subdivision level of the tubes")
        ->check(CLI::Range(0, turtle::kMaxSubdivisionLevel));
    cmd->add_option("--sides", o->sides, "Vertices around each tube ring")
        ->check(CLI::Range(3, 64));
    cmd->add_option("--width-scale", o->widthScale,
                    "World units per line-width unit (overrides 'line width scale:'); for "
                    "grammars written with cpfg pixel widths")
        ->check(CLI::PositiveNumber);
    cmd->add_option("--max-triangles", o->maxTriangles,
                    "Stop with an error if the mesh would exceed this many triangles")
        ->check(CLI::PositiveNumber);
    cmd->add_flag("--stats", o->stats,
                  "Write bone, vertex and triangle counts and the time of each stage to "
                  "standard error");
    cmd->callback([o, &run]() { run = [o]() { return runMesh(*o); }; });
}

}  // namespace sylva::studio
