// Growth between derivation steps: provenance matching, the per-step start and end geometry,
// and the frames (interpolated skeleton -> tubes -> stencils -> normals, organs rigid + scale).

#include "animate/growth.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <glm/ext/quaternion_double.hpp>
#include <glm/geometric.hpp>
#include <glm/gtc/quaternion.hpp>
#include <glm/mat3x3.hpp>
#include <glm/vec3.hpp>
#include <optional>
#include <string>
#include <utility>

#include "turtle/export_gltf.h"
#include "turtle/subdivide.h"
#include "turtle/triangulate.h"

namespace sylva::animate {
namespace {

using glm::dquat;
using glm::dvec3;

// A rigid transform in double: the interpolation composes transforms down chains hundreds of
// bones deep, and in float the round-off of the composition would exceed the 1e-5 agreement
// with the derived steps' own geometry at the ends of a step.
struct DRigid {
    dquat q{1, 0, 0, 0};
    dvec3 t{0, 0, 0};
};

DRigid toD(const turtle::Rigid& r) {
    return {dquat(r.rotation.w, r.rotation.x, r.rotation.y, r.rotation.z),
            dvec3(r.translation.x, r.translation.y, r.translation.z)};
}

turtle::Rigid toRigid(const DRigid& r) {
    return {{float(r.q.x), float(r.q.y), float(r.q.z), float(r.q.w)},
            {float(r.t.x), float(r.t.y), float(r.t.z)}};
}

dvec3 toD(const turtle::Vec3& v) { return dvec3(v.x, v.y, v.z); }
turtle::Vec3 toVec3(const dvec3& v) { return {float(v.x), float(v.y), float(v.z)}; }

// The turtle's float quaternions are unit only to float precision. Rotating by q v q^-1 with
// the true inverse (not the conjugate) makes E * (E^-1 * F) give back F to double precision,
// so the end of a step rounds to exactly the next step's float transforms.
dvec3 rotate(const dquat& q, const dvec3& v) {
    const dquat r = q * dquat(0, v.x, v.y, v.z) * glm::conjugate(q);
    return dvec3(r.x, r.y, r.z) / glm::dot(q, q);
}

DRigid compose(const DRigid& a, const DRigid& b) { return {a.q * b.q, a.t + rotate(a.q, b.t)}; }

DRigid inverse(const DRigid& r) {
    const dquat i = glm::conjugate(r.q) / glm::dot(r.q, r.q);
    return {i, -rotate(i, r.t)};
}

dvec3 apply(const DRigid& r, const dvec3& p) { return rotate(r.q, p) + r.t; }

// The matrix of p -> q p q^-1 (columns: the images of the axes).
glm::dmat3 rotationMatrix(const dquat& q) {
    return glm::dmat3(rotate(q, dvec3(1, 0, 0)), rotate(q, dvec3(0, 1, 0)),
                      rotate(q, dvec3(0, 0, 1)));
}

// Shortest-arc slerp, exactly a at s = 0 and exactly b at s = 1.
dquat slerp(const dquat& a, const dquat& b, double s) {
    if (s <= 0) return a;
    if (s >= 1) return b;
    dquat e = b;
    double c = glm::dot(a, b);
    if (c < 0) {
        e = -b;
        c = -c;
    }
    if (c > 0.9999) return glm::normalize(a * (1 - s) + e * s);  // nlerp where sin(theta) ~ 0
    const double theta = std::acos(std::min(c, 1.0));
    const double k = 1 / std::sin(theta);
    return a * (std::sin((1 - s) * theta) * k) + e * (std::sin(s * theta) * k);
}

double lerp(double a, double b, double s) { return (1 - s) * a + s * b; }
dvec3 lerp(const dvec3& a, const dvec3& b, double s) { return (1 - s) * a + s * b; }

DRigid interpolate(const DRigid& a, const DRigid& b, double s) {
    return {slerp(a.q, b.q, s), lerp(a.t, b.t, s)};
}

// The size ratio of a matched organ, start over end, per organ axis (x across, y along, z up).
dvec3 growthRatio(const turtle::Organs& from, size_t m, const turtle::Organs& to, size_t o) {
    auto ratio = [](double a, double b) {
        const double r = b > 0 ? a / b : 1.0;
        return std::isfinite(r) ? r : 1.0;
    };
    const turtle::Vec3 a = from.scale[m], b = to.scale[o];
    switch (to.kind[o]) {
        case turtle::OrganKind::Sphere:
        case turtle::OrganKind::Disc:
            return dvec3(ratio(a.x, b.x));
        case turtle::OrganKind::Surface:
            return dvec3(ratio(a.x, b.x), ratio(a.y, b.y), ratio(a.z, b.z));
        case turtle::OrganKind::Polygon: {
            // Uniform: the ratio of the polygons' RMS radii about their centroids (the shape
            // of step k+1's polygon is kept; see docs/animation.md).
            auto rms = [](const turtle::Organs& g, size_t i) {
                const uint32_t b0 = g.vertexStart[i], b1 = g.vertexStart[i + 1];
                if (b1 <= b0) return 0.0;
                dvec3 c(0);
                for (uint32_t v = b0; v < b1; ++v) c += toD(g.polygonVertices[v]);
                c /= double(b1 - b0);
                double sum = 0;
                for (uint32_t v = b0; v < b1; ++v) {
                    const dvec3 d = toD(g.polygonVertices[v]) - c;
                    sum += glm::dot(d, d);
                }
                return std::sqrt(sum / double(b1 - b0));
            };
            return dvec3(ratio(rms(from, m), rms(to, o)));
        }
    }
    return dvec3(1);
}

// Vertices buildOrgans gives each organ, in its order (organs.cpp: a polygon's vertices, or
// none when it triangulates to nothing; (stacks+1)(slices+1) for a sphere; sides+1 for a disc;
// the surface's vertices; flat organs doubled by their back side).
std::vector<uint32_t> organVertexStart(const turtle::Plant& plant,
                                       const turtle::OrganOptions& options) {
    const turtle::Organs& organs = plant.organs;
    std::vector<uint32_t> start(organs.size() + 1, 0);
    std::vector<turtle::Vec3> polygon;
    for (size_t o = 0; o < organs.size(); ++o) {
        uint32_t n = 0;
        bool flat = true;
        switch (organs.kind[o]) {
            case turtle::OrganKind::Polygon: {
                polygon.assign(organs.polygonVertices.begin() + organs.vertexStart[o],
                               organs.polygonVertices.begin() + organs.vertexStart[o + 1]);
                n = turtle::triangulatePolygon(polygon).empty() ? 0 : uint32_t(polygon.size());
                break;
            }
            case turtle::OrganKind::Sphere:
                flat = false;
                n = uint32_t(std::max(2, options.sphereStacks) + 1) *
                    uint32_t(std::max(3, options.sphereSlices) + 1);
                break;
            case turtle::OrganKind::Disc:
                n = uint32_t(std::max(3, options.discSides) + 1);
                break;
            case turtle::OrganKind::Surface: {
                const turtle::SurfaceMesh* s = nullptr;
                if (organs.surface[o] < plant.surfaceNames.size())
                    s = turtle::findSurface(plant.surfaceNames[organs.surface[o]]);
                if (!s) s = turtle::findSurface("leaf");
                n = uint32_t(s->positions.size());
                break;
            }
        }
        if (flat && options.twoSided) n *= 2;
        start[o + 1] = start[o] + n;
    }
    return start;
}

// 1 for each bone that continues its parent's axis (turtle::axisContinuations).
std::vector<char> continuesParent(const turtle::Skeleton& sk) {
    std::vector<char> continues(sk.size(), 0);
    const std::vector<int32_t> next = turtle::axisContinuations(sk);
    for (size_t b = 0; b < sk.size(); ++b)
        if (next[b] >= 0) continues[size_t(next[b])] = 1;
    return continues;
}

// Groups indices 0..n-1 by key (keys < keyCount; kNoModule and larger left out), keeping
// their order within a group: offsets `start` (keyCount+1) into `items`.
void groupByKey(const std::vector<uint32_t>& key, size_t keyCount, std::vector<uint32_t>& start,
                std::vector<uint32_t>& items) {
    start.assign(keyCount + 1, 0);
    for (uint32_t k : key)
        if (k < keyCount) ++start[k + 1];
    for (size_t k = 0; k < keyCount; ++k) start[k + 1] += start[k];
    items.assign(start[keyCount], 0);
    std::vector<uint32_t> fill(start.begin(), start.end() - 1);
    for (size_t i = 0; i < key.size(); ++i)
        if (key[i] < keyCount) items[fill[key[i]]++] = uint32_t(i);
}

size_t keyCount(const std::vector<uint32_t>& key) {
    size_t n = 0;
    for (uint32_t k : key)
        if (k != kNoModule) n = std::max(n, size_t(k) + 1);
    return n;
}

// Start (fraction 0) and end (fraction 1) of every bone and organ of step k+1, each relative
// to its parent bone (roots and bone-less organs: world), and the sizes at both ends.
struct StepGeometry {
    std::vector<DRigid> startLocal, endLocal;
    std::vector<float> startLength, startRadiusBase, startRadiusTip;
    std::vector<DRigid> organStartLocal, organEndLocal;
    std::vector<dvec3> organStartSize;    // per organ axis, relative to the end size
    std::vector<DRigid> organEndInverse;  // inverse of step k+1's organ frame
    // Organs of step k with no continuation (they die in the step): the step-k organ, the
    // bone of plant k+1 it rides (its own bone's continuation, or the nearest continued
    // ancestor's; -1: none, world-fixed), its frame relative to that bone's start, and the
    // inverse of its step-k frame.
    std::vector<uint32_t> dyingOrgan;
    std::vector<int32_t> dyingBone;
    std::vector<DRigid> dyingLocal, dyingInverse;
};

StepGeometry stepGeometry(const GrowthStep& from, const GrowthStep& to, const StepMatch& match) {
    const turtle::Skeleton& a = from.plant.skeleton;
    const turtle::Skeleton& b = to.plant.skeleton;
    const size_t n = b.size();
    StepGeometry g;
    g.startLocal.resize(n);
    g.endLocal.resize(n);
    g.startLength.resize(n);
    g.startRadiusBase.resize(n);
    g.startRadiusTip.resize(n);
    std::vector<DRigid> startWorld(n), endWorld(n);
    const std::vector<char> continues = continuesParent(b);
    // The fraction of a bone's end length it has at the start: what its children's offsets
    // (their bases on it, usually its tip) are scaled by, so new children start at the
    // parent's start tip.
    auto startRatio = [&](int32_t p) {
        const double e = b.length[p];
        return e > 0 ? double(g.startLength[p]) / e : 0.0;
    };
    for (size_t i = 0; i < n; ++i) {
        const int32_t p = b.parent[i];
        endWorld[i] = toD(b.restWorld[i]);
        g.endLocal[i] = p >= 0 ? compose(inverse(endWorld[p]), endWorld[i]) : endWorld[i];
        const int32_t m = match.bone[i];
        if (m >= 0) {
            startWorld[i] = toD(a.restWorld[m]);
            g.startLength[i] = a.length[m];
            g.startRadiusBase[i] = a.radiusBase[m];
            g.startRadiusTip[i] = a.radiusTip[m];
            g.startLocal[i] =
                p >= 0 ? compose(inverse(startWorld[p]), startWorld[i]) : startWorld[i];
        } else {
            g.startLength[i] = 0;
            if (p >= 0) {
                g.startLocal[i] = {g.endLocal[i].q, startRatio(p) * g.endLocal[i].t};
                startWorld[i] = compose(startWorld[p], g.startLocal[i]);
                // A new bone that continues its parent's axis starts as wide as the parent's
                // tip, so the axis keeps its step-k end; a new axis starts at zero width.
                const float r = continues[i] ? g.startRadiusTip[p] : 0.0f;
                g.startRadiusBase[i] = r;
                g.startRadiusTip[i] = r;
            } else {
                g.startLocal[i] = g.endLocal[i];
                startWorld[i] = endWorld[i];
                g.startRadiusBase[i] = 0;
                g.startRadiusTip[i] = 0;
            }
        }
    }
    const turtle::Organs& oa = from.plant.organs;
    const turtle::Organs& ob = to.plant.organs;
    const size_t organs = ob.size();
    g.organStartLocal.resize(organs);
    g.organEndLocal.resize(organs);
    g.organStartSize.resize(organs);
    g.organEndInverse.resize(organs);
    for (size_t o = 0; o < organs; ++o) {
        const int32_t bone = ob.bone[o];
        const bool onBone = bone >= 0 && size_t(bone) < n;
        const DRigid end = toD(ob.frame[o]);
        g.organEndInverse[o] = inverse(end);
        g.organEndLocal[o] = onBone ? compose(inverse(endWorld[bone]), end) : end;
        const int32_t m = match.organ[o];
        if (m >= 0) {
            const DRigid start = toD(oa.frame[m]);
            g.organStartLocal[o] = onBone ? compose(inverse(startWorld[bone]), start) : start;
            g.organStartSize[o] = growthRatio(oa, size_t(m), ob, o);
        } else {
            g.organStartLocal[o] = g.organEndLocal[o];
            if (onBone) g.organStartLocal[o].t *= startRatio(bone);
            g.organStartSize[o] = dvec3(0);
        }
    }
    // The organs that die: not continued by any organ of step k+1.
    std::vector<int32_t> continuation(a.size(), -1);
    for (size_t i = 0; i < n; ++i)
        if (match.bone[i] >= 0) continuation[size_t(match.bone[i])] = int32_t(i);
    std::vector<char> continued(oa.size(), 0);
    for (int32_t m : match.organ)
        if (m >= 0) continued[size_t(m)] = 1;
    for (size_t o = 0; o < oa.size(); ++o) {
        if (continued[o]) continue;
        int32_t rides = -1;
        for (int32_t bone = oa.bone[o]; bone >= 0 && size_t(bone) < a.size();
             bone = a.parent[size_t(bone)]) {
            if (continuation[size_t(bone)] >= 0) {
                rides = continuation[size_t(bone)];
                break;
            }
        }
        const DRigid frame = toD(oa.frame[o]);
        g.dyingOrgan.push_back(uint32_t(o));
        g.dyingBone.push_back(rides);
        g.dyingLocal.push_back(rides >= 0 ? compose(inverse(startWorld[size_t(rides)]), frame)
                                          : frame);
        g.dyingInverse.push_back(inverse(frame));
    }
    return g;
}

// The plant of step k with only the organs in `keep` (in that order), for their mesh.
turtle::Plant withOrgans(const turtle::Plant& plant, const std::vector<uint32_t>& keep) {
    turtle::Plant out;
    out.skeleton = plant.skeleton;
    out.surfaceNames = plant.surfaceNames;
    const turtle::Organs& from = plant.organs;
    turtle::Organs& to = out.organs;
    to.vertexStart.push_back(0);
    for (uint32_t o : keep) {
        to.kind.push_back(from.kind[o]);
        to.bone.push_back(from.bone[o]);
        to.frame.push_back(from.frame[o]);
        to.scale.push_back(from.scale[o]);
        to.material.push_back(from.material[o]);
        to.module.push_back(from.module[o]);
        to.surface.push_back(from.surface[o]);
        to.polygonVertices.insert(to.polygonVertices.end(),
                                  from.polygonVertices.begin() + from.vertexStart[o],
                                  from.polygonVertices.begin() + from.vertexStart[o + 1]);
        to.vertexStart.push_back(uint32_t(to.polygonVertices.size()));
    }
    return out;
}

// What a prepared step holds: plant k+1's topology, built once.
struct StepTopology {
    std::optional<turtle::Refinement> refinement;
    turtle::SkinnedMesh mesh;  // plant k+1's built mesh: refined tubes, then organs
    size_t tubeVertices = 0;
    size_t tubeTriangles = 0;  // the first organ triangle of `mesh`
    size_t cageVertices = 0;
    std::vector<uint32_t> organVertexStart;  // per organ, into the organ part of the mesh
    size_t dyingVertices = 0;                // first vertex of the dying organs (fade on)
    std::vector<uint32_t> dyingVertexStart;  // per dying organ, from dyingVertices
};

}  // namespace

double ease(Easing easing, double fraction) {
    const double f = std::clamp(fraction, 0.0, 1.0);
    switch (easing) {
        case Easing::Linear:
            return f;
        case Easing::Smoothstep:
            return f * f * (3 - 2 * f);
    }
    return f;
}

lsys::Result<GrowthStep> makeGrowthStep(turtle::Plant plant, const lsys::LString& derived,
                                        const lsys::LString& interpreted, bool homomorphism,
                                        bool firstStep) {
    lsys::Result<GrowthStep> r;
    if (homomorphism && interpreted.origin.size() != interpreted.size()) {
        r.diagnostics.push_back(lsys::Diagnostic::general(
            "growth: the interpreted string has no provenance (derive with provenance on)"));
        return r;
    }
    if (!homomorphism && interpreted.size() != derived.size()) {
        r.diagnostics.push_back(lsys::Diagnostic::general(
            "growth: without a homomorphism the interpreted string must be the derived one"));
        return r;
    }
    if (!firstStep && derived.origin.size() != derived.size()) {
        r.diagnostics.push_back(lsys::Diagnostic::general(
            "growth: the derived string has no provenance (derive with provenance on)"));
        return r;
    }
    GrowthStep step;
    auto lineage = [&](const std::vector<uint32_t>& modules, std::vector<uint32_t>& module,
                       std::vector<uint32_t>& origin) {
        module.resize(modules.size());
        origin.resize(modules.size());
        for (size_t i = 0; i < modules.size(); ++i) {
            const uint32_t m = modules[i];
            if (m >= interpreted.size()) return false;
            const uint32_t d = homomorphism ? interpreted.origin[m] : m;
            if (d >= derived.size()) return false;
            module[i] = d;
            origin[i] = firstStep ? kNoModule : derived.origin[d];
        }
        return true;
    };
    if (!lineage(plant.skeleton.module, step.boneModule, step.boneOrigin) ||
        !lineage(plant.organs.module, step.organModule, step.organOrigin)) {
        r.diagnostics.push_back(lsys::Diagnostic::general(
            "growth: a bone or organ names a module outside the interpreted string"));
        return r;
    }
    step.plant = std::move(plant);
    r.value = std::move(step);
    return r;
}

lsys::Result<std::vector<GrowthStep>> deriveGrowthSteps(const lsys::Grammar& grammar,
                                                        lsys::DeriveOptions options,
                                                        const turtle::InterpretOptions& interpret) {
    lsys::Result<std::vector<GrowthStep>> r;
    options.provenance = true;
    lsys::Result<lsys::Derivation> d = lsys::Derivation::begin(grammar, options);
    if (!d.ok()) {
        r.diagnostics = std::move(d.diagnostics);
        return r;
    }
    lsys::Derivation& derivation = *d.value;
    std::vector<GrowthStep> steps;
    for (;;) {
        lsys::Result<lsys::LString> s = derivation.interpreted();
        if (!s.ok()) {
            r.diagnostics = std::move(s.diagnostics);
            return r;
        }
        lsys::Result<turtle::Plant> plant = turtle::interpret(*s.value, grammar, interpret);
        if (!plant.ok()) {
            r.diagnostics = std::move(plant.diagnostics);
            return r;
        }
        lsys::Result<GrowthStep> step =
            makeGrowthStep(std::move(*plant.value), derivation.string(), *s.value,
                           !grammar.homomorphism.empty(), steps.empty());
        if (!step.ok()) {
            r.diagnostics = std::move(step.diagnostics);
            return r;
        }
        steps.push_back(std::move(*step.value));
        if (derivation.stepsDone() >= derivation.stepsTotal()) break;
        if (std::vector<lsys::Diagnostic> e = derivation.step(); !e.empty()) {
            r.diagnostics = std::move(e);
            return r;
        }
    }
    if (std::vector<lsys::Diagnostic> e = derivation.finish(); !e.empty()) {
        r.diagnostics = std::move(e);
        return r;
    }
    r.value = std::move(steps);
    return r;
}

StepMatch matchSteps(const GrowthStep& from, const GrowthStep& to) {
    StepMatch match;
    std::vector<uint32_t> start, items;
    {
        const size_t keys = keyCount(from.boneModule);
        groupByKey(from.boneModule, keys, start, items);
        std::vector<uint32_t> used(keys, 0);
        match.bone.assign(to.plant.skeleton.size(), -1);
        for (size_t b = 0; b < match.bone.size(); ++b) {
            const uint32_t k = to.boneOrigin[b];
            if (k >= keys || start[k] + used[k] >= start[k + 1]) continue;
            match.bone[b] = int32_t(items[start[k] + used[k]++]);
        }
    }
    {
        const size_t keys = keyCount(from.organModule);
        groupByKey(from.organModule, keys, start, items);
        std::vector<char> used(from.plant.organs.size(), 0);
        match.organ.assign(to.plant.organs.size(), -1);
        for (size_t o = 0; o < match.organ.size(); ++o) {
            const uint32_t k = to.organOrigin[o];
            if (k >= keys) continue;
            // The first unused organ of the group of the same kind.
            for (uint32_t i = start[k]; i < start[k + 1]; ++i) {
                const uint32_t c = items[i];
                if (!used[c] && from.plant.organs.kind[c] == to.plant.organs.kind[o]) {
                    used[c] = 1;
                    match.organ[o] = int32_t(c);
                    break;
                }
            }
        }
    }
    return match;
}

struct GrowthSequence::Impl {
    GrowthOptions options;
    std::vector<GrowthStep> steps;
    std::vector<StepMatch> matches;
    std::vector<StepGeometry> geometry;
    std::vector<std::unique_ptr<StepTopology>> topology;
    size_t builds = 0;
    // Per-frame scratch, sized once per step: the interpolated skeleton in plant k+1's
    // topology and the bones' world transforms.
    size_t scratchStep = size_t(-1);
    turtle::Plant scratch;
    turtle::Cage scratchCage;  // the interpolated plant's cage, its arrays kept across frames
    std::vector<DRigid> world;
    turtle::NormalWorkspace normalWork;

