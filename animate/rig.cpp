#include "animate/rig.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "turtle/skeleton.h"
#include "turtle/tubes.h"

namespace sylva::animate {

std::optional<uint32_t> Rig::find(std::string_view boneName) const {
    auto it = std::lower_bound(byName.begin(), byName.end(), boneName,
                               [&](uint32_t b, std::string_view n) { return name[b] < n; });
    if (it == byName.end() || name[*it] != boneName) return std::nullopt;
    return *it;
}

Rig buildRig(const turtle::Skeleton& s) {
    const size_t n = s.size();
    Rig rig;
    rig.parent = s.parent;
    rig.length = s.length;
    rig.radius = s.radiusBase;
    rig.order = s.order;
    rig.depth = s.depth;
    rig.limits.assign(n, JointLimits{});
    rig.role.assign(n, IkRole::None);

    rig.restWorld.resize(n);
    rig.restLocal.resize(n);
    for (size_t b = 0; b < n; ++b) {
        rig.restWorld[b] = fromRigid(s.restWorld[b]);
        // In double from the stored world transforms (turtle/skeleton.h), so that composing
        // the rest locals down a deep chain reproduces restWorld without drift from the root.
        rig.restLocal[b] = fromRigid(turtle::restLocal(s, b));
    }

    // Children as compressed rows, in creation order.
    rig.childStart.assign(n + 1, 0);
    for (size_t b = 0; b < n; ++b)
        if (s.parent[b] >= 0) ++rig.childStart[size_t(s.parent[b]) + 1];
    for (size_t b = 0; b < n; ++b) rig.childStart[b + 1] += rig.childStart[b];
    rig.children.resize(rig.childStart[n]);
    {
        std::vector<uint32_t> fill(rig.childStart.begin(), rig.childStart.end() - 1);
        for (size_t b = 0; b < n; ++b)
            if (s.parent[b] >= 0) rig.children[fill[size_t(s.parent[b])]++] = uint32_t(b);
    }

    // Stiffness (r / r_max)^4: bending stiffness E I of a round beam, I = pi r^4 / 4. A floor
    // keeps it positive for the thinnest twigs, so solvers can divide by it.
    float rMax = 0;
    for (float r : s.radiusBase) rMax = std::max(rMax, r);
    rig.stiffness.resize(n);
    for (size_t b = 0; b < n; ++b) {
        const float rel = rMax > 0 ? s.radiusBase[b] / rMax : 1.0f;
        rig.stiffness[b] = std::max(1e-12f, rel * rel * rel * rel);
    }

    // Names along axes, the axes of turtle::buildTubes (turtle::axisContinuations).
    rig.name.resize(n);
    std::vector<std::string> axis(n);  // the axis name of each bone
    std::vector<uint32_t> along(n, 0), branches(n, 0);
    const std::vector<int32_t> next = turtle::axisContinuations(s);
    uint32_t roots = 0;
    for (size_t b = 0; b < n; ++b) {
        const int32_t p = s.parent[b];
        if (p < 0) {
            axis[b] = 'r';
            axis[b] += std::to_string(roots++);
        } else if (next[size_t(p)] == int32_t(b)) {
            axis[b] = axis[size_t(p)];
            along[b] = along[size_t(p)] + 1;
        } else {
            axis[b] = rig.name[size_t(p)];
            axis[b] += 'b';
            axis[b] += std::to_string(branches[size_t(p)]++);
        }
        rig.name[b] = axis[b];
        rig.name[b] += '.';
        rig.name[b] += std::to_string(along[b]);
    }
    rig.byName.resize(n);
    for (size_t b = 0; b < n; ++b) rig.byName[b] = uint32_t(b);
    std::sort(rig.byName.begin(), rig.byName.end(),
              [&](uint32_t a, uint32_t b) { return rig.name[a] < rig.name[b]; });
    return rig;
}

std::optional<uint32_t> nearestTip(const Rig& rig, glm::vec3 point) {
    std::optional<uint32_t> best;
    float bestDistance = std::numeric_limits<float>::infinity();
    for (size_t b = 0; b < rig.size(); ++b) {
        const glm::vec3 d = rig.restTip(b) - point;
        const float d2 = glm::dot(d, d);
        if (d2 < bestDistance) {
            bestDistance = d2;
            best = uint32_t(b);
        }
    }
    return best;
}

std::vector<uint32_t> chainTo(const Rig& rig, uint32_t end, size_t count) {
    std::vector<uint32_t> chain;
    for (int32_t b = int32_t(end); b >= 0 && chain.size() < count; b = rig.parent[size_t(b)])
        chain.push_back(uint32_t(b));
    std::reverse(chain.begin(), chain.end());
    return chain;
}

void markIkChain(Rig& rig, std::span<const uint32_t> chain) {
    for (size_t i = 0; i < chain.size(); ++i)
        rig.role[chain[i]] = i + 1 == chain.size() ? IkRole::EndEffector
                             : i == 0              ? IkRole::ChainStart
                                                   : IkRole::Middle;
}

}  // namespace sylva::animate
