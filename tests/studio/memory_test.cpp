/// The default memory budget (studio/memory.h) from files made by the test: MemAvailable, the
/// address-space limit less what is mapped, cgroup v2 and v1 limits less their usage (without
/// inactive file cache), over the group and its ancestors; the smallest wins and is named.
/// Every expected figure is computed by hand from the numbers written; exact.

#include "studio/memory.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "process.h"

namespace {

namespace fs = std::filesystem;
using sylva::studio::MemoryBudget;
using sylva::studio::MemorySources;

class MemoryBudgetTest : public sylva::testing::TempDirTest {
  protected:
    void put(const std::string& name, const std::string& text) {
        fs::create_directories((dir_ / name).parent_path());
        std::ofstream(dir_ / name) << text;
    }
    MemorySources sources() {
        MemorySources s;
        s.meminfo = (dir_ / "meminfo").string();
        s.selfStatus = (dir_ / "status").string();
        s.selfCgroup = (dir_ / "cgroup").string();
        s.cgroupRoot = (dir_ / "sys").string();
        s.addressSpaceLimit = UINT64_MAX;
        return s;
    }
};

TEST_F(MemoryBudgetTest, NothingReadableMeansNoLimit) {
    const MemoryBudget b = sylva::studio::memoryBudget(sources());
    EXPECT_EQ(b.bytes, 0u);
    EXPECT_TRUE(b.source.empty());
}

TEST_F(MemoryBudgetTest, MemAvailableAlone) {
    put("meminfo", "MemTotal: 2000000 kB\nMemAvailable: 1000000 kB\n");
    const MemoryBudget b = sylva::studio::memoryBudget(sources());
    EXPECT_EQ(b.bytes, 1000000u * 1024);
    EXPECT_NE(b.source.find("MemAvailable"), std::string::npos) << b.source;
}

TEST_F(MemoryBudgetTest, TheAddressSpaceLimitLessWhatIsMapped) {
    put("meminfo", "MemAvailable: 1000000 kB\n");
    put("status", "VmPeak: 200000 kB\nVmSize: 100000 kB\n");
    MemorySources s = sources();
    s.addressSpaceLimit = 500'000'000;
    const MemoryBudget b = sylva::studio::memoryBudget(s);
    EXPECT_EQ(b.bytes, 500'000'000u - 100000u * 1024);  // 397,600,000 < 1,024,000,000
    EXPECT_NE(b.source.find("ulimit -v"), std::string::npos) << b.source;
}

TEST_F(MemoryBudgetTest, CgroupV2LimitLessUsageWithoutInactiveFileCache) {
    put("meminfo", "MemAvailable: 1000000 kB\n");
    put("cgroup", "0::/user/job\n");
    put("sys/user/memory.max", "max\n");
    put("sys/user/job/memory.max", "300000000\n");
    put("sys/user/job/memory.current", "100000000\n");
    put("sys/user/job/memory.stat", "anon 70000000\ninactive_file 20000000\n");
    const MemoryBudget b = sylva::studio::memoryBudget(sources());
    EXPECT_EQ(b.bytes, 300'000'000u - (100'000'000u - 20'000'000u));
    EXPECT_NE(b.source.find("user/job/memory.max"), std::string::npos) << b.source;
}

TEST_F(MemoryBudgetTest, CgroupV1AncestorLimitApplies) {
    put("meminfo", "MemAvailable: 1000000 kB\n");
    put("cgroup", "5:cpu,cpuacct:/a/b\n4:memory:/a/b\n0::/\n");
    put("sys/memory/a/b/memory.limit_in_bytes", "9223372036854771712\n");  // v1's "none"
    put("sys/memory/a/b/memory.usage_in_bytes", "10000000\n");
    put("sys/memory/a/memory.limit_in_bytes", "200000000\n");
    put("sys/memory/a/memory.usage_in_bytes", "50000000\n");
    put("sys/memory/a/memory.stat", "total_inactive_file 0\n");
    const MemoryBudget b = sylva::studio::memoryBudget(sources());
    EXPECT_EQ(b.bytes, 150'000'000u);
    EXPECT_NE(b.source.find("memory/a/memory.limit_in_bytes"), std::string::npos) << b.source;
}

TEST_F(MemoryBudgetTest, AFullCgroupStillLimits) {
    put("meminfo", "MemAvailable: 1000000 kB\n");
    put("cgroup", "0::/\n");
    put("sys/memory.max", "1000\n");
    put("sys/memory.current", "5000\n");
    EXPECT_EQ(sylva::studio::memoryBudget(sources()).bytes, 1u);  // 0 would mean "no limit"
}

TEST(MemoryLimit, AnOptionTooLargeForBytesIsNoLimit) {
    EXPECT_EQ(sylva::studio::memoryLimit(64, 80).bytes, 64u << 20);
    EXPECT_EQ(sylva::studio::memoryLimit(64, 80).origin, "--max-memory 64");
    EXPECT_EQ(sylva::studio::memoryLimit(UINT64_MAX, 80).bytes, 0u);
}

}  // namespace
