#pragma once
/// Reading grammar files: preprocessing (comments, #define, #include) and parsing into a Grammar.

#include <filesystem>
#include <string>
#include <string_view>

#include "lsystem/diagnostic.h"
#include "lsystem/grammar.h"

namespace sylva::lsys {

/// How grammar files are read.
struct ParseOptions {
    /// Let `#include` read files outside the grammar's folder (the folder of the file given,
    /// and every folder below it). Off by default: a grammar from a stranger must not read
    /// other files on the machine, whose lines an error message would show.
    bool includesAnywhere = false;
};

/// Parses the grammar file at `path`; `#include` resolves relative to the including file.
/// Every error in the file is reported, each with file:line:col.
Result<Grammar> parseGrammarFile(const std::filesystem::path& path,
                                 const ParseOptions& options = {});

/// Parses grammar text held in memory; `name` is used in diagnostics and `includeDir` resolves
/// `#include` (the current directory when empty) and is the folder includes must stay in.
Result<Grammar> parseGrammarString(std::string_view text, const std::string& name = "<string>",
                                   const std::filesystem::path& includeDir = {},
                                   const ParseOptions& options = {});

}  // namespace sylva::lsys
