// Small image filters: see filters.h.
//
// Written here, not taken from OpenImageIO's ImageBufAlgo::convolve and median_filter: those have no blank pixel (a
// NaN enters every window it touches), and here a masked star or the picture's border must simply be left out of
// the window. OpenImageIO is also a module opened on first use (oiio_module.h), which the pre-processing does not
// need to load.
#include "galaxy/image/filters.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <numeric>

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

// Each output's window is summed in the order one output at a time takes (left to right along its row, then its
// rows' sums top to bottom, from +0); the rows' sums are added for a whole row of outputs at once, along contiguous
// memory without a branch (vectorised), where one output at a time walked its column w doubles apart.
Image<float> boxBlur(const Image<float>& img, int r)
{
    const int w = img.width, h = img.height;
    std::vector<double> rs(img.size());                  // the rows' window sums
    std::vector<float> rc(img.size());                   // and counts (whole numbers: exact as floats, 4 bytes a pixel less)
    tbb::parallel_for(tbb::blocked_range<int>(0, h), [&](const tbb::blocked_range<int>& rows) {
        for (int y = rows.begin(); y < rows.end(); ++y)
            for (int x = 0; x < w; ++x) {
                double s = 0.0, c = 0.0;
                for (int xx = std::max(0, x - r); xx <= std::min(w - 1, x + r); ++xx)
                    if (const float v = img[size_t(y) * w + xx]; !std::isnan(v)) s += v, c += 1.0;
                rs[size_t(y) * w + x] = s, rc[size_t(y) * w + x] = float(c);
            }
    });
    Image<float> out(w, h);
    tbb::parallel_for(tbb::blocked_range<int>(0, h), [&](const tbb::blocked_range<int>& rows) {
        std::vector<double> s(static_cast<size_t>(w)), c(static_cast<size_t>(w));
        for (int y = rows.begin(); y < rows.end(); ++y) {
            std::fill(s.begin(), s.end(), 0.0);
            std::fill(c.begin(), c.end(), 0.0);
            for (int yy = std::max(0, y - r); yy <= std::min(h - 1, y + r); ++yy) {
                const double* rsy = &rs[size_t(yy) * w];
                const float* rcy = &rc[size_t(yy) * w];
                for (int x = 0; x < w; ++x) s[size_t(x)] += rsy[x], c[size_t(x)] += rcy[x];
            }
            for (int x = 0; x < w; ++x)
                out[size_t(y) * w + x] = c[size_t(x)] > 0.0 ? float(s[size_t(x)] / c[size_t(x)]) : std::numeric_limits<float>::quiet_NaN();
        }
    });
    return out;
}

