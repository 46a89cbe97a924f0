// The renderer: tiles in parallel (TBB), primary rays in 4x4 packets (rtcIntersect16), sun
// shadows and sky light with one-ray queries (rtcOccluded1), an analytic ground plane.
//
// Light transport: direct sun with next-event estimation over the sun's disc (soft shadows),
// sky light by cosine-weighted sampling of the hemisphere around the shading normal, with
// optional one diffuse bounce (the sky ray then finds what it hits and gathers the sun there).
// Leaves transmit a fraction of the light that reaches their back side (translucency).

#include "render/render.h"

#include <fmt/format.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>
#include <xmmintrin.h>
#include <pmmintrin.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <mutex>

#include "render/embree_scene.h"

namespace sylva::render {

namespace {

constexpr float kPi = 3.14159265358979f;
constexpr float kInf = std::numeric_limits<float>::infinity();

// ---- small vector algebra -------------------------------------------------------------------
Vec3 operator+(Vec3 a, Vec3 b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
Vec3 operator-(Vec3 a, Vec3 b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
Vec3 operator*(Vec3 a, float s) { return {a.x * s, a.y * s, a.z * s}; }
Vec3 operator*(Vec3 a, Vec3 b) { return {a.x * b.x, a.y * b.y, a.z * b.z}; }
Vec3 operator-(Vec3 a) { return {-a.x, -a.y, -a.z}; }
Vec3& operator+=(Vec3& a, Vec3 b) { return a = a + b; }
float dot(Vec3 a, Vec3 b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
Vec3 cross(Vec3 a, Vec3 b) {
    return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
Vec3 normalize(Vec3 a) {
    const float l2 = dot(a, a);
    return l2 > 0 ? a * (1.0f / std::sqrt(l2)) : Vec3{0, 1, 0};
}
Vec3 lerp(Vec3 a, Vec3 b, float t) { return a * (1 - t) + b * t; }

/// An orthonormal basis around unit n (Duff et al. 2017, "Building an Orthonormal Basis,
/// Revisited").
void basis(Vec3 n, Vec3& t, Vec3& b) {
    const float sign = std::copysign(1.0f, n.z);
    const float a = -1.0f / (sign + n.z);
    const float c = n.x * n.y * a;
    t = {1.0f + sign * n.x * n.x * a, sign * c, -sign * n.x};
    b = {c, sign + n.y * n.y * a, -n.y};
}

// ---- random numbers keyed by (seed, frame, pixel, sample, dimension) -----------------------
uint64_t mix64(uint64_t x) {
    // SplitMix64's finaliser.
    x ^= x >> 30;
    x *= 0xbf58476d1ce4e5b9ULL;
    x ^= x >> 27;
    x *= 0x94d049bb133111ebULL;
    x ^= x >> 31;
    return x;
}
uint64_t key(uint64_t a, uint64_t b) { return mix64(a ^ (mix64(b) + 0x9e3779b97f4a7c15ULL)); }
float toUnit(uint64_t h) { return static_cast<float>(h >> 40) * (1.0f / 16777216.0f); }

/// Stratified 2D samples of one pixel: for each dimension pair a jittered grid when spp is a
/// perfect square, otherwise Latin hypercube strata, each shuffled per pixel and pair so that
/// the pairs are uncorrelated (Shirley/Chiu; Kollig & Keller's padding).
class PixelSamples {
public:
    static constexpr int kPairs = 4;  // filter, sun disc, hemisphere, bounce sun

    void reset(int spp) {
        spp_ = spp;
        grid_ = static_cast<int>(std::lround(std::sqrt(double(spp))));
        if (grid_ * grid_ != spp) grid_ = 0;
        perm_.resize(size_t(spp) * kPairs * 2);
        values_.resize(size_t(spp) * kPairs * 2);
    }

    void generate(uint64_t pixelKey) {
        for (int pair = 0; pair < kPairs; ++pair) {
            for (int axis = 0; axis < 2; ++axis) {
                int* p = &perm_[size_t(pair * 2 + axis) * spp_];
                for (int i = 0; i < spp_; ++i) p[i] = i;
                // Fisher-Yates with keyed draws.
                const uint64_t k = key(pixelKey, uint64_t(pair * 2 + axis) + 1);
                for (int i = spp_ - 1; i > 0; --i) {
                    const int j = static_cast<int>(key(k, i) % uint64_t(i + 1));
                    std::swap(p[i], p[j]);
                }
                if (grid_) break;  // a grid needs one permutation of its cells per pair
            }
            for (int s = 0; s < spp_; ++s) {
                const uint64_t h = key(pixelKey, uint64_t(s) * 16 + pair + 100);
                const float jx = toUnit(h), jy = toUnit(mix64(h));
                float x, y;
                if (grid_) {
                    const int cell = perm_[size_t(pair * 2) * spp_ + s];
                    x = (float(cell % grid_) + jx) / float(grid_);
                    y = (float(cell / grid_) + jy) / float(grid_);
                } else {
                    x = (float(perm_[size_t(pair * 2) * spp_ + s]) + jx) / float(spp_);
                    y = (float(perm_[size_t(pair * 2 + 1) * spp_ + s]) + jy) / float(spp_);
                }
                values_[(size_t(s) * kPairs + pair) * 2] = std::min(x, 0.99999994f);
                values_[(size_t(s) * kPairs + pair) * 2 + 1] = std::min(y, 0.99999994f);
            }
        }
    }

    /// The 2D sample of pair `pair` for sample `s`.
    std::pair<float, float> get(int s, int pair) const {
        const size_t i = (size_t(s) * kPairs + pair) * 2;
        return {values_[i], values_[i + 1]};
    }

private:
    int spp_ = 0, grid_ = 0;
    std::vector<int> perm_;
    std::vector<float> values_;
};

/// Tent filter of radius 1 pixel, by importance sampling (pbrt-v4's filter sampling): the
/// sample offset is drawn from the filter and every sample has weight 1.
float sampleTent(float u) {
    return u < 0.5f ? std::sqrt(2.0f * u) - 1.0f : 1.0f - std::sqrt(2.0f - 2.0f * u);
}

/// Cosine-weighted direction around n (Malley's method).
Vec3 sampleCosine(Vec3 n, float u1, float u2) {
    const float r = std::sqrt(u1), phi = 2 * kPi * u2;
    Vec3 t, b;
    basis(n, t, b);
    const float x = r * std::cos(phi), y = r * std::sin(phi);
    return normalize(t * x + b * y + n * std::sqrt(std::max(0.0f, 1 - u1)));
}

/// A direction uniformly within the cone of half-angle with cosine `cosMax` around d.
Vec3 sampleCone(Vec3 d, float cosMax, float u1, float u2) {
    const float c = 1 - u1 * (1 - cosMax);
    const float s = std::sqrt(std::max(0.0f, 1 - c * c)), phi = 2 * kPi * u2;
    Vec3 t, b;
    basis(d, t, b);
    return normalize(t * (s * std::cos(phi)) + b * (s * std::sin(phi)) + d * c);
}

// ---- the scene as the shader sees it ---------------------------------------------------------
struct ShadeContext {
    const Scene::Impl* scene;
    RTCScene top;
    const Palette* palette;
    Vec3 sunDir;
    float sunCosMax;
    Vec3 sunIrradiance;  // intensity * color
    Sky sky;
    Ground ground;
    float groundY;
    float hazeDistance;  // 0: none
    Vec3 groundRadiance; // unshadowed, for rays that reach the ground from a plant
    float groundScale;   // noise cells per world unit
    float eps;
    int bounces;
};

Vec3 skyRadiance(const ShadeContext& c, Vec3 d) {
    if (c.sky.kind == Sky::Kind::Constant) return c.sky.horizon * c.sky.intensity;
    const float t = std::sqrt(std::max(d.y, 0.0f));
    return lerp(c.sky.horizon, c.sky.zenith, t) * c.sky.intensity;
}

/// Radiance arriving along d from the surroundings (no plant in the way): the sky above the
/// horizon; below it the ground's light (unshadowed), or a dim horizon when there is none.
Vec3 environment(const ShadeContext& c, Vec3 d) {
    if (d.y >= 0) return skyRadiance(c, d);
    if (c.ground.enabled) return c.groundRadiance;
    return skyRadiance(c, Vec3{d.x, 0, d.z}) * 0.25f;
}

/// Smooth value noise in 0..1 (bilinear over a hashed lattice with a smoothstep), two octaves.
float groundNoise(float x, float z) {
    auto lattice = [](int64_t i, int64_t j) {
        return toUnit(mix64(uint64_t(i) * 0x9E3779B97F4A7C15ULL ^ uint64_t(j)));
    };
    auto octave = [&](float x, float z) {
        const float fx = std::floor(x), fz = std::floor(z);
        const int64_t i = int64_t(fx), j = int64_t(fz);
        float tx = x - fx, tz = z - fz;
        tx = tx * tx * (3 - 2 * tx), tz = tz * tz * (3 - 2 * tz);
        const float a = lattice(i, j), b = lattice(i + 1, j), c = lattice(i, j + 1),
                    d = lattice(i + 1, j + 1);
        return (a * (1 - tx) + b * tx) * (1 - tz) + (c * (1 - tx) + d * tx) * tz;
    };
    return 0.65f * octave(x, z) + 0.35f * octave(x * 3.7f + 17.0f, z * 3.7f - 5.0f);
}

/// A surface point ready for shading.
struct Surface {
    Vec3 p;        // position
    Vec3 n;        // shading normal, on the side the ray came from
    Vec3 ng;       // geometric normal, same side
    Material m;
    bool ground = false;
    int bone = -1;
};

/// The ground's albedo at p: its color, varied by the noise pattern.
Vec3 groundAlbedo(const ShadeContext& c, Vec3 p) {
    if (c.ground.variation <= 0) return c.ground.color;
    const float n = groundNoise(p.x * c.groundScale, p.z * c.groundScale);
    return c.ground.color * (1 + c.ground.variation * (2 * n - 1));
}

bool occluded(const ShadeContext& c, Vec3 o, Vec3 d, float tfar, uint64_t& count) {
    RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    RTCRay ray;
    ray.org_x = o.x, ray.org_y = o.y, ray.org_z = o.z;
    ray.dir_x = d.x, ray.dir_y = d.y, ray.dir_z = d.z;
    ray.tnear = 0;
    ray.tfar = tfar;
    ray.time = 0;
    ray.mask = 0xFFFFFFFF;
    ray.id = 0;
    ray.flags = 0;
    rtcOccluded1(c.top, &ctx, &ray);
    ++count;
    return ray.tfar < 0;
}

/// Fills s from an Embree hit on a plant; `dir` is the incoming ray direction.
void plantSurface(const ShadeContext& c, const RTCHit& hit, Vec3 p, Vec3 dir, Surface& s) {
    const Scene::Impl& sc = *c.scene;
    uint32_t plant;
    const std::array<float, 9>* nm = nullptr;
    if (sc.direct) {
        plant = hit.geomID;
    } else {
        const InstanceData& inst = sc.instances[hit.instID[0]];
        plant = inst.plant;
        nm = &inst.normalMatrix;
    }
    const PlantData& pd = sc.plants[plant];
    const turtle::SkinnedMesh& mesh = pd.mesh;
    const uint32_t* tri = &mesh.indices[size_t(hit.primID) * 3];
    const Vec3 &p0 = mesh.positions[tri[0]], &p1 = mesh.positions[tri[1]],
               &p2 = mesh.positions[tri[2]];
    Vec3 ng = cross(p1 - p0, p2 - p0);
    Vec3 n = mesh.normals.empty()
                 ? ng
                 : mesh.normals[tri[0]] * (1 - hit.u - hit.v) + mesh.normals[tri[1]] * hit.u +
                       mesh.normals[tri[2]] * hit.v;
    if (nm) {
        const auto& a = *nm;
        auto xf = [&](Vec3 v) {
            return Vec3{a[0] * v.x + a[3] * v.y + a[6] * v.z, a[1] * v.x + a[4] * v.y + a[7] * v.z,
                        a[2] * v.x + a[5] * v.y + a[8] * v.z};
        };
        ng = xf(ng);
        n = xf(n);
    }
    ng = normalize(ng);
    n = normalize(n);
    // Face the viewer: organs are thin two-sided sheets; inside a tube this cannot happen.
    if (dot(ng, dir) > 0) ng = -ng;
    if (dot(n, ng) < 0) n = -n;
    s.p = p;
    s.n = n;
    s.ng = ng;
    const bool organ = hit.primID >= pd.organTriangleStart;
    const uint16_t ci = mesh.triangleMaterial.empty() ? 0 : mesh.triangleMaterial[hit.primID];
    const std::vector<Material>& list = organ ? c.palette->leaf : c.palette->bark;
    s.m = list.empty() ? Material{} : list[ci % list.size()];
    if (!mesh.joints.empty()) {
        const auto& w = mesh.weights[tri[0]];
        const int k = int(std::max_element(w.begin(), w.end()) - w.begin());
        s.bone = mesh.joints[tri[0]][k];
    }
}

/// Direct sun light leaving s toward -dir, for one sun sample.
Vec3 sunLight(const ShadeContext& c, const Surface& s, Vec3 dir, float u1, float u2,
              uint64_t& shadowRays) {
    if (c.sunIrradiance.x + c.sunIrradiance.y + c.sunIrradiance.z <= 0) return {};
    const Vec3 l = sampleCone(c.sunDir, c.sunCosMax, u1, u2);
    const float cosL = dot(s.n, l);
    const Vec3 albedo = s.m.color;
    if (cosL > 0 && dot(s.ng, l) > 0) {
        if (occluded(c, s.p + s.ng * c.eps, l, kInf, shadowRays)) return {};
        Vec3 f = albedo * (1.0f / kPi);
        if (s.m.specular > 0) {
            // Normalised Blinn-Phong, exponent from roughness as for Beckmann (2/r^2 - 2).
            const float r = std::clamp(s.m.roughness, 0.05f, 1.0f);
            const float e = 2.0f / (r * r) - 2.0f;
            const Vec3 h = normalize(l - dir);
            const float nh = std::max(dot(s.n, h), 0.0f);
            const float spec = s.m.specular * (e + 8) / (8 * kPi) * std::pow(nh, e);
            f += Vec3{spec, spec, spec};
        }
        return c.sunIrradiance * f * cosL;
    }
    if (cosL < 0 && s.m.translucency > 0 && dot(s.ng, l) < 0) {
        // Light from behind passes through the leaf, diffusely.
        if (occluded(c, s.p - s.ng * c.eps, l, kInf, shadowRays)) return {};
        return c.sunIrradiance * albedo * (s.m.translucency / kPi * -cosL);
    }
    return {};
}

/// Light reflected by s toward -dir from the sky, the ground and (bounces) other surfaces.
Vec3 indirectLight(const ShadeContext& c, const Surface& s, Vec3 dir, float u1, float u2,
                   float uChoice, float b1, float b2, uint64_t& shadowRays,
                   uint64_t& indirectRays) {
    // Reflection samples the front hemisphere, translucency the back one, in proportion to
    // their weights 1 : t; the estimator's weight is then albedo * (1 + t) in both cases.
    const float t = s.m.translucency;
    const bool back = t > 0 && uChoice * (1 + t) >= 1;
    const Vec3 side = back ? -s.ng : s.ng;
    const Vec3 n = back ? -s.n : s.n;
    Vec3 d = sampleCosine(n, u1, u2);
    if (dot(d, side) <= 0) return {};
    const Vec3 o = s.p + side * c.eps;
    const Vec3 weight = s.m.color * (1 + t);
    // The ground plane is not in the Embree scene: a ray going down stops at it.
    float tGround = kInf;
    if (c.ground.enabled && d.y < 0 && o.y > c.groundY) tGround = (c.groundY - o.y) / d.y;
    if (c.bounces == 0 || s.ground) {
        if (occluded(c, o, d, tGround, indirectRays)) return {};
        return weight * environment(c, d);
    }
    RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    RTCRayHit rh;
    rh.ray.org_x = o.x, rh.ray.org_y = o.y, rh.ray.org_z = o.z;
    rh.ray.dir_x = d.x, rh.ray.dir_y = d.y, rh.ray.dir_z = d.z;
    rh.ray.tnear = 0;
    rh.ray.tfar = tGround;
    rh.ray.time = 0;
    rh.ray.mask = 0xFFFFFFFF;
    rh.ray.id = 0;
    rh.ray.flags = 0;
    rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
    rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
    rtcIntersect1(c.top, &ctx, &rh);
    ++indirectRays;
    Surface s2;
    if (rh.hit.geomID != RTC_INVALID_GEOMETRY_ID) {
        plantSurface(c, rh.hit, o + d * rh.ray.tfar, d, s2);
    } else if (tGround < kInf) {
        s2.p = o + d * tGround;
        s2.n = s2.ng = {0, 1, 0};
        s2.m.color = groundAlbedo(c, s2.p);
        s2.ground = true;
    } else {
        return weight * environment(c, d);
    }
    // At the second surface: the sun only (the path ends there).
    return weight * sunLight(c, s2, d, b1, b2, shadowRays);
}

}  // namespace

std::vector<lsys::Diagnostic> checkSettings(const RenderSettings& s) {
    std::vector<lsys::Diagnostic> e;
    auto bad = [&](std::string m) { e.push_back(lsys::Diagnostic{"", 0, 0, std::move(m), ""}); };
    if (s.width < 1 || s.height < 1 || s.width > kMaxImageSide || s.height > kMaxImageSide)
        bad(fmt::format("the image size {}x{} is out of range: each side must be 1 to {}",
                        s.width, s.height, kMaxImageSide));
    if (s.spp < 1) bad(fmt::format("samples per pixel must be at least 1 (got {})", s.spp));
    if (s.spp > 65536) bad(fmt::format("samples per pixel must be at most 65536 (got {})", s.spp));
    if (s.bounces < 0 || s.bounces > 1)
        bad(fmt::format("bounces must be 0 or 1 (got {})", s.bounces));
    if (s.threads < 0) bad(fmt::format("threads must be 0 (all) or more (got {})", s.threads));
    if (s.tileSize < 4 || s.tileSize % 4 != 0)
        bad(fmt::format("the tile size must be a positive multiple of 4 (got {})", s.tileSize));
    return e;
}

lsys::Result<Image> render(const Scene& scene, const Camera& camera, const Environment& env,
                           const Palette& palette, const RenderSettings& settings,
                           const Progress& progress, RenderStats* stats) {
    lsys::Result<Image> result;
    result.diagnostics = checkSettings(settings);
    if (!result.diagnostics.empty()) return result;
    const Scene::Impl& sc = scene.impl();
    if (!sc.built || !sc.top.get()) {
        result.diagnostics.push_back(
            lsys::Diagnostic{"", 0, 0, "the scene must be committed before rendering", ""});
        return result;
    }
    const auto start = std::chrono::steady_clock::now();
    const int W = settings.width, H = settings.height, spp = settings.spp;

    // Camera frame: w toward the eye, u right, v up.
    const Vec3 w = normalize(camera.position - camera.target);
    const Vec3 u = normalize(cross(camera.up, w));
    const Vec3 v = cross(w, u);
    const float aspect = float(W) / float(H);
    const bool ortho = camera.projection == Camera::Projection::Orthographic;
    const float tanY = std::tan(camera.fovY * kPi / 360.0f);
    const float halfH = camera.height * 0.5f;

    ShadeContext c;
    c.scene = &sc;
    c.top = sc.top.get();
    c.palette = &palette;
    c.sunDir = env.sun.direction();
    c.sunCosMax = std::cos(std::max(env.sun.angularRadius, 0.0f) * kPi / 180.0f);
    c.sunIrradiance = env.sun.color * env.sun.intensity;
    c.sky = env.sky;
    c.ground = env.ground;
    c.groundY = env.ground.height ? *env.ground.height : (sc.bounds.empty() ? 0 : sc.bounds.min.y);
    c.hazeDistance = env.ground.hazeDistance > 0   ? env.ground.hazeDistance
                     : env.ground.hazeDistance == 0 ? sc.sceneScale * 60.0f
                                                    : 0.0f;
    {
        // The ground's unshadowed radiance: sun and sky irradiance on a horizontal plane. For
        // the gradient sky the irradiance is integrated numerically once.
        Vec3 skyE{};
        const int n = 64;
        for (int i = 0; i < n; ++i) {
            const float cosT = (i + 0.5f) / n;  // uniform in cos(theta) over the hemisphere
            const Vec3 d{std::sqrt(1 - cosT * cosT), cosT, 0};
            skyE += skyRadiance(c, d) * (cosT * 2 * kPi / n);
        }
        c.groundRadiance = env.ground.color * (1.0f / kPi) *
                           (c.sunIrradiance * std::max(c.sunDir.y, 0.0f) + skyE);
    }
    c.eps = sc.sceneScale * 2e-5f;
    c.groundScale = 6.0f / sc.sceneScale;
    c.bounces = settings.bounces;

    std::vector<std::string> extra;
    if (settings.aovs) extra = {"Z", "N.X", "N.Y", "N.Z", "boneId"};
    Image image = makeImage(W, H, extra);
    const int nc = image.channelCount();

    const int T = settings.tileSize;
    const int tilesX = (W + T - 1) / T, tilesY = (H + T - 1) / T;
    const int tileCount = tilesX * tilesY;
    std::atomic<uint64_t> primary{0}, shadows{0}, indirect{0};
    std::atomic<bool> cancelled{false};
    std::atomic<int> tilesDone{0};
    std::mutex progressMutex;
    const uint64_t seedKey = key(settings.seed, settings.frame);

    auto renderTile = [&](int tile) {
        if (cancelled.load(std::memory_order_relaxed)) return;
        // Denormals slow Embree's traversal; Embree asks for these on every rendering thread.
        _MM_SET_FLUSH_ZERO_MODE(_MM_FLUSH_ZERO_ON);
        _MM_SET_DENORMALS_ZERO_MODE(_MM_DENORMALS_ZERO_ON);
        const int x0 = (tile % tilesX) * T, y0 = (tile / tilesX) * T;
        uint64_t nPrimary = 0, nShadow = 0, nIndirect = 0;
        thread_local std::vector<PixelSamples> samples;
        samples.resize(16);
        for (PixelSamples& ps : samples) ps.reset(spp);

        for (int by = y0; by < std::min(y0 + T, H); by += 4) {
            for (int bx = x0; bx < std::min(x0 + T, W); bx += 4) {
                // One 4x4 block of pixels: a packet of 16 camera rays per sample.
                alignas(64) int valid[16];
                for (int k = 0; k < 16; ++k) {
                    const int px = bx + (k & 3), py = by + (k >> 2);
                    valid[k] = (px < W && py < H) ? -1 : 0;
                    if (valid[k]) samples[k].generate(key(seedKey, uint64_t(py) * W + px));
                }
                Vec3 sum[16] = {};
                float cover[16] = {};
                for (int s = 0; s < spp; ++s) {
                    alignas(64) RTCRayHit16 rh;
                    for (int k = 0; k < 16; ++k) {
                        const int px = bx + (k & 3), py = by + (k >> 2);
                        Vec3 o = camera.position, d;
                        if (valid[k]) {
                            const auto [fx, fy] = samples[k].get(s, 0);
                            const float sx = (2 * (px + 0.5f + sampleTent(fx)) / W - 1);
                            const float sy = (1 - 2 * (py + 0.5f + sampleTent(fy)) / H);
                            if (ortho) {
                                o = camera.position + u * (sx * halfH * aspect) + v * (sy * halfH);
                                d = -w;
                            } else {
                                d = normalize(u * (sx * tanY * aspect) + v * (sy * tanY) - w);
                            }
                        } else {
                            d = -w;
                        }
                        rh.ray.org_x[k] = o.x, rh.ray.org_y[k] = o.y, rh.ray.org_z[k] = o.z;
                        rh.ray.dir_x[k] = d.x, rh.ray.dir_y[k] = d.y, rh.ray.dir_z[k] = d.z;
                        rh.ray.tnear[k] = 0;
                        rh.ray.tfar[k] = kInf;
                        rh.ray.time[k] = 0;
                        rh.ray.mask[k] = 0xFFFFFFFF;
                        rh.ray.id[k] = k;
                        rh.ray.flags[k] = 0;
                        rh.hit.geomID[k] = RTC_INVALID_GEOMETRY_ID;
                        rh.hit.instID[0][k] = RTC_INVALID_GEOMETRY_ID;
                    }
                    RTCIntersectContext ctx;
                    rtcInitIntersectContext(&ctx);
                    ctx.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
                    rtcIntersect16(valid, c.top, &ctx, &rh);
                    for (int k = 0; k < 16; ++k) {
                        if (!valid[k]) continue;
                        ++nPrimary;
                        const Vec3 o{rh.ray.org_x[k], rh.ray.org_y[k], rh.ray.org_z[k]};
                        const Vec3 d{rh.ray.dir_x[k], rh.ray.dir_y[k], rh.ray.dir_z[k]};
                        Surface surf;
                        float tHit = kInf;
                        if (rh.hit.geomID[k] != RTC_INVALID_GEOMETRY_ID) {
                            RTCHit hit;
                            hit.u = rh.hit.u[k];
                            hit.v = rh.hit.v[k];
                            hit.primID = rh.hit.primID[k];
                            hit.geomID = rh.hit.geomID[k];
                            hit.instID[0] = rh.hit.instID[0][k];
                            tHit = rh.ray.tfar[k];
                            plantSurface(c, hit, o + d * tHit, d, surf);
                        } else if (c.ground.enabled && d.y < 0 && o.y > c.groundY) {
                            tHit = (c.groundY - o.y) / d.y;
                            surf.p = o + d * tHit;
                            surf.n = surf.ng = {0, 1, 0};
                            surf.m.color = groundAlbedo(c, surf.p);
                            surf.ground = true;
                        }
                        const int px = bx + (k & 3), py = by + (k >> 2);
                        if (tHit == kInf) {
                            // The sky: opaque behind a ground, transparent without one.
                            if (c.ground.enabled) {
                                sum[k] += skyRadiance(c, d);
                                cover[k] += 1;
                            }
                        } else {
                            const auto [s1, s2] = samples[k].get(s, 1);
                            const auto [h1, h2] = samples[k].get(s, 2);
                            const auto [b1, b2] = samples[k].get(s, 3);
                            const float choice =
                                toUnit(key(key(seedKey, uint64_t(py) * W + px), s + 7777));
                            Vec3 L = sunLight(c, surf, d, s1, s2, nShadow) +
                                     indirectLight(c, surf, d, h1, h2, choice, b1, b2, nShadow,
                                                   nIndirect);
                            if (surf.ground && c.hazeDistance > 0) {
                                // Aerial perspective: the far ground fades into the horizon.
                                const float f = 1 - std::exp(-tHit / c.hazeDistance);
                                L = lerp(L, skyRadiance(c, Vec3{d.x, 0, d.z}), f);
                            }
                            sum[k] += L;
                            cover[k] += 1;
                        }
                        if (settings.aovs && s == 0) {
                            float* pix = image.at(px, py);
                            const Vec3 cam = surf.p - camera.position;
                            pix[4] = tHit == kInf ? kInf : -dot(cam, w);
                            const Vec3 n = tHit == kInf ? Vec3{} : surf.n;
                            pix[5] = n.x, pix[6] = n.y, pix[7] = n.z;
                            pix[8] = float(surf.bone);
                        }
                    }
                }
                for (int k = 0; k < 16; ++k) {
                    if (!valid[k]) continue;
                    float* pix = image.at(bx + (k & 3), by + (k >> 2));
                    const float inv = 1.0f / spp;
                    pix[0] = sum[k].x * inv, pix[1] = sum[k].y * inv, pix[2] = sum[k].z * inv;
                    pix[3] = cover[k] * inv;
                }
            }
        }
        primary += nPrimary;
        shadows += nShadow;
        indirect += nIndirect;
        const int done = ++tilesDone;
        if (progress) {
            std::lock_guard<std::mutex> lock(progressMutex);
            if (!progress(double(done) / tileCount)) cancelled = true;
        }
    };

    const int threads = settings.threads > 0 ? settings.threads : tbb::info::default_concurrency();
    tbb::task_arena arena(threads);
    arena.execute([&] {
        tbb::parallel_for(tbb::blocked_range<int>(0, tileCount, 1),
                          [&](const tbb::blocked_range<int>& r) {
                              for (int t = r.begin(); t != r.end(); ++t) renderTile(t);
                          });
    });
    (void)nc;
    if (stats) {
        stats->seconds =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        stats->primaryRays = primary;
        stats->shadowRays = shadows;
        stats->indirectRays = indirect;
    }
    if (cancelled) {
        result.diagnostics.push_back(lsys::Diagnostic{"", 0, 0, "the render was cancelled", ""});
        return result;
    }
    result.value = std::move(image);
    return result;
}

}  // namespace sylva::render
