#include "lsystem/source.h"

#include <fmt/format.h>

#include <algorithm>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

namespace sylva::lsys {

void DiagnosticSink::error(SourceLoc loc, std::string message) {
    Diagnostic d;
    d.message = std::move(message);
    if (files_ != nullptr && loc.file < files_->size()) {
        const SourceFile& f = (*files_)[loc.file];
        d.file = f.path;
        d.line = loc.line;
        d.col = loc.col;
        if (loc.line >= 1 && loc.line <= f.lines.size()) d.lineText = f.lines[loc.line - 1];
    }
    diagnostics_.push_back(std::move(d));
}

void DiagnosticSink::errorInFile(const std::string& file, std::string message) {
    Diagnostic d;
    d.file = file;
    d.message = std::move(message);
    diagnostics_.push_back(std::move(d));
}

size_t editDistance(std::string_view a, std::string_view b) {
    std::vector<size_t> row(b.size() + 1);
    for (size_t j = 0; j <= b.size(); ++j) row[j] = j;
    for (size_t i = 1; i <= a.size(); ++i) {
        size_t diag = row[0];
        row[0] = i;
        for (size_t j = 1; j <= b.size(); ++j) {
            size_t up = row[j];
            size_t cost = (a[i - 1] == b[j - 1]) ? 0 : 1;
            row[j] = std::min({row[j] + 1, row[j - 1] + 1, diag + cost});
            diag = up;
        }
    }
    return row[b.size()];
}

namespace {

bool isIdentStart(char c) {
    return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || c == '_';
}
bool isIdentChar(char c) { return isIdentStart(c) || (c >= '0' && c <= '9'); }
bool isDigit(char c) { return c >= '0' && c <= '9'; }

/// Text with the origin of each character.
struct LocText {
    std::string text;
    std::vector<SourceLoc> locs;
    void push(char c, SourceLoc l) {
        text.push_back(c);
        locs.push_back(l);
    }
    void append(const LocText& o, size_t b, size_t e) {
        text.append(o.text, b, e - b);
        locs.insert(locs.end(), o.locs.begin() + static_cast<ptrdiff_t>(b),
                    o.locs.begin() + static_cast<ptrdiff_t>(e));
    }
};

struct Macro {
    bool functionLike = false;
    std::vector<std::string> params;
    std::string body;
    SourceLoc loc;
};

std::vector<std::string> splitLines(std::string_view text) {
    std::vector<std::string> lines;
    size_t b = 0;
    while (b <= text.size()) {
        size_t e = text.find('\n', b);
        if (e == std::string_view::npos) e = text.size();
        std::string line(text.substr(b, e - b));
        if (!line.empty() && line.back() == '\r') line.pop_back();
        lines.push_back(std::move(line));
        if (e == text.size()) break;
        b = e + 1;
    }
    return lines;
}

class Preprocessor {
public:
    Preprocessor(Source& out, DiagnosticSink& sink) : out_(out), sink_(sink) {}

    void runFile(const std::filesystem::path& path, const std::string& shownName,
                 SourceLoc includedFrom) {
        std::error_code ec;
        std::filesystem::path canon = std::filesystem::weakly_canonical(path, ec);
        if (ec) canon = path;
        std::ifstream in(path, std::ios::binary);
        if (!in) {
            if (includedFrom.line == 0)
                sink_.errorInFile(shownName, "cannot open grammar file");
            else
                sink_.error(includedFrom, fmt::format("cannot open include file '{}'", shownName));
            return;
        }
        std::ostringstream ss;
        ss << in.rdbuf();
        runText(ss.str(), shownName, canon, includedFrom);
    }

