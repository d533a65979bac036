// The galaxy itself: segmentation with deblending, the outer isophote
// that sets the map radius, the soft weight that fades the galaxy out, and the isophote-ellipse geometry.
//
// Steps (each a function below):
//   1. Sources: the blurred luminance above the sky noise, split into sources by peak persistence (a union-find
//      flood from the brightest pixel down; where two sources meet, the fainter one keeps its identity only if
//      its prominence and its area are significant: a companion galaxy does, an arm knot does not).
//   2. The galaxy is the source with the most light; other significant sources are companions (masked).
//   3. Outer isophote: the azimuthal median profile in elliptical rings reaches the sky noise.
//   4. Isophote ellipses between inner and outer fractions of that radius: on each of `rays` rays from the centre,
//      the isophote's crossing (where the blurred light falls below the level and stays below for a smoothing
//      length); rays blocked by a companion or the picture's border are dropped; a conic is fitted by linear least
//      squares with one round of outlier rejection. The median of the fits is the geometry, their scatter the
//      uncertainty; the centre is then the nucleus near the fits' median centre (unless nearly edge-on).
//   5. The weight: the galaxy region (blurred, so it fades), times a taper from the outer isophote to the map
//      radius, times a fade toward the picture's border, zero on companions.
#include "galaxy/image/filters.h"
#include "galaxy/core/format.h"
#include "galaxy/preprocess/disk_frame.h"
#include "galaxy/preprocess/preprocess.h"

#include <glm/geometric.hpp>
#include <glm/trigonometric.hpp>
#include <glm/vec2.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numeric>
#include <optional>
#include <sstream>

