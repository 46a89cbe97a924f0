#pragma once
/// Wind as a Pose modifier. Every bone bends toward the wind about the axis perpendicular to
/// the wind and to its rest direction, at its base. The bend is set as a deflection D_b(t) of
/// the bone's direction from rest, which grows from the trunk to the tips and falls with
/// stiffness; each bone's own rotation is its deflection less its parent's (the pose is
/// relative, so the parent's bend carries it). Over time: slow gusts common to the plant
/// (smooth noise: a sum of three sines with seeded frequencies and phases), and a sway per
/// bone whose phase varies with its position along the wind and its branching order and whose
/// frequency rises with the order; tip bones, which carry the leaves (organs follow their
/// bone), flutter at `flutter` times the frequency. docs/animation.md has the formulas.
///
///   x_b(t) = strength * reach_b * G(t) * (1 + turbulence * sin(2 pi f_b t + phi_b))
///   D_b(t) = c_b tanh(x_b(t) / c_b),  c_b = min(maxBend, foldFraction * alpha_b)
///   own bend of b = D_b(t) - D_parent(t)   (roots: D_b)
///
/// G(t) = 1 + gustiness * n(t), n in [-1, 1]; reach_b in (0, 1] is the bone's cumulative
/// compliance (sum over the bones from its root of length / sqrt(stiffness)) over the largest;
/// alpha_b the rest angle between the bone and the wind. The cap keeps every deflection below
/// maxBend and short of the wind direction itself, so no bone folds over.
///
/// Deterministic: a pose is a function of (rig, wind, time) only, the same for the same seed,
/// at any thread count (each bone evaluated on its own; random numbers keyed by (seed, stream,
/// bone), never drawn from a shared generator).

#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include "animate/pose.h"
#include "animate/rig.h"

namespace sylva::animate {

/// Wind parameters.
struct Wind {
    glm::vec3 direction{1, 0, 0};  ///< where the wind blows toward (normalised; 0: no wind)
    float strength = 0.25f;        ///< radians: the deflection of the most compliant tip
    float gustiness = 0.5f;        ///< 0..1: gust amplitude relative to the mean
    float frequency = 0.5f;        ///< Hz: the sway frequency of the trunk
    float turbulence = 0.3f;       ///< 0..1: per-bone sway amplitude relative to the mean
    uint64_t seed = 0;             ///< keys the gusts' frequencies and phases and the jitter
    /// When set, seconds after which the motion repeats exactly: every frequency is rounded
    /// to a nonzero multiple of 1/period.
    std::optional<double> period;
    float flutter = 4.0f;       ///< tip bones' frequency relative to their order's
    float maxBend = 1.0f;       ///< radians: the largest deflection of any bone from rest
    float foldFraction = 0.8f;  ///< a deflection stays below this fraction of alpha_b
    float wavelength = 10.0f;   ///< world units: the sway's phase turns once over this downwind
};

/// What wind reads of a rig, computed once per rig: per bone the reach (cumulative
/// compliance over the largest), whether it is a tip (no children), and its rest direction.
struct WindRig {
    std::vector<float> reach;          ///< in (0, 1], grows from the root to the tips
    std::vector<uint8_t> tip;          ///< 1 for a bone without children
    std::vector<glm::vec3> direction;  ///< rest direction (+Y of restWorld), world space
    std::vector<glm::vec3> base;       ///< rest base position, world space
};

/// The wind data of a rig (one forward pass).
WindRig bindWind(const Rig& rig);

/// The frequency actually used for a nominal one: itself, or with a period the nearest
/// nonzero multiple of 1/period.
double windFrequency(const Wind& wind, double nominal);

/// A bone's deflection D_b(t) from rest (radians, toward the wind; 0 at zero strength).
float windDeflection(const Rig& rig, const WindRig& bound, const Wind& wind, size_t bone,
                     double time);

/// Bound on |dD_b/dt| over all bones and times (radians per second):
///   strength * 2 pi * (gustiness * fg_max * (1 + turbulence) + (1 + gustiness) * turbulence *
///   f_max), fg_max the largest gust frequency and f_max the largest sway frequency (tips).
/// A bone's own rotation, D_b - D_parent, changes by at most twice this times dt between
/// frames dt apart (the tanh cap is 1-Lipschitz); its world direction by at most the sum of
/// its chain's own changes.
double windDeflectionSpeedBound(const Rig& rig, const Wind& wind);

/// Every bone's deflection D_b at `time` into `out` (rig.size() entries); parallel for large
/// rigs, each entry the same as windDeflection's.
void windDeflections(const Rig& rig, const WindRig& bound, const Wind& wind, double time,
                     std::span<float> out);

/// Applies the wind at `time` to `pose` (rig.size() bones): each bone's rotation becomes
/// (its own bend) * (its rotation), the bend about its base, so the wind composes with any
/// pose. Zero strength or a zero direction leaves the pose unchanged bit for bit. Two passes
/// over the bones (deflections into `scratch`, then bends), each parallel for large rigs and
/// each bone a pure function of the inputs, so the result is the same at any thread count.
/// `scratch` is the caller's and is reused across frames (no allocation once sized).
void applyWind(const Rig& rig, const WindRig& bound, const Wind& wind, double time, Pose& pose,
               std::vector<float>& scratch);

/// The same with a scratch array of its own (allocates once per call).
void applyWind(const Rig& rig, const WindRig& bound, const Wind& wind, double time, Pose& pose);

}  // namespace sylva::animate
