// Stage: the volume's texture (recon_stages.h). Where the photograph cannot say what lies above and below the
// plane, the volume gets seeded Perlin noise (MODEL.md §8, the paper's turbulence), renormalised per column so the
// face-on integrals stay those the fit found. Its features are the smallest the volume holds well (kNoiseVoxels
// voxels, and an octave at half that), and its strength is what the fitted volume leaves unexplained where the
// photograph is the truth: the noise-free volume's observed view misses the input by a relative RMS r, so the star
// light and the dust vary by r (relative RMS, capped at kMaxNoise).
#include "galaxy/recon/recon_stages.h"

#include "galaxy/core/format.h"

#include <algorithm>

namespace galaxy::recon_detail {

Texture textureNoise(const ReconOptions& opt, const Maps& M, Fitted& fit, ShapeOptions& so, const ModelParams& model, const Preprocessed& vis,
                     const Scale& sc)
{
    Texture t;
    so.noise_scale_voxels = kNoiseVoxels;
    so.noise_scale_kpc = kNoiseVoxels * fit.colsFull.voxel_kpc; // what the report says
    so.dust_noise = so.star_noise = 0.0;
    if (!opt.noise) {
        t.note = "off (--no-noise)";
        return t;
    }
    t.residual = observedResidual(opt, M, fit, so, model, vis, sc);
    so.star_noise = so.dust_noise = std::min(kMaxNoise, t.residual);
    t.note = "the noise-free volume's observed view misses the input by a relative RMS of " + formatNumber(t.residual);
    if (so.star_noise > 0.0 || so.dust_noise > 0.0) {
        ShapeOptions sf = so;
        sf.depth = opt.depth;
        fit.colsFull = buildColumns(fit.full, sf); // the fit's columns with the texture: the same integrals
    }
    return t;
}

} // namespace galaxy::recon_detail
