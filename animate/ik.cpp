#include "animate/ik.h"

#include <algorithm>
#include <cmath>

namespace sylva::animate {

namespace {

constexpr float kPi = 3.14159265358979f;
const glm::vec3 kBoneAxis(0, 1, 0);
// FABRIK starts from arcFirstPass's curve when the tip starts farther than this fraction of the
// chain's reach from the target.
constexpr float kArcStart = 0.03f;

// q / |q| with one division (GLM divides each component).
inline glm::quat unitQuat(glm::quat q) {
    const float k = 1 / std::sqrt(glm::dot(q, q));
    return {q.w * k, q.x * k, q.y * k, q.z * k};
}

// The smallest rotation taking unit vector u to unit vector v (half-angle construction: the
// quaternion (1 + u.v, u x v) normalised). Opposite vectors turn by pi about an axis normal to u.
glm::quat rotationBetweenUnit(glm::vec3 u, glm::vec3 v) {
    const float d = glm::dot(u, v);
    if (d < -0.999999f) {
        glm::vec3 axis =
            glm::cross(u, std::abs(u.x) < 0.9f ? glm::vec3(1, 0, 0) : glm::vec3(0, 1, 0));
        axis = glm::normalize(axis);
        return {0, axis.x, axis.y, axis.z};
    }
    const glm::vec3 c = glm::cross(u, v);
    return unitQuat(glm::quat(1 + d, c.x, c.y, c.z));
}

// exp of a rotation vector: the turn by |w| about w / |w|.
glm::quat rotationFromVector(glm::vec3 w) {
    const float angle = glm::length(w);
    if (angle < 1e-8f) return glm::normalize(glm::quat(1, 0.5f * w.x, 0.5f * w.y, 0.5f * w.z));
    const float s = std::sin(0.5f * angle) / angle;
    return {std::cos(0.5f * angle), s * w.x, s * w.y, s * w.z};
}

// The turn by about |w| about w / |w|, without trigonometry: (1, w / 2) normalised turns by
// 2 atan(|w| / 2) = |w| (1 - |w|^2 / 12 + ...), within 2% for the steps of at most 0.5 rad the
// gradient solvers take, which only scales their step.
glm::quat turnFromVector(glm::vec3 w) {
    return unitQuat(glm::quat(1, 0.5f * w.x, 0.5f * w.y, 0.5f * w.z));
}

// Joint limits as cosines and sines of the half angles (swing, then twist), so that testing and
// clamping a rotation needs no trigonometry: a unit quaternion with w >= 0 turns by more than a
// when w < cos(a / 2).
glm::vec4 halfAngles(const JointLimits& limits) {
    return {std::cos(0.5f * limits.swing), std::sin(0.5f * limits.swing),
            std::cos(0.5f * limits.twist), std::sin(0.5f * limits.twist)};
}

// clampToLimits with the half angles precomputed.
glm::quat clampHalf(glm::quat q, glm::vec4 half) {
    if (half.x <= 0 && half.z <= 0) return q;  // both limits pi: free
    if (q.w < 0) q = -q;
    // Inside both limits, the common case, tested without a root: the swing part's w is
    // sqrt(w^2 + y^2) and the twist part's w is w / sqrt(w^2 + y^2).
    const float wy = q.w * q.w + q.y * q.y;
    if (wy >= half.x * std::abs(half.x) && q.w * q.w >= half.z * std::abs(half.z) * wy) return q;
    // Swing-twist about +Y: twist = (w, 0, y, 0) normalised, swing = q twist^-1 (no y part).
    const float tn = std::sqrt(q.w * q.w + q.y * q.y);
    glm::quat twist = tn > 1e-9f ? glm::quat(q.w / tn, 0, q.y / tn, 0) : glm::quat(1, 0, 0, 0);
    glm::quat swing = q * glm::conjugate(twist);
    bool changed = false;
    if (twist.w < half.z) {
        twist = glm::quat(half.z, 0, std::copysign(half.w, twist.y), 0);
        changed = true;
    }
    if (swing.w < 0) swing = -swing;
    if (swing.w < half.x) {
        const glm::vec3 axis(swing.x, swing.y, swing.z);
        const float s = glm::length(axis);
        if (s > 0) {
            const glm::vec3 v = (half.y / s) * axis;
            swing = glm::quat(half.x, v.x, v.y, v.z);
            changed = true;
        }
    }
    return changed ? unitQuat(swing * twist) : q;
}

// q^m for m in [0, 1]: the same axis, m times the angle (slerp from the identity).
glm::quat scaleRotation(glm::quat q, float m) {
    if (m >= 1) return q;
    if (q.w < 0) q = -q;
    const glm::vec3 v(q.x, q.y, q.z);
    const float s = glm::length(v);
    if (s < 1e-9f) return glm::quat(1, 0, 0, 0);
    const float half = m * std::atan2(s, q.w);
    const float k = std::sin(half) / s;
    return {std::cos(half), k * v.x, k * v.y, k * v.z};
}

// Angle between two unit vectors, accurate near 0 and pi (atan2 of the sine and the cosine).
float angleBetween(glm::vec3 a, glm::vec3 b) {
    return std::atan2(glm::length(glm::cross(a, b)), glm::dot(a, b));
}

// The chain being solved: the workspace arrays plus what stays fixed during a solve. Joint k
// turns about its base position[k]; with the rotation F_k = world[k-1] * frame[k] of the
// parent's frame at that joint, world[k] = F_k * local[k] and
// position[k+1] = position[k] + scale[k] * world[k] * offset[k].
struct Chain {
    IkWorkspace& w;
    size_t n = 0;                // bones
    size_t active = 0;           // bones that carry the effector: n, or n - 1 with an aim
    glm::quat base{1, 0, 0, 0};  // world rotation of the first bone's parent
    glm::vec3 target{0, 0, 0};   // what position[active] reaches for
    glm::vec3 goal{0, 0, 0};     // the tip's target
    glm::vec3 aim{0, 0, 0};      // unit aim, when `aimed`
    bool aimed = false;

