// `sylva render`: build a grammar's plant (or a scene file's plants, or the built-in default
// tree), place it, frame it and ray-trace it into an image file. Everything the user gave is
// checked before the plant is built, so bad input exits with status 2 before any work.

#include <fmt/format.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <optional>
#include <regex>
#include <string>
#include <vector>

#include "render/camera.h"
#include "render/image.h"
#include "render/render.h"
#include "render/scene.h"
#include "studio/commands.h"
#include "studio/grammar_input.h"
#include "studio/interrupt.h"
#include "studio/memory.h"
#include "studio/plant_build.h"
#include "studio/scene_file.h"
#include "turtle/subdivide.h"

namespace sylva::studio {

namespace {

namespace fs = std::filesystem;

// --aovs adds Z, N.X, N.Y, N.Z and boneId after R, G, B, A.
constexpr int kAovChannels = 5;

struct RenderOptions {
    std::string file;
    std::string output;
    std::optional<int> steps;
    std::optional<uint64_t> seed;
    std::optional<std::string> size;
    std::optional<int> spp;
    std::optional<std::string> camera;
    std::optional<std::string> sun;
    std::optional<float> exposure;
    bool noGround = false;
    bool aovs = false;
    bool floatExr = false;
    std::optional<int> bounces;
    std::optional<int> threads;
    std::optional<int> subdiv;
    std::optional<int> sides;
    std::optional<double> widthScale;
    std::optional<uint64_t> maxTriangles;
    std::optional<uint64_t> maxMemoryMiB;
    bool quiet = false;
};

// 1234567 -> "1,234,567".
std::string grouped(uint64_t n) {
    std::string digits = std::to_string(n), out;
    for (size_t i = 0; i < digits.size(); ++i) {
        if (i > 0 && (digits.size() - i) % 3 == 0) out += ',';
        out += digits[i];
    }
    return out;
}

std::string seconds(double s) {
    if (s < 60) return fmt::format("{:.1f} s", s);
    return fmt::format("{}:{:02}", int(s) / 60, int(s) % 60);
}

// The progress bar on a terminal: `rendering [######------]  42%  1.2 s elapsed, 1.6 s left`,
// redrawn at most ten times a second.
class ProgressBar {
  public:
    explicit ProgressBar(bool enabled) : enabled_(enabled) {}
    bool update(double fraction) {
        if (interrupted()) return false;
        if (!enabled_) return true;
        const auto now = Clock::now();
        const double elapsed = std::chrono::duration<double>(now - start_).count();
        if (fraction < 1 && elapsed - lastDraw_ < 0.1 && drawn_) return true;
        lastDraw_ = elapsed;
        drawn_ = true;
        constexpr int kWidth = 30;
        const int filled = std::clamp(int(std::lround(fraction * kWidth)), 0, kWidth);
        std::string line =
            fmt::format("\rrendering [{}{}] {:3}%  {} elapsed", std::string(size_t(filled), '#'),
                        std::string(size_t(kWidth - filled), '-'), int(std::floor(fraction * 100)),
                        seconds(elapsed));
        if (fraction > 0.02 && fraction < 1)
            line += fmt::format(", {} left", seconds(elapsed * (1 - fraction) / fraction));
        line += "\033[K";
        std::fputs(line.c_str(), stderr);
        std::fflush(stderr);
        return true;
    }
    // Clears the bar's line so the closing line starts clean.
    void clear() {
        if (enabled_ && drawn_) std::fputs("\r\033[K", stderr);
    }

