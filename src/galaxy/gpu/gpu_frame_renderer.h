#pragma once
// A fly-by's frames on the GLSL ray-marcher, headless (`galaxyvdb flyby --gpu`, `view --headless --path`):
// the EGL context and the renderer that needs it, behind path/flyby.h's FrameRenderer.
#include "galaxy/gpu/gl_context.h"
#include "galaxy/gpu/gpu_renderer.h"
#include "galaxy/path/flyby.h"

#include <cstddef>
#include <string>

namespace galaxy {

class GpuFrameRenderer final : public FrameRenderer {
public:
    /// Throws GpuError without OpenGL 4.3, or for grids over maxStorageBytes (0: the device's limit).
    GpuFrameRenderer(const GalaxyVolume& vol, const MarchSettings& march, std::size_t maxStorageBytes)
        : mRenderer(vol, march, maxStorageBytes) {}
    ImageRGB render(const Camera& cam) override { return mRenderer.render(cam); }
    std::string name() const override { return "glsl"; }
    std::string description() const override { return "galaxyvdb GLSL ray-marcher (" + mGl.description() + ")"; }
    /// The OpenGL context ("OpenGL 4.5 (Core Profile) Mesa ... llvmpipe").
    std::string gl() const { return mGl.description(); }

private:
    HeadlessGl mGl; // first: the renderer's GL objects need its context, and go before it does
    GpuRenderer mRenderer;
};

} // namespace galaxy
