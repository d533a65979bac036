// The faint disk smoothed to a signal-to-noise ratio (preprocess.h, DenoiseOptions): adaptive smoothing after
// ASMOOTH (Ebeling, White & Rangarajan 2006, MNRAS 368, 65).
//
// Why: beyond the arms a photograph's disk is a few sky sigmas per pixel. Taken pixel by pixel, that noise becomes
// the volume: its star light follows the noise (a ragged rim where it crosses the sky cut), and its colour, which the
// dust is fitted from, is noise too (speckled dust). Smoothing every pixel to one S/N keeps what the image measures
// and no more: the arms, the knots and the nucleus are bright enough to stay as taken.
//
// The noise of a smoothed face-on pixel is propagated, not assumed: a unit white noise on the input grid goes
// through the same de-projection (its interpolation and stretch correlate neighbours), then through each kernel; its
// RMS there, times the sky's sigma and the segment's fade at the pixel (the band was multiplied by it), is the
// pixel's noise at that scale.
#include "galaxy/image/filters.h"
#include "galaxy/preprocess/preprocess.h"

#include <algorithm>
#include <cmath>
#include <random>

namespace galaxy {

namespace {

// The RMS of the finite pixels within 0.8 of the grid's half-width of its centre (away from the crop's edge).
double centralRms(const Image<float>& img)
{
    const double c = 0.5 * (img.width - 1), r = 0.8 * c;
    double s = 0.0;
    size_t n = 0;
    for (int y = 0; y < img.height; ++y)
        for (int x = 0; x < img.width; ++x) {
            const float v = img.at(x, y);
            if (std::hypot(x - c, y - c) > r || !std::isfinite(v)) continue;
            s += double(v) * v;
            ++n;
        }
    return n ? std::sqrt(s / n) : 0.0;
}

// One rung of the ladder: the channels, the segment's fade and the unit noise's RMS at one scale.
struct Rung {
    std::vector<Image<float>> v;
    Image<float> w;
    double unit = 0.0;
};

// The kernel must not carry light outward, over the segment's fade and beyond the map radius: where the pixel's own
// fade (GalaxySegment::fade) is below the kernel's mean fade, the smoothed light is dimmed by their ratio (the fade's
// profile kept).
Rung rung(const Band& faceOn, const Image<float>& weight, const Image<float>& noise, double s)
{
    Rung r;
    for (int c = 0; c < faceOn.channels; ++c) r.v.push_back(gaussianBlur(channelOf(faceOn, c), s));
    r.w = gaussianBlur(weight, s);
    for (size_t q = 0; q < r.w.size(); ++q) {
        const float f = r.w[q] > 0.0f ? std::min(1.0f, std::max(0.0f, weight[q]) / r.w[q]) : 0.0f;
        for (Image<float>& v : r.v) v[q] *= f;
        r.w[q] *= f; // the noise's weight: min(the kernel's, the pixel's)
    }
    r.unit = centralRms(gaussianBlur(noise, s));
    return r;
}

double snrAt(const Rung& r, size_t q, double sigma)
{
    double sum = 0.0;
    for (const Image<float>& v : r.v) sum += v[q];
    const double n = sigma * r.unit * r.w[q];
    return n > 0.0 ? sum / n : std::numeric_limits<double>::infinity();
}

// The robust sigma (1.4826 MAD) of v / norm.
double robustSigma(std::vector<float>& v, double norm)
{
    if (v.size() < 100) return 0.0;
    const double m = medianInPlace(v);
    for (float& x : v) x = float(std::abs(x - m));
    return 1.4826 * medianInPlace(v) / norm;
}

// Channel c's noise where the sky has none (clipped to black, or one 8-bit code: its MAD is 0): that of the galaxy's
// faint half, from each pixel's difference to its four neighbours' mean (white noise: 1.25 sigma^2), robustly, over
// the galaxy's pixels below its median level whose 3 x 3 neighbourhood is galaxy too and no removed star. Pixels
// within 3 sigmas of the clip are then left out (its floor narrows their spread) and the sigma measured again, once:
// in a stretched photograph the noise grows with the level, and a second step up runs away with it (NGC 300: 0.00096,
// 0.00166, then 0.00267).
// On NGC 1433, whose sky is measured, it gives 0.00132 / 0.00111 / 0.00107 against the sky's 0.00136 / 0.00135 /
// 0.00090. The difference also holds the light's curvature (v / 4 h^2 for a disk of scale h px): where Immerkaer's
// kernel (1996, CVIU 64, 300: [1 -2 1; -2 4 -2; 1 -2 1], blind to any quadratic, white noise 6 sigma) sees under a
// quarter of it, the residual is the curvature of a noise-free rendering, and there is no noise. (Immerkaer's alone
// gives 0.00077 on NGC 1433: the photograph's noise is correlated, and that high-pass sees less of it.)
double faintDiskSigma(const Preprocessed& p, int c)
{
    const Band& b = p.cleaned;
    const int w = b.width, h = b.height;
    const auto galaxy = [&](size_t i) {
        return (p.segment.label.empty() || p.segment.label[i] == 1) && (p.stars.mask.empty() || p.stars.mask[i] == StarMask::Kept) &&
               b.data[i * b.channels + c] > 0.0f;
    };
    std::vector<float> levels;
    for (size_t i = 0; i < b.pixelCount(); ++i)
        if (galaxy(i)) levels.push_back(b.data[i * b.channels + c]);
    if (levels.size() < 100) return 0.0;
    const double faint = medianInPlace(levels);
    static const int kK[3][3] = {{1, -2, 1}, {-2, 4, -2}, {1, -2, 1}};
    double sigma = 0.0, quadBlind = 0.0;
    for (int pass = 0; pass < 2; ++pass) {
        std::vector<float> diff, imm;
        for (int y = 1; y + 1 < h; ++y)
            for (int x = 1; x + 1 < w; ++x) {
                const double v = b.at(x, y, c);
                if (!(v <= faint) || v < 3.0 * sigma) continue;
                double r = 0.0;
                bool ok = true;
                for (int j = -1; j <= 1 && ok; ++j)
                    for (int i = -1; i <= 1 && ok; ++i) {
                        ok = galaxy(size_t(y + j) * w + x + i);
                        r += kK[j + 1][i + 1] * double(b.at(x + i, y + j, c));
                    }
                if (!ok) continue;
                diff.push_back(float(v - 0.25 * (b.at(x - 1, y, c) + b.at(x + 1, y, c) + b.at(x, y - 1, c) + b.at(x, y + 1, c))));
                imm.push_back(float(r));
            }
        if (diff.size() < 100) break;
        sigma = robustSigma(diff, std::sqrt(1.25));
        quadBlind = robustSigma(imm, 6.0);
    }
    return quadBlind >= 0.25 * sigma ? sigma : 0.0;
}

// Where each pixel's S/N crosses `target` on the ladder: the two rungs and the blend between them (the widest rung
// with t = 1 where none reaches it), filled in scale by scale.
struct Choice {
    int k = -1; ///< the upper rung; -1: not yet chosen
    float t = 1.0f;
};

// Chooses, on rung k (cur) after rung k - 1 (prev), the pixels whose S/N first reaches `target` there.
void choose(std::vector<Choice>& ch, const Rung& prev, const Rung& cur, int k, bool last, double sigma, double target)
{
    for (size_t q = 0; q < ch.size(); ++q) {
        if (ch[q].k >= 0) continue;
        const double a = snrAt(prev, q, sigma), b = snrAt(cur, q, sigma);
        if (!(b >= target) && !last) continue;
        ch[q].k = k;
        ch[q].t = float(b >= target && b > a ? std::clamp((target - a) / (b - a), 0.0, 1.0) : 1.0);
    }
}

// Each channel's pixel noise into d (the sky's, else the faint disk's); returns the channels' sum's (independent
// channels).
double pixelNoise(const Preprocessed& p, Denoising& d)
{
    double sigma = 0.0;
    d.sigma_from = "sky";
    for (int c = 0; c < p.cleaned.channels; ++c) {
        const double sky = c < int(p.sky.sigma.size()) ? p.sky.sigma[size_t(c)] : 0.0;
        d.sigma.push_back(sky > 0.0 ? sky : faintDiskSigma(p, c));
        if (!(sky > 0.0)) d.sigma_from = "the faint disk's pixel differences";
        sigma += d.sigma.back() * d.sigma.back();
    }
    return std::sqrt(sigma);
}

} // namespace

void denoiseFaceOn(Preprocessed& p, const DenoiseOptions& opt, const DeprojectOptions& dopt)
{
    Band& fo = p.deprojection.face_on;
    if (!(opt.snr > 0.0) || fo.empty()) return;
    Denoising& d = p.denoise;
    const double sigma = pixelNoise(p, d);
    if (!(sigma > 0.0)) {
        d = Denoising{};
        return;
    }
    // The segment's fade and a unit white noise, on the face-on grid (one de-projection, a channel each).
    const Band& in = p.cleaned;
    Band fadeNoise(in.width, in.height, 2);
    std::mt19937 rng(1);
    std::normal_distribution<float> unit(0.0f, 1.0f);
    for (size_t q = 0; q < in.pixelCount(); ++q) {
        fadeNoise.data[2 * q] = p.segment.fade.empty() ? 1.0f : p.segment.fade[q];
        fadeNoise.data[2 * q + 1] = unit(rng);
    }
    const Band both = deprojectOnGrid(fadeNoise, p, dopt);
    const Image<float> wFo = channelOf(both, 0), nFo = channelOf(both, 1);

    d.scales_px = {0.0};
    for (double s = 1.0; s <= opt.max_scale_px * (1.0 + 1e-9); s *= std::sqrt(2.0)) d.scales_px.push_back(s);
    const size_t n = fo.pixelCount();
    const int nc = fo.channels;
    const double colourSnr = std::max(opt.snr, opt.colour_snr);
    // The light (the channels' sum) is smoothed to opt.snr, its colour (each channel's share) to colour_snr.
    std::vector<Choice> light(n), colour(n);
    d.noise_gain = Image<float>(fo.width, fo.height);
    std::vector<float> sum(n, 0.0f), lightV(n * size_t(nc), 0.0f), share(n * size_t(nc), -1.0f), scale(n, 0.0f);
    const auto take = [&](const Rung& lo, const Rung& hi, int k, bool isLight, size_t q) {
        const Choice& c = isLight ? light[q] : colour[q];
        if (c.k != k) return;
        const double t = k == 0 ? 1.0 : c.t;
        const auto blend = [&](int ch) { return (1.0 - t) * lo.v[size_t(ch)][q] + t * hi.v[size_t(ch)][q]; };
        double s = 0.0;
        for (int ch = 0; ch < nc; ++ch) s += blend(ch);
        if (isLight) {
            sum[q] = float(s);
            for (int ch = 0; ch < nc; ++ch) lightV[q * nc + ch] = float(blend(ch));
            scale[q] = float(k == 0 ? 0.0 : (1.0 - t) * d.scales_px[size_t(k) - 1] + t * d.scales_px[size_t(k)]);
            d.noise_gain[q] = float((1.0 - t) * lo.unit * lo.w[q] + t * hi.unit * hi.w[q]);
            return;
        }
        if (s > 0.0) // a colour: else the light's own channels stand
            for (int ch = 0; ch < nc; ++ch) share[q * nc + ch] = float(blend(ch) / s);
    };
    Rung prev = rung(fo, wFo, nFo, 0.0);
    d.unit_noise.push_back(prev.unit);
    for (size_t q = 0; q < n; ++q) {
        // Off the galaxy (no fade), and where the pixel is bright enough itself: as taken.
        if (!(wFo[q] > 0.0f) || snrAt(prev, q, sigma) >= opt.snr) light[q].k = 0;
        if (!(wFo[q] > 0.0f) || snrAt(prev, q, sigma) >= colourSnr) colour[q].k = 0;
        take(prev, prev, 0, true, q);
        take(prev, prev, 0, false, q);
    }
    for (size_t k = 1; k < d.scales_px.size(); ++k) {
        const Rung cur = rung(fo, wFo, nFo, d.scales_px[k]);
        d.unit_noise.push_back(cur.unit);
        const bool last = k + 1 == d.scales_px.size();
        choose(light, prev, cur, int(k), last, sigma, opt.snr);
        choose(colour, prev, cur, int(k), last, sigma, colourSnr);
        for (size_t q = 0; q < n; ++q) take(prev, cur, int(k), true, q), take(prev, cur, int(k), false, q);
        prev = cur;
    }
    std::vector<float> used;
    for (size_t q = 0; q < n; ++q) {
        if (wFo[q] > 0.0f && scale[q] > 0.0f) used.push_back(scale[q]);
        if (light[q].k == 0 && colour[q].k == 0) continue; // as taken (NaN stays NaN)
        for (int ch = 0; ch < nc; ++ch)
            if (std::isfinite(fo.data[q * nc + ch]))
                fo.data[q * nc + ch] = sum[q] > 0.0f && share[q * nc] >= 0.0f ? sum[q] * share[q * nc + ch] : lightV[q * nc + ch];
    }
    d.smoothed = used.size();
    d.median_scale_px = used.empty() ? 0.0 : medianInPlace(used);
}

} // namespace galaxy
