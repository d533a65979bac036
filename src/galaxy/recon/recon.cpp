// The reconstruction pipeline: see recon.h.
#include "galaxy/recon/recon.h"

#include "galaxy/core/error.h"
#include "galaxy/render/camera.h"
#include "galaxy/render/raymarch.h"

#include <tbb/global_control.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <ctime>
#include <cstdlib>
#include <limits>
#include <memory>

namespace galaxy {

Quality parseQuality(const std::string& s)
{
    if (s == "draft") return Quality::Draft;
    if (s == "standard") return Quality::Standard;
    if (s == "final") return Quality::Final;
    throw InputError("unknown quality '" + s + "' (draft, standard or final)");
}

const char* toString(Quality q)
{
    switch (q) {
    case Quality::Draft: return "draft";
    case Quality::Standard: return "standard";
    case Quality::Final: return "final";
    }
    return "?";
}

glm::dvec3 psnr(const ImageRGB& a, const ImageRGB& ref)
{
    if (a.width != ref.width || a.height != ref.height) throw InputError("PSNR of images of different sizes");
    glm::dvec3 out(0.0);
    for (int ch = 0; ch < 3; ++ch) {
        double peak = 0, se = 0;
        size_t cnt = 0;
        for (size_t q = 0; q < size_t(a.width) * a.height; ++q) {
            const float x = a.rgb[3 * q + ch], r = ref.rgb[3 * q + ch];
            if (!std::isfinite(x) || !std::isfinite(r)) continue;
            peak = std::max(peak, double(r));
            se += double(x - r) * (x - r);
            ++cnt;
        }
        if (cnt == 0) { out[ch] = std::numeric_limits<double>::quiet_NaN(); continue; }
        const double mse = se / cnt;
        out[ch] = mse > 0 ? 10.0 * std::log10(peak * peak / mse) : std::numeric_limits<double>::infinity();
    }
    return out;
}

namespace {

using Clock = std::chrono::steady_clock;

// Quality presets: map resolution, levels floor, stopping tolerance, sweeps per level.
struct Preset {
    int map_res;
    double ftol;
    int sweeps;
    double d_tol;
};
Preset preset(Quality q)
{
    switch (q) {
    case Quality::Draft: return {128, 1e-3, 6, 3e-3};
    case Quality::Standard: return {256, 5e-4, 12, 1e-3};
    case Quality::Final: return {512, 2e-4, 20, 3e-4};
    }
    return {256, 1e-4, 12, 1e-3};
}

// Area-weighted resampling of an F x F image (c channels) onto an n x n grid covering the same square.
// NaN pixels are left out; a texel with less than half its area covered by finite pixels is NaN.
std::vector<float> resampleSquare(const std::vector<float>& src, int F, int c, int n)
{
    std::vector<float> dst(size_t(n) * n * c, std::numeric_limits<float>::quiet_NaN());
    const double s = double(F) / n;
    for (int j = 0; j < n; ++j) {
        const double y0 = j * s, y1 = (j + 1) * s;
        for (int i = 0; i < n; ++i) {
            const double x0 = i * s, x1 = (i + 1) * s;
            for (int ch = 0; ch < c; ++ch) {
                double sum = 0, wsum = 0, area = 0;
                for (int y = int(std::floor(y0)); y < int(std::ceil(y1)) && y < F; ++y) {
                    const double wy = std::min(y1, y + 1.0) - std::max(y0, double(y));
                    for (int x = int(std::floor(x0)); x < int(std::ceil(x1)) && x < F; ++x) {
                        const double wx = std::min(x1, x + 1.0) - std::max(x0, double(x));
                        const double w = wx * wy;
                        if (w <= 0) continue;
                        area += w;
                        const float v = src[(size_t(y) * F + x) * c + ch];
                        if (!std::isfinite(v)) continue;
                        sum += w * v;
                        wsum += w;
                    }
                }
                if (wsum >= 0.5 * area && wsum > 0) dst[(size_t(j) * n + i) * c + ch] = float(sum / wsum);
            }
        }
    }
    return dst;
}

// Bilinear upsampling of an m x m map to n x n (texel centres aligned on the same square).
std::vector<float> upsample(const std::vector<float>& src, int m, int n)
{
    std::vector<float> dst(size_t(n) * n);
    for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i) {
            const double u = std::clamp((i + 0.5) * m / n - 0.5, 0.0, m - 1.0);
            const double v = std::clamp((j + 0.5) * m / n - 0.5, 0.0, m - 1.0);
            const int i0 = std::min(int(u), m - 2 < 0 ? 0 : m - 2), j0 = std::min(int(v), m - 2 < 0 ? 0 : m - 2);
            const int i1 = std::min(i0 + 1, m - 1), j1 = std::min(j0 + 1, m - 1);
            const double fu = u - i0, fv = v - j0;
            const auto at = [&](int a, int b) { return double(src[size_t(b) * m + a]); };
            dst[size_t(j) * n + i] = float((1 - fv) * ((1 - fu) * at(i0, j0) + fu * at(i1, j0)) +
                                           fv * ((1 - fu) * at(i0, j1) + fu * at(i1, j1)));
        }
    return dst;
}

double percentile(std::vector<float> v, double p)
{
    v.erase(std::remove_if(v.begin(), v.end(), [](float x) { return !std::isfinite(x); }), v.end());
    if (v.empty()) return 0.0;
    const size_t k = std::min(v.size() - 1, size_t(p * (v.size() - 1)));
    std::nth_element(v.begin(), v.begin() + k, v.end());
    return v[k];
}

ImageRGB toImage(const std::vector<float>& rgb, int n)
{
    ImageRGB img(n, n);
    img.rgb = rgb;
    return img;
}

std::vector<float> channelOf(const Band& b, int ch)
{
    std::vector<float> v(b.pixelCount());
    for (size_t q = 0; q < v.size(); ++q) v[q] = b.data[q * b.channels + ch];
    return v;
}

std::string isoDate()
{
    // SOURCE_DATE_EPOCH (reproducible builds) fixes the date, so that reruns write identical files.
    std::time_t t = std::time(nullptr);
    if (const char* e = std::getenv("SOURCE_DATE_EPOCH")) t = std::time_t(std::strtoll(e, nullptr, 10));
    char buf[32];
    std::tm tm{};
    gmtime_r(&t, &tm);
    std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
    return buf;
}

} // namespace

