// The batch catalogue (galaxy/batch/catalog.h): paths relative to the file, defaults merged, and every kind of
// problem reported before any work, all at once, each naming the galaxy and the key.
#include "galaxy/batch/catalog.h"

#include "galaxy/core/error.h"
#include "test_util.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>

namespace fs = std::filesystem;

namespace {

struct Scratch {
    fs::path dir;
    explicit Scratch(const std::string& name) : dir(galaxy::test::scratchDir("catalog_" + name))
    {
        fs::create_directories(dir / "data");
        for (const char* f : {"a.png", "b.png", "irac.fits", "d8.fits", "d24.fits"}) std::ofstream(dir / "data" / f) << f;
    }
    std::string write(const std::string& toml) const
    {
        std::ofstream(dir / "cat.toml") << toml;
        return (dir / "cat.toml").string();
    }
};

// The InputError of loading `toml`; fails the test when it loads.
std::string problems(const Scratch& s, const std::string& toml)
{
    try {
        galaxy::loadCatalog(s.write(toml));
    } catch (const galaxy::InputError& e) {
        return e.what();
    }
    ADD_FAILURE() << "the catalogue loaded:\n" << toml;
    return "";
}

size_t lineCount(const std::string& s) { return size_t(std::count(s.begin(), s.end(), '\n')); }

} // namespace

TEST(Catalog, PathsAreRelativeToTheCatalogueAndDefaultsMerge)
{
    Scratch s("valid");
    const std::string path = s.write(R"(
[defaults]
quality = "draft"
map-res = 32
keep-stars = true
[[galaxy]]
name = "a"
visible = "data/a.png"
stars = "data/irac.fits"
dust = ["data/d8.fits", "data/d24.fits"]
dust-weights = [1, 0.5]
[[galaxy]]
name = "b"
visible = "data/b.png"
quality = "standard"
keep-stars = false
center = [120.5, 80]
)");
    const fs::path cwd = fs::current_path();
    fs::current_path(fs::temp_directory_path()); // not the catalogue's folder
    const galaxy::Catalog c = galaxy::loadCatalog(path);
    fs::current_path(cwd);
    ASSERT_EQ(c.galaxies.size(), 2u);
    const auto& a = c.galaxies[0];
    EXPECT_EQ(a.visible, (s.dir / "data/a.png").lexically_normal().string());
    EXPECT_EQ(a.stars, (s.dir / "data/irac.fits").lexically_normal().string());
    ASSERT_EQ(a.dust.size(), 2u);
    EXPECT_EQ(a.dust[1], (s.dir / "data/d24.fits").lexically_normal().string());
    // In the order of the recon keys' table, whatever the order in the file.
    EXPECT_EQ(a.recon_args, (std::vector<std::string>{"--dust-weights", "1,0.5", "--quality", "draft", "--map-res", "32", "--keep-stars"}));
    EXPECT_EQ(c.galaxies[1].recon_args, (std::vector<std::string>{"--center", "120.5,80", "--quality", "standard", "--map-res", "32"}));
    EXPECT_FALSE(c.renders.hasFlyby());
}

TEST(Catalog, UnknownKeyNamesTheGalaxyAndTheKey)
{
    Scratch s("unknown");
    const std::string e = problems(s, "[[galaxy]]\nname = \"a\"\nvisible = \"data/a.png\"\nmapres = 32\n");
    EXPECT_NE(e.find("galaxy 'a': key 'mapres': unknown key"), std::string::npos) << e;
    const std::string d = problems(s, "[defaults]\nqualty = \"draft\"\n[[galaxy]]\nname = \"a\"\nvisible = \"data/a.png\"\n");
    EXPECT_NE(d.find("[defaults]: key 'qualty': unknown key (not a recon option or 'renders'; did you mean 'quality'?)"),
              std::string::npos) << d;
    const std::string v = problems(s, "[[galaxy]]\nname = \"a\"\nvisibel = \"data/a.png\"\n");
    EXPECT_NE(v.find("galaxy 'a': key 'visibel': unknown key (not a recon option; did you mean 'visible'?)"), std::string::npos) << v;
    const std::string t = problems(s, "galaxies = 1\n[[galaxy]]\nname = \"a\"\nvisible = \"data/a.png\"\n");
    EXPECT_NE(t.find("top level: key 'galaxies': unknown key"), std::string::npos) << t;
}

