// galaxy_bench: Google Benchmark timings of the reference CPU ray-marcher and the P table, on the
// synthetic galaxy at resolution 256 (256 x 256 x 64 voxels, MODEL.md §8), built once and shared.
// pipeline/bench.sh runs it (3 repetitions, medians) and turns the JSON into tables.
//
//   BM_Render/<view>/threads:N   512x512 frames, step 1 voxel, t_min 1e-4 (the CLI's defaults), on 1
//                                and 2 threads (tbb::global_control). Time = wall time per frame (ms);
//                                samples/s = RayMarcher::stats().samples delta / wall time.
//   BM_Knob/i<incl>/step:S/tmin:T/<storage>
//                                the accuracy knobs. To keep the run short the error image is 256x256
//                                ortho at inclination 60 (inclined, so rays cross more of the disk
//                                than face-on), all cores; plus edge-on (90) rows for t_min at step 1,
//                                since at 60 no ray's transmittance falls below 1e-2 on this galaxy.
//                                rel_err = relative RMS error over all pixels and channels,
//                                sqrt(sum (I - R)^2 / sum R^2), against R = the finest setting of the
//                                same view (step 0.25, t_min 1e-6, float storage), computed once.
//                                "half" renders the volume written with writeVolume(..., {.half = true})
//                                to a temporary file and read back with readVolume. early/ray = the
//                                fraction of rays stopped by t_min (MarchStats::terminated_early).
//   BM_PTable/photons:N          computePTableMonteCarlo (the experiment itself), 101 entries, albedo 0.6, tau_max 10, seed 1.
//                                rms_err = RMS difference against a reference table of 1e6 photons per
//                                entry (seed 2, an independent stream) with 26 entries, compared at
//                                the 26 shared tau values (every 4th entry of the 101). mc_sigma = RMS
//                                of the binomial standard errors of the same entries (the expected
//                                rms_err; the reference's own noise adds about sqrt(N / 1e6) of it).
#include "galaxy/core/stats.h"
#include "galaxy/image/filters.h"
#include "galaxy/image/image_io.h"
#include "galaxy/model/p_table.h"
#include "galaxy/render/camera.h"
#include "galaxy/render/raymarch.h"
#include "galaxy/synth/synth.h"
#include "galaxy/vdb/volume_io.h"

#include <benchmark/benchmark.h>
#include <tbb/blocked_range.h>
#include <tbb/global_control.h>
#include <tbb/info.h>
#include <tbb/parallel_for.h>

#include <unistd.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <map>
#include <string>
#include <vector>

