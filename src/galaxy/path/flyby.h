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
//       ...render, writeExr(f, img, half, {{"flyby", signature}, ...});
//   }
#include "galaxy/path/camera_path.h"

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

/// Removes the AtomicFile temporaries of frames first..last in `dir`; returns how many.
int removeStaleFrameTemps(const std::string& dir, int first, int last);

} // namespace galaxy
