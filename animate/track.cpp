#include "animate/track.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <type_traits>

#include "animate/rotation.h"

namespace sylva::animate {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

template <class T>
constexpr bool kIsQuat = std::is_same_v<T, glm::quat>;

// t wrapped into [start, start + period).
double wrapTime(double t, double start, double period) {
    const double wrapped = start + (t - start) - period * std::floor((t - start) / period);
    // Rounding may land exactly on the end: that is the start of the next period.
    return wrapped >= start + period ? start : wrapped;
}

// The keys an evaluation may read: a track whose arrays disagree in length (which validate()
// reports) is evaluated over the keys both arrays have.
template <class T>
size_t keyCount(const Track<T>& track) {
    return std::min(track.time.size(), track.value.size());
}

// How a cursor's interval is evaluated.
enum Mode : uint8_t {
    kConstant,  // coeff[0]
    kLinear,    // coeff[0] + u coeff[1]
    kCubic,     // power basis in u: coeff[0] + u (coeff[1] + u (coeff[2] + u coeff[3]))
    kBezier,    // power basis in s, s solved from timeCoeff(s) = t
    kSlerp,     // SlerpArc (a, e, angle) = (coeff[0], coeff[1], angle[0])
    kSquad,  // squad over the arcs (coeff[0], coeff[1], angle[0]), (coeff[2], coeff[3], angle[1])
};

// An error that names no file: the track's name, then what is wrong.
lsys::Diagnostic trackError(std::string_view name, const std::string& message) {
    return lsys::Diagnostic::general(fmt::format("{}: {}", name, message));
}

template <class T>
T neutral() {
    if constexpr (kIsQuat<T>) {
        return glm::quat(1, 0, 0, 0);
    } else {
        return T(0);
    }
}

bool finite(float v) { return std::isfinite(v); }
bool finite(const glm::vec3& v) {
    return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z);
}
bool finite(const glm::quat& q) {
    return std::isfinite(q.w) && std::isfinite(q.x) && std::isfinite(q.y) && std::isfinite(q.z);
}

// The interpolation a track is evaluated with: the declared one where it applies to the value
// type and its data is there, else the nearest that does (validate() reports the mismatch).
template <class T>
Interpolation effectiveInterpolation(const Track<T>& track) {
    const Interpolation i = track.interpolation;
    if constexpr (kIsQuat<T>) {
        if (i == Interpolation::Linear || i == Interpolation::Bezier) return Interpolation::Slerp;
        if (i == Interpolation::CatmullRom) return Interpolation::Spline;
    } else {
        if (i == Interpolation::Slerp) return Interpolation::Linear;
        if (i == Interpolation::Spline) return Interpolation::CatmullRom;
        if (i == Interpolation::Bezier &&
            (track.in.size() != track.size() || track.out.size() != track.size()))
            return Interpolation::Linear;
    }
    return i;
}

// The neighbours of key i for the tangent: indices and times, wrapped across the seam for a
// looping track (key n-1 is key 0 one period later, so key 0's predecessor is key n-2 a period
// earlier, and key n-1's successor key 1 a period later); clamped tracks use the key itself at
// the ends (a one-sided difference).
struct Neighbours {
    size_t prev, next;
    double prevTime, nextTime;
};

template <class T>
Neighbours neighbours(const Track<T>& track, size_t i) {
    const size_t n = track.size();
    const std::vector<double>& t = track.time;
    Neighbours nb{i > 0 ? i - 1 : i, i + 1 < n ? i + 1 : i, 0, 0};
    nb.prevTime = t[nb.prev];
    nb.nextTime = t[nb.next];
    if (track.extrapolation == Extrapolation::Loop && n >= 3) {
        const double period = t[n - 1] - t[0];
        if (i == 0) nb.prev = n - 2, nb.prevTime = t[n - 2] - period;
        if (i == n - 1) nb.next = 1, nb.nextTime = t[1] + period;
    }
    return nb;
}

