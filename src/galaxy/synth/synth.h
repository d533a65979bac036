#pragma once
// A plausible synthetic spiral galaxy, built as the grids of MODEL.md §2 following §8: the ground
// truth for tests and the demo until real reconstructions exist.
//
// Face-on maps: D(x, y) (V-band optical depth) is an exponential disk modulated by logarithmic
// spiral arms (dust lanes on the arms' inner edges) and clumpy Perlin noise; S(x, y) (star light) an
// exponential disk with brighter arms. Vertically, kappa_V = D * g_d(z) * n(x, y, z) with weights
// normalised per column so that sum(kappa_V) * l == D exactly; L_ill = S * w_s(z) (weights summing
// to 1 per column, so the face-on unobscured star light is S whatever the resolution) plus a
// flattened stellar bulge. With clumps > 0, that many dust clouds and half as many star-forming knots are added as
// round 3D Gaussian blobs (sigma 0.15-0.4 kpc, as tall as they are wide, centred within a scale height of the
// mid-plane, on the arms more often than between them): a galaxy with real 3D structure for the reconstruction's
// tests (seen from the side a cloud is a blob, not a column). D and S include them. Voxels below 1e-4 of each
// grid's peak stay inactive.
//
//   galaxy::SynthOptions opt; opt.seed = 7; opt.resolution = 256;
//   galaxy::SynthResult g = galaxy::synthesizeGalaxy(opt);   // g.volume, g.D, g.S
#include "galaxy/vdb/volume.h"

#include <cstdint>
#include <vector>

namespace galaxy {

struct SynthOptions {
    std::uint64_t seed = 1;
    int resolution = 256;          ///< voxels across the disk diameter; the height is resolution / 4
    double radius_kpc = 15.0;      ///< half-width of the domain
    int arms = 2;
    double pitch_deg = 15.0;       ///< logarithmic spiral pitch angle
    double disk_scale_kpc = 3.5;   ///< stellar exponential scale length
    double dust_scale_kpc = 4.5;   ///< dust exponential scale length
    double dust_height_kpc = 0.15; ///< dust exponential scale height (about half the stars')
    double star_height_kpc = 0.35;
    double tau_arm = 5.0;          ///< face-on V optical depth on an arm at the centre (before taper)
    double bulge_radius_kpc = 1.0;
    double bulge_flattening = 0.6; ///< axis ratio c/a of the bulge
    double bulge_brightness = 2.0; ///< bulge L_ill at its centre relative to the disk's S at r = 0
    double noise_amplitude = 0.6;  ///< Perlin modulation of the dust (per column renormalised)
    int clumps = 0;                ///< dust clouds (and half as many star-forming knots) as 3D Gaussian blobs, seeded
    double albedo = 0.6;
    glm::vec3 star_color{1.0f, 0.88f, 0.74f};
    double direct_emission = 0.4;
};

struct SynthResult {
    GalaxyVolume volume;
    int nx = 0, ny = 0;           ///< face-on map size (= resolution)
    std::vector<float> D, S;      ///< face-on maps, row-major, row 0 at the smallest y
};

/// Deterministic for a given options struct (seed included), whatever the thread count.
/// Throws InputError for invalid options.
SynthResult synthesizeGalaxy(const SynthOptions& opt, const PTableOptions& table = {});

} // namespace galaxy
