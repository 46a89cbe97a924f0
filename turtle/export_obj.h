#pragma once
/// Export of a plant's mesh as Wavefront OBJ (positions, normals, UVs; one group per
/// material) with an .mtl of the same stem beside it, one material per (kind, color index)
/// used: the same bark and leaf materials as the glTF export (Kd from the base color, and the
/// PBR extension's Pr/Pm). The skin (bones, weights) has no place in OBJ and is not written.
/// Both files are written through turtle/atomic_file.h and committed together, the .mtl
/// first. An output name with white space is refused: `mtllib` lists names separated by it.

#include <filesystem>
#include <vector>

#include "lsystem/diagnostic.h"
#include "turtle/export_gltf.h"
#include "turtle/plant.h"

namespace sylva::turtle {

/// Checks, before the work, that `path` and the .mtl beside it could be written (the name
/// without white space, and turtle::checkOutputTarget for both). Empty when they may be.
std::vector<lsys::Diagnostic> checkObjTarget(const std::filesystem::path& path);

/// Writes `mesh` as OBJ at `path` and its materials at `path` with the extension .mtl.
/// `plant` is used for the consistency checks. Returns the errors; empty on success.
std::vector<lsys::Diagnostic> writeObj(const std::filesystem::path& path, const Plant& plant,
                                       const SkinnedMesh& mesh,
                                       const MeshExportOptions& options = {});

}  // namespace sylva::turtle