namespace {

// The float's bits as an unsigned key that orders as the floats do (negative ones flipped whole, positive ones
// their sign set); -0 as +0, the same value.
std::uint32_t orderedBits(float v)
{
    if (v == 0.0f) v = 0.0f;
    std::uint32_t b;
    std::memcpy(&b, &v, sizeof b);
    return (b & 0x80000000u) ? ~b : (b | 0x80000000u);
}

constexpr std::uint32_t kNoRank = std::numeric_limits<std::uint32_t>::max();

// Every pixel's rank among the picture's distinct non-NaN values (kNoRank for NaN), and the values by rank: a
// least-significant-digit radix sort of (key, pixel), a byte of the key at a time.
struct Ranked {
    std::vector<std::uint32_t> rank;
    std::vector<float> value;
};
Ranked rankPixels(const Image<float>& img)
{
    std::vector<std::uint64_t> a, b;
    a.reserve(img.size());
    for (size_t i = 0; i < img.size(); ++i)
        if (!std::isnan(img[i])) a.push_back(std::uint64_t(orderedBits(img[i])) << 32 | i);
    b.resize(a.size());
    for (int shift = 32; shift < 64; shift += 8) {
        std::array<size_t, 257> start{};
        for (const std::uint64_t x : a) ++start[((x >> shift) & 255u) + 1];
        if (std::find(start.begin(), start.end(), a.size()) != start.end()) continue; // one digit for all: in order
        for (size_t d = 1; d < start.size(); ++d) start[d] += start[d - 1];
        for (const std::uint64_t x : a) b[start[(x >> shift) & 255u]++] = x;
        a.swap(b);
    }
    std::vector<std::uint64_t>().swap(b);
    Ranked out;
    out.rank.assign(img.size(), kNoRank);
    for (size_t k = 0; k < a.size(); ++k) {
        const size_t i = size_t(a[k] & 0xffffffffu);
        if (k == 0 || (a[k] >> 32) != (a[k - 1] >> 32)) out.value.push_back(img[i]);
        out.rank[i] = std::uint32_t(out.value.size() - 1);
    }
    return out;
}

// A window's ranks, counted per rank and per block of 64 ranks, with two cursors that find the k-th smallest
// where it was last (neighbouring windows' medians lie close): a cursor keeps its rank m and how many of the
// window's ranks lie below it, and steps a block at a time where a whole block lies on one side.
class RankHistogram {
public:
    explicit RankHistogram(size_t ranks) : count_(ranks, 0), block_((ranks >> kShift) + 1, 0) {}
    void add(std::uint32_t q) { update(q, +1); }
    void remove(std::uint32_t q) { update(q, -1); }
    size_t size() const { return n_; }
    /// The rank of the k-th smallest (k < size()), by cursor c (0 or 1).
    std::uint32_t select(int c, size_t k)
    {
        Cursor& u = cursor_[size_t(c)];
        while (u.below > k) {
            if ((u.m & kMask) == 0 && u.below - block_[(u.m >> kShift) - 1] > k) u.below -= block_[(u.m >> kShift) - 1], u.m -= kBlock;
            else --u.m, u.below -= count_[u.m];
        }
        for (;;) {
            if ((u.m & kMask) == 0 && u.below + block_[u.m >> kShift] <= k) u.below += block_[u.m >> kShift], u.m += kBlock;
            else if (u.below + count_[u.m] <= k) u.below += count_[u.m], ++u.m;
            else return u.m;
        }
    }

private:
    static constexpr unsigned kShift = 6;
    static constexpr std::uint32_t kBlock = 1u << kShift, kMask = kBlock - 1;
    struct Cursor {
        std::uint32_t m = 0; // a rank
        size_t below = 0;    // the window's ranks below m
    };
    void update(std::uint32_t q, int d)
    {
        count_[q] += std::uint32_t(d);
        block_[q >> kShift] += std::uint32_t(d);
        n_ += size_t(std::ptrdiff_t(d));
        for (Cursor& u : cursor_)
            if (q < u.m) u.below += size_t(std::ptrdiff_t(d));
    }
    std::vector<std::uint32_t> count_, block_;
    std::array<Cursor, 2> cursor_{};
    size_t n_ = 0;
};

} // namespace