    glm::quat parentWorld(size_t k) const { return k == 0 ? base : w.world[k - 1]; }
    glm::quat jointFrame(size_t k) const { return parentWorld(k) * w.frame[k]; }

    // Forward kinematics from joint `from` to the tip.
    void forward(size_t from) {
        for (size_t k = from; k < n; ++k) {
            w.world[k] = jointFrame(k) * w.local[k];
            w.position[k + 1] = w.position[k] + w.scale[k] * (w.world[k] * w.offset[k]);
        }
    }

    // Sets joint k to local rotation q (clamped to its limits) and returns the world turn that
    // took the old world[k] to the new one, so the caller can carry points downstream along.
    // world[k] and the positions beyond k are not updated.
    glm::quat setJoint(size_t k, glm::quat q) {
        const glm::quat frameK = jointFrame(k);
        const glm::quat clamped = clampHalf(glm::normalize(q), w.limits[k]);
        const glm::quat turn = frameK * clamped * glm::conjugate(w.world[k]);
        w.local[k] = clamped;
        return turn;
    }

    // Turns joint k by the world rotation r (clamped to the limits).
    glm::quat turnJoint(size_t k, glm::quat r) {
        return setJoint(k, glm::conjugate(jointFrame(k)) * r * w.world[k]);
    }

    // With an aim: the last bone turned (the smallest turn, keeping its twist) to point along
    // the aim, within its limits.
    void aimLast() {
        if (!aimed) return;
        const size_t k = n - 1;
        const glm::quat frameK = jointFrame(k);
        const glm::vec3 want = glm::conjugate(frameK) * aim;
        const glm::vec3 have = w.local[k] * kBoneAxis;
        w.local[k] =
            clampHalf(glm::normalize(rotationBetweenUnit(glm::normalize(have), want) * w.local[k]),
                      w.limits[k]);
        forward(k);
    }

