#include "galaxy/model/p_table.h"

#include "galaxy/core/error.h"
#include "galaxy/model/model_params.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <random>

namespace galaxy {

double PTable::lookup(double tau) const
{
    const int n = int(P.size());
    const double u = std::clamp(tau / tau_max, 0.0, 1.0) * (n - 1);
    const int i = std::min(int(u), n - 2);
    const double f = u - i;
    return (1.0 - f) * P[i] + f * P[i + 1];
}

double sphereDirectTransmission(double x)
{
    // Below 1e-2 the series 1 - 2x/3 + x^2/4 - x^3/15 + x^4/72 (truncation < 3e-13) avoids the
    // cancellation in 1 - (1 + x) e^-x.
    if (x < 1e-2) return 1.0 + x * (-2.0 / 3.0 + x * (1.0 / 4.0 + x * (-1.0 / 15.0 + x / 72.0)));
    return 2.0 / (x * x) * (1.0 - (1.0 + x) * std::exp(-x));
}

namespace {

struct Vec {
    double x, y, z;
};

// Distance from p (inside or on the sphere of radius R at the origin) along unit d to the surface.
double exitDistance(const Vec& p, const Vec& d, double R)
{
    const double b = p.x * d.x + p.y * d.y + p.z * d.z;
    const double c = p.x * p.x + p.y * p.y + p.z * p.z - R * R;
    const double disc = std::max(0.0, b * b - c);
    return std::max(0.0, -b + std::sqrt(disc));
}

Vec isotropicDirection(std::mt19937_64& rng, std::uniform_real_distribution<double>& U)
{
    const double cz = 2.0 * U(rng) - 1.0;
    const double phi = 2.0 * M_PI * U(rng);
    const double sz = std::sqrt(std::max(0.0, 1.0 - cz * cz));
    return {sz * std::cos(phi), sz * std::sin(phi), cz};
}

// Orthonormal basis around n (Duff et al. 2017, "Building an orthonormal basis, revisited").
void basis(const Vec& n, Vec& t, Vec& b)
{
    const double s = std::copysign(1.0, n.z);
    const double a = -1.0 / (s + n.z);
    const double c = n.x * n.y * a;
    t = {1.0 + s * n.x * n.x * a, s * c, -s * n.x};
    b = {c, s + n.y * n.y * a, -n.y};
}

} // namespace

namespace {

void validate(const PTableOptions& opt)
{
    validateAlbedo(opt.albedo);
    if (opt.entries < 2) throw InputError("P table needs at least 2 entries, got " + std::to_string(opt.entries));
    if (opt.photons < 1) throw InputError("P table needs at least 1 photon per entry");
    if (!(opt.tau_max > 0.0) || !std::isfinite(opt.tau_max)) throw InputError("tau_max must be positive");
}

// The table from its photon counts (what the experiment measures; everything else follows from them).
PTableResult fromCounts(const PTableOptions& opt, const std::vector<PhotonCounts>& counts)
{
    PTableResult r;
    r.table.albedo = opt.albedo;
    r.table.tau_max = opt.tau_max;
    r.table.P.assign(opt.entries, 0.0f);
    r.t_dir.assign(opt.entries, 1.0);
    r.p_sigma.assign(opt.entries, 0.0);
    r.counts = counts;
    const double N = double(opt.photons);
    for (int e = 1; e < opt.entries; ++e) { // entry 0 has no dust: nothing scatters, everything escapes
        const double P = counts[size_t(e)].scattered / N;
        r.table.P[size_t(e)] = float(P);
        r.t_dir[size_t(e)] = counts[size_t(e)].direct / N;
        r.p_sigma[size_t(e)] = std::sqrt(std::max(P * (1.0 - P), 1.0 / N) / N);
    }
    return r;
}

// The default table's photon counts (PTableOptions{}), from computePTableMonteCarlo; PTable.DefaultTableIsTheExperiments
// reruns the experiment and prints this list again if the experiment ever changes.
const std::vector<PhotonCounts>& defaultCounts()
{
    static const std::vector<PhotonCounts> c{
#include "galaxy/model/p_table_default.inc"
    };
    return c;
}

bool isDefault(const PTableOptions& o)
{
    const PTableOptions d;
    return o.albedo == d.albedo && o.tau_max == d.tau_max && o.entries == d.entries && o.photons == d.photons && o.seed == d.seed;
}

} // namespace

PTableResult computePTableMonteCarlo(const PTableOptions& opt)
{
    validate(opt);
    std::vector<PhotonCounts> counts(size_t(opt.entries), PhotonCounts{0, opt.photons});
    const double R = 0.5; // sphere of diameter l = 1
    const PTable grid{opt.albedo, opt.tau_max, std::vector<float>(size_t(opt.entries))};
    tbb::parallel_for(0, opt.entries, [&](int e) {
        const double tau = grid.tauAt(e);
        const double kappa = tau / opt.albedo; // extinction per unit length, l = 1
        if (kappa <= 0.0) return;              // no dust: nothing scatters, everything escapes
        std::seed_seq seq{std::uint64_t(opt.seed), std::uint64_t(e), std::uint64_t(0x9a1a7d5ULL)};
        std::mt19937_64 rng(seq);
        std::uniform_real_distribution<double> U(0.0, 1.0);
        std::int64_t scatteredOut = 0, directOut = 0;
        for (std::int64_t k = 0; k < opt.photons; ++k) {
            // Enter at a uniform surface point with a cosine-weighted inward direction.
            const Vec n = isotropicDirection(rng, U); // outward normal at the entry point
            Vec p{R * n.x, R * n.y, R * n.z};
            Vec t, b;
            basis(n, t, b);
            const double u1 = U(rng), u2 = U(rng);
            const double ct = std::sqrt(u1), st = std::sqrt(1.0 - u1), ph = 2.0 * M_PI * u2;
            Vec d{-ct * n.x + st * (std::cos(ph) * t.x + std::sin(ph) * b.x),
                  -ct * n.y + st * (std::cos(ph) * t.y + std::sin(ph) * b.y),
                  -ct * n.z + st * (std::cos(ph) * t.z + std::sin(ph) * b.z)};
            int scatterings = 0;
            for (;;) {
                const double free = -std::log(1.0 - U(rng)) / kappa;
                const double exitD = exitDistance(p, d, R);
                if (free >= exitD) { // leaves the sphere
                    (scatterings > 0 ? scatteredOut : directOut)++;
                    break;
                }
                p = {p.x + free * d.x, p.y + free * d.y, p.z + free * d.z};
                if (U(rng) >= opt.albedo) break; // absorbed
                ++scatterings;
                d = isotropicDirection(rng, U);
            }
        }
        counts[size_t(e)] = {scatteredOut, directOut};
    });
    return fromCounts(opt, counts);
}

PTableResult computePTable(const PTableOptions& opt)
{
    validate(opt);
    // The default table is every reconstruction's and synthetic galaxy's: its 10^7 photon paths took 1.1 s of each
    // run (M81 at standard), so its counts are kept (p_table_default.inc) and the table rebuilt from them.
    return isDefault(opt) ? fromCounts(opt, defaultCounts()) : computePTableMonteCarlo(opt);
}

} // namespace galaxy
