/// render_bench: the renderer's speed figures (targets in bench/README.md) as a plain program that prints a
/// summary table (each figure over several runs: min, median, max). The plant is built the way
/// `sylva mesh` / `sylva render` build a user's plant (parse, derive with the turtle's query
/// hook, homomorphism, interpret, tubes, organs, Catmull-Clark level 2, one mesh with the organs
/// after the tubes). Measured:
///   raw     Embree alone on the renderer's camera rays (rtcIntersect1, rtcIntersect16 on 4x4
///           packets) and on the rays the renderer spawns from the hits (rtcOccluded1/16 toward
///           the sun, rtcOccluded1 / rtcIntersect1 over the hemisphere), 1 and 2 threads;
///   render  render::render with RenderStats: rays per second, frame times, ratio to raw;
///   build   Scene::commit of about a million triangles, and the refit after updatePose;
///   forest  1000 instances of the tree against the one tree, same size and samples.
/// See bench/README.md for the workloads and targets.

#include <embree3/rtcore.h>
#include <pmmintrin.h>
#include <sys/resource.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>
#include <time.h>
#include <xmmintrin.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <limits>
#include <map>
#include <mutex>
#include <optional>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "lsystem/derive.h"
#include "lsystem/parse.h"
#include "render/camera.h"
#include "render/embree_scene.h"
#include "render/sampling.h"
#include "render/image.h"
#include "render/render.h"
#include "render/scene.h"
#include "studio/plant_build.h"
#include "turtle/export_gltf.h"
#include "turtle/export_obj.h"
#include "turtle/organs.h"
#include "turtle/subdivide.h"
#include "turtle/tubes.h"
#include "turtle/turtle.h"

