// Folder outputs (galaxy/core/atomic_dir.h): a folder galaxyvdb did not write survives; galaxyvdb's
// own folders (marked, or from before the marker) are replaced whole, or written into in place.
#include "galaxy/core/atomic_dir.h"

#include "galaxy/core/error.h"
#include "test_util.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include <sys/wait.h>
#include <unistd.h>

namespace fs = std::filesystem;
using galaxy::AtomicDir;
using galaxy::OutputDir;

namespace {

void writeFile(const fs::path& p, const std::string& text)
{
    fs::create_directories(p.parent_path());
    std::ofstream(p) << text;
}

std::string readFile(const fs::path& p)
{
    std::ifstream in(p);
    return std::string(std::istreambuf_iterator<char>(in), {});
}

// A folder of someone else's: notes.txt and sub/a.txt.
fs::path foreignFolder(const std::string& test)
{
    const fs::path d = fs::path(galaxy::test::scratchDir(test)) / "out";
    writeFile(d / "notes.txt", "mine");
    writeFile(d / "sub" / "a.txt", "also mine");
    return d;
}

void writeAndCommit(AtomicDir& out, const std::string& text)
{
    writeFile(fs::path(out.tempPath()) / "result.txt", text);
    out.commit();
}

} // namespace

TEST(AtomicDir, RefusesAForeignFolder)
{
    const fs::path d = foreignFolder("AtomicDir.RefusesAForeignFolder");
    try {
        AtomicDir out(d.string(), "recon");
        FAIL() << "a foreign folder was accepted";
    } catch (const galaxy::IoError& e) {
        const std::string m = e.what();
        EXPECT_NE(m.find("not written by galaxyvdb"), std::string::npos) << m;
        EXPECT_NE(m.find("notes.txt, sub"), std::string::npos) << m;
        EXPECT_NE(m.find("pass --force to replace it"), std::string::npos) << m;
    }
    EXPECT_EQ(readFile(d / "notes.txt"), "mine");
    EXPECT_EQ(readFile(d / "sub" / "a.txt"), "also mine");
    EXPECT_EQ(std::distance(fs::directory_iterator(d.parent_path()), fs::directory_iterator()), 1) << "a temporary left";
}

TEST(AtomicDir, CreatesAMissingFolderAndMarksIt)
{
    const fs::path d = fs::path(galaxy::test::scratchDir("AtomicDir.CreatesAMissingFolderAndMarksIt")) / "a" / "out";
    AtomicDir out(d.string(), "recon");
    writeAndCommit(out, "new");
    EXPECT_EQ(readFile(d / "result.txt"), "new");
    EXPECT_EQ(galaxy::outputDirCommand(d.string()), "recon");
}

TEST(AtomicDir, ReplacesAnEmptyFolder)
{
    const fs::path d = fs::path(galaxy::test::scratchDir("AtomicDir.ReplacesAnEmptyFolder")) / "out";
    fs::create_directories(d);
    AtomicDir out(d.string() + "/", "recon"); // a trailing slash names the same folder
    writeAndCommit(out, "new");
    EXPECT_EQ(readFile(d / "result.txt"), "new");
}

TEST(AtomicDir, ReplacesItsOwnFolderWhole)
{
    const fs::path d = fs::path(galaxy::test::scratchDir("AtomicDir.ReplacesItsOwnFolderWhole")) / "out";
    {
        AtomicDir first(d.string(), "recon");
        writeFile(fs::path(first.tempPath()) / "old_only.txt", "old");
        writeAndCommit(first, "old");
    }
    AtomicDir second(d.string(), "recon");
    writeAndCommit(second, "new");
    EXPECT_EQ(readFile(d / "result.txt"), "new");
    EXPECT_FALSE(fs::exists(d / "old_only.txt"));
    EXPECT_EQ(std::distance(fs::directory_iterator(d.parent_path()), fs::directory_iterator()), 1) << "the old folder left";
}

TEST(AtomicDir, RecognisesAReconFolderFromBeforeTheMarker)
{
    const fs::path d = fs::path(galaxy::test::scratchDir("AtomicDir.RecognisesAReconFolderFromBeforeTheMarker")) / "out";
    writeFile(d / "fit.json", "{\"galaxyvdb\": \"recon\", \"fit\": {}}\n");
    writeFile(d / "galaxy.vdb", "x");
    EXPECT_EQ(galaxy::outputDirCommand(d.string()), "recon");
    AtomicDir out(d.string(), "recon");
    writeAndCommit(out, "new");
    EXPECT_FALSE(fs::exists(d / "galaxy.vdb"));
}

