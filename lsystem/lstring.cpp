#include "lsystem/lstring.h"

#include <algorithm>
#include <cstring>

namespace sylva::lsys {

bool sameModules(const LString& a, const LString& b) {
    if (a.sym.size() != b.sym.size() || a.params.size() != b.params.size()) return false;
    if (!std::equal(a.sym.begin(), a.sym.end(), b.sym.begin())) return false;
    if (!std::equal(a.paramStart.begin(), a.paramStart.end(), b.paramStart.begin())) return false;
    // Bitwise, so that NaN == NaN and -0 != +0: "the same bytes".
    return a.params.empty() ||
           std::memcmp(a.params.data(), b.params.data(), a.params.size() * sizeof(double)) == 0;
}

}  // namespace sylva::lsys
