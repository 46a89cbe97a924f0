#pragma once
/// Smooth growth between derivation steps. The plants of consecutive steps (turtle::Plant of
/// step 0, 1, ..., n) are matched bone to bone and organ to organ through provenance: each
/// bone and organ knows the module of this step's derived string it comes from and that
/// module's origin in the previous step's string (LString::origin, Skeleton::module), so the
/// grammar is never re-run here. The frames of step k (the transition from plant k to plant
/// k+1) all have the topology of plant k+1: bones new in the step are present from its start
/// at zero length at their attachment point, organs new in the step at zero size, so the tube
/// cage and its refinement are built once per step and a frame only recomputes positions
/// (interpolated skeleton -> turtle::buildTubes -> turtle::applyStencils -> refinedNormals,
/// organs moved and scaled with their bones). docs/animation.md has the details and the
/// limits.

#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "lsystem/derive.h"
#include "lsystem/diagnostic.h"
#include "lsystem/grammar.h"
#include "lsystem/lstring.h"
#include "turtle/organs.h"
#include "turtle/plant.h"
#include "turtle/tubes.h"
#include "turtle/turtle.h"

namespace sylva::animate {

/// No module (a bone or organ of step 0 has no origin).
inline constexpr uint32_t kNoModule = 0xffffffffu;

/// How the fraction of a step maps to the interpolation parameter.
enum class Easing : uint8_t {
    Linear,      ///< s = f
    Smoothstep,  ///< s = 3f^2 - 2f^3: starts and ends at rest (zero speed)
};

/// The easing curve at fraction f (clamped to [0, 1]); exactly 0 at 0 and 1 at 1.
double ease(Easing easing, double fraction);

/// One derived step as growth reads it: the plant, and for each bone and organ the module it
/// comes from, as an index into this step's derived string (not the interpreted one: the
/// homomorphism is applied afresh at every step and is not part of the lineage) and that
/// module's origin in the previous step's derived string.
struct GrowthStep {
    turtle::Plant plant;
    std::vector<uint32_t> boneModule;   ///< per bone: index in this step's derived string
    std::vector<uint32_t> boneOrigin;   ///< per bone: index in the previous step's (kNoModule)
    std::vector<uint32_t> organModule;  ///< per organ: index in this step's derived string
    std::vector<uint32_t> organOrigin;  ///< per organ: index in the previous step's (kNoModule)
};

/// The growth step of a plant interpreted from `interpreted`, derived as `derived` (both with
/// provenance: DeriveOptions::provenance). `homomorphism` says whether the grammar has one:
/// then interpreted.origin indexes `derived`, else the interpreted string is `derived` itself
/// (its origin indexes the previous step). `firstStep` (the axiom) gives every origin
/// kNoModule. Fails when an origin array is missing or an index is out of range.
lsys::Result<GrowthStep> makeGrowthStep(turtle::Plant plant, const lsys::LString& derived,
                                        const lsys::LString& interpreted, bool homomorphism,
                                        bool firstStep);

/// Derives `grammar` once, forward, with provenance (options.provenance is forced on) and
/// interprets every step from the axiom (index 0) to the last: what a growth sequence plays.
/// The derivation is the ordinary one (the same strings as a still of each step); matching
/// afterwards reads only the provenance arrays.
lsys::Result<std::vector<GrowthStep>> deriveGrowthSteps(
    const lsys::Grammar& grammar, lsys::DeriveOptions options = {},
    const turtle::InterpretOptions& interpret = {});

/// Which bone and organ of step k each bone and organ of step k+1 continues (-1: new in the
/// step). Bones of step k+1 whose module's origin is the module of step-k bones are matched to
/// those bones in creation order; any left over are new (so `F -> F F` keeps the first F and
/// grows the second from the tip of the first). Organs likewise, and only to organs of the
/// same kind.
struct StepMatch {
    std::vector<int32_t> bone;   ///< per bone of step k+1
    std::vector<int32_t> organ;  ///< per organ of step k+1
};

/// Matches step `to` (k+1) against step `from` (k) through provenance.
StepMatch matchSteps(const GrowthStep& from, const GrowthStep& to);

/// How a growth sequence builds and eases its frames.
struct GrowthOptions {
    turtle::TubeOptions tubes;    ///< as the still is built
    turtle::OrganOptions organs;  ///< as the still is built
    int subdivisionLevel = 2;     ///< refinement level of the tubes (0..4)
    Easing easing = Easing::Smoothstep;
    /// Organs of step k that no organ of step k+1 continues (they die in the step) stay on
    /// their bone and shrink from their step-k size to zero over the step, appended after plant
    /// k+1's organs; off: they vanish at the step's start and a frame has exactly plant k+1's
    /// built mesh layout.
    bool fadeDyingOrgans = true;
    /// prepare fails when a step's mesh would have more triangles than this, checked from the
    /// cage's face sizes before the refinement allocates (0: no limit).
    uint64_t maxTriangles = 0;
};

/// A growth sequence: the plants of steps 0..n and, per step k (plant k -> plant k+1), its
/// topology (plant k+1's cage and refinement, and its built mesh) built once, on the first
/// frame asked of that step. frame() writes a frame's positions and normals into the
/// caller's buffers, in the layout of plant k+1's built mesh (studio/plant_build.cpp: the
/// refined tubes, then the organs), followed by the organs that die in the step
/// (GrowthOptions::fadeDyingOrgans), so a renderer makes one geometry per step from
/// stepMesh(k) and updates its vertices per frame. Not thread-safe: frames of one sequence
/// are computed one at a time (each frame is a pure function of (step, fraction), so several
/// sequences may compute frames in parallel).
class GrowthSequence {
  public:
    GrowthSequence();
    ~GrowthSequence();
    GrowthSequence(GrowthSequence&&) noexcept;
    GrowthSequence& operator=(GrowthSequence&&) noexcept;