TEST(AtomicDir, AFitJsonOfAnotherToolIsForeign)
{
    const fs::path d = fs::path(galaxy::test::scratchDir("AtomicDir.AFitJsonOfAnotherToolIsForeign")) / "out";
    writeFile(d / "fit.json", "{\"generator\": \"something else\"}\n");
    EXPECT_EQ(galaxy::outputDirCommand(d.string()), "");
    EXPECT_THROW(AtomicDir(d.string(), "recon"), galaxy::IoError);
}

TEST(AtomicDir, RefusesToReplaceAnotherCommandsFolder)
{
    const fs::path d = fs::path(galaxy::test::scratchDir("AtomicDir.RefusesToReplaceAnotherCommandsFolder")) / "out";
    OutputDir frames(d.string(), "flyby");
    frames.create();
    writeFile(d / "frame_00001.exr", "hours of rendering");
    try {
        AtomicDir out(d.string(), "recon");
        FAIL() << "recon would delete a fly-by";
    } catch (const galaxy::IoError& e) {
        EXPECT_NE(std::string(e.what()).find("output of galaxyvdb flyby"), std::string::npos) << e.what();
    }
    EXPECT_TRUE(fs::exists(d / "frame_00001.exr"));
}

TEST(AtomicDir, ForceReplacesAForeignFolder)
{
    const fs::path d = foreignFolder("AtomicDir.ForceReplacesAForeignFolder");
    AtomicDir out(d.string(), "recon", /*force=*/true);
    writeAndCommit(out, "new");
    EXPECT_EQ(readFile(d / "result.txt"), "new");
    EXPECT_FALSE(fs::exists(d / "notes.txt"));
    EXPECT_EQ(galaxy::outputDirCommand(d.string()), "recon");
    EXPECT_EQ(std::distance(fs::directory_iterator(d.parent_path()), fs::directory_iterator()), 1) << "the old folder left";
}

TEST(AtomicDir, ChecksAgainBeforeTheSwap)
{
    const fs::path d = fs::path(galaxy::test::scratchDir("AtomicDir.ChecksAgainBeforeTheSwap")) / "out";
    AtomicDir out(d.string(), "recon"); // missing now ...
    writeFile(d / "notes.txt", "written meanwhile");
    writeFile(fs::path(out.tempPath()) / "result.txt", "new");
    EXPECT_THROW(out.commit(), galaxy::IoError);
    EXPECT_EQ(readFile(d / "notes.txt"), "written meanwhile");
}

TEST(AtomicDir, UncommittedLeavesNothing)
{
    const fs::path root = galaxy::test::scratchDir("AtomicDir.UncommittedLeavesNothing");
    {
        AtomicDir out((fs::path(root) / "out").string(), "recon");
        writeFile(fs::path(out.tempPath()) / "result.txt", "half");
    }
    EXPECT_TRUE(fs::is_empty(root));
}

TEST(AtomicDir, RefusesAFile)
{
    const fs::path d = fs::path(galaxy::test::scratchDir("AtomicDir.RefusesAFile")) / "out";
    writeFile(d, "a file");
    EXPECT_THROW(AtomicDir(d.string(), "recon", /*force=*/true), galaxy::IoError);
    EXPECT_EQ(readFile(d), "a file");
}

TEST(OutputDir, RefusesAForeignFolder)
{
    const fs::path d = foreignFolder("OutputDir.RefusesAForeignFolder");
    try {
        OutputDir out(d.string(), "grade");
        FAIL() << "a foreign folder was accepted";
    } catch (const galaxy::IoError& e) {
        EXPECT_NE(std::string(e.what()).find("pass --force to write into it anyway"), std::string::npos) << e.what();
    }
}

TEST(OutputDir, WritesIntoAnyGalaxyvdbFolder)
{
    const fs::path d = fs::path(galaxy::test::scratchDir("OutputDir.WritesIntoAnyGalaxyvdbFolder")) / "fly";
    OutputDir frames(d.string(), "flyby");
    frames.create();
    writeFile(d / "frame_00001.exr", "x");
    OutputDir again(d.string(), "flyby"); // a resumed fly-by
    again.create();
    OutputDir graded(d.string(), "grade"); // grading beside the frames
    graded.create();
    EXPECT_EQ(galaxy::outputDirCommand(d.string()), "flyby");
    EXPECT_TRUE(fs::exists(d / "frame_00001.exr"));
}