    void runText(std::string_view text, const std::string& shownName,
                 const std::filesystem::path& canonPath, SourceLoc includedFrom) {
        if (std::find(stack_.begin(), stack_.end(), canonPath) != stack_.end()) {
            std::string chain;
            for (const auto& p : stack_) chain += p.filename().string() + " -> ";
            chain += canonPath.filename().string();
            sink_.error(includedFrom, fmt::format("include cycle: {}", chain));
            return;
        }
        if (stack_.size() > 64) {
            sink_.error(includedFrom, "includes nested too deeply");
            return;
        }
        stack_.push_back(canonPath);
        auto fileIndex = static_cast<uint32_t>(out_.files.size());
        out_.files.push_back({shownName, splitLines(text)});
        std::vector<LocText> lines = logicalLines(text, fileIndex);
        size_t conditionalDepth = conditionals_.size();
        for (LocText& line : lines) processLine(line);
        if (conditionals_.size() > conditionalDepth) {
            sink_.error(conditionals_.back().loc, "#if without #endif");
            conditionals_.resize(conditionalDepth);
        }
        stack_.pop_back();
    }

private:
    struct Conditional {
        bool active;        // lines in this branch are kept
        bool parentActive;  // the enclosing region is kept
        bool taken;         // some branch was taken
        SourceLoc loc;
    };

    bool active() const { return conditionals_.empty() || conditionals_.back().active; }

    // Splices backslash-newlines and replaces comments by a space, keeping the origin of
    // every character. `//` starts a comment only when followed by whitespace or the end of
    // the line: otherwise it is two roll modules (`F//F`), as in cpfg.
    std::vector<LocText> logicalLines(std::string_view text, uint32_t file) {
        std::vector<LocText> lines;
        LocText cur;
        uint32_t line = 1, col = 1;
        bool inBlockComment = false;
        SourceLoc commentStart{};
        bool inString = false;
        size_t i = 0;
        auto lineIsDirective = [&]() {
            for (char c : cur.text) {
                if (c == ' ' || c == '\t') continue;
                return c == '#';
            }
            return false;
        };
        while (i < text.size()) {
            char c = text[i];
            SourceLoc here{file, line, col};
            // Line splice: one or more backslashes before the newline (a directive drops them
            // all: vlab models end #define lines with "\\").
            if (c == '\\' && !inString) {
                size_t j = i;
                while (j < text.size() && text[j] == '\\') ++j;
                size_t k = j;
                if (k < text.size() && text[k] == '\r') ++k;
                if (k < text.size() && text[k] == '\n') {
                    size_t keep = (j - i) - 1;
                    if (lineIsDirective() || inBlockComment) keep = 0;
                    for (size_t m = 0; m < keep && !inBlockComment; ++m)
                        cur.push('\\', {file, line, col + static_cast<uint32_t>(m)});
                    i = k + 1;
                    ++line;
                    col = 1;
                    continue;
                }
            }
            if (c == '\r' && i + 1 < text.size() && text[i + 1] == '\n') {
                ++i;
                continue;
            }
            if (inBlockComment) {
                if (c == '*' && i + 1 < text.size() && text[i + 1] == '/') {
                    inBlockComment = false;
                    i += 2;
                    col += 2;
                    continue;
                }
                if (c == '\n') {
                    ++line;
                    col = 1;
                } else {
                    ++col;
                }
                ++i;
                continue;
            }
            if (c == '\n') {
                cur.push('\n', here);
                lines.push_back(std::move(cur));
                cur = LocText{};
                inString = false;
                ++i;
                ++line;
                col = 1;
                continue;
            }
            if (inString) {
                cur.push(c, here);
                if (c == '"') inString = false;
                ++i;
                ++col;
                continue;
            }
            if (c == '"') {
                inString = true;
                cur.push(c, here);
                ++i;
                ++col;
                continue;
            }
            if (c == '/' && i + 1 < text.size() && text[i + 1] == '*') {
                inBlockComment = true;
                commentStart = here;
                cur.push(' ', here);
                i += 2;
                col += 2;
                continue;
            }
            if (c == '/' && i + 1 < text.size() && text[i + 1] == '/') {
                char n = i + 2 < text.size() ? text[i + 2] : '\n';
                if (n == ' ' || n == '\t' || n == '\n' || n == '\r') {
                    while (i < text.size() && text[i] != '\n') {
                        ++i;
                        ++col;
                    }
                    continue;
                }
            }
            cur.push(c, here);
            ++i;
            ++col;
        }
        if (inBlockComment) sink_.error(commentStart, "unterminated comment");
        if (!cur.text.empty()) {
            cur.push('\n', {file, line, col});
            lines.push_back(std::move(cur));
        }
        return lines;
    }

