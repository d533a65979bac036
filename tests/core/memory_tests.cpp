// Memory before allocation (galaxy/core/memory.h): the available memory is known on Linux, and a job
// larger than it is refused with the estimate and the figure it was compared with.
#include "galaxy/core/memory.h"

#include "galaxy/core/error.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <string>
#include <vector>

TEST(Memory, AvailableIsKnownOnLinux)
{
    const galaxy::AvailableMemory a = galaxy::availableMemory();
    EXPECT_GT(a.bytes, 0u);
    EXPECT_NE(a.source.find("MemAvailable"), std::string::npos) << a.source;
}

TEST(Memory, TooLargeIsRefusedWithEstimateAndAvailable)
{
    try {
        galaxy::requireMemory(std::uint64_t(1) << 62, "a test job", "ask for less");
        FAIL() << "4 EiB were granted";
    } catch (const galaxy::InputError& e) {
        const std::string m = e.what();
        EXPECT_EQ(m.rfind("a test job needs about 4194304 TiB of memory, but only ", 0), 0u) << m;
        EXPECT_NE(m.find("MemAvailable"), std::string::npos) << m;
        EXPECT_NE(m.find("; ask for less"), std::string::npos) << m;
    }
}

TEST(Memory, SmallIsGranted) { EXPECT_NO_THROW(galaxy::requireMemory(4096, "a small job")); }

TEST(Memory, FormatBytesPicksTheUnit)
{
    EXPECT_EQ(galaxy::formatBytes(512), "512 bytes");
    EXPECT_EQ(galaxy::formatBytes(1536), "1.5 KiB");
    EXPECT_EQ(galaxy::formatBytes(std::uint64_t(48) << 30), "48 GiB");
}

// Two at a time, in order: a run ends between neighbours whose peaks exceed the memory together (here 10 units).
TEST(Memory, PairedRunsEndWhereTwoNeighboursDoNotFitTogether)
{
    using galaxy::pairedRuns;
    EXPECT_TRUE(pairedRuns({}, 10).empty());
    EXPECT_EQ(pairedRuns({4}, 10), (std::vector<size_t>{0}));
    EXPECT_EQ(pairedRuns({4, 6, 4, 5}, 10), (std::vector<size_t>{0}));          // 10, 10 and 9 fit
    EXPECT_EQ(pairedRuns({4, 7, 2, 2}, 10), (std::vector<size_t>{0, 1}));       // 4 + 7 do not; 7 + 2 do
    EXPECT_EQ(pairedRuns({2, 9, 3, 2, 2}, 10), (std::vector<size_t>{0, 1, 2})); // 9 alone: 2 + 9 and 9 + 3 do not
    EXPECT_EQ(pairedRuns({12, 1, 1}, 10), (std::vector<size_t>{0, 1}));         // too large even alone: alone
    EXPECT_EQ(pairedRuns({3, 12, 12}, 10), (std::vector<size_t>{0, 1, 2}));
    // Sums beyond 2^64 do not wrap into fitting.
    const std::uint64_t huge = ~std::uint64_t(0) - 1;
    EXPECT_EQ(pairedRuns({huge, huge}, 10), (std::vector<size_t>{0, 1}));
    EXPECT_EQ(pairedRuns({huge, 1}, huge), (std::vector<size_t>{0, 1}));
    EXPECT_EQ(pairedRuns({huge - 1, 1}, huge), (std::vector<size_t>{0}));
    // Unknown memory: one run.
    EXPECT_EQ(pairedRuns({huge, huge, huge}, 0), (std::vector<size_t>{0}));
}