// Control points of the Catmull-Rom segments as Bezier points: the Hermite tangent
// m_i = (p_next - p_prev) / (t_next - t_prev) (Catmull and Rom 1974, in its non-uniform form)
// gives the points p_i + m_i h_i / 3 leaving key i and p_i - m_i h_{i-1} / 3 arriving at it.
template <class T>
void prepareCatmullRom(Track<T>& track) {
    const size_t n = track.size();
    track.control.assign(2 * n, T(0));
    for (size_t i = 0; i < n; ++i) {
        const Neighbours nb = neighbours(track, i);
        const double span = nb.nextTime - nb.prevTime;
        const T m =
            span > 0 ? (track.value[nb.next] - track.value[nb.prev]) * static_cast<float>(1 / span)
                     : T(0);
        const double hOut = i + 1 < n ? track.time[i + 1] - track.time[i] : 0;
        const double hIn = i > 0 ? track.time[i] - track.time[i - 1] : 0;
        track.control[2 * i] = track.value[i] + m * static_cast<float>(hOut / 3);
        track.control[2 * i + 1] = track.value[i] - m * static_cast<float>(hIn / 3);
    }
}

// Squad's inner points (Shoemake 1987) for non-uniform key times. The squad segment
//   S(u) = slerp(slerp(q_i, q_i+1; u), slerp(a_i, b_i+1; u); 2u(1 - u))
// has body velocity q_i^-1 S'(0) = L+ + 2 log(q_i^-1 a_i) and q_i+1^-1 S'(1) =
// L - 2 log(q_i+1^-1 b_i+1), with L+ = log(q_i^-1 q_i+1). Asking for the angular velocity
// w_i (in quaternion-log units a second) at each key from both sides gives
//   a_i = q_i exp((h_i w_i - L+) / 2),   b_i = q_i exp(-(h_i-1 w_i + L-) / 2),
// L- = log(q_i^-1 q_i-1), h the segment durations: C1 in time at every key whatever the
// spacing (for equal spacing and the tangent below, Shoemake's a_i = b_i =
// q_i exp(-(L+ + L-) / 4)). The tangent is the Catmull-Rom one in the tangent space at q_i:
// w_i = (L+ - L-) / (t_next - t_prev).
// Writes 2 n points: [2i] a_i leaving key i, [2i+1] b_i arriving at it.
void squadInnerPoints(const Track<glm::quat>& track, std::vector<glm::quat>& points) {
    const size_t n = track.size();
    points.assign(2 * n, glm::quat(1, 0, 0, 0));
    for (size_t i = 0; i < n; ++i) {
        const glm::dquat q = glm::normalize(glm::dquat(track.value[i]));
        const Neighbours nb = neighbours(track, i);
        const glm::dquat inv = glm::conjugate(q);
        const glm::dvec3 lPlus = quatLog(inv * glm::normalize(glm::dquat(track.value[nb.next])));
        const glm::dvec3 lMinus = quatLog(inv * glm::normalize(glm::dquat(track.value[nb.prev])));
        const double span = nb.nextTime - nb.prevTime;
        const glm::dvec3 w = span > 0 ? (lPlus - lMinus) / span : glm::dvec3(0.0);
        const double hOut = i + 1 < n ? track.time[i + 1] - track.time[i] : 0;
        const double hIn = i > 0 ? track.time[i] - track.time[i - 1] : 0;
        const glm::dvec3 lOut = i + 1 < n ? lPlus : glm::dvec3(0.0);
        const glm::dvec3 lIn = i > 0 ? lMinus : glm::dvec3(0.0);
        points[2 * i] = glm::quat(q * quatExp((hOut * w - lOut) * 0.5));
        points[2 * i + 1] = glm::quat(q * quatExp(-(hIn * w + lIn) * 0.5));
    }
}

// The inner control points of segment i (leaving key i, arriving at key i+1): for vectors
// from the prepared table when there is one; else computed here from the keys around the
// segment, with the same arithmetic as the whole-track construction (so the same bits).
template <class T>
void innerPoints(const Track<T>& track, size_t i, T& leaving, T& arriving) {
    if constexpr (!kIsQuat<T>) {
        if (track.control.size() == 2 * track.size() && track.value.size() == track.size()) {
            leaving = track.control[2 * i];
            arriving = track.control[2 * i + 3];
            return;
        }
    }
    // Unprepared: the same construction on a copy of the four keys around the segment.
    Track<T> local;
    local.interpolation = track.interpolation;
    local.extrapolation = Extrapolation::Clamp;
    const size_t n = keyCount(track);
    const bool loop = track.extrapolation == Extrapolation::Loop && n >= 3;
    const size_t first = i > 0 || !loop ? (i > 0 ? i - 1 : i) : n - 2;
    const double period = track.time[n - 1] - track.time[0];
    if (first != i)
        local.add(first < i ? track.time[first] : track.time[first] - period, track.value[first]);
    local.add(track.time[i], track.value[i]);
    local.add(track.time[i + 1], track.value[i + 1]);
    if (i + 2 < n) {
        local.add(track.time[i + 2], track.value[i + 2]);
    } else if (loop) {
        local.add(track.time[1] + period, track.value[1]);
    }
    if constexpr (kIsQuat<T>) {
        squadInnerPoints(local, local.control);
    } else {
        prepareCatmullRom(local);
    }
    const size_t k = first != i ? 1 : 0;
    leaving = local.control[2 * k];
    arriving = local.control[2 * k + 3];
}