    static size_t skipSpace(const std::string& s, size_t i) {
        while (i < s.size() && (s[i] == ' ' || s[i] == '\t')) ++i;
        return i;
    }

    static std::string trimmed(std::string_view s) {
        size_t b = 0, e = s.size();
        while (b < e && (s[b] == ' ' || s[b] == '\t' || s[b] == '\n')) ++b;
        while (e > b && (s[e - 1] == ' ' || s[e - 1] == '\t' || s[e - 1] == '\n')) --e;
        return std::string(s.substr(b, e - b));
    }

    void processLine(LocText& line) {
        size_t i = skipSpace(line.text, 0);
        if (i < line.text.size() && line.text[i] == '#') {
            size_t j = skipSpace(line.text, i + 1);
            size_t k = j;
            while (k < line.text.size() && isIdentChar(line.text[k])) ++k;
            std::string name = line.text.substr(j, k - j);
            // A line starting with `#(` or `#` and a module is not a directive.
            if (!name.empty() && isDirectiveName(name)) {
                directive(name, line, k, line.locs[i]);
                return;
            }
        }
        if (!active()) return;
        LocText expanded;
        std::set<std::string> disabled;
        expand(line, 0, line.text.size(), disabled, expanded, 0);
        out_.text += expanded.text;
        out_.locs.insert(out_.locs.end(), expanded.locs.begin(), expanded.locs.end());
    }

    static bool isDirectiveName(const std::string& n) {
        static const char* names[] = {"define", "undef",  "include", "ifdef", "ifndef", "if",
                                      "elif",   "else",   "endif",   "error", "pragma", "line"};
        return std::any_of(std::begin(names), std::end(names),
                           [&](const char* s) { return n == s; });
    }

    void directive(const std::string& name, const LocText& line, size_t pos, SourceLoc loc) {
        const std::string& t = line.text;
        if (name == "ifdef" || name == "ifndef") {
            size_t b = skipSpace(t, pos), e = b;
            while (e < t.size() && isIdentChar(t[e])) ++e;
            if (b == e) {
                if (active()) sink_.error(loc, fmt::format("#{} needs a macro name", name));
            }
            bool defined = macros_.count(t.substr(b, e - b)) != 0;
            bool cond = (name == "ifdef") ? defined : !defined;
            bool parent = active();
            conditionals_.push_back({parent && cond, parent, cond, loc});
            return;
        }
        if (name == "if" || name == "elif") {
            if (name == "if") conditionals_.push_back({false, active(), true, loc});
            if (active() || (!conditionals_.empty() && conditionals_.back().parentActive))
                sink_.error(loc, fmt::format("#{} is not supported: use #ifdef or #ifndef", name));
            return;
        }
        if (name == "else") {
            if (conditionals_.empty()) {
                sink_.error(loc, "#else without #ifdef");
                return;
            }
            Conditional& c = conditionals_.back();
            c.active = c.parentActive && !c.taken;
            c.taken = true;
            return;
        }
        if (name == "endif") {
            if (conditionals_.empty()) {
                sink_.error(loc, "#endif without #ifdef");
                return;
            }
            conditionals_.pop_back();
            return;
        }
        if (!active()) return;
        if (name == "define") {
            defineMacro(line, pos, loc);
        } else if (name == "undef") {
            size_t b = skipSpace(t, pos), e = b;
            while (e < t.size() && isIdentChar(t[e])) ++e;
            macros_.erase(t.substr(b, e - b));
        } else if (name == "include") {
            size_t b = skipSpace(t, pos);
            char close = 0;
            if (b < t.size() && t[b] == '"') close = '"';
            if (b < t.size() && t[b] == '<') close = '>';
            size_t e = close ? t.find(close, b + 1) : std::string::npos;
            if (!close || e == std::string::npos) {
                sink_.error(loc, "#include expects \"file\"");
                return;
            }
            std::string file = t.substr(b + 1, e - b - 1);
            std::filesystem::path base = stack_.back().parent_path();
            std::filesystem::path target = std::filesystem::path(file).is_absolute()
                                               ? std::filesystem::path(file)
                                               : base / file;
            runFile(target, file, loc);
        } else if (name == "error") {
            sink_.error(loc, fmt::format("#error{}", t.substr(pos, t.size() - pos - 1)));
        }
        // #pragma and #line are accepted and ignored.
    }