namespace {

namespace render = sylva::render;
namespace turtle = sylva::turtle;
namespace lsys = sylva::lsys;
namespace studio = sylva::studio;
using render::Vec3;
using Clock = std::chrono::steady_clock;

constexpr float kInf = std::numeric_limits<float>::infinity();

double since(Clock::time_point t) {
    return std::chrono::duration<double>(Clock::now() - t).count();
}

/// CPU seconds of the calling thread (not counting time it was preempted).
double threadCpu() {
    timespec t{};
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
    return double(t.tv_sec) + 1e-9 * double(t.tv_nsec);
}

/// User + system CPU seconds of the whole process (every thread).
double processCpu() {
    rusage ru{};
    getrusage(RUSAGE_SELF, &ru);
    auto sec = [](timeval t) { return double(t.tv_sec) + 1e-6 * double(t.tv_usec); };
    return sec(ru.ru_utime) + sec(ru.ru_stime);
}

[[noreturn]] void die(const std::string& message) {
    std::fprintf(stderr, "render_bench: %s\n", message.c_str());
    std::exit(1);
}

void dieOn(const std::vector<lsys::Diagnostic>& e, const std::string& what) {
    if (e.empty()) return;
    std::string m = what + ":";
    for (const lsys::Diagnostic& d : e) m += "\n  " + d.message;
    die(m);
}

// ---- options ---------------------------------------------------------------------------------
struct Options {
    std::string grammar = std::string(SYLVA_EXAMPLES_DIR) + "/default_tree.lsys";
    std::optional<int> steps;
    /// The plant of the build figure: about a million triangles.
    std::string buildGrammar = std::string(SYLVA_EXAMPLES_DIR) + "/default_tree.lsys";
    std::optional<int> buildSteps = 7;
    int width = 1280, height = 720;
    int spp = 16;
    int rawSpp = 4;  ///< samples per pixel of the raw and 1-thread passes
    int runs = 3;
    int forest = 1000;
    int bounces = -1;            ///< -1: both 0 and 1
    int threads = 2;             ///< the multi-threaded figures
    std::set<std::string> only;  ///< empty: everything
    std::string exportPath;      ///< write the plant's mesh (.glb/.obj) and stop
    std::string imagePath;       ///< write the last 2-thread frame here (PNG, EXR, ...)
    bool cyclesMatch = false;    ///< print one machine-readable line for cycles-compare.sh
    bool noGround = false;
};

void usage() {
    std::puts(
        "render_bench [--grammar FILE] [-n STEPS] [--build-grammar FILE] [--build-steps N]\n"
        "             [--size WxH] [--spp N] [--raw-spp N] [--runs N] [--forest N]\n"
        "             [--bounces 0|1] [--threads N] [--only raw,render,build,forest|frame]\n"
        "             [--image out.png] [--no-ground] [--export mesh.glb|mesh.obj]\n"
        "             [--cycles-match]   (one render per run, figures on one line each)");
}

Options parseOptions(int argc, char** argv) {
    Options o;
    for (int i = 1; i < argc; ++i) {
        const std::string a = argv[i];
        auto next = [&]() -> std::string {
            if (i + 1 >= argc) die("missing value after " + a);
            return argv[++i];
        };
        if (a == "--grammar")
            o.grammar = next();
        else if (a == "-n" || a == "--steps")
            o.steps = std::stoi(next());
        else if (a == "--build-grammar")
            o.buildGrammar = next();
        else if (a == "--build-steps")
            o.buildSteps = std::stoi(next());
        else if (a == "--size") {
            const std::string s = next();
            if (std::sscanf(s.c_str(), "%dx%d", &o.width, &o.height) != 2) die("bad --size " + s);
        } else if (a == "--spp")
            o.spp = std::stoi(next());
        else if (a == "--raw-spp")
            o.rawSpp = std::stoi(next());
        else if (a == "--runs")
            o.runs = std::max(1, std::stoi(next()));
        else if (a == "--forest")
            o.forest = std::stoi(next());
        else if (a == "--bounces")
            o.bounces = std::stoi(next());
        else if (a == "--threads")
            o.threads = std::stoi(next());
        else if (a == "--only") {
            std::stringstream ss(next());
            for (std::string w; std::getline(ss, w, ',');) o.only.insert(w);
        } else if (a == "--export")
            o.exportPath = next();
        else if (a == "--image")
            o.imagePath = next();
        else if (a == "--cycles-match")
            o.cyclesMatch = true;
        else if (a == "--no-ground")
            o.noGround = true;
        else if (a == "-h" || a == "--help") {
            usage();
            std::exit(0);
        } else {
            usage();
            die("unknown option " + a);
        }
    }
    return o;
}

// ---- statistics over runs ----------------------------------------------------------------------
struct Range {
    std::vector<double> v;
    void add(double x) { v.push_back(x); }
    double min() const { return v.empty() ? 0 : *std::min_element(v.begin(), v.end()); }
    double max() const { return v.empty() ? 0 : *std::max_element(v.begin(), v.end()); }
    double median() const {
        if (v.empty()) return 0;
        std::vector<double> s = v;
        std::sort(s.begin(), s.end());
        return s.size() % 2 ? s[s.size() / 2] : 0.5 * (s[s.size() / 2 - 1] + s[s.size() / 2]);
    }
};

/// "median (min-max)" with `scale` applied and printf format `f` for each number.
std::string fmtRange(const Range& r, double scale = 1, const char* f = "%.2f") {
    char a[64], b[64], c[64];
    std::snprintf(a, sizeof a, f, r.median() * scale);
    std::snprintf(b, sizeof b, f, r.min() * scale);
    std::snprintf(c, sizeof c, f, r.max() * scale);
    return std::string(a) + " (" + b + "-" + c + ")";
}

// ---- the plant, built by the program's own pipeline (studio/plant_build.h) ---------------------
struct BuiltPlant {
    turtle::Plant plant;
    turtle::SkinnedMesh mesh;
    size_t organTriangleStart = 0;
    double seconds = 0;
};

BuiltPlant buildPlant(const std::string& file, std::optional<int> steps) {
    const auto t0 = Clock::now();
    studio::PlantRequest request;
    request.file = file;
    request.steps = steps;
    request.errorPath = file;
    request.maxTriangles = UINT64_MAX;  // the bench's plants are chosen for their size
    studio::PlantBuild build = studio::buildPlant(request);  // prints its own errors
    if (!build.built) std::exit(1);
    BuiltPlant b;
    b.plant = std::move(build.built->plant);
    b.mesh = std::move(build.built->mesh);
    b.organTriangleStart = build.built->organTriangleStart;
    b.seconds = since(t0);
    return b;
}

render::Bounds meshBounds(const turtle::SkinnedMesh& m) {
    render::Bounds b;
    for (const Vec3& p : m.positions) {
        b.min = {std::min(b.min.x, p.x), std::min(b.min.y, p.y), std::min(b.min.z, p.z)};
        b.max = {std::max(b.max.x, p.x), std::max(b.max.y, p.y), std::max(b.max.z, p.z)};
    }
    return b;
}

// ---- small helpers for the raw rays: the renderer's own (render/sampling.h) ---------------
using namespace render::math;  // NOLINT

void setRay(RTCRay& r, Vec3 o, Vec3 d, float tfar) {
    r.org_x = o.x, r.org_y = o.y, r.org_z = o.z;
    r.dir_x = d.x, r.dir_y = d.y, r.dir_z = d.z;
    r.tnear = 0, r.tfar = tfar, r.time = 0, r.mask = 0xFFFFFFFF, r.id = 0, r.flags = 0;
}
void setRay16(RTCRay16& r, int k, Vec3 o, Vec3 d, float tfar) {
    r.org_x[k] = o.x, r.org_y[k] = o.y, r.org_z[k] = o.z;
    r.dir_x[k] = d.x, r.dir_y[k] = d.y, r.dir_z[k] = d.z;
    r.tnear[k] = 0, r.tfar[k] = tfar, r.time[k] = 0, r.mask[k] = 0xFFFFFFFF, r.id[k] = k;
    r.flags[k] = 0;
}

/// A packet's valid mask: Embree reads it with 64-byte loads.
struct alignas(64) Mask16 {
    int v[16];
    int& operator[](int k) { return v[k]; }
    int operator[](int k) const { return v[k]; }
    const int* data() const { return v; }
};

// ---- raw Embree ----------------------------------------------------------------------------
enum Kernel {
    kIntersect1,          ///< camera rays, one at a time
    kIntersect16,         ///< camera rays, 4x4 packets (COHERENT, as the renderer)
    kOccludedSun1,        ///< from each camera hit (plant or ground) toward the sun disc
    kOccludedSun16,       ///< the same rays in the 16 lanes of their camera packet
    kOccludedSun1M,       ///< the same rays as one stream per tile (rtcOccluded1M)
    kOccludedSky1,        ///< cosine-weighted over the hemisphere, to the ground (bounces 0)
    kOccludedSky16,       ///< the same rays in the 16 lanes of their camera packet
    kOccludedSky1M,       ///< the same rays as one stream per tile
    kIntersectSky1,       ///< the same rays with rtcIntersect1 (the bounce ray of bounces 1)
    kIntersectSky16,      ///< the same rays with rtcIntersect16
    kOccludedSkyPlant1,   ///< kOccludedSky1, only the rays leaving the plant
    kOccludedSkyGround1,  ///< kOccludedSky1, only the rays leaving the ground
    kKernels
};
constexpr const char* kKernelName[kKernels] = {
    "rtcIntersect1  camera rays",         "rtcIntersect16 camera rays (4x4)",
    "rtcOccluded1   hit -> sun",          "rtcOccluded16  hit -> sun",
    "rtcOccluded1M  hit -> sun (stream)", "rtcOccluded1   hit -> sky",
    "rtcOccluded16  hit -> sky",          "rtcOccluded1M  hit -> sky (stream)",
    "rtcIntersect1  hit -> sky (bounce)", "rtcIntersect16 hit -> sky (bounce)",
    "  rtcOccluded1 sky, from the plant", "  rtcOccluded1 sky, from the ground"};

/// True when the ray meets the box (slab test): a ray that misses the scene's bounds needs no
/// Embree query (the renderer answers those itself and does not count them).
bool hitsBox(const render::Bounds& b, Vec3 o, Vec3 d, float tfar) {
    float t0 = 0, t1 = tfar;
    const float org[3] = {o.x, o.y, o.z}, dir[3] = {d.x, d.y, d.z};
    const float lo[3] = {b.min.x, b.min.y, b.min.z}, hi[3] = {b.max.x, b.max.y, b.max.z};
    for (int a = 0; a < 3; ++a) {
        const float inv = 1.0f / dir[a];
        float tn = (lo[a] - org[a]) * inv, tf = (hi[a] - org[a]) * inv;
        if (tn > tf) std::swap(tn, tf);
        t0 = std::max(t0, tn), t1 = std::min(t1, tf);
        if (t0 > t1) return false;
    }
    return true;
}

struct RawResult {
    uint64_t rays[kKernels] = {};
    uint64_t blocked[kKernels] = {};        ///< occlusion kernels: rays found occluded (a check)
    uint64_t culledSun = 0, culledSky = 0;  ///< secondary rays dropped: they miss the bounds
    /// CPU seconds of the tracing threads inside the kernel loops, summed over threads.
    double threadSeconds[kKernels] = {};
    double wall = 0;
    void add(const RawResult& o) {
        for (int k = 0; k < kKernels; ++k) {
            rays[k] += o.rays[k];
            blocked[k] += o.blocked[k];
            threadSeconds[k] += o.threadSeconds[k];
        }
        culledSun += o.culledSun, culledSky += o.culledSky;
    }
    /// Rays per CPU-second of a tracing thread.
    double perThread(int k) const { return threadSeconds[k] > 0 ? rays[k] / threadSeconds[k] : 0; }
};

/// The camera's frame, as render.cpp computes it.
struct CameraFrame {
    Vec3 position, u, v, w;
    float tanY, aspect;
    CameraFrame(const render::Camera& c, int W, int H) {
        position = c.position;
        w = normalize(c.position - c.target);
        u = normalize(cross(c.up, w));
        v = cross(w, u);
        aspect = float(W) / float(H);
        tanY = std::tan(c.fovY * kPi / 360.0f);
    }
    Vec3 dir(float sx, float sy) const {
        return normalize(u * (sx * tanY * aspect) + v * (sy * tanY) - w);
    }
};

/// Traces the renderer's camera rays (tiles of 16x16, 4x4 blocks, `spp` tent-jittered samples
/// per pixel) over the whole image, timing kernel `measured` alone: per tile the rays are made
/// first, secondary kernels get the hits of an untimed rtcIntersect16 pass (which also warms
/// the caches as the renderer's camera ray does before its shadow and sky rays).
RawResult traceRawKernel(const render::Scene& scene, const render::Camera& camera, int W, int H,
                         int spp, int threads, const render::Environment& env, Kernel measured) {
    const render::Scene::Impl& impl = scene.impl();
    RTCScene top = impl.top.get();
    const CameraFrame cam(camera, W, H);
    const render::Bounds sb = scene.bounds();
    const Vec3 ext = sb.max - sb.min;
    const float eps = std::max(std::sqrt(dot(ext, ext)), 1e-3f) * 2e-5f;
    const float groundY = render::groundHeight(env.ground, sb);
    const Vec3 sunDir = env.sun.direction();
    const float cosMax = std::cos(env.sun.angularRadius * kPi / 180.0f);
    const bool ground = env.ground.enabled;

    constexpr int T = 16;
    const int tilesX = (W + T - 1) / T, tilesY = (H + T - 1) / T;
    RawResult total;
    std::mutex m;

    auto tile = [&](int t) {
        _MM_SET_FLUSH_ZERO_MODE(_MM_FLUSH_ZERO_ON);
        _MM_SET_DENORMALS_ZERO_MODE(_MM_DENORMALS_ZERO_ON);
        const int x0 = (t % tilesX) * T, y0 = (t / tilesX) * T;
        RawResult r;
        // Camera rays of the tile, packet by packet (block, sample).
        thread_local std::vector<RTCRayHit16> packets;
        thread_local std::vector<Mask16> valid;
        thread_local std::vector<RTCRayHit> singles;
        thread_local std::vector<RTCRay> sun1, sky1, skyPlant, skyGround;
        thread_local std::vector<RTCRayHit> skyHit1;
        thread_local std::vector<RTCRay16> sun16, sky16;
        thread_local std::vector<RTCRayHit16> skyHit16;
        thread_local std::vector<Mask16> sunValid, skyValid;
        packets.clear(), valid.clear(), singles.clear();
        for (int by = y0; by < std::min(y0 + T, H); by += 4)
            for (int bx = x0; bx < std::min(x0 + T, W); bx += 4)
                for (int s = 0; s < spp; ++s) {
                    RTCRayHit16& p = packets.emplace_back();
                    Mask16& val = valid.emplace_back();
                    for (int k = 0; k < 16; ++k) {
                        const int px = bx + (k & 3), py = by + (k >> 2);
                        val[k] = (px < W && py < H) ? -1 : 0;
                        const uint64_t h = mix64((uint64_t(py) * W + px) * 1024 + s);
                        const float sx = 2 * (px + 0.5f + sampleTent(toUnit(h))) / W - 1;
                        const float sy = 1 - 2 * (py + 0.5f + sampleTent(toUnit(mix64(h)))) / H;
                        const Vec3 d = val[k] ? cam.dir(sx, sy) : cam.w * -1.0f;
                        setRay16(p.ray, k, cam.position, d, kInf);
                        p.hit.geomID[k] = RTC_INVALID_GEOMETRY_ID;
                        p.hit.instID[0][k] = RTC_INVALID_GEOMETRY_ID;
                        if (val[k]) {
                            RTCRayHit& one = singles.emplace_back();
                            setRay(one.ray, cam.position, d, kInf);
                            one.hit.geomID = RTC_INVALID_GEOMETRY_ID;
                            one.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
                        }
                    }
                }
        RTCIntersectContext ctx;
        rtcInitIntersectContext(&ctx);
        RTCIntersectContext coherent;
        rtcInitIntersectContext(&coherent);
        coherent.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
        // Times `trace` when it is the measured kernel; the packet pass also runs untimed when
        // the measured kernel needs its hits.
        auto run = [&](Kernel k, size_t rays, auto&& trace) {
            if (k != measured) return;
            const double t0 = threadCpu();
            trace();
            r.threadSeconds[k] = threadCpu() - t0;
            r.rays[k] = rays;
        };
        run(kIntersect1, singles.size(), [&] {
            for (RTCRayHit& one : singles) rtcIntersect1(top, &ctx, &one);
        });
        if (measured == kIntersect1) {
            std::lock_guard<std::mutex> lock(m);
            total.add(r);
            return;
        }
        auto packets16 = [&] {
            for (size_t i = 0; i < packets.size(); ++i)
                rtcIntersect16(valid[i].data(), top, &coherent, &packets[i]);
        };
        if (measured == kIntersect16)
            run(kIntersect16, singles.size(), packets16);
        else
            packets16();
        const std::vector<RTCRayHit16>& work = packets;

        // Secondary rays from the hits, as the renderer spawns them; those that miss the
        // scene's bounds are dropped (counted in culled*), as the renderer answers them itself.
        sun1.clear(), sky1.clear(), skyHit1.clear(), skyPlant.clear(), skyGround.clear();
        sun16.clear(), sky16.clear(), skyHit16.clear(), sunValid.clear(), skyValid.clear();
        for (size_t i = 0; i < work.size(); ++i) {
            RTCRay16& s16 = sun16.emplace_back();
            RTCRay16& k16 = sky16.emplace_back();
            RTCRayHit16& kh16 = skyHit16.emplace_back();
            Mask16& sv = sunValid.emplace_back();
            Mask16& kv = skyValid.emplace_back();
            const RTCRayHit16& p = work[i];
            for (int k = 0; k < 16; ++k) {
                sv[k] = kv[k] = 0;
                setRay16(s16, k, Vec3{}, Vec3{0, 1, 0}, 0);
                setRay16(k16, k, Vec3{}, Vec3{0, 1, 0}, 0);
                setRay16(kh16.ray, k, Vec3{}, Vec3{0, 1, 0}, 0);
                kh16.hit.geomID[k] = RTC_INVALID_GEOMETRY_ID;
                kh16.hit.instID[0][k] = RTC_INVALID_GEOMETRY_ID;
                if (!valid[i][k]) continue;
                const Vec3 o{p.ray.org_x[k], p.ray.org_y[k], p.ray.org_z[k]};
                const Vec3 d{p.ray.dir_x[k], p.ray.dir_y[k], p.ray.dir_z[k]};
                Vec3 hp, ng;
                const bool plant = p.hit.geomID[k] != RTC_INVALID_GEOMETRY_ID;
                if (plant) {
                    hp = o + d * p.ray.tfar[k];
                    ng = normalize(Vec3{p.hit.Ng_x[k], p.hit.Ng_y[k], p.hit.Ng_z[k]});
                } else if (ground && d.y < 0 && o.y > groundY) {
                    hp = o + d * ((groundY - o.y) / d.y);
                    ng = {0, 1, 0};
                } else {
                    continue;
                }
                if (dot(ng, d) > 0) ng = ng * -1.0f;  // toward the viewer
                const uint64_t h = mix64(uint64_t(i) * 16 + k + 0x5bd1e995ULL * x0 + y0);
                const Vec3 l = sampleCone(sunDir, cosMax, toUnit(h), toUnit(mix64(h)));
                // Leaves pass light from behind: the ray leaves from the sun's side.
                const Vec3 side = dot(ng, l) > 0 ? ng : ng * -1.0f;
                const Vec3 os = hp + side * eps;
                if (hitsBox(sb, os, l, kInf)) {
                    setRay(sun1.emplace_back(), os, l, kInf);
                    setRay16(s16, k, os, l, kInf);
                    sv[k] = -1;
                } else {
                    ++r.culledSun;
                }
                const uint64_t h2 = mix64(h ^ 0x9e3779b97f4a7c15ULL);
                const Vec3 dk = sampleCosine(ng, toUnit(h2), toUnit(mix64(h2)));
                const Vec3 ok = hp + ng * eps;
                const float tg =
                    (ground && dk.y < 0 && ok.y > groundY) ? (groundY - ok.y) / dk.y : kInf;
                if (!hitsBox(sb, ok, dk, tg)) {
                    ++r.culledSky;
                    continue;
                }
                setRay(sky1.emplace_back(), ok, dk, tg);
                (plant ? skyPlant : skyGround).push_back(sky1.back());
                RTCRayHit& sh = skyHit1.emplace_back();
                setRay(sh.ray, ok, dk, tg);
                sh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
                sh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
                setRay16(k16, k, ok, dk, tg);
                setRay16(kh16.ray, k, ok, dk, tg);
                kv[k] = -1;
            }
        }
        // The renderer's secondary packets use an INCOHERENT context (with COHERENT, Embree
        // 3.13.5's rtcOccluded16 does not return on instanced scenes).
        RTCIntersectContext incoherent;
        rtcInitIntersectContext(&incoherent);
        incoherent.flags = RTC_INTERSECT_CONTEXT_FLAG_INCOHERENT;
        run(kOccludedSun1, sun1.size(), [&] {
            for (RTCRay& ray : sun1) rtcOccluded1(top, &ctx, &ray);
        });
        run(kOccludedSun16, sun1.size(), [&] {
            for (size_t i = 0; i < sun16.size(); ++i)
                rtcOccluded16(sunValid[i].data(), top, &incoherent, &sun16[i]);
        });
        run(kOccludedSun1M, sun1.size(), [&] {
            rtcOccluded1M(top, &coherent, sun1.data(), unsigned(sun1.size()), sizeof(RTCRay));
        });
        run(kOccludedSky1, sky1.size(), [&] {
            for (RTCRay& ray : sky1) rtcOccluded1(top, &ctx, &ray);
        });
        run(kOccludedSky16, sky1.size(), [&] {
            for (size_t i = 0; i < sky16.size(); ++i)
                rtcOccluded16(skyValid[i].data(), top, &incoherent, &sky16[i]);
        });
        run(kOccludedSky1M, sky1.size(),
            [&] { rtcOccluded1M(top, &ctx, sky1.data(), unsigned(sky1.size()), sizeof(RTCRay)); });
        run(kOccludedSkyPlant1, skyPlant.size(), [&] {
            for (RTCRay& ray : skyPlant) rtcOccluded1(top, &ctx, &ray);
        });
        run(kOccludedSkyGround1, skyGround.size(), [&] {
            for (RTCRay& ray : skyGround) rtcOccluded1(top, &ctx, &ray);
        });
        run(kIntersectSky1, skyHit1.size(), [&] {
            for (RTCRayHit& rh : skyHit1) rtcIntersect1(top, &ctx, &rh);
        });
        run(kIntersectSky16, skyHit1.size(), [&] {
            for (size_t i = 0; i < skyHit16.size(); ++i)
                rtcIntersect16(skyValid[i].data(), top, &incoherent, &skyHit16[i]);
        });
        switch (measured) {
            case kOccludedSun1:
            case kOccludedSun1M:
                for (const RTCRay& ray : sun1) r.blocked[measured] += ray.tfar < 0;
                break;
            case kOccludedSun16:
                for (size_t i = 0; i < sun16.size(); ++i)
                    for (int k = 0; k < 16; ++k)
                        r.blocked[measured] += sunValid[i][k] && sun16[i].tfar[k] < 0;
                break;
            case kOccludedSky1:
            case kOccludedSky1M:
                for (const RTCRay& ray : sky1) r.blocked[measured] += ray.tfar < 0;
                break;
            case kOccludedSky16:
                for (size_t i = 0; i < sky16.size(); ++i)
                    for (int k = 0; k < 16; ++k)
                        r.blocked[measured] += skyValid[i][k] && sky16[i].tfar[k] < 0;
                break;
            case kIntersectSky16:
                for (size_t i = 0; i < skyHit16.size(); ++i)
                    for (int k = 0; k < 16; ++k)
                        r.blocked[measured] +=
                            skyValid[i][k] && skyHit16[i].hit.geomID[k] != RTC_INVALID_GEOMETRY_ID;
                break;
            case kOccludedSkyPlant1:
                for (const RTCRay& ray : skyPlant) r.blocked[measured] += ray.tfar < 0;
                break;
            case kOccludedSkyGround1:
                for (const RTCRay& ray : skyGround) r.blocked[measured] += ray.tfar < 0;
                break;
            case kIntersectSky1:
                for (const RTCRayHit& rh : skyHit1)
                    r.blocked[measured] += rh.hit.geomID != RTC_INVALID_GEOMETRY_ID;
                break;
            default:
                break;
        }

        std::lock_guard<std::mutex> lock(m);
        total.add(r);
    };

    const auto start = Clock::now();
    tbb::task_arena arena(threads);
    arena.execute([&] {
        tbb::parallel_for(tbb::blocked_range<int>(0, tilesX * tilesY, 1),
                          [&](const tbb::blocked_range<int>& r) {
                              for (int t = r.begin(); t != r.end(); ++t) tile(t);
                          });
    });
    total.wall = since(start);
    return total;
}

/// Every kernel, one pass over the image each.
RawResult traceRaw(const render::Scene& scene, const render::Camera& camera, int W, int H, int spp,
                   int threads, const render::Environment& env) {
    RawResult total;
    uint64_t sun = 0, sky = 0;
    for (int k = 0; k < kKernels; ++k) {
        const RawResult r =
            traceRawKernel(scene, camera, W, H, spp, threads, env, static_cast<Kernel>(k));
        total.add(r);
        total.wall += r.wall;
        if (k == kOccludedSun1) sun = r.culledSun, sky = r.culledSky;
    }
    total.culledSun = sun, total.culledSky = sky;  // of one pass, not summed over passes
    return total;
}

// ---- scenes ------------------------------------------------------------------------------------
render::Scene oneTree(const BuiltPlant& b) {
    render::Scene s;
    s.addPlant(b.mesh, b.organTriangleStart);
    dieOn(s.commit(), "commit");
    return s;
}

struct Forest {
    std::vector<render::Transform> transforms;
};

/// `n` copies on a jittered square grid, each turned about Y and scaled by 0.85..1.15. The
/// grid's corner nearest the three-quarter camera (+X, +Z) is the tree where it was built, so
/// the one-tree camera sees the forest behind it.
Forest makeForest(const turtle::SkinnedMesh& mesh, int n) {
    const render::Bounds b = meshBounds(mesh);
    const float spacing = std::max(b.max.x - b.min.x, b.max.z - b.min.z) * 0.8f;
    const int side = static_cast<int>(std::ceil(std::sqrt(double(n))));
    const float cx = 0.5f * (b.min.x + b.max.x), cz = 0.5f * (b.min.z + b.max.z);
    Forest f;
    for (int i = 0; i < n; ++i) {
        const int gx = i % side, gz = i / side;
        const uint64_t h = mix64(uint64_t(i) + 12345);
        const bool first = i == 0;
        const float jx = first ? 0 : (toUnit(h) - 0.5f) * 0.5f * spacing;
        const float jz = first ? 0 : (toUnit(mix64(h)) - 0.5f) * 0.5f * spacing;
        const float a = first ? 0 : toUnit(mix64(h + 1)) * 2 * kPi;
        const float sc = first ? 1 : 0.85f + 0.3f * toUnit(mix64(h + 2));
        const float tx = -gx * spacing + jx, tz = -gz * spacing + jz;
        // Rotate and scale about the tree's own vertical axis (cx, cz), then move it.
        const float c = std::cos(a) * sc, s = std::sin(a) * sc;
        render::Transform t;
        t.m = {c, 0, -s, 0, 0, sc, 0, 0, s, 0, c, 0, 0, 0, 0, 1};
        t.m[12] = cx - (c * cx + s * cz) + tx;
        t.m[13] = 0;
        t.m[14] = cz - (-s * cx + c * cz) + tz;
        f.transforms.push_back(t);
    }
    return f;
}

render::Scene forestScene(const BuiltPlant& b, const Forest& f, double* buildSeconds) {
    render::Scene s;
    const uint32_t id = s.addPlant(b.mesh, b.organTriangleStart);
    for (const render::Transform& t : f.transforms) s.addInstance(id, t);
    const auto t0 = Clock::now();
    dieOn(s.commit(), "commit (forest)");
    if (buildSeconds) *buildSeconds = since(t0);
    return s;
}

struct Frame {
    double seconds = 0;  ///< wall
    double cpu = 0;      ///< CPU seconds of the process during the render
    render::RenderStats stats;
};

Frame renderFrame(const render::Scene& scene, const render::Camera& camera,
                  const render::Environment& env, int W, int H, int spp, int bounces, int threads,
                  const std::string& imagePath = {}) {
    render::RenderSettings rs;
    rs.width = W, rs.height = H, rs.spp = spp, rs.bounces = bounces, rs.threads = threads;
    Frame f;
    const auto t0 = Clock::now();
    const double c0 = processCpu();
    lsys::Result<render::Image> img =
        render::render(scene, camera, env, render::defaultPalette(), rs, {}, &f.stats);
    f.seconds = since(t0);
    f.cpu = processCpu() - c0;
    dieOn(img.diagnostics, "render");
    if (!imagePath.empty()) dieOn(render::writeImage(imagePath, *img.value), "write image");
    return f;
}

bool wanted(const Options& o, const char* what) { return o.only.empty() || o.only.count(what); }

}  // namespace