template <class T>
void setConstant(TrackCursor<T>& c, const T& v, double lo, double hi, int32_t segment) {
    c.lo = lo;
    c.hi = hi;
    c.invDuration = 0;
    c.segment = segment;
    c.mode = kConstant;
    c.coeff[0] = v;
}

void setArc(TrackCursor<glm::quat>& c, int k, const glm::quat& a, const glm::quat& b) {
    const SlerpArc arc = SlerpArc::between(a, b);
    c.coeff[2 * k] = arc.a;
    c.coeff[2 * k + 1] = arc.e;
    c.angle[k] = arc.angle;
}

// The arcs of an orientation segment: the key arc q_i -> q_i+1 and, for the spline, the inner
// arc a_i -> b_i+1. The inner points follow their keys' signs: if the key arc flipped q_i+1 to
// its antipode, b_i+1 (= q_i+1 exp(..)) flips with it.
void setQuatArcs(TrackCursor<glm::quat>& c, const glm::quat& p0, const glm::quat& p1, bool spline,
                 const glm::quat& leaving, const glm::quat& arriving) {
    setArc(c, 0, p0, p1);
    if (spline) setArc(c, 1, leaving, glm::dot(p0, p1) < 0 ? -arriving : arriving);
}

// Whether prepare() left the orientation arc table: per key, Slerp: control[i] = e of the key
// arc, Spline: control[3i..3i+2] = e of the key arc, a_i, e of the inner arc; controlAngle[2i],
// [2i+1] the two arc angles.
template <class T>
bool arcTablePrepared(const Track<T>& track, bool spline) {
    const size_t n = track.size();
    return track.control.size() == (spline ? 3 : 1) * n && track.controlAngle.size() == 2 * n;
}

// Sets the cursor to segment i (time[i] <= t < time[i+1]) and precomputes its intermediates.
template <class T>
void setSegment(const Track<T>& track, TrackCursor<T>& c, size_t i) {
    const double t0 = track.time[i], t1 = track.time[i + 1];
    const T& p0 = track.value[i];
    const T& p1 = track.value[i + 1];
    c.lo = t0;
    c.hi = t1;
    c.invDuration = t1 > t0 ? 1 / (t1 - t0) : 0;
    c.segment = static_cast<int32_t>(i);
    const Interpolation interpolation = effectiveInterpolation(track);
    if (interpolation == Interpolation::Step) {
        c.mode = kConstant;
        c.coeff[0] = p0;
        return;
    }
    if constexpr (kIsQuat<T>) {
        const bool spline = interpolation == Interpolation::Spline;
        c.mode = spline ? kSquad : kSlerp;
        if (arcTablePrepared(track, spline)) {
            const size_t stride = spline ? 3 : 1;
            const glm::quat* arcs = &track.control[stride * i];
            c.coeff[0] = p0;
            c.coeff[1] = arcs[0];
            c.angle[0] = track.controlAngle[2 * i];
            if (spline) {
                c.coeff[2] = arcs[1];
                c.coeff[3] = arcs[2];
                c.angle[1] = track.controlAngle[2 * i + 1];
            }
            return;
        }
        glm::quat leaving, arriving;
        if (spline) innerPoints(track, i, leaving, arriving);
        setQuatArcs(c, p0, p1, spline, leaving, arriving);
    } else {
        if (interpolation == Interpolation::Linear) {
            c.mode = kLinear;
            c.coeff[0] = p0;
            c.coeff[1] = p1 - p0;
            return;
        }
        // Cubic Bezier points P0 P1 P2 P3 to the power basis:
        // P0 + 3(P1 - P0) s + 3(P0 - 2 P1 + P2) s^2 + (P3 - 3 P2 + 3 P1 - P0) s^3.
        T b1, b2;
        if (interpolation == Interpolation::Bezier) {
            b1 = track.out[i].value;
            b2 = track.in[i + 1].value;
            const double h0 = t0, h1 = track.out[i].time, h2 = track.in[i + 1].time, h3 = t1;
            c.timeCoeff[0] = h0;
            c.timeCoeff[1] = 3 * (h1 - h0);
            c.timeCoeff[2] = 3 * (h0 - 2 * h1 + h2);
            c.timeCoeff[3] = h3 - 3 * h2 + 3 * h1 - h0;
            c.mode = kBezier;
        } else {
            innerPoints(track, i, b1, b2);
            c.mode = kCubic;
        }
        c.coeff[0] = p0;
        c.coeff[1] = 3.0f * (b1 - p0);
        c.coeff[2] = 3.0f * (p0 - 2.0f * b1 + b2);
        c.coeff[3] = p1 - 3.0f * b2 + 3.0f * b1 - p0;
    }
}

