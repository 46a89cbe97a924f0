#include "lsystem/context.h"

#include "lsystem/grammar.h"

namespace sylva::lsys {

void buildContextTables(const LString& s, const std::vector<uint8_t>& skip, ContextTables& out) {
    const size_t n = s.size();
    const uint32_t* sym = s.sym.data();
    auto ignored = [&](uint32_t c) { return c < skip.size() && skip[c] != 0; };

    // The partner of every bracket: kNoContext for an unmatched `]`, n for an unmatched `[`.
    FlatArray<uint32_t> match(n);
    std::vector<uint32_t> stack;
    for (size_t i = 0; i < n; ++i) {
        if (sym[i] == kSymPush) {
            stack.push_back(static_cast<uint32_t>(i));
        } else if (sym[i] == kSymPop) {
            if (stack.empty()) {
                match[i] = kNoContext;
            } else {
                match[i] = stack.back();
                match[stack.back()] = static_cast<uint32_t>(i);
                stack.pop_back();
            }
        }
    }
    for (uint32_t open : stack) match[open] = static_cast<uint32_t>(n);

    // The walk from i looks at j = i - 1 first: a module stops it; an ignored symbol or a `[`
    // (stepping out of the branch) continues it exactly as the walk from j would; a `]`
    // continues it as the walk from its `[` would (the branch is skipped whole).
    out.left.resize(n);
    uint32_t* left = out.left.data();
    for (size_t i = 0; i < n; ++i) {
        if (i == 0) {
            left[i] = kNoContext;
            continue;
        }
        size_t j = i - 1;
        uint32_t c = sym[j];
        if (c == kSymPop)
            left[i] = match[j] == kNoContext ? kNoContext : left[match[j]];
        else if (c == kSymPush || ignored(c))
            left[i] = left[j];
        else
            left[i] = static_cast<uint32_t>(j);
    }

    // The walk from i looks at j = i + 1 first: a module stops it; an ignored symbol continues
    // it as the walk from j would; a `[` continues it as the walk from its `]` would; a `]`
    // ends it (the branch i is in closes).
    out.right.resize(n);
    uint32_t* right = out.right.data();
    for (size_t i = n; i-- > 0;) {
        size_t j = i + 1;
        if (j >= n) {
            right[i] = kNoContext;
            continue;
        }
        uint32_t c = sym[j];
        if (c == kSymPush)
            right[i] = match[j] >= n ? kNoContext : right[match[j]];
        else if (c == kSymPop)
            right[i] = kNoContext;
        else if (ignored(c))
            right[i] = right[j];
        else
            right[i] = static_cast<uint32_t>(j);
    }
}

}  // namespace sylva::lsys
