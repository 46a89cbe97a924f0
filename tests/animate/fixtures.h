#pragma once
// Test fixtures of animate/: plants built from grammar text the way studio/plant_build.cpp
// builds them (parse, derive, interpret, tubes, refinement, refine, organs), keeping what
// posing needs, and hand-built skeletons.

#include <gtest/gtest.h>

#include <optional>
#include <string>

#include "animate/rig.h"
#include "animate/skin.h"
#include "lsystem/derive.h"
#include "lsystem/parse.h"
#include "turtle/export_gltf.h"
#include "turtle/organs.h"
#include "turtle/subdivide.h"
#include "turtle/tubes.h"
#include "turtle/turtle.h"

namespace sylva::animate::test {

/// A plant with its skin: the turtle's output, the cage and its refinement, the refined mesh
/// of tubes followed by the organs, and the rig.
struct TestPlant {
    turtle::Plant plant;
    turtle::Cage cage;
    std::optional<turtle::Refinement> refinement;
    turtle::SkinnedMesh organs;
    turtle::SkinnedMesh mesh;  ///< refined tubes, then organs
    Rig rig;
    /// The views posePlant reads.
    PlantSkin skin() const { return {&cage, refinement ? &*refinement : nullptr, &organs}; }
};

/// Builds the plant of grammar `text` (derived to its length, or `steps`), at `level`.
inline TestPlant buildTestPlant(const std::string& text, int level = 1,
                                std::optional<int> steps = std::nullopt) {
    TestPlant t;
    lsys::Result<lsys::Grammar> g = lsys::parseGrammarString(text);
    if (!g.ok()) {
        ADD_FAILURE() << "grammar does not parse:\n" << text;
        return t;
    }
    lsys::DeriveOptions options;
    options.steps = steps;
    lsys::Result<lsys::LString> s = lsys::derive(*g.value, options);
    if (!s.ok()) {
        ADD_FAILURE() << "derivation failed";
        return t;
    }
    lsys::Result<lsys::LString> interpreted = lsys::applyHomomorphism(*g.value, *s.value);
    lsys::Result<turtle::Plant> plant = turtle::interpret(*interpreted.value, *g.value);
    if (!plant.ok()) {
        ADD_FAILURE() << "interpretation failed";
        return t;
    }
    t.plant = std::move(*plant.value);
    t.cage = turtle::buildTubes(t.plant);
    if (t.cage.faceCount() > 0) {
        lsys::Result<turtle::Refinement> r = turtle::buildRefinement(t.cage, level);
        if (!r.ok()) {
            ADD_FAILURE() << "refinement failed";
            return t;
        }
        t.refinement = std::move(*r.value);
        t.mesh = turtle::refine(t.cage, *t.refinement);
    }
    t.organs = turtle::buildOrgans(t.plant);
    turtle::appendMesh(t.mesh, t.organs);
    t.rig = buildRig(t.plant.skeleton);
    return t;
}

/// A skeleton of bones given as (parent, rest world transform, length, radius), in order;
/// depth and order derived (order 0 for every bone, so each first child continues its axis).
struct BoneSpec {
    int32_t parent;
    glm::quat rotation;
    glm::vec3 base;
    float length;
    float radius = 0.1f;
};

inline turtle::Skeleton handSkeleton(const std::vector<BoneSpec>& bones) {
    turtle::Skeleton s;
    for (const BoneSpec& b : bones) {
        s.parent.push_back(b.parent);
        const glm::quat q = glm::normalize(b.rotation);
        s.restWorld.push_back(turtle::Rigid{turtle::Quat{q.x, q.y, q.z, q.w}, toTurtle(b.base)});
        s.length.push_back(b.length);
        s.radiusBase.push_back(b.radius);
        s.radiusTip.push_back(b.radius);
        s.order.push_back(0);
        s.depth.push_back(b.parent < 0 ? 0 : s.depth[size_t(b.parent)] + 1);
        s.material.push_back(0);
        s.module.push_back(uint32_t(s.module.size()));
    }
    return s;
}

}  // namespace sylva::animate::test
