// Memory before allocation (galaxy/core/memory.h): the available memory is known on Linux, and a job
// larger than it is refused with the estimate and the figure it was compared with.
#include "galaxy/core/memory.h"

#include "galaxy/core/error.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <string>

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
