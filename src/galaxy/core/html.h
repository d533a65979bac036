#pragma once
// Text for an HTML page (report.html, a batch's index.html): every string that comes from the user (a file name, a
// galaxy name, a message quoting either) goes through htmlEscape, in element text and in attribute values alike,
// so that a file named "<img src=x onerror=alert(1)>.png" shows as that name and never runs.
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

} // namespace galaxy