TEST(OutputDir, RecognisesAFlybyFolderFromBeforeTheMarker)
{
    const fs::path d = fs::path(galaxy::test::scratchDir("OutputDir.RecognisesAFlybyFolderFromBeforeTheMarker")) / "fly";
    writeFile(d / "path.json", "{}");
    writeFile(d / "frame_00001.exr", "x");
    writeFile(d / ".frame_00002.tmp123.exr", "x");
    EXPECT_EQ(galaxy::outputDirCommand(d.string()), "flyby");
    writeFile(d / "notes.txt", "mine");
    EXPECT_EQ(galaxy::outputDirCommand(d.string()), "") << "a folder with other files is not a fly-by's";
}

TEST(OutputDir, ForceWritesIntoAForeignFolderWithoutClaimingIt)
{
    const fs::path d = foreignFolder("OutputDir.ForceWritesIntoAForeignFolderWithoutClaimingIt");
    OutputDir out(d.string(), "grade", /*force=*/true);
    out.create();
    EXPECT_FALSE(fs::exists(d / galaxy::kOutputDirMarker));
    EXPECT_EQ(readFile(d / "notes.txt"), "mine");
}

TEST(OutputDir, CreateDoesNothingUntilCalled)
{
    const fs::path d = fs::path(galaxy::test::scratchDir("OutputDir.CreateDoesNothingUntilCalled")) / "fly";
    OutputDir out(d.string(), "flyby");
    EXPECT_FALSE(fs::exists(d));
    out.create();
    EXPECT_TRUE(fs::is_directory(d));
    EXPECT_EQ(galaxy::outputDirCommand(d.string()), "flyby");
}

TEST(AtomicDir, AnotherWritersMarkerInProgressIsNotForeign)
{
    // Two fly-by chunks of one galaxy start together on Slurm: the first has created the folder and is writing its
    // marker (AtomicFile's temporary "..galaxyvdb.tmpPID"); the second must not call the folder foreign (it did, and
    // that chunk failed: Cli.Batch.Slurm, now and then).
    const fs::path d = fs::path(galaxy::test::scratchDir("AtomicDir.AnotherWritersMarkerInProgressIsNotForeign")) / "flyby";
    writeFile(d / ("." + std::string(galaxy::kOutputDirMarker) + ".tmp4242"), "flyby\n");
    EXPECT_NO_THROW(galaxy::OutputDir(d.string(), "flyby"));
    // Anything else in it still is.
    writeFile(d / "notes.txt", "mine");
    EXPECT_THROW(galaxy::OutputDir(d.string(), "flyby"), galaxy::IoError);
}

TEST(AtomicDir, AKilledWritersTemporaryIsRemovedByTheNextRun)
{
    // A SIGKILLed recon leaves ".out.tmp-PID/" beside out (it cannot remove it itself); no rerun removed it (issue 19,
    // hole 8). The next writer of `out` removes temporaries whose pid is gone on this host; a live process's, another
    // host's, and one without a host file younger than an hour stay.
    const fs::path root = fs::path(galaxy::test::scratchDir("AtomicDir.AKilledWritersTemporaryIsRemovedByTheNextRun"));
    const fs::path d = root / "out";
    // A pid that is certainly gone: a child that has exited and been reaped.
    const pid_t gone = ::fork();
    if (gone == 0) ::_exit(0);
    ASSERT_GT(gone, 0);
    int st = 0;
    ::waitpid(gone, &st, 0);
    char host[256] = {};
    ::gethostname(host, sizeof host - 1);
    const auto temp = [&](const std::string& pid, const std::string& hostFile) {
        const fs::path t = root / (".out.tmp-" + pid);
        writeFile(t / "galaxy.vdb", "half");
        if (!hostFile.empty()) writeFile(t / ".host", hostFile + "\n");
        return t;
    };
    const fs::path dead = temp(std::to_string(gone), host), live = temp(std::to_string(::getppid()), host);
    const fs::path other = temp(std::to_string(gone) + "0", "another-node"); // a dead-looking pid, another host's
    const fs::path young = temp(std::to_string(gone) + "1", "");            // no host file, written just now
    {
        AtomicDir out(d.string(), "recon");
        writeAndCommit(out, "new");
    }
    EXPECT_FALSE(fs::exists(dead)) << "the killed writer's temporary is still there";
    EXPECT_TRUE(fs::exists(live));
    EXPECT_TRUE(fs::exists(other));
    EXPECT_TRUE(fs::exists(young));
    EXPECT_FALSE(fs::exists(d / ".host")) << "the temporary's host file reached the output";
    EXPECT_EQ(readFile(d / "result.txt"), "new");
}
