#pragma once
// Frame bookkeeping of a fly-by (`galaxyvdb flyby`): when each frame is, what it is called, and
// whether a frame already on disk is complete, so that an interrupted or split sequence can resume.
//
// Frames are numbered from 1 and written as DIR/frame_00001.exr, ... Every write is temp + rename
// (galaxy/core/atomic_file.h), so a frame under its final name was complete when it was renamed; a
// frame is still re-rendered unless it reads back completely at the expected size and carries the
// same `galaxyvdb:flyby` signature (camera, march settings, source), so changed settings never
// mix frames. Temporaries left by a killed run (".frame_00003.tmp<pid>.exr") are removed for the
// frames of the range being rendered only (another machine may be writing the others).
//
//   for (int k = first; k <= last; ++k) {
//       const double t = galaxy::flybyFrameTime(path, k, frames, fps);
//       const std::string f = dir + "/" + galaxy::flybyFrameName(k);
//       if (galaxy::flybyFrameComplete(f, w, h, signature)) continue;
//       ...renderer.render(cam), writeExr(f, img, half, {{"flyby", signature}, ...});
//   }
//
// The frames come from a FrameRenderer: the CPU reference (CpuFrameRenderer, here) or the GLSL
// ray-marcher (GpuFrameRenderer, galaxy/gpu/gpu_frame_renderer.h); the tool picks one.
#include "galaxy/image/image_io.h"
#include "galaxy/path/camera_path.h"
#include "galaxy/render/camera.h"
#include "galaxy/render/raymarch.h"
#include "galaxy/vdb/volume.h"

#include <string>

namespace galaxy {

/// The one default frame rate of the tools: a fly-by's frames on the path's clock (flyby, view --path)
/// and a movie of frames that carry no rate of their own (grade).
inline constexpr double kDefaultFps = 24.0;

/// The subject elevation (aimSubject) of a fly-by given none: a preset on a domemaster is aimed at the
/// dome's sweet spot (kDomeSubjectElevationDeg above the front horizon); a perspective frame keeps its
/// subject centred and a path file is rendered as written (0).
double defaultSubjectElevation(bool preset, bool domemaster);

/// Time (seconds on the path's clock) of frame k (1-based) of `frames`. fps > 0: start + (k-1)/fps.
/// Otherwise the frames spread evenly over the path: start + (k-1)/(frames-1) x duration, or for a
/// loop (k-1)/frames x duration, so that the sequence repeats seamlessly; one frame: the start.
double flybyFrameTime(const CameraPath& path, int k, int frames, double fps);

/// The number of frames that covers the path at `fps` (a loop: without the repeated end).
int flybyFrameCount(const CameraPath& path, double fps);

/// "frame_00001.exr" for k = 1.
std::string flybyFrameName(int k);

/// True when `file` exists, reads completely as an RGB EXR of width x height, and its
/// galaxyvdb:flyby attribute equals `signature`. Never throws for a bad file (it is just incomplete).
bool flybyFrameComplete(const std::string& file, int width, int height, const std::string& signature);
/// A readable EXR of width x height whatever its signature (every pixel read): what a batch's resume counts as done.
bool flybyFrameReadable(const std::string& file, int width, int height);

/// The source of a frame as its signature names it: the volume's file name and size, not its path, so that
/// machines sharing a sequence may mount it elsewhere ("g.vdb (752375 bytes)").
std::string flybySourceName(const std::string& volumeFile);

/// Removes the AtomicFile temporaries of frames first..last in `dir`; returns how many.
int removeStaleFrameTemps(const std::string& dir, int first, int last);

/// Renders a fly-by's frames, one camera at a time.
class FrameRenderer {
public:
    virtual ~FrameRenderer() = default;
    virtual ImageRGB render(const Camera& cam) = 0;
    /// One word for the frame signature: "cpu" or "glsl" (frames of different renderers never mix).
    virtual std::string name() const = 0;
    /// The frames' galaxyvdb:renderer attribute, e.g. "galaxyvdb CPU reference ray-marcher".
    virtual std::string description() const = 0;
};

/// The reference CPU ray-marcher (galaxy/render/raymarch.h). Throws for bad march settings.
class CpuFrameRenderer final : public FrameRenderer {
public:
    CpuFrameRenderer(const GalaxyVolume& vol, const MarchSettings& march) : mMarcher(vol, march) {}
    ImageRGB render(const Camera& cam) override { return mMarcher.render(cam); }
    std::string name() const override { return "cpu"; }
    std::string description() const override { return "galaxyvdb CPU reference ray-marcher"; }

private:
    RayMarcher mMarcher;
};

/// What makes a frame on disk the frame to render (its galaxyvdb:flyby attribute): everything that
/// changes its pixels, and nothing that does not (the output folder, the range, threads).
struct FrameSignature {
    int frame = 1, frames = 1;
    double time_s = 0.0;
    std::string camera;   ///< Camera::describe()
    MarchSettings march;
    bool half = false;
    std::string source;   ///< the volume's file name and size
    std::string renderer; ///< FrameRenderer::name()
};
/// "frame 3/240 t 0.0833333; <camera>; step 1 t_min 0.0001 skip 1 half 0; <source>; renderer cpu".
std::string flybySignature(const FrameSignature& s);

} // namespace galaxy
