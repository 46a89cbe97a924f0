#pragma once
/// Internal: the character classes of the grammar language, one definition for the
/// preprocessor, the parser, the expression compiler and the text writer. ASCII only and the
/// same in every locale (std::isalpha would accept other bytes under some locales).

#include <cstddef>
#include <string_view>

namespace sylva::lsys {

/// A decimal digit.
inline bool isDigit(char c) { return c >= '0' && c <= '9'; }
/// An ASCII letter.
inline bool isLetter(char c) { return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z'); }
/// First character of a name (macros, variables, functions, formal parameters): a letter or _.
inline bool isIdentStart(char c) { return isLetter(c) || c == '_'; }
/// Later characters of a name: a letter, a digit or _.
inline bool isIdentChar(char c) { return isIdentStart(c) || isDigit(c); }

/// Bytes in the UTF-8 character starting at text[i]: 2 to 4 for a well-formed multi-byte
/// sequence, else 1 (an ASCII character or a byte that starts no character).
inline size_t utf8Length(std::string_view text, size_t i) {
    auto byte = [&](size_t k) { return static_cast<unsigned char>(text[k]); };
    unsigned char c = byte(i);
    size_t n = c >= 0xf0 && c <= 0xf4 ? 4 : c >= 0xe0 ? 3 : c >= 0xc2 && c < 0xe0 ? 2 : 1;
    if (c < 0x80 || n == 1 || i + n > text.size()) return 1;
    for (size_t k = 1; k < n; ++k)
        if ((byte(i + k) & 0xc0) != 0x80) return 1;
    return n;
}

/// The character at text[i] (all its bytes when it is a UTF-8 character), for messages.
inline std::string_view characterAt(std::string_view text, size_t i) {
    return text.substr(i, utf8Length(text, i));
}

}  // namespace sylva::lsys
