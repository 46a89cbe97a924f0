#pragma once
/// Memory figures of the machine and the process, for limits and --stats.
///
/// The memory a command may use by default is the smallest of what the system can still give
/// (MemAvailable), what the process's address-space limit leaves (RLIMIT_AS, `ulimit -v`, less
/// the address space already mapped) and what the memory cgroup leaves (cgroup v2 memory.max,
/// or cgroup v1 memory.limit_in_bytes, less the group's usage without its inactive file
/// cache), over the process's own cgroup and every ancestor.

#include <cstdint>
#include <optional>
#include <string>

namespace sylva::studio {

/// How much memory the process may still allocate, and what sets that figure.
struct MemoryBudget {
    uint64_t bytes = 0;  ///< 0: unknown (nothing could be read), so no limit
    /// What set `bytes`, for messages: "the memory available (MemAvailable)", "the
    /// address-space limit (ulimit -v)" or "the cgroup memory limit (PATH)".
    std::string source;
};

/// Where memoryBudget reads its figures; the defaults are the running system's. Tests point
/// them at files of their own.
struct MemorySources {
    std::string meminfo = "/proc/meminfo";         ///< MemAvailable
    std::string selfStatus = "/proc/self/status";  ///< VmSize, the address space mapped
    std::string selfCgroup = "/proc/self/cgroup";  ///< the process's cgroups
    std::string cgroupRoot = "/sys/fs/cgroup";     ///< v2 mount, or the folder of v1 mounts
    /// The soft RLIMIT_AS in bytes; unset (the default) reads getrlimit. UINT64_MAX: none.
    std::optional<uint64_t> addressSpaceLimit;
};

/// The budget of the running process (see the file comment).
MemoryBudget memoryBudget();

/// The budget computed from `sources`.
MemoryBudget memoryBudget(const MemorySources& sources);

/// Bytes the process may still allocate (memoryBudget().bytes), or 0 when unknown.
uint64_t availableMemoryBytes();

/// Resident set size of this process in bytes (VmRSS), or 0 when unknown.
uint64_t residentBytes();

/// Bytes that refining, holding and writing (or rendering) a mesh of `triangles` triangles at
/// subdivision `level` adds to the process at its peak, from measured costs per triangle; for
/// checking the memory limit before the refinement allocates.
uint64_t estimatedMeshBytes(uint64_t triangles, int level);

/// Peak resident set size of this process in bytes (VmHWM), or 0 when unknown.
uint64_t peakResidentBytes();

/// The memory limit of a command: --max-memory, or by default a share of the budget.
struct MemoryLimit {
    uint64_t bytes = 0;  ///< 0: none (the budget could not be read and no option was given)
    /// How the limit was set, for messages: "--max-memory 512" or "the default, 80% of the
    /// address-space limit (ulimit -v, RLIMIT_AS)".
    std::string origin;
};

/// The limit of `--max-memory MIB` when given (MIB too large for bytes means no limit), or else
/// `percent`% of memoryBudget().
MemoryLimit memoryLimit(std::optional<uint64_t> maxMemoryMiB, unsigned percent);

/// The message for work that would need `needed` bytes, over `limit`: "WHAT would need about
/// N MiB, over the memory limit of M MiB (ORIGIN); raise it with --max-memory MIB, or ADVICE".
std::string overMemoryLimit(const std::string& what, uint64_t needed, const MemoryLimit& limit,
                            const std::string& advice);

/// Whole mebibytes of `bytes`, rounded down ("1536 MiB"); for messages.
std::string mebibytes(uint64_t bytes);

}  // namespace sylva::studio
