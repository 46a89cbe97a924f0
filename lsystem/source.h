#pragma once
/// Internal: grammar source text after preprocessing, with the origin of every character.

#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "lsystem/diagnostic.h"

namespace sylva::lsys {

/// One file read while preprocessing, with its original lines for caret displays.
struct SourceFile {
    std::string path;                ///< as named by the user or the #include
    std::vector<std::string> lines;  ///< physical lines, without newline characters
};

/// Preprocessed text: comments removed, lines spliced, macros expanded, includes inlined.
/// Logical lines end in '\n'; `locs[i]` is where character `text[i]` came from.
struct Source {
    std::string text;
    std::vector<SourceLoc> locs;
    std::vector<SourceFile> files;
};

/// Collects errors as they are found, resolving locations against the source files.
class DiagnosticSink {
  public:
    explicit DiagnosticSink(const std::vector<SourceFile>* files) : files_(files) {}
    /// Records an error at `loc`.
    void error(SourceLoc loc, std::string message);
    /// Records an error without a position in the file `file`.
    void errorInFile(const std::string& file, std::string message);
    /// True when any error was recorded.
    bool failed() const { return !diagnostics_.empty(); }
    /// The errors, in the order found.
    std::vector<Diagnostic>& diagnostics() { return diagnostics_; }

  private:
    const std::vector<SourceFile>* files_;
    std::vector<Diagnostic> diagnostics_;
};

/// Reads and preprocesses the file at `path` into `out` (cpp-like: #define with parameters,
/// #undef, #include "file" relative to the including file, #ifdef/#ifndef/#else/#endif).
/// `sink` must resolve against `out.files`. Includes must stay inside the grammar's folder
/// unless `includesAnywhere`; every file read must be a regular text file (lsystem/limits.h
/// gives the sizes).
void preprocessFile(const std::filesystem::path& path, Source& out, DiagnosticSink& sink,
                    bool includesAnywhere = false);

/// Preprocesses in-memory text named `name` into `out`; includes resolve against `includeDir`
/// (the current directory when empty), which is also the folder they must stay in.
void preprocessString(std::string_view text, const std::string& name,
                      const std::filesystem::path& includeDir, Source& out, DiagnosticSink& sink,
                      bool includesAnywhere = false);

/// Levenshtein distance, for "did you mean" suggestions.
size_t editDistance(std::string_view a, std::string_view b);

}  // namespace sylva::lsys
