// Keyframe tracks and clips (animate/track.h), against values derived by hand or from the
// textbook formulas written out here:
//  - step and linear: exact values at and between keys (1e-6), clamp and loop outside;
//  - Catmull-Rom: passes through the keys, its slope at a key is (p_i+1 - p_i-1) /
//    (t_i+1 - t_i-1) (second-order finite differences, 1e-3), and for equal spacing it equals
//    the matrix form 0.5 [2P1 + (P2 - P0) u + (2P0 - 5P1 + 4P2 - P3) u² + (3P1 - P0 - 3P2 +
//    P3) u³] (1e-5);
//  - Bezier: the curve parameter solved from t puts the time polynomial on t to 1e-6 (checked
//    through a value curve V(s) = s, so the value is the parameter);
//  - slerp tracks: unit length and equal angles for equal time steps (1e-6), the shorter arc;
//  - the spherical spline (squad, non-uniform times): passes through its keys (1e-6 rad) and its
//    angular velocity is continuous across keys and across a loop's seam: one-sided
//    second-order differences with h = 1e-3 s agree to 1e-3 rad/s, for speeds of 1-5 rad/s
//    (measured: at most 5e-4, the differences' O(h²) error; Shoemake's uniform-parameter
//    squad misses by 0.01-0.7 rad/s on the same keys); and it equals the squad formula
//    evaluated independently in double (1e-6 rad);
//  - the coherent cursor equals the binary search bit for bit on monotone, random and
//    backward time sequences, for every interpolation and both extrapolations;
//  - bad tracks and clips give diagnostics and evaluate without crashing;
//  - a clip writes its channels into a Pose, and ClipPlayer equals evaluate(clip, t) per frame.
// Random keys use fixed seeds.

#include "animate/track.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <glm/geometric.hpp>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "animate/rotation.h"

