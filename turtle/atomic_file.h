#pragma once
/// Output files written whole or not at all: every file the program writes (meshes, their
/// .bin and .mtl, images) is written to a temporary beside its target and renamed over it when
/// complete, after the data and then the folder are synced (fsync), so neither a failure nor a
/// crash nor a power cut leaves a partial file under the target's name.
///
/// The policy for targets (docs/cli.md, "Limits"):
/// - absent, or a regular file: written. A replaced file keeps its permission bits (and, when
///   the program may set them, its owner and group); a read-only file (no write bit, or not
///   writable by this user) is refused rather than replaced behind its permissions;
/// - a symbolic link is followed: the file it points to is replaced and the link stays;
/// - a directory, a device node, a FIFO or a socket is refused;
/// - the folder must exist and be writable.
/// Several files committed together (a .gltf and its .bin, an .obj and its .mtl) are renamed
/// in order; if a rename fails, the files already renamed get their old contents back, so a
/// new file never stands beside an old one.

#include <cstdio>
#include <filesystem>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "lsystem/diagnostic.h"

namespace sylva::turtle {

/// Checks that `target` may be written under the policy above, before any work is done.
/// Returns the errors (each naming `target`); empty when a write may proceed.
std::vector<lsys::Diagnostic> checkOutputTarget(const std::filesystem::path& target);

/// A file being written: a temporary beside its target until commitOutputFiles renames it.
/// Destroying one that was not committed removes the temporary. Move-only.
class OutputFile {
  public:
    /// Checks `target` (checkOutputTarget) and creates the temporary.
    static lsys::Result<OutputFile> create(const std::filesystem::path& target);

    OutputFile(OutputFile&& other) noexcept;
    OutputFile& operator=(OutputFile&& other) noexcept;
    OutputFile(const OutputFile&) = delete;
    OutputFile& operator=(const OutputFile&) = delete;
    ~OutputFile();

    /// Appends bytes; false (and the file is marked failed) when the write fails.
    bool write(const void* data, size_t size);
    /// Appends text.
    bool write(std::string_view text) { return write(text.data(), text.size()); }
    /// The open temporary, for writers that take a stdio stream (buffered; flushed on commit).
    std::FILE* stream() const { return file_; }
    /// The name the file will have (a symbolic link's destination when the target is a link).
    const std::filesystem::path& target() const { return target_; }
    /// The name the user gave, for messages.
    const std::filesystem::path& displayName() const { return display_; }
    /// The temporary's name.
    const std::filesystem::path& temporary() const { return temporary_; }

  private:
    OutputFile() = default;
    void discard();
    friend std::vector<lsys::Diagnostic> commitOutputFiles(std::span<OutputFile* const> files);

    std::FILE* file_ = nullptr;
    std::filesystem::path display_;
    std::filesystem::path target_;
    std::filesystem::path temporary_;
    bool failed_ = false;
};

/// Flushes and syncs each file, renames each over its target in order, and syncs the folders.
/// All or nothing: on any failure every target keeps its old contents (or stays absent) and
/// every temporary is removed. The files are closed afterwards either way.
std::vector<lsys::Diagnostic> commitOutputFiles(std::span<OutputFile* const> files);

/// Writes `bytes` to `target` through a temporary (create, write, commit).
std::vector<lsys::Diagnostic> writeFileAtomically(const std::filesystem::path& target,
                                                  std::string_view bytes);

/// For a program about to end on a signal: waits for a commit in progress to finish, removes
/// every temporary still open and makes every later create or commit wait forever. The caller
/// must end the process (_exit) right after. Not async-signal-safe: call it from a thread.
void abandonOutputFilesForExit();

}  // namespace sylva::turtle
