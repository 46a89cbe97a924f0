#include "lsystem/text.h"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>

#include "lsystem/chars.h"
#include "lsystem/symbols.h"

namespace sylva::lsys {

const std::vector<std::string>& atModuleNames() {
    static const std::vector<std::string> names = [] {
        std::vector<std::string> n = {"@M",  "@R",  "@v",  "@O",  "@o",  "@c", "@bo", "@bc",
                                      "@Gs", "@Ge", "@Gc", "@Gt", "@Gr", "@D", "@Di", "@Dd",
                                      "@;",  "@,",  "@PS", "@PC", "@PD", "@!", "@#",  "@Tx",
                                      "@Ts", "@T",  "@Td", "@Tp", "@Tf", "@L", "@H",  "@S"};
        std::stable_sort(n.begin(), n.end(), [](const std::string& a, const std::string& b) {
            return a.size() > b.size();
        });
        return n;
    }();
    return names;
}

namespace {

void appendNumber(std::string& out, double v) {
    char buf[32];
    if (v == 0) v = 0;  // -0 prints as 0: the grammar cannot tell them apart
    auto r = std::to_chars(buf, buf + sizeof buf, v);
    out.append(buf, r.ptr);
}

/// Whether `name` directly followed by the text `next` (the names of the modules after it)
/// would read back as a different, longer module.
bool wouldMerge(const std::string& name, const std::string& next, const Grammar& g) {
    if (next.empty()) return false;
    if (name == "?" && std::string_view("PHLUE").find(next[0]) != std::string_view::npos)
        return true;
    if (name == "~" && isIdentChar(next[0])) return true;  // as the parser reads `~x`
    std::string joined = name + next;
    auto longer = [&](const std::string& c) {
        return c.size() > name.size() && joined.compare(0, c.size(), c) == 0;
    };
    return std::any_of(g.declaredModules.begin(), g.declaredModules.end(), longer) ||
           (name[0] == '@' && std::any_of(atModuleNames().begin(), atModuleNames().end(), longer));
}

}  // namespace

std::string formatNumber(double v) {
    std::string s;
    appendNumber(s, v);
    return s;
}

TextWriter::TextWriter(const Grammar& g) : g_(g) {
    // Which symbols can merge with a following one: only those need the check.
    for (const std::string& d : g.declaredModules) longest_ = std::max(longest_, d.size());
    mayMerge_.assign(g.symbols.size(), 0);
    for (size_t i = 0; i < g.symbols.size(); ++i) {
        const std::string& n = g.symbols[i];
        bool m = n == "?" || n == "~" || n[0] == '@';
        for (const std::string& d : g.declaredModules)
            if (d.size() > n.size() && d.compare(0, n.size(), n) == 0) m = true;
        mayMerge_[i] = m ? 1 : 0;
    }
}

void TextWriter::append(std::string& out, const LString& s, size_t begin, size_t end) const {
    const Grammar& g = g_;
    for (size_t i = begin; i < end; ++i) {
        uint32_t id = s.sym[i];
        const std::string& name = id < g.symbols.size() ? g.symbols[id] : std::string("?");
        if (name.size() == 1)
            out.push_back(name[0]);
        else
            out += name;
        uint32_t pb = s.paramStart[i], pe = s.paramStart[i + 1];
        if (pb != pe) {
            out.push_back('(');
            for (uint32_t k = pb; k < pe; ++k) {
                if (k != pb) out.push_back(',');
                appendNumber(out, s.params[k]);
            }
            out.push_back(')');
        } else if (id < mayMerge_.size() && mayMerge_[id] && i + 1 < s.size()) {
            // Look as far ahead as the longest name could reach (past `end` too: the next
            // range continues the text): with only `Abc` declared, A b c must not be written
            // "Abc".
            std::string ahead;
            for (size_t j = i + 1; j < s.size() && ahead.size() < longest_; ++j) {
                ahead += g.symbols[s.sym[j]];
                if (s.paramStart[j] != s.paramStart[j + 1]) break;  // '(' ends any name
            }
            if (wouldMerge(name, ahead, g)) out.push_back(' ');
        }
    }
}

void appendText(std::string& out, const LString& s, size_t begin, size_t end, const Grammar& g) {
    TextWriter(g).append(out, s, begin, end);
}

std::string toText(const LString& s, const Grammar& g) {
    std::string out;
    out.reserve(s.size() + s.params.size() * 4);
    appendText(out, s, 0, s.size(), g);
    return out;
}

void appendJson(std::string& out, const LString& s, size_t begin, size_t end, const Grammar& g) {
    for (size_t i = begin; i < end; ++i) {
        if (i != begin) out.push_back(',');
        out += "{\"sym\":\"";
        for (char c : g.symbols[s.sym[i]]) {
            if (static_cast<unsigned char>(c) < 0x20) {  // `module:` names may hold any byte
                static const char kHex[] = "0123456789abcdef";
                out += "\\u00";
                out.push_back(kHex[(c >> 4) & 0xf]);
                out.push_back(kHex[c & 0xf]);
                continue;
            }
            if (c == '"' || c == '\\') out.push_back('\\');
            out.push_back(c);
        }
        out += "\",\"params\":[";
        for (uint32_t k = s.paramStart[i]; k < s.paramStart[i + 1]; ++k) {
            if (k != s.paramStart[i]) out.push_back(',');
            appendNumber(out, s.params[k]);
        }
        out += "]}";
    }
}

std::string toJson(const LString& s, const Grammar& g) {
    std::string out = "[";
    appendJson(out, s, 0, s.size(), g);
    out += "]";
    return out;
}

}  // namespace sylva::lsys