TEST(Catalog, MissingFileNamesTheGalaxyTheKeyAndTheFile)
{
    Scratch s("missing");
    const std::string e = problems(s, "[[galaxy]]\nname = \"a\"\nvisible = \"data/nope.png\"\ndust = [\"data/d8.fits\", \"data/d99.fits\"]\n");
    EXPECT_NE(e.find("galaxy 'a': key 'visible': data/nope.png: no such file"), std::string::npos) << e;
    EXPECT_NE(e.find("galaxy 'a': key 'dust': data/d99.fits: no such file"), std::string::npos) << e;
    const std::string f = problems(s, "[[galaxy]]\nname = \"a\"\nvisible = \"data\"\n");
    EXPECT_NE(f.find("galaxy 'a': key 'visible': data: not a regular file"), std::string::npos) << f;
    const std::string v = problems(s, "[[galaxy]]\nname = \"a\"\n");
    EXPECT_NE(v.find("galaxy 'a': key 'visible': missing"), std::string::npos) << v;
}

TEST(Catalog, DuplicateAndBadNamesAreErrors)
{
    Scratch s("names");
    const std::string e = problems(s, "[[galaxy]]\nname = \"a\"\nvisible = \"data/a.png\"\n[[galaxy]]\nname = \"b\"\nvisible = \"data/b.png\"\n"
                                      "[[galaxy]]\nname = \"a\"\nvisible = \"data/b.png\"\n");
    EXPECT_NE(e.find("galaxy 'a': key 'name': duplicate name (galaxies #1 and #3)"), std::string::npos) << e;
    const std::string n = problems(s, "[[galaxy]]\nname = \"../x\"\nvisible = \"data/a.png\"\n[[galaxy]]\nvisible = \"data/a.png\"\n"
                                      "[[galaxy]]\nname = \"slurm\"\nvisible = \"data/a.png\"\n");
    EXPECT_NE(n.find("galaxy #1: key 'name': '../x' is not a usable folder name"), std::string::npos) << n;
    EXPECT_NE(n.find("galaxy #2: key 'name': missing"), std::string::npos) << n;
    EXPECT_NE(n.find("galaxy #3: key 'name': 'slurm' is not a usable folder name"), std::string::npos) << n;
    // The batch folder's own files (issue 19, hole 9: a galaxy named summary.json passed --check and broke the batch).
    for (const char* name : {"summary.json", "plan.json", "index.html", "jobs.json", "Summary.JSON"}) {
        const std::string r = problems(s, std::string("[[galaxy]]\nname = \"") + name + "\"\nvisible = \"data/a.png\"\n");
        EXPECT_NE(r.find(std::string("'") + name + "' is not a usable folder name"), std::string::npos) << r;
    }
}

TEST(Catalog, IntegerSeedsPassThroughExactly)
{
    // A seed the TOML file gives as an integer reaches recon digit for digit (through a double, 123456789012345678
    // became 123456789012345680); one given as a float is an error.
    Scratch s("seeds");
    const galaxy::Catalog c = galaxy::loadCatalog(s.write("[[galaxy]]\nname = \"a\"\nvisible = \"data/a.png\"\nseed = 123456789012345678\n"
                                                          "[[galaxy]]\nname = \"b\"\nvisible = \"data/a.png\"\nseed = 9000000000000000000\n"));
    EXPECT_EQ(c.galaxies[0].recon_args, (std::vector<std::string>{"--seed", "123456789012345678"}));
    EXPECT_EQ(c.galaxies[1].recon_args, (std::vector<std::string>{"--seed", "9000000000000000000"}));
    const std::string e = problems(s, "[[galaxy]]\nname = \"a\"\nvisible = \"data/a.png\"\nseed = 1e15\n");
    EXPECT_NE(e.find("galaxy 'a': key 'seed': must be an integer"), std::string::npos) << e;
}