namespace {

constexpr int kResolution = 256;

// ---- shared inputs, each built once on first use (outside any timed loop) ----

const galaxy::GalaxyVolume& floatVolume()
{
    static const galaxy::SynthResult g = [] {
        galaxy::SynthOptions opt;
        opt.resolution = kResolution;
        return galaxy::synthesizeGalaxy(opt);
    }();
    return g.volume;
}

const galaxy::Bounds& bounds()
{
    static const galaxy::Bounds b = galaxy::activeWorldBounds(floatVolume());
    return b;
}

const galaxy::GalaxyVolume& halfVolume()
{
    static const galaxy::GalaxyVolume v = [] {
        namespace fs = std::filesystem;
        const fs::path path =
            fs::temp_directory_path() / ("galaxy_bench_half_" + std::to_string(::getpid()) + ".vdb");
        galaxy::writeVolume(path.string(), floatVolume(), {.half = true});
        galaxy::GalaxyVolume r = galaxy::readVolume(path.string()); // reads everything (no delayed load)
        std::error_code ec;
        fs::remove(path, ec);
        return r;
    }();
    return v;
}

// ---- the knob table ----

galaxy::CameraSpec knobCameraSpec(double inclination)
{
    galaxy::CameraSpec spec;
    spec.type = galaxy::CameraType::Ortho;
    spec.width = spec.height = 256;
    spec.inclination_deg = inclination;
    return spec;
}

/// The finest setting's image for a view, rendered once per inclination (benchmarks run one at a time).
const galaxy::ImageRGB& knobReference(double inclination)
{
    static std::map<double, galaxy::ImageRGB> refs;
    auto it = refs.find(inclination);
    if (it == refs.end()) {
        const galaxy::RayMarcher rm(floatVolume(), {.step = 0.25, .t_min = 1e-6});
        it = refs.emplace(inclination, rm.render(galaxy::Camera(knobCameraSpec(inclination), bounds()))).first;
    }
    return it->second;
}

double relativeRmsError(const galaxy::ImageRGB& img, const galaxy::ImageRGB& ref)
{
    if (img.data.size() != ref.data.size()) return std::nan("");
    double num = 0.0, den = 0.0;
    for (size_t i = 0; i < ref.data.size(); ++i) {
        const double d = double(img.data[i]) - double(ref.data[i]);
        num += d * d;
        den += double(ref.data[i]) * double(ref.data[i]);
    }
    return den > 0.0 ? std::sqrt(num / den) : std::nan("");
}

// ---- the P table ----

constexpr int kTableEntries = 101, kRefEntries = 26; // (101 - 1) / (26 - 1) = 4: every 4th entry shared
constexpr std::int64_t kRefPhotons = 1000000;

galaxy::PTableOptions tableOptions(int entries, std::int64_t photons, std::uint64_t seed)
{
    galaxy::PTableOptions o;
    o.albedo = 0.6;
    o.tau_max = 10.0;
    o.entries = entries;
    o.photons = photons;
    o.seed = seed;
    return o;
}

const galaxy::PTable& referenceTable()
{
    static const galaxy::PTable t = galaxy::computePTable(tableOptions(kRefEntries, kRefPhotons, 2)).table;
    return t;
}

// ---- benchmarks ----

void BM_Render(benchmark::State& state, galaxy::CameraType type, double inclination, int threads)
{
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, size_t(threads));
    const galaxy::GalaxyVolume& vol = floatVolume();
    galaxy::CameraSpec spec;
    spec.type = type;
    spec.width = spec.height = 512;
    spec.inclination_deg = inclination;
    const galaxy::Camera cam(spec, bounds());
    const galaxy::RayMarcher rm(vol, {.step = 1.0, .t_min = 1e-4});
    const galaxy::MarchStats s0 = rm.stats();
    for (auto _ : state) {
        galaxy::ImageRGB img = rm.render(cam);
        benchmark::DoNotOptimize(img.data.data());
        benchmark::ClobberMemory();
    }
    const galaxy::MarchStats s1 = rm.stats();
    const double samples = double(s1.samples - s0.samples), rays = double(s1.rays - s0.rays);
    state.counters["samples/s"] = benchmark::Counter(samples, benchmark::Counter::kIsRate);
    state.counters["samples/ray"] = rays > 0 ? samples / rays : 0.0;
}

void BM_Knob(benchmark::State& state, double inclination, double step, double t_min, bool half)
{
    const galaxy::ImageRGB& ref = knobReference(inclination);
    const galaxy::GalaxyVolume& vol = half ? halfVolume() : floatVolume();
    const galaxy::Camera cam(knobCameraSpec(inclination), bounds()); // the float volume's bounds for both
    const galaxy::RayMarcher rm(vol, {.step = step, .t_min = t_min});
    const galaxy::MarchStats s0 = rm.stats();
    galaxy::ImageRGB img;
    for (auto _ : state) {
        img = rm.render(cam);
        benchmark::DoNotOptimize(img.data.data());
        benchmark::ClobberMemory();
    }
    const galaxy::MarchStats s1 = rm.stats();
    const double rays = double(s1.rays - s0.rays);
    state.counters["rel_err"] = relativeRmsError(img, ref);
    state.counters["early/ray"] = rays > 0 ? double(s1.terminated_early - s0.terminated_early) / rays : 0.0;
    state.counters["samples/s"] = benchmark::Counter(double(s1.samples - s0.samples), benchmark::Counter::kIsRate);
    state.counters["step"] = step;
    state.counters["t_min"] = t_min;
    state.counters["half"] = half ? 1.0 : 0.0;
    state.counters["inclination"] = inclination;
}

