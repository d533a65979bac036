// galaxyvdb geometry: pre-processing alone (sky, stars, segmentation, centre, PA, inclination, outer radius, the
// cues and which decided), the same code recon runs (0.3-0.7 s on 2 cores for the 256^2 and 512^2 real photographs: README).
// Several images go through one process, which opens OpenImageIO's module (a quarter of a second) once for all, two at
// a time where their peaks (estimated from their headers) fit in the memory available together.
#include "commands.h"

#include "galaxy/core/atomic_dir.h"
#include "galaxy/core/atomic_file.h"
#include "galaxy/core/error.h"
#include "galaxy/core/memory.h"
#include "galaxy/preprocess/preprocess.h"
#include "galaxy/recon/fit_json.h"
#include "galaxy/recon/geometry_sheet.h"

#include <sys/stat.h>
#include <tbb/parallel_pipeline.h>

#include <atomic>
#include <cctype>
#include <cmath>
#include <chrono>
#include <cstdarg>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <utility>
#include <vector>

namespace galaxyvdb {

namespace {

struct GeometryCliOptions {
    std::vector<std::string> images;
    std::string figure, colorspace, ocio;
    double q0 = 0.2, maxIncl = 75.0;
    bool json = false, keepStars = false, noSymmetry = false, quiet = false, force = false;
};

// printf onto the end of `out`.
__attribute__((format(printf, 2, 3))) void add(std::string& out, const char* format, ...)
{
    va_list args, again;
    va_start(args, format);
    va_copy(again, args);
    const int n = std::vsnprintf(nullptr, 0, format, args);
    va_end(args);
    if (n > 0) {
        const size_t at = out.size();
        out.resize(at + size_t(n) + 1);
        std::vsnprintf(out.data() + at, size_t(n) + 1, format, again);
        out.resize(at + size_t(n));
    }
    va_end(again);
}

// The one-paragraph summary (stdout without --json).
std::string summary(const std::string& image, const galaxy::ReconReport::Deprojection& d, double seconds)
{
    std::string s;
    add(s, "%s: inclination %.1f +- %.1f deg, PA %.1f +- %.1f deg (image axes), axis ratio %.3f, centre (%.1f, %.1f) px\n",
        image.c_str(), d.inclination_deg, d.uncertainty.inclination_deg, d.position_angle_deg,
        d.uncertainty.position_angle_deg, d.axis_ratio, d.centre_px[0], d.centre_px[1]);
    if (std::isfinite(d.position_angle_east_of_north_deg))
        add(s, "  on the sky (the file's WCS): PA %.1f deg east of north\n", d.position_angle_east_of_north_deg);
    add(s, "  decided by: %s; outer isophote %.1f px, map radius %.1f px, %d companion(s) masked, %zu star(s) removed\n",
        d.geometry_cue.empty() ? d.geometry_method.c_str() : d.geometry_cue.c_str(), d.outer_isophote_px,
        d.crop_radius_px, d.companions_masked, d.stars_removed);
    if (d.nucleus_shift_px > 0.0)
        add(s, "  centre: the nucleus, %.1f px from the isophote ellipses' median centre\n", d.nucleus_shift_px);
    if (d.crowded_field)
        add(s, "  a crowded star field: stars outlined downhill, %zu compact source(s) kept as the galaxy's for their group; "
               "stellar locus slope %.3f with the tint\n",
            d.stars_kept_in_groups, d.stellar_locus_slope);
    if (d.sources_kept_for_colour > 0)
        add(s, "  %zu compact source(s) kept for their colour (off the stellar locus: HII knots)\n", d.sources_kept_for_colour);
    for (const auto& c : d.cues)
        if (c.ok)
            add(s, "  cue %-16s PA %6.1f deg, axis ratio %.3f, inclination %5.1f deg  (%s)\n", c.name.c_str(), c.pa_deg,
                c.axis_ratio, galaxy::inclinationFromAxisRatio(c.axis_ratio, d.q0), c.detail.c_str());
    if (d.bar.found)
        add(s, "  bar: ellipticity %.2f at %.1f px, PA %.1f deg, ends near %.1f px\n", d.bar.ellipticity, d.bar.radius_px,
            d.bar.pa_deg, d.bar.end_px);
    for (const auto& n : d.notes) add(s, "  note: %s\n", n.c_str());
    add(s, "  %.2f s\n", seconds);
    return s;
}

// One image measured: what is printed for it (the JSON object, indented by `indent`, or the summary), or the error.
struct Measured {
    std::string text, error;
    galaxy::ReconReport::Deprojection deprojection;
    double seconds = 0.0;
};

// Measures `image`, writing its figure to `figure` when that is not empty. Throws galaxy errors.
Measured measure(const GeometryCliOptions& o, const std::string& image, const std::string& figure, int indent)
{
    const auto t0 = std::chrono::steady_clock::now();
    galaxy::InputOptions in;
    in.colorspace = o.colorspace;
    in.config = o.ocio;
    // Refused before the picture is read when the stage cannot finish in the memory left (not killed half-way).
    galaxy::requireGeometryMemory(image, "the geometry of");
    const galaxy::Band band = galaxy::readBand(image, in);
    galaxy::PreprocessOptions p;
    p.remove_stars = !o.keepStars;
    p.segment.cues.symmetry = !o.noSymmetry;
    p.deproject.q0 = o.q0;
    // Measure, never refuse: the limit is reported (an edge-on galaxy is measured as such), recon refuses it.
    p.deproject.max_inclination_deg = 90.0;
    p.deproject.resample = false; // the face-on pixels are recon's: no cue, report or figure reads them
    const galaxy::Preprocessed pre = galaxy::preprocess(band, p);
    galaxy::ReconReport::Deprojection d = galaxy::deprojectionReport(p, pre, 0);
    Measured m;
    m.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (d.inclination_deg > o.maxIncl)
        d.notes.push_back("inclination " + std::to_string(d.inclination_deg).substr(0, 4) + " deg is beyond " +
                          std::to_string(o.maxIncl).substr(0, 4) + " deg: recon refuses to de-project it (--max-inclination)");
    if (!figure.empty()) {
        galaxy::DisplayOptions disp;
        disp.config = o.ocio;
        const galaxy::ImageRGB fig = galaxy::geometryFigure(band, pre, disp);
        galaxy::writeQuantized(figure, fig.width, fig.height, 3, fig.data, 8);
    }
    if (o.json) {
        nlohmann::json j = galaxy::toJson(d);
        j["input"] = image;
        j["beyond_max_inclination"] = d.inclination_deg > o.maxIncl;
        j["max_inclination_deg"] = o.maxIncl;
        j["seconds"] = m.seconds;
        m.text = j.dump(2);
        if (indent > 0) { // an element of the array: every line indented
            const std::string pad(size_t(indent), ' ');
            std::string t = pad;
            for (char ch : m.text) t += ch == '\n' ? "\n" + pad : std::string(1, ch);
            m.text = t;
        }
    } else {
        m.text = summary(image, d, m.seconds);
    }
    m.deprojection = std::move(d);
    return m;
}

// Refuses, before any work, an output that is one of the inputs (the same file, by device and inode): a figure named
// after its photograph in the photograph's own folder (`geometry photos/*.png -o photos`), or `-o m81.png` for m81.png,
// which writing would replace with the figure. With --force too.
void checkOutputsAreNotInputs(const std::vector<std::string>& inputs, const std::vector<std::string>& outputs)
{
    std::map<std::pair<dev_t, ino_t>, std::string> files;
    struct stat st{};
    for (const std::string& f : inputs)
        if (::stat(f.c_str(), &st) == 0) files.emplace(std::make_pair(st.st_dev, st.st_ino), f);
    for (const std::string& f : outputs)
        if (!f.empty() && ::stat(f.c_str(), &st) == 0)
            if (const auto it = files.find({st.st_dev, st.st_ino}); it != files.end())
                throw galaxy::InputError(f + ": writing there would replace the input " + it->second +
                                         " (nothing written; -o elsewhere)");
}

int runGeometry(const GeometryCliOptions& o)
{
    checkOutputsAreNotInputs(o.images, {o.figure});
    const Measured m = measure(o, o.images.front(), o.figure, 0);
    std::cout << m.text << (o.json ? "\n" : "") << std::flush;
    return 0;
}

// Several images, measured two at a time where their two peaks fit in the memory available (headers read first).
struct MemoryPlan {
    std::vector<std::uint64_t> peaks; ///< geometryPeakBytes; 0 for a header that cannot be read (its error comes when measured)
    std::uint64_t available = 0;
    std::vector<size_t> runs; ///< galaxy::pairedRuns
};

MemoryPlan planMemory(const std::vector<std::string>& images)
{
    MemoryPlan plan;
    for (const std::string& image : images) {
        std::uint64_t peak = 0;
        try {
            peak = galaxy::geometryPeakBytes(galaxy::readImageShape(image));
        } catch (const std::exception&) {
        }
        plan.peaks.push_back(peak);
    }
    plan.available = galaxy::availableMemory().bytes;
    plan.runs = galaxy::pairedRuns(plan.peaks, plan.available);
    return plan;
}

// Several images: figures as <folder>/<stem>.png, checked before any work (a folder, no two inputs on one name); the
// folder is made by runGeometries, after the checks.
std::vector<std::string> figurePaths(const GeometryCliOptions& o)
{
    std::vector<std::string> paths(o.images.size());
    if (o.figure.empty()) return paths;
    namespace fs = std::filesystem;
    const fs::path dir(o.figure);
    std::string ext = dir.extension().string();
    for (char& ch : ext) ch = char(std::tolower(static_cast<unsigned char>(ch)));
    if (ext == ".png" || ext == ".tif" || ext == ".tiff")
        throw galaxy::InputError(o.figure + ": with several images -o names a folder (the figures are <folder>/<name>.png), "
                                            "not a picture");
    if (fs::exists(dir) && !fs::is_directory(dir))
        throw galaxy::InputError(o.figure + ": with several images -o names a folder (the figures are <folder>/<name>.png), "
                                            "and this is a file");
    std::map<std::string, std::string> taken;
    for (size_t i = 0; i < o.images.size(); ++i) {
        const std::string name = fs::path(o.images[i]).stem().string() + ".png";
        if (const auto [it, fresh] = taken.emplace(name, o.images[i]); !fresh)
            throw galaxy::InputError(it->second + " and " + o.images[i] + " would both write their figure to " +
                                     (dir / name).string() + ": give them different names, or make the figures one at a time");
        paths[i] = (dir / name).string();
    }
    return paths;
}

// Several images: two measured at a time (each on all cores; one reads while the other computes), printed in the
// order given as each is done: with --json as one array whose failed elements are {"input", "error"}. A failed image
// is said on stderr (an error that names no image, OpenImageIO's module missing say, once for all) and the rest go
// on; the exit status is 1 if any failed. Ctrl-C stops after the images under way.
// With -o, the figures and the contact sheet <folder>/index.html (written at the end, and when stopped), into a folder
// galaxyvdb wrote or a new or empty one (another only with --force), one run at a time.
int runGeometries(const GeometryCliOptions& o)
{
    const std::vector<std::string> figures = figurePaths(o);
    std::optional<galaxy::OutputDir> outDir;
    std::optional<galaxy::DirLock> lock;
    if (!o.figure.empty()) {
        std::vector<std::string> outputs = figures;
        outputs.push_back(o.figure + "/index.html");
        checkOutputsAreNotInputs(o.images, outputs);
        outDir.emplace(o.figure, "geometry", o.force); // a folder galaxyvdb did not write is refused here
        lock.emplace(o.figure, "geometry");            // a second run into it is refused, with the first's pid
        outDir->create();
    }
    const std::atomic<bool>& stop = cancelOnSignal();
    const size_t n = o.images.size();
    std::vector<std::string> failed;
    std::set<std::string> said;
    std::vector<galaxy::GeometrySheetEntry> sheet;
    size_t next = 0, end = 0, done = 0;
    using Result = std::pair<size_t, Measured>;
    const auto take = [&](tbb::flow_control& fc) -> size_t {
        if (next == end || stop.load()) fc.stop();
        return next++;
    };
    const auto work = [&](size_t i) {
        Result r{i, {}};
        try {
            r.second = measure(o, o.images[i], figures[i], 2);
        } catch (const std::exception& e) {
            r.second.error = e.what();
        }
        return r;
    };
    const auto print = [&](const Result& r) {
        const auto& [i, m] = r;
        ++done;
        if (!m.error.empty()) {
            failed.push_back(o.images[i]);
            if (said.insert(m.error).second) std::fprintf(stderr, "galaxyvdb geometry: %s\n", m.error.c_str());
        }
        if (!o.figure.empty())
            sheet.push_back({o.images[i], m.error.empty() ? std::filesystem::path(figures[i]).filename().string() : "", m.error,
                             m.deprojection, o.maxIncl, m.seconds});
        if (o.json) {
            const std::string text = m.error.empty() ? m.text : "  " + nlohmann::json{{"input", o.images[i]}, {"error", m.error}}.dump();
            std::cout << (done > 1 ? ",\n" : "") << text << std::flush;
            if (!o.quiet && m.error.empty())
                std::fprintf(stderr, "geometry [%zu/%zu] %s: inclination %.1f deg, PA %.1f deg (%.2f s)\n", done, n,
                             o.images[i].c_str(), m.deprojection.inclination_deg, m.deprojection.position_angle_deg, m.seconds);
        } else if (m.error.empty()) {
            std::cout << m.text << std::flush;
        }
    };
    if (o.json) std::cout << "[\n" << std::flush;
    // Two images under way: 18 photographs in 3.5 s against 4.5 s one at a time (and 3.4 s three at a time) on 2 cores;
    // more would hold more pictures in memory at once for little. Two whose peaks do not fit together are not.
    const MemoryPlan plan = planMemory(o.images);
    for (size_t r = 0; r < plan.runs.size() && !stop.load(); ++r) {
        next = plan.runs[r];
        end = r + 1 < plan.runs.size() ? plan.runs[r + 1] : n;
        const bool eachFits = plan.peaks[next] <= plan.available && (next == 0 || plan.peaks[next - 1] <= plan.available);
        if (r > 0 && !o.quiet && eachFits) // one that does not fit even alone is refused with its own message
            std::fprintf(stderr, "geometry: %s and %s need about %s and %s, together more than the %s available: one after the other\n",
                         o.images[next - 1].c_str(), o.images[next].c_str(), galaxy::formatBytes(plan.peaks[next - 1]).c_str(),
                         galaxy::formatBytes(plan.peaks[next]).c_str(), galaxy::formatBytes(plan.available).c_str());
        tbb::parallel_pipeline(end - next >= 2 ? 2 : 1,
                               tbb::make_filter<void, size_t>(tbb::filter_mode::serial_in_order, take) &
                                   tbb::make_filter<size_t, Result>(tbb::filter_mode::parallel, work) &
                                   tbb::make_filter<Result, void>(tbb::filter_mode::serial_in_order, print));
    }
    if (o.json) std::cout << (done > 0 ? "\n]\n" : "]\n") << std::flush;
    if (!o.figure.empty()) galaxy::writeFileAtomically(o.figure + "/index.html", galaxy::geometrySheetHtml(sheet, n));
    if (done < n)
        throw galaxy::Cancelled("interrupted after " + std::to_string(done) + " of " + std::to_string(n) + " images; those are printed" +
                                (o.figure.empty() ? "" : ", their figures written and " + o.figure + "/index.html shows them"));
    if (failed.empty()) return 0;
    std::string list;
    for (const std::string& f : failed) list += (list.empty() ? "" : ", ") + f;
    std::fprintf(stderr, "galaxyvdb geometry: %zu of %zu images failed: %s\n", failed.size(), n, list.c_str());
    return 1;
}

} // namespace

void addGeometryCommand(CLI::App& app, Runner& run)
{
    auto o = std::make_shared<GeometryCliOptions>();
    CLI::App* c = app.add_subcommand("geometry", "Measure a galaxy's centre, PA (also east of north, from a FITS file's WCS), inclination and outer radius (recon's pre-processing alone)");
    c->add_option("images", o->images, "Visible-light image(s) (FITS, PNG, JPEG, TIFF, EXR); several are measured in one "
                                       "process, two at a time (one at a time where two would not fit in memory), printed in the order given")->required();
    c->add_flag("--json", o->json, "Print fit.json's 'deprojection' object (with the cues) instead of the summary; with several images a JSON array of them");
    c->add_option("-o,--output", o->figure, "Write the geometry figure (PNG or TIFF): ellipses, axes, bar, masks, stars; "
                                           "with several images a folder: one <name>.png each and index.html, a contact sheet of them");
    c->add_option("--q0", o->q0, "Intrinsic disk flattening for the inclination (0 = thin disk)")->capture_default_str();
    c->add_option("--max-inclination", o->maxIncl, "Report an inclination beyond this as one recon refuses (degrees)")->capture_default_str();
    c->add_flag("--keep-stars", o->keepStars, "Do not remove foreground stars");
    c->add_flag("--no-symmetry", o->noSymmetry, "The outer isophotes alone (no symmetry cue)");
    c->add_option("--colorspace", o->colorspace, "Input colour space override ('linear' or an OCIO colour space)");
    c->add_option("--ocio", o->ocio, "OCIO config (default: $OCIO, else the project's)");
    c->add_flag("-q,--quiet", o->quiet, "With several images and --json, no progress line per image on stderr");
    c->add_flag("--force", o->force, "With several images, write into a -o folder galaxyvdb did not write (files of the same names are replaced)");
    c->callback([&run, o] { run = [o] {
        if (!o->figure.empty() && o->images.size() == 1) {
            const std::string ext = o->figure.size() > 4 ? o->figure.substr(o->figure.size() - 4) : "";
            if (ext != ".png" && ext != ".tif" && o->figure.substr(o->figure.size() >= 5 ? o->figure.size() - 5 : 0) != ".tiff")
                throw galaxy::InputError(o->figure + ": the geometry figure is written as .png or .tif(f)");
        }
        if (!(o->q0 >= 0.0 && o->q0 < 1.0)) throw galaxy::InputError("--q0 must be in [0, 1), got " + std::to_string(o->q0));
        return o->images.size() == 1 ? runGeometry(*o) : runGeometries(*o);
    }; });
}

} // namespace galaxyvdb
