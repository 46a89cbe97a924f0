#include "lsystem/lstring.h"

#include <sys/mman.h>

#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <new>

namespace sylva::lsys {

namespace {
constexpr size_t kHugePage = size_t{2} << 20;
constexpr size_t kHugeThreshold = size_t{8} << 20;
}  // namespace

void* allocateFlat(size_t bytes) {
    if (bytes >= kHugeThreshold) {
        size_t rounded = (bytes + kHugePage - 1) / kHugePage * kHugePage;
        void* p = std::aligned_alloc(kHugePage, rounded);
        if (p == nullptr) throw std::bad_alloc();
#ifdef MADV_HUGEPAGE
        madvise(p, rounded, MADV_HUGEPAGE);  // advice only: failure is harmless
#endif
        return p;
    }
    void* p = std::malloc(bytes == 0 ? 1 : bytes);
    if (p == nullptr) throw std::bad_alloc();
    return p;
}

void freeFlat(void* p, size_t /*bytes*/) noexcept { std::free(p); }

bool sameModules(const LString& a, const LString& b) {
    if (a.sym.size() != b.sym.size() || a.params.size() != b.params.size()) return false;
    if (!std::equal(a.sym.begin(), a.sym.end(), b.sym.begin())) return false;
    if (!std::equal(a.paramStart.begin(), a.paramStart.end(), b.paramStart.begin())) return false;
    // Bitwise, so that NaN == NaN and -0 != +0: "the same bytes".
    return a.params.empty() ||
           std::memcmp(a.params.data(), b.params.data(), a.params.size() * sizeof(double)) == 0;
}

}  // namespace sylva::lsys