void BM_PTable(benchmark::State& state)
{
    const std::int64_t photons = state.range(0);
    const galaxy::PTable& ref = referenceTable();
    const galaxy::PTableOptions opt = tableOptions(kTableEntries, photons, 1);
    galaxy::PTableResult r;
    for (auto _ : state) {
        r = galaxy::computePTableMonteCarlo(opt);
        benchmark::DoNotOptimize(r.table.P.data());
        benchmark::ClobberMemory();
    }
    constexpr int stride = (kTableEntries - 1) / (kRefEntries - 1);
    double se = 0.0, sigma2 = 0.0;
    for (int k = 0; k < kRefEntries; ++k) {
        const double d = double(r.table.P[size_t(k * stride)]) - double(ref.P[size_t(k)]);
        se += d * d;
        sigma2 += r.p_sigma[size_t(k * stride)] * r.p_sigma[size_t(k * stride)];
    }
    state.counters["rms_err"] = std::sqrt(se / kRefEntries);
    state.counters["mc_sigma"] = std::sqrt(sigma2 / kRefEntries);
    state.counters["photons"] = double(photons);
    state.counters["entries"] = kTableEntries;
    state.counters["photons/s"] = benchmark::Counter(double(photons) * kTableEntries, benchmark::Counter::kIsIterationInvariantRate);
}

// The star finder's smooth light: a 15 x 15 median over a 512^2 luminance. "histogram" is galaxy::medianFilter (a
// histogram of the picture's ranks slid along each row, galaxy::windowMedians); "sorted" a sorted window per row,
// as medianFilter did before it; "select" the selection of each window's median afresh, as before that. On noise
// (every value distinct) and on an 8-bit picture's few levels (a smooth gradient and noise, quantised to 1/255).
galaxy::Image<float> medianBySelection(const galaxy::Image<float>& img, int r)
{
    const int w = img.width, h = img.height;
    galaxy::Image<float> out(w, h, 1, std::numeric_limits<float>::quiet_NaN());
    tbb::parallel_for(tbb::blocked_range<int>(0, h), [&](const tbb::blocked_range<int>& rows) {
        std::vector<float> win;
        for (int y = rows.begin(); y < rows.end(); ++y)
            for (int x = 0; x < w; ++x) {
                win.clear();
                for (int yy = std::max(0, y - r); yy <= std::min(h - 1, y + r); ++yy)
                    for (int xx = std::max(0, x - r); xx <= std::min(w - 1, x + r); ++xx)
                        if (const float v = img[size_t(yy) * w + xx]; !std::isnan(v)) win.push_back(v);
                if (!win.empty()) out[size_t(y) * w + x] = float(galaxy::medianInPlace(win));
            }
    });
    return out;
}