// Finds the interval of local time t: one step forward when t is in the next segment (the
// common case of playing forward), else a binary search.
template <class T>
void locate(const Track<T>& track, TrackCursor<T>& c, double t) {
    const size_t n = keyCount(track);
    if (n == 0) return setConstant(c, neutral<T>(), -kInf, kInf, -1);
    const std::vector<double>& time = track.time;
    if (n == 1) return setConstant(c, track.value[0], -kInf, kInf, 0);
    if (t < time[0]) return setConstant(c, track.value[0], -kInf, time[0], -1);
    if (t >= time[n - 1])
        return setConstant(c, track.value[n - 1], time[n - 1], kInf, static_cast<int32_t>(n - 1));
    const size_t next = static_cast<size_t>(c.segment + 1);
    if (c.segment >= -1 && next + 1 < n && t >= time[next] && t < time[next + 1])
        return setSegment(track, c, next);
    // The last key time <= t: upper_bound finds the first key after t. A NaN t lands on the
    // last segment (no comparison holds), which is harmless.
    const size_t after =
        static_cast<size_t>(std::upper_bound(time.begin(), time.end(), t) - time.begin());
    const size_t i = std::min(after > 0 ? after - 1 : 0, n - 2);
    setSegment(track, c, i);
}

// Newton steps on T(s) = t guarded by bisection: T is a cubic with T(0) = t_i, T(1) = t_i+1 and
// monotone when the handle times stay inside the segment (its derivative's Bernstein
// coefficients are then the non-negative handle offsets h1 - h0, h2 - h1 >= -sqrt(..), h3 - h2).
// A Newton step that leaves the bracket, or a flat derivative, is replaced by the midpoint.
double solveBezierParameter(const double* tc, double t, double s0) {
    double lo = 0, hi = 1, s = std::clamp(s0, 0.0, 1.0);
    for (int iteration = 0; iteration < 100; ++iteration) {
        const double f = tc[0] + s * (tc[1] + s * (tc[2] + s * tc[3])) - t;
        if (std::abs(f) <= kBezierTimeTolerance) break;
        if (f > 0) {
            hi = s;
        } else {
            lo = s;
        }
        const double d = tc[1] + s * (2 * tc[2] + 3 * s * tc[3]);
        double next = d > 0 ? s - f / d : lo - 1;
        if (!(next > lo && next < hi)) next = 0.5 * (lo + hi);
        if (next == s || hi - lo < 1e-16) break;
        s = next;
    }
    return s;
}

// slerp(a, b; g), the spline's last step, whose arc changes with every evaluation. For arcs up
// to 60 degrees (a·b >= 1/2: the common case, the two inner slerps stay close) the weights
// sin((1 - g) phi) / sin(phi) and sin(g phi) / sin(phi) are summed from their series in
// y = cos(phi) - 1 (Eberly 2011, "A fast and accurate algorithm for computing SLERP"):
// w(t) = sum_i b_i, b_0 = t, b_i = b_(i-1) (t² - i²) / (i (2i + 1)) y. The terms shrink at
// least 4-fold from i = 1 on (|y| <= 1/2), and ten hold the weights to 3e-8 over the range (a
// numerical check against the closed form; track_test compares the spline with squad in double
// where this arc reaches ~40 degrees), with no transcendental call: 100k spline tracks a frame
// 6.7 -> 5.4 ms in playback, 12 -> 7 ms at random times (and with five terms for arcs up to
// ~29 degrees, below, and the polynomial sines of arcAt, 3.7 ms). Wider arcs go through
// SlerpArc.
constexpr float kSeriesReciprocal[10] = {1.0f / 3,  1.0f / 10,  1.0f / 21,  1.0f / 36,  1.0f / 55,
                                         1.0f / 78, 1.0f / 105, 1.0f / 136, 1.0f / 171, 1.0f / 210};

