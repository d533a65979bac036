#include "galaxy/synth/synth.h"

#include "galaxy/core/error.h"
#include "galaxy/model/noise.h"
#include "galaxy/model/extinction.h"

#include <glm/trigonometric.hpp>
#include <glm/gtc/noise.hpp>
#include <openvdb/tools/Dense.h>
#include <tbb/parallel_for.h>

#include <cmath>
#include <random>

namespace galaxy {

namespace {

double smoothstep(double e0, double e1, double x)
{
    const double t = std::clamp((x - e0) / (e1 - e0), 0.0, 1.0);
    return t * t * (3.0 - 2.0 * t);
}

// Spiral-arm modulation in [0, 1]: 1 on the arm's ridge, of a logarithmic spiral with the given
// pitch; `phase` shifts it (dust lanes sit on the inner edge of the star arms).
double armProfile(double r, double theta, int arms, double pitchRad, double phase, double sharpness)
{
    const double psi = std::log(std::max(r, 0.05)) / std::tan(pitchRad);
    const double c = 0.5 * (1.0 + std::cos(arms * (theta - psi) + phase));
    return std::pow(c, sharpness);
}


// The grid and the seeded noise offsets of one synthesis.
struct SynthGrid {
    const SynthOptions& opt;
    int N, NZ;     // voxels across, voxels high
    double l;      // voxel size (kpc)
    double pitch;  // radians
    glm::vec3 dustOff, starOff;
    double centre(int i) const { return (i + 0.5) * l; } // of voxel index i in [-N/2, N/2)
};

void checkSynthOptions(const SynthOptions& opt)
{
    if (opt.resolution < 16 || opt.resolution > 2048 || opt.resolution % 8 != 0) {
        throw InputError("resolution must be a multiple of 8 in 16..2048, got " + std::to_string(opt.resolution));
    }
    if (opt.arms < 1) throw InputError("a spiral galaxy needs at least one arm");
    if (opt.clumps < 0 || opt.clumps > 100000) throw InputError("clumps must be in 0..100000, got " + std::to_string(opt.clumps));
    if (!(opt.pitch_deg > 1.0 && opt.pitch_deg < 89.0)) throw InputError("pitch angle must be in (1, 89) degrees");
    for (double v : {opt.radius_kpc, opt.disk_scale_kpc, opt.dust_scale_kpc, opt.dust_height_kpc, opt.star_height_kpc,
                     opt.bulge_radius_kpc, opt.bulge_flattening})
        if (!(v > 0.0)) throw InputError("synthetic galaxy lengths must be positive");
}

// Column (ix, iy): its face-on S and D (into out) and its voxels of kappa (kc) and light (lc); gd and gs
// are scratch of NZ values.
void synthColumn(const SynthGrid& g, int ix, int iy, std::vector<double>& gd, std::vector<double>& gs, SynthResult& out,
                 float* kc, float* lc)
{
    const double x = g.centre(ix - g.N / 2), y = g.centre(iy - g.N / 2);
    const double r = std::hypot(x, y), theta = std::atan2(y, x);
    const double edge = 1.0 - smoothstep(0.55 * g.opt.radius_kpc, 0.97 * g.opt.radius_kpc, r);
    // Face-on maps (MODEL.md §8)
    const double starArm = armProfile(r, theta, g.opt.arms, g.pitch, 0.0, 3.0);
    const double dustArm = armProfile(r, theta, g.opt.arms, g.pitch, -0.55, 6.0);
    const glm::vec3 p2(float(x / 1.2), float(y / 1.2), 0.0f);
    const double starNoise = 1.0 + 0.25 * fbm(p2 + g.starOff, 3);
    const double S = std::exp(-r / g.opt.disk_scale_kpc) * (0.6 + 0.8 * starArm) * starNoise * edge;
    const double hole = 1.0 - std::exp(-std::pow(r / 1.6, 2.0)); // little dust in the bulge
    const double D = g.opt.tau_arm * std::exp(-r / g.opt.dust_scale_kpc) * (0.08 + dustArm) * hole * edge;

    // Vertical weights with per-column renormalised noise: sum(gd) * l == 1, sum(gs) == 1.
    const double hd = g.opt.dust_height_kpc * (1.0 + 0.5 * r / g.opt.radius_kpc); // mild flaring
    const double hs = g.opt.star_height_kpc * (1.0 + 0.5 * r / g.opt.radius_kpc);
    double sd = 0.0, ss = 0.0;
    for (int iz = 0; iz < g.NZ; ++iz) {
        const double z = g.centre(iz - g.NZ / 2);
        const double base = std::abs(z) < 6.0 * hd ? std::exp(-std::abs(z) / hd) : 0.0;
        const glm::vec3 p3(float(x / 0.9), float(y / 0.9), float(z / 0.3));
        const double n = std::max(0.0, 1.0 + g.opt.noise_amplitude * 2.0 * fbm(p3 + g.dustOff, 3));
        gd[iz] = base * n;
        gs[iz] = std::abs(z) < 6.0 * hs ? std::exp(-std::abs(z) / hs) : 0.0;
        sd += gd[iz];
        ss += gs[iz];
    }
    // A column whose noise vanished everywhere falls back to the smooth profile.
    if (sd <= 0.0) {
        for (int iz = 0; iz < g.NZ; ++iz) {
            const double z = g.centre(iz - g.NZ / 2);
            gd[iz] = std::abs(z) < 6.0 * hd ? std::exp(-std::abs(z) / hd) : 0.0;
            sd += gd[iz];
        }
    }
    out.D[size_t(iy) * g.N + ix] = float(D);
    out.S[size_t(iy) * g.N + ix] = float(S);
    for (int iz = 0; iz < g.NZ; ++iz) {
        const double z = g.centre(iz - g.NZ / 2);
        kc[iz] = float(D * gd[iz] / (sd * g.l));
        const double rho = std::sqrt(x * x + y * y + std::pow(z / g.opt.bulge_flattening, 2.0));
        const double bulge = g.opt.bulge_brightness * std::exp(-2.0 * std::pow(rho / g.opt.bulge_radius_kpc, 0.7));
        lc[iz] = float(S * gs[iz] / ss + bulge * g.l);
    }
}

// The clumps (synth.h): each a round Gaussian blob added to the dense grids, its column integrals to the face-on maps.
// A cloud's face-on optical depth at its centre is 1-3, a knot's light 2-6 times the disk's S under it.
void addClumps(const SynthGrid& g, std::mt19937_64 rng, DenseGrid& kappa, DenseGrid& light, SynthResult& out)
{
    std::uniform_real_distribution<double> U(0.0, 1.0);
    std::normal_distribution<double> N01(0.0, 1.0);
    const int N = g.N, NZ = g.NZ;
    const size_t xs = kappa.xStride(), ys = kappa.yStride();
    const int count = g.opt.clumps + g.opt.clumps / 2;
    for (int c = 0; c < count; ++c) {
        const bool dust = c < g.opt.clumps;
        // A position in the disk, on an arm with probability of the arm profile (rejection), r in [1.5, 0.8 R].
        double x = 0, y = 0;
        for (int tries = 0; tries < 100; ++tries) {
            const double r = 1.5 + (0.8 * g.opt.radius_kpc - 1.5) * std::sqrt(U(rng)), th = 2.0 * M_PI * U(rng);
            x = r * std::cos(th), y = r * std::sin(th);
            if (U(rng) < 0.25 + 0.75 * armProfile(r, th, g.opt.arms, g.pitch, dust ? -0.55 : 0.0, 3.0)) break;
        }
        const double sigma = 0.15 + 0.25 * U(rng);
        const double z0 = std::clamp(N01(rng), -1.0, 1.0) * (dust ? g.opt.dust_height_kpc : g.opt.star_height_kpc);
        const double r = std::hypot(x, y);
        // Peak density from the wanted column at the centre: a 3D Gaussian's column is A sigma sqrt(2 pi).
        const double column = dust ? 1.0 + 2.0 * U(rng) : (2.0 + 4.0 * U(rng)) * std::exp(-r / g.opt.disk_scale_kpc);
        const double A = column / (sigma * std::sqrt(2.0 * M_PI));
        const int rad = int(std::ceil(3.0 * sigma / g.l));
        const int cx = int(std::floor(x / g.l)), cy = int(std::floor(y / g.l)), cz = int(std::floor(z0 / g.l));
        for (int ix = std::max(-N / 2, cx - rad); ix <= std::min(N / 2 - 1, cx + rad); ++ix)
            for (int iy = std::max(-N / 2, cy - rad); iy <= std::min(N / 2 - 1, cy + rad); ++iy) {
                double col = 0.0;
                for (int iz = std::max(-NZ / 2, cz - rad); iz <= std::min(NZ / 2 - 1, cz + rad); ++iz) {
                    const double dx = g.centre(ix) - x, dy = g.centre(iy) - y, dz = g.centre(iz) - z0;
                    const double v = A * std::exp(-0.5 * (dx * dx + dy * dy + dz * dz) / (sigma * sigma));
                    const size_t off = size_t(ix + N / 2) * xs + size_t(iy + N / 2) * ys + size_t(iz + NZ / 2);
                    // kappa is per kpc (its column sum times l is D); L_ill per voxel (its column sum is S).
                    (dust ? kappa.data() : light.data())[off] += float(dust ? v : v * g.l);
                    col += v * g.l;
                }
                (dust ? out.D : out.S)[size_t(iy + N / 2) * N + size_t(ix + N / 2)] += float(col);
            }
    }
}

} // namespace

SynthResult synthesizeGalaxy(const SynthOptions& opt, const PTableOptions& table)
{
    checkSynthOptions(opt);
    initVdb();

    SynthResult out;
    const int N = opt.resolution, NZ = N / 4;
    const double l = 2.0 * opt.radius_kpc / N;
    out.nx = out.ny = N;
    out.D.assign(size_t(N) * N, 0.0f);
    out.S.assign(size_t(N) * N, 0.0f);

    // Seeded noise: glm::perlin is a fixed function, so the seed picks offsets into it.
    std::mt19937_64 rng(opt.seed);
    std::uniform_real_distribution<float> U(0.0f, 1000.0f);
    const glm::vec3 dustOff(U(rng), U(rng), U(rng)), starOff(U(rng), U(rng), U(rng));
    const SynthGrid g{opt, N, NZ, l, glm::radians(opt.pitch_deg), dustOff, starOff};

    // Index i in [-N/2, N/2), voxel centre at (i + 0.5) l: the domain is [-R, R]^2 x [-R/4, R/4].
    const openvdb::CoordBBox bbox(openvdb::Coord(-N / 2, -N / 2, -NZ / 2), openvdb::Coord(N / 2 - 1, N / 2 - 1, NZ / 2 - 1));
    DenseGrid kappa(bbox, 0.0f), light(bbox, 0.0f);
    const size_t xs = kappa.xStride(), ys = kappa.yStride();
    tbb::parallel_for(0, N, [&](int iy) {
        std::vector<double> gd(NZ), gs(NZ);
        for (int ix = 0; ix < N; ++ix)
            synthColumn(g, ix, iy, gd, gs, out, kappa.data() + size_t(ix) * xs + size_t(iy) * ys,
                        light.data() + size_t(ix) * xs + size_t(iy) * ys);
    });

    if (opt.clumps > 0) addClumps(g, std::mt19937_64(opt.seed * 7919 + 17), kappa, light, out);

    // Only voxels that can contribute are active (MODEL.md §2): threshold at 1e-4 of each peak.
    out.volume = volumeFromDense(kappa, light, l, 1e-4);
    GalaxyVolume& vol = out.volume;

    vol.model = ModelParams::defaults(opt.albedo, table);
    vol.model.star_color = opt.star_color;
    vol.model.direct_emission = opt.direct_emission;
    vol.provenance["generator"] = "galaxyvdb synth";
    vol.provenance["synth_seed"] = std::to_string(opt.seed);
    vol.provenance["synth_resolution"] = std::to_string(opt.resolution);
    vol.provenance["length_unit_note"] = "kpc; synthetic disk radius " + std::to_string(opt.radius_kpc) + " kpc";
    return out;
}

} // namespace galaxy
