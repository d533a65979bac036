// Stage: the physical scale and the shape scaled to the galaxy (recon_stages.h).
#include "galaxy/recon/recon_stages.h"

#include "galaxy/core/error.h"
#include "galaxy/core/format.h"

#include <cstdio>

namespace galaxy::recon_detail {

Scale physicalScale(const ReconOptions& opt, const Band& visible, const Maps& M)
{
    Scale sc;
    const double halfPx = 0.5 * M.F; // the map square spans F face-on pixels
    const DiskProfile dp = fitDiskProfile(M.S, M.n);
    // A measured scale length counts when the map's half-width spans at least two of them: the light of any
    // photographed disk falls by e^-2 or more from its centre to its outer isophote, so a longer one is a flat
    // profile (arms, a ring or a starburst across the fitted radii: M51's V band gave 2.5 half-widths and a slab).
    sc.h_R_measured = dp.ok && dp.scale_texels <= 0.25 * M.n;
    // Without a measurable disk (a flat or rising profile) the map's half-width is taken as 4 scale lengths.
    sc.h_R_px = sc.h_R_measured ? dp.scale_texels * M.F / M.n : halfPx / 4.0;
    if (opt.pixel_scale_arcsec) {
        sc.pixel_scale_arcsec = *opt.pixel_scale_arcsec;
        sc.pixel_scale_source = "--pixel-scale-arcsec";
    } else if (visible.pixel_scale_arcsec > 0.0) {
        sc.pixel_scale_arcsec = visible.pixel_scale_arcsec;
        sc.pixel_scale_source = "WCS of " + visible.path;
    }
    char buf[384];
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
        std::snprintf(buf, sizeof buf, "kpc scaled from the %s disk scale length, assumed to be %.4g kpc (the distance is unknown%s)",
                      sc.h_R_measured ? "measured" : "(unmeasurable: the light falls less than e^-2 across the map; its half-width / 4)",
                      opt.scale_length_kpc, sc.pixel_scale_arcsec > 0.0 ? "; --distance-mpc gives real kpc with this pixel scale" : "");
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
    return so;
}

} // namespace galaxy::recon_detail
