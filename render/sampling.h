#pragma once
/// The renderer's small vector algebra, keyed random numbers and sampling warps: inline, for
/// render/*.cpp and bench/render_bench.cpp (which traces the renderer's rays). Not part of the
/// library's interface to the rest of the pipeline.

#include <algorithm>
#include <cmath>
#include <cstdint>

#include "turtle/plant.h"

namespace sylva::render::math {

using turtle::Vec3;

constexpr float kPi = 3.14159265358979f;

// ---- small vector algebra -------------------------------------------------------------------
inline Vec3 operator+(Vec3 a, Vec3 b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
inline Vec3 operator-(Vec3 a, Vec3 b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
inline Vec3 operator*(Vec3 a, float s) { return {a.x * s, a.y * s, a.z * s}; }
inline Vec3 operator*(Vec3 a, Vec3 b) { return {a.x * b.x, a.y * b.y, a.z * b.z}; }
inline Vec3 operator-(Vec3 a) { return {-a.x, -a.y, -a.z}; }
inline Vec3& operator+=(Vec3& a, Vec3 b) { return a = a + b; }
inline float dot(Vec3 a, Vec3 b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
inline Vec3 cross(Vec3 a, Vec3 b) {
    return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
inline Vec3 normalize(Vec3 a) {
    const float l2 = dot(a, a);
    return l2 > 0 ? a * (1.0f / std::sqrt(l2)) : Vec3{0, 1, 0};
}
inline Vec3 lerp(Vec3 a, Vec3 b, float t) { return a * (1 - t) + b * t; }

/// An orthonormal basis around unit n (Duff et al. 2017, "Building an Orthonormal Basis,
/// Revisited").
inline void basis(Vec3 n, Vec3& t, Vec3& b) {
    const float sign = std::copysign(1.0f, n.z);
    const float a = -1.0f / (sign + n.z);
    const float c = n.x * n.y * a;
    t = {1.0f + sign * n.x * n.x * a, sign * c, -sign * n.x};
    b = {c, sign + n.y * n.y * a, -n.y};
}

// ---- random numbers keyed by (seed, frame, pixel, sample, dimension) -----------------------
inline uint64_t mix64(uint64_t x) {
    // SplitMix64's finaliser.
    x ^= x >> 30;
    x *= 0xbf58476d1ce4e5b9ULL;
    x ^= x >> 27;
    x *= 0x94d049bb133111ebULL;
    x ^= x >> 31;
    return x;
}
inline uint64_t key(uint64_t a, uint64_t b) { return mix64(a ^ (mix64(b) + 0x9e3779b97f4a7c15ULL)); }
inline float toUnit(uint64_t h) { return static_cast<float>(h >> 40) * (1.0f / 16777216.0f); }

/// Tent filter of radius 1 pixel, by importance sampling (pbrt-v4's filter sampling): the
/// sample offset is drawn from the filter and every sample has weight 1.
inline float sampleTent(float u) {
    return u < 0.5f ? std::sqrt(2.0f * u) - 1.0f : 1.0f - std::sqrt(2.0f - 2.0f * u);
}

/// Cosine-weighted direction around n (Malley's method).
inline Vec3 sampleCosine(Vec3 n, float u1, float u2) {
    const float r = std::sqrt(u1), phi = 2 * kPi * u2;
    Vec3 t, b;
    basis(n, t, b);
    const float x = r * std::cos(phi), y = r * std::sin(phi);
    return normalize(t * x + b * y + n * std::sqrt(std::max(0.0f, 1 - u1)));
}

/// A direction uniformly within the cone of half-angle with cosine `cosMax` around d.
inline Vec3 sampleCone(Vec3 d, float cosMax, float u1, float u2) {
    const float c = 1 - u1 * (1 - cosMax);
    const float s = std::sqrt(std::max(0.0f, 1 - c * c)), phi = 2 * kPi * u2;
    Vec3 t, b;
    basis(d, t, b);
    return normalize(t * (s * std::cos(phi)) + b * (s * std::sin(phi)) + d * c);
}

}  // namespace sylva::render::math