namespace sylva::animate {
namespace {

ScalarTrack scalarTrack(Interpolation interpolation, std::vector<std::pair<double, float>> keys,
                        Extrapolation extrapolation = Extrapolation::Clamp) {
    ScalarTrack track;
    track.interpolation = interpolation;
    track.extrapolation = extrapolation;
    for (auto [t, v] : keys) track.add(t, v);
    prepare(track);
    return track;
}

glm::quat randomQuat(std::mt19937_64& rng) {
    std::normal_distribution<float> g;
    return glm::normalize(glm::quat(g(rng), g(rng), g(rng), g(rng)));
}

// Keys a moderate turn apart (up to ~1.4 rad), at non-uniform times from `t0`.
QuatTrack randomQuatTrack(std::mt19937_64& rng, Interpolation interpolation, size_t keys,
                          Extrapolation extrapolation = Extrapolation::Clamp) {
    QuatTrack track = makeQuatTrack(interpolation, extrapolation);
    std::uniform_real_distribution<double> dt(0.3, 1.7);
    std::normal_distribution<float> g;
    glm::quat q = randomQuat(rng);
    double t = -0.5;
    for (size_t k = 0; k < keys; ++k) {
        track.add(t, q);
        t += dt(rng);
        const glm::vec3 axis = glm::normalize(glm::vec3(g(rng), g(rng), g(rng)));
        q = glm::normalize(glm::angleAxis(0.4f + 1.0f * float(k % 3) / 3, axis) * q);
    }
    if (extrapolation == Extrapolation::Loop) track.value.back() = track.value.front();
    prepare(track);
    return track;
}

// Body-frame rotation vector (radians) taking a to b.
glm::dvec3 rotationVector(const glm::quat& a, const glm::quat& b) {
    return 2.0 * quatLog(glm::conjugate(glm::dquat(a)) * glm::dquat(b));
}

// One-sided second-order estimates of the angular velocity at time t (rad/s, in the body frame
// at t): f'(0) = (4 f(h) - f(2h)) / (2h) with f(0) = 0, from the left (h < 0) or the right.
glm::dvec3 angularVelocity(const QuatTrack& track, double t, double h) {
    const glm::quat q = evaluate(track, t);
    const glm::dvec3 f1 = rotationVector(q, evaluate(track, t + h));
    const glm::dvec3 f2 = rotationVector(q, evaluate(track, t + 2 * h));
    return (4.0 * f1 - f2) / (2 * h);
}

TEST(TrackStepLinear, ExactValues) {
    const std::vector<std::pair<double, float>> keys = {{0, 1}, {1, 3}, {3, -1}};
    const ScalarTrack linear = scalarTrack(Interpolation::Linear, keys);
    EXPECT_NEAR(evaluate(linear, 0.0), 1, 1e-6);
    EXPECT_NEAR(evaluate(linear, 0.5), 2, 1e-6);  // halfway from 1 to 3
    EXPECT_NEAR(evaluate(linear, 1.0), 3, 1e-6);
    EXPECT_NEAR(evaluate(linear, 2.0), 1, 1e-6);  // halfway from 3 to -1
    EXPECT_NEAR(evaluate(linear, 2.5), 0, 1e-6);  // three quarters
    EXPECT_NEAR(evaluate(linear, -4.0), 1, 0);    // clamped before
    EXPECT_NEAR(evaluate(linear, 3.0), -1, 0);
    EXPECT_NEAR(evaluate(linear, 9.0), -1, 0);  // clamped after
    const ScalarTrack step = scalarTrack(Interpolation::Step, keys);
    EXPECT_EQ(evaluate(step, 0.0), 1);
    EXPECT_EQ(evaluate(step, 0.999), 1);
    EXPECT_EQ(evaluate(step, 1.0), 3);
    EXPECT_EQ(evaluate(step, 2.9), 3);
    EXPECT_EQ(evaluate(step, 3.0), -1);
    EXPECT_EQ(evaluate(step, -1.0), 1);

    Vec3Track v;
    v.add(1, {0, 0, 0});
    v.add(2, {2, -4, 8});
    const glm::vec3 mid = evaluate(v, 1.25);
    EXPECT_NEAR(mid.x, 0.5, 1e-6);
    EXPECT_NEAR(mid.y, -1, 1e-6);
    EXPECT_NEAR(mid.z, 2, 1e-6);
}

TEST(TrackStepLinear, LoopWrapsWithThePeriod) {
    // Keys at 1, 2, 3: period 2. t = 4.5 is 2.5; t = 0.5 is 2.5; t = -1.25 is 2.75.
    const ScalarTrack loop =
        scalarTrack(Interpolation::Linear, {{1, 0}, {2, 10}, {3, 0}}, Extrapolation::Loop);
    EXPECT_NEAR(evaluate(loop, 1.5), 5, 1e-6);
    EXPECT_NEAR(evaluate(loop, 4.5), 5, 1e-6);
    EXPECT_NEAR(evaluate(loop, 0.5), 5, 1e-6);
    EXPECT_NEAR(evaluate(loop, -1.25), 2.5, 1e-6);
    EXPECT_NEAR(evaluate(loop, 2.0 + 2 * 1000), 10, 1e-6);
    EXPECT_NEAR(evaluate(loop, 3.0), 0, 1e-6);  // the end is the next period's start
    EXPECT_NEAR(localTime(loop, 5.0), 1, 1e-12);
    EXPECT_NEAR(localTime(loop, 0.0), 2, 1e-12);
}

TEST(TrackCatmullRom, PassesThroughKeysWithTheTextbookTangent) {
    const std::vector<std::pair<double, float>> keys = {
        {0, 0}, {0.7, 2}, {1.2, 1.5}, {2.5, -1}, {3, 0.5}};
    const ScalarTrack track = scalarTrack(Interpolation::CatmullRom, keys);
    for (auto [t, v] : keys) EXPECT_NEAR(evaluate(track, t), v, 1e-6);
    const double h = 1e-3;
    for (size_t i = 1; i + 1 < keys.size(); ++i) {
        const double t = keys[i].first;
        const double expected =
            (keys[i + 1].second - keys[i - 1].second) / (keys[i + 1].first - keys[i - 1].first);
        const double f0 = evaluate(track, t);
        const double right =
            (-3 * f0 + 4 * evaluate(track, t + h) - evaluate(track, t + 2 * h)) / (2 * h);
        const double left =
            (3 * f0 - 4 * evaluate(track, t - h) + evaluate(track, t - 2 * h)) / (2 * h);
        EXPECT_NEAR(right, expected, 1e-3) << "key " << i;
        EXPECT_NEAR(left, expected, 1e-3) << "key " << i;
    }
}

TEST(TrackCatmullRom, UniformSpacingEqualsTheMatrixForm) {
    const float p[5] = {0.5f, 2, -1, 3, 0};
    ScalarTrack track;
    track.interpolation = Interpolation::CatmullRom;
    for (int k = 0; k < 5; ++k) track.add(k, p[k]);
    prepare(track);
    for (int seg = 1; seg <= 2; ++seg) {
        const float p0 = p[seg - 1], p1 = p[seg], p2 = p[seg + 1], p3 = p[seg + 2];
        for (double u : {0.1, 0.3, 0.5, 0.8}) {
            const double expected =
                0.5 * (2 * p1 + (p2 - p0) * u + (2 * p0 - 5 * p1 + 4 * p2 - p3) * u * u +
                       (3 * p1 - p0 - 3 * p2 + p3) * u * u * u);
            EXPECT_NEAR(evaluate(track, seg + u), expected, 1e-5);
        }
    }
    // Vectors interpolate per component.
    Vec3Track v;
    v.interpolation = Interpolation::CatmullRom;
    for (int k = 0; k < 5; ++k) v.add(k, glm::vec3(p[k], -p[k], 2 * p[k]));
    prepare(v);
    const glm::vec3 at = evaluate(v, 1.3);
    const float s = evaluate(track, 1.3);
    EXPECT_NEAR(at.x, s, 1e-5);
    EXPECT_NEAR(at.y, -s, 1e-5);
    EXPECT_NEAR(at.z, 2 * s, 1e-5);
}

double bezier(double p0, double p1, double p2, double p3, double s) {
    const double r = 1 - s;
    return r * r * r * p0 + 3 * r * r * s * p1 + 3 * r * s * s * p2 + s * s * s * p3;
}

TEST(TrackBezier, SolvesTheCurveParameterToTheTime) {
    // Value handles at 1/3 and 2/3 make V(s) = s, so the value returned is the parameter the
    // solver found; the time handles bend T(s) far from linear, in each segment differently
    // (the last with both handles at the far ends, where T' vanishes at s = 1/2).
    ScalarTrack track;
    track.interpolation = Interpolation::Bezier;
    const double times[4] = {0, 1, 3, 3.5};
    const double outTime[3] = {0.9, 1.1, 3.5};
    const double inTime[3] = {0.95, 2.9, 3.0};
    for (int k = 0; k < 4; ++k) track.add(times[k], float(k));
    track.in.resize(4);
    track.out.resize(4);
    for (int k = 0; k < 3; ++k) {
        track.out[k] = {outTime[k], k + 1.0f / 3};
        track.in[k + 1] = {inTime[k], k + 2.0f / 3};
    }
    prepare(track);
    ASSERT_TRUE(validate(track, "bezier").empty());
    for (int k = 0; k < 3; ++k) {
        for (int j = 0; j <= 200; ++j) {
            const double t = times[k] + (times[k + 1] - times[k]) * j / 200.0;
            const double s = evaluate(track, t) - k;  // the parameter
            if (j < 200) {
                EXPECT_GE(s, -1e-6);
                EXPECT_LE(s, 1 + 1e-6);
            }
            // Float values hold s to ~1e-7, and T' is at most 3 (times[k+1] - times[k]).
            const double slope = 3 * (times[k + 1] - times[k]);
            EXPECT_NEAR(bezier(times[k], outTime[k], inTime[k], times[k + 1], s), t,
                        1e-6 + slope * 2e-7)
                << "segment " << k << " t " << t;
        }
    }
    // Handles on the thirds in time too: the time is linear in s, so the value is linear in t.
    ScalarTrack thirds;
    thirds.interpolation = Interpolation::Bezier;
    thirds.add(0, 0);
    thirds.add(3, 6);
    thirds.in = {{0, 0}, {2, 4}};
    thirds.out = {{1, 2}, {3, 6}};
    EXPECT_NEAR(evaluate(thirds, 1.2), 2.4, 1e-6);
}

TEST(TrackSlerp, UnitLengthEqualAnglesShorterArc) {
    QuatTrack track = makeQuatTrack();
    const glm::quat a = glm::angleAxis(0.2f, glm::normalize(glm::vec3(1, 2, 0)));
    const glm::quat b = glm::angleAxis(2.5f, glm::normalize(glm::vec3(-1, 0, 3)));
    track.add(1, a);
    track.add(3, -b);  // the antipode: the same rotation, the track must still go the short way
    prepare(track);
    const double total = angleBetween(glm::dquat(a), glm::dquat(b));
    constexpr int kSteps = 20;
    glm::quat prev = evaluate(track, 1.0);
    for (int k = 1; k <= kSteps; ++k) {
        const glm::quat q = evaluate(track, 1.0 + 2.0 * k / kSteps);
        EXPECT_NEAR(glm::length(q), 1, 1e-6);
        EXPECT_NEAR(angleBetween(glm::dquat(prev), glm::dquat(q)), total / kSteps, 1e-6);
        prev = q;
    }
    EXPECT_LT(angleBetween(glm::dquat(prev), glm::dquat(b)), 1e-6);
    // Clamped outside.
    EXPECT_LT(angleBetween(glm::dquat(evaluate(track, -2.0)), glm::dquat(a)), 1e-7);
}

TEST(TrackSpline, PassesThroughKeysWithContinuousAngularVelocity) {
    std::mt19937_64 rng(81);
    for (int trial = 0; trial < 5; ++trial) {
        const QuatTrack track = randomQuatTrack(rng, Interpolation::Spline, 7);
        for (size_t i = 0; i < track.size(); ++i)
            EXPECT_LT(angleBetween(glm::dquat(evaluate(track, track.time[i])),
                                   glm::dquat(track.value[i])),
                      1e-6);
        for (size_t i = 1; i + 1 < track.size(); ++i) {
            const double t = track.time[i];
            const glm::dvec3 left = angularVelocity(track, t, -1e-3);
            const glm::dvec3 right = angularVelocity(track, t, 1e-3);
            EXPECT_LT(glm::length(left - right), 1e-3) << "trial " << trial << " key " << i;
            // And it is the Catmull-Rom tangent on the sphere, (L+ - L-) / (t_i+1 - t_i-1)
            // with L the rotation vectors to the neighbouring keys.
            const glm::dvec3 lPlus = rotationVector(track.value[i], track.value[i + 1]);
            const glm::dvec3 lMinus = rotationVector(track.value[i], track.value[i - 1]);
            const glm::dvec3 expected = (lPlus - lMinus) / (track.time[i + 1] - track.time[i - 1]);
            EXPECT_LT(glm::length(right - expected), 1e-3) << "trial " << trial << " key " << i;
        }
    }
}

// The spline of `track` against the squad formula evaluated here in double; returns the
// largest angle between the two (radians) over five points of every inner segment.
double squadFormulaError(const QuatTrack& track) {
    std::vector<glm::dquat> q;
    for (const glm::quat& v : track.value) q.push_back(glm::normalize(glm::dquat(v)));
    const std::vector<double>& t = track.time;
    const auto logTo = [&](size_t i, size_t j) { return quatLog(glm::conjugate(q[i]) * q[j]); };
    const auto tangent = [&](size_t i) {
        return (logTo(i, i + 1) - logTo(i, i - 1)) / (t[i + 1] - t[i - 1]);
    };
    double worst = 0;
    for (size_t i = 1; i + 2 < track.size(); ++i) {
        const glm::dvec3 wi = tangent(i), wj = tangent(i + 1);
        const glm::dquat a = q[i] * quatExp(((t[i + 1] - t[i]) * wi - logTo(i, i + 1)) * 0.5);
        const glm::dquat b = q[i + 1] * quatExp(-((t[i + 1] - t[i]) * wj + logTo(i + 1, i)) * 0.5);
        for (double u : {0.1, 0.25, 0.5, 0.7, 0.95}) {
            const glm::dquat expected = slerpShortest(slerpShortest(q[i], q[i + 1], u),
                                                      slerpShortest(a, b, u), 2 * u * (1 - u));
            const glm::quat got = evaluate(track, t[i] + u * (t[i + 1] - t[i]));
            worst = std::max(worst, angleBetween(glm::dquat(got), expected));
            EXPECT_NEAR(glm::length(got), 1, 1e-6);
        }
    }
    return worst;
}

TEST(TrackSpline, EqualsTheSquadFormula) {
    // S(u) = slerp(slerp(q_i, q_i+1; u), slerp(a_i, b_i+1; u); 2u(1 - u)) with, for key i,
    // w_i = (L+ - L-) / (t_i+1 - t_i-1), a_i = q_i exp((h_i w_i - L+) / 2),
    // b_i = q_i exp(-(h_i-1 w_i + L-) / 2), L+- the quaternion logs to the neighbours, evaluated
    // in double with the double slerp (not the float arcs and the series the track uses):
    // 1e-6 rad. On random keys, and on keys that turn back and forth by 2.8 rad, where the last
    // slerp's arc reaches ~40 degrees.
    std::mt19937_64 rng(87);
    EXPECT_LT(squadFormulaError(randomQuatTrack(rng, Interpolation::Spline, 5)), 1e-6);
    QuatTrack zigzag = makeQuatTrack(Interpolation::Spline);
    const glm::vec3 x(1, 0, 0), y(0, 1, 0);
    zigzag.add(0, glm::quat(1, 0, 0, 0));
    zigzag.add(0.5, glm::angleAxis(2.8f, x));
    zigzag.add(1.7, glm::angleAxis(0.3f, y));
    zigzag.add(2.0, glm::angleAxis(2.8f, glm::normalize(x + y)));
    zigzag.add(3.1, glm::angleAxis(-0.2f, x));
    zigzag.add(3.5, glm::angleAxis(2.5f, y));
    prepare(zigzag);
    EXPECT_LT(squadFormulaError(zigzag), 1e-6);
}

TEST(TrackSpline, UnpreparedEqualsPrepared) {
    std::mt19937_64 rng(82);
    for (Extrapolation e : {Extrapolation::Clamp, Extrapolation::Loop}) {
        const QuatTrack prepared = randomQuatTrack(rng, Interpolation::Spline, 6, e);
        QuatTrack raw = prepared;
        raw.control.clear();
        for (double t = -1; t < 8; t += 0.037)
            EXPECT_LT(angleBetween(glm::dquat(evaluate(prepared, t)), glm::dquat(evaluate(raw, t))),
                      1e-6);
    }
    ScalarTrack s = scalarTrack(Interpolation::CatmullRom, {{0, 1}, {1, 3}, {2.5, 0}, {3, 2}});
    ScalarTrack raw = s;
    raw.control.clear();
    for (double t = -0.5; t < 3.5; t += 0.01) EXPECT_NEAR(evaluate(s, t), evaluate(raw, t), 1e-5);
}

TEST(TrackSpline, LoopIsSmoothAcrossTheSeam) {
    std::mt19937_64 rng(83);
    const QuatTrack track = randomQuatTrack(rng, Interpolation::Spline, 6, Extrapolation::Loop);
    const double start = track.time.front(), period = track.time.back() - start;
    // The seam at start + period: the same rotation from both sides, and the same velocity.
    EXPECT_LT(angleBetween(glm::dquat(evaluate(track, start + period - 1e-9)),
                           glm::dquat(evaluate(track, start + period))),
              1e-6);
    const glm::dvec3 left = angularVelocity(track, start + period, -1e-3);
    const glm::dvec3 right = angularVelocity(track, start + period, 1e-3);
    EXPECT_LT(glm::length(left - right), 1e-3);
}

template <class T>
bool sameBits(const T& a, const T& b) {
    return std::memcmp(&a, &b, sizeof(T)) == 0;
}

template <class T>
void expectCursorEqualsSearch(const Track<T>& track, const std::vector<double>& times,
                              const std::string& what) {
    TrackCursor<T> cursor;
    int mismatches = 0;
    for (double t : times) {
        const T coherent = evaluate(track, cursor, t);
        const T searched = evaluate(track, t);
        if (!sameBits(coherent, searched)) ++mismatches;
    }
    EXPECT_EQ(mismatches, 0) << what;
}

TEST(TrackCursor, EqualsBinarySearchOnEverySequence) {
    std::mt19937_64 rng(84);
    std::vector<std::vector<double>> sequences;
    // Monotone, small steps through every key (and exactly on the key times).
    std::vector<double> monotone;
    for (double t = -2; t < 14; t += 1.0 / 60) monotone.push_back(t);
    sequences.push_back(monotone);
    std::vector<double> onKeys;
    for (int k = 0; k < 40; ++k) onKeys.push_back(-0.5 + 0.25 * k);
    sequences.push_back(onKeys);
    // Random times, inside and outside the keys.
    std::uniform_real_distribution<double> anywhere(-3, 15);
    std::vector<double> random;
    for (int k = 0; k < 2000; ++k) random.push_back(anywhere(rng));
    sequences.push_back(random);
    // Forward playback with backward jumps (scrubbing).
    std::vector<double> scrub;
    double t = -1;
    for (int k = 0; k < 2000; ++k) {
        t += k % 97 == 0 ? -4.0 : 0.013;
        scrub.push_back(t);
    }
    sequences.push_back(scrub);

    for (Extrapolation e : {Extrapolation::Clamp, Extrapolation::Loop}) {
        for (Interpolation i : {Interpolation::Slerp, Interpolation::Spline, Interpolation::Step}) {
            const QuatTrack track = randomQuatTrack(rng, i, 9, e);
            for (const auto& seq : sequences) expectCursorEqualsSearch(track, seq, "quat");
        }
        for (Interpolation i : {Interpolation::Step, Interpolation::Linear,
                                Interpolation::CatmullRom, Interpolation::Bezier}) {
            Vec3Track track;
            track.interpolation = i;
            track.extrapolation = e;
            std::uniform_real_distribution<float> value(-2, 2);
            double time = -0.5;
            for (int k = 0; k < 9; ++k) {
                track.add(time, {value(rng), value(rng), value(rng)});
                time += 0.3 + 0.2 * (k % 4);
            }
            track.in.resize(9);
            track.out.resize(9);
            for (int k = 0; k < 9; ++k) {
                const double before = k > 0 ? track.time[k - 1] : track.time[k];
                const double after = k < 8 ? track.time[k + 1] : track.time[k];
                track.in[k] = {track.time[k] - 0.4 * (track.time[k] - before),
                               track.value[k] + glm::vec3(0.3f)};
                track.out[k] = {track.time[k] + 0.7 * (after - track.time[k]),
                                track.value[k] - glm::vec3(0.2f)};
            }
            prepare(track);
            ASSERT_TRUE(validate(track, "vec3").empty());
            for (const auto& seq : sequences) expectCursorEqualsSearch(track, seq, "vec3");
        }
    }
}

TEST(TrackCursor, EmptyAndSingleKeyTracks) {
    ScalarTrack empty;
    TrackCursor<float> c;
    EXPECT_EQ(evaluate(empty, 1.0), 0);
    EXPECT_EQ(evaluate(empty, c, 1.0), 0);
    QuatTrack none = makeQuatTrack();
    EXPECT_EQ(evaluate(none, 0.0), glm::quat(1, 0, 0, 0));
    ScalarTrack one = scalarTrack(Interpolation::CatmullRom, {{2, 7}}, Extrapolation::Loop);
    EXPECT_EQ(evaluate(one, -5.0), 7);
    EXPECT_EQ(evaluate(one, 50.0), 7);
}

TEST(TrackValidate, GoodTracksHaveNoErrors) {
    std::mt19937_64 rng(85);
    EXPECT_TRUE(validate(randomQuatTrack(rng, Interpolation::Spline, 5), "r").empty());
    EXPECT_TRUE(validate(scalarTrack(Interpolation::Linear, {{0, 1}, {1, 2}}), "s").empty());
    // A default orientation track is a slerp track.
    QuatTrack plain;
    plain.add(0, glm::quat(1, 0, 0, 0));
    plain.add(1, glm::angleAxis(1.0f, glm::vec3(0, 1, 0)));
    EXPECT_EQ(plain.interpolation, Interpolation::Slerp);
    EXPECT_TRUE(validate(plain, "q").empty());
    EXPECT_EQ(ScalarTrack{}.interpolation, Interpolation::Linear);
}

TEST(TrackValidate, BadTracksGiveErrorsAndEvaluateSafely) {
    const double nan = std::numeric_limits<double>::quiet_NaN();
    const auto expectError = [](const auto& track, const std::string& fragment) {
        const auto errors = validate(track, "bone 3 rotation");
        ASSERT_FALSE(errors.empty()) << fragment;
        bool found = false;
        for (const auto& d : errors) {
            found = found || d.message.find(fragment) != std::string::npos;
            EXPECT_EQ(d.message.rfind("bone 3 rotation: ", 0), 0u) << d.message;
            EXPECT_TRUE(d.file.empty());
        }
        EXPECT_TRUE(found) << fragment << " not in " << errors[0].message;
        // Evaluating never crashes, whatever the time.
        for (double t : {-1.0, 0.0, 0.5, 1.0, 2.5, 1e300, -1e300}) (void)evaluate(track, t);
        (void)evaluate(track, std::numeric_limits<double>::quiet_NaN());
        (void)evaluate(track, std::numeric_limits<double>::infinity());
    };
    expectError(ScalarTrack{}, "no keys");
    expectError(scalarTrack(Interpolation::Linear, {{0, 1}, {2, 2}, {1, 3}}), "key 2: time 1");
    expectError(scalarTrack(Interpolation::Linear, {{0, 1}, {0, 2}}), "not after");
    expectError(scalarTrack(Interpolation::Linear, {{0, 1}, {nan, 2}}), "not finite");
    expectError(scalarTrack(Interpolation::CatmullRom, {{0, 1}, {1, float(nan)}, {2, 0}}),
                "value is not finite");
    QuatTrack notUnit = makeQuatTrack();
    notUnit.add(0, glm::quat(1, 0, 0, 0));
    notUnit.add(1, glm::quat(2, 0, 0, 0));
    expectError(notUnit, "not a unit quaternion");
    QuatTrack zero = makeQuatTrack(Interpolation::Spline);
    zero.add(0, glm::quat(0, 0, 0, 0));
    zero.add(1, glm::quat(1, 0, 0, 0));
    zero.add(2, glm::quat(0, 1, 0, 0));
    prepare(zero);
    expectError(zero, "not a unit quaternion");
    QuatTrack bezierQuat = makeQuatTrack(Interpolation::Bezier);
    bezierQuat.add(0, glm::quat(1, 0, 0, 0));
    expectError(bezierQuat, "bezier interpolation does not apply to orientation");
    expectError(scalarTrack(Interpolation::Slerp, {{0, 1}}), "slerp interpolation does not apply");
    expectError(scalarTrack(Interpolation::Bezier, {{0, 1}, {1, 2}}), "needs an in and an out");
    ScalarTrack outside = scalarTrack(Interpolation::Bezier, {{0, 1}, {1, 2}});
    outside.in = {{0, 1}, {-0.5, 2}};
    outside.out = {{0.5, 1}, {1, 2}};
    expectError(outside, "in handle time -0.5 is outside");
    ScalarTrack mismatch;
    mismatch.time = {0, 1, 2};
    mismatch.value = {1};
    expectError(mismatch, "3 key times but 1 values");
}

TEST(TrackClip, WritesChannelsIntoAPose) {
    Clip clip;
    QuatTrack r = makeQuatTrack();
    r.add(0, glm::quat(1, 0, 0, 0));
    r.add(2, glm::angleAxis(1.0f, glm::vec3(0, 0, 1)));
    clip.addRotation(1, r);
    Vec3Track tr;
    tr.add(0, {0, 0, 0});
    tr.add(1, {0, 2, 0});
    clip.addTranslation(2, tr);
    ScalarTrack sc;
    sc.add(0.5, 1);
    sc.add(1.5, 3);
    clip.addScale(0, sc);
    EXPECT_EQ(clip.startTime(), 0);
    EXPECT_EQ(clip.endTime(), 2);
    EXPECT_TRUE(validate(clip, 3).empty());

    Pose pose = Pose::identity(4);
    evaluate(clip, 0.5, pose);
    // Half a radian about Z on bone 1; (0, 1, 0) on bone 2; scale 1 on bone 0 (its first key).
    EXPECT_LT(angleBetween(glm::dquat(pose.rotation[1]),
                           glm::dquat(glm::angleAxis(0.25f, glm::vec3(0, 0, 1)))),
              1e-6);
    EXPECT_NEAR(pose.translation[2].y, 1, 1e-6);
    EXPECT_NEAR(pose.scale[0], 1, 1e-6);
    evaluate(clip, 1.0, pose);
    EXPECT_NEAR(pose.scale[0], 2, 1e-6);
    // Channels without tracks keep the identity.
    EXPECT_EQ(pose.rotation[0], glm::quat(1, 0, 0, 0));
    EXPECT_EQ(pose.translation[1], glm::vec3(0));
    EXPECT_EQ(pose.rotation[3], glm::quat(1, 0, 0, 0));
    // A pose too small for the clip's bones is written where it can be, never past its end.
    Pose small = Pose::identity(2);
    evaluate(clip, 1.0, small);
    EXPECT_NEAR(small.scale[0], 2, 1e-6);
}

TEST(TrackClip, PlayerEqualsEvaluatePerFrame) {
    std::mt19937_64 rng(86);
    Clip clip;
    for (uint32_t b = 0; b < 20; ++b) {
        clip.addRotation(
            b, randomQuatTrack(rng, b % 2 ? Interpolation::Spline : Interpolation::Slerp, 6,
                               b % 3 ? Extrapolation::Clamp : Extrapolation::Loop));
        Vec3Track tr;
        tr.interpolation = Interpolation::CatmullRom;
        for (int k = 0; k < 5; ++k) tr.add(0.4 * k + 0.01 * b, glm::vec3(float(k * b), 1, -1));
        clip.addTranslation(b, tr);
    }
    ClipPlayer player(clip);
    Pose played = Pose::identity(20), direct = Pose::identity(20);
    for (int frame = 0; frame < 600; ++frame) {
        const double t = frame % 250 == 249 ? 0.5 : frame / 60.0;  // with a jump back
        player.evaluate(t, played);
        evaluate(clip, t, direct);
        for (size_t b = 0; b < 20; ++b) {
            ASSERT_TRUE(sameBits(played.rotation[b], direct.rotation[b])) << frame;
            ASSERT_TRUE(sameBits(played.translation[b], direct.translation[b])) << frame;
        }
    }
}

TEST(TrackClip, ValidateNamesBadBindings) {
    Clip clip;
    clip.addRotation(5, makeQuatTrack());
    clip.addRotation(1, QuatTrack{});
    QuatTrack good = makeQuatTrack();
    good.add(0, glm::quat(1, 0, 0, 0));
    clip.addRotation(1, good);
    clip.scaleBone.push_back(0);
    const auto errors = validate(clip, 3);
    std::string all;
    for (const auto& d : errors) all += d.message + "\n";
    EXPECT_NE(all.find("rotation of bone 5: no such bone (the rig has 3 bones)"), std::string::npos)
        << all;
    EXPECT_NE(all.find("rotation of bone 1: the bone has two tracks"), std::string::npos) << all;
    EXPECT_NE(all.find("rotation of bone 1: the track has no keys"), std::string::npos) << all;
    EXPECT_NE(all.find("scale: 0 tracks but 1 bones"), std::string::npos) << all;
}

}  // namespace
}  // namespace sylva::animate
