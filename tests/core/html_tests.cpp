// Text for HTML pages (galaxy/core/html.h): the escapes against what Python's standard library writes for the same
// strings (html.escape and urllib.parse.quote(s, safe=""), run once by hand; their outputs are the expected strings).
#include "galaxy/core/html.h"

#include <gtest/gtest.h>

#include <string>

using galaxy::htmlEscape;
using galaxy::urlPathEscape;

TEST(Html, EscapesTheFiveMarkupCharacters)
{
    EXPECT_EQ(htmlEscape("<img src=x onerror=alert(1)>.png"), "&lt;img src=x onerror=alert(1)&gt;.png");
    EXPECT_EQ(htmlEscape("a \"b\" & 'c'"), "a &quot;b&quot; &amp; &#39;c&#39;");
    EXPECT_EQ(htmlEscape("plain-name_1.png"), "plain-name_1.png");
}

TEST(Html, PercentEncodesAFileNameAsPythonsQuoteWithNothingSafe)
{
    EXPECT_EQ(urlPathEscape("a \"b\" $(touch pwned) <i>?.png"), "a%20%22b%22%20%24%28touch%20pwned%29%20%3Ci%3E%3F.png");
    EXPECT_EQ(urlPathEscape("M51 \xC3\xA9#1.png"), "M51%20%C3%A9%231.png"); // UTF-8 bytes one by one
    EXPECT_EQ(urlPathEscape("javascript:alert(1)"), "javascript%3Aalert%281%29"); // never a scheme
    EXPECT_EQ(urlPathEscape("~a-b_c.d"), "~a-b_c.d");                            // the unreserved characters stay
    EXPECT_EQ(urlPathEscape("100%/x"), "100%25%2Fx");                            // never another folder
    std::string controls;
    for (int c = 1; c < 32; ++c) controls += char(c);
    controls += '\x7f';
    EXPECT_EQ(urlPathEscape(controls), "%01%02%03%04%05%06%07%08%09%0A%0B%0C%0D%0E%0F%10%11%12%13%14%15%16%17%18%19%1A%1B%1C%1D%1E%1F%7F");
    EXPECT_EQ(urlPathEscape(""), "");
}
