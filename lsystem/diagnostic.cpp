#include "lsystem/diagnostic.h"

#include <fmt/format.h>

#include <algorithm>

#include "lsystem/chars.h"

namespace sylva::lsys {

namespace {

constexpr size_t kLineBefore = 80;     // bytes of a long line kept before the column
constexpr size_t kLineAfter = 80;      // and from the column on
constexpr size_t kMessageBytes = 400;  // a message is cut after this many bytes

bool continuation(std::string_view s, size_t i) {
    return i < s.size() && (static_cast<unsigned char>(s[i]) & 0xc0) == 0x80;
}

// Appends one character of `s` at i for a terminal: a tab as it is, control bytes and bytes
// that start no UTF-8 character as \xHH. Returns the bytes consumed; *width is the columns
// the character takes (a tab counts 1 and is repeated in the caret line).
size_t appendPrintable(std::string& out, std::string_view s, size_t i, size_t* width) {
    auto c = static_cast<unsigned char>(s[i]);
    size_t n = utf8Length(s, i);
    if (n > 1) {
        out.append(s.substr(i, n));
        *width = 1;
        return n;
    }
    if (c == '\t' || (c >= 0x20 && c < 0x7f)) {
        out.push_back(static_cast<char>(c));
        *width = 1;
        return 1;
    }
    out += fmt::format("\\x{:02X}", c);
    *width = 4;
    return 1;
}

std::string printable(std::string_view s, size_t limit) {
    std::string out;
    size_t width = 0;
    for (size_t i = 0; i < s.size();) {
        if (i >= limit) {
            out += "...";
            break;
        }
        i += appendPrintable(out, s, i, &width);
    }
    return out;
}

}  // namespace

void setLineText(Diagnostic& d, std::string_view line) {
    size_t at = d.col > 0 ? d.col - 1 : 0;
    size_t b = at > kLineBefore ? at - kLineBefore : 0;
    size_t e = std::min(line.size(), std::max(at, b) + kLineAfter);
    while (b > 0 && continuation(line, b)) --b;
    while (e < line.size() && continuation(line, e)) ++e;
    if (b > line.size()) b = line.size();
    d.lineText.assign(line.substr(b, e - b));
    d.lineTextCol = static_cast<uint32_t>(b + 1);
    d.lineTextMore = e < line.size();
}

std::string formatDiagnostic(const Diagnostic& d) {
    std::string out;
    if (!d.file.empty()) {
        out += printable(d.file, kMessageBytes);
        if (d.line > 0) out += fmt::format(":{}:{}", d.line, d.col);
        out += ": ";
    }
    out += "error: ";
    out += printable(d.message, kMessageBytes);
    out += '\n';
    if (d.line > 0 && !d.lineText.empty()) {
        // Clip again here: a Diagnostic made elsewhere may hold a whole long line.
        Diagnostic shown = d;
        if (d.lineText.size() > kLineBefore + kLineAfter + 8 || d.col < d.lineTextCol) {
            shown.col = d.col >= d.lineTextCol ? d.col - d.lineTextCol + 1 : 1;
            setLineText(shown, d.lineText);
            shown.lineTextCol += d.lineTextCol - 1;
            shown.lineTextMore = shown.lineTextMore || d.lineTextMore;
            shown.col = d.col;
        }
        std::string_view line = shown.lineText;
        size_t caret = d.col >= shown.lineTextCol ? d.col - shown.lineTextCol : 0;
        std::string text = "  ", pad = "  ";
        if (shown.lineTextCol > 1) {
            text += "...";
            pad += "   ";
        }
        size_t width = 0;
        for (size_t i = 0; i < line.size();) {
            bool before = i < caret;
            bool tab = line[i] == '\t';
            i += appendPrintable(text, line, i, &width);
            // Keep tabs so the caret lines up under the column in a terminal.
            if (before) pad.append(tab ? std::string(1, '\t') : std::string(width, ' '));
        }
        if (shown.lineTextMore) text += "...";
        out += text;
        out += '\n';
        out += pad;
        out += "^\n";
    }
    return out;
}

}  // namespace sylva::lsys
