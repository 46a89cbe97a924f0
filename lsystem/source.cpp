#include "lsystem/source.h"

#include <fcntl.h>
#include <fmt/format.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <map>
#include <set>
#include <sstream>

#include "lsystem/chars.h"
#include "lsystem/limits.h"

namespace sylva::lsys {

void DiagnosticSink::error(SourceLoc loc, std::string message) {
    Diagnostic d;
    d.message = std::move(message);
    if (files_ != nullptr && loc.file < files_->size()) {
        const SourceFile& f = (*files_)[loc.file];
        d.file = f.path;
        d.line = loc.line;
        d.col = loc.col;
        if (loc.line >= 1 && loc.line <= f.lines.size()) setLineText(d, f.lines[loc.line - 1]);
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

/// Text with the origin of each character.
/// Text being expanded, with where its characters came from: a location per character (a
/// line of a file), or one location for all (a macro body takes the macro name's location).
struct LocView {
    std::string_view text;
    const SourceLoc* locs = nullptr;  // per character; null: every character is at `uniform`
    SourceLoc uniform{};
    SourceLoc at(size_t i) const { return locs != nullptr ? locs[i] : uniform; }
};

struct LocText {
    std::string text;
    std::vector<SourceLoc> locs;
    void push(char c, SourceLoc l) {
        text.push_back(c);
        locs.push_back(l);
    }
    void append(const LocView& o, size_t b, size_t e) {
        text.append(o.text.substr(b, e - b));
        if (o.locs != nullptr)
            locs.insert(locs.end(), o.locs + b, o.locs + e);
        else
            locs.insert(locs.end(), e - b, o.uniform);
    }
};

struct Macro {
    bool functionLike = false;
    std::vector<std::string> params;
    std::string body;
    SourceLoc loc;
};

// Physical lines: a line ends at "\n", "\r\n" or a lone "\r" (old Mac files), the same rule
// logicalLines() counts lines by.
std::vector<std::string> splitLines(std::string_view text) {
    std::vector<std::string> lines;
    size_t b = 0;
    while (b <= text.size()) {
        size_t e = text.find_first_of("\r\n", b);
        if (e == std::string_view::npos) e = text.size();
        lines.emplace_back(text.substr(b, e - b));
        if (e == text.size()) break;
        b = e + 1;
        if (text[e] == '\r' && b < text.size() && text[b] == '\n') ++b;
    }
    return lines;
}

const char* fileKind(mode_t mode) {
    if (S_ISDIR(mode)) return "a directory";
    if (S_ISCHR(mode)) return "a character device";
    if (S_ISBLK(mode)) return "a block device";
    if (S_ISFIFO(mode)) return "a FIFO (named pipe)";
    if (S_ISSOCK(mode)) return "a socket";
    return "not a regular file";
}

/// Reads a grammar file: a regular file of at most kMaxSourceFileBytes, opened without
/// blocking (a FIFO is refused, not waited on) and read to its end; the error says why not.
bool readSourceFile(const std::filesystem::path& path, std::string& text, std::string& error) {
    int fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC | O_NOCTTY);
    if (fd < 0) {
        error = errno == ENOENT ? "no such file" : std::strerror(errno);
        return false;
    }
    struct stat st {};
    bool ok = ::fstat(fd, &st) == 0;
    if (!ok) {
        error = std::strerror(errno);
    } else if (!S_ISREG(st.st_mode)) {
        error = fmt::format("it is {}, not a regular file", fileKind(st.st_mode));
        ok = false;
    } else if (static_cast<uint64_t>(st.st_size) > kMaxSourceFileBytes) {
        error = fmt::format("it is larger than the limit of {} MiB for one grammar file",
                            kMaxSourceFileBytes >> 20);
        ok = false;
    }
    // Back to blocking reads, and read to the end (files in /proc report size 0), stopping
    // one byte past the limit.
    if (ok) ::fcntl(fd, F_SETFL, ::fcntl(fd, F_GETFL) & ~O_NONBLOCK);
    text.clear();
    char buf[1 << 16];
    while (ok) {
        ssize_t n = ::read(fd, buf, sizeof buf);
        if (n < 0 && errno == EINTR) continue;
        if (n < 0) {
            error = fmt::format("cannot read it: {}", std::strerror(errno));
            ok = false;
            break;
        }
        if (n == 0) break;
        text.append(buf, static_cast<size_t>(n));
        if (text.size() > kMaxSourceFileBytes) {
            error = fmt::format("it is larger than the limit of {} MiB for one grammar file",
                                kMaxSourceFileBytes >> 20);
            ok = false;
        }
    }
    ::close(fd);
    if (ok) {
        size_t nul = text.find('\0');
        if (nul != std::string::npos) {
            error = fmt::format("it is not a text file (a NUL byte at offset {})", nul);
            ok = false;
        }
    }
    if (!ok) text.clear();
    return ok;
}

// True when `path` (made absolute and canonical, symbolic links resolved) lies in `folder`.
bool isInside(const std::filesystem::path& path, const std::filesystem::path& folder) {
    auto p = path.begin(), f = folder.begin();
    for (; f != folder.end(); ++f, ++p) {
        if (f->empty()) continue;  // a trailing separator
        if (p == path.end() || *p != *f) return false;
    }
    return true;
}

class Preprocessor {
  public:
    Preprocessor(Source& out, DiagnosticSink& sink, bool includesAnywhere)
        : out_(out), sink_(sink), includesAnywhere_(includesAnywhere) {}

    /// True when a limit stopped the preprocessing: what was read is incomplete.
    bool stopped() const { return stopped_; }

    /// The folder includes must stay in (set before the first file is read).
    void setFolder(const std::filesystem::path& folder) {
        std::error_code ec;
        folder_ = std::filesystem::weakly_canonical(std::filesystem::absolute(folder, ec), ec);
        if (ec) folder_ = folder;
    }

    void runFile(const std::filesystem::path& path, const std::string& shownName,
                 SourceLoc includedFrom) {
        if (stopped_) return;
        bool top = includedFrom.line == 0;
        auto fail = [&](const std::string& why) {
            if (top)
                sink_.errorInFile(shownName, fmt::format("cannot open grammar file: {}", why));
            else
                sink_.error(includedFrom,
                            fmt::format("cannot open include file '{}': {}", shownName, why));
        };
        std::error_code ec;
        std::filesystem::path canon =
            std::filesystem::weakly_canonical(std::filesystem::absolute(path, ec), ec);
        if (ec) canon = path;
        if (!top && !includesAnywhere_ && !isInside(canon, folder_)) {
            fail(
                fmt::format("it is outside the grammar's folder {} (includes stay in it unless "
                            "allowed: sylva expand --includes-anywhere)",
                            folder_.string()));
            return;
        }
        if (!top && ++includes_ > kMaxIncludes) {
            sink_.error(includedFrom, fmt::format("more than {} #include directives followed "
                                                  "(the include limit)",
                                                  kMaxIncludes));
            stopped_ = true;
            return;
        }
        std::string text, why;
        if (!readSourceFile(path, text, why)) {
            fail(why);
            return;
        }
        read_ += text.size();
        if (read_ > kMaxPreprocessedBytes) {
            std::string msg = fmt::format(
                "the grammar and its includes are larger than the limit of {} MiB of text",
                kMaxPreprocessedBytes >> 20);
            if (top)
                sink_.errorInFile(shownName, msg);
            else
                sink_.error(includedFrom, msg);
            stopped_ = true;
            return;
        }
        runText(text, shownName, canon, includedFrom);
    }

    void runText(std::string_view text, const std::string& shownName,
                 const std::filesystem::path& canonPath, SourceLoc includedFrom) {
        if (stopped_) return;
        // A UTF-8 byte-order mark is no part of the grammar.
        if (text.substr(0, 3) == "\xEF\xBB\xBF") text.remove_prefix(3);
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
        // Lines of a file outside the grammar's folder (only read when allowed) are never
        // echoed in an error: an error report must not show what such a file holds.
        bool echo = includedFrom.line == 0 || isInside(canonPath, folder_);
        out_.files.push_back({shownName, echo ? splitLines(text) : std::vector<std::string>{}});
        std::vector<LocText> lines = logicalLines(text, fileIndex);
        size_t conditionalDepth = conditionals_.size();
        for (LocText& line : lines) {
            if (stopped_) break;
            processLine(line);
        }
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
            if (c == '\r') c = '\n';  // a lone CR ends a line, as splitLines() counts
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
        std::vector<const Macro*> disabled;
        expand(LocView{line.text, line.locs.data()}, 0, line.text.size(), disabled, expanded, 0);
        if (stopped_) return;
        if (out_.text.size() + expanded.text.size() > kMaxPreprocessedBytes) {
            textLimit(line.locs.empty() ? SourceLoc{} : line.locs[0]);
            return;
        }
        out_.text += expanded.text;
        out_.locs.insert(out_.locs.end(), expanded.locs.begin(), expanded.locs.end());
    }

    static bool isDirectiveName(const std::string& n) {
        static const char* names[] = {"define", "undef", "include", "ifdef", "ifndef", "if",
                                      "elif",   "else",  "endif",   "error", "pragma", "line"};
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
            if (file.empty()) {
                sink_.error(loc, "#include names no file");
                return;
            }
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
    void expand(const LocView& in, size_t b, size_t e, std::vector<const Macro*>& disabled,
                LocText& out, int depth) {
        if (depth > 200) {
            sink_.error(in.text.empty() ? SourceLoc{} : in.at(b), "macro expansion too deep");
            return;
        }
        std::string_view t = in.text;
        size_t i = b;
        while (i < e && !stopped_) {
            // Every expansion, intermediate ones included, counts against the text limit, so
            // that a macro doubling itself 30 times stops at the limit instead of at 2 GB.
            if (out_.text.size() + out.text.size() > kMaxPreprocessedBytes ||
                expanded_ > 2 * kMaxPreprocessedBytes) {
                textLimit(in.at(i));
                return;
            }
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
                out.push(c, in.at(i));
                ++i;
                continue;
            }
            size_t j = i;
            while (j < e && isIdentChar(t[j])) ++j;
            std::string_view name = t.substr(i, j - i);
            auto it = macros_.find(name);
            if (it == macros_.end() ||
                std::find(disabled.begin(), disabled.end(), &it->second) != disabled.end()) {
                out.append(in, i, j);
                i = j;
                continue;
            }
            const Macro& m = it->second;
            SourceLoc at = in.at(i);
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
                                                m.params.size(), m.params.size() == 1 ? "" : "s",
                                                args.size()));
                    i = m2 + 1;
                    continue;
                }
                next = m2 + 1;
            }
            // Substitute parameters in the body (an object-like macro's body is used as it
            // is), then rescan with this macro disabled.
            std::string substituted;
            if (m.functionLike) {
                const std::string& bt = m.body;
                size_t p = 0;
                while (p < bt.size()) {
                    if (isIdentStart(bt[p]) && (p == 0 || !isIdentChar(bt[p - 1]))) {
                        size_t q = p;
                        while (q < bt.size() && isIdentChar(bt[q])) ++q;
                        std::string_view word = std::string_view(bt).substr(p, q - p);
                        auto pit = std::find(m.params.begin(), m.params.end(), word);
                        if (pit != m.params.end())
                            substituted += args[static_cast<size_t>(pit - m.params.begin())].text;
                        else
                            substituted += word;
                        p = q;
                        continue;
                    }
                    if (isDigit(bt[p])) {
                        size_t q = p + 1;
                        while (q < bt.size() && (isIdentChar(bt[q]) || bt[q] == '.')) ++q;
                        substituted.append(bt, p, q - p);
                        p = q;
                        continue;
                    }
                    substituted += bt[p];
                    ++p;
                    if (substituted.size() > kMaxPreprocessedBytes) break;
                }
            }
            LocView body{m.functionLike ? std::string_view(substituted) : std::string_view(m.body),
                         nullptr, at};
            expanded_ += body.text.size();
            disabled.push_back(&m);
            expand(body, 0, body.text.size(), disabled, out, depth + 1);
            disabled.pop_back();
            i = next;
        }
    }

    void textLimit(SourceLoc at) {
        if (stopped_) return;
        stopped_ = true;
        sink_.error(at, fmt::format("the preprocessed text grows past the limit of {} MiB "
                                    "(macro expansion or includes)",
                                    kMaxPreprocessedBytes >> 20));
    }

    Source& out_;
    DiagnosticSink& sink_;
    bool includesAnywhere_ = false;
    std::filesystem::path folder_;
    bool stopped_ = false;  // a limit was reached: read and expand nothing more
    uint32_t includes_ = 0;
    uint64_t read_ = 0;      // bytes of every file read
    uint64_t expanded_ = 0;  // bytes of every macro body substituted
    std::map<std::string, Macro, std::less<>> macros_;
    std::vector<std::filesystem::path> stack_;
    std::vector<Conditional> conditionals_;
};

}  // namespace

