// Stage: the star-colour map (recon_stages.h) and its grid on the volume.
#include "galaxy/recon/recon_stages.h"

#include "galaxy/core/stats.h"
#include "galaxy/image/filters.h"
#include "galaxy/image/metrics.h"

#include <algorithm>
#include <cmath>

namespace galaxy::recon_detail {

ColourMap estimateColourMap(const Maps& M, const Fitted& fit, const ModelParams& model0, double t_min)
{
    ColourMap out;
    if (M.mono) return out;
    const int n = M.n;
    const size_t nn = size_t(n) * n;
    const std::vector<float> pred = renderColumns(fit.colsFull, fit.total.D, fit.total.colours, model0, float(t_min));
    const int r = std::max(2, n / 128);
    std::vector<Image<float>> N(3, Image<float>(n, n)), Q(3, Image<float>(n, n));
    for (size_t t = 0; t < nn; ++t)
        for (int c = 0; c < 3; ++c) {
            const float o = M.observed[3 * t + c], p = pred[3 * t + c];
            const bool ok = std::isfinite(o) && std::isfinite(p);
            N[size_t(c)][t] = ok ? o * p : 0.0f;
            Q[size_t(c)][t] = ok ? p * p : 0.0f;
        }
    std::vector<float> m(3 * nn, 1.0f);
    for (int c = 0; c < 3; ++c) {
        const Image<float> Ns = boxBlur(boxBlur(N[size_t(c)], r), r), Qs = boxBlur(boxBlur(Q[size_t(c)], r), r);
        const double ref = std::max(1e-30, 0.005 * quantile(Qs.data, 0.9)); // lambda * the disk's typical weight
        for (size_t t = 0; t < nn; ++t) m[3 * t + c] = float((Ns[t] + ref) / (Qs[t] + ref));
    }
    for (size_t t = 0; t < nn; ++t) {
        // An HII knot (stage_maps.cpp: the dust fit saw the disk's colour there) takes its own texel's ratio, brightness
        // included: its light is emission of its own colour and brightness, bright enough to need no smoothing.
        const bool knot = !M.knots.empty() && M.knots[t];
        if (knot)
            for (int c = 0; c < 3; ++c) {
                const double o = M.observed[3 * t + c], p = pred[3 * t + c];
                m[3 * t + c] = std::isfinite(o) && std::isfinite(p) && p > 0.0 ? float(o / p) : 1.0f;
            }
        const double lum = knot ? 1.0 : 0.2126 * m[3 * t] + 0.7152 * m[3 * t + 1] + 0.0722 * m[3 * t + 2];
        for (int c = 0; c < 3; ++c) {
            m[3 * t + c] = float(std::clamp(m[3 * t + c] / std::max(lum, 1e-6), 0.2, 5.0));
            out.max_deviation = std::max(out.max_deviation, std::abs(double(m[3 * t + c]) - 1.0));
        }
    }
    out.psnr_g_single = psnr(toImage(pred, n), toImage(M.observed, n)).y;
    if (out.max_deviation > 0.02) out.m = std::move(m); // one colour fits within 2%: no map
    return out;
}

void attachColourMap(GalaxyVolume& vol, const ColourMap& cm, int n)
{
    if (cm.m.empty()) return;
    const double l = vol.voxelSize();
    setStarColorPlane(vol, [&](double x, double y) {
        const int i = std::clamp(int(std::lround(x / l - 0.5)) + n / 2, 0, n - 1);
        const int j = std::clamp(n / 2 - 1 - int(std::lround(y / l - 0.5)), 0, n - 1);
        const float* c = &cm.m[3 * (size_t(j) * n + i)];
        return openvdb::Vec3s(c[0], c[1], c[2]);
    });
}

} // namespace galaxy::recon_detail