    float effectorError() const { return glm::length(w.position[active] - target); }
    float tipError() const { return glm::length(w.position[n] - goal); }
    float aimError() const {
        return aimed ? angleBetween(glm::normalize(w.world[n - 1] * kBoneAxis), aim) : 0.0f;
    }
    float reach() const {
        float r = 0;
        for (size_t k = 0; k < active; ++k) r += w.length[k];
        return r;
    }
};

template <class T>
void fit(std::vector<T>& v, size_t n) {
    if (v.size() < n) v.resize(n);
}

// Validates the chain and loads it into the workspace. False (and nothing read) when invalid.
bool load(const Rig& rig, std::span<const uint32_t> chain, const Pose& pose,
          const IkOptions& options, Chain& c) {
    const size_t n = chain.size();
    if (n == 0 || pose.size() != rig.size() || pose.translation.size() != rig.size() ||
        pose.scale.size() != rig.size())
        return false;
    for (size_t k = 0; k < n; ++k) {
        if (chain[k] >= rig.size()) return false;
        if (k > 0 && rig.parent[chain[k]] != int32_t(chain[k - 1])) return false;
    }
    IkWorkspace& w = c.w;
    fit(w.local, n);
    fit(w.frame, n);
    fit(w.world, n);
    fit(w.offset, n);
    fit(w.scale, n);
    fit(w.position, n + 1);
    fit(w.scratch, n + 1);
    fit(w.gradient, n);
    fit(w.saved, n);
    fit(w.mobility, n);
    fit(w.limits, n);
    fit(w.length, n);
    fit(w.childAxis, n);
    fit(w.coneSafe, n);
    c.n = n;

    const int32_t parent = rig.parent[chain[0]];
    const Similarity parentWorld =
        parent >= 0 ? worldTransformOf(rig, pose, size_t(parent)) : Similarity{};
    c.base = parentWorld.rotation;
    float minStiffness = 1;
    for (size_t k = 0; k < n; ++k) minStiffness = std::min(minStiffness, rig.stiffness[chain[k]]);
    for (size_t k = 0; k < n; ++k) {
        const uint32_t b = chain[k];
        const Similarity& rest = rig.restLocal[b];
        w.frame[k] = rest.rotation;
        w.local[k] = glm::normalize(pose.rotation[b]);
        w.scale[k] = (k == 0 ? parentWorld.scale : w.scale[k - 1]) * rest.scale * pose.scale[b];
        const glm::vec3 base = apply(rest, pose.translation[b]);
        if (k == 0)
            w.position[0] = apply(parentWorld, base);
        else
            w.offset[k - 1] = base;
        const float stiffness = rig.stiffness[b];
        const float e = options.stiffnessExponent;
        w.mobility[k] = !(stiffness > 0) || e == 0 ? 1.0f
                        : e == 1                   ? minStiffness / stiffness
                                                   : std::pow(minStiffness / stiffness, e);
    }
    w.offset[n - 1] = glm::vec3(0, rig.length[chain[n - 1]], 0);
    for (size_t k = 0; k + 1 < n; ++k) w.childAxis[k] = w.frame[k + 1] * kBoneAxis;
    w.childAxis[n - 1] = kBoneAxis;
    // The limits' half-angle cosines and the cone bounds cost trigonometry: computed again only
    // for bones whose limits or rest bend differ from the last solve with this workspace.
    for (size_t k = 0; k < n; ++k) {
        const JointLimits& limits = rig.limits[chain[k]];
        const float nextSwing = k + 1 < n ? rig.limits[chain[k + 1]].swing : kPi;
        const float offsetLength = glm::length(w.offset[k]);
        w.length[k] = w.scale[k] * offsetLength;
        const float bendCos =
            offsetLength > 0 ? glm::dot(w.childAxis[k], w.offset[k]) / offsetLength : 1.0f;
        const glm::vec4 key(limits.swing, limits.twist, nextSwing, bendCos);
        if (k < w.constantsKey.size() && w.constantsKey[k] == key) continue;
        fit(w.constantsKey, k + 1);
        w.constantsKey[k] = key;
        w.limits[k] = halfAngles(limits);
        const float bend = std::acos(std::clamp(bendCos, -1.0f, 1.0f));
        w.coneSafe[k] = nextSwing >= kPi ? -2.0f : std::cos(std::max(0.0f, nextSwing - bend));
    }
    return true;
}

// The loop every solver shares: `step` does one iteration (leaving position[] current) and
// returns true when the solve is over regardless of the error (FABRIK's unreachable target);
// the aim is applied after each step. `finish` is called before the loop ends and returns true
// when it changed the chain (FABRIK's point iterations turned into rotations), which is then
// measured again: a solve is reached only as measured on its rotations.
template <class Step, class Finish>
IkResult iterate(Chain& c, const IkOptions& options, IkResult result, Step&& step,
                 Finish&& finish) {
    c.forward(0);
    c.aimLast();
    auto done = [&](float error, float aimError) {
        return error <= options.tolerance && (!c.aimed || aimError <= options.aimTolerance);
    };
    result.error = c.tipError();
    result.aimError = c.aimError();
    result.iterations = 0;
    if (done(result.error, result.aimError)) {
        result.status = IkStatus::Reached;
        return result;
    }
    // Progress is judged on the tip error plus the aim error as an arc at the last bone's tip.
    const float aimArm = c.w.length[c.n - 1];
    float previous = result.error + aimArm * result.aimError;
    int stalled = 0;
    for (int it = 1; it <= options.maxIterations; ++it) {
        const bool final = step();
        c.aimLast();
        result.iterations = it;
        result.error = c.tipError();
        result.aimError = c.aimError();
        if (done(result.error, result.aimError)) {
            if (finish()) {
                result.error = c.tipError();
                result.aimError = c.aimError();
            }
            if (done(result.error, result.aimError)) {
                result.status = IkStatus::Reached;
                return result;
            }
        }
        const float total = result.error + aimArm * result.aimError;
        stalled = previous - total < options.stallRatio * previous ? stalled + 1 : 0;
        previous = std::min(previous, total);
        if (final || stalled >= options.stallIterations) {
            if (finish()) result.error = c.tipError();
            result.status = IkStatus::Stalled;
            return result;
        }
    }
    if (finish()) result.error = c.tipError();
    result.status = IkStatus::IterationCap;
    return result;
}

IkResult iterate(Chain& c, const IkOptions& options, IkResult result, auto&& step) {
    return iterate(c, options, result, step, [] { return false; });
}

// Turns every active joint k by the world rotation vector scratch[k], all at once (each about
// its own base, the frames of the last forward pass), scaled down together when the largest
// exceeds maxStep so the direction of the step is kept; then forward kinematics.
void applyTurns(Chain& c, float maxStep) {
    float largest = 0;
    for (size_t k = 0; k < c.active; ++k) largest = std::max(largest, glm::length(c.w.scratch[k]));
    const float shrink = largest > maxStep ? maxStep / largest : 1.0f;
    for (size_t k = 0; k < c.active; ++k) c.turnJoint(k, turnFromVector(shrink * c.w.scratch[k]));
    c.forward(0);
}

// Cyclic coordinate descent (Wang & Chen 1991): from the joint nearest the tip to the root,
// each joint turns by the smallest rotation that puts the effector on the line from the joint
// to the target, scaled by its mobility and clamped to its limits; the effector is carried
// along with the actual (clamped) turn.
bool stepCcd(Chain& c) {
    glm::vec3 effector = c.w.position[c.active];
    for (size_t k = c.active; k-- > 0;) {
        const glm::vec3 pivot = c.w.position[k];
        const glm::vec3 toEffector = effector - pivot;
        const glm::vec3 toTarget = c.target - pivot;
        const float a = glm::length(toEffector), b = glm::length(toTarget);
        if (a < 1e-9f || b < 1e-9f) continue;
        const glm::quat r =
            scaleRotation(rotationBetweenUnit(toEffector / a, toTarget / b), c.w.mobility[k]);
        effector = pivot + c.turnJoint(k, r) * toEffector;
    }
    c.forward(0);
    return false;
}

// Jacobian transpose (Buss 2004, section 5). A ball joint at p has three columns, one per world
// axis a: the effector moves along cross(a, e - p) per radian, so the transpose's step for that
// axis is dot(cross(a, e - p), t - e) and the three together give the rotation vector
// (e - p) x (t - e). Weighted by mobility: dtheta_k = alpha m_k (e - p_k) x (t - e), with
// alpha = <d, J W J^T d> / |J W J^T d|^2 (d = t - e), the step that best reduces the error
// along J W J^T d to first order.
bool stepJacobianTranspose(Chain& c, float maxStep) {
    const glm::vec3 effector = c.w.position[c.active];
    const glm::vec3 d = c.target - effector;
    glm::vec3 moved(0);  // J W J^T d
    for (size_t k = 0; k < c.active; ++k) {
        const glm::vec3 arm = effector - c.w.position[k];
        c.w.scratch[k] = c.w.mobility[k] * glm::cross(arm, d);
        moved += glm::cross(c.w.scratch[k], arm);
    }
    const float denom = glm::dot(moved, moved);
    if (denom < 1e-30f) return false;
    const float alpha = glm::dot(d, moved) / denom;
    for (size_t k = 0; k < c.active; ++k) c.w.scratch[k] *= alpha;
    applyTurns(c, maxStep);
    return false;
}

// Damped least squares (Buss 2004, section 6; Wampler 1986; Nakamura & Hanafusa 1986),
// weighted by mobility: dtheta = W J^T (J W J^T + lambda^2 I)^-1 d. With the joint's block
// J_k x = x cross r_k (r_k = e - p_k), J_k J_k^T = |r|^2 I - r r^T, so the 3x3 system is summed
// over the joints and solved directly; dtheta_k = m_k r_k x y.
bool stepDampedLeastSquares(Chain& c, float lambda, float maxStep) {
    const glm::vec3 effector = c.w.position[c.active];
    const glm::vec3 d = c.target - effector;
    float xx = 0, yy = 0, zz = 0, xy = 0, xz = 0, yz = 0;
    for (size_t k = 0; k < c.active; ++k) {
        const glm::vec3 r = effector - c.w.position[k];
        const float m = c.w.mobility[k];
        const float rr = glm::dot(r, r);
        xx += m * (rr - r.x * r.x);
        yy += m * (rr - r.y * r.y);
        zz += m * (rr - r.z * r.z);
        xy -= m * r.x * r.y;
        xz -= m * r.x * r.z;
        yz -= m * r.y * r.z;
    }
    const float l2 = lambda * lambda;
    xx += l2;
    yy += l2;
    zz += l2;
    // Symmetric positive definite 3x3: solve by the adjugate.
    const float c00 = yy * zz - yz * yz, c01 = xz * yz - xy * zz, c02 = xy * yz - xz * yy;
    const float c11 = xx * zz - xz * xz, c12 = xy * xz - xx * yz, c22 = xx * yy - xy * xy;
    const float det = xx * c00 + xy * c01 + xz * c02;
    if (!(det > 0)) return false;
    const glm::vec3 y =
        glm::vec3(c00 * d.x + c01 * d.y + c02 * d.z, c01 * d.x + c11 * d.y + c12 * d.z,
                  c02 * d.x + c12 * d.y + c22 * d.z) /
        det;
    for (size_t k = 0; k < c.active; ++k) {
        const glm::vec3 r = effector - c.w.position[k];
        c.w.scratch[k] = c.w.mobility[k] * glm::cross(r, y);
    }
    applyTurns(c, maxStep);
    return false;
}

// Turns joint k (its parent's world rotation current) so that its bone's offset points along
// `direction` (unit), by the smallest turn, within limits; then updates world[k] and
// position[k + 1].
void pointJoint(Chain& c, size_t k, glm::vec3 direction) {
    IkWorkspace& w = c.w;
    const glm::quat frameK = c.jointFrame(k);
    if (w.length[k] > 0) {
        // In the joint's frame: the bone's direction there, and the one wanted.
        const glm::vec3 have = (w.scale[k] / w.length[k]) * (w.local[k] * w.offset[k]);
        const glm::vec3 want = glm::conjugate(frameK) * direction;
        w.local[k] = clampHalf(unitQuat(rotationBetweenUnit(have, want) * w.local[k]), w.limits[k]);
    }
    w.world[k] = frameK * w.local[k];
    w.position[k + 1] = w.position[k] + w.scale[k] * (w.world[k] * w.offset[k]);
}

// An unreachable target: every active bone, from the base up, pointed along the line from the
// chain's base to the target (the smallest turn, within limits), whatever the bone's mobility:
// the straight chain is where the tip-to-target distance is least.
void straighten(Chain& c) {
    const glm::vec3 direction = glm::normalize(c.target - c.w.position[0]);
    for (size_t k = 0; k < c.active; ++k) pointJoint(c, k, direction);
    c.forward(c.active);
}

// FABRIK (Aristidou & Lasenby 2011). Backward: the effector is put on the target and each
// joint, from the tip down, on the line to its old position at its bone's length from the one
// after it. Forward: from the fixed base up, each bone is turned toward the joint the backward
// pass placed after it: the smallest turn, clamped to its limits, so the forward pass is
// forward kinematics and the chain stays a chain of rotations. Stiffness acts in the backward
// pass (a bone moves m of the way to its new direction); in the forward pass too it made FABRIK
// stall short of targets, the two passes undoing each other.
// An unreachable target (farther than the chain's length) points every bone at it in one pass,
// as in the paper.
// `u` turned toward `v` (unit vectors) until it is at angle s from v: cos s v + sin s (the part
// of u normal to v, normalised). For a cone of half-angle s about v; `cone` holds cos and sin
// of s / 2.
glm::vec3 ontoCone(glm::vec3 u, glm::vec3 v, glm::vec4 cone) {
    const glm::vec3 normal = u - glm::dot(u, v) * v;
    const float nl = glm::length(normal);
    if (!(nl > 1e-9f)) return u;
    const float cosS = cone.x * cone.x - cone.y * cone.y, sinS = 2 * cone.x * cone.y;
    return cosS * v + (sinS / nl) * normal;
}

// FABRIK on points alone, as the paper states it, which is what makes it cheap: each bone a
// direction, no rotation. Joint limits enter as cones about the previous bone's direction (the
// rest bends between bones and the twist ignored: finishFabrikPoints clamps exactly), and the
// first joint's cone is about its fixed rest direction. position[] holds the points.
void stepFabrikPoints(Chain& c, glm::vec3 firstAxis) {
    IkWorkspace& w = c.w;
    glm::vec3* placed = w.scratch.data();
    placed[c.active] = c.target;
    // Reciprocal square roots and products rather than divisions: the passes are a chain of
    // dependent steps, and a division's latency is what they wait on.
    glm::vec3 after(0);  // the direction the backward pass gave bone k + 1
    bool hasAfter = false;
    for (size_t k = c.active; k-- > 0;) {
        const glm::vec3 back = w.position[k] - placed[k + 1];
        const float len2 = glm::dot(back, back);
        if (!(len2 > 1e-24f) || !(w.length[k] > 0)) {
            placed[k] = w.position[k];
            hasAfter = false;
            continue;
        }
        glm::vec3 direction = (-1 / std::sqrt(len2)) * back;
        const float m = w.mobility[k];
        if (m < 1) {
            // (1 - m) was + m direction, was the bone's old direction, scaled by its length (it
            // is normalised anyway): no division by the length.
            const glm::vec3 blend =
                (1 - m) * (w.position[k + 1] - w.position[k]) + (m * w.length[k]) * direction;
            const float bl2 = glm::dot(blend, blend);
            if (bl2 > 1e-12f * w.length[k] * w.length[k]) direction = (1 / std::sqrt(bl2)) * blend;
        }
        if (hasAfter) {
            const glm::vec4 cone = w.limits[k + 1];
            if (cone.x > 0 && glm::dot(direction, after) < cone.x * cone.x - cone.y * cone.y)
                direction = ontoCone(direction, after, cone);
        }
        placed[k] = placed[k + 1] - w.length[k] * direction;
        after = direction;
        hasAfter = true;
    }
    glm::vec3 previous = firstAxis;
    for (size_t k = 0; k < c.active; ++k) {
        if (!(w.length[k] > 0)) {
            w.position[k + 1] = w.position[k];
            continue;
        }
        const glm::vec3 toward = placed[k + 1] - w.position[k];
        const float len2 = glm::dot(toward, toward);
        glm::vec3 direction = len2 > 1e-24f ? (1 / std::sqrt(len2)) * toward : previous;
        const glm::vec4 cone = w.limits[k];
        if (cone.x > 0 && glm::dot(direction, previous) < cone.x * cone.x - cone.y * cone.y)
            direction = ontoCone(direction, previous, cone);
        w.position[k + 1] = w.position[k] + w.length[k] * direction;
        previous = direction;
    }
}

// cos and sin of x for |x| <= 2 pi + 0.1, without a library call: the Taylor series of x / 4
// (to x^11 / 11!, within 5e-7 at pi / 2) and the double-angle formulas twice.
glm::vec2 cosSin(float x) {
    const float h = 0.25f * x, h2 = h * h;
    float co =
        1 + h2 * (-1 / 2.0f +
                  h2 * (1 / 24.0f + h2 * (-1 / 720.0f + h2 * (1 / 40320.0f - h2 / 3628800.0f))));
    float si =
        h *
        (1 + h2 * (-1 / 6.0f + h2 * (1 / 120.0f + h2 * (-1 / 5040.0f +
                                                        h2 * (1 / 362880.0f - h2 / 39916800.0f)))));
    for (int i = 0; i < 2; ++i) {
        const float c2 = co * co - si * si;
        si = 2 * si * co;
        co = c2;
    }
    return {co, si};
}

// arcFirstPass's curve for bones first..n-1, from position[first], the first of them leaning
// toward `firstAxis`.
bool arcFrom(Chain& c, size_t first, glm::vec3 firstAxis) {
    IkWorkspace& w = c.w;
    const size_t n = c.active;
    const glm::vec3 chord = c.target - w.position[first];
    const float d = glm::length(chord);
    float reach = 0, turnSum = 0;
    for (size_t k = first; k < n; ++k) {
        reach += w.length[k];
        if (k > first && w.length[k] > 0) turnSum += w.mobility[k];
    }
    if (!(d > 1e-6f * reach) || !(turnSum > 0)) return false;
    const glm::vec3 along = chord / d;
    glm::vec3 side = firstAxis - glm::dot(firstAxis, along) * along;
    float sideLength = glm::length(side);
    if (!(sideLength > 1e-4f)) {  // rest direction along the chord: any normal serves
        side =
            glm::cross(along, std::abs(along.x) < 0.9f ? glm::vec3(1, 0, 0) : glm::vec3(0, 1, 0));
        sideLength = glm::length(side);
    }
    side /= sideLength;
    // The curve's direction angles, bone k at -B C_k (turning away from `side`); C_k in
    // scratch[k].x, cos and sin of B C_k in scratch[k].y, .z.
    glm::vec3* turn = w.scratch.data();
    float cumulative = 0;
    for (size_t k = first; k < n; ++k) {
        if (k > first && w.length[k] > 0) cumulative += w.mobility[k];
        turn[k].x = cumulative;
    }
    // |T(B)|^2 - d^2 and its derivative, T(B) = sum_k l_k (cos B C_k, -sin B C_k).
    glm::vec2 tip(0);
    auto evaluate = [&](float b, float& derivative) {
        glm::vec2 t(0), dt(0);
        for (size_t k = first; k < n; ++k) {
            const glm::vec2 cs = cosSin(b * turn[k].x);
            turn[k].y = cs.x;
            turn[k].z = cs.y;
            t += w.length[k] * glm::vec2(cs.x, -cs.y);
            dt += (w.length[k] * turn[k].x) * glm::vec2(-cs.y, -cs.x);
        }
        tip = t;
        derivative = 2 * glm::dot(t, dt);
        return glm::dot(t, t) - d * d;
    };
    // The circular arc's answer as the start: |T| / reach = sin(x) / x, x half the total turn,
    // inverted near x = 0 as x = sqrt(6 (1 - r)).
    const float ratio = std::min(d / reach, 1.0f);
    const float upper = 2 * kPi / turnSum;
    float lo = 0, hi = upper;
    float b = std::clamp(2 * std::sqrt(6 * (1 - ratio)) / turnSum, 0.0f, upper);
    for (int i = 0; i < 16; ++i) {
        float slope = 0;
        const float g = evaluate(b, slope);
        if (std::abs(g) <= 2e-6f * reach * d) break;
        (g > 0 ? lo : hi) = b;
        float next = slope < 0 ? b - g / slope : 0.5f * (lo + hi);
        if (!(next > lo && next < hi)) next = 0.5f * (lo + hi);
        if (hi - lo < 1e-7f * upper) break;
        b = next;
    }
    // Rotate the curve so that its end lies along the chord: by -arg T.
    const float tipLength = glm::length(tip);
    if (!(tipLength > 0)) return false;
    const glm::vec2 unturn(tip.x / tipLength, -tip.y / tipLength);
    for (size_t k = first; k < n; ++k) {
        const glm::vec2 dir(turn[k].y, -turn[k].z);
        const glm::vec2 r(unturn.x * dir.x - unturn.y * dir.y, unturn.x * dir.y + unturn.y * dir.x);
        w.position[k + 1] = w.position[k] + w.length[k] * (r.x * along + r.y * side);
    }
    return true;
}

// FABRIK's first pass on a target that asks for a large change, in closed form: the points put
// on a planar curve from the base to the target whose turn at joint k is B m_k (m_k the
// mobility of bone k: stiff bones bend less), in the plane of the chord and the first bone's
// rest direction, the first bone leaning from the chord toward that rest direction. For equal
// mobilities the curve is a circular arc through the base and the target. B solves
// |sum_k l_k e^{-i B C_k}| = |target - base| (C_k = m_1 + ... + m_k, safeguarded Newton on the
// squared length, B at most 2 pi / C_{n-1}: the curve closes on itself at most once). When the
// curve's first bone leaves its cone (about the rest direction, as in stepFabrikPoints) it is
// put on the cone's edge, in the same plane, and the curve fitted again to the bones after it,
// from its end, about its direction; and so on. From the straight rest chain FABRIK spreads the
// bending over the chain slowly (error ratio about 0.88 an iteration on a 20-bone chain reaching
// for 90% of its length, 35 iterations to 1e-3); the curve starts it with the bending spread,
// and the point passes then apply the cones. False (the points left alone) when the target is at
// the base or the chain has fewer than two bones.
bool arcFirstPass(Chain& c, glm::vec3 firstAxis) {
    IkWorkspace& w = c.w;
    const size_t n = c.active;
    if (n < 2) return false;
    glm::vec3 previous = firstAxis;
    for (size_t first = 0; first + 1 < n; ++first) {
        if (!arcFrom(c, first, previous)) return first > 0;
        const glm::vec4 cone = w.limits[first];
        if (!(w.length[first] > 0)) return true;
        const glm::vec3 direction = (w.position[first + 1] - w.position[first]) / w.length[first];
        if (!(cone.x > 0) || glm::dot(direction, previous) >= cone.x * cone.x - cone.y * cone.y)
            return true;
        previous = ontoCone(direction, previous, cone);
        w.position[first + 1] = w.position[first] + w.length[first] * previous;
    }
    return true;
}

// The points of stepFabrikPoints as rotations: each bone, from the base up, turned toward the
// next point by the smallest turn within its limits; then forward kinematics. pointJoint's work,
// with one normalisation a bone: the turn from `have` to `want` (neither unit) is
// (|have| |want| + have . want, have x want), normalised together with its product with the
// old rotation.
void finishFabrikPoints(Chain& c) {
    IkWorkspace& w = c.w;
    glm::quat parent = c.base;
    glm::vec3 joint = w.position[0];
    for (size_t k = 0; k < c.active; ++k) {
        const glm::quat frameK = parent * w.frame[k];
        // The point iterations' next joint, read before forward kinematics overwrites it.
        const glm::vec3 toward = w.position[k + 1] - joint;
        if (w.length[k] > 0 && glm::dot(toward, toward) > 1e-24f) {
            // In the joint's frame: the bone's direction there, and the one wanted.
            const glm::vec3 have = w.local[k] * w.offset[k];
            const glm::vec3 want = glm::conjugate(frameK) * toward;
            const float lengths = std::sqrt(glm::dot(have, have) * glm::dot(want, want));
            const float d = glm::dot(have, want);
            glm::quat turned;
            if (d > -0.999999f * lengths) {
                const glm::vec3 axis = glm::cross(have, want);
                turned = glm::quat(lengths + d, axis.x, axis.y, axis.z) * w.local[k];
            } else {  // opposite: rotationBetweenUnit's turn by pi
                turned =
                    rotationBetweenUnit(glm::normalize(have), glm::normalize(want)) * w.local[k];
            }
            w.local[k] = clampHalf(unitQuat(turned), w.limits[k]);
        }
        parent = frameK * w.local[k];
        w.world[k] = parent;
        joint += w.scale[k] * (parent * w.offset[k]);
        w.position[k + 1] = joint;
    }
    c.forward(c.active);
}

bool stepFabrik(Chain& c, bool reachable) {
    IkWorkspace& w = c.w;
    if (!reachable) {
        straighten(c);
        return true;
    }
    glm::vec3* placed = w.scratch.data();
    placed[c.active] = c.target;
    for (size_t k = c.active; k-- > 0;) {
        const glm::vec3 back = w.position[k] - placed[k + 1];
        const float len = glm::length(back);
        if (!(len > 1e-12f) || !(w.length[k] > 0)) {
            placed[k] = w.position[k];
            continue;
        }
        // Bone k, from its base toward joint k + 1. A stiff bone keeps part of its direction: it
        // moves m of the chord toward the new one (normalised), so that the flexible bones
        // take up the bending.
        const glm::vec3 was = (w.position[k + 1] - w.position[k]) / w.length[k];
        glm::vec3 direction = -back / len;
        const float m = w.mobility[k];
        if (m < 1) {
            const glm::vec3 blend = was + m * (direction - was);
            const float bl = glm::length(blend);
            if (bl > 1e-6f) direction = blend / bl;
        }
        // The backward pass honours the swing limit of joint k + 1 (Aristidou & Lasenby 2011,
        // section 4.1, in the simple form of a cone): the bone after joint k + 1 may leave the
        // cone's axis, which is bone k's rest direction for its child carried along with bone
        // k, by at most that joint's swing. When it would, bone k is turned toward it instead.
        const bool hasNext = k + 1 < c.active && w.length[k + 1] > 0;
        const glm::vec4 cone = hasNext ? w.limits[k + 1] : glm::vec4(-1, 0, -1, 0);
        // The bone after joint k + 1 (the backward pass put its ends its length apart).
        const glm::vec3 next =
            hasNext ? (placed[k + 2] - placed[k + 1]) / w.length[k + 1] : direction;
        // The cone's axis is `bend` from bone k's direction, so within swing - bend of it the
        // bone after is inside the cone for sure; only beyond is the axis needed.
        if (cone.x > 0 && glm::dot(direction, next) < w.coneSafe[k]) {
            const glm::quat carry = rotationBetweenUnit(was, direction);
            const glm::vec3 axis = carry * (w.world[k] * w.childAxis[k]);
            // Outside the cone when the angle exceeds the swing limit s: cos < cos s. Then turn
            // by (angle - s) about axis x next: the arc to `next`, less a turn by s back.
            if (glm::dot(axis, next) < cone.x * cone.x - cone.y * cone.y) {
                const glm::vec3 normal = glm::cross(axis, next);
                const float nl = glm::length(normal);
                if (nl > 1e-9f) {
                    const glm::vec3 back = (-cone.y / nl) * normal;
                    const glm::quat excess =
                        rotationBetweenUnit(axis, next) * glm::quat(cone.x, back.x, back.y, back.z);
                    direction = excess * direction;
                }
            }
        }
        placed[k] = placed[k + 1] - w.length[k] * direction;
    }
    for (size_t k = 0; k < c.active; ++k) {
        const glm::vec3 toward = placed[k + 1] - w.position[k];
        const float len = glm::length(toward);
        pointJoint(c, k,
                   len > 1e-12f ? toward / len : (w.position[k + 1] - w.position[k]) / w.length[k]);
    }
    c.forward(c.active);
    return false;
}

// The effector's target distance squared with joint k at local rotation q and the others as
// they are (world[k - 1] and position[k] from the last forward pass).
float squaredErrorWith(const Chain& c, size_t k, glm::quat q) {
    const IkWorkspace& w = c.w;
    glm::quat world = c.jointFrame(k) * q;
    glm::vec3 p = w.position[k] + w.scale[k] * (world * w.offset[k]);
    for (size_t j = k + 1; j < c.active; ++j) {
        world = world * w.frame[j] * w.local[j];
        p += w.scale[j] * (world * w.offset[j]);
    }
    const glm::vec3 d = p - c.target;
    return glm::dot(d, d);
}

// The finite-difference baseline: f = |e - t|^2 / 2, its gradient with respect to each joint's
// three world-axis angles measured by central differences of forward kinematics (the chain
// beyond the joint recomputed for each probe: O(n^2) a measurement), then a gradient step
// -alpha m_k g_k. alpha adapts ("bold driver"): x1.5 after a step that lowers f, halved and the
// step retried (up to 30 times) after one that does not.
struct FiniteDifferenceState {
    float alpha = 0;
};

bool stepFiniteDifference(Chain& c, FiniteDifferenceState& state, float h, float maxStep) {
    IkWorkspace& w = c.w;
    const float f0 = 0.5f * c.effectorError() * c.effectorError();
    const glm::vec3 axes[3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
    glm::quat probePlus[3], probeMinus[3];
    for (int a = 0; a < 3; ++a) {
        probePlus[a] = rotationFromVector(h * axes[a]);
        probeMinus[a] = rotationFromVector(-h * axes[a]);
    }
    for (size_t k = 0; k < c.active; ++k) {
        const glm::quat frameK = c.jointFrame(k);
        const glm::quat inverseFrame = glm::conjugate(frameK);
        glm::vec3 g;
        for (int a = 0; a < 3; ++a) {
            const glm::quat plus = inverseFrame * probePlus[a] * w.world[k];
            const glm::quat minus = inverseFrame * probeMinus[a] * w.world[k];
            g[a] = 0.25f * (squaredErrorWith(c, k, plus) - squaredErrorWith(c, k, minus)) / h;
        }
        w.gradient[k] = g;
        w.saved[k] = w.local[k];
    }
    for (int attempt = 0; attempt < 30; ++attempt) {
        for (size_t k = 0; k < c.active; ++k)
            w.scratch[k] = -state.alpha * w.mobility[k] * w.gradient[k];
        applyTurns(c, maxStep);
        const float f1 = 0.5f * c.effectorError() * c.effectorError();
        if (f1 < f0) {
            state.alpha *= 1.5f;
            return false;
        }
        for (size_t k = 0; k < c.active; ++k) w.local[k] = w.saved[k];
        c.forward(0);
        state.alpha *= 0.5f;
    }
    return false;
}

}  // namespace

glm::quat clampToLimits(glm::quat q, const JointLimits& limits) {
    return clampHalf(q, halfAngles(limits));
}

IkResult solveIk(IkMethod method, const Rig& rig, std::span<const uint32_t> chain,
                 const IkGoal& goal, const IkOptions& options, Pose& pose, IkWorkspace& work) {
    Chain c{work};
    IkResult result;
    if (!load(rig, chain, pose, options, c)) return result;
    c.goal = goal.position;
    c.aimed = false;
    if (goal.aim) {
        const float len = glm::length(*goal.aim);
        if (len > 0) {
            c.aimed = true;
            c.aim = *goal.aim / len;
        }
    }
    c.active = c.aimed ? c.n - 1 : c.n;
    c.target = c.aimed ? goal.position - work.length[c.n - 1] * c.aim : goal.position;
    result.reachable = glm::length(c.target - work.position[0]) <= c.reach();

    if (!result.reachable && options.straightenUnreachable && method != IkMethod::Fabrik) {
        result = iterate(c, options, result, [&] {
            straighten(c);
            return true;
        });
        for (size_t k = 0; k < c.n; ++k) pose.rotation[chain[k]] = work.local[k];
        return result;
    }
    switch (method) {
        case IkMethod::FiniteDifference: {
            FiniteDifferenceState state;
            const float reach = std::max(c.reach(), 1e-6f);
            state.alpha = 1 / (reach * reach);
            result = iterate(c, options, result, [&] {
                return stepFiniteDifference(c, state, options.differenceStep, options.maxStep);
            });
            break;
        }
        case IkMethod::Ccd:
            result = iterate(c, options, result, [&] { return stepCcd(c); });
            break;
        case IkMethod::JacobianTranspose:
            result = iterate(c, options, result,
                             [&] { return stepJacobianTranspose(c, options.maxStep); });
            break;
        case IkMethod::DampedLeastSquares: {
            const float lambda = options.damping * c.reach();
            result = iterate(c, options, result,
                             [&] { return stepDampedLeastSquares(c, lambda, options.maxStep); });
            break;
        }
        case IkMethod::Fabrik: {
            const bool reachable = result.reachable;
            // Point iterations first (not with an aim, whose bone needs its frame every
            // iteration); turned into rotations when they reach, stop or run out, and if the
            // exact limits then leave the tip short, rotation iterations go on from there.
            bool points = reachable && !c.aimed;
            // A target far from where the tip starts (a solve from rest, not a warm start
            // following a moving target): arcFirstPass's curve first.
            bool first = true;
            const glm::vec3 firstAxis = glm::normalize(c.jointFrame(0) * kBoneAxis);
            result = iterate(
                c, options, result,
                [&] {
                    if (!points) return stepFabrik(c, reachable);
                    if (first && c.effectorError() > kArcStart * c.reach())
                        arcFirstPass(c, firstAxis);
                    first = false;
                    stepFabrikPoints(c, firstAxis);
                    return false;
                },
                [&] {
                    if (!points) return false;
                    finishFabrikPoints(c);
                    points = false;
                    return true;
                });
            break;
        }
    }
    for (size_t k = 0; k < c.n; ++k) pose.rotation[chain[k]] = work.local[k];
    return result;
}

glm::vec3 chainTip(const Rig& rig, const Pose& pose, std::span<const uint32_t> chain) {
    const uint32_t last = chain.back();
    return apply(worldTransformOf(rig, pose, last), glm::vec3(0, rig.length[last], 0));
}

const char* ikMethodName(IkMethod method) {
    switch (method) {
        case IkMethod::FiniteDifference:
            return "finite-difference";
        case IkMethod::Ccd:
            return "ccd";
        case IkMethod::JacobianTranspose:
            return "jacobian-transpose";
        case IkMethod::DampedLeastSquares:
            return "dls";
        case IkMethod::Fabrik:
            return "fabrik";
    }
    return "?";
}

}  // namespace sylva::animate
