#include "animate/pose.h"

namespace sylva::animate {

void Pose::setIdentity(size_t bones) {
    rotation.assign(bones, glm::quat(1, 0, 0, 0));
    translation.assign(bones, glm::vec3(0));
    scale.assign(bones, 1.0f);
}

void worldTransforms(const Rig& rig, const Pose& pose, std::span<Similarity> world) {
    const size_t n = rig.size();
    const int32_t* parent = rig.parent.data();
    const Similarity* rest = rig.restLocal.data();
    const glm::quat* rotation = pose.rotation.data();
    const glm::vec3* translation = pose.translation.data();
    const float* scale = pose.scale.data();
    Similarity* out = world.data();
    // The previous bone's world transform stays in registers: most bones continue the one
    // drawn just before them, and reading it back from `out` would wait on the stores that
    // just wrote it.
    Similarity previous;
    for (size_t b = 0; b < n; ++b) {
        // local = rest * P, with the rotation of P.t skipped when P has no translation (the
        // usual pose: rotations only), then world = world[parent] * local.
        const Similarity& r = rest[b];
        const glm::quat q = r.rotation * rotation[b];
        glm::vec3 t = r.translation;
        const glm::vec3 pt = translation[b];
        if (pt.x != 0 || pt.y != 0 || pt.z != 0) t += r.scale * (r.rotation * pt);
        const float s = r.scale * scale[b];
        const int32_t p = parent[b];
        Similarity w;
        if (p < 0) {
            w = {q, t, s};
        } else {
            const Similarity& up = size_t(p) + 1 == b ? previous : out[p];
            w = {up.rotation * q, up.translation + up.scale * (up.rotation * t), up.scale * s};
        }
        out[b] = w;
        previous = w;
    }
}

void skinTransforms(const Rig& rig, std::span<const Similarity> world, std::span<Similarity> skin) {
    for (size_t b = 0; b < rig.size(); ++b) skin[b] = compose(world[b], inverse(rig.restWorld[b]));
}

void skinMatrices(const Rig& rig, std::span<const Similarity> world, std::span<Affine> skin) {
    for (size_t b = 0; b < rig.size(); ++b)
        skin[b] = toAffine(compose(world[b], inverse(rig.restWorld[b])));
}

Similarity worldTransformOf(const Rig& rig, const Pose& pose, size_t bone) {
    Similarity w = compose(rig.restLocal[bone], pose.local(bone));
    for (int32_t p = rig.parent[bone]; p >= 0; p = rig.parent[size_t(p)])
        w = compose(compose(rig.restLocal[size_t(p)], pose.local(size_t(p))), w);
    return w;
}

}  // namespace sylva::animate
