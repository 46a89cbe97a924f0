#pragma once
/// Inverse kinematics on a chain of bones: five solvers that turn a chain (root side first, as
/// chainTo returns it) so that the tip of its last bone reaches a target point, and optionally
/// so that the last bone points along an aim direction (a flower facing the sun). Each writes
/// only the rotations of the chain's bones into a Pose (relative to rest, in the bone's frame;
/// translations and scales stay as they are), honours the rig's joint limits and stiffness, and
/// stops at a tolerance, when it stops making progress, or at an iteration cap.
///
/// The solvers (docs/animation.md has the details and the sources):
/// - FiniteDifference: gradient descent on the squared tip-to-target distance, the gradient
///   measured by central differences of forward kinematics per joint angle; the baseline.
/// - Ccd: cyclic coordinate descent (Wang & Chen 1991), one joint at a time from the tip.
/// - JacobianTranspose: the gradient by calculation, step length after Buss 2004.
/// - DampedLeastSquares: the damped pseudoinverse of the Jacobian (Buss 2004).
/// - Fabrik: forward and backward reaching (Aristidou & Lasenby 2011), on points with the limits
///   as cones (started from a closed-form curve when the target is far from the tip), then on
///   rotations with the exact limits when the points leave the tip short.
///
/// Every joint is a ball joint: three rotational degrees of freedom about its base. After each
/// change a joint's rotation is projected onto its limits (swing-twist about the bone's +Y). A
/// bone's mobility is m = (k_min / k)^e, k its Rig::stiffness, k_min the smallest stiffness in
/// the chain and e = IkOptions::stiffnessExponent: the most flexible bone of the chain has
/// m = 1, and each solver scales the turn it gives a bone by its mobility (how exactly: IkMethod).

#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include "animate/pose.h"
#include "animate/rig.h"
#include "animate/transform.h"

