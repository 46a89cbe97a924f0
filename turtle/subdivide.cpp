// Catmull-Clark refinement of the tube cage through OpenSubdiv's Far API.
//
// OpenSubdiv builds the refined topology and the stencil tables; they are copied into flat
// tables of our own, one stencil per vertex of the output mesh (so the UV seam's duplicated
// vertices get their stencil twice and applyStencils writes the mesh's layout directly), with
// float weights and 32-bit indices for a tight per-frame loop.

#include "turtle/subdivide.h"

#include <fmt/format.h>
#include <opensubdiv/far/error.h>
#include <opensubdiv/far/primvarRefiner.h>
#include <opensubdiv/far/stencilTable.h>
#include <opensubdiv/far/stencilTableFactory.h>
#include <opensubdiv/far/topologyDescriptor.h>
#include <opensubdiv/far/topologyRefinerFactory.h>

#include <algorithm>
#include <cmath>
#include <mutex>
#include <string>
#include <vector>

namespace sylva::turtle {

namespace Far = OpenSubdiv::Far;
namespace Sdc = OpenSubdiv::Sdc;

namespace {

// OpenSubdiv reports errors through one global callback (its default prints to stdout).
// It is installed once; messages go to the collector of the thread that is building.
thread_local std::vector<std::string>* tMessages = nullptr;

void onFarError(Far::ErrorType type, const char* message) {
    if (tMessages) tMessages->push_back(fmt::format("OpenSubdiv: {}", message ? message : "?"));
}

void onFarWarning(const char* message) {
    if (tMessages)
        tMessages->push_back(fmt::format("OpenSubdiv warning: {}", message ? message : "?"));
}

void installFarCallbacks() {
    static std::once_flag once;
    std::call_once(once, [] {
        Far::SetErrorCallback(onFarError);
        Far::SetWarningCallback(onFarWarning);
    });
}

/// A flat stencil table: row i holds the (control index, weight) pairs of output i.
struct FlatStencils {
    std::vector<uint32_t> offsets{0};  // size rows+1
    std::vector<uint32_t> indices;
    std::vector<float> weights;

    void appendIdentity(uint32_t c) {
        indices.push_back(c);
        weights.push_back(1.0f);
        offsets.push_back(static_cast<uint32_t>(indices.size()));
    }
};

/// Copies OpenSubdiv stencil `s` as the next row of `t`.
void appendStencil(FlatStencils& t, const Far::StencilTableReal<float>& st, int s) {
    Far::Stencil st1 = st.GetStencil(s);
    const int n = st1.GetSize();
    const Far::Index* idx = st1.GetVertexIndices();
    const float* w = st1.GetWeights();
    for (int k = 0; k < n; ++k) {
        t.indices.push_back(static_cast<uint32_t>(idx[k]));
        t.weights.push_back(w[k]);
    }
    t.offsets.push_back(static_cast<uint32_t>(t.indices.size()));
}

/// A face-varying UV value for PrimvarRefiner.
struct Uv {
    float u = 0, v = 0;
    void Clear() { u = v = 0; }
    void AddWithWeight(const Uv& s, float w) {
        u += w * s.u;
        v += w * s.v;
    }
};

Vec3 sub(Vec3 a, Vec3 b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
Vec3 cross(Vec3 a, Vec3 b) {
    return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}

}  // namespace

struct Refinement::Impl {
    int level = 0;
    size_t cageVertices = 0;
    std::unique_ptr<Far::TopologyRefiner> refiner;
    bool hasUvs = false;

    // Base face-varying values: the cage vertex of each and whether its u is shifted by 1.
    std::vector<uint32_t> baseValueVertex;
    std::vector<uint8_t> baseValueShift;

