#pragma once
/// Internal: context matching tables (ABOP section 1.8). For every module, the module its
/// left-context walk and its right-context walk stop at, so that matching a context of k
/// modules costs k lookups however many ignored modules or sibling branches lie between.

#include <cstdint>
#include <vector>

#include "lsystem/lstring.h"

namespace sylva::lsys {

/// No module: the walk reached the start or end of the string, or a `]` ends it.
inline constexpr uint32_t kNoContext = 0xffffffffu;

/// Where context walks stop, per module of one string.
struct ContextTables {
    /// left[i]: the nearest module before i toward the root, skipping ignored symbols, whole
    /// bracketed branches (`[...]` before i), and stepping out of the branch i is in at its
    /// `[`; kNoContext at the start of the string or past an unmatched `]`.
    FlatArray<uint32_t> left;
    /// right[i]: the nearest module after i, skipping ignored symbols and whole branches that
    /// start after i; kNoContext at the end of the string, at the `]` closing i's branch, or
    /// at an unmatched `[`.
    FlatArray<uint32_t> right;
};

/// Builds the tables of `s` in two linear passes; `skip[sym]` is 1 for ignored symbols
/// (Grammar::contextSkip; brackets are never ignored).
void buildContextTables(const LString& s, const std::vector<uint8_t>& skip, ContextTables& out);

}  // namespace sylva::lsys