namespace sylva::animate {

/// The five solvers. How each uses a bone's mobility m (see the file comment):
enum class IkMethod : uint8_t {
    FiniteDifference,    ///< the gradient step of a joint is multiplied by m
    Ccd,                 ///< a joint turns m times the angle that best aligns the tip
    JacobianTranspose,   ///< weighted transpose: dtheta = alpha W J^T e, W = diag(m)
    DampedLeastSquares,  ///< weighted DLS: dtheta = W J^T (J W J^T + lambda^2 I)^-1 e
    Fabrik,              ///< in the backward pass a bone's new direction is slerp(old, reached, m)
};

/// What the chain reaches for.
struct IkGoal {
    glm::vec3 position{0, 0, 0};  ///< world point for the tip of the chain's last bone
    /// Optional world direction (need not be unit) for the last bone's +Y axis. With an aim the
    /// last bone's direction is fixed by it, and the rest of the chain carries the last bone's
    /// base to position - length * aim (the decoupling of a spherical wrist).
    std::optional<glm::vec3> aim;
};

/// Solver settings; the defaults suit chains of a few to a few tens of bones.
struct IkOptions {
    float tolerance = 1e-3f;      ///< stop when the tip is this close to the target (world units)
    float aimTolerance = 1e-3f;   ///< and the last bone this close to the aim (radians)
    int maxIterations = 200;      ///< iteration cap (a sweep over the chain is one iteration)
    float stiffnessExponent = 1;  ///< e in m = (k_min / k)^e; 0 ignores stiffness
    /// DampedLeastSquares: lambda = damping * reach (reach: the chain's length, world units).
    float damping = 0.05f;
    /// JacobianTranspose, DampedLeastSquares, FiniteDifference: largest turn of one joint in one
    /// iteration (radians), which keeps the linearisation honest.
    float maxStep = 0.5f;
    /// Stop when an iteration lowers the error by less than this fraction of it, for
    /// `stallIterations` iterations in a row (no progress: an unreachable or blocked target).
    float stallRatio = 1e-5f;
    int stallIterations = 8;  ///< see stallRatio
    /// FiniteDifference: the angle step of the central differences (radians).
    float differenceStep = 1e-3f;
    /// A target beyond the chain's reach is answered in closed form by every solver, as FABRIK
    /// does: each bone, from the base up, pointed at the target (within limits). False lets the
    /// iterative solvers run on it (the Jacobian transpose and DLS then stall bent; see
    /// docs/animation.md); FABRIK always straightens.
    bool straightenUnreachable = true;
};

/// How a solve ended.
enum class IkStatus : uint8_t {
    Reached,       ///< within tolerance (and aimTolerance with an aim)
    Stalled,       ///< no progress (see IkOptions::stallRatio); unreachable targets end here
    IterationCap,  ///< maxIterations done without reaching
    InvalidChain,  ///< empty chain, a bone whose parent is not the bone before it, a bone out
                   ///< of range, or a pose of the wrong size; the pose is left unchanged
};

/// What a solve reports.
struct IkResult {
    IkStatus status = IkStatus::InvalidChain;
    int iterations = 0;     ///< iterations done (FiniteDifference: gradient measurements)
    float error = 0;        ///< final distance from the tip to the target (world units)
    float aimError = 0;     ///< final angle between the last bone and the aim (radians; 0: none)
    bool reachable = true;  ///< target within the chain's reach of its base (limits ignored)
};

/// Scratch memory of a solver, reused across solves: after the first solve of a chain of a
/// given length, solving again allocates nothing. One workspace per thread.
struct IkWorkspace {
    std::vector<glm::quat> local;     ///< the joints' rotations (Pose::rotation) being solved
    std::vector<glm::quat> frame;     ///< restLocal rotation of each bone
    std::vector<glm::quat> world;     ///< world rotation of each bone
    std::vector<glm::vec3> offset;    ///< base of the next bone (tip for the last), bone frame
    std::vector<float> scale;         ///< world scale of each bone
    std::vector<glm::vec3> position;  ///< world base of each bone, then the tip: size()+1
    std::vector<glm::vec3> scratch;   ///< per bone (FABRIK positions, JT/DLS turns)
    std::vector<glm::vec3> gradient;  ///< per bone, three angles (FiniteDifference)
    std::vector<glm::quat> saved;     ///< per bone (FiniteDifference's rejected steps)
    std::vector<float> mobility;      ///< per bone, see the file comment
    /// per bone: cos and sin of half the swing limit, then of half the twist limit
    std::vector<glm::vec4> limits;
    std::vector<float> length;         ///< per bone, world length of `offset`
    std::vector<glm::vec3> childAxis;  ///< per bone, the next bone's rest direction, bone frame
    std::vector<float> coneSafe;       ///< per bone, cos(next swing limit - rest bend to next)
    /// per bone, what `limits` and `coneSafe` were computed from (swing, twist, next swing, cosine
    /// of the rest bend): a later solve recomputes them only where this differs
    std::vector<glm::vec4> constantsKey;
};

/// Solves with `method`: reads the chain's current rotations from `pose` as the starting point
/// (so a solve from the previous frame's result is warm-started), writes the solved rotations
/// back. `chain` lists bones root side first, each the parent of the next.
IkResult solveIk(IkMethod method, const Rig& rig, std::span<const uint32_t> chain,
                 const IkGoal& goal, const IkOptions& options, Pose& pose, IkWorkspace& work);

/// The position of a chain's tip under `pose` (forward kinematics of the chain's last bone).
glm::vec3 chainTip(const Rig& rig, const Pose& pose, std::span<const uint32_t> chain);

/// A rotation clamped to joint limits: swing (the angle from +Y to q +Y) at most limits.swing,
/// and |twist| about +Y at most limits.twist; each part scaled back along its own arc.
glm::quat clampToLimits(glm::quat q, const JointLimits& limits);

/// The name of a method, for reports ("fabrik", "dls", ...).
const char* ikMethodName(IkMethod method);

}  // namespace sylva::animate