glm::quat squadBlend(const glm::quat& a, glm::quat b, float g) {
    float x = glm::dot(a, b);
    if (x < 0) {
        b = -b;
        x = -x;
    }
    if (x < 0.5f) return SlerpArc::between(a, b).at(g);
    const float y = x - 1;
    const float ta2 = (1 - g) * (1 - g), tb2 = g * g;
    float termA = 1 - g, termB = g, weightA = termA, weightB = termB;
    // Term i is at most t |y|^i prod_(j <= i) j / (2j + 1): for |y| <= 1/8 (arcs up to ~29
    // degrees, the usual case) the sixth is below 2.1e-8 and five terms suffice.
    const int terms = y >= -0.125f ? 5 : 10;
    for (int i = 1; i <= terms; ++i) {
        // y / (i (2i + 1)) as a product with the constant's reciprocal (no division a term).
        const float k = y * kSeriesReciprocal[i - 1];
        const float i2 = float(i * i);
        termA *= (ta2 - i2) * k;
        termB *= (tb2 - i2) * k;
        weightA += termA;
        weightB += termB;
    }
    return a * weightA + b * weightB;
}

// The point at u of a segment's precomputed arc, cos(u phi) a + sin(u phi) e (SlerpArc::at)
// with the sine and cosine from their Taylor polynomials instead of libm: phi <= pi/2 and
// 0 <= u <= 1 here, where the polynomials to x^13 and x^14 miss by at most (pi/2)^15 / 15!
// ~ 8e-10 and (pi/2)^16 / 16! ~ 1e-11 (alternating series: below the first omitted term),
// far under float rounding, so the sine and cosine come out rounded to float as libm's would
// (and of the exact u phi, which the float product was not). No call, no branch: the two
// fixed-arc slerps of a spline step were most of its cost.
[[gnu::always_inline]] inline glm::quat arcAt(const glm::quat& a, const glm::quat& e, float angle,
                                              float u) {
    // In double (scalar SSE costs the same as float, and the product u phi is exact), by
    // Estrin's scheme in z = x^2 (the terms paired, then combined with z^2 and z^4) rather
    // than Horner's: three levels of dependent multiplies instead of seven.
    const double x = double(u) * double(angle), z = x * x, z2 = z * z, z4 = z2 * z2;
    const double p = (-1.0 / 6 + z * (1.0 / 120)) + z2 * (-1.0 / 5040 + z * (1.0 / 362880)) +
                     z4 * (-1.0 / 39916800 + z * (1.0 / 6227020800));
    const double q = ((-0.5 + z * (1.0 / 24)) + z2 * (-1.0 / 720 + z * (1.0 / 40320))) +
                     z4 * ((-1.0 / 3628800 + z * (1.0 / 479001600)) + z2 * (-1.0 / 87178291200));
    const float s = static_cast<float>(x + (x * z) * p);
    const float c = static_cast<float>(1 + z * q);
    return a * c + e * s;
}

template <class T>
T evaluateCursor(const TrackCursor<T>& c, double t) {
    const float u = static_cast<float>((t - c.lo) * c.invDuration);
    switch (c.mode) {
        case kConstant:
            return c.coeff[0];
        case kLinear:
            if constexpr (!kIsQuat<T>) return c.coeff[0] + c.coeff[1] * u;
            break;
        case kCubic:
            if constexpr (!kIsQuat<T>)
                return c.coeff[0] + u * (c.coeff[1] + u * (c.coeff[2] + u * c.coeff[3]));
            break;
        case kBezier:
            if constexpr (!kIsQuat<T>) {
                const float s = static_cast<float>(
                    solveBezierParameter(c.timeCoeff, t, (t - c.lo) * c.invDuration));
                return c.coeff[0] + s * (c.coeff[1] + s * (c.coeff[2] + s * c.coeff[3]));
            }
            break;
        case kSlerp:
            if constexpr (kIsQuat<T>) return SlerpArc{c.coeff[0], c.coeff[1], c.angle[0]}.at(u);
            break;
        case kSquad:
            if constexpr (kIsQuat<T>) {
                const glm::quat outer = arcAt(c.coeff[0], c.coeff[1], c.angle[0], u);
                const glm::quat inner = arcAt(c.coeff[2], c.coeff[3], c.angle[1], u);
                return squadBlend(outer, inner, 2 * u * (1 - u));
            }
            break;
    }
    return c.coeff[0];
}

