#pragma once
// The alignment overlay of a domemaster frame (MODEL.md §9): an RGBA picture, transparent where it
// draws nothing, to lay over the frames of a fly-by when checking them on a dome or in a viewer.
//
//   - the rim of the fisheye circle (white) and a grey veil outside it (nothing is projected there);
//   - rings every 10 degrees from the dome's axis (grey) and a cross at the axis;
//   - the audience's horizon: directions at elevation 0 above the camera's zenith (cyan; with a
//     tilted dome it is off-centre, with tilt 0 it is the rim);
//   - the front of the dome: a red disc at the view direction and a red tick at the bottom rim.
//
//   galaxy::Camera cam(spec, bounds);                    // spec.type = Fisheye, spec.dome = true
//   std::vector<float> rgba = galaxy::domeOverlay(cam);
//   galaxy::writeQuantized("overlay.png", cam.spec().width, cam.spec().height, 4, rgba, 8);
#include "galaxy/render/camera.h"

#include <vector>

namespace galaxy {

/// Straight (not premultiplied) RGBA in [0, 1], row 0 at the top. Throws InputError for a camera
/// that is not a fisheye.
std::vector<float> domeOverlay(const Camera& cam);

} // namespace galaxy