namespace {

// After a limit, the text is incomplete: parsing it would only add errors that are not there.
void dropText(Source& out) {
    out.text.clear();
    out.text.shrink_to_fit();
    out.locs.clear();
    out.locs.shrink_to_fit();
}

}  // namespace

void preprocessFile(const std::filesystem::path& path, Source& out, DiagnosticSink& sink,
                    bool includesAnywhere) {
    Preprocessor pp(out, sink, includesAnywhere);
    std::error_code ec;
    pp.setFolder(std::filesystem::absolute(path, ec).parent_path());
    pp.runFile(path, path.string(), SourceLoc{});
    if (pp.stopped()) dropText(out);
}

void preprocessString(std::string_view text, const std::string& name,
                      const std::filesystem::path& includeDir, Source& out, DiagnosticSink& sink,
                      bool includesAnywhere) {
    Preprocessor pp(out, sink, includesAnywhere);
    std::error_code ec;
    std::filesystem::path dir = includeDir.empty() ? std::filesystem::current_path(ec) : includeDir;
    pp.setFolder(dir);
    if (text.size() > kMaxSourceFileBytes) {
        sink.errorInFile(name, fmt::format("it is larger than the limit of {} MiB for one "
                                           "grammar file",
                                           kMaxSourceFileBytes >> 20));
        return;
    }
    pp.runText(text, name, dir / "<memory>", SourceLoc{});
    if (pp.stopped()) dropText(out);
}

}  // namespace sylva::lsys