const char* interpolationName(Interpolation i) {
    switch (i) {
        case Interpolation::Step:
            return "step";
        case Interpolation::Linear:
            return "linear";
        case Interpolation::Bezier:
            return "bezier";
        case Interpolation::CatmullRom:
            return "catmull-rom";
        case Interpolation::Slerp:
            return "slerp";
        case Interpolation::Spline:
            return "spline";
    }
    return "unknown";
}

template <class T>
double trackStart(const Track<T>& t) {
    return t.time.empty() ? kInf : t.time.front();
}
template <class T>
double trackEnd(const Track<T>& t) {
    return t.time.empty() ? -kInf : t.time.back();
}

}  // namespace

QuatTrack makeQuatTrack(Interpolation interpolation, Extrapolation extrapolation) {
    QuatTrack track;
    track.interpolation = interpolation;
    track.extrapolation = extrapolation;
    return track;
}

template <class T>
void prepare(Track<T>& track) {
    track.control.clear();
    track.controlAngle.clear();
    const Interpolation interpolation = effectiveInterpolation(track);
    const size_t n = track.size();
    if (n < 2 || track.value.size() != n) return;
    if constexpr (kIsQuat<T>) {
        if (interpolation == Interpolation::Step) return;
        // The arcs of every segment, as setSegment would compute them.
        const bool spline = interpolation == Interpolation::Spline;
        std::vector<glm::quat> inner;
        if (spline) squadInnerPoints(track, inner);
        const size_t stride = spline ? 3 : 1;
        std::vector<glm::quat> arcs(stride * n, glm::quat(0, 0, 0, 0));
        std::vector<float> angles(2 * n, 0.0f);
        for (size_t i = 0; i + 1 < n; ++i) {
            TrackCursor<glm::quat> c;
            const glm::quat none(1, 0, 0, 0);
            setQuatArcs(c, track.value[i], track.value[i + 1], spline, spline ? inner[2 * i] : none,
                        spline ? inner[2 * i + 3] : none);
            arcs[stride * i] = c.coeff[1];
            angles[2 * i] = c.angle[0];
            if (spline) {
                arcs[stride * i + 1] = c.coeff[2];
                arcs[stride * i + 2] = c.coeff[3];
                angles[2 * i + 1] = c.angle[1];
            }
        }
        track.control = std::move(arcs);
        track.controlAngle = std::move(angles);
    } else {
        if (interpolation == Interpolation::CatmullRom) prepareCatmullRom(track);
    }
}

template <class T>
double localTime(const Track<T>& track, double t) {
    if (track.extrapolation != Extrapolation::Loop || track.size() < 2) return t;
    const double t0 = track.time.front();
    const double period = track.time.back() - t0;
    if (!(period > 0)) return t;
    return wrapTime(t, t0, period);
}

template <class T>
T evaluate(const Track<T>& track, double t) {
    TrackCursor<T> cursor;
    return evaluate(track, cursor, t);
}

template <class T>
T evaluate(const Track<T>& track, TrackCursor<T>& cursor, double t) {
    // The loop the cursor kept (the same arithmetic as localTime), so that staying in the
    // interval touches nothing but the cursor.
    double local = cursor.loopPeriod > 0 ? wrapTime(t, cursor.loopStart, cursor.loopPeriod) : t;
    if (!(local >= cursor.lo && local < cursor.hi)) {
        local = localTime(track, t);
        locate(track, cursor, local);
        const bool loops = track.extrapolation == Extrapolation::Loop && track.size() >= 2 &&
                           track.time.back() - track.time.front() > 0;
        cursor.loopStart = loops ? track.time.front() : 0;
        cursor.loopPeriod = loops ? track.time.back() - track.time.front() : 0;
    }
    return evaluateCursor(cursor, local);
}

