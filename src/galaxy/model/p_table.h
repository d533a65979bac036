#pragma once
// The scattering table P(tau; a) of the paper's §4.1, by Monte Carlo in exactly the experiment
// MODEL.md §6 fixes: a sphere of diameter l with uniform dust of scattering depth tau across its
// diameter, in an isotropic radiation field; P = fraction of entering photons that leave after at
// least one (isotropic) scattering.
//
//   PTableOptions opt; opt.albedo = 0.6; opt.entries = 101; opt.photons = 100000;
//   PTableResult r = computePTable(opt);   // r.table.P[i] at tau = i * tau_max / (entries - 1)
#include <cstdint>
#include <vector>

namespace galaxy {

/// A tabulated P(tau), evenly spaced on [0, tau_max], entry 0 at tau = 0.
struct PTable {
    double albedo = 0.6;
    double tau_max = 10.0;
    std::vector<float> P;

    /// Linear interpolation; tau is clamped to [0, tau_max] (the same rule as shaders/model.glsl.h).
    double lookup(double tau) const;
    double tauAt(int i) const { return tau_max * i / double(P.size() - 1); }
};

struct PTableOptions {
    double albedo = 0.6;       ///< in (0, 1]
    double tau_max = 10.0;     ///< the paper's limit
    int entries = 101;         ///< >= 2
    std::int64_t photons = 100000; ///< per entry, >= 1
    std::uint64_t seed = 1;
};

/// What the experiment counts per entry: photons that left after scattering, and without.
struct PhotonCounts {
    std::int64_t scattered = 0, direct = 0;
    bool operator==(const PhotonCounts&) const = default;
};

/// The table plus the by-products the tests check against closed forms.
struct PTableResult {
    PTable table;
    std::vector<PhotonCounts> counts; ///< per entry (P = scattered / photons, T_dir = direct / photons)
    std::vector<double> t_dir;   ///< MC fraction escaping unscattered, per entry
    std::vector<double> p_sigma; ///< binomial standard error of each P entry
};

/// Runs the experiment, multi-threaded over entries (TBB). Deterministic for a given seed, whatever
/// the number of threads: each entry has its own random stream derived from (seed, entry).
/// Throws InputError for invalid options.
PTableResult computePTableMonteCarlo(const PTableOptions& opt);

/// The same table: for the default options (PTableOptions{}) from the experiment's stored counts, bit for bit what
/// computePTableMonteCarlo returns (a test reruns it), otherwise by running it.
PTableResult computePTable(const PTableOptions& opt);

/// Unscattered escape probability of the sphere in an isotropic field, x = kappa * l (diameter):
/// T_dir = 2/x^2 (1 - (1 + x) e^-x), T_dir(0) = 1.
double sphereDirectTransmission(double x);

} // namespace galaxy
