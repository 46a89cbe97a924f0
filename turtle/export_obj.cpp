// Wavefront OBJ + MTL export, formatted with fmt (shortest round-trip floats).

#include "turtle/export_obj.h"

#include <fmt/format.h>
#include <unistd.h>

#include <atomic>
#include <cstdio>
#include <map>
#include <string>
#include <system_error>

namespace sylva::turtle {

namespace fs = std::filesystem;

namespace {

std::atomic<unsigned> gObjTempCounter{0};

/// Writes `text` to a temporary file in `path`'s directory and renames it to `path`.
std::vector<lsys::Diagnostic> writeFileAtomically(const fs::path& path, const std::string& text) {
    auto error = [&](std::string m) {
        return std::vector<lsys::Diagnostic>{lsys::Diagnostic{path.string(), 0, 0, std::move(m), ""}};
    };
    const fs::path dir = path.has_parent_path() ? path.parent_path() : fs::path(".");
    std::error_code ec;
    if (!fs::is_directory(dir, ec))
        return error(fmt::format("the directory {} does not exist", dir.string()));
    const fs::path tmp = dir / fmt::format(".{}.tmp-{}-{}", path.filename().string(), ::getpid(),
                                           gObjTempCounter++);
    std::FILE* f = std::fopen(tmp.string().c_str(), "wb");
    if (!f) return error("cannot create the file");
    const bool wrote = std::fwrite(text.data(), 1, text.size(), f) == text.size();
    const bool closed = std::fclose(f) == 0;
    if (!wrote || !closed) {
        fs::remove(tmp, ec);
        return error("cannot write the file");
    }
    fs::rename(tmp, path, ec);
    if (ec) {
        fs::remove(tmp, ec);
        return error(fmt::format("cannot rename the file into place: {}", ec.message()));
    }
    return {};
}

}  // namespace

std::vector<lsys::Diagnostic> writeObj(const fs::path& path, const Plant& plant,
                                       const SkinnedMesh& mesh,
                                       const MeshExportOptions& options) {
    std::vector<lsys::Diagnostic> errors = checkExportMesh(plant, mesh);
    for (lsys::Diagnostic& d : errors) d.file = path.string();
    if (!errors.empty()) return errors;

    std::map<std::pair<bool, uint16_t>, std::vector<uint32_t>> groups;
    for (size_t t = 0; t < mesh.triangleCount(); ++t)
        groups[{t >= options.organTriangleStart, mesh.triangleMaterial[t]}].push_back(
            static_cast<uint32_t>(t));

    fs::path mtlPath = path;
    mtlPath.replace_extension(".mtl");
    std::string mtl = "# sylva 0.1.0\n";
    for (const auto& [key, tris] : groups) {
        ExportMaterial m = exportMaterial(key.second, key.first);
        fmt::format_to(std::back_inserter(mtl),
                       "\nnewmtl {}\nKa 0 0 0\nKd {} {} {}\nKs 0.04 0.04 0.04\nNs {}\nd {}\n"
                       "illum 2\nPr {}\nPm {}\n",
                       m.name, m.baseColor[0], m.baseColor[1], m.baseColor[2],
                       (1 - m.roughness) * 100, m.baseColor[3], m.roughness, m.metallic);
    }

    std::string obj;
    obj.reserve(mesh.vertexCount() * 100 + mesh.indices.size() * 12);
    auto out = std::back_inserter(obj);
    fmt::format_to(out, "# sylva 0.1.0: {} vertices, {} triangles\nmtllib {}\no plant\n",
                   mesh.vertexCount(), mesh.triangleCount(), mtlPath.filename().string());
    for (const Vec3& p : mesh.positions) fmt::format_to(out, "v {} {} {}\n", p.x, p.y, p.z);
    for (const Vec3& n : mesh.normals) fmt::format_to(out, "vn {} {} {}\n", n.x, n.y, n.z);
    for (const auto& uv : mesh.uvs) fmt::format_to(out, "vt {} {}\n", uv[0], uv[1]);
    for (const auto& [key, tris] : groups) {
        fmt::format_to(out, "usemtl {}\n", exportMaterial(key.second, key.first).name);
        for (uint32_t t : tris) {
            const uint32_t a = mesh.indices[3 * t] + 1, b = mesh.indices[3 * t + 1] + 1,
                           c = mesh.indices[3 * t + 2] + 1;
            fmt::format_to(out, "f {0}/{0}/{0} {1}/{1}/{1} {2}/{2}/{2}\n", a, b, c);
        }
    }
    errors = writeFileAtomically(mtlPath, mtl);
    if (!errors.empty()) return errors;
    return writeFileAtomically(path, obj);
}

}  // namespace sylva::turtle
