#pragma once
/// LString: a derived string of modules stored as flat arrays (a module is an index, not an object).

#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <vector>

namespace sylva::lsys {

/// Allocates `bytes` for a flat array; large blocks are aligned to 2 MiB and marked for
/// transparent huge pages, so that filling a fresh 200 MB string costs a few hundred page
/// faults instead of fifty thousand.
void* allocateFlat(size_t bytes);
/// Frees a block from allocateFlat.
void freeFlat(void* p, size_t bytes) noexcept;

/// Allocator whose resize() leaves new elements uninitialised, so a step can size its output
/// once and fill it without paying for a zeroing pass over memory it overwrites anyway.
template <class T>
struct DefaultInitAllocator : std::allocator<T> {
    template <class U>
    struct rebind {
        using other = DefaultInitAllocator<U>;
    };
    DefaultInitAllocator() = default;
    template <class U>
    DefaultInitAllocator(const DefaultInitAllocator<U>&) noexcept {}
    T* allocate(size_t n) { return static_cast<T*>(allocateFlat(n * sizeof(T))); }
    void deallocate(T* p, size_t n) noexcept { freeFlat(p, n * sizeof(T)); }
    template <class U>
    void construct(U* p) noexcept {
        ::new (static_cast<void*>(p)) U;
    }
    template <class U, class... Args>
    void construct(U* p, Args&&... args) {
        ::new (static_cast<void*>(p)) U(std::forward<Args>(args)...);
    }
};

/// A flat array of plain values that resize() does not zero.
template <class T>
using FlatArray = std::vector<T, DefaultInitAllocator<T>>;

/// A string of modules. Module i has symbol `sym[i]` and the parameters
/// `params[paramStart[i] .. paramStart[i+1])`; `paramStart` has size()+1 entries.
struct LString {
    FlatArray<uint32_t> sym;         ///< module ids (indices into Grammar::symbols)
    FlatArray<uint32_t> paramStart;  ///< size()+1 offsets into params
    FlatArray<double> params;        ///< all parameter values, module after module
    FlatArray<uint32_t> origin;      ///< optional: index of the producing module in the previous
                                     ///< step (empty when provenance is off)

    LString() { paramStart.push_back(0); }

    /// Number of modules.
    size_t size() const { return sym.size(); }
    /// True when the string has no modules.
    bool empty() const { return sym.empty(); }
    /// Number of parameters of module i.
    uint32_t paramCount(size_t i) const { return paramStart[i + 1] - paramStart[i]; }
    /// The parameters of module i.
    std::span<const double> paramsOf(size_t i) const {
        return {params.data() + paramStart[i], paramCount(i)};
    }
    /// Mutable parameters of module i (query modules are filled in place).
    std::span<double> paramsOf(size_t i) {
        return {params.data() + paramStart[i], paramCount(i)};
    }
    /// Appends one module.
    void push(uint32_t s, std::span<const double> p = {}) {
        sym.push_back(s);
        params.insert(params.end(), p.begin(), p.end());
        paramStart.push_back(static_cast<uint32_t>(params.size()));
    }
    /// Removes every module, keeping capacity.
    void clear() {
        sym.clear();
        params.clear();
        paramStart.resize(1);
        paramStart[0] = 0;
        origin.clear();
    }
    /// Bytes held by the arrays (capacity, not size): what the string costs in memory.
    size_t bytesReserved() const {
        return sym.capacity() * sizeof(uint32_t) + paramStart.capacity() * sizeof(uint32_t) +
               params.capacity() * sizeof(double) + origin.capacity() * sizeof(uint32_t);
    }
    /// Bytes the modules need at their current size.
    size_t bytesUsed() const {
        return sym.size() * sizeof(uint32_t) + paramStart.size() * sizeof(uint32_t) +
               params.size() * sizeof(double) + origin.size() * sizeof(uint32_t);
    }
};

/// True when both strings hold the same modules and parameters (bitwise; origin ignored).
bool sameModules(const LString& a, const LString& b);

}  // namespace sylva::lsys
