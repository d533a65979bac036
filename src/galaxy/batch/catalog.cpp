// The batch catalogue: TOML through toml++, validated as a whole before any work (catalog.h).
#include "galaxy/batch/catalog.h"

#include "galaxy/core/error.h"
#include "galaxy/core/nearest_name.h"
#include "galaxy/path/camera_path.h"
#include "galaxy/recon/recon_limits.h"

#include <toml++/toml.h>

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <set>
#include <sstream>

namespace galaxy {

namespace fs = std::filesystem;

namespace {

// Every problem found, one line each: "<where>: key '<key>': <what>".
struct Problems {
    std::vector<std::string> lines;
    void add(const std::string& where, const std::string& key, const std::string& what)
    {
        lines.push_back(where + (key.empty() ? "" : ": key '" + key + "'") + ": " + what);
    }
};

// The spec of a key outside the recon options (the renders' keys): its kind and range or choices.
CatalogKey renderKey(const std::string& name, CatalogValue kind, double lo, double hi, const std::vector<std::string>& choices = {})
{
    CatalogKey k;
    k.name = name;
    k.kind = kind;
    k.lo = lo, k.hi = hi;
    k.choices = choices;
    return k;
}

std::string numberText(double v)
{
    if (v == std::floor(v) && std::abs(v) < 1e15) return std::to_string(std::int64_t(v));
    char buf[64];
    const auto r = std::to_chars(buf, buf + sizeof buf, v);
    return std::string(buf, r.ptr);
}

std::string typeName(const toml::node& n)
{
    if (n.is_string()) return "a string";
    if (n.is_integer()) return "an integer";
    if (n.is_floating_point()) return "a number";
    if (n.is_boolean()) return "a boolean";
    if (n.is_array()) return "an array";
    if (n.is_table()) return "a table";
    return "a date or time";
}

std::string rangeText(const CatalogKey& k)
{
    std::string s = k.lo_open ? "(" : "[";
    s += std::isinf(k.lo) ? "-inf" : numberText(k.lo);
    s += ", ";
    s += std::isinf(k.hi) ? "inf" : numberText(k.hi);
    return s + (k.hi_open || std::isinf(k.hi) ? ")" : "]");
}

bool inRange(const CatalogKey& k, double v)
{
    if (!std::isfinite(v)) return false;
    if (k.lo_open ? !(v > k.lo) : !(v >= k.lo)) return false;
    return k.hi_open ? v < k.hi : v <= k.hi;
}

// One number of key k (an integer when k is Integer); nullopt after reporting the problem.
std::optional<double> numberOf(const CatalogKey& k, const toml::node& n, bool integer, Problems& p, const std::string& where)
{
    if (integer && !n.is_integer()) {
        p.add(where, k.name, "must be an integer, got " + typeName(n));
        return std::nullopt;
    }
    if (!n.is_number()) {
        p.add(where, k.name, "must be a number, got " + typeName(n));
        return std::nullopt;
    }
    const double v = n.is_integer() ? double(*n.value<std::int64_t>()) : *n.value<double>();
    if (!inRange(k, v)) {
        p.add(where, k.name, numberText(v) + " is out of range " + rangeText(k));
        return std::nullopt;
    }
    return v;
}

std::optional<std::string> textOf(const CatalogKey& k, const toml::node& n, Problems& p, const std::string& where)
{
    if (!n.is_string()) {
        p.add(where, k.name, "must be a string, got " + typeName(n));
        return std::nullopt;
    }
    const std::string s = *n.value<std::string>();
    if (k.choices.empty() || std::find(k.choices.begin(), k.choices.end(), s) != k.choices.end()) return s;
    std::string list;
    for (const auto& c : k.choices) list += (list.empty() ? "" : ", ") + c;
    p.add(where, k.name, "'" + s + "' is not one of " + list);
    return std::nullopt;
}

// An existing file named relative to the catalogue's folder (absolute afterwards).
std::optional<std::string> fileOf(const std::string& key, const toml::node& n, const fs::path& base, Problems& p,
                                  const std::string& where)
{
    if (!n.is_string() || n.value<std::string>()->empty()) {
        p.add(where, key, "must be a file name (a string), got " + typeName(n));
        return std::nullopt;
    }
    const std::string given = *n.value<std::string>();
    const fs::path f = fs::absolute(base / given).lexically_normal();
    std::error_code ec;
    if (!fs::is_regular_file(f, ec)) {
        p.add(where, key, given + ": " + (fs::exists(f, ec) ? "not a regular file" : "no such file"));
        return std::nullopt;
    }
    return f.string();
}

// The recon arguments for one key's value: {} for a false flag; nullopt after reporting a problem.
std::optional<std::vector<std::string>> reconArgs(const CatalogKey& k, const toml::node& n, const fs::path& base,
                                                   Problems& p, const std::string& where)
{
    const std::string flag = "--" + k.name;
    switch (k.kind) {
    case CatalogValue::Flag:
        if (!n.is_boolean()) {
            p.add(where, k.name, "must be true or false, got " + typeName(n));
            return std::nullopt;
        }
        return *n.value<bool>() ? std::vector<std::string>{flag} : std::vector<std::string>{};
    case CatalogValue::Integer:
    case CatalogValue::Number: {
        const auto v = numberOf(k, n, k.kind == CatalogValue::Integer, p, where);
        if (!v) return std::nullopt;
        if (k.even && std::int64_t(*v) % 2) {
            p.add(where, k.name, "must be even, got " + numberText(*v));
            return std::nullopt;
        }
        // An integer goes on as the file's own digits: through a double, a seed of 123456789012345678 became ...680.
        if (k.kind == CatalogValue::Integer) return std::vector<std::string>{flag, std::to_string(*n.value<std::int64_t>())};
        return std::vector<std::string>{flag, numberText(*v)};
    }
    case CatalogValue::Text: {
        const auto s = textOf(k, n, p, where);
        if (!s) return std::nullopt;
        return std::vector<std::string>{flag, *s};
    }
    case CatalogValue::Path: {
        const auto f = fileOf(k.name, n, base, p, where);
        if (!f) return std::nullopt;
        return std::vector<std::string>{flag, *f};
    }
    case CatalogValue::NumberList:
    case CatalogValue::Centre: {
        const toml::array* a = n.as_array();
        const bool centre = k.kind == CatalogValue::Centre;
        if (!a || a->empty() || (centre && a->size() != 2)) {
            p.add(where, k.name, centre ? "must be [X, Y] (input pixels)" : "must be an array of numbers");
            return std::nullopt;
        }
        std::string joined;
        for (const toml::node& e : *a) {
            const auto v = numberOf(k, e, false, p, where);
            if (!v) return std::nullopt;
            joined += (joined.empty() ? "" : ",") + numberText(*v);
        }
        return std::vector<std::string>{flag, joined};
    }
    }
    return std::nullopt;
}

// "; did you mean 'inclination'?" for the nearest known key within 3 edits, else "".
std::string suggestion(const std::string& key, std::vector<std::string> known)
{
    for (const auto& k : catalogReconKeys()) known.push_back(k.name);
    const std::string best = nearestName(key, known);
    return best.empty() ? "" : "; did you mean '" + best + "'?";
}

const CatalogKey* findKey(const std::string& name)
{
    for (const CatalogKey& k : catalogReconKeys())
        if (k.name == name) return &k;
    return nullptr;
}

using ReconValues = std::map<std::string, std::vector<std::string>>; // key -> its arguments

// The recon options of one table ([defaults] or a [[galaxy]]); other keys go to `rest`.
ReconValues reconValues(const toml::table& t, const fs::path& base, Problems& p, const std::string& where,
                        std::vector<std::string>& rest)
{
    ReconValues out;
    for (auto&& [key, node] : t) {
        const std::string name(key.str());
        const CatalogKey* k = findKey(name);
        if (!k) {
            rest.push_back(name);
            continue;
        }
        if (auto a = reconArgs(*k, node, base, p, where)) out[name] = *a;
    }
    return out;
}

// The recon flags in the table's order (canonical, for the resume key).
std::vector<std::string> flatten(const ReconValues& v)
{
    std::vector<std::string> args;
    for (const CatalogKey& k : catalogReconKeys()) {
        const auto it = v.find(k.name);
        if (it != v.end()) args.insert(args.end(), it->second.begin(), it->second.end());
    }
    return args;
}

std::optional<int> intIn(const toml::node& n, const std::string& key, int lo, int hi, Problems& p, const std::string& where)
{
    const CatalogKey k = renderKey(key, CatalogValue::Integer, double(lo), double(hi));
    const auto v = numberOf(k, n, true, p, where);
    return v ? std::optional<int>(int(*v)) : std::nullopt;
}

void readRenderSize(const toml::node& n, RenderPlan& r, Problems& p, const std::string& where)
{
    const toml::array* a = n.as_array();
    if (!a || a->size() != 2) {
        p.add(where, "flyby-size", "must be [WIDTH, HEIGHT]");
        return;
    }
    const auto w = intIn(*a->get(0), "flyby-size", 8, 16384, p, where), h = intIn(*a->get(1), "flyby-size", 8, 16384, p, where);
    if (w && h) r.flyby_width = *w, r.flyby_height = *h;
}

void readStills(const toml::node& n, RenderPlan& r, Problems& p, const std::string& where)
{
    const toml::array* a = n.as_array();
    if (!a) {
        p.add(where, "stills", "must be an array of inclinations (degrees)");
        return;
    }
    const CatalogKey k = renderKey("stills", CatalogValue::Number, 0, 180);
    for (const toml::node& e : *a)
        if (auto v = numberOf(k, e, false, p, where)) r.stills.push_back(*v);
}

// A renders table: `base` (the defaults' plan, or nothing) with the table's keys replaced.
RenderPlan readRenders(const toml::table& t, RenderPlan r, Problems& p, const std::string& where)
{
    const bool hadFlyby = r.hasFlyby();
    for (auto&& [key, node] : t) {
        const std::string name(key.str());
        if (name == "stills") r.stills.clear(), readStills(node, r, p, where);
        else if (name == "still-size") r.still_size = intIn(node, name, 8, 16384, p, where).value_or(r.still_size);
        else if (name == "frames") r.frames = intIn(node, name, 1, 1000000, p, where).value_or(r.frames);
        else if (name == "flyby-size") readRenderSize(node, r, p, where);
        else if (name == "dome") r.dome = intIn(node, name, 0, 16384, p, where).value_or(r.dome);
        else if (name == "chunk") r.chunk = intIn(node, name, 1, 1000000, p, where).value_or(r.chunk);
        else if (name == "flyby") {
            std::vector<std::string> choices = presetNames();
            choices.push_back("none");
            const CatalogKey k = renderKey(name, CatalogValue::Text, 0, 0, choices);
            r.flyby = textOf(k, node, p, where).value_or(r.flyby);
            if (r.flyby == "none") r.flyby.clear(), r.frames = 0;
        } else {
            p.add(where, name, "unknown key (stills, still-size, flyby, frames, flyby-size, dome, chunk)");
        }
    }
    if (!r.flyby.empty() && r.frames == 0 && !t.contains("frames"))
        p.add(where, "frames", "missing: a fly-by needs its number of frames");
    if (r.flyby.empty() && t.contains("frames") && !hadFlyby) p.add(where, "flyby", "missing: frames without a fly-by preset");
    if (r.dome > 0 && r.dome < 8) p.add(where, "dome", std::to_string(r.dome) + " is out of range [8, 16384] (0: no domemaster)");
    return r;
}

bool validName(const std::string& s)
{
    // The batch folder's own entries: a galaxy folder of one of these names would be written over them (or they
    // over it). Case-insensitive, as a folder on a case-insensitive file system would collide.
    static const std::set<std::string> reserved{"status", "logs", "slurm", "summary.json", "plan.json", "index.html", "jobs.json"};
    std::string lower(s);
    for (char& c : lower) c = char(std::tolower(static_cast<unsigned char>(c)));
    if (reserved.count(lower)) return false;
    if (s.empty() || s.size() > 100 || s[0] == '.' || s[0] == '-' || reserved.count(s)) return false;
    for (const unsigned char c : s)
        if (!std::isalnum(c) && c != '.' && c != '_' && c != '-') return false;
    return true;
}

// The galaxy-only keys: name (checked by the caller), visible, stars, dust.
void readInputs(const toml::table& t, const fs::path& base, CatalogGalaxy& g, Problems& p, const std::string& where)
{
    if (const toml::node* v = t.get("visible")) g.visible = fileOf("visible", *v, base, p, where).value_or("");
    else p.add(where, "visible", "missing (the visible-light image)");
    if (const toml::node* v = t.get("stars")) g.stars = fileOf("stars", *v, base, p, where).value_or("");
    if (const toml::node* v = t.get("dust")) {
        if (const toml::array* a = v->as_array()) {
            for (const toml::node& e : *a)
                if (auto f = fileOf("dust", e, base, p, where)) g.dust.push_back(*f);
        } else if (auto f = fileOf("dust", *v, base, p, where)) {
            g.dust.push_back(*f);
        }
    }
}

CatalogGalaxy readGalaxy(const toml::table& t, size_t index, const ReconValues& defaults, const RenderPlan& renders,
                         const fs::path& base, Problems& p)
{
    CatalogGalaxy g;
    std::string where = "galaxy #" + std::to_string(index + 1);
    if (const toml::node* n = t.get("name"); n && n->is_string()) {
        g.name = *n->value<std::string>();
        if (validName(g.name)) where = "galaxy '" + g.name + "'";
        else p.add(where, "name", "'" + g.name + "' is not a usable folder name (letters, digits, '.', '_', '-'; not status, logs, "
                                    "slurm, summary.json, plan.json, index.html or jobs.json, which the batch folder holds)");
    } else {
        p.add(where, "name", n ? "must be a string, got " + typeName(*n) : "missing");
    }
    std::vector<std::string> rest;
    ReconValues v = reconValues(t, base, p, where, rest);
    g.renders = renders;
    for (const std::string& k : rest) {
        if (k == "renders") {
            if (const toml::table* r = t.get(k)->as_table()) g.renders = readRenders(*r, renders, p, where + " renders");
            else p.add(where, k, "must be a table ([galaxy.renders] after the galaxy's [[galaxy]])");
        } else if (k != "name" && k != "visible" && k != "stars" && k != "dust") {
            p.add(where, k, "unknown key (not a recon option" + suggestion(k, {"name", "visible", "stars", "dust", "renders"}) + ")");
        }
    }
    readInputs(t, base, g, p, where);
    ReconValues merged = defaults;
    for (auto& [k, a] : v) merged[k] = a;
    g.recon_args = flatten(merged);
    const auto w = merged.find("dust-weights");
    if (w != merged.end() && std::count(w->second[1].begin(), w->second[1].end(), ',') + 1 != std::ptrdiff_t(g.dust.size()))
        p.add(where, "dust-weights", "needs one weight per dust image (" + std::to_string(g.dust.size()) + ")");
    return g;
}

toml::table parseToml(const std::string& path)
{
    std::ifstream in(path, std::ios::binary);
    if (!in) throw IoError(path, "cannot read the catalogue");
    std::stringstream text;
    text << in.rdbuf();
    try {
        return toml::parse(text.str(), path);
    } catch (const toml::parse_error& e) {
        throw InputError(path + ":" + std::to_string(e.source().begin.line) + ":" + std::to_string(e.source().begin.column) +
                         ": not valid TOML: " + std::string(e.description()));
    }
}

// The [defaults] table: recon options and the renders.
ReconValues readDefaults(const toml::table& root, const fs::path& base, Catalog& c, Problems& p)
{
    const toml::node* d = root.get("defaults");
    if (!d) return {};
    const toml::table* t = d->as_table();
    if (!t) {
        p.add("[defaults]", "", "must be a table");
        return {};
    }
    std::vector<std::string> rest;
    ReconValues v = reconValues(*t, base, p, "[defaults]", rest);
    for (const std::string& k : rest) {
        if (k == "renders" && (*t)[k].is_table()) c.renders = readRenders(*(*t)[k].as_table(), {}, p, "[defaults.renders]");
        else if (k == "name" || k == "visible" || k == "stars" || k == "dust") p.add("[defaults]", k, "belongs in a [[galaxy]] table");
        else p.add("[defaults]", k, "unknown key (not a recon option or 'renders'" + suggestion(k, {"renders"}) + ")");
    }
    return v;
}

} // namespace

std::string RenderPlan::describe() const
{
    std::ostringstream s;
    s << "stills";
    for (double v : stills) s << " " << numberText(v);
    s << "; still-size " << still_size << "; flyby " << flyby << " frames " << frames << " size " << flyby_width << "x"
      << flyby_height << " dome " << dome;
    return s.str(); // chunk is how the work is split, not what it makes
}

const std::vector<CatalogKey>& catalogReconKeys() { return reconOptionTable(); }

Catalog loadCatalog(const std::string& path)
{
    const toml::table root = parseToml(path);
    const fs::path base = fs::absolute(path).parent_path();
    Catalog c;
    c.path = fs::absolute(path).lexically_normal().string();
    Problems p;
    for (auto&& [key, node] : root)
        if (key.str() != "defaults" && key.str() != "galaxy") p.add("top level", std::string(key.str()), "unknown key ([defaults] or [[galaxy]])");
    const ReconValues defaults = readDefaults(root, base, c, p);
    const toml::array* list = root["galaxy"].as_array();
    if (!list || list->empty()) p.add("top level", "galaxy", "no [[galaxy]] tables");
    std::map<std::string, size_t> seen;
    for (size_t i = 0; list && i < list->size(); ++i) {
        const toml::table* t = list->get(i)->as_table();
        if (!t) {
            p.add("galaxy #" + std::to_string(i + 1), "", "must be a table ([[galaxy]])");
            continue;
        }
        CatalogGalaxy g = readGalaxy(*t, i, defaults, c.renders, base, p);
        if (!g.name.empty() && !seen.emplace(g.name, i).second)
            p.add("galaxy '" + g.name + "'", "name", "duplicate name (galaxies #" + std::to_string(seen[g.name] + 1) + " and #" +
                                                         std::to_string(i + 1) + ")");
        c.galaxies.push_back(std::move(g));
    }
    if (p.lines.empty()) return c;
    std::string msg = path + ": " + std::to_string(p.lines.size()) + (p.lines.size() == 1 ? " problem" : " problems") + ", nothing done:";
    for (const auto& l : p.lines) msg += "\n  " + l;
    throw InputError(msg);
}

std::string hashText(const std::string& text) { return hashFiles({}, text); }

std::string hashFiles(const std::vector<std::string>& files, const std::string& text)
{
    std::uint64_t h = 0xcbf29ce484222325ull; // FNV-1a 64: offset basis, prime 0x100000001b3
    const auto mix = [&h](const char* d, size_t n) {
        for (size_t i = 0; i < n; ++i) h = (h ^ std::uint64_t(static_cast<unsigned char>(d[i]))) * 0x100000001b3ull;
    };
    mix(text.data(), text.size());
    std::vector<char> buf(1 << 20);
    for (const std::string& f : files) {
        std::ifstream in(f, std::ios::binary);
        if (!in) throw IoError(f, "cannot read");
        while (in.read(buf.data(), std::streamsize(buf.size())) || in.gcount() > 0) mix(buf.data(), size_t(in.gcount()));
        mix("\0", 1);
    }
    char out[17];
    std::snprintf(out, sizeof out, "%016llx", static_cast<unsigned long long>(h));
    return out;
}

std::string reconKey(const CatalogGalaxy& g)
{
    std::vector<std::string> files{g.visible};
    if (!g.stars.empty()) files.push_back(g.stars);
    files.insert(files.end(), g.dust.begin(), g.dust.end());
    std::string text = std::string("galaxyvdb ") + GALAXYVDB_VERSION + "; stars " + (g.stars.empty() ? "no" : "yes") +
                       "; dust " + std::to_string(g.dust.size()) + ";";
    for (const std::string& a : g.recon_args) text += " " + a;
    return hashFiles(files, text);
}

std::string rendersKey(const CatalogGalaxy& g, const RenderPlan& r) { return hashText(reconKey(g) + "; " + r.describe()); }

} // namespace galaxy