  private:
    using Clock = std::chrono::steady_clock;
    bool enabled_;
    bool drawn_ = false;
    double lastDraw_ = 0;
    Clock::time_point start_ = Clock::now();
};

// Applies the command line on top of the scene; prints each error and returns false on any.
bool applyOptions(const RenderOptions& o, SceneFile& scene) {
    bool ok = true;
    for (ScenePlant& p : scene.plants) {
        if (o.steps) p.request.steps = o.steps;
        if (o.seed) p.request.seed = o.seed;
        if (o.subdiv) p.request.subdiv = *o.subdiv;
        if (o.sides) p.request.sides = *o.sides;
        if (o.widthScale) p.request.widthScale = o.widthScale;
        if (o.maxTriangles) p.request.maxTriangles = *o.maxTriangles;
    }
    if (o.size) {
        static const std::regex kSize("([0-9]{1,9})x([0-9]{1,9})");
        std::smatch m;
        if (!std::regex_match(*o.size, m, kSize)) {
            printError("--size", fmt::format("'{}' is not WIDTHxHEIGHT (e.g. 1280x720)", *o.size));
            ok = false;
        } else {
            const int w = std::stoi(m[1]), h = std::stoi(m[2]);
            if (w < 1 || h < 1 || w > render::kMaxImageSide || h > render::kMaxImageSide) {
                printError("--size", fmt::format("{}: width and height must be from 1 to {}",
                                                 *o.size, render::kMaxImageSide));
                ok = false;
            } else {
                scene.settings.width = w;
                scene.settings.height = h;
            }
        }
    }
    if (o.spp) scene.settings.spp = *o.spp;
    if (o.bounces) scene.settings.bounces = *o.bounces;
    if (o.threads) scene.settings.threads = *o.threads;
    if (o.aovs) scene.settings.aovs = true;
    if (o.exposure) scene.exposure = *o.exposure;
    if (o.noGround) scene.environment.ground.enabled = false;
    if (o.camera) {
        if (auto view = render::parseView(*o.camera)) {
            scene.camera.explicitPlacement = false;
            scene.camera.view = view->first;
            scene.camera.projection = view->second;
        } else {
            printError("--camera", fmt::format("unknown view '{}'; the views are front, side, "
                                               "top and three-quarter, each also with ortho- "
                                               "before it (ortho-front)",
                                               *o.camera));
            ok = false;
        }
    }
    if (o.sun) {
        static const std::regex kSun(
            R"(\s*([-+]?[0-9]*\.?[0-9]+)\s*,\s*([-+]?[0-9]*\.?[0-9]+)\s*)");
        std::smatch m;
        if (!std::regex_match(*o.sun, m, kSun)) {
            printError("--sun", fmt::format("'{}' is not AZIMUTH,ELEVATION in degrees (e.g. "
                                            "135,50)",
                                            *o.sun));
            ok = false;
        } else {
            const float az = std::stof(m[1]), el = std::stof(m[2]);
            if (az < -360 || az > 360 || el < -90 || el > 90) {
                printError("--sun", fmt::format("{}: the azimuth must be from -360 to 360 and "
                                                "the elevation from -90 to 90 degrees",
                                                *o.sun));
                ok = false;
            } else {
                scene.environment.sun.azimuth = az;
                scene.environment.sun.elevation = el;
            }
        }
    }
    if (!o.output.empty()) scene.output = o.output;
    return ok;
}

int runRender(const RenderOptions& o) {
    using Clock = std::chrono::steady_clock;
    const auto start = Clock::now();
    catchInterrupts(o.output.empty() ? std::string("sylva render") : o.output);

    // 1. Everything the user gave, checked before any work.
    SceneFile scene;
    const bool isScene = lowerExtension(o.file) == ".toml";
    if (isScene) {
        lsys::Result<SceneFile> parsed = readSceneFile(o.file);
        if (!parsed.ok()) {
            printDiagnostics(parsed.diagnostics);
            if (parsed.diagnostics.size() > 1 || parsed.diagnostics.front().line > 0)
                std::fputs(fmt::format("{} error{} in {}\n", parsed.diagnostics.size(),
                                       parsed.diagnostics.size() == 1 ? "" : "s", o.file)
                               .c_str(),
                           stderr);
            return kExitInput;
        }
        scene = std::move(*parsed.value);
    } else if (!o.file.empty()) {
        std::error_code ec;
        if (!fs::is_regular_file(o.file, ec)) {
            printError(o.file, "no such grammar file");
            return kExitInput;
        }
        scene.plants.front().request.file = o.file;
    }
    if (!applyOptions(o, scene)) return kExitInput;
    if (scene.output.empty()) {
        printError("sylva render", "no output file: give -o FILE (.png, .jpg, .tif or .exr)" +
                                       std::string(isScene ? " or [render] output" : ""));
        return kExitInput;
    }
    if (std::vector<lsys::Diagnostic> e = render::checkSettings(scene.settings); !e.empty()) {
        printDiagnostics(e);
        return kExitInput;
    }
    lsys::Result<render::ImageFormat> format = render::formatForPath(scene.output);
    if (!format.ok()) {
        for (lsys::Diagnostic& d : format.diagnostics)
            if (d.file.empty()) d.file = scene.output;
        printDiagnostics(format.diagnostics);
        return kExitInput;
    }
    if (scene.settings.aovs && *format.value != render::ImageFormat::Exr) {
        printError(scene.output,
                   "--aovs (depth, normal and bone id channels) needs an .exr "
                   "output");
        return kExitInput;
    }
    if (o.floatExr && *format.value != render::ImageFormat::Exr) {
        printError(scene.output, "--float-exr needs an .exr output");
        return kExitInput;
    }
    if (std::vector<lsys::Diagnostic> e = render::checkWritable(scene.output); !e.empty()) {
        for (lsys::Diagnostic& d : e)
            if (d.file.empty()) d.file = scene.output;
        printDiagnostics(e);
        return kExitInput;
    }
    if (o.output.empty()) catchInterrupts(scene.output);  // the name from the scene file

    // The image is checked against the memory limit before anything is allocated; the plants
    // get what it leaves.
    const MemoryLimit limit = memoryLimit(o.maxMemoryMiB, kDefaultMemoryPercent);
    const uint64_t imageBytes = render::imageBytes(scene.settings.width, scene.settings.height,
                                                   scene.settings.aovs ? kAovChannels : 0);
    if (limit.bytes > 0 && imageBytes >= limit.bytes) {
        printError(scene.output,
                   overMemoryLimit(
                       fmt::format("a {}x{} image{}", scene.settings.width, scene.settings.height,
                                   scene.settings.aovs ? " with --aovs" : ""),
                       imageBytes, limit, "lower --size"));
        return kExitRuntime;
    }

    // 2. The plants and the scene. Every grammar of the scene is read and checked first, so
    // that an error in the last plant's file is reported before minutes go into the first.
    bool grammarsOk = true;
    for (const ScenePlant& p : scene.plants)
        if (!p.request.file.empty() && !loadGrammar(p.request.file)) grammarsOk = false;
    if (!grammarsOk) return kExitInput;
    render::Scene world;
    std::vector<uint32_t> plantIds;
    for (ScenePlant& p : scene.plants) {
        p.request.errorPath = scene.output;
        p.request.memory = limit;
        if (limit.bytes > 0) p.request.memory.bytes -= imageBytes;
        PlantBuild build = buildPlant(p.request);
        if (!build.built) return build.exitCode;
        plantIds.push_back(
            world.addPlant(std::move(build.built->mesh), build.built->organTriangleStart));
    }
    for (const SceneInstance& inst : scene.instances)
        world.addInstance(plantIds[inst.plant], inst.transform);
    if (std::vector<lsys::Diagnostic> e = world.commit(); !e.empty()) {
        printDiagnostics(e);
        return kExitRuntime;
    }
    const render::Bounds bounds = world.bounds();

    render::Camera camera = scene.camera.camera;
    if (!scene.camera.explicitPlacement) {
        if (bounds.empty()) {
            printError(o.file.empty() ? kDefaultPlantName : o.file,
                       "the plant draws nothing, so there is nothing to frame");
            return kExitRuntime;
        }
        const float aspect = float(scene.settings.width) / float(scene.settings.height);
        camera =
            render::frameView(scene.camera.view, scene.camera.projection, world.framingPoints(),
                              aspect, scene.camera.margin, scene.camera.camera.fovY);
    }
    if (std::vector<lsys::Diagnostic> e = render::checkTraceable(world, camera); !e.empty()) {
        for (lsys::Diagnostic& d : e)
            if (d.file.empty()) d.file = scene.output;
        printDiagnostics(e);
        return kExitRuntime;
    }
    // 3. The render, with a progress bar on a terminal.
    ProgressBar bar(!o.quiet && isatty(STDERR_FILENO));
    render::RenderStats stats;
    lsys::Result<render::Image> image = render::render(
        world, camera, scene.environment, scene.palette, scene.settings,
        [&bar](double fraction) { return bar.update(fraction); }, &stats);
    bar.clear();
    exitIfInterrupted();
    if (!image.ok()) {
        printDiagnostics(image.diagnostics);
        return kExitRuntime;
    }
    render::WriteOptions writeOptions;
    writeOptions.exposure = scene.exposure;
    writeOptions.floatExr = o.floatExr;
    if (std::vector<lsys::Diagnostic> e =
            render::writeImage(scene.output, *image.value, writeOptions);
        !e.empty()) {
        for (lsys::Diagnostic& d : e)
            if (d.file.empty()) d.file = scene.output;
        printDiagnostics(e);
        return kExitRuntime;
    }

    if (!o.quiet) {
        const double total = std::chrono::duration<double>(Clock::now() - start).count();
        const uint64_t placed = world.placedTriangleCount();
        std::string where = fmt::format("{} triangles", grouped(placed));
        if (world.instanceCount() > 1)
            where += fmt::format(" in {} instances of {} plant{}", grouped(world.instanceCount()),
                                 world.plantCount(), world.plantCount() == 1 ? "" : "s");
        std::fputs(fmt::format("{}: {}x{}, {} spp, {}: rendered in {:.2f} s, {:.1f} M rays/s "
                               "({} rays); {:.2f} s in all\n",
                               scene.output, scene.settings.width, scene.settings.height,
                               scene.settings.spp, where, stats.seconds,
                               stats.seconds > 0 ? double(stats.rays()) / stats.seconds / 1e6 : 0.0,
                               grouped(stats.rays()), total)
                       .c_str(),
                   stderr);
    }
    return kExitOk;
}

}  // namespace

void addRenderCommand(CLI::App& app, std::function<int()>& run) {
    auto o = std::make_shared<RenderOptions>();
    CLI::App* cmd = app.add_subcommand(
        "render", "Ray-trace a grammar's plant, a scene file or the built-in default tree");
    cmd->add_option("file", o->file,
                    "Grammar file (.lsys) or scene file (.toml); none: the built-in default tree");
    cmd->add_option("-o,--output", o->output,
                    "Image file: .png, .jpg, .tif or .exr (overrides the scene's output)");
    cmd->add_option("-n,--steps", o->steps, "Derivation steps (overrides 'derivation length')")
        ->check(CLI::Range(0, 1000000000));
    cmd->add_option("--seed", o->seed, "Random seed of the grammar (overrides its 'seed:')")
        ->check(checkSeedOption);
    cmd->add_option("--size", o->size, "Image size WIDTHxHEIGHT (default 1280x720)");
    cmd->add_option("--spp", o->spp, "Samples per pixel (default 16)")->check(CLI::Range(1, 65536));
    cmd->add_option("--camera", o->camera,
                    "View framed on the scene: three-quarter (default), front, side, top, or "
                    "ortho- before any of them");
    cmd->add_option("--sun", o->sun, "Sun direction AZIMUTH,ELEVATION in degrees (-30,45)");
    cmd->add_option("--exposure", o->exposure, "Exposure in stops (default 0)")
        ->check(kFinite & CLI::Range(-30.0, 30.0));
    cmd->add_flag("--no-ground", o->noGround, "No ground plane: a transparent background");
    cmd->add_flag("--aovs", o->aovs,
                  "Add depth, normal and bone id channels (needs an .exr output)");
    cmd->add_flag("--float-exr", o->floatExr,
                  "Write EXR as 32-bit float instead of half (needs an .exr output)");
    cmd->add_option("--bounces", o->bounces,
                    "Diffuse bounces of indirect light, 0 or 1 "
                    "(default 0)")
        ->check(CLI::Range(0, 1));
    cmd->add_option("--threads", o->threads, "Render threads (default 0: every core)")
        ->check(CLI::Range(0, 4096));
    cmd->add_option("--subdiv", o->subdiv,
                    "Catmull-Clark subdivision level of the tubes "
                    "(default 2)")
        ->check(CLI::Range(0, turtle::kMaxSubdivisionLevel));
    cmd->add_option("--sides", o->sides, "Vertices around each tube ring (default 8)")
        ->check(CLI::Range(3, 64));
    cmd->add_option("--width-scale", o->widthScale,
                    "World units per line-width unit (overrides 'line width scale:')")
        ->check(kFinite & CLI::PositiveNumber);
    cmd->add_option("--max-triangles", o->maxTriangles,
                    "Stop with an error if a plant's mesh would exceed this many triangles "
                    "(default 20000000)")
        ->check(CLI::PositiveNumber);
    cmd->add_option("--max-memory", o->maxMemoryMiB,
                    "Memory limit in MiB (default: 80% of the memory the process may use)")
        ->check(CLI::PositiveNumber);
    cmd->add_flag("--quiet", o->quiet, "No progress bar and no closing line");
    cmd->callback([o, &run]() { run = [o]() { return runRender(*o); }; });
}

}  // namespace sylva::studio
