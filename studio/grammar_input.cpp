#include "studio/grammar_input.h"

#include <fmt/format.h>

#include <algorithm>
#include <charconv>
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

std::string checkSeedOption(const std::string& text) {
    uint64_t v = 0;
    const char* end = text.data() + text.size();
    auto [stop, ec] = std::from_chars(text.data(), end, v);
    bool digits = !text.empty() && std::all_of(text.begin(), text.end(),
                                               [](char c) { return c >= '0' && c <= '9'; });
    if (digits && ec == std::errc() && stop == end) return {};
    return fmt::format(
        "the seed must be a whole number from 0 to 18446744073709551615, found "
        "'{}'",
        text);
}

namespace {

// What a path that is not a regular file is, for the message.
std::string notAGrammar(const std::filesystem::file_status& st) {
    switch (st.type()) {
        case std::filesystem::file_type::directory:
            return "a directory";
        case std::filesystem::file_type::character:
            return "a character device";
        case std::filesystem::file_type::block:
            return "a block device";
        case std::filesystem::file_type::fifo:
            return "a FIFO (named pipe)";
        case std::filesystem::file_type::socket:
            return "a socket";
        default:
            return "not a regular file";
    }
}

}  // namespace

std::optional<lsys::Grammar> loadGrammar(const std::string& file,
                                         const lsys::ParseOptions& options) {
    std::error_code ec;
    std::filesystem::file_status st = std::filesystem::status(file, ec);
    if (!std::filesystem::exists(st)) {
        printError(file, "no such grammar file");
        return std::nullopt;
    }
    if (!std::filesystem::is_regular_file(st)) {
        printError(file, fmt::format("this is {}, not a grammar file", notAGrammar(st)));
        return std::nullopt;
    }
    lsys::Result<lsys::Grammar> parsed = lsys::parseGrammarFile(file, options);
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
