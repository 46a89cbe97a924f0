#pragma once
/// Writing derived strings as text (the grammar's own module syntax) and as JSON.

#include <cstddef>
#include <string>

#include "lsystem/grammar.h"
#include "lsystem/lstring.h"

namespace sylva::lsys {

/// Shortest decimal form that reads back to the same double (`0.5`, `25.7`, `1e+21`).
std::string formatNumber(double v);

/// Appends modules [begin, end) of `s` as text: `A(1,0.5)B[+(25.7)F(1.5)]`. A multi-character
/// name is followed by a space where the next module could otherwise be misread.
void appendText(std::string& out, const LString& s, size_t begin, size_t end, const Grammar& g);

/// The whole string as text.
std::string toText(const LString& s, const Grammar& g);

/// Appends modules [begin, end) as JSON objects `{"sym":"A","params":[1,0.5]}` separated by
/// commas (no surrounding brackets).
void appendJson(std::string& out, const LString& s, size_t begin, size_t end, const Grammar& g);

/// The whole string as a JSON array.
std::string toJson(const LString& s, const Grammar& g);

}  // namespace sylva::lsys
