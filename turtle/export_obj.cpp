// Wavefront OBJ + MTL export, formatted with fmt (shortest round-trip floats).

#include "turtle/export_obj.h"

#include <fmt/format.h>

#include <cstdio>
#include <map>
#include <string>

#include "turtle/atomic_file.h"

namespace sylva::turtle {

namespace fs = std::filesystem;

namespace {

lsys::Diagnostic error(const fs::path& path, std::string message) {
    return lsys::Diagnostic{path.string(), 0, 0, std::move(message), ""};
}

// Text is formatted into this much and written out, so the file is never held whole.
constexpr size_t kChunk = size_t(1) << 20;

}  // namespace

std::vector<lsys::Diagnostic> checkObjTarget(const fs::path& path) {
    fs::path mtlPath = path;
    mtlPath.replace_extension(".mtl");
    // `mtllib` takes a list of names separated by white space (the OBJ specification, and
    // readers such as tinyobjloader split there), and no quoting is defined: refused.
    if (mtlPath.filename().string().find_first_of(" \t\r\n") != std::string::npos)
        return {error(path, "an OBJ file names its .mtl on its 'mtllib' line, where readers "
                            "split names at white space; the output name must not contain "
                            "spaces or tabs")};
    std::vector<lsys::Diagnostic> errors = checkOutputTarget(path);
    if (errors.empty()) errors = checkOutputTarget(mtlPath);
    return errors;
}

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
    if (std::vector<lsys::Diagnostic> e = checkObjTarget(path); !e.empty()) return e;
    std::string mtl = "# sylva 0.1.0\n";
    for (const auto& [key, tris] : groups) {
        ExportMaterial m = exportMaterial(key.second, key.first);
        fmt::format_to(std::back_inserter(mtl),
                       "\nnewmtl {}\nKa 0 0 0\nKd {} {} {}\nKs 0.04 0.04 0.04\nNs {}\nd {}\n"
                       "illum 2\nPr {}\nPm {}\n",
                       m.name, m.baseColor[0], m.baseColor[1], m.baseColor[2],
                       (1 - m.roughness) * 100, m.baseColor[3], m.roughness, m.metallic);
    }

    // The .mtl and the .obj are committed together, the .mtl first.
    lsys::Result<OutputFile> mtlFile = OutputFile::create(mtlPath);
    if (!mtlFile.ok()) return mtlFile.diagnostics;
    lsys::Result<OutputFile> objFile = OutputFile::create(path);
    if (!objFile.ok()) return objFile.diagnostics;
    mtlFile.value->write(mtl);

    std::string obj;
    obj.reserve(kChunk + 256);
    auto out = std::back_inserter(obj);
    auto flush = [&](bool always) {
        if (!always && obj.size() < kChunk) return;
        objFile.value->write(obj);
        obj.clear();
    };
    fmt::format_to(out, "# sylva 0.1.0: {} vertices, {} triangles\nmtllib {}\no plant\n",
                   mesh.vertexCount(), mesh.triangleCount(), mtlPath.filename().string());
    for (const Vec3& p : mesh.positions) {
        fmt::format_to(out, "v {} {} {}\n", p.x, p.y, p.z);
        flush(false);
    }
    for (const Vec3& n : mesh.normals) {
        fmt::format_to(out, "vn {} {} {}\n", n.x, n.y, n.z);
        flush(false);
    }
    for (const auto& uv : mesh.uvs) {
        fmt::format_to(out, "vt {} {}\n", uv[0], uv[1]);
        flush(false);
    }
    for (const auto& [key, tris] : groups) {
        fmt::format_to(out, "usemtl {}\n", exportMaterial(key.second, key.first).name);
        for (uint32_t t : tris) {
            const uint32_t a = mesh.indices[3 * t] + 1, b = mesh.indices[3 * t + 1] + 1,
                           c = mesh.indices[3 * t + 2] + 1;
            fmt::format_to(out, "f {0}/{0}/{0} {1}/{1}/{1} {2}/{2}/{2}\n", a, b, c);
            flush(false);
        }
    }
    flush(true);
    OutputFile* files[] = {&*mtlFile.value, &*objFile.value};
    return commitOutputFiles(files);
}

}  // namespace sylva::turtle
