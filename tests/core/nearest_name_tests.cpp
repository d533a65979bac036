// "Did you mean" (galaxy/core/nearest_name.h): Levenshtein distances counted by hand.
#include "galaxy/core/nearest_name.h"

#include <gtest/gtest.h>

using galaxy::editDistance;
using galaxy::nearestName;

TEST(NearestName, EditDistanceCountsInsertionsDeletionsAndSubstitutions)
{
    EXPECT_EQ(editDistance("", ""), 0u);
    EXPECT_EQ(editDistance("abc", ""), 3u);
    EXPECT_EQ(editDistance("kitten", "sitting"), 3u); // k->s, e->i, +g
    EXPECT_EQ(editDistance("flaw", "lawn"), 2u);      // -f, +n
    EXPECT_EQ(editDistance("step", "step"), 0u);
}

TEST(NearestName, SuggestsTheFirstNearestWithinThreeEdits)
{
    EXPECT_EQ(nearestName("inclinaton", {"azimuth", "inclination"}), "inclination");
    EXPECT_EQ(nearestName("tmin", {"t_min", "tmax"}), "t_min"); // both 1 edit: the first
    EXPECT_EQ(nearestName("resolution", {"fps", "frames"}), "");
    EXPECT_EQ(nearestName("abcd", {"wxyz"}, 4), "wxyz");
    EXPECT_EQ(nearestName("abcd", {"wxyz"}), ""); // 4 edits
}
