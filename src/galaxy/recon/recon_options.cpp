// Recon's option table (recon_options.h).
#include "galaxy/recon/recon_options.h"

#include "galaxy/core/error.h"
#include "galaxy/core/format.h"
#include "galaxy/recon/recon_limits.h"

#include <charconv>
#include <cmath>
#include <cstdint>

namespace galaxy {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

double number(const std::string& flag, const std::string& s)
{
    double v = 0.0;
    const auto r = std::from_chars(s.data(), s.data() + s.size(), v);
    if (s.empty() || r.ec != std::errc() || r.ptr != s.data() + s.size())
        throw InputError("--" + flag + " expects a number, got '" + s + "'");
    return v;
}

std::int64_t integer(const std::string& flag, const std::string& s)
{
    std::int64_t v = 0;
    const auto r = std::from_chars(s.data(), s.data() + s.size(), v);
    if (s.empty() || r.ec != std::errc() || r.ptr != s.data() + s.size())
        throw InputError("--" + flag + " expects an integer, got '" + s + "'");
    return v;
}

std::vector<double> numbers(const std::string& flag, const std::string& s)
{
    std::vector<double> out;
    size_t start = 0;
    while (true) {
        const size_t comma = s.find(',', start);
        out.push_back(number(flag, s.substr(start, comma == std::string::npos ? std::string::npos : comma - start)));
        if (comma == std::string::npos) return out;
        start = comma + 1;
    }
}

using R = ReconRequest;
using K = OptionKind;
using Set = std::function<void(R&, const std::string&)>;

OptionSpec flag(std::string name, std::string help, std::function<void(R&)> on)
{
    OptionSpec s;
    s.name = std::move(name);
    s.kind = K::Flag;
    s.help = std::move(help);
    s.set = [on](R& r, const std::string&) { on(r); };
    return s;
}

OptionSpec value(std::string name, K kind, double lo, double hi, bool loOpen, bool hiOpen, std::string help, Set set,
                 std::string def = {})
{
    OptionSpec s;
    s.name = std::move(name);
    s.kind = kind;
    s.lo = lo, s.hi = hi, s.lo_open = loOpen, s.hi_open = hiOpen;
    s.help = std::move(help);
    s.set = std::move(set);
    s.default_text = std::move(def);
    return s;
}

OptionSpec text(std::string name, K kind, std::vector<std::string> choices, std::string help, Set set, std::string def = {})
{
    OptionSpec s = value(std::move(name), kind, -kInf, kInf, false, false, std::move(help), std::move(set), std::move(def));
    s.choices = std::move(choices);
    return s;
}

std::string shown(double v) { return formatNumber(v, 6); }

// The inputs' weights and the geometry's overrides and limits.
void geometryOptions(std::vector<OptionSpec>& t, const ReconRequest& d)
{
    const DeprojectOptions& dp = d.recon.preprocess.deproject;
    t.push_back(value("dust-weights", K::NumberList, 0, kInf, true, false, "One weight per --dust image (W,W,...)",
                      [](R& r, const std::string& s) { r.recon.dust_weights = numbers("dust-weights", s); }));
    t.push_back(value("inclination", K::Number, 0, 90, false, false, "Override the measured inclination (degrees, 0 = face-on)",
                      [](R& r, const std::string& s) { r.recon.preprocess.deproject.inclination_deg = number("inclination", s); }));
    // Any angle: the library wraps it (--pa -20 is PA 160).
    t.push_back(value("pa", K::Number, -kInf, kInf, false, false, "Override the measured position angle (degrees, CCW as displayed from image +x)",
                      [](R& r, const std::string& s) { r.recon.preprocess.deproject.pa_deg = number("pa", s); }));
    t.push_back(value("center", K::Centre, -kInf, kInf, false, false, "Override the measured centre: X,Y in input pixels (column, row from the top)",
                      [](R& r, const std::string& s) {
                          const std::vector<double> v = numbers("center", s);
                          if (v.size() != 2) throw InputError("--center expects X,Y in input pixels, got '" + s + "'");
                          r.recon.preprocess.deproject.centre = std::array<double, 2>{v[0], v[1]};
                      }));
    t.push_back(value("max-inclination", K::Number, 0, 90, true, false, "Refuse to de-project beyond this inclination (degrees)",
                      [](R& r, const std::string& s) { r.recon.preprocess.deproject.max_inclination_deg = number("max-inclination", s); },
                      shown(dp.max_inclination_deg)));
    t.push_back(value("q0", K::Number, 0, 1, false, true, "Intrinsic disk flattening for the inclination (0 = thin disk)",
                      [](R& r, const std::string& s) { r.recon.preprocess.deproject.q0 = number("q0", s); }, shown(dp.q0)));
}

// long: one entry per option, in --help's order (a table, not logic; the shared ones come from the helpers above).
std::vector<OptionSpec> makeTable()
{
    const ReconRequest d; // the defaults the help shows
    std::vector<OptionSpec> t;
    geometryOptions(t, d);
    t.push_back(text("quality", K::Text, {"draft", "standard", "final"}, "draft | standard | final",
                     [](R& r, const std::string& s) { r.recon.quality = parseQuality(s); }, toString(d.recon.quality)));
    t.push_back(value("map-res", K::Integer, 8, 8192, false, false, "Dust-map texels across (default by quality: 128, 256, 512)",
                      [](R& r, const std::string& s) { r.recon.map_res = int(integer("map-res", s)); }));
    OptionSpec depth = value("depth", K::Integer, 0, kMaxShapeDepth, false, false,
                             "Voxels along the rotation axis (even; default: 5 stellar scale heights and the bulge)",
                             [](R& r, const std::string& s) { r.recon.depth = int(integer("depth", s)); });
    depth.even = true;
    t.push_back(depth);
    t.push_back(value("seed", K::Integer, 0, 9.0e18, false, false, "Seed of the procedural noise",
                      [](R& r, const std::string& s) { r.recon.shape.seed = std::uint64_t(integer("seed", s)); },
                      std::to_string(d.recon.shape.seed)));
    t.push_back(value("distance-mpc", K::Number, 0, kInf, true, false,
                      "Distance of the galaxy (Mpc): lengths in real kpc, with the file's WCS pixel scale or --pixel-scale-arcsec",
                      [](R& r, const std::string& s) { r.recon.distance_mpc = number("distance-mpc", s); }));
    t.push_back(value("pixel-scale-arcsec", K::Number, 0, kInf, true, false,
                      "Pixel scale (arcsec per pixel) for images without a WCS; overrides the WCS",
                      [](R& r, const std::string& s) { r.recon.pixel_scale_arcsec = number("pixel-scale-arcsec", s); }));
    t.push_back(value("radius-kpc", K::Number, 0, kInf, true, false,
                      "Without a distance: assume the map's half-width is this many kpc (default: scale from the disk scale length)",
                      [](R& r, const std::string& s) { r.recon.radius_kpc = number("radius-kpc", s); }));
    t.push_back(value("scale-length-kpc", K::Number, 0, kInf, true, false,
                      "Without a distance: assume the measured disk scale length h_R is this long (kpc)",
                      [](R& r, const std::string& s) { r.recon.scale_length_kpc = number("scale-length-kpc", s); },
                      shown(d.recon.scale_length_kpc)));
    t.push_back(value("thickness-ratio", K::Number, kMinThicknessRatio, kMaxThicknessRatio, false, false,
                      "h_R / h_z of the stellar disk, " + shown(kMinThicknessRatio) + " to " + shown(kMaxThicknessRatio) +
                          " (the dust's h_z is half the stars')",
                      [](R& r, const std::string& s) { r.recon.thickness_ratio = number("thickness-ratio", s); },
                      shown(d.recon.thickness_ratio)));
    t.push_back(value("cloud-aspect", K::Number, 0, kMaxCloudAspect, false, false,
                      "Height over width of the maps' structure in 3D, 0 to " + shown(kMaxCloudAspect) +
                          " (0: every texel gets the disk's whole vertical profile)",
                      [](R& r, const std::string& s) { r.recon.shape.cloud_aspect = number("cloud-aspect", s); },
                      shown(d.recon.shape.cloud_aspect)));
    t.push_back(flag("no-noise", "No 3D texture: smooth vertical profiles (default: Perlin noise as strong as the observed view's residual)",
                     [](R& r) { r.recon.noise = false; }));
    t.push_back(value("smooth-snr", K::Number, 0, kMaxSmoothSnr, false, false,
                      "Smooth the faint disk until its light reaches this many noise sigmas, and its colour (the dust's clue) "
                      "four times as many (0: every pixel as taken)",
                      [](R& r, const std::string& s) {
                          r.recon.preprocess.denoise.snr = number("smooth-snr", s);
                          r.recon.preprocess.denoise.colour_snr = 4.0 * r.recon.preprocess.denoise.snr;
                      },
                      shown(d.recon.preprocess.denoise.snr)));
    t.push_back(flag("refine", "Fit the star and dust heights, cloud aspect and bulge flattening to the observed view (Powell; raises its "
                               "PSNR, but thins the disk: README, Refinement in the observed view)",
                     [](R& r) { r.recon.refine = true; }));
    t.push_back(flag("valley", "Refit the last level with the direct emission at 2, 4, 1/2 and 1/4 times the fitted one and keep, of the "
                               "fits no worse face-on, the one whose observed view is closest (1-4 s more at standard: README, "
                               "Reconstruction, step 5c)",
                     [](R& r) { r.recon.valley = true; }));
    t.push_back(flag("single-colour", "One star colour for the whole galaxy (no star-colour map)", [](R& r) { r.recon.colour_map = false; }));
    t.push_back(flag("float-grids", "Store galaxy.vdb's grids as 32-bit floats (default: 16-bit halves, a third smaller)",
                     [](R& r) { r.float_grids = true; }));
    t.push_back(flag("no-segment", "Do not segment the galaxy (no companion mask; the map radius from the moments' region)",
                     [](R& r) { r.recon.preprocess.segment_galaxy = false; }));
    t.push_back(value("albedo", K::Number, 0, 1, true, false, "Dust albedo in (0, 1]",
                      [](R& r, const std::string& s) { r.recon.albedo = number("albedo", s); }, shown(d.recon.albedo)));
    t.push_back(text("colorspace", K::Text, {}, "Input colour space override ('linear' or an OCIO colour space)",
                     [](R& r, const std::string& s) { r.recon.input.colorspace = s; }));
    t.push_back(text("ocio", K::Path, {}, "OCIO config (default: $OCIO, else the project's)",
                     [](R& r, const std::string& s) { r.recon.input.config = s; }));
    t.push_back(flag("dense", "Paper-faithful dense Powell over all parameters (slow; use a coarse --map-res such as 16)",
                     [](R& r) { r.recon.dense = true; }));
    t.push_back(flag("keep-stars", "Do not remove foreground stars", [](R& r) { r.recon.preprocess.remove_stars = false; }));
    t.push_back(flag("bake-emission", "Also write the vec3 'emission' grid (j_c baked per channel, for Blender's match material)",
                     [](R& r) { r.bake_emission = true; }));
    t.push_back(text("moments", K::Text, {"ellipses", "intensity", "isophote"},
                     "Geometry from isophote 'ellipses' fitted over the outer disk, or from the moments of the "
                     "'intensity'-weighted light or of the 'isophote' region (weight 1)",
                     [](R& r, const std::string& s) {
                         if (s != "ellipses" && s != "intensity" && s != "isophote")
                             throw InputError("--moments must be 'ellipses', 'intensity' or 'isophote', got '" + s + "'");
                         r.recon.preprocess.moments.isophote = s == "isophote";
                         r.recon.preprocess.ellipse_geometry = s == "ellipses";
                     },
                     d.recon.preprocess.ellipse_geometry ? "ellipses" : d.recon.preprocess.moments.isophote ? "isophote" : "intensity"));
    return t;
}

} // namespace

const std::vector<OptionSpec>& reconOptionTable()
{
    static const std::vector<OptionSpec> table = makeTable();
    return table;
}

const OptionSpec* findReconOption(const std::string& name)
{
    for (const OptionSpec& s : reconOptionTable())
        if (s.name == name) return &s;
    return nullptr;
}

ReconRequest parseReconArgs(const std::vector<std::string>& args, ReconRequest base)
{
    for (size_t k = 0; k < args.size(); ++k) {
        const std::string& a = args[k];
        const OptionSpec* s = a.rfind("--", 0) == 0 ? findReconOption(a.substr(2)) : nullptr;
        if (!s) throw InputError("'" + a + "' is not a recon option");
        if (s->kind == OptionKind::Flag) {
            s->set(base, "true");
            continue;
        }
        if (k + 1 >= args.size()) throw InputError(a + " needs a value");
        s->set(base, args[++k]);
    }
    return base;
}

} // namespace galaxy
