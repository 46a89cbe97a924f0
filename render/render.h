#pragma once
/// The renderer: traces a committed Scene through a Camera under an Environment into an Image.

#include <atomic>
#include <cstdint>
#include <functional>

#include "lsystem/diagnostic.h"
#include "render/camera.h"
#include "render/image.h"
#include "render/scene.h"

namespace sylva::render {

/// How an image is rendered.
struct RenderSettings {
    int width = 1280;       ///< pixels
    int height = 720;       ///< pixels
    int spp = 16;           ///< samples per pixel, stratified
    int bounces = 0;        ///< diffuse bounces of indirect light (0 or 1)
    int threads = 0;        ///< worker threads; 0: every core
    uint32_t frame = 0;     ///< frame number, part of the random key
    uint64_t seed = 0;      ///< part of the random key
    bool aovs = false;      ///< add Z, N.X, N.Y, N.Z and boneId channels
    int tileSize = 16;      ///< pixels per tile side
};

/// The largest width or height accepted.
constexpr int kMaxImageSide = 16384;

/// The largest coordinate, in magnitude, of the camera and of the scene's bounds that the
/// renderer traces: Embree traces in float and asserts that a ray's origin stays within about
/// 1.8e18, and a camera or scene far beyond this keeps no precision anyway.
constexpr float kMaxTraceCoordinate = 1e15f;

/// Counts and time of one render.
struct RenderStats {
    double seconds = 0;          ///< wall time of tracing and shading
    uint64_t primaryRays = 0;    ///< camera rays
    uint64_t shadowRays = 0;     ///< sun shadow rays
    uint64_t indirectRays = 0;   ///< sky and bounce rays
    /// Shadow and sky rays answered without Embree because they miss the scene's bounds (not
    /// counted in the three above).
    uint64_t culledRays = 0;
    /// Every ray traced by Embree.
    uint64_t rays() const { return primaryRays + shadowRays + indirectRays; }
};

/// Called as tiles complete, with the fraction done, from whichever thread finished one
/// (calls are serialised). Returning false cancels the render.
using Progress = std::function<bool(double fraction)>;

/// Checks the settings (size 1..kMaxImageSide, spp >= 1, bounces 0..1, threads >= 0).
std::vector<lsys::Diagnostic> checkSettings(const RenderSettings& settings);

/// The height of the ground plane for a scene of `bounds`: Ground::height when set, else 0
/// (where the turtle starts), or the scene's lowest point when it lies wholly above or below 0.
/// The one rule, used by render() and by bench/render_bench.
float groundHeight(const Ground& ground, const Bounds& bounds);

/// Checks that the camera (position, target, up, orthographic height) and the bounds of the
/// committed scene are finite and within kMaxTraceCoordinate; render() refuses them otherwise.
std::vector<lsys::Diagnostic> checkTraceable(const Scene& scene, const Camera& camera);

/// Renders `scene` (committed) as seen by `camera`. The random sequence is keyed by pixel,
/// sample, frame and seed, so the image is the same at any thread count. Returns the image,
/// or an error when the settings are wrong or the render was cancelled.
lsys::Result<Image> render(const Scene& scene, const Camera& camera, const Environment& env,
                           const Palette& palette, const RenderSettings& settings,
                           const Progress& progress = {}, RenderStats* stats = nullptr);

}  // namespace sylva::render
