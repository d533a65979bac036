// Stage: the face-on maps on the fit grid (recon_stages.h): the fit's target, the star light S and the initial
// dust D0.
#include "galaxy/recon/recon_stages.h"

#include "galaxy/core/error.h"
#include "galaxy/core/stats.h"
#include "galaxy/image/filters.h"

#include <glm/trigonometric.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

namespace galaxy::recon_detail {

namespace {

// The star light S on the map: the stars band, else the visible image's reddest channel (least extinguished), faded
// out within a few sigmas of the sky, normalised by its 99.9th percentile.
void starLightMap(Maps& M, const ReconOptions& opt, const Inputs& in, const std::vector<Preprocessed>& pre)
{
    const Band& fv = pre[0].deprojection.face_on;
    const int F = M.F, n = M.n;
    if (in.iStars >= 0) {
        const Band lum = luminance(pre[size_t(in.iStars)].deprojection.face_on);
        M.S = resampleSquare(lum.data, F, 1, n);
        M.starSource = "stars band " + opt.stars;
    } else {
        M.S = resampleSquare(channelOf(fv, 0).data, F, 1, n);
        M.starSource = M.mono ? "visible image (single band)" : "visible image, red channel";
    }
    for (float& v : M.S) v = std::isfinite(v) ? std::max(v, 0.0f) : 0.0f;
    // Star light within a few sigmas of the sky is sky, not galaxy: none (and no voxels) below one sigma, all of it
    // from three, smoothstep between, so that the disk fades out instead of ending at a threshold. The sigma is the
    // texel's own, as the segment's threshold is its blurred pixels': the sky's, through the de-projection, the
    // segment's weight and the smoothing (Denoising). A sky clipped to black has none: its photographer has put the
    // sky at 0, and all light above it is the galaxy's.
    {
        const Preprocessed& p = pre[size_t(in.iStars >= 0 ? in.iStars : 0)];
        double sigma = 0;
        if (in.iStars >= 0) {
            for (double v : p.sky.sigma) sigma += v / p.sky.sigma.size();
        } else {
            sigma = p.sky.sigma.empty() ? 0.0 : p.sky.sigma[0];
        }
        const std::vector<float> gain = p.denoise.noise_gain.empty() ? std::vector<float>(M.S.size(), 1.0f)
                                                                      : resampleSquare(p.denoise.noise_gain.data, F, 1, n);
        for (size_t q = 0; q < M.S.size(); ++q) {
            const double s = sigma * (std::isfinite(gain[q]) ? gain[q] : 1.0f);
            const double t = s > 0.0 ? std::clamp((M.S[q] / s - 1.0) / 2.0, 0.0, 1.0) : 1.0;
            M.S[q] = float(M.S[q] * t * t * (3.0 - 2.0 * t));
        }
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

// An HII knot's colour is emission (Halpha and Hbeta without the green), which starlight through the model's dust
// can only imitate with an opaque clump: scattered blue over a reddened red. NGC 300's knots took the dust to the
// fit's bound (a face-on V optical depth of 5, in a disk of 0.001 to 1 around them): rings of dust around each one,
// and a row of black beads in its edge-on view. So on the knots preprocessing kept for their colour
// (StarMask::knots), grown into their nebula (the texels around whose green excess g = ln G - (ln R + ln B)/2 is
// short of their surroundings' by the stellar locus' tolerance), the fit's target takes the colour of the disk
// around: the median chroma (G/R, B/R) of the texels up to two out, with the red channel kept, from which the star
// light S is taken when there is no stars band. The star-colour map (stage_colour.cpp), fitted to the observed
// colour afterwards, gives the knots their pink back.

constexpr int kKnotRing = 2;      // texels out from a knot that say the disk's colour around it
constexpr int kKnotGrowth = 8;    // texels a knot's nebula may reach beyond its compact core
// A texel is the knot's nebula when its green excess is short of the disk's by what makes a compact source "off the
// stellar locus" at least (StarOptions::locus_tolerance's floor). Not the tolerance the picture's field stars set:
// that is their spread of colours (stars of every type), and a texel is compared with the disk around it.
const double kKnotTolerance = StarOptions{}.locus_tolerance;

// The texels at Chebyshev distance r0..r1 from `region` that are on no knot (taken) and have three positive channels.
std::vector<size_t> ringAround(const std::vector<size_t>& region, const Mask& taken, const std::vector<float>& rgb, int n, int r0, int r1)
{
    Mask inner(n, n), seen(n, n);
    for (size_t t : region) {
        const int x = int(t % n), y = int(t / n);
        for (int yy = std::max(0, y - r0 + 1); yy <= std::min(n - 1, y + r0 - 1); ++yy)
            for (int xx = std::max(0, x - r0 + 1); xx <= std::min(n - 1, x + r0 - 1); ++xx) inner[size_t(yy) * n + xx] = 1;
    }
    std::vector<size_t> ring;
    for (size_t t : region) {
        const int x = int(t % n), y = int(t / n);
        for (int yy = std::max(0, y - r1); yy <= std::min(n - 1, y + r1); ++yy)
            for (int xx = std::max(0, x - r1); xx <= std::min(n - 1, x + r1); ++xx) {
                const size_t u = size_t(yy) * n + xx;
                const float* c = &rgb[3 * u];
                if (inner[u] || taken[u] || seen[u] || !(c[0] > 0.0f && c[1] > 0.0f && c[2] > 0.0f)) continue;
                seen[u] = 1;
                ring.push_back(u);
            }
    }
    return ring;
}

double greenExcess(const float* c)
{
    return c[0] > 0.0f && c[1] > 0.0f && c[2] > 0.0f ? std::log(c[1]) - 0.5 * (std::log(c[0]) + std::log(c[2])) : std::nan("");
}

// Grows `region` (marked in `taken`), up to kKnotGrowth texels out, into the connected texels whose green excess is
// short by tol of the disk's around it (the median over 3 to 3 + kKnotGrowth texels out, taken once).
void growIntoNebula(std::vector<size_t>& region, Mask& taken, const std::vector<float>& rgb, int n, double tol)
{
    std::vector<double> g;
    for (size_t u : ringAround(region, taken, rgb, n, 3, 3 + kKnotGrowth)) g.push_back(greenExcess(&rgb[3 * u]));
    if (g.size() < 8) return;
    const double cut = median(g) - tol;
    std::vector<size_t> front = region, next;
    for (int step = 0; step < kKnotGrowth && !front.empty(); ++step) {
        next.clear();
        for (size_t t : front) {
            const int x = int(t % n), y = int(t / n);
            const int nx[4] = {x - 1, x + 1, x, x}, ny[4] = {y, y, y - 1, y + 1};
            for (int k = 0; k < 4; ++k) {
                if (nx[k] < 0 || ny[k] < 0 || nx[k] >= n || ny[k] >= n) continue;
                const size_t u = size_t(ny[k]) * n + nx[k];
                if (!taken[u] && greenExcess(&rgb[3 * u]) < cut) taken[u] = 1, next.push_back(u);
            }
        }
        region.insert(region.end(), next.begin(), next.end());
        front.swap(next);
    }
}

void knotsInSurroundingColour(Maps& M, const Preprocessed& vis)
{
    M.observed = M.obs;
    if (M.mono || vis.knots_face_on.empty()) return;
    const int n = M.n;
    const std::vector<float> k = resampleSquare(vis.knots_face_on.data, M.F, 1, n);
    Mask taken(n, n);
    for (size_t t = 0; t < k.size(); ++t) taken[t] = k[t] > 0.1f;
    std::vector<std::vector<size_t>> regions = connectedParts(taken);
    for (std::vector<size_t>& region : regions) growIntoNebula(region, taken, M.obs, n, kKnotTolerance);
    M.knots = Mask(n, n);
    std::vector<float> g, b;
    for (const std::vector<size_t>& region : regions) {
        g.clear(), b.clear();
        for (size_t u : ringAround(region, taken, M.obs, n, 1, kKnotRing))
            g.push_back(M.obs[3 * u + 1] / M.obs[3 * u]), b.push_back(M.obs[3 * u + 2] / M.obs[3 * u]);
        if (g.size() < 4) continue; // too little disk around it to say its colour
        const float gr = float(median(g)), br = float(median(b));
        for (size_t t : region) {
            float* c = &M.obs[3 * t];
            if (!(c[0] > 0.0f)) continue;
            c[1] = c[0] * gr, c[2] = c[0] * br;
            M.knots[t] = 1;
        }
    }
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
    M.visScale = std::max(1e-30, quantile(channelOf(luminance(fv), 0).data, 0.999));
    // The photograph sees the disk through a path 1/cos i longer than face-on: an optically thin disk's face-on
    // radiance is the observed surface brightness times cos i.
    M.brightness = std::cos(glm::radians(pre[0].deprojection.geometry.inclination_deg));
    for (float& v : M.obs) v = float(v / M.visScale * M.brightness);
    knotsInSurroundingColour(M, pre[0]);

    starLightMap(M, opt, in, pre);
    initialDustMap(M, opt, in, pre, model0);
    return M;
}

} // namespace galaxy::recon_detail