template <class T>
std::vector<lsys::Diagnostic> validate(const Track<T>& track, std::string_view name) {
    std::vector<lsys::Diagnostic> errors;
    const size_t n = track.size();
    if (n == 0) {
        errors.push_back(trackError(name, "the track has no keys"));
        return errors;
    }
    if (track.value.size() != n) {
        errors.push_back(
            trackError(name, fmt::format("{} key times but {} values", n, track.value.size())));
        return errors;
    }
    for (size_t i = 0; i < n; ++i) {
        if (!std::isfinite(track.time[i])) {
            errors.push_back(trackError(name, fmt::format("key {}: time is not finite", i)));
        } else if (i > 0 && std::isfinite(track.time[i - 1]) &&
                   !(track.time[i] > track.time[i - 1])) {
            errors.push_back(
                trackError(name, fmt::format("key {}: time {} is not after key {}'s time {}", i,
                                             track.time[i], i - 1, track.time[i - 1])));
        }
        if (!finite(track.value[i])) {
            errors.push_back(trackError(name, fmt::format("key {}: value is not finite", i)));
        } else if constexpr (kIsQuat<T>) {
            const float length = glm::length(track.value[i]);
            if (std::abs(length - 1) > 1e-3f)
                errors.push_back(
                    trackError(name, fmt::format("key {}: the orientation is not a unit quaternion "
                                                 "(length {})",
                                                 i, length)));
        }
    }
    const Interpolation interpolation = track.interpolation;
    const bool quatOnly =
        interpolation == Interpolation::Slerp || interpolation == Interpolation::Spline;
    if (kIsQuat<T> ? !quatOnly && interpolation != Interpolation::Step : quatOnly) {
        errors.push_back(
            trackError(name, fmt::format("{} interpolation does not apply to {} tracks",
                                         interpolationName(interpolation),
                                         kIsQuat<T> ? "orientation" : "scalar and vector")));
    }
    if (!kIsQuat<T> && interpolation == Interpolation::Bezier) {
        if (track.in.size() != n || track.out.size() != n) {
            errors.push_back(trackError(
                name, fmt::format("bezier interpolation needs an in and an out handle per key "
                                  "({} keys, {} in, {} out)",
                                  n, track.in.size(), track.out.size())));
        } else {
            for (size_t i = 0; i + 1 < n; ++i) {
                const double t0 = track.time[i], t1 = track.time[i + 1];
                const double ho = track.out[i].time, hi = track.in[i + 1].time;
                if (!(ho >= t0 && ho <= t1))
                    errors.push_back(trackError(
                        name, fmt::format("key {}: out handle time {} is outside [{}, {}]", i, ho,
                                          t0, t1)));
                if (!(hi >= t0 && hi <= t1))
                    errors.push_back(trackError(
                        name, fmt::format("key {}: in handle time {} is outside [{}, {}]", i + 1,
                                          hi, t0, t1)));
                if (!finite(track.out[i].value) || !finite(track.in[i + 1].value))
                    errors.push_back(trackError(
                        name, fmt::format("segment {}: a handle value is not finite", i)));
            }
        }
    }
    return errors;
}

#define SYLVA_TRACK_INSTANTIATE(T)                                    \
    template void prepare<T>(Track<T>&);                              \
    template double localTime<T>(const Track<T>&, double);            \
    template T evaluate<T>(const Track<T>&, double);                  \
    template T evaluate<T>(const Track<T>&, TrackCursor<T>&, double); \
    template std::vector<lsys::Diagnostic> validate<T>(const Track<T>&, std::string_view);

SYLVA_TRACK_INSTANTIATE(float)
SYLVA_TRACK_INSTANTIATE(glm::vec3)
SYLVA_TRACK_INSTANTIATE(glm::quat)
#undef SYLVA_TRACK_INSTANTIATE

void Clip::addRotation(uint32_t bone, QuatTrack track) {
    prepare(track);
    rotation.push_back(std::move(track));
    rotationBone.push_back(bone);
}

void Clip::addTranslation(uint32_t bone, Vec3Track track) {
    prepare(track);
    translation.push_back(std::move(track));
    translationBone.push_back(bone);
}

void Clip::addScale(uint32_t bone, ScalarTrack track) {
    prepare(track);
    scale.push_back(std::move(track));
    scaleBone.push_back(bone);
}

double Clip::startTime() const {
    double t = kInf;
    for (const QuatTrack& track : rotation) t = std::min(t, trackStart(track));
    for (const Vec3Track& track : translation) t = std::min(t, trackStart(track));
    for (const ScalarTrack& track : scale) t = std::min(t, trackStart(track));
    return t == kInf ? 0 : t;
}