namespace galaxy {

namespace {

// The median as the segmentation has always taken it: for an even count the upper of the two middle values.
double medianOf(std::vector<double> v) { return v.empty() ? 0.0 : orderStatistic(v, v.size() / 2); }

double madSigma(const std::vector<double>& v, double centre)
{
    std::vector<double> d;
    for (double x : v) d.push_back(std::abs(x - centre));
    return kMadToSigma * medianOf(d);
}


struct Ellipse {
    double cx, cy, pa_deg, q;
    // Elliptical radius (semi-major-axis units) of image point (x, y).
    double radius(double x, double y) const
    {
        return DiskFrame(cx, cy, pa_deg).radius(x, y, std::max(q, 1e-3));
    }
};

// ---- 1-2. Sources by peak persistence ------------------------------------------------------------------

struct UnionFind {
    std::vector<int> parent;
    int find(int a)
    {
        while (parent[size_t(a)] != a) a = parent[size_t(a)] = parent[size_t(parent[size_t(a)])];
        return a;
    }
};

// Labels of the blurred image's sources (component root per pixel, -1 below the threshold) and the main one.
struct Sources {
    std::vector<int> root; ///< per pixel
    int main = -1;
    std::vector<int> companions; ///< roots of other significant sources
};

// Pieces of the galaxy that the deblending split off (an arm segment whose saddles toward the centre are dark dust
// lanes, as in M51) are given back to it. A piece is told from a companion by its shape about the two centres:
//   - uncentred: its light-weighted centre is more than half its equivalent radius (sqrt(area / pi)) from its peak.
//     A companion's light is centred on its nucleus, a bridge or tail included only in part (a bridge pulls it by
//     about half a radius); an arm's brightest knot sits anywhere along it;
//   - an arc about the galaxy: the spread of its pixels' distances from the galaxy's peak is less than half their
//     spread about its own peak (a round blob far away: 0.71; a blob with a bridge toward the galaxy: more);
//   - joined: it touches the galaxy or a piece already given back (an island stays a source), and not the picture's
//     border (a cut source's centre is moved by the cut).
// All three must hold: an edge-on companion lying across the galaxy's radius is an arc but centred (NGC 4302 beside
// NGC 4298), a companion with a bridge is uncentred but radial.
void givePiecesBack(Sources& s, const Image<float>& Lb, double thr, const std::vector<int>& order)
{
    const int w = Lb.width, h = Lb.height;
    if (s.companions.empty() || s.main < 0) return;
    struct Shape { double sx = 0, sy = 0, sf = 0, own = 0, r = 0, r2 = 0; size_t n = 0; bool border = false; };
    std::vector<Shape> sh(s.companions.size());
    std::vector<int> slot(size_t(w) * h, -1);
    for (size_t k = 0; k < s.companions.size(); ++k) slot[size_t(s.companions[k])] = int(k);
    const double mx = s.main % w, my = s.main / w;
    for (int p : order) {
        const int r = s.root[size_t(p)];
        if (r < 0 || slot[size_t(r)] < 0) continue;
        Shape& a = sh[size_t(slot[size_t(r)])];
        const double f = Lb[size_t(p)] - thr;
        const int x = p % w, y = p / w;
        const double d = std::hypot(x - mx, y - my);
        a.sx += f * x, a.sy += f * y, a.sf += f, ++a.n;
        a.own += double((x - r % w) * (x - r % w) + (y - r / w) * (y - r / w));
        a.r += d, a.r2 += d * d;
        a.border |= x == 0 || y == 0 || x == w - 1 || y == h - 1;
    }
    std::vector<uint8_t> piece(s.companions.size(), 0);
    for (size_t k = 0; k < s.companions.size(); ++k) {
        const Shape& a = sh[k];
        const int c = s.companions[k];
        const double n = double(a.n), off = a.sf > 0 ? std::hypot(a.sx / a.sf - c % w, a.sy / a.sf - c / w) : 0.0;
        const double radial = std::sqrt(std::max(0.0, a.r2 / n - (a.r / n) * (a.r / n))), about = std::sqrt(a.own / n);
        piece[k] = !a.border && off > 0.5 * std::sqrt(n / M_PI) && radial < 0.5 * about;
    }
    // Joined: grow from the galaxy through the pieces that touch it, until none is added.
    for (bool added = true; added;) {
        added = false;
        for (int p : order) {
            const int r = s.root[size_t(p)];
            if (r < 0 || slot[size_t(r)] < 0 || piece[size_t(slot[size_t(r)])] != 1) continue;
            const int x = p % w, y = p / w;
            bool touches = false;
            for (int yy = std::max(0, y - 1); yy <= std::min(h - 1, y + 1) && !touches; ++yy)
                for (int xx = std::max(0, x - 1); xx <= std::min(w - 1, x + 1); ++xx)
                    if (s.root[size_t(yy) * w + xx] == s.main) { touches = true; break; }
            if (!touches) continue;
            piece[size_t(slot[size_t(r)])] = 2; // given back: its pixels become the galaxy's below
            for (int q : order) if (s.root[size_t(q)] == r) s.root[size_t(q)] = s.main;
            added = true;
        }
    }
    std::vector<int> kept;
    for (size_t k = 0; k < s.companions.size(); ++k) if (piece[k] != 2) kept.push_back(s.companions[k]);
    s.companions = kept;
}

Sources findSources(const Image<float>& Lb, double thr, const SegmentOptions& opt)
{
    const int w = Lb.width, h = Lb.height;
    const size_t n = Lb.pixelCount();
    std::vector<int> order;
    for (size_t i = 0; i < n; ++i)
        if (std::isfinite(Lb[i]) && Lb[i] > thr) order.push_back(int(i));
    std::sort(order.begin(), order.end(), [&](int a, int b) { return Lb[size_t(a)] > Lb[size_t(b)]; });
    UnionFind uf{std::vector<int>(n, -1)};
    std::vector<double> peak(n, 0.0), flux(n, 0.0);
    std::vector<size_t> area(n, 0);
    const size_t minArea = std::max<size_t>(25, size_t(opt.min_source_fraction * double(n)));
    double total = 0.0; // the light above the threshold, against which a branch's share is judged
    for (int p : order) total += Lb[size_t(p)] - thr;
    for (int p : order) {
        const double v = Lb[size_t(p)];
        const int x = p % w, y = p / w;
        int roots[8], nr = 0;
        for (int yy = std::max(0, y - 1); yy <= std::min(h - 1, y + 1); ++yy)
            for (int xx = std::max(0, x - 1); xx <= std::min(w - 1, x + 1); ++xx) {
                const int q = yy * w + xx;
                if (q == p || uf.parent[size_t(q)] < 0) continue;
                const int r = uf.find(q);
                if (std::find(roots, roots + nr, r) == roots + nr) roots[nr++] = r;
            }
        uf.parent[size_t(p)] = p;
        if (nr == 0) {
            peak[size_t(p)] = v, area[size_t(p)] = 1, flux[size_t(p)] = v - thr;
            continue;
        }
        for (int a = 1; a < nr; ++a) // brightest peak first (insertion sort of at most 8)
            for (int b = a; b > 0 && peak[size_t(roots[b])] > peak[size_t(roots[b - 1])]; --b) std::swap(roots[b], roots[b - 1]);
        int top = roots[0];
        uf.parent[size_t(p)] = top;
        area[size_t(top)] += 1;
        flux[size_t(top)] += v - thr;
        for (int k = 1; k < nr; ++k) {
            const int o = roots[k];
            const double prominence = peak[size_t(o)] - v, height = peak[size_t(o)] - thr;
            // Its own source: prominent, large, and carrying a share of all the light above the threshold in its
            // light above the saddle (SExtractor's and photutils' deblending contrast), whatever its shape: a
            // companion joined by a bridge, an edge-on neighbour. Arm segments fail the prominence (their saddles
            // along the arm are high) or the share.
            const double above = flux[size_t(o)] - double(area[size_t(o)]) * (v - thr);
            if (prominence >= opt.deblend_contrast * height && area[size_t(o)] >= minArea && above >= opt.deblend_min_contrast * total)
                continue; // its own source
            uf.parent[size_t(o)] = top;
            area[size_t(top)] += area[size_t(o)];
            flux[size_t(top)] += flux[size_t(o)];
        }
    }
    Sources s;
    s.root.assign(n, -1);
    double best = -1.0;
    for (int p : order) {
        const int r = uf.find(p);
        s.root[size_t(p)] = r;
        if (r == p && flux[size_t(r)] > best) best = flux[size_t(r)], s.main = r;
    }
    for (int p : order)
        if (uf.find(p) == p && p != s.main && area[size_t(p)] >= minArea) s.companions.push_back(p);
    givePiecesBack(s, Lb, thr, order);
    return s;
}

// ---- 3. Profiles in elliptical rings -------------------------------------------------------------------

// Azimuthal median of img over pixels allowed by `use`, in rings of width dr (ring k: [k dr, (k+1) dr)).
std::vector<double> ringMedians(const Image<float>& img, const Mask& use, const Ellipse& e, double dr, int rings)
{
    const int w = img.width, h = img.height;
    std::vector<std::vector<double>> ring(static_cast<size_t>(rings));
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            const size_t i = size_t(y) * w + x;
            if (!use[i] || !std::isfinite(img[i])) continue;
            const int k = int(e.radius(x, y) / dr);
            if (k < rings) ring[size_t(k)].push_back(img[i]);
        }
    std::vector<double> out(size_t(rings), std::numeric_limits<double>::quiet_NaN());
    for (int k = 0; k < rings; ++k)
        if (ring[size_t(k)].size() >= 3) out[size_t(k)] = medianOf(ring[size_t(k)]);
    return out;
}

// Radius where the profile first falls below `floor` (linear interpolation between ring centres).
double edgeRadius(const std::vector<double>& prof, double dr, double floor)
{
    for (size_t k = 1; k < prof.size(); ++k) {
        if (!std::isfinite(prof[k])) continue;
        if (prof[k] < floor) {
            const double a = std::isfinite(prof[k - 1]) ? prof[k - 1] : floor;
            const double f = a > prof[k] ? std::clamp((a - floor) / (a - prof[k]), 0.0, 1.0) : 0.0;
            return (double(k) - 0.5 + f) * dr;
        }
    }
    return (double(prof.size()) - 0.5) * dr;
}

// Linear interpolation of the ring profile at radius r.
double profileAt(const std::vector<double>& prof, double dr, double r)
{
    const double u = r / dr - 0.5;
    const int k0 = std::clamp(int(std::floor(u)), 0, int(prof.size()) - 1), k1 = std::min(k0 + 1, int(prof.size()) - 1);
    const double f = std::clamp(u - k0, 0.0, 1.0);
    return prof[size_t(k0)] + (prof[size_t(k1)] - prof[size_t(k0)]) * f;
}

// ---- 4. Isophote ellipses ------------------------------------------------------------------------------

// Least-squares conic A x^2 + B xy + C y^2 + D x + E y = 1 through points (x, yUp) relative to (ox, oy), scaled by s.
bool fitConic(const std::vector<glm::dvec2>& pts, const std::vector<bool>& keep, Ellipse& out, double ox, double oy, double s)
{
    double M[5][5] = {}, b[5] = {};
    int cnt = 0;
    for (size_t k = 0; k < pts.size(); ++k) {
        if (!keep[k]) continue;
        const double x = (pts[k].x - ox) / s, y = (pts[k].y - oy) / s;
        const double row[5] = {x * x, x * y, y * y, x, y};
        for (int i = 0; i < 5; ++i) {
            b[i] += row[i];
            for (int j = 0; j < 5; ++j) M[i][j] += row[i] * row[j];
        }
        ++cnt;
    }
    if (cnt < 8) return false;
    // Gaussian elimination with partial pivoting.
    for (int c = 0; c < 5; ++c) {
        int piv = c;
        for (int r = c + 1; r < 5; ++r) if (std::abs(M[r][c]) > std::abs(M[piv][c])) piv = r;
        if (!(std::abs(M[piv][c]) > 1e-14)) return false;
        std::swap(M[c], M[piv]);
        std::swap(b[c], b[piv]);
        for (int r = c + 1; r < 5; ++r) {
            const double f = M[r][c] / M[c][c];
            for (int j = c; j < 5; ++j) M[r][j] -= f * M[c][j];
            b[r] -= f * b[c];
        }
    }
    double p[5];
    for (int c = 4; c >= 0; --c) {
        double acc = b[c];
        for (int j = c + 1; j < 5; ++j) acc -= M[c][j] * p[j];
        p[c] = acc / M[c][c];
    }
    const double A = p[0], B = p[1], C = p[2], D = p[3], E = p[4];
    const double det = 4 * A * C - B * B;
    if (!(det > 0.0)) return false; // not an ellipse
    const double x0 = (B * E - 2 * C * D) / det, y0 = (B * D - 2 * A * E) / det;
    const double K = 1.0 - (A * x0 * x0 + B * x0 * y0 + C * y0 * y0 + D * x0 + E * y0);
    const double tr = A + C, rad = std::sqrt(std::max(0.0, 0.25 * (A - C) * (A - C) + 0.25 * B * B));
    const double l1 = 0.5 * tr - rad, l2 = 0.5 * tr + rad; // l1 <= l2: l1 belongs to the major axis
    if (!(l1 > 0.0) || !(K > 0.0)) return false;
    // Major-axis direction: eigenvector of l1 of [[A, B/2], [B/2, C]].
    const double ex = std::abs(B) > 1e-300 ? 0.5 * B : (A <= C ? 1.0 : 0.0);
    const double ey = std::abs(B) > 1e-300 ? l1 - A : (A <= C ? 0.0 : 1.0);
    double pa = glm::degrees(std::atan2(ey, ex));
    pa = std::fmod(std::fmod(pa, 180.0) + 180.0, 180.0);
    out.cx = ox + x0 * s;
    out.cy = -(oy + y0 * s); // back from y-up to rows
    out.pa_deg = pa;
    out.q = std::sqrt(l1 / l2);
    return true;
}

std::optional<IsophoteEllipse> fitIsophote(const Image<float>& Lb, const Mask& label, const Ellipse& start, double level, double sma, int smooth,
                                           int rays)
{
    const int w = Lb.width, h = Lb.height;
    const double tmax = 2.0 * sma + 4.0 * smooth;
    std::vector<glm::dvec2> pts;
    const auto sample = [&](double x, double y, double& v) {
        const int xi = int(std::lround(x)), yi = int(std::lround(y));
        if (xi < 0 || yi < 0 || xi >= w || yi >= h) return uint8_t(3);
        const size_t i = size_t(yi) * w + xi;
        v = Lb[i];
        return std::isfinite(v) ? label[i] : uint8_t(3);
    };
    for (int j = 0; j < rays; ++j) {
        const double th = 2.0 * M_PI * (j + 0.5) / rays;
        const double dx = std::cos(th), dy = -std::sin(th);
        double prev = 0.0, below = 0.0, tcross = -1.0;
        bool blocked = false;
        for (double t = 0.0; t <= tmax; t += 0.5) {
            double v = 0.0;
            const uint8_t lab = sample(start.cx + t * dx, start.cy + t * dy, v);
            if (lab >= 2) { blocked = tcross < 0.0 || below < smooth; break; }
            if (v >= level) {
                below = 0.0;
                tcross = -1.0;
            } else {
                if (tcross < 0.0) tcross = t > 0.0 && prev > v ? t - 0.5 + 0.5 * (prev - level) / (prev - v) : t;
                below += 0.5;
                if (below >= 2.0 * smooth) break;
            }
            prev = v;
        }
        if (blocked || tcross <= 0.0) continue;
        pts.push_back({start.cx + tcross * dx, -(start.cy + tcross * dy)}); // y up for the conic
    }
    if (pts.size() < size_t(std::max(12, rays / 3))) return std::nullopt;
    std::vector<bool> keep(pts.size(), true);
    Ellipse e{};
    for (int round = 0; round < 3; ++round) {
        if (!fitConic(pts, keep, e, start.cx, -start.cy, std::max(1.0, sma))) return std::nullopt;
        std::vector<double> res;
        for (const auto& p : pts) res.push_back(e.radius(p.x, -p.y));
        const double med = medianOf(res), sig = std::max(0.01 * med, madSigma(res, med));
        int kept = 0;
        for (size_t k = 0; k < pts.size(); ++k) kept += (keep[k] = std::abs(res[k] - med) <= 3.0 * sig) ? 1 : 0;
        if (kept < 12) return std::nullopt;
    }
    IsophoteEllipse out;
    out.level = level;
    out.cx = e.cx;
    out.cy = e.cy;
    out.pa_deg = e.pa_deg;
    out.axis_ratio = e.q;
    out.points = int(std::count(keep.begin(), keep.end(), true));
    // The semi-major axis: the median elliptical radius of the points kept, in the fitted frame.
    std::vector<double> rr;
    for (size_t k = 0; k < pts.size(); ++k) if (keep[k]) rr.push_back(e.radius(pts[k].x, -pts[k].y));
    out.sma_px = medianOf(rr);
    return out;
}

// The picture's exterior: pixels connected to the frame's edge through NaN blanks or through a constant fill (every
// channel at its minimum, as the black frame around a rotated or cropped photograph). A fill region smaller than 0.5%
// of the picture is sky that happens to be clipped, not a frame. Fill pixels of the exterior are labelled 3.
Mask pictureExterior(const Band& band, Mask& label)
{
    const int w = band.width, h = band.height, nc = band.channels;
    const size_t n = band.pixelCount();
    std::vector<float> lo(size_t(nc), std::numeric_limits<float>::infinity());
    for (size_t i = 0; i < n; ++i)
        for (int c = 0; c < nc; ++c) {
            const float v = band.data[i * nc + c];
            if (std::isfinite(v)) lo[size_t(c)] = std::min(lo[size_t(c)], v);
        }
    Mask fill(w, h);
    for (size_t i = 0; i < n; ++i) {
        bool f = true, blank = false;
        for (int c = 0; c < nc; ++c) {
            const float v = band.data[i * nc + c];
            blank |= !std::isfinite(v);
            f &= v == lo[size_t(c)];
        }
        fill[i] = blank ? 2 : (f ? 1 : 0);
    }
    // Flood from the frame's edge through fill and blanks.
    Mask ext(w, h);
    std::vector<size_t> stack;
    const auto seed = [&](int x, int y) {
        const size_t i = size_t(y) * w + x;
        if (fill[i] && !ext[i]) ext[i] = 1, stack.push_back(i);
    };
    for (int x = 0; x < w; ++x) seed(x, 0), seed(x, h - 1);
    for (int y = 0; y < h; ++y) seed(0, y), seed(w - 1, y);
    size_t fillCount = 0;
    while (!stack.empty()) {
        const size_t i = stack.back();
        stack.pop_back();
        fillCount += fill[i] == 1;
        const int x = int(i % w), y = int(i / w);
        if (x > 0) seed(x - 1, y);
        if (x + 1 < w) seed(x + 1, y);
        if (y > 0) seed(x, y - 1);
        if (y + 1 < h) seed(x, y + 1);
    }
    const bool frame = double(fillCount) >= 0.005 * double(n);
    for (size_t i = 0; i < n; ++i) {
        if (ext[i] && fill[i] == 1 && !frame) ext[i] = 0;
        if (ext[i] && fill[i] == 1) label[i] = 3;
    }
    return ext;
}

// Per pixel: 0 sky, 1 the galaxy, 2 another source, 3 outside the picture (NaN).
Mask sourceLabels(const Image<float>& L, const Sources& src)
{
    const size_t n = L.size();
    Mask label(L.width, L.height);
    for (size_t i = 0; i < n; ++i) {
        if (!std::isfinite(L[i])) label[i] = 3;
        else if (src.root[i] >= 0 && src.root[i] == src.main) label[i] = 1;
        else if (src.root[i] >= 0 && std::find(src.companions.begin(), src.companions.end(), src.root[i]) != src.companions.end())
            label[i] = 2;
    }
    return label;
}

// Starting geometry: unit-weight moments of the galaxy region (the moments of the whole picture are pulled by
// companions); the measured moments when the region is degenerate.
Ellipse regionEllipse(const GalaxySegment& g, const Moments& m)
{
    const int w = g.label.width;
    const size_t n = g.label.size();
    Ellipse e{m.cx, m.cy, m.pa_deg, std::max(m.axis_ratio, 0.05)};
    double s0 = 0, sx = 0, sy = 0;
    for (size_t i = 0; i < n; ++i) if (g.label[i] == 1) s0 += 1, sx += double(i % w), sy += double(i / w);
    if (s0 >= 25) {
        const double cx = sx / s0, cy = sy / s0;
        double xx = 0, yy = 0, xy = 0;
        for (size_t i = 0; i < n; ++i) {
            if (g.label[i] != 1) continue;
            const double dx = double(i % w) - cx, dyUp = cy - double(i / w);
            xx += dx * dx, yy += dyUp * dyUp, xy += dx * dyUp;
        }
        const double half = 0.5 * (xx + yy), rad = std::sqrt(0.25 * (xx - yy) * (xx - yy) + xy * xy);
        const double l1 = half + rad, l2 = std::max(0.0, half - rad);
        double pa = glm::degrees(0.5 * std::atan2(2.0 * xy, xx - yy));
        e = {cx, cy, std::fmod(pa + 180.0, 180.0), l1 > 0 ? std::max(0.05, std::sqrt(l2 / l1)) : 1.0};
    }
    return e;
}

// 4. Isophote ellipses over the outer disk, between opt.inner and opt.outer of the outer radius, starting from `e`.
void fitIsophotes(GalaxySegment& g, const Image<float>& Li, const Mask& use, const Ellipse& e, double dr, int rings, double thr,
                  double minLevel, const SegmentOptions& opt)
{
    const int r = g.smooth_radius;
    const std::vector<double> profB = ringMedians(Li, use, e, dr, rings);
    const int N = std::max(1, opt.isophotes);
    for (int k = 0; k < N; ++k) {
        const double a = g.outer_radius_px * (opt.inner + (opt.outer - opt.inner) * (N == 1 ? 0.5 : double(k) / (N - 1)));
        const double level = profileAt(profB, dr, a);
        if (!(level > thr) || !(level > minLevel)) continue;
        if (auto fit = fitIsophote(Li, g.label, e, level, a, r, opt.rays)) g.ellipses.push_back(*fit);
    }
}

// The nucleus near `start`: the brightest of the galaxy's pixels within `radius`, and the region connected to it that
// is above kNucleusTop of it (a cusp's top, a saturated core's whole plateau, however wide), its centroid with each
// pixel weighted by its light above that level (as SExtractor's barycentre: a plateau's blurred rim places it to a
// fraction of a pixel). nullopt if there is no light there.
constexpr double kNucleusTop = 0.9;
std::optional<glm::dvec2> nucleusCentre(const Image<float>& Li, const Mask& label, glm::dvec2 start, double radius)
{
    const int w = Li.width, h = Li.height;
    const auto galaxy = [&](size_t i) { return label[i] == 1 && std::isfinite(Li[i]); };
    size_t top = Li.size();
    for (int y = std::max(0, int(start.y - radius)); y <= std::min(h - 1, int(start.y + radius) + 1); ++y)
        for (int x = std::max(0, int(start.x - radius)); x <= std::min(w - 1, int(start.x + radius) + 1); ++x) {
            const size_t i = size_t(y) * w + x;
            if (std::hypot(x - start.x, y - start.y) <= radius && galaxy(i) && (top == Li.size() || Li[i] > Li[top])) top = i;
        }
    if (top == Li.size() || !(Li[top] > 0.0f)) return std::nullopt;
    const double level = kNucleusTop * Li[top];
    std::vector<size_t> stack{top};
    std::vector<bool> seen(Li.size(), false);
    seen[top] = true;
    glm::dvec2 sum(0.0);
    double weight = 0.0;
    constexpr std::array<std::array<int, 2>, 4> step{{{1, 0}, {-1, 0}, {0, 1}, {0, -1}}};
    while (!stack.empty()) {
        const size_t i = stack.back();
        stack.pop_back();
        const int x = int(i % size_t(w)), y = int(i / size_t(w));
        sum += (Li[i] - level) * glm::dvec2(x, y), weight += Li[i] - level;
        for (const auto& d : step) {
            const int nx = x + d[0], ny = y + d[1];
            if (nx < 0 || ny < 0 || nx >= w || ny >= h) continue;
            const size_t n = size_t(ny) * w + nx;
            if (!seen[n] && galaxy(n) && Li[n] > level) seen[n] = true, stack.push_back(n);
        }
    }
    return sum / weight; // the top pixel alone weighs a tenth of its light
}

// The geometry from three or more isophote ellipses (g.ellipses): the centre (the nucleus near the fits' median
// centre), the orientation from the cues (geometry_cues.cpp: the outer disk's ellipses and the symmetry of the
// de-projected light), with notes.
void ellipseGeometry(GalaxySegment& g, const Image<float>& Li, const SegmentOptions& opt)
{
    std::vector<double> cx, cy;
    for (const auto& el : g.ellipses) cx.push_back(el.cx), cy.push_back(el.cy);
    g.ellipse_geometry = true;
    g.cx = g.isophote_cx = medianOf(cx), g.cy = g.isophote_cy = medianOf(cy);
    g.cx_sigma = madSigma(cx, g.cx), g.cy_sigma = madSigma(cy, g.cy);
    const DiskIsophotes disk = outerDiskIsophotes(g.ellipses, g.outer_radius_px, opt.cues);
    // The centre is the nucleus, where the bulge sits and about which the disk turns: a lopsided disk's outer
    // isophotes are centred off it, toward its brighter side (NGC 300's median centre by 9 px, NGC 2997's by 6). Nearly
    // edge-on the dust lane hides it and its light peaks beside the mid-plane, so the isophotes' centre stays there.
    if (opt.nucleus_radius > 0.0 && glm::length(disk.mean) < opt.cues.max_chi)
        if (const auto n = nucleusCentre(Li, g.label, {g.cx, g.cy}, opt.nucleus_radius * g.smooth_radius)) {
            g.nucleus_shift_px = std::hypot(n->x - g.cx, n->y - g.cy);
            g.cx = n->x, g.cy = n->y;
        }
    g.bar = disk.bar;
    g.disk_inner_px = disk.inner_px;
    GeometryCue a;
    a.name = "outer isophotes";
    a.ok = true;
    a.vector = a.raw_vector = disk.mean;
    a.sigma = std::max(0.02, disk.sigma);
    fromEllipticityVector(a.vector, a.pa_deg, a.axis_ratio);
    a.r0_px = disk.inner_px;
    a.r1_px = g.ellipses.back().sma_px;
    a.detail = std::to_string(disk.count) + " of " + std::to_string(g.ellipses.size()) + " ellipses agree beyond " + formatNumber(disk.inner_px, 4) + " px";
    g.cues.push_back(a);
    if (g.bar.found)
        g.notes.push_back("a bar (or an elongated inner structure): ellipticity " + formatNumber(g.bar.ellipticity, 2) + " at " + formatNumber(g.bar.radius_px, 4) +
                          " px, PA " + formatNumber(g.bar.pa_deg, 4) + " deg, ending near " + formatNumber(g.bar.end_px, 4) + " px; the geometry is from the disk beyond it");
    if (opt.cues.symmetry) {
        Mask ok(g.label.width, g.label.height);
        for (size_t i = 0; i < ok.size(); ++i) ok[i] = g.label[i] <= 1 && std::isfinite(Li[i]);
        const double r0 = std::max(0.3 * g.outer_radius_px, g.bar.found ? opt.cues.bar_margin * g.bar.end_px : 0.0);
        const double r1 = 0.95 * g.outer_radius_px;
        g.cues.push_back(symmetryCue(Li, ok, g.cx, g.cy, r0, r1, disk.mean, opt.cues));
    }
    reconcileCues(g, opt.cues);
    if (g.axis_ratio > 0.93)
        g.notes.push_back("nearly face-on (axis ratio " + formatNumber(g.axis_ratio) + "): the position angle is poorly defined (+-" +
                          formatNumber(g.pa_sigma_deg, 2) + " deg) and matters little");
    else if (g.pa_sigma_deg > 10.0 || g.axis_ratio_sigma > 0.08)
        g.notes.push_back("the geometry is uncertain (PA +-" + formatNumber(g.pa_sigma_deg, 2) + " deg, axis ratio +-" + formatNumber(g.axis_ratio_sigma, 2) +
                          "): strong arms, a bar, a warp or a disturbed galaxy; check it or override it");
}

// Where the picture ends inside the galaxy (its frame's edge, or the blank or constant fill around it), the map
// stops there, so that the volume fades at an ellipse instead of ending at the picture's straight border.
void stopAtPictureBorder(GalaxySegment& g, const Ellipse& e, const Mask& exterior, double margin)
{
    const int w = exterior.width, h = exterior.height, r = g.smooth_radius;
    double touch = std::numeric_limits<double>::infinity();
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            const bool edge = x == 0 || y == 0 || x == w - 1 || y == h - 1;
            if (edge || exterior[size_t(y) * w + x]) touch = std::min(touch, e.radius(x, y));
        }
    if (touch < g.map_radius_px && touch > 8.0 * r) {
        g.notes.push_back("the galaxy reaches the picture's border: the map stops at " + formatNumber(touch, 4) + " px (the outer isophote is at " +
                          formatNumber(g.outer_radius_px, 4) + " px); the disk beyond the picture is not reconstructed");
        g.map_radius_px = touch;
        g.outer_radius_px = std::min(g.outer_radius_px, touch / margin);
    } else if (touch < g.outer_radius_px) {
        // Too near the centre to stop the map there: said, since the geometry then rests on a part of the galaxy.
        g.notes.push_back("the picture's border cuts the galaxy " + formatNumber(touch, 3) + " px from its centre, well inside its outer isophote (" +
                          formatNumber(g.outer_radius_px, 4) + " px): its geometry rests on the part inside the picture");
    }
}

