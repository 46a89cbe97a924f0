// Tube cage: one generalized cylinder per branch axis, framed by the double reflection method.

#include "turtle/tubes.h"

#include <algorithm>
#include <cmath>
#include <glm/geometric.hpp>
#include <glm/vec3.hpp>

#include "turtle/skeleton.h"

namespace sylva::turtle {
namespace {

using glm::dvec3;

dvec3 toD(const Vec3& v) { return dvec3(v.x, v.y, v.z); }

Vec3 toVec3(const dvec3& v) { return Vec3{float(v.x), float(v.y), float(v.z)}; }

dvec3 normalizeOr(const dvec3& v, const dvec3& fallback) {
    const double l = glm::length(v);
    return l > 1e-12 ? v / l : fallback;
}

// Any unit vector perpendicular to t, preferring the projection of `hint`.
dvec3 perpendicular(const dvec3& t, const dvec3& hint) {
    dvec3 r = hint - glm::dot(hint, t) * t;
    if (glm::length(r) > 1e-6) return glm::normalize(r);
    r = std::abs(t.x) < 0.9 ? dvec3(1, 0, 0) : dvec3(0, 1, 0);
    return glm::normalize(r - glm::dot(r, t) * t);
}

// smoothstep(-h, h, x), a step (one half at 0) when h is 0.
double blend(double h, double x) {
    if (!(h > 0)) return x < 0 ? 0.0 : (x > 0 ? 1.0 : 0.5);
    const double s = std::clamp((x + h) / (2 * h), 0.0, 1.0);
    return s * s * (3 - 2 * s);
}

struct Ring {
    dvec3 centre, tangent;
    double radius = 0, arc = 0;
    int bone = 0;        // position in the chain of the bone the ring lies on
    double offset = 0;   // distance from that bone's base
    dvec3 bend{0};       // at a joint: the unit direction the axis turns toward
    double stretch = 1;  // and the miter factor along it
};

}  // namespace

std::vector<int32_t> axisContinuations(const Skeleton& sk) {
    std::vector<int32_t> next(sk.size(), -1);
    for (size_t b = 0; b < sk.size(); ++b) {
        const int32_t p = sk.parent[b];
        if (p >= 0 && next[size_t(p)] < 0 && sk.order[b] == sk.order[size_t(p)])
            next[size_t(p)] = int32_t(b);
    }
    return next;
}

Cage buildTubes(const Plant& plant, const TubeOptions& options) {
    Cage cage;
    buildTubes(plant, options, cage);
    return cage;
}

void buildTubes(const Plant& plant, const TubeOptions& options, Cage& cage) {
    const Skeleton& sk = plant.skeleton;
    const size_t boneCount = sk.size();
    const int k = std::max(3, options.sides);
    const int s = std::max(1, options.segmentsPerBone);
    const float blendFraction = std::clamp(options.blendFraction, 0.0f, 1.0f);
    // Emptied, not freed: a caller rebuilding the same topology frame after frame keeps the
    // arrays' capacity and allocates nothing for them.
    cage.positions.clear();
    cage.uvs.clear();
    cage.joints.clear();
    cage.weights.clear();
    cage.faceSize.clear();
    cage.faceIndices.clear();
    cage.faceMaterial.clear();
    if (boneCount == 0) return;

    const std::vector<int32_t> next = axisContinuations(sk);
    std::vector<char> continues(boneCount, 0);
    for (size_t b = 0; b < boneCount; ++b)
        if (next[b] >= 0) continues[size_t(next[b])] = 1;

    const std::vector<uint16_t> joint = jointIndices(sk);

    // Exact sizes: every bone gives s rings, every axis one more ring and two cap centres;
    // a cap is k/2 quads and a triangle for odd k.
    size_t axes = 0;
    for (size_t b = 0; b < boneCount; ++b) axes += !continues[b];
    const size_t capFaces = size_t(k + 1) / 2, capIndices = 4 * size_t(k / 2) + 3 * size_t(k % 2);
    const size_t vertexCount = (boneCount * s + axes) * k + 2 * axes;
    cage.positions.reserve(vertexCount);
    cage.uvs.reserve(vertexCount);
    cage.joints.reserve(vertexCount);
    cage.weights.reserve(vertexCount);
    cage.faceSize.reserve(boneCount * s * k + 2 * axes * capFaces);
    cage.faceMaterial.reserve(boneCount * s * k + 2 * axes * capFaces);
    cage.faceIndices.reserve(4 * boneCount * s * k + 2 * axes * capIndices);
    std::vector<double> cosTable(k), sinTable(k);
    for (int j = 0; j < k; ++j) {
        cosTable[j] = std::cos(2 * M_PI * j / k);
        sinTable[j] = std::sin(2 * M_PI * j / k);
    }

    std::vector<int32_t> chain;
    std::vector<dvec3> chainBase, chainDir;  // the chain's bone origins and headings
    std::vector<Ring> rings;
    for (size_t first = 0; first < boneCount; ++first) {
        if (continues[first]) continue;
        chain.clear();
        for (int32_t b = int32_t(first); b >= 0; b = next[b]) chain.push_back(b);
        const int n = int(chain.size());
        chainBase.clear();
        chainDir.clear();
        for (int32_t b : chain) {
            const Rigid& w = sk.restWorld[b];
            chainBase.push_back(toD(w.translation));
            chainDir.push_back(normalizeOr(toD(rotate(w.rotation, Vec3{0, 1, 0})), dvec3(0, 1, 0)));
        }

        auto base = [&](int i) { return chainBase[i]; };
        auto dir = [&](int i) { return chainDir[i]; };
        auto length = [&](int i) { return double(sk.length[chain[i]]); };
        auto radius = [&](double r) { return std::max(r, double(options.minRadius)); };

        rings.clear();
        double arc = 0;
        for (int i = 0; i < n; ++i) {
            for (int q = 0; q < s; ++q) {
                Ring r;
                r.bone = i;
                r.offset = length(i) * q / s;
                r.arc = arc + r.offset;
                const double f = double(q) / s;
                r.centre = base(i) + r.offset * dir(i);
                r.tangent = dir(i);
                r.radius = radius(sk.radiusBase[chain[i]] * (1 - f) + sk.radiusTip[chain[i]] * f);
                if (q == 0 && i > 0) {  // a joint: bisecting tangent, mean of the two radii
                    const dvec3 tip = base(i - 1) + length(i - 1) * dir(i - 1);
                    r.centre = 0.5 * (tip + base(i));
                    r.tangent = normalizeOr(dir(i - 1) + dir(i), dir(i));
                    // Miter: the ring lies in the bisector plane, where a tube of radius r
                    // is an ellipse 1/cos(half the turn) wide along the turn.
                    const double halfCos = 0.5 * glm::length(dir(i - 1) + dir(i));
                    if (halfCos < 1 - 1e-12 && options.miterLimit > 1) {
                        r.bend = normalizeOr(dir(i) - dir(i - 1), dvec3(0));
                        r.stretch =
                            std::min(double(options.miterLimit), 1 / std::max(halfCos, 1e-6));
                    }
                    r.radius = radius(0.5 * (sk.radiusTip[chain[i - 1]] + sk.radiusBase[chain[i]]));
                }
                rings.push_back(r);
            }
            arc += length(i);
        }
        Ring last;
        last.bone = n - 1;
        last.offset = length(n - 1);
        last.arc = arc;
        last.centre = base(n - 1) + length(n - 1) * dir(n - 1);
        last.tangent = dir(n - 1);
        last.radius = radius(sk.radiusTip[chain[n - 1]]);
        rings.push_back(last);

        // Half blend lengths of the joints: joint i is between chain bones i-1 and i.
        auto halfBlend = [&](int i) {
            const double shorter = std::min(length(i - 1), length(i));
            const double l = options.blendLength > 0
                                 ? std::min(double(options.blendLength), shorter)
                                 : blendFraction * shorter;
            return 0.5 * l;
        };

        const uint32_t start = uint32_t(cage.positions.size());
        const int ringCount = int(rings.size());
        // Double reflection (Wang et al. 2008, Algorithm 1): reflect the frame in the bisector
        // plane of the chord, then in the plane that takes the reflected tangent to the next one.
        dvec3 ref = perpendicular(rings[0].tangent,
                                  toD(rotate(sk.restWorld[chain[0]].rotation, Vec3{1, 0, 0})));
        for (int m = 0; m < ringCount; ++m) {
            const Ring& r = rings[m];
            if (m > 0) {
                const Ring& p = rings[m - 1];
                const dvec3 v1 = r.centre - p.centre;
                const double c1 = glm::dot(v1, v1);
                dvec3 rL = ref, tL = p.tangent;
                if (c1 > 1e-20) {
                    rL = ref - (2 / c1) * glm::dot(v1, ref) * v1;
                    tL = p.tangent - (2 / c1) * glm::dot(v1, p.tangent) * v1;
                }
                const dvec3 v2 = r.tangent - tL;
                const double c2 = glm::dot(v2, v2);
                if (c2 > 1e-20) rL = rL - (2 / c2) * glm::dot(v2, rL) * v2;
                ref = perpendicular(r.tangent, rL);  // re-orthonormalise against round-off
            }
            const dvec3 side = glm::cross(r.tangent, ref);

            // Skin influences of this ring.
            std::array<uint16_t, 4> joints{joint[chain[r.bone]], 0, 0, 0};
            std::array<float, 4> weights{1, 0, 0, 0};
            const bool isLast = m == ringCount - 1;
            if (r.bone > 0 && !isLast) {
                const double h = halfBlend(r.bone);
                if (r.offset < h || (h == 0 && r.offset == 0)) {
                    const double w = blend(h, r.offset);
                    joints = {joint[chain[r.bone]], joint[chain[r.bone - 1]], 0, 0};
                    weights = {float(w), float(1 - w), 0, 0};
                }
            }
            if (r.bone + 1 < n && !isLast) {
                const double h = halfBlend(r.bone + 1);
                const double e = length(r.bone) - r.offset;
                if (e < h) {
                    const double w = blend(h, -e);
                    joints = {joint[chain[r.bone]], joint[chain[r.bone + 1]], 0, 0};
                    weights = {float(1 - w), float(w), 0, 0};
                }
            }
            if (weights[1] == 0) {
                joints[1] = 0;
            }

            for (int j = 0; j < k; ++j) {
                dvec3 o = r.radius * (cosTable[j] * ref + sinTable[j] * side);
                o += (r.stretch - 1) * glm::dot(o, r.bend) * r.bend;
                const dvec3 p = r.centre + o;
                cage.positions.push_back(toVec3(p));
                cage.uvs.push_back({float(j) / k, float(r.arc)});
                cage.joints.push_back(joints);
                cage.weights.push_back(weights);
            }
        }

        // Cap centres, each following its end bone.
        const Ring& r0 = rings.front();
        const Ring& rn = rings.back();
        const uint32_t baseCentre = uint32_t(cage.positions.size());
        cage.positions.push_back(
            toVec3(r0.centre - options.baseCapHeight * r0.radius * r0.tangent));
        cage.uvs.push_back({0, float(-options.baseCapHeight * r0.radius)});
        cage.joints.push_back({joint[chain[0]], 0, 0, 0});
        cage.weights.push_back({1, 0, 0, 0});
        const uint32_t tipCentre = baseCentre + 1;
        cage.positions.push_back(toVec3(rn.centre + options.tipCapHeight * rn.radius * rn.tangent));
        cage.uvs.push_back({0, float(rn.arc + options.tipCapHeight * rn.radius)});
        cage.joints.push_back({joint[chain[n - 1]], 0, 0, 0});
        cage.weights.push_back({1, 0, 0, 0});

        auto vertex = [&](int ring, int j) { return start + uint32_t(ring * k + (j % k)); };
        for (int m = 0; m + 1 < ringCount; ++m) {
            const uint16_t material = sk.material[chain[rings[m].bone]];
            for (int j = 0; j < k; ++j) {
                cage.faceSize.push_back(4);
                cage.faceIndices.insert(
                    cage.faceIndices.end(),
                    {vertex(m, j), vertex(m, j + 1), vertex(m + 1, j + 1), vertex(m + 1, j)});
                cage.faceMaterial.push_back(material);
            }
        }
        // Caps: quads (centre, v[2m], v[2m+1], v[2m+2]) about the tangent (tip) or reversed
        // (base), and one triangle closing an odd ring.
        const int lastRing = ringCount - 1;
        const uint16_t baseMaterial = sk.material[chain[0]];
        const uint16_t tipMaterial = sk.material[chain[n - 1]];
        for (int j = 0; j + 2 <= k; j += 2) {
            cage.faceSize.push_back(4);
            cage.faceIndices.insert(cage.faceIndices.end(),
                                    {baseCentre, vertex(0, j + 2), vertex(0, j + 1), vertex(0, j)});
            cage.faceMaterial.push_back(baseMaterial);
            cage.faceSize.push_back(4);
            cage.faceIndices.insert(
                cage.faceIndices.end(),
                {tipCentre, vertex(lastRing, j), vertex(lastRing, j + 1), vertex(lastRing, j + 2)});
            cage.faceMaterial.push_back(tipMaterial);
        }
        if (k % 2 == 1) {
            cage.faceSize.push_back(3);
            cage.faceIndices.insert(cage.faceIndices.end(),
                                    {baseCentre, vertex(0, 0), vertex(0, k - 1)});
            cage.faceMaterial.push_back(baseMaterial);
            cage.faceSize.push_back(3);
            cage.faceIndices.insert(cage.faceIndices.end(),
                                    {tipCentre, vertex(lastRing, k - 1), vertex(lastRing, 0)});
            cage.faceMaterial.push_back(tipMaterial);
        }
    }
}

std::vector<uint16_t> jointIndices(const Skeleton& skeleton) {
    std::vector<uint16_t> joint(skeleton.size(), 0);
    for (size_t b = 0; b < skeleton.size(); ++b) {
        const int32_t p = skeleton.parent[b];
        joint[b] = b <= kMaxJoint ? uint16_t(b) : (p >= 0 ? joint[p] : uint16_t(0));
    }
    return joint;
}

void computeSmoothNormals(SkinnedMesh& mesh) {
    std::vector<dvec3> sum(mesh.positions.size(), dvec3(0));
    auto pos = [&](uint32_t i) {
        const Vec3& p = mesh.positions[i];
        return dvec3(p.x, p.y, p.z);
    };
    for (size_t t = 0; t + 2 < mesh.indices.size(); t += 3) {
        const uint32_t a = mesh.indices[t], b = mesh.indices[t + 1], c = mesh.indices[t + 2];
        // The unnormalised cross product weights each triangle by its area.
        const dvec3 n = glm::cross(pos(b) - pos(a), pos(c) - pos(a));
        sum[a] += n, sum[b] += n, sum[c] += n;
    }
    mesh.normals.resize(mesh.positions.size());
    for (size_t i = 0; i < sum.size(); ++i)
        mesh.normals[i] = toVec3(normalizeOr(sum[i], dvec3(0, 1, 0)));
}

}  // namespace sylva::turtle
