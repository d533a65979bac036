// The pre-processing chain (paper §5): sky, stars, moments, segmentation and geometry, de-projection; one band or
// several bands of one galaxy on one grid.
#include "galaxy/preprocess/preprocess.h"

#include "galaxy/core/error.h"
#include "galaxy/core/format.h"
#include "galaxy/core/memory.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

namespace galaxy {

namespace {

// Each band's own cleaning: its sky level and gradient, then its stars and blanks.
void cleanBand(const Band& band, const PreprocessOptions& opt, Preprocessed& p)
{
    checkHasSignal(band);
    p.cleaned = band;
    // Sky first, so that star contrast and thresholds are relative to zero
    p.sky = estimateSky(band, opt.sky);
    subtractSky(p.cleaned, p.sky);
    if (opt.sky_gradient) {
        p.sky_plane = fitSkyPlane(p.cleaned, opt.sky_plane);
        subtractSkyPlane(p.cleaned, p.sky_plane);
    }
    // Stars (and blanks) replaced before the moments, so they bias neither the moments nor the fit
    StarOptions so = opt.stars;
    if (!opt.remove_stars) so.nsigma = std::numeric_limits<double>::infinity(); // blanks are still filled
    p.stars = removeStars(p.cleaned, so);
}

// The knots' mask on the band's face-on grid (a 0/1 picture through the same resampling).
void deprojectKnots(const PreprocessOptions& opt, Preprocessed& p)
{
    const Mask& k = p.stars.knots;
    if (std::find(k.data.begin(), k.data.end(), uint8_t(1)) == k.data.end()) return;
    Band b(k.width, k.height, 1);
    for (size_t i = 0; i < k.size(); ++i) b[i] = float(k[i]);
    p.knots_face_on = deprojectOnGrid(b, p, opt.deproject);
}

} // namespace

Band deprojectOnGrid(const Band& b, const Preprocessed& p, const DeprojectOptions& opt)
{
    DeprojectOptions o = opt;
    o.crop_radius_px = p.deprojection.radius_px; // the band's grid, without the segment's fade
    return deproject(b, p.moments, o).face_on;
}

std::uint64_t geometryPeakBytes(const ImageShape& shape)
{
    const std::uint64_t pixels = std::uint64_t(std::max(0, shape.width)) * std::uint64_t(std::max(0, shape.height));
    return pixels * (70 + 10 * std::uint64_t(std::max(1, shape.channels))) + (std::uint64_t(64) << 20);
}

ImageShape requireGeometryMemory(const std::string& path, const std::string& job)
{
    const ImageShape shape = readImageShape(path);
    requireMemory(geometryPeakBytes(shape), path + ": " + job + " a " + std::to_string(shape.width) + " x " + std::to_string(shape.height) + " picture",
                  "bin or crop it (half the width and height needs a quarter)");
    return shape;
}

Preprocessed preprocess(const Band& band, const PreprocessOptions& opt)
{
    if (const auto& c = opt.deproject.centre) {
        // A centre off the picture (--center 1e308,1e308) would surface as a fit's internal complaint: say what it is.
        if (!std::isfinite((*c)[0]) || !std::isfinite((*c)[1]) || (*c)[0] < -0.5 || (*c)[1] < -0.5 || (*c)[0] > band.width - 0.5 ||
            (*c)[1] > band.height - 0.5)
            throw InputError(band.path + ": the centre (" + formatNumber((*c)[0]) + ", " + formatNumber((*c)[1]) +
                             ") is outside the picture (" + std::to_string(band.width) + " x " + std::to_string(band.height) +
                             " pixels, x from 0 to " + std::to_string(band.width - 1) + ", y from 0 to " + std::to_string(band.height - 1) + ")");
    }
    Preprocessed p;
    cleanBand(band, opt, p);
    p.moments = measureMoments(p.cleaned, opt.moments);
    p.raw_moments = p.moments;
    if (opt.segment_galaxy) {
        p.segment = segmentGalaxy(p.cleaned, p.moments, opt.segment);
        if (opt.ellipse_geometry && p.segment.ellipse_geometry) {
            p.moments.cx = p.segment.cx;
            p.moments.cy = p.segment.cy;
            p.moments.pa_deg = p.segment.pa_deg;
            p.moments.axis_ratio = p.segment.axis_ratio;
        }
    }
    p.deprojection = deprojectGalaxy(p.cleaned, p.moments, p.segment, opt.deproject);
    if (!opt.deproject.resample) return p; // the geometry alone
    deprojectKnots(opt, p);
    denoiseFaceOn(p, opt.denoise, opt.deproject);
    return p;
}

std::vector<Preprocessed> preprocessBands(const std::vector<Band>& bands, size_t reference, const PreprocessOptions& opt)
{
    if (bands.empty()) throw InputError("no bands to pre-process");
    if (reference >= bands.size()) throw InputError("reference band " + std::to_string(reference) + " of " + std::to_string(bands.size()));
    checkSameGrid(bands);
    std::vector<Preprocessed> out(bands.size());
    out[reference] = preprocess(bands[reference], opt);
    const Moments& ref = out[reference].moments;
    for (size_t k = 0; k < bands.size(); ++k) {
        if (k == reference) continue;
        Preprocessed& p = out[k];
        cleanBand(bands[k], opt, p);
        // One geometry and crop for all bands: those of the reference
        p.moments = ref;
        p.raw_moments = out[reference].raw_moments;
        p.segment = out[reference].segment;
        p.deprojection = deprojectGalaxy(p.cleaned, ref, p.segment, opt.deproject);
        deprojectKnots(opt, p);
        denoiseFaceOn(p, opt.denoise, opt.deproject);
    }
    return out;
}

} // namespace galaxy