double Clip::endTime() const {
    double t = -kInf;
    for (const QuatTrack& track : rotation) t = std::max(t, trackEnd(track));
    for (const Vec3Track& track : translation) t = std::max(t, trackEnd(track));
    for (const ScalarTrack& track : scale) t = std::max(t, trackEnd(track));
    return t == -kInf ? 0 : t;
}

void evaluate(const Clip& clip, double t, Pose& pose) {
    const size_t bones = pose.size();
    const size_t nr = std::min(clip.rotation.size(), clip.rotationBone.size());
    for (size_t k = 0; k < nr; ++k)
        if (clip.rotationBone[k] < bones)
            pose.rotation[clip.rotationBone[k]] = evaluate(clip.rotation[k], t);
    const size_t nt = std::min(clip.translation.size(), clip.translationBone.size());
    for (size_t k = 0; k < nt; ++k)
        if (clip.translationBone[k] < bones)
            pose.translation[clip.translationBone[k]] = evaluate(clip.translation[k], t);
    const size_t ns = std::min(clip.scale.size(), clip.scaleBone.size());
    for (size_t k = 0; k < ns; ++k)
        if (clip.scaleBone[k] < bones && clip.scaleBone[k] < pose.scale.size())
            pose.scale[clip.scaleBone[k]] = evaluate(clip.scale[k], t);
}

namespace {

template <class T>
void validateChannel(const std::vector<Track<T>>& tracks, const std::vector<uint32_t>& bones,
                     const char* channel, size_t boneCount, std::vector<lsys::Diagnostic>& errors) {
    if (tracks.size() != bones.size()) {
        errors.push_back(trackError(
            channel, fmt::format("{} tracks but {} bones", tracks.size(), bones.size())));
    }
    std::vector<uint8_t> driven(boneCount, 0);
    for (size_t k = 0; k < std::min(tracks.size(), bones.size()); ++k) {
        const std::string name = fmt::format("{} of bone {}", channel, bones[k]);
        if (bones[k] >= boneCount) {
            errors.push_back(
                trackError(name, fmt::format("no such bone (the rig has {} bones)", boneCount)));
        } else if (driven[bones[k]]++) {
            errors.push_back(trackError(name, "the bone has two tracks on this channel"));
        }
        for (lsys::Diagnostic& d : validate(tracks[k], name)) errors.push_back(std::move(d));
    }
}

}  // namespace

std::vector<lsys::Diagnostic> validate(const Clip& clip, size_t boneCount) {
    std::vector<lsys::Diagnostic> errors;
    validateChannel(clip.rotation, clip.rotationBone, "rotation", boneCount, errors);
    validateChannel(clip.translation, clip.translationBone, "translation", boneCount, errors);
    validateChannel(clip.scale, clip.scaleBone, "scale", boneCount, errors);
    return errors;
}

ClipPlayer::ClipPlayer(const Clip& clip)
    : clip_(&clip),
      rotation_(clip.rotation.size()),
      translation_(clip.translation.size()),
      scale_(clip.scale.size()) {}

void ClipPlayer::reset() {
    for (auto& c : rotation_) c.reset();
    for (auto& c : translation_) c.reset();
    for (auto& c : scale_) c.reset();
}

void ClipPlayer::evaluate(double t, Pose& pose) {
    const Clip& clip = *clip_;
    const size_t bones = pose.size();
    const size_t nr = std::min({clip.rotation.size(), clip.rotationBone.size(), rotation_.size()});
    for (size_t k = 0; k < nr; ++k)
        if (clip.rotationBone[k] < bones)
            pose.rotation[clip.rotationBone[k]] =
                animate::evaluate(clip.rotation[k], rotation_[k], t);
    const size_t nt =
        std::min({clip.translation.size(), clip.translationBone.size(), translation_.size()});
    for (size_t k = 0; k < nt; ++k)
        if (clip.translationBone[k] < bones)
            pose.translation[clip.translationBone[k]] =
                animate::evaluate(clip.translation[k], translation_[k], t);
    const size_t ns = std::min({clip.scale.size(), clip.scaleBone.size(), scale_.size()});
    for (size_t k = 0; k < ns; ++k)
        if (clip.scaleBone[k] < bones && clip.scaleBone[k] < pose.scale.size())
            pose.scale[clip.scaleBone[k]] = animate::evaluate(clip.scale[k], scale_[k], t);
}

}  // namespace sylva::animate
