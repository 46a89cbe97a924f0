#pragma once
/// Keyframe tracks and clips. A track is a list of keys (t_i, p_i), times in seconds strictly
/// increasing, for scalars, 3-vectors, colours and orientations, with the interpolation and the
/// out-of-range behaviour chosen per track. Evaluation at any time by binary search, or through
/// a TrackCursor that keeps the current interval and its precomputed intermediates so that
/// playing forward costs O(1) a step with no search. A Clip binds tracks to bone channels and
/// writes them into a Pose. See docs/animation.md (keyframes) for the formulas and sources.
///
/// Values are float (GLM types), times double. Bad tracks never crash an evaluation: an empty
/// track gives the type's neutral value (0, or the identity rotation); validate() says what is
/// wrong.

#include <cstddef>
#include <cstdint>
#include <glm/ext/quaternion_float.hpp>
#include <glm/vec3.hpp>
#include <string_view>
#include <type_traits>
#include <vector>

#include "animate/pose.h"
#include "lsystem/diagnostic.h"

namespace sylva::animate {

/// How a track moves between two keys.
enum class Interpolation : uint8_t {
    Step,        ///< the earlier key's value until the next key (nearest-previous)
    Linear,      ///< straight line in value (scalars, vectors, colours)
    Bezier,      ///< cubic Bezier in (time, value) through each key's out and the next's in handle
    CatmullRom,  ///< C1 cubic through the keys, tangent (p_{i+1} - p_{i-1}) / (t_{i+1} - t_{i-1})
    Slerp,       ///< orientations: shortest great arc at constant angular velocity
    Spline,      ///< orientations: C1 spherical spline (squad) with Catmull-Rom tangents
};

/// What a track does before its first key and after its last.
enum class Extrapolation : uint8_t {
    Clamp,  ///< hold the first / last value
    Loop,   ///< repeat with period t_last - t_first (give the last key the first key's value
            ///< for a seamless loop; the spline tangents wrap across the seam)
};

/// A Bezier handle: a control point of the (time, value) curve of one segment.
template <class T>
struct BezierHandle {
    double time = 0;  ///< seconds; within the segment it shapes, so time stays monotone
    T value{};        ///< same units as the keys
};

/// A keyframe track. Keys are the parallel arrays `time` and `value`; `in` and `out` (Bezier
/// only) hold each key's handles: segment i runs from (time[i], value[i]) through out[i] and
/// in[i+1] to (time[i+1], value[i+1]). `control` and `controlAngle` are derived by prepare()
/// (call it after changing keys or the interpolation): for CatmullRom the inner Bezier points
/// of each segment; for orientations each segment's precomputed slerp arcs (and for Spline the
/// squad's inner points). While they are missing (sizes that do not fit) the same values are
/// computed at each evaluation instead, with the same result to rounding.
template <class T>
struct Track {
    std::vector<double> time;          ///< key times, seconds, strictly increasing
    std::vector<T> value;              ///< key values (unit quaternions for orientations)
    std::vector<BezierHandle<T>> in;   ///< Bezier: incoming handle per key
    std::vector<BezierHandle<T>> out;  ///< Bezier: outgoing handle per key
    /// Linear for scalars and vectors, Slerp for orientations by default.
    Interpolation interpolation =
        std::is_same_v<T, glm::quat> ? Interpolation::Slerp : Interpolation::Linear;
    Extrapolation extrapolation = Extrapolation::Clamp;  ///< before the first / after the last
    std::vector<T> control;           ///< derived by prepare(), per key (see above)
    std::vector<float> controlAngle;  ///< derived (orientations): two arc angles per key

