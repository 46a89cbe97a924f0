#include "animate/skin.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <cmath>

namespace sylva::animate {
namespace {

// Vertices per parallel task: large enough that scheduling costs nothing next to the work,
// small enough that two cores share a 6,000-vertex cage.
constexpr size_t kGrain = 2048;

inline glm::vec3 normalised(glm::vec3 v) {
    const float len2 = glm::dot(v, v);
    return len2 > 0 ? v * (1 / std::sqrt(len2)) : glm::vec3(0, 1, 0);
}

}  // namespace

void skinLinear(const SkinInput& in, std::span<const Affine> skin,
                std::span<turtle::Vec3> positions, std::span<turtle::Vec3> normals) {
    const size_t n = in.positions.size();
    const bool withNormals = !in.normals.empty() && !normals.empty();
    const Affine* m = skin.data();
    tbb::parallel_for(tbb::blocked_range<size_t>(0, n, kGrain), [&](const auto& range) {
        for (size_t v = range.begin(); v != range.end(); ++v) {
            const std::array<uint16_t, 4>& j = in.joints[v];
            const std::array<float, 4>& w = in.weights[v];
            // The blended matrix sum_k w_k M_k, then one transform: 12 multiply-adds an
            // influence. Unused slots have weight 0 (and joint 0, a valid index).
            glm::vec4 r0 = w[0] * m[j[0]].row[0], r1 = w[0] * m[j[0]].row[1],
                      r2 = w[0] * m[j[0]].row[2];
            for (int k = 1; k < 4; ++k) {
                if (w[k] == 0) continue;
                const Affine& a = m[j[k]];
                r0 += w[k] * a.row[0];
                r1 += w[k] * a.row[1];
                r2 += w[k] * a.row[2];
            }
            const turtle::Vec3 p = in.positions[v];
            const glm::vec4 h(p.x, p.y, p.z, 1);
            positions[v] = {glm::dot(r0, h), glm::dot(r1, h), glm::dot(r2, h)};
            if (withNormals) {
                const turtle::Vec3 q = in.normals[v];
                const glm::vec4 d(q.x, q.y, q.z, 0);
                normals[v] = toTurtle(
                    normalised(glm::vec3(glm::dot(r0, d), glm::dot(r1, d), glm::dot(r2, d))));
            }
        }
    });
}

void toDualQuaternions(std::span<const Similarity> skin, DualQuaternions& out) {
    const size_t n = skin.size();
    out.real.resize(n);
    out.dual.resize(n);
    out.scale.resize(n);
    for (size_t b = 0; b < n; ++b) {
        const glm::quat r = glm::normalize(skin[b].rotation);
        const glm::vec3 t = skin[b].translation;
        out.real[b] = r;
        out.dual[b] = 0.5f * (glm::quat(0, t.x, t.y, t.z) * r);
        out.scale[b] = skin[b].scale;
    }
}

void skinDualQuaternion(const SkinInput& in, const DualQuaternions& skin,
                        std::span<turtle::Vec3> positions, std::span<turtle::Vec3> normals) {
    const size_t n = in.positions.size();
    const bool withNormals = !in.normals.empty() && !normals.empty();
    tbb::parallel_for(tbb::blocked_range<size_t>(0, n, kGrain), [&](const auto& range) {
        for (size_t v = range.begin(); v != range.end(); ++v) {
            const std::array<uint16_t, 4>& j = in.joints[v];
            const std::array<float, 4>& w = in.weights[v];
            const glm::quat pivot = skin.real[j[0]];
            glm::quat real(0, 0, 0, 0), dual(0, 0, 0, 0);
            float scale = 0;
            for (int k = 0; k < 4; ++k) {
                if (w[k] == 0) continue;
                // q and -q are the same rotation: blend each on the pivot's side so that
                // antipodal quaternions add instead of cancelling.
                const float sw = glm::dot(skin.real[j[k]], pivot) < 0 ? -w[k] : w[k];
                real = real + sw * skin.real[j[k]];
                dual = dual + sw * skin.dual[j[k]];
                scale += w[k] * skin.scale[j[k]];
            }
            const float len = glm::length(real);
            if (!(len > 0)) {
                real = glm::quat(1, 0, 0, 0);
                dual = glm::quat(0, 0, 0, 0);
            } else {
                real = real * (1 / len);
                dual = dual * (1 / len);
            }
            // Translation of the unit dual quaternion: 2 dual conj(real) (vector part).
            const glm::quat t = 2.0f * (dual * glm::conjugate(real));
            const turtle::Vec3 p = in.positions[v];
            const glm::vec3 moved = real * (scale * glm::vec3(p.x, p.y, p.z));
            positions[v] = {moved.x + t.x, moved.y + t.y, moved.z + t.z};
            if (withNormals) {
                const turtle::Vec3 q = in.normals[v];
                normals[v] = toTurtle(normalised(real * glm::vec3(q.x, q.y, q.z)));
            }
        }
    });
}

void posePlant(const Rig& rig, const PlantSkin& plant, std::span<const Similarity> world,
               SkinMethod method, PosedPlant& out) {
    const size_t bones = rig.size();
    const size_t refined = plant.refinement ? plant.refinement->refinedVertexCount() : 0;
    const size_t organVertices = plant.organs ? plant.organs->vertexCount() : 0;
    out.positions.resize(refined + organVertices);
    out.normals.resize(refined + organVertices);

    if (method == SkinMethod::Linear) {
        out.matrices.resize(bones);
        skinMatrices(rig, world, out.matrices);
    } else {
        out.transforms.resize(bones);
        skinTransforms(rig, world, out.transforms);
        toDualQuaternions(out.transforms, out.dualQuaternions);
    }
    auto skinInto = [&](const SkinInput& in, std::span<turtle::Vec3> positions,
                        std::span<turtle::Vec3> normals) {
        if (method == SkinMethod::Linear)
            skinLinear(in, out.matrices, positions, normals);
        else
            skinDualQuaternion(in, out.dualQuaternions, positions, normals);
    };

    if (plant.cage && plant.refinement && refined > 0) {
        const turtle::Cage& cage = *plant.cage;
        out.cage.resize(cage.vertexCount());
        skinInto(SkinInput{cage.positions, {}, cage.joints, cage.weights}, out.cage, {});
        const turtle::Refinement& r = *plant.refinement;
        tbb::parallel_for(tbb::blocked_range<size_t>(0, refined, 4 * kGrain),
                          [&](const auto& range) {
                              turtle::applyStencils(r, out.cage.data(), out.positions.data(),
                                                    range.begin(), range.end());
                          });
        turtle::refinedNormals(r, out.positions.data(), out.normals.data(), out.normalWork);
    }
    if (organVertices > 0) {
        const turtle::SkinnedMesh& o = *plant.organs;
        skinInto(SkinInput{o.positions, o.normals, o.joints, o.weights},
                 std::span(out.positions).subspan(refined),
                 std::span(out.normals).subspan(refined));
    }
}

}  // namespace sylva::animate
