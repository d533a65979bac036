#pragma once
// Text for an HTML page (report.html, a batch's index.html): every string that comes from the user (a file name, a
// galaxy name, a message quoting either) goes through htmlEscape, in element text and in attribute values alike,
// so that a file named "<img src=x onerror=alert(1)>.png" shows as that name and never runs. A link or an image's
// source made from a file name is percent-encoded first (urlPathEscape), so that "a #1?.png" links to itself.
#include <string>

namespace galaxy {

/// `s` with & < > " ' replaced by their character references: safe as element text and inside an attribute value
/// quoted with either ' or ".
inline std::string htmlEscape(const std::string& s)
{
    std::string o;
    o.reserve(s.size());
    for (const char c : s) {
        switch (c) {
        case '&': o += "&amp;"; break;
        case '<': o += "&lt;"; break;
        case '>': o += "&gt;"; break;
        case '"': o += "&quot;"; break;
        case '\'': o += "&#39;"; break;
        default: o += c;
        }
    }
    return o;
}

/// `s` (one path segment, UTF-8) percent-encoded: every byte but RFC 3986's unreserved A-Z a-z 0-9 - . _ ~ as %XX
/// (upper-case hex), as Python's urllib.parse.quote(s, safe="") writes it; never a scheme ("javascript:" becomes
/// "javascript%3A"), a query, a fragment or another folder.
inline std::string urlPathEscape(const std::string& s)
{
    static const char* hex = "0123456789ABCDEF";
    std::string o;
    for (const char ch : s) {
        const unsigned char c = static_cast<unsigned char>(ch);
        if ((c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '-' || c == '.' || c == '_' || c == '~')
            o += ch;
        else
            o += {'%', hex[c >> 4], hex[c & 15]};
    }
    return o;
}

} // namespace galaxy
