// Wind: per-bone deflections from gusts and sway, capped, turned into relative bends.

#include "animate/wind.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>

namespace sylva::animate {
namespace {

constexpr double kTwoPi = 6.283185307179586;
constexpr double kGoldenAngle = 2.399963229728653;  // radians: successive orders out of phase
constexpr int kGusts = 3;
constexpr double kGustAmplitude[kGusts] = {1.0, 0.6, 0.35};
constexpr size_t kParallelBones = 16384;  // below this one thread is faster than scheduling

// SplitMix64 (Steele, Lea and Flood 2014): a keyed hash, so each stream is a pure function of
// (seed, stream, index) and no generator state is shared between bones or threads.
uint64_t mix(uint64_t x) {
    x += 0x9e3779b97f4a7c15ull;
    x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
    x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
    return x ^ (x >> 31);
}

// The key of a stream: what uniform() adds the index to.
uint64_t streamKey(uint64_t seed, uint64_t stream) {
    return mix(seed ^ (stream * 0xd1b54a32d192ed03ull));
}

// A uniform number in [0, 1) keyed by (stream key, index).
double uniformAt(uint64_t key, uint64_t index) {
    return double(mix(key + index) >> 11) * (1.0 / 9007199254740992.0);
}

// A uniform number in [0, 1) keyed by (seed, stream, index).
double uniform(uint64_t seed, uint64_t stream, uint64_t index) {
    return uniformAt(streamKey(seed, stream), index);
}

enum Stream : uint64_t { kGustFrequency = 1, kGustPhase, kBoneFrequency, kBonePhase };

glm::vec3 windDirection(const Wind& wind) {
    const float l = glm::length(wind.direction);
    return l > 0 && std::isfinite(l) ? wind.direction / l : glm::vec3(0);
}

// Time reduced to one period when the wind loops, so that t and t + period give the same
// phases up to round-off.
double reducedTime(const Wind& wind, double t) {
    if (!wind.period || !(*wind.period > 0)) return t;
    const double p = *wind.period;
    return t - p * std::floor(t / p);
}

// The gusts' frequencies (Hz): slower than the trunk's sway, 0.12 to 0.42 of it.
double gustFrequency(const Wind& wind, int i) {
    return windFrequency(
        wind, wind.frequency * (0.12 + 0.3 * uniform(wind.seed, kGustFrequency, uint64_t(i))));
}

// G(t) = 1 + gustiness * n(t), n a normalised sum of sines in [-1, 1].
double gust(const Wind& wind, double t) {
    double sum = 0, weight = 0;
    for (int i = 0; i < kGusts; ++i) {
        const double phase = kTwoPi * uniform(wind.seed, kGustPhase, uint64_t(i));
        sum += kGustAmplitude[i] * std::sin(kTwoPi * gustFrequency(wind, i) * t + phase);
        weight += kGustAmplitude[i];
    }
    return 1 + std::clamp(double(wind.gustiness), 0.0, 1.0) * sum / weight;
}

// The per-call constants of the per-bone streams.
struct BoneKeys {
    uint64_t frequency, phase;
    explicit BoneKeys(const Wind& wind)
        : frequency(streamKey(wind.seed, kBoneFrequency)),
          phase(streamKey(wind.seed, kBonePhase)) {}
};

// A bone's sway frequency: rising with the order, `flutter` times more at a tip, jittered.
double boneFrequency(const Rig& rig, const WindRig& bound, const Wind& wind, const BoneKeys& keys,
                     size_t b) {
    const double jitter = 1 + 0.1 * (uniformAt(keys.frequency, b) - 0.5);
    const double f = wind.frequency * (1 + 0.3 * rig.order[b]) *
                     (bound.tip[b] ? double(wind.flutter) : 1.0) * jitter;
    return windFrequency(wind, f);
}

// D_b at reduced time t with the gust value g = G(t) and unit wind direction w. The phase
// is kept in double and reduced to one turn before the float sine, so long times keep their
// precision; the rest is float (an angle to 1e-7 is far below what a frame shows).
float deflection(const Rig& rig, const WindRig& bound, const Wind& wind, const BoneKeys& keys,
                 glm::vec3 w, double g, size_t b, double t) {
    const float c = std::clamp(glm::dot(bound.direction[b], w), -1.0f, 1.0f);
    const float cap = std::min(wind.maxBend, wind.foldFraction * std::acos(c));
    if (!(cap > 0)) return 0;
    const double turns =
        boneFrequency(rig, bound, wind, keys, b) * t -
        double(glm::dot(bound.base[b], w)) / std::max(double(wind.wavelength), 1e-6) +
        kGoldenAngle / kTwoPi * rig.order[b] + 0.25 * (uniformAt(keys.phase, b) - 0.5);
    const float sway = std::sin(float(kTwoPi * (turns - std::floor(turns))));
    const float turbulence = std::clamp(wind.turbulence, 0.0f, 1.0f);
    const float x = wind.strength * bound.reach[b] * float(g) * (1 + turbulence * sway);
    return cap * std::tanh(x / cap);
}

// Runs body(begin, end) over [0, n), in parallel for large n.
template <class Body>
void forBones(size_t n, const Body& body) {
    if (n < kParallelBones) {
        body(size_t(0), n);
        return;
    }
    tbb::parallel_for(tbb::blocked_range<size_t>(0, n, 4096),
                      [&](const tbb::blocked_range<size_t>& r) { body(r.begin(), r.end()); });
}

}  // namespace

WindRig bindWind(const Rig& rig) {
    const size_t n = rig.size();
    WindRig bound;
    bound.reach.resize(n);
    bound.tip.resize(n);
    bound.direction.resize(n);
    bound.base.resize(n);
    double meanLength = 0;
    for (size_t b = 0; b < n; ++b) meanLength += rig.length[b];
    meanLength = n > 0 && meanLength > 0 ? meanLength / double(n) : 1.0;
    // Compliance of a bone: length / sqrt(stiffness). A segment's slope change is M L / (E I)
    // (Euler-Bernoulli); with E I ~ r^4 (stiffness) and the wind's load beyond it ~ r^2 (the
    // pipe model: a branch's cross-section carries the foliage above it), that is L / r^2.
    std::vector<double> cumulative(n);
    double largest = 0;
    for (size_t b = 0; b < n; ++b) {
        const double own =
            (rig.length[b] / meanLength) / std::sqrt(std::max(double(rig.stiffness[b]), 1e-12));
        const int32_t p = rig.parent[b];
        cumulative[b] = own + (p >= 0 ? cumulative[size_t(p)] : 0.0);
        largest = std::max(largest, cumulative[b]);
        bound.tip[b] = rig.childStart[b + 1] == rig.childStart[b];
        bound.direction[b] = rig.restWorld[b].rotation * glm::vec3(0, 1, 0);
        bound.base[b] = rig.restWorld[b].translation;
    }
    for (size_t b = 0; b < n; ++b)
        bound.reach[b] = largest > 0 ? float(cumulative[b] / largest) : 1.0f;
    return bound;
}

double windFrequency(const Wind& wind, double nominal) {
    if (!wind.period || !(*wind.period > 0)) return nominal;
    const double p = *wind.period;
    return std::max(1.0, std::round(nominal * p)) / p;
}

float windDeflection(const Rig& rig, const WindRig& bound, const Wind& wind, size_t bone,
                     double time) {
    const glm::vec3 w = windDirection(wind);
    if (wind.strength == 0 || w == glm::vec3(0)) return 0;
    const double t = reducedTime(wind, time);
    return deflection(rig, bound, wind, BoneKeys(wind), w, gust(wind, t), bone, t);
}

void windDeflections(const Rig& rig, const WindRig& bound, const Wind& wind, double time,
                     std::span<float> out) {
    const glm::vec3 w = windDirection(wind);
    if (wind.strength == 0 || w == glm::vec3(0)) {
        std::fill(out.begin(), out.end(), 0.0f);
        return;
    }
    const double t = reducedTime(wind, time);
    const double g = gust(wind, t);
    const BoneKeys keys(wind);
    forBones(rig.size(), [&](size_t begin, size_t end) {
        for (size_t b = begin; b < end; ++b)
            out[b] = deflection(rig, bound, wind, keys, w, g, b, t);
    });
}

double windDeflectionSpeedBound(const Rig& rig, const Wind& wind) {
    const double gustiness = std::clamp(double(wind.gustiness), 0.0, 1.0);
    const double turbulence = std::clamp(double(wind.turbulence), 0.0, 1.0);
    // |G'| <= gustiness * 2 pi * sum(a_i f_i) / sum(a_i).
    double gustRate = 0, weight = 0;
    for (int i = 0; i < kGusts; ++i) {
        gustRate += kGustAmplitude[i] * gustFrequency(wind, i);
        weight += kGustAmplitude[i];
    }
    gustRate = gustiness * kTwoPi * gustRate / weight;
    // The largest sway frequency: the jitter is at most +5%.
    uint16_t maxOrder = 0;
    for (uint16_t o : rig.order) maxOrder = std::max(maxOrder, o);
    const double nominal =
        wind.frequency * (1 + 0.3 * maxOrder) * std::max(1.0, double(wind.flutter)) * 1.05;
    const double swayRate = kTwoPi * windFrequency(wind, nominal);
    // dx/dt = strength reach (G' (1 + tau s) + G tau s'), reach <= 1, G <= 1 + gustiness.
    return std::abs(double(wind.strength)) *
           (gustRate * (1 + turbulence) + (1 + gustiness) * turbulence * swayRate);
}

void applyWind(const Rig& rig, const WindRig& bound, const Wind& wind, double time, Pose& pose,
               std::vector<float>& scratch) {
    const glm::vec3 w = windDirection(wind);
    if (wind.strength == 0 || w == glm::vec3(0)) return;
    scratch.resize(rig.size());
    windDeflections(rig, bound, wind, time, scratch);
    const float* d = scratch.data();
    forBones(rig.size(), [&](size_t begin, size_t end) {
        for (size_t b = begin; b < end; ++b) {
            const int32_t p = rig.parent[b];
            const float own = d[b] - (p >= 0 ? d[p] : 0.0f);
            if (own == 0) continue;
            const glm::vec3 axis = glm::cross(bound.direction[b], w);
            const float sine = glm::length(axis);
            if (!(sine > 1e-6f)) continue;
            // The axis in the bone's own frame, where the pose rotation acts.
            const glm::vec3 local = glm::conjugate(rig.restWorld[b].rotation) * (axis / sine);
            const float half = 0.5f * own;
            const glm::quat q(std::cos(half), std::sin(half) * local);
            pose.rotation[b] = q * pose.rotation[b];
        }
    });
}

void applyWind(const Rig& rig, const WindRig& bound, const Wind& wind, double time, Pose& pose) {
    std::vector<float> scratch;
    applyWind(rig, bound, wind, time, pose, scratch);
}

}  // namespace sylva::animate
