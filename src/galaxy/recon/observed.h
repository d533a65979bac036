#pragma once
// The observed view: the reconstructed volume rendered as the telescope saw the
// galaxy, onto the input picture's own pixel grid, so that the 3D model is checked where the photograph is the
// truth (a face-on fit can be near perfect while the 3D shape is wrong).
//
// The frame. recon/shape.h puts the major axis on world +x and the de-projected minor axis on world +y, the
// centre at the origin; one face-on pixel (= one input pixel along the major axis) is `kpc_per_px` kpc. Seen at
// inclination i, the disk is tilted about its major axis: a world point (X, Y, Z) lands at u = X, v = Y cos i +
// Z sin i (in kpc) on the sky, and (u, v) is rotated by the position angle onto the picture (preprocess.h
// conventions: PA counter-clockwise from +x toward up, row 0 at the top). Each input pixel centre is one
// orthographic ray along (0, sin i, -cos i); which side of the disk is near is not known from a photograph, and
// this choice puts +z toward the observer.
//
//   galaxy::ImageRGB obs = galaxy::renderObserved(marcher, geometry, kpc_per_px, width, height, bounds);
#include "galaxy/image/image_io.h"
#include "galaxy/preprocess/preprocess.h"
#include "galaxy/render/raymarch.h"

#include <glm/vec3.hpp>

namespace galaxy {

/// The world ray (origin outside `bounds`, unit direction) through the centre of input pixel (x, y).
void observedRay(const Geometry& g, double kpc_per_px, const Bounds& bounds, double x, double y, glm::dvec3& origin,
                 glm::dvec3& dir);

/// Renders every pixel of a width x height picture (TBB-parallel). Throws InputError for a non-positive scale.
ImageRGB renderObserved(const RayMarcher& rm, const Geometry& g, double kpc_per_px, int width, int height, const Bounds& bounds);

} // namespace galaxy