ReconResult reconstruct(const ReconOptions& opt, const std::function<void(const ReconProgress&)>& progress)
{
    const auto t0 = Clock::now();
    const auto since = [&](Clock::time_point a) { return std::chrono::duration<double>(Clock::now() - a).count(); };
    nlohmann::json stages = nlohmann::json::object();
    const auto report = [&](const std::string& stage, double f, const std::string& detail = {}) {
        if (opt.cancel && opt.cancel->load()) throw Cancelled();
        if (progress) progress({stage, f, detail});
    };
    std::unique_ptr<tbb::global_control> limit;
    if (opt.threads > 0) limit = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism, opt.threads);
    if (opt.visible.empty()) throw InputError("a visible image is required (--visible)");
    validateAlbedo(opt.albedo);
    if (opt.depth < 0 || opt.depth % 2) throw InputError("depth must be an even number of voxels");
    if (!opt.dust_weights.empty() && opt.dust_weights.size() != opt.dust.size())
        throw InputError("give one dust weight per dust image (" + std::to_string(opt.dust.size()) + " images, " +
                         std::to_string(opt.dust_weights.size()) + " weights)");

    // ---- read ----
    auto ts = Clock::now();
    report("read", 0.0);
    std::vector<Band> bands;
    bands.push_back(readBand(opt.visible, opt.input));
    const int iStars = opt.stars.empty() ? -1 : int(bands.size());
    if (!opt.stars.empty()) bands.push_back(readBand(opt.stars, opt.input));
    const int iDust = int(bands.size());
    for (const auto& d : opt.dust) bands.push_back(readBand(d, opt.input));
    checkSameGrid(bands);
    for (const Band& b : bands) checkHasSignal(b);
    stages["read"] = since(ts);

    // ---- pre-process ----
    ts = Clock::now();
    report("preprocess", 0.03);
    const std::vector<Preprocessed> pre = preprocessBands(bands, 0, opt.preprocess);
    stages["preprocess"] = since(ts);

    ts = Clock::now();
    ReconResult R;
    R.visible = pre[0];
    R.visible_input = bands[0];
    const Band& fv = pre[0].deprojection.face_on;
    const int F = fv.width;
    const Preset ps = preset(opt.quality);
    int n = opt.map_res > 0 ? opt.map_res : ps.map_res;
    if (n < 8) throw InputError("map resolution must be at least 8 texels, got " + std::to_string(n));
    n = std::min(n, F);
    n -= n % 4;
    if (n < 8) throw InputError(opt.visible + ": the galaxy is too small after cropping (" + std::to_string(F) + " px)");
    int levels = 1;
    if (!opt.dense)
        while ((n >> levels) >= 32 && (n >> levels) % 2 == 0 && levels < 4) ++levels;
    R.n = n;

    // ---- maps on the fit grid ----
    const bool mono = fv.channels == 1;
    std::vector<float> visRGB(size_t(F) * F * 3);
    for (size_t q = 0; q < size_t(F) * F; ++q)
        for (int ch = 0; ch < 3; ++ch) visRGB[3 * q + ch] = fv.data[q * fv.channels + (mono ? 0 : ch)];
    std::vector<float> obsFull = resampleSquare(visRGB, F, 3, n);
    const double visScale = std::max(1e-30, percentile(channelOf(luminance(fv), 0), 0.999));
    for (float& v : obsFull) v = float(v / visScale);

    // Star light: the stars band, else the visible image's reddest channel (least extinguished).
    std::string starSource, dustSource;
    std::vector<float> Sfull;
    if (iStars >= 0) {
        const Band lum = luminance(pre[size_t(iStars)].deprojection.face_on);
        Sfull = resampleSquare(lum.data, F, 1, n);
        starSource = "stars band " + opt.stars;
    } else {
        Sfull = resampleSquare(channelOf(fv, 0), F, 1, n);
        starSource = mono ? "visible image (single band)" : "visible image, red channel";
    }
    for (float& v : Sfull) v = std::isfinite(v) ? std::max(v, 0.0f) : 0.0f;
    // Star light below twice the band's sky noise is sky, not galaxy: no stars (and no voxels) there.
    {
        const SkyEstimate& sky = pre[size_t(iStars >= 0 ? iStars : 0)].sky;
        double sigma = 0;
        if (iStars >= 0) {
            for (double v : sky.sigma) sigma += v / sky.sigma.size();
        } else {
            sigma = sky.sigma.empty() ? 0.0 : sky.sigma[0];
        }
        for (float& v : Sfull) if (v < 2.0 * sigma) v = 0.0f;
    }
    const double sScale = std::max(1e-30, percentile(Sfull, 0.999));
    for (float& v : Sfull) v = float(v / sScale);

    // Initial dust: the dust bands summed, else the colour excess of the visible image, else constant.
    const ModelParams model0 = ModelParams::defaults(opt.albedo, opt.table);
    std::vector<float> D0(size_t(n) * n, 0.0f);
    const float sCut = 0.01f;
    if (!opt.dust.empty()) {
        std::vector<float> sum(size_t(n) * n, 0.0f);
        for (size_t k = 0; k < opt.dust.size(); ++k) {
            const Band lum = luminance(pre[size_t(iDust) + k].deprojection.face_on);
            const std::vector<float> m = resampleSquare(lum.data, F, 1, n);
            const double w = opt.dust_weights.empty() ? 1.0 : opt.dust_weights[k];
            for (size_t q = 0; q < m.size(); ++q)
                if (std::isfinite(m[q])) sum[q] += float(w * std::max(0.0f, m[q]));
        }
        // Intensity proportional to the optical depth (paper §5); the scale puts the 90th percentile of the
        // disk at tau_V = 1 and is then fitted.
        std::vector<float> disk;
        for (size_t q = 0; q < sum.size(); ++q) if (Sfull[q] > sCut) disk.push_back(sum[q]);
        const double p90 = std::max(1e-30, percentile(disk, 0.9));
        for (size_t q = 0; q < sum.size(); ++q) D0[q] = float(std::min(5.0, sum[q] / p90));
        dustSource = "dust bands";
        for (const auto& d : opt.dust) dustSource += " " + d;
    } else if (!mono) {
        // Colour excess: R/B reddened by exp((r_B - r_R) tau) over the bluest 10% of the disk.
        const double dr = model0.extinction_ratio.z - model0.extinction_ratio.x;
        std::vector<float> ratio(size_t(n) * n, std::numeric_limits<float>::quiet_NaN());
        std::vector<float> disk;
        for (size_t q = 0; q < ratio.size(); ++q) {
            const float r = obsFull[3 * q], b = obsFull[3 * q + 2];
            if (Sfull[q] > 0.05f && r > 0 && b > 0 && std::isfinite(r) && std::isfinite(b)) {
                ratio[q] = r / b;
                disk.push_back(ratio[q]);
            }
        }
        const double ref = percentile(disk, 0.1);
        for (size_t q = 0; q < ratio.size(); ++q)
            if (std::isfinite(ratio[q]) && ref > 0) D0[q] = float(std::clamp(std::log(ratio[q] / ref) / dr, 0.0, 5.0));
        dustSource = "colour excess of the visible image";
    } else {
        for (size_t q = 0; q < D0.size(); ++q) D0[q] = Sfull[q] > sCut ? 0.3f : 0.0f;
        dustSource = "constant 0.3 over the disk (single-band visible, no dust band)";
    }

    // No data or no star light behind it, no dust: the face-on image cannot constrain D there, and an
    // unconstrained dust sheet would only darken oblique views. Such texels keep D = 0.
    for (size_t q = 0; q < D0.size(); ++q)
        if (Sfull[q] <= 0.0f ||
            (!std::isfinite(obsFull[3 * q]) && !std::isfinite(obsFull[3 * q + 1]) && !std::isfinite(obsFull[3 * q + 2])))
            D0[q] = 0.0f;

    // Bulge out of S at full resolution (its shape is carried down to the coarse levels).
    FaceOnMaps full;
    full.n = n;
    full.D = D0;
    full.S = Sfull;
    ShapeOptions so = opt.shape;
    estimateBulge(full, so);

    // Gauge: the star colour and S's scale are one degree of freedom; scale S so that a grey s = 0.9 with
    // epsilon = 0.4 fits the image brightness best (least squares) for the initial dust.
    ColourParams c0;
    c0.star_color = glm::vec3(0.9f);
    c0.direct_emission = 0.4;
    const FitTarget targetFull{n, obsFull, mono ? glm::vec3(0, 1, 0) : glm::vec3(1)};
    ShapeOptions sFull = so;
    sFull.depth = opt.depth;
    ShapeColumns colsFull = buildColumns(full, sFull);
    {
        const ShapeColumns& cols = colsFull;
        const std::vector<float> img = renderColumns(cols, D0, {glm::vec3(1.0f), 0.4}, model0, float(opt.t_min));
        double num = 0, den = 0;
        for (size_t q = 0; q < img.size(); ++q) {
            if (!std::isfinite(obsFull[q]) || targetFull.channel_weight[int(q % 3)] == 0) continue;
            num += double(obsFull[q]) * img[q];
            den += double(img[q]) * img[q];
        }
        const double k = den > 0 ? num / den / 0.9 : 1.0;
        if (!(k > 0) || !std::isfinite(k)) throw InputError(opt.visible + ": the model cannot match this image (no light in the disk)");
        for (float& v : full.S) v = float(v * k);
        for (float& v : full.B) v = float(v * k);
        for (float& v : colsFull.L) v = float(v * k); // L_ill is linear in S and B
    }

    stages["maps_and_shape"] = since(ts);

    // ---- fit, coarse to fine ----
    ts = Clock::now();
    FitSettings fs;
    fs.dense = opt.dense;
    fs.ftol = ps.ftol;
    fs.max_sweeps = opt.dense ? std::max(ps.sweeps, 3) : ps.sweeps;
    fs.d_tol = ps.d_tol;
    fs.t_min = opt.t_min;
    fs.threads = opt.threads;
    fs.cancel = opt.cancel;
    FitOutcome total;
    std::vector<float> D = D0;
    ColourParams colours = c0;
    ShapeColumns cols;
    for (int L = 0; L < levels; ++L) {
        const int nl = n >> (levels - 1 - L);
        FaceOnMaps maps;
        maps.n = nl;
        maps.S = nl == n ? full.S : resampleSquare(full.S, n, 1, nl);
        maps.B = nl == n ? full.B : resampleSquare(full.B, n, 1, nl);
        maps.bulge_radius_kpc = full.bulge_radius_kpc;
        for (float& v : maps.S) v = std::isfinite(v) ? v : 0.0f;
        for (size_t q = 0; q < maps.B.size(); ++q) maps.B[q] = std::isfinite(maps.B[q]) ? std::min(maps.B[q], maps.S[q]) : 0.0f;
        std::vector<float> Dl = L == 0 ? (nl == n ? D0 : resampleSquare(D0, n, 1, nl)) : upsample(D, n >> (levels - L), nl);
        for (float& v : Dl) v = std::isfinite(v) ? std::max(v, 0.0f) : 0.0f;
        maps.D = Dl;
        ShapeOptions sl = so;
        sl.depth = opt.depth > 0 ? std::max(2, 2 * int(std::lround(0.5 * opt.depth * nl / n))) : 0;
        cols = nl == n ? colsFull : buildColumns(maps, sl);
        FitTarget tl{nl, nl == n ? obsFull : resampleSquare(obsFull, n, 3, nl), targetFull.channel_weight};
        const double span = 0.85 / levels;
        const FitOutcome o = fitLevel(tl, cols, Dl, colours, model0, fs, L, since(ts), [&](const ConvergencePoint& cp) {
            report("fit", 0.08 + span * (L + std::min(1.0, cp.sweep / double(fs.max_sweeps))),
                   "level " + std::to_string(L + 1) + "/" + std::to_string(levels) + " (" + std::to_string(nl) + "^2), sweep " +
                       std::to_string(cp.sweep) + ", objective " + std::to_string(cp.objective));
        });
        if (L == 0) total.objective_start = o.objective_start;
        total.objective = o.objective;
        total.column_marches += o.column_marches;
        total.objective_evaluations += o.objective_evaluations;
        total.iterations += o.iterations;
        total.status = o.status;
        total.convergence.insert(total.convergence.end(), o.convergence.begin(), o.convergence.end());
        D = o.D;
        colours = o.colours;
        colours.star_color = glm::max(colours.star_color, glm::vec3(0.0f));
        if (mono) colours.star_color = glm::vec3(colours.star_color.y); // a single band says nothing of colour: grey
        colours.direct_emission = std::max(0.0, colours.direct_emission);
    }
    total.D = D;
    total.colours = colours;
    stages["fit"] = since(ts);

    // ---- volume ----
    ts = Clock::now();
    report("volume", 0.93);
    ModelParams model = model0;
    model.star_color = colours.star_color;
    model.direct_emission = colours.direct_emission;
    FaceOnMaps fin = full;
    fin.D = D;
    cols = colsFull;
    R.volume = buildVolume(fin, cols, so, model);
    stages["volume"] = since(ts);

    // ---- renders with the reference ray-marcher ----
    ts = Clock::now();
    report("render", 0.95);
    R.deprojected = toImage(obsFull, n);
    R.render_initial = toImage(renderColumns(cols, D0, c0, model0, float(opt.t_min)), n);
    MarchSettings ms;
    ms.t_min = opt.t_min;
    const RayMarcher rm(R.volume, ms);
    CameraSpec face;
    face.width = face.height = n;
    R.render_final = rm.render(Camera(face, shapeBounds(cols)));
    CameraSpec incl = face;
    incl.inclination_deg = 60.0;
    incl.width = incl.height = std::min(512, std::max(256, n));
    R.render_60 = rm.render(Camera(incl, activeWorldBounds(R.volume)));
    R.residual = ImageRGB(n, n);
    for (size_t q = 0; q < R.residual.rgb.size(); ++q) R.residual.rgb[q] = R.render_final.rgb[q] - R.deprojected.rgb[q];
    stages["render"] = since(ts);

    R.D = D;
    R.S = fin.S;
    R.fit = total;

    // ---- numbers ----
    ImageRGB masked = R.render_final, target = R.deprojected;
    if (mono)
        for (size_t q = 0; q < target.rgb.size(); ++q)
            if (q % 3 != 1) target.rgb[q] = masked.rgb[q] = std::numeric_limits<float>::quiet_NaN();
    const glm::dvec3 p = psnr(masked, target);
    glm::dvec3 ssd(0.0);
    for (size_t q = 0; q < target.rgb.size(); ++q)
        if (std::isfinite(target.rgb[q]) && std::isfinite(masked.rgb[q]))
            ssd[int(q % 3)] += double(masked.rgb[q] - target.rgb[q]) * (masked.rgb[q] - target.rgb[q]);
    const Geometry& g = pre[0].deprojection.geometry;
    const auto volStats = [&] {
        return nlohmann::json{{"density", R.volume.density->activeVoxelCount()},
                              {"illumination", R.volume.illumination->activeVoxelCount()},
                              {"dense_equivalent", std::int64_t(n) * n * cols.nz}};
    };
    nlohmann::json conv = nlohmann::json::array();
    for (const auto& c : total.convergence)
        conv.push_back({{"level", c.level}, {"n", c.n}, {"sweep", c.sweep}, {"objective", c.objective},
                        {"column_marches", c.evaluations}, {"seconds", c.seconds}});
    nlohmann::json j;
    j["galaxyvdb"] = "recon";
    j["date"] = isoDate();
    j["inputs"] = {{"visible", opt.visible}, {"stars", opt.stars}, {"dust", opt.dust}, {"dust_weights", opt.dust_weights}};
    j["bands"] = {{"star_light", starSource}, {"initial_dust", dustSource}, {"single_band_visible", mono}};
    j["deprojection"] = {{"center_px", {g.cx, g.cy}},
                         {"center_convention", "input pixels: x = column, y = row (row 0 at the top), pixel centres at integers"},
                         {"position_angle_deg", g.pa_deg},
                         {"position_angle_convention", "major axis, counter-clockwise as displayed from the image +x axis (right) toward up; in [0, 180)"},
                         {"axis_ratio", g.axis_ratio},
                         {"inclination_deg", g.inclination_deg},
                         {"q0", opt.preprocess.deproject.q0},
                         {"face_on_px", F},
                         {"crop_radius_px", pre[0].deprojection.radius_px},
                         {"stars_removed", pre[0].stars.stars.size()},
                         {"sky_level", pre[0].sky.level}};
    j["fit"] = {{"mode", opt.dense ? "dense" : "separable"},
                {"quality", toString(opt.quality)},
                {"map_res", n},
                {"levels", levels},
                {"depth_voxels", cols.nz},
                {"ssd", mono ? nlohmann::json{nullptr, ssd.y, nullptr} : nlohmann::json{ssd.x, ssd.y, ssd.z}},
                {"psnr_db", mono ? nlohmann::json{nullptr, p.y, nullptr} : nlohmann::json{p.x, p.y, p.z}},
                {"ssd_units", "visible image normalised by its 99.9th luminance percentile"},
                {"objective_start", total.objective_start},
                {"objective", total.objective},
                {"iterations", total.iterations},
                {"objective_evaluations", total.objective_evaluations},
                {"column_marches", total.column_marches},
                {"status", total.status},
                {"ftol", fs.ftol},
                {"max_sweeps_per_level", fs.max_sweeps},
                {"convergence", conv}};
    j["parameters"] = {{"star_color", {colours.star_color.x, colours.star_color.y, colours.star_color.z}},
                       {"direct_emission", colours.direct_emission},
                       {"albedo", opt.albedo},
                       {"radius_kpc_assumed", so.radius_kpc},
                       {"voxel_kpc", cols.voxel_kpc},
                       {"dust_height_kpc", so.dust_height_kpc},
                       {"star_height_kpc", so.star_height_kpc},
                       {"bulge_radius_kpc", full.bulge_radius_kpc},
                       {"bulge_flattening", so.bulge_flattening},
                       {"dust_noise", so.dust_noise},
                       {"star_noise", so.star_noise},
                       {"seed", so.seed},
                       {"t_min", opt.t_min},
                       {"visible_scale", visScale},
                       {"dust_max", *std::max_element(D.begin(), D.end())}};
    j["active_voxels"] = volStats();
    j["wall_seconds"] = stages;
    j["wall_seconds"]["total"] = since(t0);
    j["threads"] = opt.threads;

    // Provenance in the file (MODEL.md §7).
    auto& pv = R.volume.provenance;
    pv["generator"] = "galaxyvdb recon";
    pv["date"] = j["date"].get<std::string>();
    pv["input_visible"] = opt.visible;
    if (!opt.stars.empty()) pv["input_stars"] = opt.stars;
    if (!opt.dust.empty()) pv["input_dust"] = nlohmann::json(opt.dust).dump();
    pv["star_light_source"] = starSource;
    pv["initial_dust_source"] = dustSource;
    pv["deprojection"] = j["deprojection"].dump();
    pv["fit_psnr_db"] = j["fit"]["psnr_db"].dump();
    pv["fit_ssd"] = j["fit"]["ssd"].dump();
    pv["fit_mode"] = j["fit"]["mode"];
    pv["quality"] = toString(opt.quality);
    pv["seed"] = std::to_string(so.seed);
    pv["length_unit_note"] = "kpc scaled from an assumed map half-width of " + std::to_string(so.radius_kpc) +
                             " kpc (the distance is unknown)";
    R.report = j;
    report("done", 1.0);
    return R;
}

} // namespace galaxy
