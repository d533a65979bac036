// Stage: the checks with the reference ray-marcher (recon_stages.h): the face-on, oblique and observed views and
// the report's previews.
#include "galaxy/recon/recon_stages.h"

#include "galaxy/recon/observed.h"
#include "galaxy/render/camera.h"
#include "galaxy/render/raymarch.h"

#include <glm/geometric.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <optional>

namespace galaxy::recon_detail {

ImageRGB observedTarget(const Preprocessed& vis, double visScale)
{
    const Band& b = vis.cleaned;
    ImageRGB t(b.width, b.height);
    for (size_t q = 0; q < b.pixelCount(); ++q) {
        const bool masked = !vis.segment.label.empty() && vis.segment.label[q] == 2;
        for (int c = 0; c < 3; ++c) {
            const float v = b.data[q * b.channels + (b.channels == 1 ? 0 : c)];
            t.data[3 * q + c] = masked || !std::isfinite(v) ? std::numeric_limits<float>::quiet_NaN() : float(v / visScale);
        }
    }
    return t;
}

namespace {

// A perspective view of the volume from (inclination, azimuth), at `radii` times the bounds' half-diagonal (or, with
// `ofDisk`, the disk's larger half-width) from its centre.
ImageRGB previewFrom(const RayMarcher& rm, const Bounds& b, int w, int h, double incl, double az, double fov, double radii,
                     bool ofDisk)
{
    CameraSpec c;
    c.type = CameraType::Perspective;
    c.width = w;
    c.height = h;
    c.inclination_deg = incl;
    c.azimuth_deg = az;
    c.fov_deg = fov;
    c.distance = radii * 0.5 * (ofDisk ? std::max(b.size().x, b.size().y) : glm::length(b.size()));
    return rm.render(Camera(c, b));
}

// A perspective preview, as a viewer or a fly-by first shows the volume: inclination 65, azimuth 20, 45 degrees
// vertical fov, 3:2, at 1.7 x the bounds' half-diagonal (the disk fills the frame's width).
ImageRGB perspectivePreview(const RayMarcher& rm, const Bounds& b)
{
    return previewFrom(rm, b, kPreviewW, kPreviewH, 65.0, 20.0, 45.0, 1.7, false);
}

// A grazing close-up inside 1.5 radii, where fly-bys and dome shows spend their time: above the disk's edge, one map
// radius from the centre, 8 degrees above the plane (inclination 82, azimuth 30), 60 degrees vertical fov, 16:9.
ImageRGB closeUpPreview(const RayMarcher& rm, const Bounds& b)
{
    return previewFrom(rm, b, kPreviewW, kCloseUpH, 82.0, 30.0, 60.0, 1.0, true);
}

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
    R.deprojected = toImage(M.observed, M.n);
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
    for (size_t q = 0; q < R.residual.data.size(); ++q) R.residual.data[q] = R.render_final.data[q] - R.deprojected.data[q];
    // The observed view: the volume as the telescope saw it.
    const Band& in = R.visible_input;
    R.kpc_per_px = sc.kpc_per_px;
    next("observed view");
    R.observed = renderObserved(rm, R.visible.deprojection.geometry, sc.kpc_per_px, in.width, in.height, active);
    R.observed_target = observedTarget(R.visible, M.visScale);
    // The previews at the renderer's default settings, as `galaxyvdb render` shows the file; one marcher (its march
    // mask) for both, and the checks' own where the settings are the same.
    const MarchSettings defaults;
    std::optional<RayMarcher> own;
    if (defaults.t_min != ms.t_min) own.emplace(R.volume, defaults);
    const RayMarcher& prm = own ? *own : rm;
    next("perspective");
    R.perspective = perspectivePreview(prm, active);
    next("close-up");
    R.closeup = closeUpPreview(prm, active);
}

} // namespace galaxy::recon_detail