    /// A sequence over `steps` (at least one plant; steps[i] is step i), matching every
    /// consecutive pair. Fails when a step's provenance arrays do not fit its plant.
    static lsys::Result<GrowthSequence> create(std::vector<GrowthStep> steps,
                                               GrowthOptions options = {});

    /// Number of steps (transitions), plants - 1.
    size_t stepCount() const;
    /// The plant of derivation step i (0..stepCount()).
    const GrowthStep& plant(size_t i) const;
    /// The match of step k: bones and organs of plant k+1 against plant k.
    const StepMatch& match(size_t step) const;
    /// The options in use.
    const GrowthOptions& options() const;

    /// Builds step k's topology (cage, refinement, mesh) if it is not built yet. Fails when
    /// the refinement cannot be built or the mesh would exceed options().maxTriangles.
    std::vector<lsys::Diagnostic> prepare(size_t step);
    /// True when step k's topology is built.
    bool prepared(size_t step) const;
    /// Frees step k's topology (it is rebuilt, and counted, if asked for again).
    void release(size_t step);
    /// Step k's mesh (prepared): plant k+1's built mesh (refined tubes, then organs), then the
    /// dying organs of step k (fadeDyingOrgans), whose indices, uvs, influences and materials
    /// every frame of the step shares.
    const turtle::SkinnedMesh& stepMesh(size_t step) const;
    /// Step k's first organ triangle in stepMesh(k) (prepared): tubes before it, organs from
    /// it on, as render::Scene::addPlant takes them.
    size_t organTriangleStart(size_t step) const;
    /// Vertices of step k's frames (prepared).
    size_t vertexCount(size_t step) const;
    /// Vertices of plant k+1's built mesh (prepared): the frame's first vertices; the rest,
    /// up to vertexCount(step), are the dying organs.
    size_t builtVertexCount(size_t step) const;
    /// Step topologies (cage, refinement, mesh) built so far: one per step prepared, however
    /// many frames of it were computed.
    size_t topologyBuilds() const;

    /// The skeleton and organs of step k at `fraction` (0..1, eased) in plant k+1's
    /// topology: matched bones interpolated between their two steps (relative to their
    /// parents, so joints stay joined), new bones from zero length at their attachment point.
    /// Needs no preparation; `out` is overwritten.
    void interpolatedPlant(size_t step, double fraction, turtle::Plant& out) const;

    /// The positions and normals of frame (step, fraction) into `positions` and `normals`
    /// (vertexCount(step) each). Prepares the step when needed. Fails on a wrong buffer size
    /// or a step that cannot be prepared.
    std::vector<lsys::Diagnostic> frame(size_t step, double fraction,
                                        std::span<turtle::Vec3> positions,
                                        std::span<turtle::Vec3> normals);

    /// Frame at sequence time t in [0, stepCount()]: step floor(t), fraction t - step (t =
    /// stepCount() is the last step at fraction 1).
    std::vector<lsys::Diagnostic> frameAt(double time, std::span<turtle::Vec3> positions,
                                          std::span<turtle::Vec3> normals);
    /// The step frameAt(time) uses.
    size_t stepAt(double time) const;

    struct Impl;

  private:
    std::unique_ptr<Impl> impl_;
};

}  // namespace sylva::animate
