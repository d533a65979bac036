// Inclination and PA from several cues, reconciled (preprocess.h, "Geometry cues").
//
// Why more than one cue: the isophote ellipses of a real photograph are pulled by a bar (a constant-PA,
// high-ellipticity stretch of the inner disk), by the arms (a distortion that winds with radius) and, near the
// faint edge, by the sky. Each cue below is blind to a different one of these:
//   (a) the outer disk: the isophote ellipses beyond the inner structure (bulge, bar, ring), i.e. the outermost
//       run of ellipses that agree with each other, averaged as ellipticity vectors (the arms' distortions wind
//       and largely cancel);
//   (b) symmetry: the (PA, axis ratio) under which the de-projected light is most axisymmetric outside the bar
//       (minimum m = 2 Fourier power of the rings, normalised by their m = 0 term; Grosbol 1985, Barbera et
//       al. 2004). It is invariant under any monotonic stretch of the photograph, as the isophotes are.
// The two are reconciled in ellipticity-vector space; their spread is part of the uncertainty, and the report
// says when they disagree.
#include "galaxy/image/filters.h"
#include "galaxy/core/format.h"
#include "galaxy/core/least_squares.h"
#include "galaxy/preprocess/disk_frame.h"
#include "galaxy/preprocess/preprocess.h"

#include <glm/trigonometric.hpp>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <complex>
#include <limits>
#include <map>
#include <mutex>
#include <sstream>
#include <vector>