    // Output mesh layout.
    std::vector<uint32_t> outToVertex;   // output vertex -> refined vertex (last level)
    FlatStencils vertexStencils;         // per output vertex
    FlatStencils varyingStencils;        // per refined vertex (not per output vertex)
    std::vector<uint32_t> triangles;     // output vertex indices, 3 per triangle
    std::vector<uint32_t> triangleFace;  // cage face of each triangle
    // Refined faces in refined-vertex numbering, for normals.
    std::vector<uint32_t> faceStart{0};
    std::vector<uint32_t> faceVerts;
    size_t refinedVertices = 0;
};

Refinement::Refinement() = default;
Refinement::~Refinement() = default;
Refinement::Refinement(Refinement&&) noexcept = default;
Refinement& Refinement::operator=(Refinement&&) noexcept = default;
Refinement::Refinement(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}

int Refinement::level() const { return impl_ ? impl_->level : 0; }
size_t Refinement::cageVertexCount() const { return impl_ ? impl_->cageVertices : 0; }
size_t Refinement::refinedVertexCount() const { return impl_ ? impl_->outToVertex.size() : 0; }
size_t Refinement::refinedTriangleCount() const { return impl_ ? impl_->triangles.size() / 3 : 0; }
size_t Refinement::stencilEntryCount() const {
    return impl_ ? impl_->vertexStencils.indices.size() : 0;
}

uint64_t refinedTriangleCount(const Cage& cage, int level) {
    uint64_t total = 0;
    for (uint32_t n : cage.faceSize) {
        if (level == 0)
            total += n >= 3 ? n - 2 : 0;
        else if (n == 4)
            total += 2ull << (2 * level);
        else
            total += 2ull * n << (2 * (level - 1));
    }
    return total;
}

lsys::Result<Refinement> buildRefinement(const Cage& cage, int level) {
    lsys::Result<Refinement> result;
    auto fail = [&](std::string message) {
        result.diagnostics.push_back(lsys::Diagnostic::general(std::move(message)));
    };
    if (level < 0 || level > kMaxSubdivisionLevel) {
        fail(fmt::format("subdivision level {} is outside 0..{}", level, kMaxSubdivisionLevel));
        return result;
    }
    const size_t nv = cage.vertexCount(), nf = cage.faceCount();
    if (nv == 0 || nf == 0) {
        fail("the cage has no vertices or no faces");
        return result;
    }
    if (nv > 0x7fffffffu || cage.faceIndices.size() > 0x7fffffffu) {
        fail(fmt::format("the cage is too large for OpenSubdiv ({} vertices, {} face indices)", nv,
                         cage.faceIndices.size()));
        return result;
    }
    if (!cage.uvs.empty() && cage.uvs.size() != nv)
        fail(fmt::format("the cage has {} vertices but {} uvs", nv, cage.uvs.size()));
    if (cage.joints.size() != nv || cage.weights.size() != nv)
        fail(fmt::format("the cage has {} vertices but {} joints and {} weights", nv,
                         cage.joints.size(), cage.weights.size()));
    if (cage.faceMaterial.size() != nf)
        fail(fmt::format("the cage has {} faces but {} face materials", nf,
                         cage.faceMaterial.size()));
    size_t sum = 0;
    for (size_t f = 0; f < nf; ++f) {
        if (cage.faceSize[f] < 3) {
            fail(fmt::format("cage face {} has {} vertices (at least 3 needed)", f,
                             cage.faceSize[f]));
            return result;
        }
        sum += cage.faceSize[f];
    }
    if (sum != cage.faceIndices.size()) {
        fail(fmt::format("the cage's face sizes add up to {} but it has {} face indices", sum,
                         cage.faceIndices.size()));
        return result;
    }
    for (size_t i = 0; i < sum; ++i)
        if (cage.faceIndices[i] >= nv) {
            fail(fmt::format("cage face index {} is {}, past the {} vertices", i,
                             cage.faceIndices[i], nv));
            return result;
        }
    if (!result.diagnostics.empty()) return result;

    installFarCallbacks();
    std::vector<std::string> messages;
    tMessages = &messages;
    struct Reset {
        ~Reset() { tMessages = nullptr; }
    } reset;

    auto impl = std::make_unique<Refinement::Impl>();
    impl->level = level;
    impl->cageVertices = nv;
    impl->hasUvs = !cage.uvs.empty();

    // Face-varying UV values: one per (vertex, shifted) pair that some face corner uses.
    std::vector<int> sizes(cage.faceSize.begin(), cage.faceSize.end());
    std::vector<Far::Index> verts(cage.faceIndices.begin(), cage.faceIndices.end());
    std::vector<Far::Index> fvarIndices;
    if (impl->hasUvs) {
        fvarIndices.resize(sum);
        std::vector<int32_t> valueOf(2 * nv, -1);
        size_t start = 0;
        for (size_t f = 0; f < nf; ++f) {
            const uint32_t n = cage.faceSize[f];
            // Shift the small u's of a face that spans more than half a turn, when that
            // brings it within half a turn (a side quad or cap fan triangle across the seam);
            // a cap polygon holding the whole ring keeps its values, so only the seam splits.
            float lo = 2, hi = -1, slo = 3, shi = -1;
            for (uint32_t k = 0; k < n; ++k) {
                float u = cage.uvs[cage.faceIndices[start + k]][0];
                lo = std::min(lo, u);
                hi = std::max(hi, u);
                float su = u < 0.5f ? u + 1 : u;
                slo = std::min(slo, su);
                shi = std::max(shi, su);
            }
            const bool wraps = hi - lo > 0.5f && shi - slo <= 0.5f;
            for (uint32_t k = 0; k < n; ++k) {
                const uint32_t v = cage.faceIndices[start + k];
                const uint8_t shift = wraps && cage.uvs[v][0] < 0.5f ? 1 : 0;
                int32_t& id = valueOf[2 * v + shift];
                if (id < 0) {
                    id = static_cast<int32_t>(impl->baseValueVertex.size());
                    impl->baseValueVertex.push_back(v);
                    impl->baseValueShift.push_back(shift);
                }
                fvarIndices[start + k] = id;
            }
            start += n;
        }
    }

    Far::TopologyDescriptor desc;
    desc.numVertices = static_cast<int>(nv);
    desc.numFaces = static_cast<int>(nf);
    desc.numVertsPerFace = sizes.data();
    desc.vertIndicesPerFace = verts.data();
    Far::TopologyDescriptor::FVarChannel channel;
    if (impl->hasUvs) {
        channel.numValues = static_cast<int>(impl->baseValueVertex.size());
        channel.valueIndices = fvarIndices.data();
        desc.numFVarChannels = 1;
        desc.fvarChannels = &channel;
    }
    Sdc::Options sdc;
    sdc.SetVtxBoundaryInterpolation(Sdc::Options::VTX_BOUNDARY_EDGE_AND_CORNER);
    // Smooth UVs, sharp only at face-varying corners: u stays constant along the seam.
    sdc.SetFVarLinearInterpolation(Sdc::Options::FVAR_LINEAR_CORNERS_ONLY);
    using Factory = Far::TopologyRefinerFactory<Far::TopologyDescriptor>;
    impl->refiner.reset(Factory::Create(desc, Factory::Options(Sdc::SCHEME_CATMARK, sdc)));
    if (!impl->refiner) {
        if (messages.empty()) messages.push_back("OpenSubdiv could not build the topology");
        for (std::string& m : messages) fail(std::move(m));
        return result;
    }
    Far::TopologyRefiner& refiner = *impl->refiner;
    if (level > 0) {
        Far::TopologyRefiner::UniformOptions uo(level);
        uo.fullTopologyInLastLevel = true;
        refiner.RefineUniform(uo);
    }
    const Far::TopologyLevel& last = refiner.GetLevel(level);
    const int refinedVerts = last.GetNumVertices();
    impl->refinedVertices = static_cast<size_t>(refinedVerts);

    // Stencils for the last level's vertices, from the control vertices.
    // The float factory's own type: Far::StencilTableFactory::Create downcasts the table it
    // builds (a StencilTableReal<float>) to StencilTable, which is undefined behaviour that
    // UBSan's vptr check reports.
    using StencilFactory = Far::StencilTableFactoryReal<float>;
    using Table = Far::StencilTableReal<float>;
    auto makeTable = [&](StencilFactory::Mode mode) {
        StencilFactory::Options so;
        so.interpolationMode = mode;
        so.generateOffsets = true;
        so.generateControlVerts = false;
        so.generateIntermediateLevels = false;
        so.factorizeIntermediateLevels = true;
        so.maxLevel = static_cast<unsigned>(level);
        return std::unique_ptr<const Table>(StencilFactory::Create(refiner, so));
    };
    std::unique_ptr<const Table> vertexTable, varyingTable;
    if (level > 0) {
        vertexTable = makeTable(StencilFactory::INTERPOLATE_VERTEX);
        varyingTable = makeTable(StencilFactory::INTERPOLATE_VARYING);
        if (!vertexTable || !varyingTable || vertexTable->GetNumStencils() != refinedVerts ||
            varyingTable->GetNumStencils() != refinedVerts) {
            if (messages.empty())
                messages.push_back(
                    fmt::format("OpenSubdiv built {} stencils for {} refined vertices",
                                vertexTable ? vertexTable->GetNumStencils() : 0, refinedVerts));
            for (std::string& m : messages) fail(std::move(m));
            return result;
        }
    }

    // Output vertices: the refined face-varying values (seam split), or the refined vertices.
    const int faces = last.GetNumFaces();
    if (impl->hasUvs) {
        impl->outToVertex.assign(static_cast<size_t>(last.GetNumFVarValues(0)), UINT32_MAX);
        for (int f = 0; f < faces; ++f) {
            Far::ConstIndexArray fv = last.GetFaceVertices(f);
            Far::ConstIndexArray fval = last.GetFaceFVarValues(f, 0);
            for (int k = 0; k < fv.size(); ++k)
                impl->outToVertex[static_cast<size_t>(fval[k])] = static_cast<uint32_t>(fv[k]);
        }
        for (uint32_t& v : impl->outToVertex)
            if (v == UINT32_MAX) v = 0;  // a value no face uses: never referenced
    } else {
        impl->outToVertex.resize(static_cast<size_t>(refinedVerts));
        for (int v = 0; v < refinedVerts; ++v) impl->outToVertex[v] = static_cast<uint32_t>(v);
    }

    // Per output vertex vertex stencils; per refined vertex varying stencils.
    FlatStencils& vs = impl->vertexStencils;
    vs.offsets.reserve(impl->outToVertex.size() + 1);
    if (level > 0) vs.indices.reserve(vertexTable->GetControlIndices().size() + 64);
    for (uint32_t v : impl->outToVertex) {
        if (level == 0)
            vs.appendIdentity(v);
        else
            appendStencil(vs, *vertexTable, static_cast<int>(v));
    }
    FlatStencils& ys = impl->varyingStencils;
    for (int v = 0; v < refinedVerts; ++v) {
        if (level == 0)
            ys.appendIdentity(static_cast<uint32_t>(v));
        else
            appendStencil(ys, *varyingTable, v);
    }

    // Cage face of every refined face, then triangles (quads split along 0-2, n-gons fanned).
    std::vector<uint32_t> parent(static_cast<size_t>(faces));
    for (int f = 0; f < faces; ++f) {
        int p = f;
        for (int l = level; l > 0; --l) p = refiner.GetLevel(l).GetFaceParentFace(p);
        parent[f] = static_cast<uint32_t>(p);
    }
    impl->triangles.reserve(static_cast<size_t>(faces) * 6);
    for (int f = 0; f < faces; ++f) {
        Far::ConstIndexArray fv = last.GetFaceVertices(f);
        Far::ConstIndexArray corner = impl->hasUvs ? last.GetFaceFVarValues(f, 0) : fv;
        for (int k = 0; k < fv.size(); ++k) impl->faceVerts.push_back(static_cast<uint32_t>(fv[k]));
        impl->faceStart.push_back(static_cast<uint32_t>(impl->faceVerts.size()));
        for (int k = 1; k + 1 < fv.size(); ++k) {
            impl->triangles.push_back(static_cast<uint32_t>(corner[0]));
            impl->triangles.push_back(static_cast<uint32_t>(corner[k]));
            impl->triangles.push_back(static_cast<uint32_t>(corner[k + 1]));
            impl->triangleFace.push_back(parent[f]);
        }
    }
    if (!messages.empty()) {
        // OpenSubdiv built something but complained (for example about non-manifold edges).
        for (std::string& m : messages) fail(std::move(m));
        return result;
    }
    result.value = Refinement(std::move(impl));
    return result;
}

void applyStencils(const Refinement& r, const Vec3* cagePositions, Vec3* refinedPositions) {
    applyStencils(r, cagePositions, refinedPositions, 0, r.impl().outToVertex.size());
}

void applyStencils(const Refinement& r, const Vec3* cagePositions, Vec3* refinedPositions,
                   size_t begin, size_t end) {
    const Refinement::Impl& m = r.impl();
    const uint32_t* off = m.vertexStencils.offsets.data();
    const uint32_t* idx = m.vertexStencils.indices.data();
    const float* w = m.vertexStencils.weights.data();
    end = std::min(end, m.outToVertex.size());
    for (size_t i = begin; i < end; ++i) {
        float x = 0, y = 0, z = 0;
        for (uint32_t k = off[i], e = off[i + 1]; k < e; ++k) {
            const Vec3& p = cagePositions[idx[k]];
            const float wk = w[k];
            x += wk * p.x;
            y += wk * p.y;
            z += wk * p.z;
        }
        refinedPositions[i] = {x, y, z};
    }
}

void refinedNormals(const Refinement& r, const Vec3* refinedPositions, Vec3* normals) {
    NormalWorkspace work;
    refinedNormals(r, refinedPositions, normals, work);
}

void refinedNormals(const Refinement& r, const Vec3* refinedPositions, Vec3* normals,
                    NormalWorkspace& work) {
    const Refinement::Impl& m = r.impl();
    // Positions per refined vertex: any output vertex of it carries the same position.
    std::vector<Vec3>& pos = work.positions;
    std::vector<Vec3>& acc = work.sums;
    pos.resize(m.refinedVertices);
    acc.assign(m.refinedVertices, Vec3{});
    for (size_t o = 0; o < m.outToVertex.size(); ++o) pos[m.outToVertex[o]] = refinedPositions[o];
    const size_t faces = m.faceStart.size() - 1;
    for (size_t f = 0; f < faces; ++f) {
        const uint32_t s = m.faceStart[f], n = m.faceStart[f + 1] - s;
        const uint32_t* fv = &m.faceVerts[s];
        Vec3 nrm;
        if (n == 4) {
            // Cross product of the diagonals: twice the quad's vector area.
            nrm = cross(sub(pos[fv[2]], pos[fv[0]]), sub(pos[fv[3]], pos[fv[1]]));
        } else {
            // Newell's method for a polygon's vector area.
            for (uint32_t k = 0; k < n; ++k) {
                const Vec3 a = pos[fv[k]], b = pos[fv[(k + 1) % n]];
                nrm.x += (a.y - b.y) * (a.z + b.z);
                nrm.y += (a.z - b.z) * (a.x + b.x);
                nrm.z += (a.x - b.x) * (a.y + b.y);
            }
        }
        for (uint32_t k = 0; k < n; ++k) {
            Vec3& a = acc[fv[k]];
            a.x += nrm.x;
            a.y += nrm.y;
            a.z += nrm.z;
        }
    }
    for (Vec3& a : acc) {
        const float len = std::sqrt(a.x * a.x + a.y * a.y + a.z * a.z);
        a = len > 0 ? Vec3{a.x / len, a.y / len, a.z / len} : Vec3{0, 1, 0};
    }
    for (size_t o = 0; o < m.outToVertex.size(); ++o) normals[o] = acc[m.outToVertex[o]];
}

SkinnedMesh refine(const Cage& cage, const Refinement& r) {
    const Refinement::Impl& m = r.impl();
    SkinnedMesh mesh;
    const size_t n = m.outToVertex.size();
    mesh.positions.resize(n);
    applyStencils(r, cage.positions.data(), mesh.positions.data());
    mesh.normals.resize(n);
    refinedNormals(r, mesh.positions.data(), mesh.normals.data());

    // UVs: the base face-varying values, refined level by level.
    mesh.uvs.assign(n, {0.0f, 0.0f});
    if (m.hasUvs) {
        std::vector<Uv> src(m.baseValueVertex.size());
        for (size_t i = 0; i < src.size(); ++i) {
            const auto& uv = cage.uvs[m.baseValueVertex[i]];
            src[i] = {uv[0] + static_cast<float>(m.baseValueShift[i]), uv[1]};
        }
        Far::PrimvarRefiner primvar(*m.refiner);
        for (int l = 1; l <= m.level; ++l) {
            std::vector<Uv> dst(static_cast<size_t>(m.refiner->GetLevel(l).GetNumFVarValues(0)));
            const Uv* from = src.data();
            Uv* to = dst.data();
            primvar.InterpolateFaceVarying(l, from, to, 0);
            src.swap(dst);
        }
        for (size_t o = 0; o < n; ++o) mesh.uvs[o] = {src[o].u, src[o].v};
    }

    // Influences: the varying stencils' weights times each control vertex's bone weights,
    // summed per bone; then the 4 largest, renormalised (ties: the lower bone first).
    std::vector<std::array<uint16_t, 4>> joints(m.refinedVertices);
    std::vector<std::array<float, 4>> weights(m.refinedVertices);
    std::vector<std::pair<uint16_t, float>> acc;
    const FlatStencils& ys = m.varyingStencils;
    for (size_t v = 0; v < m.refinedVertices; ++v) {
        acc.clear();
        for (uint32_t k = ys.offsets[v]; k < ys.offsets[v + 1]; ++k) {
            const uint32_t c = ys.indices[k];
            for (int j = 0; j < 4; ++j) {
                const float wj = ys.weights[k] * cage.weights[c][j];
                if (wj == 0) continue;
                const uint16_t bone = cage.joints[c][j];
                auto it = std::find_if(acc.begin(), acc.end(),
                                       [&](const auto& e) { return e.first == bone; });
                if (it == acc.end())
                    acc.emplace_back(bone, wj);
                else
                    it->second += wj;
            }
        }
        std::sort(acc.begin(), acc.end(), [](const auto& a, const auto& b) {
            return a.second != b.second ? a.second > b.second : a.first < b.first;
        });
        const size_t keep = std::min<size_t>(4, acc.size());
        float total = 0;
        for (size_t j = 0; j < keep; ++j) total += std::max(acc[j].second, 0.0f);
        std::array<uint16_t, 4> jv{0, 0, 0, 0};
        std::array<float, 4> wv{0, 0, 0, 0};
        if (total > 0) {
            for (size_t j = 0; j < keep; ++j) {
                jv[j] = acc[j].first;
                wv[j] = std::max(acc[j].second, 0.0f) / total;
            }
        } else {
            wv[0] = 1;  // no influence at all: bind to bone 0 rather than to nothing
        }
        joints[v] = jv;
        weights[v] = wv;
    }
    mesh.joints.resize(n);
    mesh.weights.resize(n);
    for (size_t o = 0; o < n; ++o) {
        mesh.joints[o] = joints[m.outToVertex[o]];
        mesh.weights[o] = weights[m.outToVertex[o]];
    }

    mesh.indices = m.triangles;
    mesh.triangleMaterial.resize(m.triangleFace.size());
    for (size_t t = 0; t < m.triangleFace.size(); ++t)
        mesh.triangleMaterial[t] = cage.faceMaterial[m.triangleFace[t]];
    return mesh;
}

}  // namespace sylva::turtle
