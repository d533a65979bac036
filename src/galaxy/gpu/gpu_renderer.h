#pragma once
// The GLSL ray-marcher (shaders/march.glsl over shaders/model.glsl.h): the same model, steps and
// cameras as the CPU reference (render/raymarch.h), from the sparse NanoVDB trees in a storage buffer.
// Needs a current OpenGL 4.3+ context (HeadlessGl, or the viewer's window).
//
//   galaxy::HeadlessGl gl;
//   galaxy::GpuRenderer gpu(volume, {.step = 1.0});
//   galaxy::ImageRGB img = gpu.render(camera);
#include "galaxy/image/image_io.h"
#include "galaxy/render/camera.h"
#include "galaxy/render/raymarch.h"
#include "galaxy/vdb/volume.h"

#include <memory>
#include <vector>

namespace galaxy {

class GpuRenderer {
public:
    /// Compiles the shaders and uploads the grids. Throws GpuError when the grids exceed the
    /// device's storage-buffer limit (a clear error, never a crash), InputError for bad settings.
    /// `maxStorageBytes` > 0 lowers the limit below the device's (tests, budgets).
    GpuRenderer(const GalaxyVolume& vol, const MarchSettings& settings, std::size_t maxStorageBytes = 0);
    ~GpuRenderer();
    GpuRenderer(const GpuRenderer&) = delete;
    GpuRenderer& operator=(const GpuRenderer&) = delete;

    /// Renders the camera's full frame into a float target and reads it back (row 0 at the top).
    ImageRGB render(const Camera& cam);

    /// Draws into the currently bound framebuffer, whose viewport is (w, h) pixels; each target pixel
    /// covers `scale` image pixels (scale > 1: a coarse preview). Used by the viewer.
    void draw(const Camera& cam, int w, int h, float scale);

    /// Benchmarking: draws the camera's full frame `n` times into an offscreen float target, each
    /// followed by glFinish, and returns the wall time of each frame in milliseconds (draw + finish;
    /// no read-back). Call once beforehand to exclude the driver's first-draw compilation.
    std::vector<double> timeFrames(const Camera& cam, int n);

    void setStep(double step);
    double step() const;
    std::size_t gpuBytes() const;

    struct FrameBlock; ///< march.glsl's per-frame uniform block: the camera (shaders/camera.glsl.h) and the march

private:
    struct Impl;
    std::unique_ptr<Impl> mImpl;
    FrameBlock frameBlock(const Camera& cam, float scale) const;
};

} // namespace galaxy
