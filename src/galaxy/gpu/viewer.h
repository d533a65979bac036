#pragma once
// The interactive viewer: a GLFW window over the GLSL ray-marcher, with orbit and fly cameras,
// progressive refinement (coarse while moving, full when the camera rests), a frame-time readout in
// the title bar, screenshots to linear EXR, and the display transform through OpenColorIO's GPU path.
//
// Controls: left drag orbit (fly mode: look around); scroll zoom (fly: speed); F orbit/fly; W A S D
// move, Q E down/up (fly); [ ] halve/double the step; - = exposure down/up one stop; C cycle camera
// (perspective, fisheye, ortho); R reset; P screenshot (linear EXR); Esc quit. What each input does to
// the camera is galaxy/gpu/view_controller.h (no window needed); viewer.cpp is the GLFW loop around it.
#include "galaxy/image/image_io.h"
#include "galaxy/render/camera.h"
#include "galaxy/render/raymarch.h"
#include "galaxy/vdb/volume.h"

#include <cstddef>
#include <string>

namespace galaxy {

struct ViewerOptions {
    CameraSpec camera;         ///< the starting view (and window size)
    MarchSettings march;
    DisplayOptions display;
    std::string screenshot = "galaxyvdb_screenshot.exr"; ///< P writes here (numbered if it exists)
    int exit_after_frames = 0; ///< > 0: render that many full frames, screenshot, quit (tests)
    std::size_t max_gpu_bytes = 0; ///< > 0: refuse grids larger than this (GpuRenderer's maxStorageBytes)
};

/// Runs until the window closes. Throws GpuError with a clear message when there is no display or no
/// OpenGL 4.3+ (the tool turns it into a non-zero exit).
void runViewer(const GalaxyVolume& vol, const ViewerOptions& opt);

} // namespace galaxy
