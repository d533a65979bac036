// recon's option table (recon_options.h): what each argument sets, and the errors for bad ones.
#include "galaxy/batch/catalog.h"
#include "galaxy/core/error.h"
#include "galaxy/recon/recon_options.h"

#include <gtest/gtest.h>

#include <set>

using namespace galaxy;

TEST(ReconOptions, ArgumentsSetTheLibrarysOptions)
{
    const ReconRequest r = parseReconArgs({"--quality", "draft", "--pa", "-20", "--inclination", "35", "--center", "10.5,-3",
                                           "--dust-weights", "1,0.5", "--keep-stars", "--float-grids", "--moments", "isophote",
                                           "--depth", "64", "--seed", "123456789012345678", "--distance-mpc", "3.6"});
    EXPECT_EQ(r.recon.quality, Quality::Draft);
    const DeprojectOptions& dp = r.recon.preprocess.deproject;
    ASSERT_TRUE(dp.pa_deg.has_value());
    EXPECT_EQ(*dp.pa_deg, -20.0); // given, so not "unset" (the library wraps it to 160)
    EXPECT_EQ(*dp.inclination_deg, 35.0);
    ASSERT_TRUE(dp.centre.has_value());
    EXPECT_EQ((*dp.centre)[0], 10.5);
    EXPECT_EQ((*dp.centre)[1], -3.0);
    EXPECT_EQ(r.recon.dust_weights, (std::vector<double>{1.0, 0.5}));
    EXPECT_FALSE(r.recon.preprocess.remove_stars);
    EXPECT_TRUE(r.float_grids);
    EXPECT_TRUE(r.recon.preprocess.moments.isophote);
    EXPECT_FALSE(r.recon.preprocess.ellipse_geometry);
    EXPECT_EQ(r.recon.depth, 64);
    EXPECT_EQ(r.recon.shape.seed, 123456789012345678ull); // all digits, not through a double
    EXPECT_EQ(*r.recon.distance_mpc, 3.6);
    // Nothing given: the library's defaults, and no override.
    const ReconRequest none = parseReconArgs({});
    EXPECT_FALSE(none.recon.preprocess.deproject.pa_deg.has_value());
    EXPECT_EQ(none.recon.quality, ReconOptions{}.quality);
    EXPECT_TRUE(none.recon.preprocess.ellipse_geometry);
}

TEST(ReconOptions, BadArgumentsNameTheFlag)
{
    const auto message = [](const std::vector<std::string>& a) {
        try {
            parseReconArgs(a);
        } catch (const InputError& e) {
            return std::string(e.what());
        }
        return std::string("no error");
    };
    EXPECT_NE(message({"--albedo", "0.6x"}).find("--albedo expects a number, got '0.6x'"), std::string::npos);
    EXPECT_NE(message({"--map-res", "1.5"}).find("--map-res expects an integer"), std::string::npos);
    EXPECT_NE(message({"--center", "3"}).find("--center expects X,Y"), std::string::npos);
    EXPECT_NE(message({"--quality"}).find("--quality needs a value"), std::string::npos);
    EXPECT_NE(message({"--nosuch", "1"}).find("'--nosuch' is not a recon option"), std::string::npos);
    EXPECT_NE(message({"--moments", "mean"}).find("--moments must be"), std::string::npos);
}

TEST(ReconOptions, TheCatalogueReadsTheSameTable)
{
    // One table: every catalogue key is a table entry and the other way round, with the same ranges.
    std::set<std::string> table, keys;
    for (const OptionSpec& s : reconOptionTable()) table.insert(s.name);
    for (const CatalogKey& k : catalogReconKeys()) keys.insert(k.name);
    EXPECT_EQ(table, keys);
    EXPECT_EQ(&catalogReconKeys(), &reconOptionTable());
    const OptionSpec* depth = findReconOption("depth");
    ASSERT_NE(depth, nullptr);
    EXPECT_TRUE(depth->even);
    EXPECT_EQ(findReconOption("output"), nullptr); // the CLI's own flags are not in it
}
