#include "animate/pose.h"

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include <cstddef>

namespace sylva::animate {

void Pose::setIdentity(size_t bones) {
    rotation.assign(bones, glm::quat(1, 0, 0, 0));
    translation.assign(bones, glm::vec3(0));
    scale.assign(bones, 1.0f);
}

#if defined(__SSE2__)
namespace {

// The forward pass in SSE2 (every x86-64 has it): a quaternion product and a vector rotation
// are a dozen vector instructions instead of some fifty scalar ones, and the pass is
// arithmetic-bound (bench/animate_bench BM_WorldTransforms; 1.35x the scalar GLM pass on a million
// bones, same results to float rounding). A quaternion is (x, y, z, w) in the lanes, as glm::quat
// stores it; a translation and its scale load together as (tx, ty, tz, s), as Similarity stores
// them.
static_assert(offsetof(glm::quat, x) == 0 && offsetof(glm::quat, w) == 12);
static_assert(offsetof(Similarity, translation) == 16 && offsetof(Similarity, scale) == 28);
static_assert(sizeof(Similarity) == 32);

template <int i>
inline __m128 lane(__m128 v) {
    return _mm_shuffle_ps(v, v, _MM_SHUFFLE(i, i, i, i));
}

// Hamilton product a * b.
inline __m128 quatMul(__m128 a, __m128 b) {
    // r = aw b + ax (bw, -bz, by, -bx) + ay (bz, bw, -bx, -by) + az (-by, bx, bw, -bz)
    const __m128 s1 = _mm_castsi128_ps(_mm_set_epi32(int(0x80000000), 0, int(0x80000000), 0));
    const __m128 s2 = _mm_castsi128_ps(_mm_set_epi32(int(0x80000000), int(0x80000000), 0, 0));
    const __m128 s3 = _mm_castsi128_ps(_mm_set_epi32(int(0x80000000), 0, 0, int(0x80000000)));
    const __m128 b1 = _mm_xor_ps(_mm_shuffle_ps(b, b, _MM_SHUFFLE(0, 1, 2, 3)), s1);
    const __m128 b2 = _mm_xor_ps(_mm_shuffle_ps(b, b, _MM_SHUFFLE(1, 0, 3, 2)), s2);
    const __m128 b3 = _mm_xor_ps(_mm_shuffle_ps(b, b, _MM_SHUFFLE(2, 3, 0, 1)), s3);
    const __m128 r01 = _mm_add_ps(_mm_mul_ps(lane<3>(a), b), _mm_mul_ps(lane<0>(a), b1));
    const __m128 r23 = _mm_add_ps(_mm_mul_ps(lane<1>(a), b2), _mm_mul_ps(lane<2>(a), b3));
    return _mm_add_ps(r01, r23);
}

// (a.y b.z - a.z b.y, a.z b.x - a.x b.z, a.x b.y - a.y b.x, 0) for w lanes a.w = b.w = 0, or
// any w: the w lane of the result is then 0 as well.
inline __m128 cross(__m128 a, __m128 b) {
    const __m128 aYzx = _mm_shuffle_ps(a, a, _MM_SHUFFLE(3, 0, 2, 1));
    const __m128 bYzx = _mm_shuffle_ps(b, b, _MM_SHUFFLE(3, 0, 2, 1));
    const __m128 c = _mm_sub_ps(_mm_mul_ps(a, bYzx), _mm_mul_ps(aYzx, b));  // z, x, y order
    return _mm_shuffle_ps(c, c, _MM_SHUFFLE(3, 0, 2, 1));
}

// q v q* for a unit q: v + 2 w (u x v) + 2 u x (u x v), u the vector part of q. The w lane of
// v must be 0; the result's w lane is 0.
inline __m128 rotate(__m128 q, __m128 v) {
    const __m128 u = _mm_and_ps(q, _mm_castsi128_ps(_mm_set_epi32(0, -1, -1, -1)));
    const __m128 uv = cross(u, v);
    const __m128 uuv = cross(u, uv);
    const __m128 two = _mm_set1_ps(2.0f);
    return _mm_add_ps(v, _mm_mul_ps(two, _mm_add_ps(_mm_mul_ps(lane<3>(q), uv), uuv)));
}

}  // namespace

void worldTransforms(const Rig& rig, const Pose& pose, std::span<Similarity> world) {
    const size_t n = rig.size();
    const int32_t* parent = rig.parent.data();
    const Similarity* rest = rig.restLocal.data();
    const glm::quat* rotation = pose.rotation.data();
    const glm::vec3* translation = pose.translation.data();
    const float* scale = pose.scale.data();
    Similarity* out = world.data();
    const __m128 xyzMask = _mm_castsi128_ps(_mm_set_epi32(0, -1, -1, -1));
    const __m128 wMask = _mm_castsi128_ps(_mm_set_epi32(-1, 0, 0, 0));
    // (v.xyz, scale in lane 0 of s)
    auto withScale = [&](__m128 v, __m128 s) {
        return _mm_or_ps(_mm_and_ps(v, xyzMask), _mm_and_ps(lane<0>(s), wMask));
    };
    // The previous bone's world transform stays in registers: most bones continue the one
    // drawn just before them, and reading it back from `out` would wait on the stores that
    // just wrote it.
    __m128 previousRotation = _mm_set_ps(1, 0, 0, 0), previousOffset = _mm_set_ps(1, 0, 0, 0);
    for (size_t b = 0; b < n; ++b) {
        // local = rest * P: rotation rest.q P.q, translation rest.t + rest.s rest.q P.t (the
        // rotation skipped when P has no translation, the usual pose), scale rest.s P.s.
        const float* r = reinterpret_cast<const float*>(rest + b);
        const __m128 restRotation = _mm_loadu_ps(r);
        const __m128 restOffset = _mm_loadu_ps(r + 4);  // (tx, ty, tz, s)
        const __m128 q = quatMul(restRotation, _mm_loadu_ps(&rotation[b].x));
        __m128 t = _mm_and_ps(restOffset, xyzMask);
        const glm::vec3 pt = translation[b];
        if (pt.x != 0 || pt.y != 0 || pt.z != 0) {
            const __m128 moved = rotate(restRotation, _mm_set_ps(0, pt.z, pt.y, pt.x));
            t = _mm_add_ps(t, _mm_mul_ps(lane<3>(restOffset), moved));
        }
        const __m128 s = _mm_mul_ss(lane<3>(restOffset), _mm_load_ss(scale + b));
        const int32_t p = parent[b];
        __m128 worldRotation, worldOffset;
        if (p < 0) {
            worldRotation = q;
            worldOffset = withScale(t, s);
        } else {
            __m128 upRotation = previousRotation, upOffset = previousOffset;
            if (size_t(p) + 1 != b) {
                const float* u = reinterpret_cast<const float*>(out + p);
                upRotation = _mm_loadu_ps(u);
                upOffset = _mm_loadu_ps(u + 4);
            }
            const __m128 upScale = lane<3>(upOffset);
            worldRotation = quatMul(upRotation, q);
            const __m128 moved = _mm_mul_ps(upScale, rotate(upRotation, t));
            // (up.t + up.s R t, up.s s): the w lane of `moved` is 0, that of upOffset up.s.
            worldOffset = withScale(_mm_add_ps(upOffset, moved), _mm_mul_ss(upScale, s));
        }
        float* o = reinterpret_cast<float*>(out + b);
        _mm_storeu_ps(o, worldRotation);
        _mm_storeu_ps(o + 4, worldOffset);
        previousRotation = worldRotation;
        previousOffset = worldOffset;
    }
}

#else  // no SSE2: the same pass in GLM's scalar arithmetic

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
            // A copy, not a reference: GCC 12 at -O3 miscompiles the reference form (it reads
            // `previous` as the identity; pose_test's hand-built chain catches it).
            const Similarity up = size_t(p) + 1 == b ? previous : out[p];
            w = {up.rotation * q, up.translation + up.scale * (up.rotation * t), up.scale * s};
        }
        out[b] = w;
        previous = w;
    }
}

#endif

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