TEST(Catalog, BadValuesNameTheGalaxyTheKeyAndTheValue)
{
    Scratch s("values");
    const std::string e = problems(s, R"([[galaxy]]
name = "a"
visible = "data/a.png"
quality = "best"
map-res = 4
albedo = 1.5
depth = 33
inclination = "sixty"
seed = 1.5
keep-stars = 1
center = [1, 2, 3]
)");
    for (const char* want : {"galaxy 'a': key 'quality': 'best' is not one of draft, standard, final",
                             "galaxy 'a': key 'map-res': 4 is out of range [8, 8192]",
                             "galaxy 'a': key 'albedo': 1.5 is out of range (0, 1]",
                             "galaxy 'a': key 'depth': must be even, got 33",
                             "galaxy 'a': key 'inclination': must be a number, got a string",
                             "galaxy 'a': key 'seed': must be an integer, got a number",
                             "galaxy 'a': key 'keep-stars': must be true or false, got an integer",
                             "galaxy 'a': key 'center': must be [X, Y]"})
        EXPECT_NE(e.find(want), std::string::npos) << want << "\n" << e;
    const std::string w = problems(s, "[[galaxy]]\nname = \"a\"\nvisible = \"data/a.png\"\ndust = \"data/d8.fits\"\ndust-weights = [1, 2]\n");
    EXPECT_NE(w.find("galaxy 'a': key 'dust-weights': needs one weight per dust image (1)"), std::string::npos) << w;
}

TEST(Catalog, EveryProblemIsReportedAtOnce)
{
    Scratch s("all");
    const std::string e = problems(s, R"([defaults]
quality = "fast"
[[galaxy]]
name = "a"
visible = "data/missing.png"
[[galaxy]]
name = "b"
visible = "data/b.png"
colour = "red"
[[galaxy]]
name = "a"
visible = "data/a.png"
)");
    EXPECT_NE(e.find("4 problems, nothing done"), std::string::npos) << e;
    EXPECT_EQ(lineCount(e), 4u) << e;
    EXPECT_NE(e.find("[defaults]: key 'quality'"), std::string::npos) << e;
    EXPECT_NE(e.find("galaxy 'a': key 'visible'"), std::string::npos) << e;
    EXPECT_NE(e.find("galaxy 'b': key 'colour'"), std::string::npos) << e;
    EXPECT_NE(e.find("galaxy 'a': key 'name': duplicate"), std::string::npos) << e;
}

TEST(Catalog, RendersAreValidated)
{
    Scratch s("renders");
    const std::string g = "[[galaxy]]\nname = \"a\"\nvisible = \"data/a.png\"\n";
    const std::string e = problems(s, "[defaults.renders]\nstills = [0, 200]\nflyby = \"spiral\"\nframes = 0\nsize = 3\n" + g);
    EXPECT_NE(e.find("[defaults.renders]: key 'stills': 200 is out of range [0, 180]"), std::string::npos) << e;
    EXPECT_NE(e.find("[defaults.renders]: key 'flyby': 'spiral' is not one of orbit"), std::string::npos) << e;
    EXPECT_NE(e.find("[defaults.renders]: key 'frames': 0 is out of range"), std::string::npos) << e;
    EXPECT_NE(e.find("[defaults.renders]: key 'size': unknown key"), std::string::npos) << e;
    const std::string f = problems(s, "[defaults.renders]\nflyby = \"orbit\"\n" + g);
    EXPECT_NE(f.find("[defaults.renders]: key 'frames': missing"), std::string::npos) << f;
    const galaxy::Catalog c = galaxy::loadCatalog(
        s.write("[defaults.renders]\nstills = [0, 60]\nflyby = \"orbit\"\nframes = 12\ndome = 256\nchunk = 4\n" + g));
    EXPECT_EQ(c.renders.stills, (std::vector<double>{0, 60}));
    EXPECT_TRUE(c.renders.hasFlyby());
    EXPECT_EQ(c.renders.dome, 256);
    EXPECT_EQ(c.renders.chunk, 4);
}