galaxy::Image<float> medianBySortedWindow(const galaxy::Image<float>& img, int r)
{
    const int w = img.width, h = img.height;
    galaxy::Image<float> out(w, h, 1, std::numeric_limits<float>::quiet_NaN());
    tbb::parallel_for(tbb::blocked_range<int>(0, h), [&](const tbb::blocked_range<int>& rows) {
        std::vector<float> win;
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

void BM_MedianFilter(benchmark::State& state, int method, bool eightBit)
{
    galaxy::Image<float> img(512, 512);
    std::uint32_t s = 7u;
    for (size_t i = 0; i < img.size(); ++i) {
        s = s * 1664525u + 1013904223u;
        const float u = float(s >> 8) / float(1u << 24);
        img[i] = eightBit ? std::round((0.3f * float(i % 512) / 512.0f + 0.05f * u) * 255.0f) / 255.0f : u;
    }
    for (auto _ : state) {
        galaxy::Image<float> m = method == 0 ? galaxy::medianFilter(img, 7) : method == 1 ? medianBySortedWindow(img, 7) : medianBySelection(img, 7);
        benchmark::DoNotOptimize(m.data.data());
    }
}

// The box blur as it was before its rows' sums were added a row of outputs at a time (one output at a time, its column walked w doubles apart): the same sums
// in the same order as galaxy::boxBlur, kept here to measure the two side by side.
galaxy::Image<float> boxBlurPerOutput(const galaxy::Image<float>& img, int r)
{
    const int w = img.width, h = img.height;
    std::vector<double> rs(img.size(), 0.0), rc(img.size(), 0.0);
    tbb::parallel_for(tbb::blocked_range<int>(0, h), [&](const tbb::blocked_range<int>& rows) {
        for (int y = rows.begin(); y < rows.end(); ++y)
            for (int x = 0; x < w; ++x) {
                double s = 0.0, c = 0.0;
                for (int xx = std::max(0, x - r); xx <= std::min(w - 1, x + r); ++xx)
                    if (const float v = img[size_t(y) * w + xx]; !std::isnan(v)) s += v, c += 1.0;
                rs[size_t(y) * w + x] = s, rc[size_t(y) * w + x] = c;
            }
    });
    galaxy::Image<float> out(w, h);
    tbb::parallel_for(tbb::blocked_range<int>(0, h), [&](const tbb::blocked_range<int>& rows) {
        for (int y = rows.begin(); y < rows.end(); ++y)
            for (int x = 0; x < w; ++x) {
                double s = 0.0, c = 0.0;
                for (int yy = std::max(0, y - r); yy <= std::min(h - 1, y + r); ++yy) s += rs[size_t(yy) * w + x], c += rc[size_t(yy) * w + x];
                out[size_t(y) * w + x] = c > 0.0 ? float(s / c) : std::numeric_limits<float>::quiet_NaN();
            }
    });
    return out;
}

void BM_BoxBlur(benchmark::State& state, bool perOutput, int r)
{
    galaxy::Image<float> img(512, 512);
    std::uint32_t s = 11u;
    for (size_t i = 0; i < img.size(); ++i) {
        s = s * 1664525u + 1013904223u;
        img[i] = (s >> 28) == 0 ? std::numeric_limits<float>::quiet_NaN() : float(s >> 8) / float(1u << 24); // 1/16 NaN
    }
    for (auto _ : state) {
        galaxy::Image<float> b = perOutput ? boxBlurPerOutput(img, r) : galaxy::boxBlur(img, r);
        benchmark::DoNotOptimize(b.data.data());
    }
}

// Medians of a few floats (a halo's ring sectors hold 1 to 30 pixels): 4096 different arrays a pass, so the
// branch predictor cannot learn one; the sorting network (medianOfFew) against nth_element (medianInPlace).
void BM_MedianOfFew(benchmark::State& state, bool network, int n)
{
    constexpr int kArrays = 4096;
    std::vector<float> data(size_t(kArrays) * size_t(n)), work(data.size());
    std::uint32_t s = 3u;
    for (float& v : data) {
        s = s * 1664525u + 1013904223u;
        v = float(s >> 8) / float(1u << 24);
    }
    for (auto _ : state) {
        std::copy(data.begin(), data.end(), work.begin());
        double sum = 0.0;
        for (int a = 0; a < kArrays; ++a) {
            float* f = work.data() + size_t(a) * size_t(n);
            sum += network ? galaxy::medianOfFew(f, f + n) : galaxy::medianInPlace(f, f + n);
        }
        benchmark::DoNotOptimize(sum);
    }
    state.SetItemsProcessed(state.iterations() * kArrays);
}

std::string fmt(double v)
{
    char buf[32];
    std::snprintf(buf, sizeof buf, "%g", v);
    return buf;
}

void registerAll()
{
    using galaxy::CameraType;
    struct View {
        const char* name;
        CameraType type;
        double inclination;
    };
    for (const View& v : {View{"ortho_faceon", CameraType::Ortho, 0.0}, View{"perspective_i60", CameraType::Perspective, 60.0}}) {
        for (int threads : {1, 2}) {
            const std::string name = std::string("BM_Render/") + v.name + "/threads:" + std::to_string(threads);
            benchmark::RegisterBenchmark(name.c_str(), BM_Render, v.type, v.inclination, threads)
                ->Unit(benchmark::kMillisecond)
                ->UseRealTime();
        }
    }
    const auto knob = [](double inclination, double step, double t_min, bool half) {
        const std::string name = "BM_Knob/i" + fmt(inclination) + "/step:" + fmt(step) + "/tmin:" + fmt(t_min) +
                                 (half ? "/half" : "/float");
        benchmark::RegisterBenchmark(name.c_str(), BM_Knob, inclination, step, t_min, half)
            ->Unit(benchmark::kMillisecond)
            ->UseRealTime();
    };
    for (bool half : {false, true})
        for (double step : {0.25, 0.5, 1.0, 2.0})
            for (double t_min : {1e-2, 1e-4, 1e-6}) knob(60.0, step, t_min, half);
    // Edge-on, where some rays do reach t_min (at inclination 60 none falls below 1e-2).
    for (double t_min : {1e-2, 1e-4, 1e-6}) knob(90.0, 1.0, t_min, false);
    for (bool eightBit : {false, true})
        for (int method = 0; method < 3; ++method)
            benchmark::RegisterBenchmark((std::string("BM_MedianFilter/r7/512x512/") + (eightBit ? "8bit/" : "noise/") + std::array{"histogram", "sorted", "select"}[size_t(method)]).c_str(),
                                         BM_MedianFilter, method, eightBit)
                ->Unit(benchmark::kMillisecond)
                ->UseRealTime();
    for (int r : {2, 5, 12}) // the segmentation's radius on 256^2 and 512^2 pictures (1% of the side, at least 2); wide
        for (bool perOutput : {false, true})
            benchmark::RegisterBenchmark(("BM_BoxBlur/r" + std::to_string(r) + "/512x512/" + (perOutput ? "per_output" : "rows")).c_str(), BM_BoxBlur,
                                         perOutput, r)
                ->Unit(benchmark::kMillisecond)
                ->UseRealTime();
    for (int n : {6, 12, 24})
        for (bool network : {true, false})
            benchmark::RegisterBenchmark(("BM_MedianOfFew/n" + std::to_string(n) + "/" + (network ? "network" : "nth_element")).c_str(), BM_MedianOfFew,
                                         network, n)
                ->Unit(benchmark::kMicrosecond)
                ->UseRealTime();
    benchmark::RegisterBenchmark("BM_PTable", BM_PTable)
        ->ArgName("photons")
        ->Arg(1000)
        ->Arg(10000)
        ->Arg(100000)
        ->Unit(benchmark::kMillisecond)
        ->UseRealTime();
}

} // namespace

int main(int argc, char** argv)
{
    benchmark::Initialize(&argc, argv);
    if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
    registerAll();
    const galaxy::GalaxyVolume& vol = floatVolume(); // build the shared galaxy before any timing
    const openvdb::Coord dim = vol.density->evalActiveVoxelDim();
    benchmark::AddCustomContext("galaxy", "synthesizeGalaxy resolution " + std::to_string(kResolution) + " (" +
                                              std::to_string(kResolution) + "x" + std::to_string(kResolution) + "x" +
                                              std::to_string(kResolution / 4) + " voxels)");
    benchmark::AddCustomContext("density_active_voxels", std::to_string(vol.density->activeVoxelCount()));
    benchmark::AddCustomContext("illumination_active_voxels", std::to_string(vol.illumination->activeVoxelCount()));
    benchmark::AddCustomContext("density_active_dim", std::to_string(dim.x()) + "x" + std::to_string(dim.y()) + "x" +
                                                          std::to_string(dim.z()));
    benchmark::AddCustomContext("tbb_default_concurrency", std::to_string(tbb::info::default_concurrency()));
    benchmark::RunSpecifiedBenchmarks();
    benchmark::Shutdown();
    return 0;
}
