#pragma once
/// Reading grammar files: preprocessing (comments, #define, #include) and parsing into a Grammar.

#include <filesystem>
#include <string>
#include <string_view>

#include "lsystem/diagnostic.h"
#include "lsystem/grammar.h"

namespace sylva::lsys {

/// Parses the grammar file at `path`; `#include` resolves relative to the including file.
/// Every error in the file is reported, each with file:line:col.
Result<Grammar> parseGrammarFile(const std::filesystem::path& path);

/// Parses grammar text held in memory; `name` is used in diagnostics and `includeDir` resolves
/// `#include` (the current directory when empty).
Result<Grammar> parseGrammarString(std::string_view text, const std::string& name = "<string>",
                                   const std::filesystem::path& includeDir = {});

}  // namespace sylva::lsys
