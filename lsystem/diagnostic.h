#pragma once
/// Diagnostics: errors in input as values, each with file:line:col where a file is involved.

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace sylva::lsys {

/// A position in a source file: index into the source's file table, 1-based line and column.
struct SourceLoc {
    uint32_t file = 0;  ///< index into Source::files (or Grammar::files)
    uint32_t line = 0;  ///< 1-based; 0 means "no position"
    uint32_t col = 0;   ///< 1-based, in bytes
};

/// One error, resolved to printable form: file name, position, message and the offending line.
struct Diagnostic {
    std::string file;           ///< path as the user named it; empty when no file is involved
    uint32_t line = 0;          ///< 1-based; 0 when the error has no position
    uint32_t col = 0;           ///< 1-based
    std::string message;        ///< what is wrong, without the "error:" prefix
    std::string lineText;       ///< the source line, for the caret display; may be empty; a long
                                ///< line is kept only around the column (see lineTextCol)
    uint32_t lineTextCol = 1;   ///< the column of lineText's first byte
    bool lineTextMore = false;  ///< the line goes on past the end of lineText

    /// An error that involves no file (no position, no source line).
    static Diagnostic general(std::string message) {
        Diagnostic d;
        d.message = std::move(message);
        return d;
    }
};

/// Keeps only the part of a long source line around byte column `col` (1-based) in
/// d.lineText, setting lineTextCol and lineTextMore; whole UTF-8 characters are kept.
void setLineText(Diagnostic& d, std::string_view line);

/// Formats `file:line:col: error: message`, then the line and a caret under the column. The
/// line is clipped around the column (`...` marks what is left out), and bytes that are not
/// printable (control bytes, NUL, bytes of no UTF-8 character) show as \xHH, in the message
/// too, which is cut after a few hundred bytes.
std::string formatDiagnostic(const Diagnostic& d);

/// A value or the diagnostics that prevented it. A library never prints or exits.
template <class T>
struct Result {
    std::optional<T> value;               ///< set on success
    std::vector<Diagnostic> diagnostics;  ///< every error found (empty on success)
    bool ok() const { return value.has_value(); }
};

}  // namespace sylva::lsys