std::vector<double> windowMedians(const Image<float>& img, int r, const std::vector<int>& xs, const std::vector<int>& ys)
{
    const int w = img.width, h = img.height;
    const Ranked ranked = rankPixels(img);
    std::vector<double> out(xs.size() * ys.size(), std::numeric_limits<double>::quiet_NaN());
    // A histogram per chunk of rows, emptied again after each row (its window removed). It holds a count per
    // distinct value, which for a large 16-bit picture is as big as the picture: a chunk takes enough rows that
    // zeroing its histogram costs less than their windows' updates, and no more threads run than keep the
    // histograms within 256 MiB.
    constexpr size_t kBudget = size_t(256) << 20;
    const size_t bytes = (ranked.value.size() + ranked.value.size() / 64 + 1) * sizeof(std::uint32_t);
    const size_t perRow = 16 * std::max<size_t>(1, xs.size()) * size_t(2 * r + 1); // the row's updates, as bytes
    const size_t grain = std::clamp<size_t>(bytes / perRow, 1, std::max<size_t>(1, ys.size()));
    const int threads = tbb::this_task_arena::max_concurrency();
    const int lanes = int(std::clamp<size_t>(kBudget / bytes, 1, size_t(std::max(1, threads))));
    const auto rows = [&](const tbb::blocked_range<size_t>& js) {
        RankHistogram hist(ranked.value.size());
        for (size_t j = js.begin(); j < js.end(); ++j) {
            const int y0 = std::max(0, ys[j] - r), y1 = std::min(h - 1, ys[j] + r);
            const auto column = [&](int x, bool add) {
                for (int y = y0; y <= y1; ++y)
                    if (const std::uint32_t q = ranked.rank[size_t(y) * w + x]; q != kNoRank) add ? hist.add(q) : hist.remove(q);
            };
            int a = 0, b = -1; // the window's columns
            for (size_t i = 0; i < xs.size(); ++i) {
                const int na = std::max(0, xs[i] - r), nb = std::min(w - 1, xs[i] + r);
                for (int x = a; x <= std::min(b, na - 1); ++x) column(x, false);
                for (int x = std::max(na, b + 1); x <= nb; ++x) column(x, true);
                a = na, b = nb;
                if (const size_t n = hist.size(); n > 0) {
                    const double hi = ranked.value[hist.select(1, n / 2)];
                    out[j * xs.size() + i] = n % 2 ? hi : 0.5 * (double(ranked.value[hist.select(0, n / 2 - 1)]) + hi);
                }
            }
            for (int x = a; x <= b; ++x) column(x, false);
        }
    };
    const auto run = [&] { tbb::parallel_for(tbb::blocked_range<size_t>(0, ys.size(), grain), rows); };
    if (lanes >= threads) {
        run();
    } else {
        tbb::task_arena arena(lanes);
        arena.execute(run);
    }
    return out;
}

Image<float> medianFilter(const Image<float>& img, int r)
{
    // Each row slides its window across the histogram of ranks (windowMedians): 2 (2r + 1) updates a pixel. A sorted
    // window (binary search and a move of up to (2r + 1)^2 floats per update) took 18% of `galaxyvdb geometry`'s
    // time on crowded 512^2 fields, selecting each median afresh a third.
    std::vector<int> xs(size_t(img.width)), ys(size_t(img.height));
    std::iota(xs.begin(), xs.end(), 0);
    std::iota(ys.begin(), ys.end(), 0);
    const std::vector<double> m = windowMedians(img, r, xs, ys);
    Image<float> out(img.width, img.height, 1, std::numeric_limits<float>::quiet_NaN());
    for (size_t i = 0; i < m.size(); ++i) out[i] = float(m[i]);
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
    // Each pixel's neighbours inside the picture, found once: the sweeps then do no division (x = i % w, y = i / w
    // cost more than the stencil; IC 342's 4200 star holes took a fifth of `galaxyvdb geometry`'s time).
    struct Cell {
        size_t i;
        bool left, right, up, down;
        int n;
    };
    std::vector<Cell> cells;
    cells.reserve(part.size());
    for (size_t i : part) {
        const int x = int(i % w), y = int(i / w);
        const bool l = x > 0, r = x + 1 < w, u = y > 0, d = y + 1 < h;
        cells.push_back({i, l, r, u, d, int(l) + int(r) + int(u) + int(d)});
    }
    float* data = band.data.data();
    const size_t row = size_t(w) * size_t(nc), px = size_t(nc);
    for (int sweep = 0; sweep < kMaxSweeps; ++sweep) {
        double change = 0.0;
        for (const Cell& cell : cells) {
            float* v = data + cell.i * px + size_t(c);
            double s = 0.0; // the same sums, in the same order, as before
            if (cell.left) s += *(v - px);
            if (cell.right) s += *(v + px);
            if (cell.up) s += *(v - row);
            if (cell.down) s += *(v + row);
            const double d = kOmega * (s / cell.n - *v);
            *v = float(*v + d);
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
