#include "studio/grammar_input.h"

#include <fmt/format.h>

#include <cstdio>
#include <filesystem>

#include "lsystem/parse.h"

namespace sylva::studio {

void printDiagnostics(const std::vector<lsys::Diagnostic>& diagnostics) {
    for (const lsys::Diagnostic& d : diagnostics)
        std::fputs(lsys::formatDiagnostic(d).c_str(), stderr);
}

void printError(const std::string& where, const std::string& message) {
    std::fputs(fmt::format("{}: error: {}\n", where, message).c_str(), stderr);
}

std::optional<lsys::Grammar> loadGrammar(const std::string& file) {
    std::error_code ec;
    if (!std::filesystem::is_regular_file(file, ec)) {
        printError(file, "no such grammar file");
        return std::nullopt;
    }
    lsys::Result<lsys::Grammar> parsed = lsys::parseGrammarFile(file);
    if (!parsed.ok()) {
        printDiagnostics(parsed.diagnostics);
        std::fputs(fmt::format("{} error{} in {}\n", parsed.diagnostics.size(),
                               parsed.diagnostics.size() == 1 ? "" : "s", file)
                       .c_str(),
                   stderr);
        return std::nullopt;
    }
    return std::move(*parsed.value);
}

}  // namespace sylva::studio
