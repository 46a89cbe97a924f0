#include "lsystem/diagnostic.h"

#include <fmt/format.h>

namespace sylva::lsys {

std::string formatDiagnostic(const Diagnostic& d) {
    std::string out;
    if (!d.file.empty()) {
        out += d.file;
        if (d.line > 0) out += fmt::format(":{}:{}", d.line, d.col);
        out += ": ";
    }
    out += "error: ";
    out += d.message;
    out += '\n';
    if (d.line > 0 && !d.lineText.empty()) {
        out += "  ";
        out += d.lineText;
        out += "\n  ";
        // Keep tabs so the caret lines up under the column in a terminal.
        for (uint32_t i = 1; i < d.col && i - 1 < d.lineText.size(); ++i)
            out += d.lineText[i - 1] == '\t' ? '\t' : ' ';
        out += "^\n";
    }
    return out;
}

}  // namespace sylva::lsys
