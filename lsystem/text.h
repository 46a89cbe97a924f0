#pragma once
/// Writing derived strings as text (the grammar's own module syntax) and as JSON.

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "lsystem/grammar.h"
#include "lsystem/lstring.h"

namespace sylva::lsys {

/// Shortest decimal form that reads back to the same double (`0.5`, `25.7`, `1e+21`).
std::string formatNumber(double v);

/// Writes modules as text, a range at a time: what appendText() writes for the whole string is
/// what consecutive ranges write together (the check for names that would merge looks past the
/// end of a range), so a long string can be written in bounded pieces.
class TextWriter {
  public:
    /// Prepares the per-symbol checks for `g` (which must outlive the writer).
    explicit TextWriter(const Grammar& g);
    /// Appends modules [begin, end) of `s`.
    void append(std::string& out, const LString& s, size_t begin, size_t end) const;

  private:
    const Grammar& g_;
    size_t longest_ = 3;
    std::vector<uint8_t> mayMerge_;
};

/// Appends modules [begin, end) of `s` as text: `A(1,0.5)B[+(25.7)F(1.5)]`. A multi-character
/// name is followed by a space where the next module could otherwise be misread.
void appendText(std::string& out, const LString& s, size_t begin, size_t end, const Grammar& g);

/// The whole string as text.
std::string toText(const LString& s, const Grammar& g);

/// Appends modules [begin, end) as JSON objects `{"sym":"A","params":[1,0.5]}` separated by
/// commas (no surrounding brackets, no comma before the first). Names are escaped for JSON
/// (quotes, backslashes, control characters).
void appendJson(std::string& out, const LString& s, size_t begin, size_t end, const Grammar& g);

/// The whole string as a JSON array.
std::string toJson(const LString& s, const Grammar& g);

}  // namespace sylva::lsys