namespace galaxy {

glm::dvec2 ellipticityVector(double pa_deg, double q)
{
    const double q2 = q * q, chi = (1.0 - q2) / (1.0 + q2), a = glm::radians(2.0 * pa_deg);
    return {chi * std::cos(a), chi * std::sin(a)};
}

void fromEllipticityVector(const glm::dvec2& e, double& pa_deg, double& q)
{
    const double chi = std::min(std::hypot(e.x, e.y), 0.999);
    q = std::sqrt((1.0 - chi) / (1.0 + chi));
    pa_deg = std::fmod(glm::degrees(0.5 * std::atan2(e.y, e.x)) + 360.0, 180.0);
}

// ---- (a) the outer disk ----------------------------------------------------------------------------------

namespace {

// Mean and per-component scatter of the ellipticity vectors of ellipses [first, last).
void meanVector(const std::vector<IsophoteEllipse>& el, size_t first, size_t last, glm::dvec2& mean, double& sigma)
{
    mean = {0.0, 0.0};
    for (size_t k = first; k < last; ++k) mean += ellipticityVector(el[k].pa_deg, el[k].axis_ratio);
    const double n = double(last - first);
    mean /= n;
    double var = 0.0;
    for (size_t k = first; k < last; ++k) {
        const glm::dvec2 d = ellipticityVector(el[k].pa_deg, el[k].axis_ratio) - mean;
        var += 0.5 * (d.x * d.x + d.y * d.y);
    }
    sigma = std::sqrt(var / std::max(1.0, n - 1.0));
}

} // namespace

DiskIsophotes outerDiskIsophotes(std::vector<IsophoteEllipse> el, double outer_radius_px, const GeometryCueOptions& opt)
{
    DiskIsophotes out;
    std::sort(el.begin(), el.end(), [](const auto& a, const auto& b) { return a.sma_px < b.sma_px; });
    if (el.size() < 3) return out;
    // The outer run: from the outermost three inward, while each next ellipse agrees with the run's mean (the disk
    // plateau); the first one that does not marks the end of the inner structure.
    const size_t n = el.size();
    size_t first = n - 3;
    glm::dvec2 mean;
    double sigma = 0.0;
    meanVector(el, first, n, mean, sigma);
    while (first > 0) {
        const glm::dvec2 d = ellipticityVector(el[first - 1].pa_deg, el[first - 1].axis_ratio) - mean;
        if (std::hypot(d.x, d.y) > std::max(opt.plateau_tolerance, 3.0 * sigma)) break;
        if (el[first - 1].sma_px < opt.disk_inner * outer_radius_px) break;
        --first;
        meanVector(el, first, n, mean, sigma);
    }
    out.ok = true;
    out.first = first;
    out.inner_px = el[first].sma_px;
    out.mean = mean;
    out.sigma = sigma;
    out.count = int(n - first);
    // A bar: inside the plateau, the most elongated ellipse, if it is more elongated than the disk by opt.bar_excess.
    double qDisk = 1.0, paDisk = 0.0;
    fromEllipticityVector(mean, paDisk, qDisk);
    const double epsDisk = 1.0 - qDisk;
    size_t peak = 0;
    for (size_t k = 0; k < first; ++k) {
        const double eps = 1.0 - el[k].axis_ratio;
        if (eps - epsDisk >= opt.bar_excess && eps > out.bar.ellipticity) out.bar = {true, el[k].sma_px, eps, el[k].pa_deg}, peak = k;
    }
    if (out.bar.found) {
        // A bar ends sharply: its ellipticity falls from 3/4 of its excess over the disk's to 1/4 within half the
        // bar's length. A disk whose isophotes only grow rounder outward (a thick disk, the photograph's halo on
        // its faint outskirts) has no bar, however elongated its inner isophotes.
        const double excess = out.bar.ellipticity - epsDisk;
        size_t high = peak;
        for (size_t k = peak; k < first; ++k)
            if (1.0 - el[k].axis_ratio >= epsDisk + 0.75 * excess) high = k;
        size_t low = n - 1;
        for (size_t k = high + 1; k < n && low == n - 1; ++k)
            if (1.0 - el[k].axis_ratio <= epsDisk + 0.25 * excess) low = k;
        if (el[low].sma_px - el[high].sma_px > 0.5 * el[high].sma_px) out.bar = {};
    }
    if (out.bar.found) {
        // The bar ends where the ellipticity has fallen halfway back from its peak toward the disk's.
        double end = out.bar.radius_px;
        for (size_t k = 0; k < first; ++k)
            if (el[k].sma_px > out.bar.radius_px) {
                end = el[k].sma_px;
                if (1.0 - el[k].axis_ratio <= 0.5 * (out.bar.ellipticity + epsDisk)) break;
            }
        out.bar.end_px = std::max(end, out.bar.radius_px);
    }
    return out;
}

// ---- (b) symmetry of the de-projected light --------------------------------------------------------------

namespace {

// Bilinear sample of img (NaN where a tap is masked or outside).
double bilinear(const Image<float>& img, const Mask& ok, double x, double y)
{
    const int w = img.width, h = img.height;
    const int x0 = int(std::floor(x)), y0 = int(std::floor(y));
    if (x0 < 0 || y0 < 0 || x0 + 1 >= w || y0 + 1 >= h) return std::nan("");
    const double fx = x - x0, fy = y - y0;
    double acc = 0.0;
    for (int j = 0; j < 2; ++j)
        for (int i = 0; i < 2; ++i) {
            const size_t p = size_t(y0 + j) * w + (x0 + i);
            if (!ok[p]) return std::nan("");
            acc += (i ? fx : 1.0 - fx) * (j ? fy : 1.0 - fy) * img[p];
        }
    return acc;
}

// The ring's m = 2 term relative to its m = 0 term, as complex A2 / (2 A0) of v(t) ~ A0 + Re(A1 e^-it) + Re(A2 e^-2it):
// a least-squares fit of the harmonics m = 0, 1, 2 to the samples the ring has. With every sample there it is the
// discrete Fourier ratio sum(v e^-2it) / sum(v); where a mask or the border cuts the ring, the plain sums would
// leak the ring's mean (and its m = 1 lopsidedness) into m = 2 through the gap, and a masked companion or star
// would pull the geometry toward whatever orientation hides the gap. A 5 x 5 normal system (LeastSquares).
// `basis` holds the harmonics (1, cos t, sin t, cos 2t, sin 2t) of every sample angle; `at` the samples used.
// `whole`, the normal matrix of every sample angle, stands for the ring's rows when it has all its samples.
std::complex<double> ringM2(const std::vector<std::array<double, 5>>& basis, const LeastSquares<5>& whole, const std::vector<int>& at,
                            const std::vector<double>& v)
{
    LeastSquares<5> fit;
    if (at.size() == basis.size()) {
        fit = whole;
        for (size_t s = 0; s < at.size(); ++s) fit.addValue(basis[s], v[s]);
    } else {
        for (size_t s = 0; s < at.size(); ++s) fit.add(basis[size_t(at[s])], v[s]);
    }
    std::array<double, 5> x{};
    if (!fit.solve(x)) return std::nan("");
    const double a0 = x[0], a2 = x[3], b2 = x[4];
    if (!(a0 > 0.0)) return std::nan("");
    return std::complex<double>(a2, -b2) / (2.0 * a0);
}

// The minimum of f over the disk of ellipticity vectors up to chiMax: a grid, then two finer ones around the best
// point. A grid, not a local descent: the objective has a local minimum at the bar's or the arms' own
// orientation, and the grid is cheap (a few thousand ring samples per point).
template <class F> std::pair<glm::dvec2, double> gridMinimum(const F& f, const glm::dvec2& start, double chiMax)
{
    glm::dvec2 best = start;
    double fBest = f(start);
    if (!std::isfinite(fBest)) fBest = std::numeric_limits<double>::infinity();
    double step = chiMax / 12.0, span = chiMax;
    glm::dvec2 centre(0.0, 0.0);
    std::vector<glm::dvec2> points;
    std::vector<double> values;
    for (int level = 0; level < 3; ++level) {
        points.clear();
        for (double a = -span; a <= span + 1e-12; a += step)
            for (double b = -span; b <= span + 1e-12; b += step) {
                const glm::dvec2 e = centre + glm::dvec2(a, b);
                if (std::hypot(e.x, e.y) <= chiMax) points.push_back(e);
            }
        // The level's points evaluated at once, then the first least taken in the grid's order (as one by one)
        values.assign(points.size(), 0.0);
        tbb::parallel_for(size_t(0), points.size(), [&](size_t k) { values[k] = f(points[k]); });
        for (size_t k = 0; k < points.size(); ++k)
            if (std::isfinite(values[k]) && values[k] < fBest) fBest = values[k], best = points[k];
        centre = best;
        span = 2.0 * step;
        step /= 5.0;
    }
    return {best, fBest};
}

// The harmonics (1, cos t, sin t, cos 2t, sin 2t) of `samples` angles t = 2 pi (s + 1/2) / samples, and their normal
// matrix: computed once per count and kept, since the grid search and the Jacobian's stencil sample thousands of
// trial geometries (their sines and cosines were 2.6% of NGC 2997's instructions).
struct RingBasis {
    std::vector<std::array<double, 5>> rows;
    LeastSquares<5> whole;
};
const RingBasis& ringBasis(int samples)
{
    static std::mutex guard;
    static std::map<int, RingBasis> cache; // a map's entries stay where they are as others are added
    const std::lock_guard<std::mutex> lock(guard);
    auto [it, fresh] = cache.try_emplace(samples);
    if (fresh) {
        RingBasis& b = it->second;
        b.rows.resize(static_cast<size_t>(std::max(0, samples)));
        for (int s = 0; s < samples; ++s) {
            const double t = 2.0 * M_PI * (s + 0.5) / samples;
            b.rows[size_t(s)] = {1.0, std::cos(t), std::sin(t), std::cos(2.0 * t), std::sin(2.0 * t)};
        }
        for (const auto& row : b.rows) b.whole.addRow(row);
    }
    return it->second;
}

// Each ring's m = 2 term A2 / (2 A0) of img's light de-projected at PA, q, over `rings` rings of r0..r1 (a masked sample
// taken from its point-symmetric twin; a ring with too few samples left out).
std::vector<std::complex<double>> ringsM2(const Image<float>& img, const Mask& ok, double cx, double cy, double pa_deg, double q, double r0,
                                          double r1, int rings, int samples)
{
    const DiskFrame frame(cx, cy, pa_deg);
    const glm::dvec2 u = frame.major(), v = frame.minorDown();
    std::vector<std::complex<double>> out;
    const RingBasis& rb = ringBasis(samples);
    const std::vector<std::array<double, 5>>& basis = rb.rows;
    const LeastSquares<5>& whole = rb.whole;
    std::vector<double> ring(static_cast<size_t>(samples)), vs;
    std::vector<int> ts;
    for (int k = 0; k < rings; ++k) {
        const double r = r0 + (r1 - r0) * (k + 0.5) / rings;
        for (int s = 0; s < samples; ++s) {
            const glm::dvec2 p = glm::dvec2(cx, cy) + r * basis[size_t(s)][1] * u + r * q * basis[size_t(s)][2] * v;
            ring[size_t(s)] = bilinear(img, ok, p.x, p.y);
        }
        // A masked sample takes the value of its point-symmetric twin (t + pi) where that one is there: the even
        // harmonics (the mean, the m = 2 term and the two-armed spiral's own m = 4, 6, ...) are unchanged by the
        // swap, so a gap leaks only the ring's odd (lopsided) part. Samples whose twin is masked too are left out.
        ts.clear(), vs.clear();
        for (int s = 0; s < samples; ++s) {
            double val = ring[size_t(s)];
            if (!std::isfinite(val) && samples % 2 == 0) val = ring[size_t((s + samples / 2) % samples)];
            if (std::isfinite(val)) ts.push_back(s), vs.push_back(val);
        }
        // A ring with less than 3/4 of its samples (its own or their twins) tells little. Counted after the twins: by
        // its own samples alone, a ring's use would depend on the trial geometry, and the search would prefer the
        // orientations whose rings slip past a large mask over the one that is axisymmetric.
        if (int(ts.size()) < samples * 3 / 4) continue;
        const std::complex<double> m2 = ringM2(basis, whole, ts, vs);
        if (!std::isfinite(m2.real()) || !std::isfinite(m2.imag())) continue;
        out.push_back(m2);
    }
    return out;
}

// The rings' m = 2 terms averaged; NaN when fewer than a third of the `rings` asked for (at least 2) were usable.
std::complex<double> meanM2(const std::vector<std::complex<double>>& m2, int rings)
{
    if (int(m2.size()) < std::max(2, rings / 3)) return {std::nan(""), std::nan("")};
    std::complex<double> mean = 0.0;
    for (const auto& v : m2) mean += v;
    return mean / double(m2.size());
}

// That mean over the rings of r0..r1 (one per 2 px, 4 to opt.symmetry_rings) de-projected at ellipticity vector e;
// `rings`, when given, receives each ring's term.
std::complex<double> coherentM2(const Image<float>& img, const Mask& ok, double cx, double cy, double r0, double r1, const glm::dvec2& e,
                                const GeometryCueOptions& opt, std::vector<std::complex<double>>* rings = nullptr)
{
    double pa = 0.0, q = 1.0;
    fromEllipticityVector(e, pa, q);
    const int n = std::clamp(int((r1 - r0) / 2.0), 4, opt.symmetry_rings);
    std::vector<std::complex<double>> m2 = ringsM2(img, ok, cx, cy, pa, q, r0, r1, n, opt.symmetry_samples);
    const std::complex<double> mean = meanM2(m2, n);
    if (rings) *rings = std::move(m2);
    return mean;
}

// The symmetry optimum's error from the arms. At the optimum the rings' m = 2 terms scatter about their coherent mean
// (0 there): a spiral's arms wind, so their m = 2 phase turns with radius. The mean of N rings then carries a standard
// error SE per component, from their scatter and their effective number N / (1 + 2 sum rho_k) (rho_k the residuals'
// autocorrelation at lag k, summed while positive: Geyer's initial positive sequence), and the optimum, where the
// mean is nulled, moves by the inverse of the mean's Jacobian J in the ellipticity vector: covariance SE^2 (J^T J)^-1,
// sigma per component the root of half its trace. NaN where it cannot be measured.
double armsSigma(const Image<float>& img, const Mask& ok, double cx, double cy, double r0, double r1, const glm::dvec2& e,
                 const GeometryCueOptions& opt)
{
    std::vector<std::complex<double>> m2;
    const std::complex<double> mu = coherentM2(img, ok, cx, cy, r0, r1, e, opt, &m2);
    const size_t n = m2.size();
    if (n < 4 || !std::isfinite(mu.real())) return std::nan("");
    double var = 0.0;
    for (const auto& v : m2) var += std::norm(v - mu);
    if (!(var > 0.0)) return std::nan("");
    double rhoSum = 0.0;
    for (size_t lag = 1; lag < n; ++lag) {
        double c = 0.0;
        for (size_t k = 0; k + lag < n; ++k) c += std::real((m2[k] - mu) * std::conj(m2[k + lag] - mu));
        if (!(c > 0.0)) break;
        rhoSum += c / var;
    }
    const double nEff = double(n) / (1.0 + 2.0 * rhoSum);
    const double se2 = var / (double(n) - 1.0) / (2.0 * nEff);
    // The mean's Jacobian at the optimum: the least-squares plane through it on a 5 x 5 stencil 0.01 apart (+-0.02,
    // a quarter of a typical sigma). The mean is sampled on rings of 64 points, which roughens it on small scales: a
    // two-point difference 0.01 wide varied 8-fold in one component with a pixel's move of the centre (NGC 1433's
    // sigma 0.055 or 0.10, its inclination 23.4 or 0 deg; 0.077-0.078 and 18.5-20.0 deg from the plane).
    constexpr double h = 0.01;
    constexpr int K = 2;
    std::array<std::complex<double>, (2 * K + 1) * (2 * K + 1)> at;
    tbb::parallel_for(0, int(at.size()), [&](int k) {
        at[size_t(k)] = coherentM2(img, ok, cx, cy, r0, r1, e + h * glm::dvec2(k / (2 * K + 1) - K, k % (2 * K + 1) - K), opt);
    });
    std::complex<double> dx(0.0), dy(0.0);
    double s2 = 0.0;
    for (int i = -K; i <= K; ++i)
        for (int j = -K; j <= K; ++j) {
            const std::complex<double> v = at[size_t((i + K) * (2 * K + 1) + j + K)];
            dx += double(i) * v, dy += double(j) * v, s2 += double(i * i);
        }
    dx /= s2 * h, dy /= s2 * h;
    const double a = std::norm(dx), b = std::real(dx * std::conj(dy)), d = std::norm(dy), det = a * d - b * b;
    if (!(det > 0.0) || !std::isfinite(det)) return std::nan("");
    return std::sqrt(se2 * (a + d) / det / 2.0);
}

} // namespace

double asymmetryM2(const Image<float>& img, const Mask& ok, double cx, double cy, double pa_deg, double q, double r0, double r1,
                   int rings, int samples)
{
    return std::norm(meanM2(ringsM2(img, ok, cx, cy, pa_deg, q, r0, r1, rings, samples), rings));
}

GeometryCue symmetryCue(const Image<float>& img, const Mask& ok, double cx, double cy, double r0, double r1, const glm::dvec2& start,
                        const GeometryCueOptions& opt)
{
    GeometryCue cue;
    cue.name = "symmetry";
    cue.r0_px = r0, cue.r1_px = r1;
    if (!(r1 > r0 + 2.0)) return cue;
    if (std::hypot(start.x, start.y) >= opt.max_chi) {
        cue.detail = "not used: the isophotes are beyond the most inclined de-projection searched (nearly edge-on)";
        return cue;
    }
    const auto objective = [&](double a0, double a1) {
        return [&img, &ok, cx, cy, a0, a1, &opt](const glm::dvec2& e) { return std::norm(coherentM2(img, ok, cx, cy, a0, a1, e, opt)); };
    };
    const double chiMax = opt.max_chi;
    const auto f = objective(r0, r1);
    const auto [best, fBest] = gridMinimum(f, start, chiMax);
    if (!std::isfinite(fBest)) return cue;
    cue.ok = true;
    fromEllipticityVector(best, cue.pa_deg, cue.axis_ratio);
    cue.vector = cue.raw_vector = best;
    cue.objective = fBest;
    // Uncertainty: how far the objective's floor extends (the ellipticity vectors within 10% of the minimum's
    // value plus the face-on value's 2%, on the finest grid's neighbourhood).
    const double f0 = f({0.0, 0.0});
    const double tol = fBest + 0.1 * fBest + 0.02 * (std::isfinite(f0) ? f0 : fBest);
    std::array<double, 16> reach{}; // per direction, how far the floor extends
    tbb::parallel_for(0, 16, [&](int k) {
        const double t = 2.0 * M_PI * k / 16.0;
        for (double d = 0.01; d < 0.5; d += 0.01) {
            const glm::dvec2 e = best + d * glm::dvec2(std::cos(t), std::sin(t));
            if (std::hypot(e.x, e.y) > chiMax || !(f(e) <= tol)) break;
            reach[size_t(k)] = std::max(reach[size_t(k)], d);
        }
    });
    const double spread = *std::max_element(reach.begin(), reach.end());
    cue.sigma = std::max(0.01, 0.5 * spread);
    cue.detail = "m=2 power " + formatNumber(fBest) + " (face-on " + formatNumber(f0) + ") over " + formatNumber(r0, 3) + "-" + formatNumber(r1, 3) + " px";
    // The arms' bias (armsSigma): the optimum's length debiased, its direction kept.
    const double sigmaArms = armsSigma(img, ok, cx, cy, r0, r1, best, opt);
    if (std::isfinite(sigmaArms)) {
        const double len = std::hypot(best.x, best.y), kept = std::sqrt(std::max(0.0, len * len - sigmaArms * sigmaArms));
        const double rawQ = cue.axis_ratio;
        cue.vector = len > 0.0 ? best * (kept / len) : best;
        fromEllipticityVector(cue.vector, cue.pa_deg, cue.axis_ratio);
        cue.sigma = std::max(cue.sigma, sigmaArms);
        cue.arms_sigma = sigmaArms;
        cue.detail += "; the rings' scatter +-" + formatNumber(sigmaArms, 2) + " debiases q " + formatNumber(rawQ, 3) + " to " + formatNumber(cue.axis_ratio, 3);
    }
    // And how well the disk agrees with itself: the inner and the outer half of the range, each searched alone. Two
    // independent estimates a and b of one orientation give their mean's scatter as |a - b| / 2; a floor that is
    // narrow but moves with the rings used (a crowded field's star residue, arms of changing strength, a warp) is
    // no certainty.
    const double rm = 0.5 * (r0 + r1);
    if (rm - r0 >= 8.0) {
        const glm::dvec2 inner = gridMinimum(objective(r0, rm), best, chiMax).first, outer = gridMinimum(objective(rm, r1), best, chiMax).first;
        const glm::dvec2 d = inner - outer;
        cue.sigma = std::max(cue.sigma, 0.5 * std::hypot(d.x, d.y) / std::sqrt(2.0));
        double pa = 0.0, q = 1.0;
        fromEllipticityVector(inner, pa, q);
        cue.detail += "; inner half PA " + formatNumber(pa, 4) + " q " + formatNumber(q, 3);
        fromEllipticityVector(outer, pa, q);
        cue.detail += ", outer half PA " + formatNumber(pa, 4) + " q " + formatNumber(q, 3);
    }
    return cue;
}

// ---- reconciling -----------------------------------------------------------------------------------------

void reconcileCues(GalaxySegment& g, const GeometryCueOptions& opt)
{
    const GeometryCue* disk = nullptr;
    const GeometryCue* sym = nullptr;
    for (const auto& c : g.cues) {
        if (!c.ok) continue;
        if (c.name == "outer isophotes") disk = &c;
        if (c.name == "symmetry") sym = &c;
    }
    if (!disk) return;
    glm::dvec2 e = disk->vector;
    double sigma = disk->sigma;
    g.geometry_cue = disk->name;
    // Nearly edge-on (or beyond what de-projects): symmetry of a de-projection is ill-conditioned, the outer
    // isophotes stand.
    const bool edgeOn = std::hypot(e.x, e.y) >= opt.max_chi;
    if (sym && !edgeOn) {
        // The symmetry cue decides: it uses all of the disk's light beyond the bar at once, where an isophote follows
        // one level, which a ring, the bar's ends or an arm can hold at one radius. On the real-photograph set
        // (tests/data/real) it is within the tolerances on more galaxies than the isophotes alone and no fewer than
        // their weighted mean (README, "Geometry on real photographs"). The outer isophotes are its check: their
        // gap enters the uncertainty, and a large one is reported.
        const glm::dvec2 d = disk->vector - sym->vector;
        const double gap = std::hypot(d.x, d.y);
        e = sym->vector;
        sigma = std::sqrt(sym->sigma * sym->sigma + 0.25 * gap * gap);
        g.geometry_cue = "symmetry";
        if (gap > opt.disagreement)
            g.notes.push_back("the geometry cues disagree: outer isophotes PA " + formatNumber(disk->pa_deg, 4) + " deg, axis ratio " +
                              formatNumber(disk->axis_ratio) + "; symmetry PA " + formatNumber(sym->pa_deg, 4) + " deg, axis ratio " +
                              formatNumber(sym->axis_ratio) + " (the symmetry cue is used; check it or override it)");
    }
    fromEllipticityVector(e, g.pa_deg, g.axis_ratio);
    const OrientationSigma s = orientationSigma(e, sigma);
    g.axis_ratio_sigma = s.axis_ratio;
    g.pa_sigma_deg = s.pa_deg;
}

OrientationSigma orientationSigma(const glm::dvec2& e, double sigma)
{
    double pa = 0.0, q = 1.0;
    fromEllipticityVector(e, pa, q);
    const double chi = std::min(std::hypot(e.x, e.y), 0.999);
    return {sigma * q / ((1.0 - chi) * (1.0 + chi)), std::min(90.0, glm::degrees(sigma / std::max(2.0 * chi, 1e-9)))};
}

} // namespace galaxy
