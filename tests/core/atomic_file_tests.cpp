// Single-file outputs (galaxy/core/atomic_file.h) and the error types (galaxy/core/error.h): a file
// appears under its name only when complete; an uncommitted write leaves nothing, not even a temp.
#include "galaxy/core/atomic_file.h"

#include "galaxy/core/error.h"
#include "test_util.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

namespace fs = std::filesystem;
using galaxy::AtomicFile;

namespace {

std::string readFile(const fs::path& p)
{
    std::ifstream in(p);
    return std::string(std::istreambuf_iterator<char>(in), {});
}

size_t entries(const fs::path& d) { return size_t(std::distance(fs::directory_iterator(d), fs::directory_iterator())); }

} // namespace

TEST(AtomicFile, TheTargetAppearsOnlyOnCommit)
{
    const fs::path d = galaxy::test::scratchDir("AtomicFile.Commit");
    const fs::path target = d / "image.exr";
    {
        AtomicFile f(target.string());
        EXPECT_EQ(fs::path(f.tempPath()).parent_path(), d); // same folder, so the rename is atomic
        EXPECT_EQ(fs::path(f.tempPath()).extension(), ".exr"); // writers pick the format from it
        std::ofstream(f.tempPath()) << "complete";
        EXPECT_FALSE(fs::exists(target));
        f.commit();
    }
    EXPECT_EQ(readFile(target), "complete");
    EXPECT_EQ(entries(d), 1u); // no temporary left
}

TEST(AtomicFile, ReplacesAnOldFileOnlyWhenComplete)
{
    const fs::path d = galaxy::test::scratchDir("AtomicFile.Replace");
    const fs::path target = d / "fit.json";
    std::ofstream(target) << "old";
    {
        AtomicFile f(target.string());
        std::ofstream(f.tempPath()) << "half-writ";
        EXPECT_EQ(readFile(target), "old");
        // destroyed without commit: a failed write
    }
    EXPECT_EQ(readFile(target), "old");
    EXPECT_EQ(entries(d), 1u);
}

TEST(AtomicFile, AMissingFolderIsAnIoErrorNamingTheFile)
{
    const fs::path d = galaxy::test::scratchDir("AtomicFile.NoFolder");
    try {
        AtomicFile f((d / "nope" / "x.vdb").string());
        FAIL() << "no error";
    } catch (const galaxy::IoError& e) {
        EXPECT_NE(std::string(e.what()).find("x.vdb"), std::string::npos) << e.what();
        EXPECT_NE(std::string(e.what()).find("does not exist"), std::string::npos) << e.what();
    }
    EXPECT_FALSE(fs::exists(d / "nope"));
}

TEST(AtomicFile, ACommitThatCannotRenameThrows)
{
    const fs::path d = galaxy::test::scratchDir("AtomicFile.NoTemp");
    AtomicFile f((d / "x.txt").string());
    // Nothing was written to the temporary name: the rename fails, as a disk error would.
    EXPECT_THROW(f.commit(), galaxy::IoError);
    EXPECT_FALSE(fs::exists(d / "x.txt"));
}

TEST(Errors, CancelledSaysNothingWasWritten)
{
    const galaxy::Cancelled c;
    EXPECT_STREQ(c.what(), "interrupted; no output written");
    const galaxy::Error& asError = c; // tools catch galaxy::Error at main
    EXPECT_NE(std::string(asError.what()).find("interrupted"), std::string::npos);
    EXPECT_THROW(throw galaxy::InputError("albedo 2"), galaxy::Error);
}
