// Small image filters: see filters.h.
//
// Written here, not taken from OpenImageIO's ImageBufAlgo::convolve and median_filter: those have no blank pixel (a
// NaN enters every window it touches), and here a masked star or the picture's border must simply be left out of
// the window. OpenImageIO is also a module opened on first use (oiio_module.h), which the pre-processing does not
// need to load.
#include "galaxy/image/filters.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace galaxy {

namespace {

// One pass of gaussianBlur along x (dx = 1) or y: the taps' weighted sum and the weights of the finite taps.
void gaussianPass(const std::vector<double>& val, const std::vector<double>& wgt, int w, int h, bool alongX,
                  const std::vector<double>& k, std::vector<double>& outVal, std::vector<double>& outWgt)
{
    const int r = int(k.size()) - 1, len = alongX ? w : h;
    tbb::parallel_for(tbb::blocked_range<int>(0, alongX ? h : w), [&](const tbb::blocked_range<int>& lines) {
        for (int a = lines.begin(); a < lines.end(); ++a)
            for (int b = 0; b < len; ++b) {
                double s = 0.0, c = 0.0;
                for (int t = std::max(0, b - r); t <= std::min(len - 1, b + r); ++t) {
                    const size_t q = alongX ? size_t(a) * w + t : size_t(t) * w + a;
                    const double kt = k[size_t(std::abs(t - b))];
                    s += kt * val[q];
                    c += kt * wgt[q];
                }
                const size_t o = alongX ? size_t(a) * w + b : size_t(b) * w + a;
                outVal[o] = s;
                outWgt[o] = c;
            }
    });
}

} // namespace

Image<float> channelOf(const Image<float>& img, int c)
{
    Image<float> out(img.width, img.height);
    for (size_t q = 0; q < out.size(); ++q) out[q] = img.data[q * img.channels + c];
    return out;
}

Image<float> gaussianBlur(const Image<float>& img, double sigma)
{
    if (!(sigma > 0.0)) return img;
    const int w = img.width, h = img.height, r = int(std::ceil(3.0 * sigma));
    std::vector<double> k(size_t(r) + 1);
    for (int t = 0; t <= r; ++t) k[size_t(t)] = std::exp(-0.5 * t * t / (sigma * sigma));
    std::vector<double> val(img.size()), wgt(img.size()), v1(img.size()), w1(img.size());
    for (size_t q = 0; q < img.size(); ++q) {
        const bool ok = !std::isnan(img[q]);
        val[q] = ok ? img[q] : 0.0;
        wgt[q] = ok ? 1.0 : 0.0;
    }
    gaussianPass(val, wgt, w, h, true, k, v1, w1);
    gaussianPass(v1, w1, w, h, false, k, val, wgt);
    Image<float> out(w, h);
    for (size_t q = 0; q < out.size(); ++q)
        out[q] = wgt[q] > 1e-12 ? float(val[q] / wgt[q]) : std::numeric_limits<float>::quiet_NaN();
    return out;
}

Image<float> boxBlur(const Image<float>& img, int r)
{
    const int w = img.width, h = img.height;
    std::vector<double> sum(img.size(), 0.0), cnt(img.size(), 0.0);
    std::vector<double> rs(img.size(), 0.0), rc(img.size(), 0.0);
    tbb::parallel_for(tbb::blocked_range<int>(0, h), [&](const tbb::blocked_range<int>& rows) {
        for (int y = rows.begin(); y < rows.end(); ++y)
            for (int x = 0; x < w; ++x) {
                double s = 0.0, c = 0.0;
                for (int xx = std::max(0, x - r); xx <= std::min(w - 1, x + r); ++xx) {
                    const float v = img[size_t(y) * w + xx];
                    if (!std::isnan(v)) s += v, c += 1.0;
                }
                rs[size_t(y) * w + x] = s;
                rc[size_t(y) * w + x] = c;
            }
    });
    Image<float> out(w, h);
    tbb::parallel_for(tbb::blocked_range<int>(0, h), [&](const tbb::blocked_range<int>& rows) {
        for (int y = rows.begin(); y < rows.end(); ++y)
            for (int x = 0; x < w; ++x) {
                double s = 0.0, c = 0.0;
                for (int yy = std::max(0, y - r); yy <= std::min(h - 1, y + r); ++yy) {
                    s += rs[size_t(yy) * w + x];
                    c += rc[size_t(yy) * w + x];
                }
                out[size_t(y) * w + x] = c > 0.0 ? float(s / c) : std::numeric_limits<float>::quiet_NaN();
            }
    });
    return out;
}

Image<float> medianFilter(const Image<float>& img, int r)
{
    // Each row slides a sorted window: one column leaves and one enters per pixel (binary search and a short
    // move of at most (2r + 1)^2 floats), instead of selecting the median afresh from the whole window (the
    // star finder's 15 x 15 window on a 512^2 photograph: a third of `galaxyvdb geometry`'s time). The same
    // median: the middle value, or the mean of the two middle ones.
    const int w = img.width, h = img.height;
    Image<float> out(w, h, 1, std::numeric_limits<float>::quiet_NaN());
    tbb::parallel_for(tbb::blocked_range<int>(0, h), [&](const tbb::blocked_range<int>& rows) {
        std::vector<float> win;
        win.reserve(size_t(2 * r + 1) * (2 * r + 1));
        const auto column = [&](int y, int xx, bool add) {
            for (int yy = std::max(0, y - r); yy <= std::min(h - 1, y + r); ++yy) {
                const float v = img[size_t(yy) * w + xx];
                if (std::isnan(v)) continue;
                const auto at = std::lower_bound(win.begin(), win.end(), v);
                if (add) win.insert(at, v);
                else win.erase(at);
            }
        };
        for (int y = rows.begin(); y < rows.end(); ++y) {
            win.clear();
            for (int xx = 0; xx <= std::min(w - 1, r); ++xx) column(y, xx, true);
            for (int x = 0; x < w; ++x) {
                if (x > 0 && x - r - 1 >= 0) column(y, x - r - 1, false);
                if (x > 0 && x + r < w) column(y, x + r, true);
                const size_t n = win.size(), k = n / 2;
                if (n) out[size_t(y) * w + x] = n % 2 ? win[k] : float(0.5 * (double(win[k - 1]) + double(win[k])));
            }
        }
    });
    return out;
}