    void defineMacro(const LocText& line, size_t pos, SourceLoc loc) {
        const std::string& t = line.text;
        size_t b = skipSpace(t, pos), e = b;
        while (e < t.size() && isIdentChar(t[e])) ++e;
        if (b == e || !isIdentStart(t[b])) {
            sink_.error(b < line.locs.size() ? line.locs[b] : loc, "#define needs a macro name");
            return;
        }
        Macro m;
        m.loc = line.locs[b];
        std::string name = t.substr(b, e - b);
        size_t i = e;
        if (i < t.size() && t[i] == '(') {
            m.functionLike = true;
            size_t close = t.find(')', i);
            if (close == std::string::npos) {
                sink_.error(line.locs[i], "unmatched '(' in macro parameters");
                return;
            }
            std::string list = t.substr(i + 1, close - i - 1);
            std::stringstream ss(list);
            std::string p;
            while (std::getline(ss, p, ',')) {
                p = trimmed(p);
                if (p.empty() && list.find_first_not_of(" \t") == std::string::npos) break;
                if (p.empty() || !isIdentStart(p[0]) ||
                    !std::all_of(p.begin(), p.end(), isIdentChar)) {
                    sink_.error(line.locs[i], fmt::format("bad macro parameter '{}'", p));
                    return;
                }
                m.params.push_back(p);
            }
            i = close + 1;
        }
        m.body = trimmed(t.substr(i));
        macros_[name] = std::move(m);
    }

