// The presets on rendered frames (issue 22, item 1): every preset keeps the galaxy's lit part on screen in every
// frame, turns smoothly, and the orbit frames the galaxy at a sensible size. Truth: the rendered pixels of the
// synthetic galaxy through the reference ray-marcher, and the cameras' own view directions.
#include "galaxy/path/camera_path.h"
#include "galaxy/render/camera.h"
#include "galaxy/render/raymarch.h"
#include "galaxy/synth/synth.h"

#include <glm/geometric.hpp>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

using namespace galaxy;

namespace {

double luminance(const float* p) { return 0.2126 * p[0] + 0.7152 * p[1] + 0.0722 * p[2]; }

} // namespace

TEST(CameraPathPreset, EveryPresetKeepsTheLitGalaxyInFrameAndTurnsSmoothly)
{
    // 24 frames of each preset at 64 x 36 (the dome tour as 48^2 domemasters). A pixel is lit above 1% of the orbit's
    // 99.5% luminance; every frame of every preset has at least 0.5% of its pixels lit (the approach's first frame,
    // 12 radii out, about 1%); the flythrough, which used to spend a third of its frames looking into the void under
    // the disk, at least 5%; the view direction turns at most 25 degrees between frames (an orbit's is 15); and the
    // orbit's lit width is 45-90% of the frame (it was 37%).
    SynthOptions so;
    so.resolution = 64;
    const GalaxyVolume vol = synthesizeGalaxy(so, {.entries = 41, .photons = 20000}).volume;
    const Bounds b = activeWorldBounds(vol);
    const RayMarcher marcher(vol, MarchSettings{});
    const int frames = 24;
    double ref = -1.0;
    for (const std::string name : {"orbit", "approach", "flythrough", "dome-tour"}) {
        const CameraPath path = makePresetPath(name, b);
        CameraSpec base;
        base.type = name == "dome-tour" ? CameraType::Fisheye : CameraType::Perspective;
        base.width = name == "dome-tour" ? 48 : 64;
        base.height = name == "dome-tour" ? 48 : 36;
        std::vector<std::vector<double>> lum;
        std::vector<glm::dvec3> view;
        for (int k = 0; k < frames; ++k) {
            const double t = path.duration() * k / (path.loop ? frames : frames - 1);
            const CameraSpec spec = cameraSpecAt(path, t, base);
            const ImageRGB img = marcher.render(Camera(spec, b));
            std::vector<double> l(size_t(img.width) * img.height);
            for (int y = 0; y < img.height; ++y)
                for (int x = 0; x < img.width; ++x) l[size_t(y) * img.width + x] = luminance(img.pixel(x, y));
            lum.push_back(l);
            view.push_back(glm::normalize(spec.look_at - spec.position));
        }
        if (ref < 0.0) { // the orbit's: the scale of "lit"
            std::vector<double> all;
            for (const auto& l : lum) all.insert(all.end(), l.begin(), l.end());
            std::sort(all.begin(), all.end());
            ref = all[size_t(0.995 * double(all.size() - 1))];
            ASSERT_GT(ref, 0.0);
        }
        double minLit = 1.0, maxTurn = 0.0, minWidth = 1.0, maxWidth = 0.0;
        for (int k = 0; k < frames; ++k) {
            size_t lit = 0;
            int x0 = base.width, x1 = -1;
            for (int y = 0; y < base.height; ++y)
                for (int x = 0; x < base.width; ++x)
                    if (lum[size_t(k)][size_t(y) * base.width + x] > 0.01 * ref) ++lit, x0 = std::min(x0, x), x1 = std::max(x1, x);
            minLit = std::min(minLit, double(lit) / lum[size_t(k)].size());
            const double w = x1 >= x0 ? double(x1 - x0 + 1) / base.width : 0.0;
            minWidth = std::min(minWidth, w), maxWidth = std::max(maxWidth, w);
            if (k > 0) maxTurn = std::max(maxTurn, std::acos(std::clamp(glm::dot(view[size_t(k)], view[size_t(k) - 1]), -1.0, 1.0)) * 180.0 / M_PI);
        }
        std::printf("%-10s lit fraction min %.3f, lit width %.2f-%.2f, largest turn between frames %.1f deg\n", name.c_str(), minLit,
                    minWidth, maxWidth, maxTurn);
        EXPECT_GE(minLit, name == "flythrough" ? 0.05 : 0.005) << name;
        EXPECT_LE(maxTurn, 25.0) << name;
        if (name == "orbit") {
            EXPECT_GE(minWidth, 0.45);
            EXPECT_LE(maxWidth, 0.9);
        }
    }
}