    /// Number of keys.
    size_t size() const { return time.size(); }
    /// Appends a key (no sorting: keys must come in time order).
    void add(double t, const T& v) {
        time.push_back(t);
        value.push_back(v);
    }
};

using ScalarTrack = Track<float>;     ///< scalar channel (e.g. scale)
using Vec3Track = Track<glm::vec3>;   ///< 3-vector channel (e.g. translation)
using ColorTrack = Track<glm::vec3>;  ///< linear RGB colour
using QuatTrack = Track<glm::quat>;   ///< orientation channel, unit quaternions

/// An orientation track with Slerp interpolation (the default for orientations).
QuatTrack makeQuatTrack(Interpolation interpolation = Interpolation::Slerp,
                        Extrapolation extrapolation = Extrapolation::Clamp);

/// Fills the derived arrays (control, controlAngle) from the keys and the interpolation.
template <class T>
void prepare(Track<T>& track);

/// Tolerance of the Bezier curve-parameter solve: |T(s) - t| at most this (seconds).
inline constexpr double kBezierTimeTolerance = 1e-7;

/// The Bezier time polynomial of a cursor (scalars and vectors only).
template <class T>
struct CursorTimeCurve {
    double timeCoeff[4]{};  ///< Bezier: the time polynomial in s, power basis
};
/// Orientation cursors have no Bezier segments.
template <>
struct CursorTimeCurve<glm::quat> {};

/// A coherent evaluator: the interval [lo, hi) of local time it covers and the intermediate
/// results of its segment (polynomial coefficients, arc angles), so that evaluating at a time
/// in the same interval costs no search, and moving into the next interval one step. It also
/// keeps the track's loop (start, period), so that a step inside the interval reads nothing
/// of the track. A cursor belongs to one track; a fresh cursor (or one after reset(), which is
/// needed after the track changed) is simply empty.
template <class T>
struct TrackCursor : CursorTimeCurve<T> {
    double lo = 1;           ///< start of the covered local-time interval (empty while lo > hi)
    double hi = 0;           ///< its end (exclusive; +inf after the last key)
    double invDuration = 0;  ///< 1 / (t_{i+1} - t_i), 0 for a constant interval
    double loopStart = 0;    ///< the track's first key time when it loops
    double loopPeriod = 0;   ///< the track's loop period; 0: no wrapping
    int32_t segment = -1;    ///< key index i of the interval, -1 before the first key
    uint8_t mode = 0;        ///< how the interval is evaluated (internal)
    float angle[2]{};        ///< orientations: the arc angles of the two precomputed slerps
    /// Values: power-basis coefficients. Orientations: the SlerpArcs (a, e) of the key arc
    /// q_i -> q_i+1 and, for the spline, of the inner arc a_i -> b_i+1.
    T coeff[4]{};
    /// Forgets the interval (the next evaluation searches).
    void reset() { lo = 1, hi = 0, segment = -1, loopPeriod = 0; }
};

/// The value of the track at time t (binary search over the keys).
template <class T>
T evaluate(const Track<T>& track, double t);

/// The value of the track at time t through a cursor: no search while t stays in the cursor's
/// interval, one step into the next interval, a binary search otherwise. Equal to evaluate(track,
/// t) bit for bit.
template <class T>
T evaluate(const Track<T>& track, TrackCursor<T>& cursor, double t);

/// The time at which a track is evaluated for clip time t: t itself for Clamp; for Loop, t
/// wrapped into [t_first, t_last).
template <class T>
double localTime(const Track<T>& track, double t);

/// What is wrong with a track, each problem one diagnostic (no file: `name` says which track):
/// no keys, times not finite or not strictly increasing, values not finite, orientations not
/// unit (|q| off 1 by more than 1e-3), an interpolation the value type has no meaning for,
/// Bezier handles missing or outside their segment's time span. Empty when the track is good.
template <class T>
std::vector<lsys::Diagnostic> validate(const Track<T>& track, std::string_view name);

/// Tracks bound to bone channels. Each channel array pairs a track with the bone whose rotation,
/// translation or scale it drives (a bone index of the Rig the clip was made for).
struct Clip {
    std::vector<QuatTrack> rotation;        ///< rotation tracks
    std::vector<uint32_t> rotationBone;     ///< the bone of each rotation track
    std::vector<Vec3Track> translation;     ///< translation tracks (bone frame, world units)
    std::vector<uint32_t> translationBone;  ///< the bone of each translation track
    std::vector<ScalarTrack> scale;         ///< uniform scale tracks
    std::vector<uint32_t> scaleBone;        ///< the bone of each scale track

    /// Binds a rotation track to a bone (prepares it).
    void addRotation(uint32_t bone, QuatTrack track);
    /// Binds a translation track to a bone (prepares it).
    void addTranslation(uint32_t bone, Vec3Track track);
    /// Binds a scale track to a bone (prepares it).
    void addScale(uint32_t bone, ScalarTrack track);
    /// The earliest first key and the latest last key over all tracks (0, 0 when empty).
    double startTime() const;
    /// The latest last key over all tracks.
    double endTime() const;
};

/// Writes the clip's channels at time t into `pose` (binary search per track); channels without
/// a track keep their values. Tracks whose bone is outside the pose are skipped (validate says
/// so). No allocation.
void evaluate(const Clip& clip, double t, Pose& pose);

/// What is wrong with a clip: every track's problems (named "rotation of bone 12" etc.), bones
/// at or past `boneCount`, a bone array whose size differs from its track array, and a bone
/// driven twice on one channel.
std::vector<lsys::Diagnostic> validate(const Clip& clip, size_t boneCount);

/// Plays a clip forward coherently: one cursor per track, so a frame at t + dt costs O(1) a
/// track. The clip must outlive the player and not change while it plays (else reset()).
class ClipPlayer {
  public:
    /// A player for `clip`, its cursors empty.
    explicit ClipPlayer(const Clip& clip);
    /// Writes the clip's channels at time t into `pose`, as evaluate(clip, t, pose). No
    /// allocation.
    void evaluate(double t, Pose& pose);
    /// Forgets every cursor's interval (after the clip's tracks changed).
    void reset();

  private:
    const Clip* clip_;
    std::vector<TrackCursor<glm::quat>> rotation_;
    std::vector<TrackCursor<glm::vec3>> translation_;
    std::vector<TrackCursor<float>> scale_;
};

}  // namespace sylva::animate