    // Expands macros in text[b, e) of `in`, appending to `out`. Function-like macro arguments
    // are expanded before substitution and the result is rescanned with the macro disabled,
    // as the C preprocessor does; expanded characters take the location of the macro name.
    void expand(const LocText& in, size_t b, size_t e, std::set<std::string>& disabled,
                LocText& out, int depth) {
        if (depth > 200) {
            sink_.error(in.locs.empty() ? SourceLoc{} : in.locs[b], "macro expansion too deep");
            return;
        }
        const std::string& t = in.text;
        size_t i = b;
        while (i < e) {
            char c = t[i];
            if (c == '"') {
                size_t j = i + 1;
                while (j < e && t[j] != '"') ++j;
                j = std::min(e, j + 1);
                out.append(in, i, j);
                i = j;
                continue;
            }
            if (isDigit(c) || (c == '.' && i + 1 < e && isDigit(t[i + 1]))) {
                // A preprocessing number: digits, letters, dots and exponent signs.
                size_t j = i + 1;
                while (j < e) {
                    char d = t[j];
                    if (isIdentChar(d) || d == '.') {
                        ++j;
                    } else if ((d == '+' || d == '-') && (t[j - 1] == 'e' || t[j - 1] == 'E')) {
                        ++j;
                    } else {
                        break;
                    }
                }
                out.append(in, i, j);
                i = j;
                continue;
            }
            if (!isIdentStart(c)) {
                out.push(c, in.locs[i]);
                ++i;
                continue;
            }
            size_t j = i;
            while (j < e && isIdentChar(t[j])) ++j;
            std::string name = t.substr(i, j - i);
            auto it = macros_.find(name);
            if (it == macros_.end() || disabled.count(name)) {
                out.append(in, i, j);
                i = j;
                continue;
            }
            const Macro& m = it->second;
            SourceLoc at = in.locs[i];
            std::vector<LocText> args;
            size_t next = j;
            if (m.functionLike) {
                size_t k = j;
                while (k < e && (t[k] == ' ' || t[k] == '\t')) ++k;
                if (k >= e || t[k] != '(') {
                    out.append(in, i, j);  // the name alone is not an invocation
                    i = j;
                    continue;
                }
                int level = 0;
                size_t argStart = k + 1;
                size_t m2 = k;
                bool closed = false;
                for (; m2 < e; ++m2) {
                    char d = t[m2];
                    if (d == '(') {
                        ++level;
                    } else if (d == ')') {
                        --level;
                        if (level == 0) {
                            closed = true;
                            break;
                        }
                    } else if (d == ',' && level == 1) {
                        LocText a;
                        expand(in, argStart, m2, disabled, a, depth + 1);
                        args.push_back(std::move(a));
                        argStart = m2 + 1;
                    }
                }
                if (!closed) {
                    sink_.error(at, fmt::format("unmatched '(' in call of macro '{}'", name));
                    out.append(in, i, j);
                    i = j;
                    continue;
                }
                LocText a;
                expand(in, argStart, m2, disabled, a, depth + 1);
                if (!(m.params.empty() && trimmed(a.text).empty())) args.push_back(std::move(a));
                if (args.size() != m.params.size()) {
                    sink_.error(at, fmt::format("macro '{}' takes {} argument{}, given {}", name,
                                                m.params.size(),
                                                m.params.size() == 1 ? "" : "s", args.size()));
                    i = m2 + 1;
                    continue;
                }
                next = m2 + 1;
            }
            // Substitute parameters in the body, then rescan with this macro disabled.
            LocText body;
            const std::string& bt = m.body;
            size_t p = 0;
            while (p < bt.size()) {
                if (isIdentStart(bt[p]) && (p == 0 || !isIdentChar(bt[p - 1]))) {
                    size_t q = p;
                    while (q < bt.size() && isIdentChar(bt[q])) ++q;
                    std::string word = bt.substr(p, q - p);
                    auto pit = std::find(m.params.begin(), m.params.end(), word);
                    if (pit != m.params.end()) {
                        const LocText& a = args[static_cast<size_t>(pit - m.params.begin())];
                        body.text += a.text;
                        body.locs.insert(body.locs.end(), a.text.size(), at);
                    } else {
                        body.text += word;
                        body.locs.insert(body.locs.end(), word.size(), at);
                    }
                    p = q;
                    continue;
                }
                if (isDigit(bt[p])) {
                    size_t q = p + 1;
                    while (q < bt.size() && (isIdentChar(bt[q]) || bt[q] == '.')) ++q;
                    body.text.append(bt, p, q - p);
                    body.locs.insert(body.locs.end(), q - p, at);
                    p = q;
                    continue;
                }
                body.push(bt[p], at);
                ++p;
            }
            disabled.insert(name);
            expand(body, 0, body.text.size(), disabled, out, depth + 1);
            disabled.erase(name);
            i = next;
        }
    }

    Source& out_;
    DiagnosticSink& sink_;
    std::map<std::string, Macro> macros_;
    std::vector<std::filesystem::path> stack_;
    std::vector<Conditional> conditionals_;
};

}  // namespace

void preprocessFile(const std::filesystem::path& path, Source& out, DiagnosticSink& sink) {
    Preprocessor pp(out, sink);
    pp.runFile(path, path.string(), SourceLoc{});
}

void preprocessString(std::string_view text, const std::string& name,
                      const std::filesystem::path& includeDir, Source& out,
                      DiagnosticSink& sink) {
    Preprocessor pp(out, sink);
    std::filesystem::path dir = includeDir.empty() ? std::filesystem::current_path() : includeDir;
    pp.runText(text, name, dir / "<memory>", SourceLoc{});
}

}  // namespace sylva::lsys