    // Bones of step k at eased parameter s into `skeleton` (its topology arrays already
    // those of plant k+1) and `worldOut`.
    void interpolateBones(size_t k, double s, turtle::Skeleton& skeleton,
                          std::vector<DRigid>& worldOut) const {
        const turtle::Skeleton& end = steps[k + 1].plant.skeleton;
        const StepGeometry& g = geometry[k];
        const size_t n = end.size();
        worldOut.resize(n);
        for (size_t b = 0; b < n; ++b) {
            const DRigid local = interpolate(g.startLocal[b], g.endLocal[b], s);
            const int32_t p = end.parent[b];
            worldOut[b] = p >= 0 ? compose(worldOut[p], local) : local;
            skeleton.restWorld[b] = toRigid(worldOut[b]);
            skeleton.length[b] = float(lerp(g.startLength[b], end.length[b], s));
            skeleton.radiusBase[b] = float(lerp(g.startRadiusBase[b], end.radiusBase[b], s));
            skeleton.radiusTip[b] = float(lerp(g.startRadiusTip[b], end.radiusTip[b], s));
        }
    }

    // Organ o's frame at s, and its size relative to its end size.
    DRigid organFrame(size_t k, size_t o, double s, const std::vector<DRigid>& bones) const {
        const turtle::Organs& end = steps[k + 1].plant.organs;
        const StepGeometry& g = geometry[k];
        const DRigid local = interpolate(g.organStartLocal[o], g.organEndLocal[o], s);
        const int32_t bone = end.bone[o];
        return bone >= 0 && size_t(bone) < bones.size() ? compose(bones[bone], local) : local;
    }
    dvec3 organSize(size_t k, size_t o, double s) const {
        return lerp(geometry[k].organStartSize[o], dvec3(1), s);
    }
};

GrowthSequence::GrowthSequence() : impl_(std::make_unique<Impl>()) {}
GrowthSequence::~GrowthSequence() = default;
GrowthSequence::GrowthSequence(GrowthSequence&&) noexcept = default;
GrowthSequence& GrowthSequence::operator=(GrowthSequence&&) noexcept = default;

lsys::Result<GrowthSequence> GrowthSequence::create(std::vector<GrowthStep> steps,
                                                    GrowthOptions options) {
    lsys::Result<GrowthSequence> r;
    if (steps.empty()) {
        r.diagnostics.push_back(
            lsys::Diagnostic::general("growth: a sequence needs at least one plant"));
        return r;
    }
    for (size_t i = 0; i < steps.size(); ++i) {
        const GrowthStep& s = steps[i];
        if (s.boneModule.size() != s.plant.skeleton.size() ||
            s.boneOrigin.size() != s.plant.skeleton.size() ||
            s.organModule.size() != s.plant.organs.size() ||
            s.organOrigin.size() != s.plant.organs.size()) {
            r.diagnostics.push_back(
                lsys::Diagnostic::general("growth: step " + std::to_string(i) +
                                          ": the provenance arrays do not fit its plant"));
            return r;
        }
    }
    if (options.subdivisionLevel < 0 || options.subdivisionLevel > turtle::kMaxSubdivisionLevel) {
        r.diagnostics.push_back(lsys::Diagnostic::general(
            "growth: subdivision level " + std::to_string(options.subdivisionLevel) +
            " is outside 0.." + std::to_string(turtle::kMaxSubdivisionLevel)));
        return r;
    }
    GrowthSequence seq;
    Impl& m = *seq.impl_;
    m.options = options;
    m.steps = std::move(steps);
    const size_t count = m.steps.size() - 1;
    m.matches.reserve(count);
    m.geometry.reserve(count);
    for (size_t k = 0; k < count; ++k) {
        m.matches.push_back(matchSteps(m.steps[k], m.steps[k + 1]));
        m.geometry.push_back(stepGeometry(m.steps[k], m.steps[k + 1], m.matches[k]));
    }
    m.topology.resize(count);
    r.value = std::move(seq);
    return r;
}

size_t GrowthSequence::stepCount() const { return impl_->steps.size() - 1; }
const GrowthStep& GrowthSequence::plant(size_t i) const { return impl_->steps[i]; }
const StepMatch& GrowthSequence::match(size_t step) const { return impl_->matches[step]; }
const GrowthOptions& GrowthSequence::options() const { return impl_->options; }
bool GrowthSequence::prepared(size_t step) const {
    return step < impl_->topology.size() && impl_->topology[step] != nullptr;
}
void GrowthSequence::release(size_t step) {
    if (step < impl_->topology.size()) impl_->topology[step].reset();
}
const turtle::SkinnedMesh& GrowthSequence::stepMesh(size_t step) const {
    return impl_->topology[step]->mesh;
}
size_t GrowthSequence::organTriangleStart(size_t step) const {
    return impl_->topology[step]->tubeTriangles;
}
size_t GrowthSequence::vertexCount(size_t step) const {
    return impl_->topology[step]->mesh.vertexCount();
}
size_t GrowthSequence::builtVertexCount(size_t step) const {
    return impl_->topology[step]->dyingVertices;
}
size_t GrowthSequence::topologyBuilds() const { return impl_->builds; }

std::vector<lsys::Diagnostic> GrowthSequence::prepare(size_t step) {
    Impl& m = *impl_;
    if (step >= m.topology.size())
        return {lsys::Diagnostic::general("growth: step " + std::to_string(step) +
                                          " is outside 0.." + std::to_string(m.topology.size()) +
                                          ")")};
    if (m.topology[step]) return {};
    const turtle::Plant& plant = m.steps[step + 1].plant;
    auto t = std::make_unique<StepTopology>();
    // The same stages as a still (studio/plant_build.cpp): tubes, organs, refinement, refine,
    // organs appended after the refined tubes.
    const turtle::Cage cage = turtle::buildTubes(plant, m.options.tubes);
    t->cageVertices = cage.vertexCount();
    if (m.options.maxTriangles > 0) {
        // Organs are a few hundred triangles each at most; the refined cage is the bulk.
        const uint64_t triangles = turtle::refinedTriangleCount(cage, m.options.subdivisionLevel);
        if (triangles > m.options.maxTriangles)
            return {lsys::Diagnostic::general("growth: step " + std::to_string(step) +
                                              "'s tubes would have " + std::to_string(triangles) +
                                              " triangles, over the limit of " +
                                              std::to_string(m.options.maxTriangles))};
    }
    if (cage.faceCount() > 0) {
        lsys::Result<turtle::Refinement> r =
            turtle::buildRefinement(cage, m.options.subdivisionLevel);
        if (!r.ok()) return r.diagnostics;
        t->mesh = turtle::refine(cage, *r.value);
        t->refinement = std::move(*r.value);
    }
    t->tubeVertices = t->mesh.vertexCount();
    t->tubeTriangles = t->mesh.triangleCount();
    const turtle::SkinnedMesh organs = turtle::buildOrgans(plant, m.options.organs);
    t->organVertexStart = organVertexStart(plant, m.options.organs);
    if (t->organVertexStart.back() != organs.vertexCount())
        return {lsys::Diagnostic::general(
            "growth: the organ mesh has " + std::to_string(organs.vertexCount()) +
            " vertices where its organs account for " + std::to_string(t->organVertexStart.back()) +
            " (turtle::buildOrgans changed its layout)")};
    turtle::appendMesh(t->mesh, organs);
    t->dyingVertices = t->mesh.vertexCount();
    const StepGeometry& g = m.geometry[step];
    if (m.options.fadeDyingOrgans && !g.dyingOrgan.empty()) {
        // The organs of step k that die, as step k built them, bound to the bones of plant
        // k+1 they ride.
        const turtle::Plant dying = withOrgans(m.steps[step].plant, g.dyingOrgan);
        turtle::SkinnedMesh mesh = turtle::buildOrgans(dying, m.options.organs);
        t->dyingVertexStart = organVertexStart(dying, m.options.organs);
        if (t->dyingVertexStart.back() != mesh.vertexCount())
            return {lsys::Diagnostic::general(
                "growth: the dying organs' mesh does not match their layout")};
        const std::vector<uint16_t> joint = turtle::jointIndices(plant.skeleton);
        for (size_t d = 0; d < g.dyingOrgan.size(); ++d) {
            const int32_t bone = g.dyingBone[d];
            const uint16_t j = bone >= 0 ? joint[size_t(bone)] : 0;
            for (uint32_t v = t->dyingVertexStart[d]; v < t->dyingVertexStart[d + 1]; ++v)
                mesh.joints[v] = {j, 0, 0, 0};
        }
        turtle::appendMesh(t->mesh, mesh);
    }
    m.topology[step] = std::move(t);
    ++m.builds;
    return {};
}

void GrowthSequence::interpolatedPlant(size_t step, double fraction, turtle::Plant& out) const {
    const Impl& m = *impl_;
    const double s = ease(m.options.easing, fraction);
    const turtle::Plant& end = m.steps[step + 1].plant;
    out = end;
    std::vector<DRigid> world;
    m.interpolateBones(step, s, out.skeleton, world);
    turtle::Organs& organs = out.organs;
    for (size_t o = 0; o < organs.size(); ++o) {
        const DRigid frame = m.organFrame(step, o, s, world);
        const dvec3 size = m.organSize(step, o, s);
        organs.frame[o] = toRigid(frame);
        const turtle::Vec3 e = end.organs.scale[o];
        if (organs.kind[o] == turtle::OrganKind::Polygon) {
            const DRigid& back = m.geometry[step].organEndInverse[o];
            for (uint32_t v = organs.vertexStart[o]; v < organs.vertexStart[o + 1]; ++v) {
                const dvec3 local = apply(back, toD(organs.polygonVertices[v]));
                organs.polygonVertices[v] = toVec3(apply(frame, size * local));
            }
        } else {
            organs.scale[o] = toVec3(size * toD(e));
        }
    }
}

std::vector<lsys::Diagnostic> GrowthSequence::frame(size_t step, double fraction,
                                                    std::span<turtle::Vec3> positions,
                                                    std::span<turtle::Vec3> normals) {
    Impl& m = *impl_;
    if (std::vector<lsys::Diagnostic> e = prepare(step); !e.empty()) return e;
    const StepTopology& t = *m.topology[step];
    const size_t n = t.mesh.vertexCount();
    if (positions.size() != n || normals.size() != n)
        return {lsys::Diagnostic::general(
            "growth: frame buffers of " + std::to_string(positions.size()) + " and " +
            std::to_string(normals.size()) + " vertices for a step of " + std::to_string(n))};
    const double s = ease(m.options.easing, fraction);
    const turtle::Plant& end = m.steps[step + 1].plant;
    if (m.scratchStep != step) {
        m.scratch.skeleton = end.skeleton;  // topology arrays; geometry overwritten per frame
        m.scratchStep = step;
    }
    m.interpolateBones(step, s, m.scratch.skeleton, m.world);
    if (t.refinement) {
        // buildTubes' topology (axes, rings, caps, faces, uvs' u) depends only on the bones'
        // parents and orders and the options; the positions are all the frame needs of it.
        turtle::Cage& cage = m.scratchCage;
        turtle::buildTubes(m.scratch, m.options.tubes, cage);  // reuses the arrays
        const size_t refined = t.refinement->refinedVertexCount();
        tbb::parallel_for(tbb::blocked_range<size_t>(0, refined, 8192),
                          [&](const tbb::blocked_range<size_t>& r) {
                              turtle::applyStencils(*t.refinement, cage.positions.data(),
                                                    positions.data(), r.begin(), r.end());
                          });
        turtle::refinedNormals(*t.refinement, positions.data(), normals.data(), m.normalWork);
    }
    // Organs: each vertex of step k+1's organ mesh taken back to its organ's frame, scaled by
    // the organ's size at s and placed at the organ's frame at s: one affine map an organ,
    // p -> F(size * B(p)), and for normals F's rotation * diag(1/size) * B's rotation.
    const turtle::Organs& organs = end.organs;
    const StepGeometry& g = m.geometry[step];
    auto moveOrgans = [&](size_t begin, size_t endOrgan) {
        for (size_t o = begin; o < endOrgan; ++o) {
            const DRigid frame = m.organFrame(step, o, s, m.world);
            const dvec3 size = m.organSize(step, o, s);
            const dvec3 inverseSize = 1.0 / glm::max(size, dvec3(1e-12));
            const DRigid& back = g.organEndInverse[o];
            const glm::dmat3 rf = rotationMatrix(frame.q), rb = rotationMatrix(back.q);
            glm::dmat3 scaled = rb, inverseScaled = rb;
            for (int c = 0; c < 3; ++c)
                for (int r = 0; r < 3; ++r) {
                    scaled[c][r] *= size[r];
                    inverseScaled[c][r] *= inverseSize[r];
                }
            const glm::dmat3 linear = rf * scaled, normalMap = rf * inverseScaled;
            const dvec3 offset = rf * (size * back.t) + frame.t;
            for (uint32_t v = t.organVertexStart[o]; v < t.organVertexStart[o + 1]; ++v) {
                const size_t i = t.tubeVertices + v;
                positions[i] = toVec3(linear * toD(t.mesh.positions[i]) + offset);
                const dvec3 normal = normalMap * toD(t.mesh.normals[i]);
                const double length = glm::length(normal);
                normals[i] = toVec3(length > 0 ? normal / length : normal);
            }
        }
    };
    // Dying organs: fixed on the bone they ride, shrinking from step k's size to zero.
    auto fadeOrgans = [&](size_t begin, size_t endOrgan) {
        const double size = 1 - s;
        for (size_t d = begin; d < endOrgan; ++d) {
            const int32_t bone = g.dyingBone[d];
            const DRigid frame =
                bone >= 0 ? compose(m.world[size_t(bone)], g.dyingLocal[d]) : g.dyingLocal[d];
            const DRigid& back = g.dyingInverse[d];
            const glm::dmat3 linear = rotationMatrix(frame.q) * rotationMatrix(back.q);
            const dvec3 offset = rotationMatrix(frame.q) * (size * back.t) + frame.t;
            for (uint32_t v = t.dyingVertexStart[d]; v < t.dyingVertexStart[d + 1]; ++v) {
                const size_t i = t.dyingVertices + v;
                positions[i] = toVec3(size * (linear * toD(t.mesh.positions[i])) + offset);
                const dvec3 normal = linear * toD(t.mesh.normals[i]);
                const double length = glm::length(normal);
                normals[i] = toVec3(length > 0 ? normal / length : normal);
            }
        }
    };
    if (!t.dyingVertexStart.empty()) fadeOrgans(0, g.dyingOrgan.size());
    if (organs.size() < 256) {
        moveOrgans(0, organs.size());
    } else {
        tbb::parallel_for(
            tbb::blocked_range<size_t>(0, organs.size(), 128),
            [&](const tbb::blocked_range<size_t>& r) { moveOrgans(r.begin(), r.end()); });
    }
    return {};
}

size_t GrowthSequence::stepAt(double time) const {
    const size_t count = stepCount();
    if (count == 0 || !(time > 0)) return 0;
    const size_t k = size_t(std::floor(time));
    return std::min(k, count - 1);
}

std::vector<lsys::Diagnostic> GrowthSequence::frameAt(double time,
                                                      std::span<turtle::Vec3> positions,
                                                      std::span<turtle::Vec3> normals) {
    if (stepCount() == 0)
        return {lsys::Diagnostic::general("growth: a sequence of one plant has no steps")};
    const size_t k = stepAt(time);
    return frame(k, std::clamp(time - double(k), 0.0, 1.0), positions, normals);
}

}  // namespace sylva::animate