std::vector<std::vector<size_t>> connectedParts(const Mask& in)
{
    const int w = in.width, h = in.height;
    Mask seen(w, h);
    std::vector<std::vector<size_t>> parts;
    std::vector<size_t> stack;
    for (size_t i = 0; i < in.size(); ++i) {
        if (!in[i] || seen[i]) continue;
        std::vector<size_t> part;
        stack.assign(1, i);
        seen[i] = 1;
        while (!stack.empty()) {
            const size_t j = stack.back();
            stack.pop_back();
            part.push_back(j);
            const int x = int(j % w), y = int(j / w);
            const size_t nb[4] = {x > 0 ? j - 1 : j, x + 1 < w ? j + 1 : j, y > 0 ? j - w : j, y + 1 < h ? j + w : j};
            for (size_t k : nb)
                if (in[k] && !seen[k]) seen[k] = 1, stack.push_back(k);
        }
        std::sort(part.begin(), part.end());
        parts.push_back(std::move(part));
    }
    return parts;
}

namespace {

// Gauss-Seidel with over-relaxation of Laplace's equation over `part` (channel c), its surroundings fixed, until
// no pixel moves by tol (at most 2000 sweeps).
void relaxLaplace(Image<float>& band, const std::vector<size_t>& part, int c, double tol)
{
    constexpr double kOmega = 1.85;
    constexpr int kMaxSweeps = 2000;
    const int w = band.width, h = band.height, nc = band.channels;
    for (int sweep = 0; sweep < kMaxSweeps; ++sweep) {
        double change = 0.0;
        for (size_t i : part) {
            const int x = int(i % w), y = int(i / w);
            double s = 0.0;
            int n = 0;
            if (x > 0) s += band.data[(i - 1) * nc + c], ++n;
            if (x + 1 < w) s += band.data[(i + 1) * nc + c], ++n;
            if (y > 0) s += band.data[(i - w) * nc + c], ++n;
            if (y + 1 < h) s += band.data[(i + w) * nc + c], ++n;
            float& v = band.data[i * nc + c];
            const double d = kOmega * (s / n - v);
            v = float(v + d);
            change = std::max(change, std::abs(d));
        }
        if (change < tol) break;
    }
}

} // namespace

void inpaintHarmonic(Image<float>& band, const std::vector<size_t>& holes)
{
    if (holes.empty()) return;
    const int w = band.width, h = band.height, nc = band.channels;
    const int dx8[8] = {-1, 1, 0, 0, -1, 1, -1, 1}, dy8[8] = {0, 0, -1, 1, -1, -1, 1, 1};

    // First guess: peel the holes from their rims inward, each pixel the mean of its known 8-neighbours
    Mask known(w, h, 1, 1);
    for (size_t i : holes) known[i] = 0;
    std::vector<size_t> todo = holes, next, ready;
    std::vector<double> sum(nc);
    while (!todo.empty()) {
        next.clear();
        ready.clear();
        for (size_t i : todo) {
            const int x = int(i % w), y = int(i / w);
            int n = 0;
            std::fill(sum.begin(), sum.end(), 0.0);
            for (int k = 0; k < 8; ++k) {
                const int xx = x + dx8[k], yy = y + dy8[k];
                if (xx < 0 || yy < 0 || xx >= w || yy >= h || !known[size_t(yy) * w + xx]) continue;
                for (int c = 0; c < nc; ++c) sum[c] += band.at(xx, yy, c);
                ++n;
            }
            if (n == 0) {
                next.push_back(i);
                continue;
            }
            for (int c = 0; c < nc; ++c) band.data[i * nc + c] = float(sum[c] / n);
            ready.push_back(i);
        }
        if (ready.empty()) { // no known pixel anywhere: nothing to interpolate from
            for (size_t i : next)
                for (int c = 0; c < nc; ++c) band.data[i * nc + c] = 0.0f;
            break;
        }
        for (size_t i : ready) known[i] = 1; // a ring at a time, so the guess does not depend on order
        todo.swap(next);
    }

    // Laplace's equation on the holes, boundary values fixed: Gauss-Seidel with over-relaxation, each connected
    // hole (4-neighbours, the stencil's) on its own, so that a star of a few pixels stops after a few sweeps while
    // a large mask takes its hundreds (all holes swept together until the largest converged took 57% of
    // `geometry`'s time on IC 342's 4200 stars). The holes share no pixel, so they are relaxed in parallel.
    Mask isHole(w, h);
    for (size_t i : holes) isHole[i] = 1;
    const std::vector<std::vector<size_t>> parts = connectedParts(isHole);
    for (int c = 0; c < nc; ++c) {
        double scale = 0.0;
        for (size_t i : holes) scale = std::max(scale, std::abs(double(band.data[i * nc + c])));
        const double tol = 1e-7 * std::max(scale, 1e-30);
        tbb::parallel_for(tbb::blocked_range<size_t>(0, parts.size()), [&](const tbb::blocked_range<size_t>& r) {
            for (size_t p = r.begin(); p < r.end(); ++p) relaxLaplace(band, parts[p], c, tol);
        });
    }
}

} // namespace galaxy