// 5. The weight: the galaxy region blurred, less the other sources, tapered between the outer and the map radius,
// toward the picture's border and near NaN blanks.
void segmentWeight(GalaxySegment& g, const Ellipse& e)
{
    const int w = g.label.width, h = g.label.height, r = g.smooth_radius;
    const size_t n = g.label.size();
    // Each mask is blurred and let go before the next is made (the stage's peak memory is here).
    const auto blurred = [&](std::uint8_t label, int passes) {
        Image<float> m(w, h);
        for (size_t i = 0; i < n; ++i) m[i] = g.label[i] == label ? 1.0f : 0.0f;
        for (int p = 0; p < passes; ++p) m = boxBlur(m, r);
        return m;
    };
    Image<float> wIn = blurred(1, 2), wOther = blurred(2, 1);
    g.weight = Image<float>(w, h);
    g.fade = Image<float>(w, h);
    const double r0 = g.outer_radius_px, r1 = g.map_radius_px;
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            const size_t i = size_t(y) * w + x;
            if (g.label[i] == 3) continue;
            const double re = e.radius(x, y);
            const double taper = mapTaper(re, r0, r1);
            const double border = std::clamp(double(std::min({x, y, w - 1 - x, h - 1 - y})) / r, 0.0, 1.0);
            // Under another source the de-projection fills in the disk's light at that radius, times the taper.
            g.fade[i] = float(g.label[i] == 2 ? taper : std::clamp(double(wIn[i]), 0.0, 1.0) * taper * border);
            if (g.label[i] == 2) continue;
            g.weight[i] = float(std::clamp(double(wIn[i]), 0.0, 1.0) * (1.0 - std::clamp(double(wOther[i]), 0.0, 1.0)) * taper * border);
        }
    wIn = Image<float>(0, 0);
    wOther = Image<float>(0, 0);
    // Near NaN blanks: fade over the smoothing length too.
    Image<float> vb(w, h);
    for (size_t i = 0; i < n; ++i) vb[i] = g.label[i] == 3 ? 0.0f : 1.0f;
    vb = boxBlur(vb, r);
    for (size_t i = 0; i < n; ++i) {
        const float f = float(std::clamp(2.0 * vb[i] - 1.0, 0.0, 1.0));
        g.weight[i] *= f;
        g.fade[i] *= f;
    }
}

