// Stage: the options checked and the input bands read (recon_stages.h).
#include "galaxy/recon/recon_stages.h"

#include "galaxy/core/error.h"
#include "galaxy/core/format.h"
#include "galaxy/preprocess/preprocess.h"
#include "galaxy/recon/recon_limits.h"

#include <cmath>
#include <optional>
#include <string>

namespace galaxy::recon_detail {

namespace {

void checkPositive(const std::optional<double>& v, const std::string& what)
{
    if (v && !(*v > 0.0 && std::isfinite(*v)))
        throw InputError(what + " must be a positive number, got " + std::to_string(*v));
}

} // namespace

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
    const DenoiseOptions& dn = opt.preprocess.denoise;
    if (!(dn.snr >= 0.0 && dn.snr <= kMaxSmoothSnr) || !(dn.colour_snr >= 0.0 && dn.colour_snr <= 4.0 * kMaxSmoothSnr) ||
        !(dn.max_scale_px >= 1.0 && dn.max_scale_px <= 64.0))
        throw InputError("the faint disk's smoothing (--smooth-snr) must be between 0 (off) and " + formatNumber(kMaxSmoothSnr, 6) +
                         " noise sigmas, got " + formatNumber(dn.snr, 6));
}

Inputs readInputs(const ReconOptions& opt)
{
    Inputs in;
    // Its pre-processing needs at least what the geometry alone does: refused from the header when that cannot fit.
    requireGeometryMemory(opt.visible, "pre-processing");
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

} // namespace galaxy::recon_detail
