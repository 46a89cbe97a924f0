#pragma once
/// Memory figures of the machine and the process, for limits and --stats.

#include <cstdint>

namespace sylva::studio {

/// Bytes of memory the system can still give (MemAvailable), or 0 when unknown.
uint64_t availableMemoryBytes();

/// Peak resident set size of this process in bytes (VmHWM), or 0 when unknown.
uint64_t peakResidentBytes();

}  // namespace sylva::studio