// 1-4: the sources, the outer isophote, the ellipses and the map radius into `g`; the ellipse the weight is tapered
// on. Its blurred copies of the picture are freed before the weight is made (a quarter of the stage's peak memory).
Ellipse segmentMeasure(const Band& band, const Moments& m, const SegmentOptions& opt, GalaxySegment& g)
{
    const int w = band.width, h = band.height;
    const size_t n = band.pixelCount();
    const Image<float> L = luminance(band);
    const int r = opt.smooth_radius > 0 ? opt.smooth_radius : std::max(2, std::min(w, h) / 100);
    g.smooth_radius = r;
    const Image<float> Lb = boxBlur(boxBlur(L, r), r); // a tent kernel: no box-shaped artefacts

    // Noise of the blurred and of the plain image (sky already subtracted).
    Band bb(Lb), lb(L);
    bb.path = lb.path = band.path;
    const SkyEstimate skyB = estimateSky(bb), skyL = estimateSky(lb);
    double peak = 0.0;
    for (float v : Lb.data) if (std::isfinite(v)) peak = std::max(peak, double(v));
    const double sigmaB = std::max(skyB.sigma[0], 1e-4 * peak), sigmaL = std::max(skyL.sigma[0], 1e-4 * peak);
    const double thr = skyB.level[0] + opt.threshold_sigma * sigmaB;

    // 1-2. Sources (on the same blur unless deblend_radius says otherwise).
    const int rd = opt.deblend_radius > 0 ? opt.deblend_radius : r;
    const Sources src = [&] {
        if (rd == r) return findSources(Lb, thr, opt);
        Band bd(boxBlur(boxBlur(L, rd), rd));
        bd.path = band.path;
        const SkyEstimate skyD = estimateSky(bd);
        return findSources(bd, skyD.level[0] + opt.threshold_sigma * std::max(skyD.sigma[0], 1e-4 * peak), opt);
    }();
    g.label = sourceLabels(L, src);
    g.companions = int(src.companions.size());
    const Mask exterior = pictureExterior(band, g.label);
    Ellipse e = regionEllipse(g, m);

    // 3. Outer isophote from the plain image (not the companions' pixels, not outside the picture).
    Mask use(w, h);
    for (size_t i = 0; i < n; ++i) use[i] = g.label[i] <= 1;
    const double dr = std::max(1.0, 0.5 * r);
    const int rings = int(std::ceil(std::hypot(w, h) / dr)) + 1;
    const auto outerRadius = [&](const Ellipse& el) {
        const std::vector<double> prof = ringMedians(L, use, el, dr, rings);
        const double centre = std::isfinite(prof[0]) ? prof[0] : 0.0;
        return edgeRadius(prof, dr, std::max(opt.edge_sigma * sigmaL, opt.edge_fraction * centre));
    };
    g.outer_radius_px = outerRadius(e);

    // Isophotes on a lighter blur than the segmentation's: a round kernel makes inclined isophotes rounder.
    const int ri = std::max(1, r / 2);
    const Image<float> Li = boxBlur(boxBlur(L, ri), ri);
    if (g.outer_radius_px > 4.0 * r) fitIsophotes(g, Li, use, e, dr, rings, thr, opt.isophote_sigma * sigmaL, opt);
    if (g.ellipses.size() >= 3) {
        ellipseGeometry(g, Li, opt);
        // The disk's edge is found about the outer isophotes' own centre; the map and its taper are centred on the
        // nucleus and reach as far as that edge does on the side it is shifted to (the nucleus' shift in the same
        // elliptical radius), so that no side of a lopsided disk is cut.
        e = {g.cx, g.cy, g.pa_deg, std::max(0.05, g.axis_ratio)};
        g.outer_radius_px = outerRadius({g.isophote_cx, g.isophote_cy, g.pa_deg, std::max(0.05, g.axis_ratio)}) + e.radius(g.isophote_cx, g.isophote_cy);
    } else {
        g.notes.push_back("only " + std::to_string(g.ellipses.size()) +
                          " isophote ellipses could be fitted: the geometry comes from the moments");
        g.cx = e.cx, g.cy = e.cy, g.pa_deg = e.pa_deg, g.axis_ratio = e.q;
        g.geometry_cue = "moments";
    }
    if (g.companions > 0)
        g.notes.push_back(std::to_string(g.companions) + (g.companions == 1 ? " other galaxy or extended source" : " other galaxies or extended sources") +
                          " found next to the galaxy and masked");
    g.map_radius_px = std::max(4.0, g.outer_radius_px * opt.margin);
    stopAtPictureBorder(g, e, exterior, opt.margin);
    return e;
}

} // namespace

GalaxySegment segmentGalaxy(const Band& band, const Moments& m, const SegmentOptions& opt)
{
    GalaxySegment g;
    const Ellipse e = segmentMeasure(band, m, opt, g);
    segmentWeight(g, e);
    return g;
}

} // namespace galaxy
