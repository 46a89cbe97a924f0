#include "studio/memory.h"

#include <fstream>
#include <string>

namespace sylva::studio {

namespace {

uint64_t readKiB(const char* file, const std::string& key) {
    std::ifstream in(file);
    std::string k;
    while (in >> k) {
        if (k == key) {
            uint64_t v = 0;
            in >> v;
            return v * 1024;
        }
        std::getline(in, k);
    }
    return 0;
}

}  // namespace

uint64_t availableMemoryBytes() { return readKiB("/proc/meminfo", "MemAvailable:"); }

uint64_t peakResidentBytes() { return readKiB("/proc/self/status", "VmHWM:"); }

}  // namespace sylva::studio
