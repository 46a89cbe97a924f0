#include "turtle/skeleton.h"

#include <cmath>

#include "turtle/rotation.h"

namespace sylva::turtle {
namespace {

struct D3 {
    double x, y, z;
};
struct DQ {
    double x, y, z, w;
};

inline D3 d3(Vec3 v) { return {v.x, v.y, v.z}; }
inline DQ dq(const Quat& q) { return {q.x, q.y, q.z, q.w}; }
inline Vec3 f3(D3 v) { return {float(v.x), float(v.y), float(v.z)}; }

// q normalised, so that a float quaternion's rounding does not scale what it rotates.
inline DQ unit(DQ q) {
    const double n = std::sqrt(q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w);
    if (!(n > 0)) return {0, 0, 0, 1};
    return {q.x / n, q.y / n, q.z / n, q.w / n};
}

inline Quat fq(DQ q) {
    q = unit(q);
    if (q.w < 0) q = {-q.x, -q.y, -q.z, -q.w};  // one sign for each rotation
    return {float(q.x), float(q.y), float(q.z), float(q.w)};
}

inline DQ mul(DQ a, DQ b) {
    return {a.w * b.x + a.x * b.w + a.y * b.z - a.z * b.y,
            a.w * b.y - a.x * b.z + a.y * b.w + a.z * b.x,
            a.w * b.z + a.x * b.y - a.y * b.x + a.z * b.w,
            a.w * b.w - a.x * b.x - a.y * b.y - a.z * b.z};
}

inline DQ conj(DQ q) { return {-q.x, -q.y, -q.z, q.w}; }

// v + 2w (u x v) + 2 u x (u x v) for a unit q = (u, w).
inline D3 rot(DQ q, D3 v) {
    const D3 t{2 * (q.y * v.z - q.z * v.y), 2 * (q.z * v.x - q.x * v.z),
               2 * (q.x * v.y - q.y * v.x)};
    return {v.x + q.w * t.x + (q.y * t.z - q.z * t.y), v.y + q.w * t.y + (q.z * t.x - q.x * t.z),
            v.z + q.w * t.z + (q.x * t.y - q.y * t.x)};
}

// inverse(a) * b in double.
inline Rigid relative(const Rigid& a, const Rigid& b) {
    const DQ ia = conj(unit(dq(a.rotation)));
    const D3 ta = d3(a.translation), tb = d3(b.translation);
    return {fq(mul(ia, unit(dq(b.rotation)))),
            f3(rot(ia, D3{tb.x - ta.x, tb.y - ta.y, tb.z - ta.z}))};
}

}  // namespace

Vec3 transformPoint(const Rigid& r, Vec3 p) {
    const D3 v = rot(unit(dq(r.rotation)), d3(p));
    return f3({v.x + r.translation.x, v.y + r.translation.y, v.z + r.translation.z});
}

Vec3 rotate(const Quat& q, Vec3 v) { return f3(rot(unit(dq(q)), d3(v))); }

Rigid compose(const Rigid& a, const Rigid& b) {
    const DQ qa = unit(dq(a.rotation));
    const D3 t = rot(qa, d3(b.translation));
    return {fq(mul(qa, unit(dq(b.rotation)))),
            f3({t.x + a.translation.x, t.y + a.translation.y, t.z + a.translation.z})};
}

Rigid inverse(const Rigid& r) {
    const DQ iq = conj(unit(dq(r.rotation)));
    const D3 t = rot(iq, d3(r.translation));
    return {fq(iq), f3({-t.x, -t.y, -t.z})};
}

Transform toMatrix(const Rigid& r) {
    const DQ q = unit(dq(r.rotation));
    const double xx = q.x * q.x, yy = q.y * q.y, zz = q.z * q.z;
    const double xy = q.x * q.y, xz = q.x * q.z, yz = q.y * q.z;
    const double wx = q.w * q.x, wy = q.w * q.y, wz = q.w * q.z;
    Transform t;
    auto& m = t.m;
    m[0] = float(1 - 2 * (yy + zz)), m[1] = float(2 * (xy + wz)), m[2] = float(2 * (xz - wy));
    m[4] = float(2 * (xy - wz)), m[5] = float(1 - 2 * (xx + zz)), m[6] = float(2 * (yz + wx));
    m[8] = float(2 * (xz + wy)), m[9] = float(2 * (yz - wx)), m[10] = float(1 - 2 * (xx + yy));
    m[3] = m[7] = m[11] = 0;
    m[12] = r.translation.x, m[13] = r.translation.y, m[14] = r.translation.z;
    m[15] = 1;
    return t;
}

Rigid toRigid(const Transform& t) {
    const auto& m = t.m;
    const double c0[3] = {m[0], m[1], m[2]}, c1[3] = {m[4], m[5], m[6]},
                 c2[3] = {m[8], m[9], m[10]};
    double q[4];
    detail::quatFromColumns(c0, c1, c2, q);
    return {fq(DQ{q[0], q[1], q[2], q[3]}), Vec3{m[12], m[13], m[14]}};
}

Rigid restLocal(const Skeleton& s, size_t b) {
    const int32_t p = s.parent[b];
    if (p < 0) return s.restWorld[b];
    return relative(s.restWorld[static_cast<size_t>(p)], s.restWorld[b]);
}

void restLocalTransforms(const Skeleton& s, std::vector<Rigid>& out) {
    out.resize(s.size());
    for (size_t b = 0; b < s.size(); ++b) out[b] = restLocal(s, b);
}

void inverseBindMatrices(const Skeleton& s, std::vector<Transform>& out) {
    out.resize(s.size());
    for (size_t b = 0; b < s.size(); ++b) out[b] = toMatrix(inverse(s.restWorld[b]));
}

}  // namespace sylva::turtle
