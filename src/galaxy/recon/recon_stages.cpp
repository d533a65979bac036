// The reconstruction's stages: see recon_stages.h and recon.h.
#include "galaxy/recon/recon_stages.h"

#include "galaxy/core/error.h"
#include "galaxy/core/format.h"
#include "galaxy/core/stats.h"
#include "galaxy/image/filters.h"
#include "galaxy/image/metrics.h"
#include "galaxy/recon/observed.h"
#include "galaxy/recon/recon_limits.h"
#include "galaxy/render/camera.h"
#include "galaxy/render/raymarch.h"

#include <glm/trigonometric.hpp>

#include <numeric>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

namespace galaxy::recon_detail {

Preset preset(Quality q)
{
    switch (q) {
    case Quality::Draft: return {128, 1e-3, 6, 3e-3};
    case Quality::Standard: return {256, 5e-4, 12, 1e-3};
    case Quality::Final: return {512, 2e-4, 20, 3e-4};
    }
    return {256, 1e-4, 12, 1e-3};
}

int requestedMapRes(const ReconOptions& opt) { return opt.map_res > 0 ? opt.map_res : preset(opt.quality).map_res; }

int fitLevels(int n, bool dense)
{
    int levels = 1;
    if (!dense)
        while ((n >> levels) >= 32 && (n >> levels) % 2 == 0 && levels < 4) ++levels;
    return levels;
}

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

void checkPositive(const std::optional<double>& v, const std::string& what)
{
    if (v && !(*v > 0.0 && std::isfinite(*v)))
        throw InputError(what + " must be a positive number, got " + std::to_string(*v));
}

void validateOptions(const ReconOptions& opt)
{
    if (opt.visible.empty()) throw InputError("a visible image is required (--visible)");
    validateAlbedo(opt.albedo);
    if (opt.depth < 0 || opt.depth % 2 || opt.depth > kMaxShapeDepth)
        throw InputError("depth must be an even number of voxels, at most " + std::to_string(kMaxShapeDepth) + " (--depth)");
    if (!opt.dust_weights.empty() && opt.dust_weights.size() != opt.dust.size())
        throw InputError("give one dust weight per dust image (" + std::to_string(opt.dust.size()) + " images, " +
                         std::to_string(opt.dust_weights.size()) + " weights)");
    checkPositive(opt.distance_mpc, "the distance (--distance-mpc)");
    checkPositive(opt.pixel_scale_arcsec, "the pixel scale (--pixel-scale-arcsec)");
    if (!(opt.radius_kpc >= 0.0) || !std::isfinite(opt.radius_kpc))
        throw InputError("the map radius (--radius-kpc) must be a positive number of kpc, got " + std::to_string(opt.radius_kpc));
    checkPositive(opt.scale_length_kpc, "the assumed disk scale length (--scale-length-kpc)");
    // Outside this range the disk is no galaxy's (recon_limits.h), and 1e-300 overflowed the depth to a thin disk.
    if (!(opt.thickness_ratio >= kMinThicknessRatio && opt.thickness_ratio <= kMaxThicknessRatio))
        throw InputError("the thickness ratio h_R / h_z (--thickness-ratio) must be between " + formatNumber(kMinThicknessRatio) +
                         " (a disk as thick as it is long) and " + formatNumber(kMaxThicknessRatio) +
                         " (superthin; edge-on spirals measure about 2 to 20), got " + formatNumber(opt.thickness_ratio, 6));
    checkPositive(opt.dust_to_star_height, "the dust-to-star scale height ratio");
    if (!(opt.shape.cloud_aspect >= 0.0 && opt.shape.cloud_aspect <= kMaxCloudAspect))
        throw InputError("the clouds' height over width (--cloud-aspect) must be between 0 and " + formatNumber(kMaxCloudAspect) +
                         ", got " + formatNumber(opt.shape.cloud_aspect, 6));
}

// ---- Stage: inputs ----------------------------------------------------------------------------------------


Inputs readInputs(const ReconOptions& opt)
{
    Inputs in;
    in.bands.push_back(readBand(opt.visible, opt.input));
    if (!opt.stars.empty()) {
        in.iStars = int(in.bands.size());
        in.bands.push_back(readBand(opt.stars, opt.input));
    }
    in.iDust = int(in.bands.size());
    for (const auto& d : opt.dust) in.bands.push_back(readBand(d, opt.input));
    checkSameGrid(in.bands);
    for (const Band& b : in.bands) checkHasSignal(b);
    return in;
}

// ---- Stage: face-on maps on the fit grid ----------------------------------------------------------------


namespace {

// The star light S on the map: the stars band, else the visible image's reddest channel (least extinguished), 0 below
// twice the sky noise, normalised by its 99.9th percentile.
void starLightMap(Maps& M, const ReconOptions& opt, const Inputs& in, const std::vector<Preprocessed>& pre)
{
    const Band& fv = pre[0].deprojection.face_on;
    const int F = M.F, n = M.n;
    if (in.iStars >= 0) {
        const Band lum = luminance(pre[size_t(in.iStars)].deprojection.face_on);
        M.S = resampleSquare(lum.data, F, 1, n);
        M.starSource = "stars band " + opt.stars;
    } else {
        M.S = resampleSquare(channelOf(fv, 0), F, 1, n);
        M.starSource = M.mono ? "visible image (single band)" : "visible image, red channel";
    }
    for (float& v : M.S) v = std::isfinite(v) ? std::max(v, 0.0f) : 0.0f;
    // Star light below twice the band's sky noise is sky, not galaxy: no stars (and no voxels) there.
    {
        const SkyEstimate& sky = pre[size_t(in.iStars >= 0 ? in.iStars : 0)].sky;
        double sigma = 0;
        if (in.iStars >= 0) {
            for (double v : sky.sigma) sigma += v / sky.sigma.size();
        } else {
            sigma = sky.sigma.empty() ? 0.0 : sky.sigma[0];
        }
        for (float& v : M.S) if (v < 2.0 * sigma) v = 0.0f;
    }
    const double sScale = std::max(1e-30, quantile(M.S, 0.999));
    for (float& v : M.S) v = float(v / sScale);
}

// The initial dust map D0: the dust bands summed, else the colour excess of the visible image, else constant.
void initialDustMap(Maps& M, const ReconOptions& opt, const Inputs& in, const std::vector<Preprocessed>& pre,
                    const ModelParams& model0)
{
    const int F = M.F, n = M.n;
    M.D0.assign(size_t(n) * n, 0.0f);
    const float sCut = 0.01f;
    if (!opt.dust.empty()) {
        std::vector<float> sum(size_t(n) * n, 0.0f);
        for (size_t k = 0; k < opt.dust.size(); ++k) {
            const Band lum = luminance(pre[size_t(in.iDust) + k].deprojection.face_on);
            const std::vector<float> m = resampleSquare(lum.data, F, 1, n);
            const double w = opt.dust_weights.empty() ? 1.0 : opt.dust_weights[k];
            for (size_t q = 0; q < m.size(); ++q)
                if (std::isfinite(m[q])) sum[q] += float(w * std::max(0.0f, m[q]));
        }
        // Intensity proportional to the optical depth (paper §5); the scale puts the 90th percentile of the
        // disk at tau_V = 1 and is then fitted.
        std::vector<float> disk;
        for (size_t q = 0; q < sum.size(); ++q) if (M.S[q] > sCut) disk.push_back(sum[q]);
        const double p90 = std::max(1e-30, quantile(disk, 0.9));
        for (size_t q = 0; q < sum.size(); ++q) M.D0[q] = float(std::min(5.0, sum[q] / p90));
        M.dustSource = "dust bands";
        for (const auto& d : opt.dust) M.dustSource += " " + d;
    } else if (!M.mono) {
        // Colour excess: R/B reddened by exp((r_B - r_R) tau) over the bluest 10% of the disk.
        const double dr = model0.extinction_ratio.z - model0.extinction_ratio.x;
        std::vector<float> ratio(size_t(n) * n, std::numeric_limits<float>::quiet_NaN());
        std::vector<float> disk;
        for (size_t q = 0; q < ratio.size(); ++q) {
            const float r = M.obs[3 * q], b = M.obs[3 * q + 2];
            if (M.S[q] > 0.05f && r > 0 && b > 0 && std::isfinite(r) && std::isfinite(b)) {
                ratio[q] = r / b;
                disk.push_back(ratio[q]);
            }
        }
        const double ref = quantile(disk, 0.1);
        for (size_t q = 0; q < ratio.size(); ++q)
            if (std::isfinite(ratio[q]) && ref > 0) M.D0[q] = float(std::clamp(std::log(ratio[q] / ref) / dr, 0.0, 5.0));
        M.dustSource = "colour excess of the visible image";
    } else {
        for (size_t q = 0; q < M.D0.size(); ++q) M.D0[q] = M.S[q] > sCut ? 0.3f : 0.0f;
        M.dustSource = "constant 0.3 over the disk (single-band visible, no dust band)";
    }
    // No data or no star light behind it, no dust: the face-on image cannot constrain D there, and an
    // unconstrained dust sheet would only darken oblique views. Such texels keep D = 0.
    for (size_t q = 0; q < M.D0.size(); ++q)
        if (M.S[q] <= 0.0f ||
            (!std::isfinite(M.obs[3 * q]) && !std::isfinite(M.obs[3 * q + 1]) && !std::isfinite(M.obs[3 * q + 2])))
            M.D0[q] = 0.0f;
}

} // namespace

Maps faceOnMaps(const ReconOptions& opt, const Inputs& in, const std::vector<Preprocessed>& pre, const ModelParams& model0)
{
    Maps M;
    const Band& fv = pre[0].deprojection.face_on;
    const int F = fv.width;
    M.F = F;
    int n = requestedMapRes(opt);
    if (n < 8) throw InputError("map resolution must be at least 8 texels, got " + std::to_string(n));
    n = std::min(n, F);
    n -= n % 4;
    if (n < 8) throw InputError(opt.visible + ": the galaxy is too small after cropping (" + std::to_string(F) + " px)");
    M.levels = fitLevels(n, opt.dense);
    M.n = n;

    M.mono = fv.channels == 1;
    std::vector<float> visRGB(size_t(F) * F * 3);
    for (size_t q = 0; q < size_t(F) * F; ++q)
        for (int ch = 0; ch < 3; ++ch) visRGB[3 * q + ch] = fv.data[q * fv.channels + (M.mono ? 0 : ch)];
    M.obs = resampleSquare(visRGB, F, 3, n);
    M.visScale = std::max(1e-30, quantile(channelOf(luminance(fv), 0), 0.999));
    // The photograph sees the disk through a path 1/cos i longer than face-on: an optically thin disk's face-on
    // radiance is the observed surface brightness times cos i.
    M.brightness = std::cos(glm::radians(pre[0].deprojection.geometry.inclination_deg));
    for (float& v : M.obs) v = float(v / M.visScale * M.brightness);

    starLightMap(M, opt, in, pre);
    initialDustMap(M, opt, in, pre, model0);
    return M;
}

// ---- Stage: physical scale and the shape scaled to the galaxy -------------------------------------------


Scale physicalScale(const ReconOptions& opt, const Band& visible, const Maps& M)
{
    Scale sc;
    const double halfPx = 0.5 * M.F; // the map square spans F face-on pixels
    const DiskProfile dp = fitDiskProfile(M.S, M.n);
    sc.h_R_measured = dp.ok && dp.scale_texels < 2.0 * M.n;
    // Without a measurable disk (a flat or rising profile) the map's half-width is taken as 4 scale lengths.
    sc.h_R_px = sc.h_R_measured ? dp.scale_texels * M.F / M.n : halfPx / 4.0;
    if (opt.pixel_scale_arcsec) {
        sc.pixel_scale_arcsec = *opt.pixel_scale_arcsec;
        sc.pixel_scale_source = "--pixel-scale-arcsec";
    } else if (visible.pixel_scale_arcsec > 0.0) {
        sc.pixel_scale_arcsec = visible.pixel_scale_arcsec;
        sc.pixel_scale_source = "WCS of " + visible.path;
    }
    char buf[256];
    if (opt.distance_mpc) {
        if (!(sc.pixel_scale_arcsec > 0.0))
            throw InputError(opt.visible + ": --distance-mpc needs the pixel scale, and the file has no WCS (CDELT or CD "
                             "keywords): pass --pixel-scale-arcsec");
        constexpr double kArcsecPerRadian = 206264.806247;
        sc.kpc_per_px = *opt.distance_mpc * 1e3 * sc.pixel_scale_arcsec / kArcsecPerRadian;
        sc.method = "distance";
        std::snprintf(buf, sizeof buf, "kpc from the distance %.4g Mpc and the pixel scale %.4g arcsec/px (%s)", *opt.distance_mpc,
                      sc.pixel_scale_arcsec, sc.pixel_scale_source.c_str());
    } else if (opt.radius_kpc > 0.0) {
        sc.kpc_per_px = opt.radius_kpc / halfPx;
        sc.method = "map radius";
        std::snprintf(buf, sizeof buf, "kpc scaled from an assumed map half-width of %.4g kpc (the distance is unknown)", opt.radius_kpc);
    } else {
        sc.kpc_per_px = opt.scale_length_kpc / sc.h_R_px;
        sc.method = "scale length";
        std::snprintf(buf, sizeof buf, "kpc scaled from the %s disk scale length, assumed to be %.4g kpc (the distance is unknown)",
                      sc.h_R_measured ? "measured" : "(unmeasurable; map half-width / 4)", opt.scale_length_kpc);
    }
    sc.note = buf;
    sc.map_radius_kpc = sc.kpc_per_px * halfPx;
    sc.h_R_kpc = sc.h_R_px * sc.kpc_per_px;
    // One voxel is one map texel wide: refuse a scale no renderer can march before any work is done on it.
    const double voxel = 2.0 * sc.map_radius_kpc / M.n;
    if (!voxelSizeInRange(voxel))
        throw InputError(opt.visible + ": the scale (from the " + sc.method + ") makes voxels of " + formatNumber(voxel) + " kpc, outside the " +
                         formatNumber(kMinVoxelKpc) + " to " + formatNumber(kMaxVoxelKpc) +
                         " kpc galaxyvdb renders (a galaxy's voxels are about 0.01 to 1 kpc): check " +
                         (sc.method == "distance" ? "--distance-mpc and the pixel scale" : sc.method == "map radius" ? "--radius-kpc" : "--scale-length-kpc"));
    return sc;
}

ShapeOptions scaledShape(const ReconOptions& opt, const Scale& sc)
{
    ShapeOptions so = opt.shape;
    so.radius_kpc = sc.map_radius_kpc;
    so.star_height_kpc = sc.h_R_kpc / opt.thickness_ratio;
    so.dust_height_kpc = so.star_height_kpc * opt.dust_to_star_height;
    so.noise_scale_kpc = 0.5 * sc.h_R_kpc;
    return so;
}

// ---- Stage: the fit, coarse to fine ---------------------------------------------------------------------


namespace {

using ProgressFn = std::function<void(const std::string&, double, const std::string&)>;

// Gauge: the star colour and S's scale are one degree of freedom; scales S, B and the columns' L_ill (linear in
// them) so that a grey s = 0.9 with epsilon = 0.4 fits the image brightness best (least squares) for the initial dust.
void applyBrightnessGauge(const ReconOptions& opt, const Maps& M, const FitTarget& target, const ModelParams& model0, Fitted& R)
{
    const std::vector<float> img = renderColumns(R.colsFull, M.D0, {glm::vec3(1.0f), 0.4}, model0, float(opt.t_min));
    double num = 0, den = 0;
    for (size_t q = 0; q < img.size(); ++q) {
        if (!std::isfinite(M.obs[q]) || target.channel_weight[int(q % 3)] == 0) continue;
        num += double(M.obs[q]) * img[q];
        den += double(img[q]) * img[q];
    }
    const double k = den > 0 ? num / den / 0.9 : 1.0;
    if (!(k > 0) || !std::isfinite(k)) throw InputError(opt.visible + ": the model cannot match this image (no light in the disk)");
    for (std::vector<float>* v : {&R.full.S, &R.full.B, &R.colsFull.L})
        for (float& x : *v) x = float(x * k);
}

MapFitSettings levelFitSettings(const ReconOptions& opt)
{
    const Preset ps = preset(opt.quality);
    MapFitSettings fs;
    fs.dense = opt.dense;
    fs.ftol = ps.ftol;
    fs.max_sweeps = opt.dense ? std::max(ps.sweeps, 3) : ps.sweeps;
    fs.d_tol = ps.d_tol;
    fs.t_min = opt.t_min;
    fs.threads = opt.threads;
    fs.cancel = opt.cancel;
    fs.d_max = opt.d_max;
    return fs;
}

// The maps of a level of nl^2 texels: S and B box-averaged from the full resolution (non-finite values 0; B within S), and the dust D to start from (the previous level's, upsampled).
FaceOnMaps levelMaps(const FaceOnMaps& full, const std::vector<float>& D0, const std::vector<float>& Dprev, int n, int levels, int L)
{
    const int nl = levelSize(n, levels, L);
    FaceOnMaps maps;
    maps.n = nl;
    const auto down = [&](const std::vector<float>& v) { return nl == n ? v : resampleSquare(v, n, 1, nl); };
    maps.S = down(full.S);
    maps.B = down(full.B);
    maps.bulge_radius_kpc = full.bulge_radius_kpc;
    maps.bulge_profile = full.bulge_profile;
    maps.bulge_step_kpc = full.bulge_step_kpc;
    for (float& v : maps.S) v = std::isfinite(v) ? v : 0.0f;
    for (size_t q = 0; q < maps.B.size(); ++q) maps.B[q] = std::isfinite(maps.B[q]) ? std::min(maps.B[q], maps.S[q]) : 0.0f;
    maps.D = L == 0 ? down(D0) : upsample(Dprev, levelSize(n, levels, L - 1), nl);
    for (float& v : maps.D) v = std::isfinite(v) ? std::max(v, 0.0f) : 0.0f;
    return maps;
}

void addLevelOutcome(const MapFitOutcome& o, bool first, MapFitOutcome& total)
{
    if (first) total.objective_start = o.objective_start;
    total.objective = o.objective;
    total.column_marches += o.column_marches;
    total.objective_evaluations += o.objective_evaluations;
    total.iterations += o.iterations;
    total.status = o.status;
    total.convergence.insert(total.convergence.end(), o.convergence.begin(), o.convergence.end());
}

} // namespace

double levelProgress(int n, int levels, int L, int sweep, int maxSweeps)
{
    double done = 0.0, all = 0.0;
    for (int l = 0; l < levels; ++l) (l < L ? done : all) += std::pow(double(levelSize(n, levels, l)), 2.0);
    all += done;
    const double nl = double(levelSize(n, levels, L));
    // A level runs until its sweeps stop gaining, which no count predicts (M81's last level: 2 to 11): the share done
    // grows as 1 - exp(-sweep / 3), so the progress moves with every sweep and never runs ahead of a long level.
    const double expectedSweeps = std::min(3, std::max(1, maxSweeps));
    return (done + nl * nl * (1.0 - std::exp(-sweep / expectedSweeps))) / all;
}

Fitted fitCoarseToFine(const ReconOptions& opt, const Maps& M, const ShapeOptions& so, const ModelParams& model0, const ProgressFn& report)
{
    const int n = M.n;
    Fitted R;
    FaceOnMaps& full = R.full;
    full.n = n;
    full.D = M.D0;
    full.S = M.S;
    // The bulge out of S at full resolution (its shape is carried down to the coarse levels).
    report("fit", 0.0, "the bulge, the columns and the brightness gauge"); // a second on M81 at standard, before any sweep
    estimateBulge(full, so);

    R.c0.star_colour = glm::vec3(0.9f);
    R.c0.direct_emission = 0.4;
    const FitTarget targetFull{n, M.obs, M.mono ? glm::vec3(0, 1, 0) : glm::vec3(1)};
    ShapeOptions sFull = so;
    sFull.depth = opt.depth;
    R.colsFull = buildColumns(full, sFull);
    applyBrightnessGauge(opt, M, targetFull, model0, R);

    R.fs = levelFitSettings(opt);
    MapFitOutcome& total = R.total;
    std::vector<float> D = M.D0;
    ColourParams colours = R.c0;
    const auto ts = Clock::now();
    const int levels = M.levels;
    for (int L = 0; L < levels; ++L) {
        const int nl = levelSize(n, levels, L);
        FaceOnMaps maps = levelMaps(full, M.D0, D, n, levels, L);
        // The dust the final level starts from shapes its vertical profiles (shape.h); the shape stays fixed while D
        // is fitted, so the fitted columns are the volume's.
        if (nl == n) full.D_shape = maps.D_shape = maps.D;
        ShapeOptions sl = so;
        sl.depth = opt.depth > 0 ? std::max(2, 2 * int(std::lround(0.5 * opt.depth * nl / n))) : 0;
        if (nl == n) R.colsFull = buildColumns(maps, sl); // S and B carry the gauge already
        const ShapeColumns cols = nl == n ? R.colsFull : buildColumns(maps, sl);
        FitTarget tl{nl, nl == n ? M.obs : resampleSquare(M.obs, n, 3, nl), targetFull.channel_weight};
        R.fs.d_prior = nl == n ? M.D0 : resampleSquare(M.D0, n, 1, nl); // the starting dust, where the light cannot say
        for (float& v : R.fs.d_prior) v = std::isfinite(v) ? std::max(v, 0.0f) : 0.0f;
        const MapFitOutcome o = fitLevel(tl, cols, maps.D, colours, model0, R.fs, L, since(ts), [&](const ConvergencePoint& cp) {
            report("fit", levelProgress(n, levels, L, cp.sweep, R.fs.max_sweeps),
                   "level " + std::to_string(L + 1) + "/" + std::to_string(levels) + " (" + std::to_string(nl) + "^2), sweep " +
                       std::to_string(cp.sweep) + ", objective " + std::to_string(cp.objective));
        });
        addLevelOutcome(o, L == 0, total);
        D = o.D;
        colours = o.colours;
        colours.star_colour = glm::max(colours.star_colour, glm::vec3(0.0f));
        if (M.mono) colours.star_colour = glm::vec3(colours.star_colour.y); // a single band says nothing of colour: grey
        colours.direct_emission = std::max(0.0, colours.direct_emission);
    }
    total.D = D;
    total.colours = colours;
    full.D = D;
    return R;
}

// ---- Stage: the star-colour map -------------------------------------------------------------------------


ColourMap estimateColourMap(const Maps& M, const Fitted& fit, const ModelParams& model0, double t_min)
{
    ColourMap out;
    if (M.mono) return out;
    const int n = M.n;
    const size_t nn = size_t(n) * n;
    const std::vector<float> pred = renderColumns(fit.colsFull, fit.total.D, fit.total.colours, model0, float(t_min));
    const int r = std::max(2, n / 128);
    std::vector<std::vector<float>> N(3, std::vector<float>(nn)), Q(3, std::vector<float>(nn));
    for (size_t t = 0; t < nn; ++t)
        for (int c = 0; c < 3; ++c) {
            const float o = M.obs[3 * t + c], p = pred[3 * t + c];
            const bool ok = std::isfinite(o) && std::isfinite(p);
            N[size_t(c)][t] = ok ? o * p : 0.0f;
            Q[size_t(c)][t] = ok ? p * p : 0.0f;
        }
    std::vector<float> m(3 * nn, 1.0f);
    for (int c = 0; c < 3; ++c) {
        const std::vector<float> Ns = boxBlur(boxBlur(N[size_t(c)], n, n, r), n, n, r), Qs = boxBlur(boxBlur(Q[size_t(c)], n, n, r), n, n, r);
        const double ref = std::max(1e-30, 0.005 * quantile(Qs, 0.9)); // lambda * the disk's typical weight
        for (size_t t = 0; t < nn; ++t) m[3 * t + c] = float((Ns[t] + ref) / (Qs[t] + ref));
    }
    for (size_t t = 0; t < nn; ++t) {
        const double lum = 0.2126 * m[3 * t] + 0.7152 * m[3 * t + 1] + 0.0722 * m[3 * t + 2];
        for (int c = 0; c < 3; ++c) {
            m[3 * t + c] = float(std::clamp(m[3 * t + c] / std::max(lum, 1e-6), 0.2, 5.0));
            out.max_deviation = std::max(out.max_deviation, std::abs(double(m[3 * t + c]) - 1.0));
        }
    }
    out.psnr_g_single = psnr(toImage(pred, n), toImage(M.obs, n)).y;
    if (out.max_deviation > 0.02) out.m = std::move(m); // one colour fits within 2%: no map
    return out;
}

void attachColourMap(GalaxyVolume& vol, const ColourMap& cm, int n)
{
    if (cm.m.empty()) return;
    const double l = vol.voxelSize();
    setStarColorMap(vol, [&](const openvdb::Vec3d& p) {
        const int i = std::clamp(int(std::lround(p.x() / l - 0.5)) + n / 2, 0, n - 1);
        const int j = std::clamp(n / 2 - 1 - int(std::lround(p.y() / l - 0.5)), 0, n - 1);
        const float* c = &cm.m[3 * (size_t(j) * n + i)];
        return openvdb::Vec3s(c[0], c[1], c[2]);
    });
}

// ---- Stage: checks with the reference ray-marcher -------------------------------------------------------

ImageRGB observedTarget(const Preprocessed& vis, double visScale)
{
    const Band& b = vis.cleaned;
    ImageRGB t(b.width, b.height);
    for (size_t q = 0; q < b.pixelCount(); ++q) {
        const bool masked = !vis.segment.label.empty() && vis.segment.label[q] == 2;
        for (int c = 0; c < 3; ++c) {
            const float v = b.data[q * b.channels + (b.channels == 1 ? 0 : c)];
            t.rgb[3 * q + c] = masked || !std::isfinite(v) ? std::numeric_limits<float>::quiet_NaN() : float(v / visScale);
        }
    }
    return t;
}

namespace {

// A perspective view of the volume from (inclination, azimuth), at `radii` times the bounds' half-diagonal (or, with
// `ofDisk`, the disk's larger half-width) from its centre.
ImageRGB previewFrom(const GalaxyVolume& vol, int w, int h, double incl, double az, double fov, double radii, bool ofDisk)
{
    const Bounds b = activeWorldBounds(vol);
    CameraSpec c;
    c.type = CameraType::Perspective;
    c.width = w;
    c.height = h;
    c.inclination_deg = incl;
    c.azimuth_deg = az;
    c.fov_deg = fov;
    c.distance = radii * 0.5 * (ofDisk ? std::max(b.size().x, b.size().y) : glm::length(b.size()));
    return RayMarcher(vol).render(Camera(c, b));
}

// A perspective preview, as a viewer or a fly-by first shows the volume: inclination 65, azimuth 20, 45 degrees
// vertical fov, 3:2, at 1.7 x the bounds' half-diagonal (the disk fills the frame's width).
ImageRGB perspectivePreview(const GalaxyVolume& vol) { return previewFrom(vol, kPreviewW, kPreviewH, 65.0, 20.0, 45.0, 1.7, false); }

// A grazing close-up inside 1.5 radii, where fly-bys and dome shows spend their time: above the disk's edge, one map
// radius from the centre, 8 degrees above the plane (inclination 82, azimuth 30), 60 degrees vertical fov, 16:9.
ImageRGB closeUpPreview(const GalaxyVolume& vol) { return previewFrom(vol, kPreviewW, kCloseUpH, 82.0, 30.0, 60.0, 1.0, true); }

} // namespace

void renderChecks(ReconResult& R, const ReconOptions& opt, const Maps& M, const Fitted& fit, const Scale& sc, const ModelParams& model0,
                  const std::function<void(double, const std::string&)>& step)
{
    // Each view's share of the stage, by its ray-marched pixels (the perspective ones march about twice as far).
    const double wo = kCheckViewPx, obsPx = double(R.visible_input.width) * R.visible_input.height;
    const std::vector<double> cost{4.0 * M.n * M.n, wo * wo, wo * wo / 2, wo * wo / 2, obsPx, 2.0 * kPreviewW * kPreviewH, 2.0 * kPreviewW * kCloseUpH};
    const double all = std::accumulate(cost.begin(), cost.end(), 0.0);
    size_t done = 0;
    double before = 0.0;
    const auto next = [&](const std::string& what) {
        if (step) step(before / all, what);
        before += cost[std::min(done++, cost.size() - 1)];
    };
    next("face-on");
    R.deprojected = toImage(M.obs, M.n);
    R.render_initial = toImage(renderColumns(fit.colsFull, M.D0, fit.c0, model0, float(opt.t_min)), M.n);
    MarchSettings ms;
    ms.t_min = opt.t_min;
    const RayMarcher rm(R.volume, ms);
    CameraSpec face;
    face.width = face.height = M.n;
    R.render_final = rm.render(Camera(face, shapeBounds(fit.colsFull)));
    const Bounds active = activeWorldBounds(R.volume);
    const auto oblique = [&](double incl) {
        CameraSpec c = face;
        c.inclination_deg = incl;
        c.width = kCheckViewPx;
        c.height = incl >= 80.0 ? c.width / 2 : c.width;
        return rm.render(Camera(c, active));
    };
    next("60 degrees");
    R.render_60 = oblique(60.0);
    next("80 degrees");
    R.render_80 = oblique(80.0);
    next("edge-on");
    R.render_edge_on = oblique(90.0);
    R.residual = ImageRGB(M.n, M.n);
    for (size_t q = 0; q < R.residual.rgb.size(); ++q) R.residual.rgb[q] = R.render_final.rgb[q] - R.deprojected.rgb[q];
    // The observed view: the volume as the telescope saw it.
    const Band& in = R.visible_input;
    R.kpc_per_px = sc.kpc_per_px;
    next("observed view");
    R.observed = renderObserved(rm, R.visible.deprojection.geometry, sc.kpc_per_px, in.width, in.height, active);
    R.observed_target = observedTarget(R.visible, M.visScale);
    next("perspective");
    R.perspective = perspectivePreview(R.volume);
    next("close-up");
    R.closeup = closeUpPreview(R.volume);
}

} // namespace galaxy::recon_detail