TEST(Catalog, AGalaxysOwnRendersReplaceTheDefaultsKeyByKey)
{
    Scratch s("galaxy_renders");
    const std::string d = "[defaults.renders]\nstills = [0, 60]\nflyby = \"orbit\"\nframes = 12\nflyby-size = [64, 36]\n";
    const galaxy::Catalog c = galaxy::loadCatalog(s.write(
        d + "[[galaxy]]\nname = \"plain\"\nvisible = \"data/a.png\"\n" +
        "[[galaxy]]\nname = \"dome\"\nvisible = \"data/a.png\"\n[galaxy.renders]\nflyby = \"dome-tour\"\ndome = 128\nstills = []\n" +
        "[[galaxy]]\nname = \"still\"\nvisible = \"data/a.png\"\n[galaxy.renders]\nflyby = \"none\"\nstills = [30]\n"));
    ASSERT_EQ(c.galaxies.size(), 3u);
    const galaxy::RenderPlan &plain = c.galaxies[0].renders, &dome = c.galaxies[1].renders, &still = c.galaxies[2].renders;
    EXPECT_EQ(plain.describe(), c.renders.describe());
    EXPECT_EQ(dome.flyby, "dome-tour");
    EXPECT_EQ(dome.frames, 12); // kept from the defaults
    EXPECT_EQ(dome.dome, 128);
    EXPECT_EQ(dome.flyby_width, 64);
    EXPECT_TRUE(dome.stills.empty());
    EXPECT_FALSE(still.hasFlyby());
    EXPECT_EQ(still.stills, (std::vector<double>{30}));
    // Each galaxy's renders key follows its own plan.
    EXPECT_NE(galaxy::rendersKey(c.galaxies[1], dome), galaxy::rendersKey(c.galaxies[1], plain));
    // Problems in a galaxy's renders name the galaxy.
    const std::string e = problems(s, d + "[[galaxy]]\nname = \"b\"\nvisible = \"data/a.png\"\n[galaxy.renders]\nflyby = \"spiral\"\nsize = 3\n");
    EXPECT_NE(e.find("galaxy 'b' renders: key 'flyby': 'spiral' is not one of orbit"), std::string::npos) << e;
    EXPECT_NE(e.find("galaxy 'b' renders: key 'size': unknown key"), std::string::npos) << e;
    const std::string f = problems(s, "[[galaxy]]\nname = \"b\"\nvisible = \"data/a.png\"\n[galaxy.renders]\nflyby = \"orbit\"\n");
    EXPECT_NE(f.find("galaxy 'b' renders: key 'frames': missing"), std::string::npos) << f;
    const std::string g = problems(s, "[[galaxy]]\nname = \"b\"\nvisible = \"data/a.png\"\nrenders = 3\n");
    EXPECT_NE(g.find("galaxy 'b': key 'renders': must be a table"), std::string::npos) << g;
}

TEST(Catalog, TomlSyntaxErrorNamesTheLine)
{
    Scratch s("syntax");
    const std::string e = problems(s, "[[galaxy]]\nname = \"a\"\nvisible = data/a.png\n");
    EXPECT_NE(e.find("cat.toml:3:"), std::string::npos) << e;
    EXPECT_NE(e.find("not valid TOML"), std::string::npos) << e;
}

TEST(Catalog, ResumeKeysFollowFileContentsAndOptions)
{
    Scratch s("keys");
    const std::string base = "[[galaxy]]\nname = \"a\"\nvisible = \"data/a.png\"\n";
    const auto load = [&](const std::string& extra, const std::string& renders = "") {
        return galaxy::loadCatalog(s.write(renders + base + extra));
    };
    const galaxy::Catalog c0 = load("");
    const std::string k0 = galaxy::reconKey(c0.galaxies[0]), r0 = galaxy::rendersKey(c0.galaxies[0], c0.renders);
    EXPECT_EQ(galaxy::reconKey(load("").galaxies[0]), k0);                  // deterministic
    EXPECT_NE(galaxy::reconKey(load("quality = \"draft\"\n").galaxies[0]), k0); // an option
    const galaxy::Catalog cr = load("", "[defaults.renders]\nstills = [30]\n");
    EXPECT_EQ(galaxy::reconKey(cr.galaxies[0]), k0);                      // renders do not touch the recon
    EXPECT_NE(galaxy::rendersKey(cr.galaxies[0], cr.renders), r0);
    std::ofstream(s.dir / "data/a.png") << "other pixels";                 // the same name, new contents
    EXPECT_NE(galaxy::reconKey(load("").galaxies[0]), k0);
    EXPECT_EQ(galaxy::hashText("abc"), galaxy::hashText("abc"));
    EXPECT_EQ(galaxy::hashText(""), "cbf29ce484222325"); // FNV-1a 64 offset basis: the empty input
    EXPECT_EQ(galaxy::hashText("a"), "af63dc4c8601ec8c"); // FNV-1a 64 of "a" (published test vector)
}