int main(int argc, char** argv) {
    const Options o = parseOptions(argc, argv);
    const int W = o.width, H = o.height;

    BuiltPlant tree = buildPlant(o.grammar, o.steps);
    if (!o.exportPath.empty()) {
        turtle::MeshExportOptions eo;
        eo.organTriangleStart = tree.organTriangleStart;
        const bool obj = o.exportPath.size() > 4 &&
                         o.exportPath.compare(o.exportPath.size() - 4, 4, ".obj") == 0;
        dieOn(obj ? turtle::writeObj(o.exportPath, tree.plant, tree.mesh, eo)
                  : turtle::writeGltf(o.exportPath, tree.plant, tree.mesh, eo),
              "export");
        std::printf("wrote %s: %zu triangles\n", o.exportPath.c_str(), tree.mesh.triangleCount());
        return 0;
    }

    render::Environment env;
    env.ground.enabled = !o.noGround;
    const auto view = render::View::ThreeQuarter;
    const auto persp = render::Camera::Projection::Perspective;

    if (o.cyclesMatch) {
        // What cycles-compare.sh times on our side: scene build + render, per run, and the
        // camera to give Blender. Bounces: --bounces (default 0).
        const int bounces = std::max(o.bounces, 0);
        for (int run = 0; run < o.runs; ++run) {
            const auto t0 = Clock::now();
            render::Scene scene = oneTree(tree);
            const double commit = since(t0);
            const render::Camera cam =
                render::frameView(view, persp, scene.framingPoints(), float(W) / H);
            if (run == 0) {
                std::printf("camera %.6f %.6f %.6f %.6f %.6f %.6f %.6f %.6f %.6f %.4f\n",
                            cam.position.x, cam.position.y, cam.position.z, cam.target.x,
                            cam.target.y, cam.target.z, cam.up.x, cam.up.y, cam.up.z, cam.fovY);
                std::printf("ground %.6f\n", render::groundHeight(env.ground, scene.bounds()));
                const render::Sun& sun = env.sun;
                std::printf("sun %.4f %.4f %.4f %.4f %.4f %.4f %.4f\n", sun.azimuth,
                            sun.elevation, sun.angularRadius, sun.intensity, sun.color.x,
                            sun.color.y, sun.color.z);
                const render::Sky& sky = env.sky;
                std::printf("sky %.4f %.4f %.4f %.4f %.4f %.4f %.4f\n", sky.zenith.x,
                            sky.zenith.y, sky.zenith.z, sky.horizon.x, sky.horizon.y,
                            sky.horizon.z, sky.intensity);
                std::printf("groundcolor %.4f %.4f %.4f\n", env.ground.color.x,
                            env.ground.color.y, env.ground.color.z);
                std::printf("triangles %zu\n", tree.mesh.triangleCount());
            }
            const Frame f = renderFrame(scene, cam, env, W, H, o.spp, bounces, o.threads,
                                        run == 0 ? o.imagePath : std::string());
            std::printf("ours commit %.3f render %.3f total %.3f rays %llu mrays_per_s %.2f\n",
                        commit, f.seconds, commit + f.seconds,
                        static_cast<unsigned long long>(f.stats.rays()),
                        f.stats.rays() / f.stats.seconds * 1e-6);
            std::fflush(stdout);
        }
        return 0;
    }

    std::printf(
        "render_bench: %s%s, %zu triangles (%zu tube, %zu organ), %zu vertices; "
        "built in %.2f s\n",
        o.grammar.c_str(), o.steps ? (" -n " + std::to_string(*o.steps)).c_str() : "",
        tree.mesh.triangleCount(), tree.organTriangleStart,
        tree.mesh.triangleCount() - tree.organTriangleStart, tree.mesh.vertexCount(), tree.seconds);
    std::printf(
        "image %dx%d, %d spp (raw and 1-thread passes: %d spp), %d runs, threads 1 and "
        "%d, ground %s\n\n",
        W, H, o.spp, o.rawSpp, o.runs, o.threads, env.ground.enabled ? "on" : "off");

    render::Scene scene = oneTree(tree);
    const render::Camera camera =
        render::frameView(view, persp, scene.framingPoints(), float(W) / float(H));

    // Warm-up: TBB starts its worker threads on the first multi-threaded render.
    renderFrame(scene, camera, env, 64, 64, 1, 0, o.threads);

    // Frames only (for profiling: perf record render_bench --only frame).
    if (o.only.count("frame")) {
        for (int run = 0; run < o.runs; ++run) {
            const Frame f = renderFrame(scene, camera, env, W, H, o.spp, std::max(o.bounces, 0),
                                        o.threads, o.imagePath);
            std::printf("frame %.3f s wall, %.3f s CPU, %.2f M rays per CPU-s\n", f.seconds, f.cpu,
                        f.stats.rays() / f.cpu * 1e-6);
        }
        return 0;
    }

    // ---- 1. raw Embree ----
    // Rates are rays per CPU-second of a tracing thread (preemption by other work on the
    // machine does not count); "2 thr" is the per-thread rate with 2 threads tracing at once,
    // times 2.
    Range raw1[kKernels], raw2[kKernels];
    double blockedFraction[kKernels] = {};
    uint64_t rayCount[kKernels] = {};
    double culledSun = 0, culledSky = 0;
    if (wanted(o, "raw") || wanted(o, "render")) {
        for (int run = 0; run < o.runs; ++run) {
            const RawResult a = traceRaw(scene, camera, W, H, o.rawSpp, 1, env);
            if (run == 0) {
                // The kernels of one ray set must agree on which rays are blocked.
                for (int k : {kOccludedSun1, kOccludedSun16, kOccludedSun1M, kOccludedSky1,
                              kOccludedSky16, kOccludedSky1M, kIntersectSky1, kIntersectSky16,
                              kOccludedSkyPlant1, kOccludedSkyGround1})
                    blockedFraction[k] = double(a.blocked[k]) / std::max<uint64_t>(a.rays[k], 1);
                for (int k = 0; k < kKernels; ++k) rayCount[k] = a.rays[k];
                culledSun = double(a.culledSun) / double(a.culledSun + a.rays[kOccludedSun1]);
                culledSky = double(a.culledSky) / double(a.culledSky + a.rays[kOccludedSky1]);
            }
            const RawResult b = traceRaw(scene, camera, W, H, o.rawSpp, o.threads, env);
            for (int k = 0; k < kKernels; ++k) {
                raw1[k].add(a.perThread(k));
                raw2[k].add(b.perThread(k) * o.threads);
            }
        }
        std::printf(
            "1. Raw Embree on the renderer's rays, %d spp: M rays per CPU-second, median "
            "(min-max) of %d runs; 1 thread, and %d threads together\n",
            o.rawSpp, o.runs, o.threads);
        std::printf("   %-36s %-22s %-22s %-8s %-8s %s\n", "kernel", "1 thread",
                    (std::to_string(o.threads) + " threads").c_str(), "scaling", "M rays",
                    "blocked");
        for (int k = 0; k < kKernels; ++k)
            std::printf("   %-36s %-22s %-22s %.2fx    %-8.2f %.3f\n", kKernelName[k],
                        fmtRange(raw1[k], 1e-6).c_str(), fmtRange(raw2[k], 1e-6).c_str(),
                        raw2[k].median() / std::max(raw1[k].median(), 1.0), rayCount[k] * 1e-6,
                        blockedFraction[k]);
        std::printf(
            "   (1 thread, 16 / 1: camera %.2fx, sun %.2fx, sky %.2fx, bounce %.2fx. Not "
            "traced: the %.0f%% of sun and %.0f%% of sky rays that miss the bounds)\n\n",
            raw1[kIntersect16].median() / raw1[kIntersect1].median(),
            raw1[kOccludedSun16].median() / raw1[kOccludedSun1].median(),
            raw1[kOccludedSky16].median() / raw1[kOccludedSky1].median(),
            raw1[kIntersectSky16].median() / raw1[kIntersectSky1].median(), culledSun * 100,
            culledSky * 100);
    }

    // ---- 2, 3. the renderer ----
    Range oneTreeWall[2], oneTreeCpu[2];
    if (wanted(o, "render")) {
        std::printf(
            "2. render::render (rays: camera + shadow + sky/bounce); wall s, CPU s / "
            "threads, M rays per CPU-s\n");
        std::printf("   %-26s %-18s %-18s %-18s %-7s %-17s %s\n", "settings", "wall s",
                    "CPU s / threads", "M rays / CPU-s", "rays/px", "vs raw mix", "vs raw 16");
        for (int bounces = 0; bounces <= 1; ++bounces) {
            if (o.bounces >= 0 && bounces != o.bounces) continue;
            for (int pass = 0; pass < 2; ++pass) {
                const int threads = pass == 0 ? 1 : o.threads;
                const int spp = pass == 0 ? o.rawSpp : o.spp;
                Range wall, cpu, rate, mixRatio, r16Ratio;
                double raysPerPixel = 0;
                for (int run = 0; run < o.runs; ++run) {
                    const bool last = run == o.runs - 1 && pass == 1 && bounces == 0;
                    const Frame f = renderFrame(scene, camera, env, W, H, spp, bounces, threads,
                                                last ? o.imagePath : std::string());
                    const render::RenderStats& s = f.stats;
                    wall.add(f.seconds);
                    cpu.add(f.cpu / threads);
                    rate.add(s.rays() / f.cpu);
                    raysPerPixel = double(s.rays()) / (double(W) * H * spp);
                    // Raw Embree CPU time for the same mix of rays with the renderer's kernels:
                    // camera rays at the rtcIntersect16 rate, shadow rays at the rtcOccluded16
                    // sun rate, sky rays at the rtcOccluded16 (bounces 0) or rtcIntersect16
                    // (bounces 1) hemisphere rate, per thread at the same thread count.
                    const Range* raw = threads == 1 ? raw1 : raw2;
                    const double perThread = 1.0 / threads;
                    const double tRaw =
                        s.primaryRays / (raw[kIntersect16].median() * perThread) +
                        s.shadowRays / (raw[kOccludedSun16].median() * perThread) +
                        s.indirectRays /
                            (raw[bounces ? kIntersectSky16 : kOccludedSky16].median() * perThread);
                    mixRatio.add(tRaw / f.cpu);
                    r16Ratio.add((s.rays() / f.cpu) / (raw[kIntersect16].median() * perThread));
                }
                if (pass == 1) oneTreeWall[bounces] = wall, oneTreeCpu[bounces] = cpu;
                char label[64];
                std::snprintf(label, sizeof label, "bounces %d, %d spp, %d thr", bounces, spp,
                              threads);
                std::printf("   %-26s %-18s %-18s %-18s %-7.2f %-17s %s\n", label,
                            fmtRange(wall).c_str(), fmtRange(cpu).c_str(),
                            fmtRange(rate, 1e-6).c_str(), raysPerPixel, fmtRange(mixRatio).c_str(),
                            fmtRange(r16Ratio).c_str());
            }
        }
        std::printf(
            "   (vs raw mix: raw Embree CPU time for the same camera, shadow and sky ray "
            "counts (16-wide kernels, as the renderer) / the render's CPU time; target >= 0.5.\n   "
            " vs raw 16: renderer "
            "rays per CPU-s / raw rtcIntersect16 camera rays per CPU-s)\n\n");
        std::printf(
            "3. %dx%d %d spp frame of this tree, %d threads (target at 1280x720 16 spp: "
            "< 3 s)\n   bounces 0: wall %s s, CPU/threads %s s\n   bounces 1: wall %s s, "
            "CPU/threads %s s\n\n",
            W, H, o.spp, o.threads, fmtRange(oneTreeWall[0]).c_str(),
            fmtRange(oneTreeCpu[0]).c_str(), fmtRange(oneTreeWall[1]).c_str(),
            fmtRange(oneTreeCpu[1]).c_str());
    }

    // ---- 4. build and refit ----
    if (wanted(o, "build")) {
        BuiltPlant big = buildPlant(o.buildGrammar, o.buildSteps);
        Range build, buildCpu, refit, refit2, instBuild;
        std::vector<Vec3> moved = big.mesh.positions;
        for (size_t i = 0; i < moved.size(); ++i) {
            // A small sway, growing with height, as a wind pose would move a tree.
            moved[i].x += 0.01f * moved[i].y * std::sin(0.5f * moved[i].y + 0.1f * float(i % 7));
        }
        for (int run = 0; run < o.runs + 1; ++run) {
            render::Scene s;
            s.addPlant(big.mesh, big.organTriangleStart);
            auto t0 = Clock::now();
            const double c0 = processCpu();
            dieOn(s.commit(), "commit");
            const double tb = since(t0), cb = processCpu() - c0;
            s.updatePose(0, moved, big.mesh.normals);
            t0 = Clock::now();
            dieOn(s.commit(), "refit");
            const double tr = since(t0);
            // A second pose: Embree may set up its refitting builder on the first update.
            s.updatePose(0, big.mesh.positions, big.mesh.normals);
            t0 = Clock::now();
            dieOn(s.commit(), "refit");
            const double tr2 = since(t0);
            render::Scene si;
            si.addPlant(big.mesh, big.organTriangleStart);
            si.addInstance(0, render::Transform{});
            t0 = Clock::now();
            dieOn(si.commit(), "commit");
            const double ti = since(t0);
            if (run == 0) continue;  // warm-up: Embree's and TBB's first-use costs
            build.add(tb), buildCpu.add(cb), refit.add(tr), refit2.add(tr2), instBuild.add(ti);
        }
        const double mtri = big.mesh.triangleCount() * 1e-6;
        std::printf(
            "4. Scene::commit of %s%s: %.2f M triangles, %zu vertices (target: 1 M "
            "triangles < 0.5 s); wall s\n",
            o.buildGrammar.c_str(),
            o.buildSteps ? (" -n " + std::to_string(*o.buildSteps)).c_str() : "", mtri,
            big.mesh.vertexCount());
        std::printf("   build (medium quality)      %s s = %.2f s per M triangles (CPU %s s)\n",
                    fmtRange(build).c_str(), build.median() / mtri, fmtRange(buildCpu).c_str());
        std::printf("   commit after updatePose     %s s\n", fmtRange(refit).c_str());
        std::printf("   commit after a second pose  %s s\n", fmtRange(refit2).c_str());
        std::printf("   build as one instance       %s s\n\n", fmtRange(instBuild).c_str());
    }

    // ---- 5. forest ----
    if (wanted(o, "forest") && o.forest > 0) {
        const Forest f = makeForest(tree.mesh, o.forest);
        Range build, framed, same, one, framedCpu, sameCpu, oneCpu;
        render::Camera framedCam;
        uint64_t placed = 0;
        const int bounces = std::max(o.bounces, 0);
        std::string forestImage, sameImage;
        if (!o.imagePath.empty()) {
            const std::filesystem::path p(o.imagePath);
            forestImage = (p.parent_path() / ("forest_" + p.filename().string())).string();
            sameImage = (p.parent_path() / ("forest_near_" + p.filename().string())).string();
        }
        for (int run = 0; run < o.runs; ++run) {
            const bool last = run == o.runs - 1;
            double tb = 0;
            render::Scene fs = forestScene(tree, f, &tb);
            build.add(tb);
            placed = fs.placedTriangleCount();
            framedCam = render::frameView(view, persp, fs.framingPoints(), float(W) / float(H));
            const Frame a = renderFrame(scene, camera, env, W, H, o.spp, bounces, o.threads);
            const Frame b = renderFrame(fs, framedCam, env, W, H, o.spp, bounces, o.threads,
                                        last ? forestImage : std::string());
            const Frame c = renderFrame(fs, camera, env, W, H, o.spp, bounces, o.threads,
                                        last ? sameImage : std::string());
            one.add(a.seconds), framed.add(b.seconds), same.add(c.seconds);
            oneCpu.add(a.cpu), framedCpu.add(b.cpu), sameCpu.add(c.cpu);
        }
        std::printf(
            "5. Forest: %d instances (%.0f M placed triangles), %dx%d %d spp bounces %d, "
            "%d threads (target < 2x one tree)\n",
            o.forest, placed * 1e-6, W, H, o.spp, bounces, o.threads);
        std::printf("   commit (plant BVH + instance BVH) %s s\n", fmtRange(build).c_str());
        std::printf("   %-34s %-20s %-20s %s\n", "", "wall s", "CPU s", "ratio wall, CPU");
        std::printf("   %-34s %-20s %-20s\n", "one tree", fmtRange(one).c_str(),
                    fmtRange(oneCpu).c_str());
        std::printf("   %-34s %-20s %-20s %.2fx, %.2fx\n", "forest, framed whole",
                    fmtRange(framed).c_str(), fmtRange(framedCpu).c_str(),
                    framed.median() / one.median(), framedCpu.median() / oneCpu.median());
        std::printf("   %-34s %-20s %-20s %.2fx, %.2fx\n", "forest, the one tree's camera",
                    fmtRange(same).c_str(), fmtRange(sameCpu).c_str(), same.median() / one.median(),
                    sameCpu.median() / oneCpu.median());
    }
    return 0;
}
