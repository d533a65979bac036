#pragma once
// A synthetic galaxy photographed for recon, and a perspective view to compare a reconstruction with its truth,
// shared by the recon tests (recon_tests.cpp, structure_tests.cpp, observed_view_tests.cpp).
#include "galaxy/image/image_io.h"
#include "galaxy/recon/recon.h"
#include "galaxy/render/raymarch.h"

#include <string>

namespace galaxy::test {

/// A perspective view from `pos` toward `at` (z up), the same for any volume: the pose does not depend on its bounds.
inline ImageRGB perspectiveView(const GalaxyVolume& v, const glm::dvec3& pos, const glm::dvec3& at, int w, int h, double fov)
{
    CameraSpec c;
    c.type = CameraType::Perspective;
    c.width = w;
    c.height = h;
    c.fov_deg = fov;
    c.explicit_pose = true;
    c.position = pos;
    c.look_at = at;
    c.up_hint = glm::dvec3(0, 0, 1);
    return RayMarcher(v).render(Camera(c, activeWorldBounds(v)));
}

/// `truth` photographed by a 256^2 ortho camera at inclination `incl_deg`, rolled by `roll_deg`, written to `path`
/// (linear EXR), and recon's options for that picture: draft, a small P table, lengths in real kpc (a pixel scale of 1
/// arcsec and the distance that makes a pixel the camera's), and no star removal or companion masking (bright knots
/// would be taken for stars and a clump of them for a companion, leaving holes: the pre-processing's business).
inline ReconOptions photographed(const GalaxyVolume& truth, double incl_deg, double roll_deg, const std::string& path)
{
    CameraSpec cam;
    cam.width = cam.height = 256;
    cam.inclination_deg = incl_deg;
    cam.roll_deg = roll_deg;
    const Camera camera(cam, activeWorldBounds(truth));
    writeExr(path, RayMarcher(truth).render(camera), false);
    ReconOptions o;
    o.visible = path;
    o.quality = Quality::Draft;
    o.table = {.entries = 41, .photons = 20000};
    o.pixel_scale_arcsec = 1.0;
    o.distance_mpc = camera.orthoWidth() / cam.width * 206264.806247 / 1e3;
    o.preprocess.remove_stars = false;
    o.preprocess.segment_galaxy = false;
    return o;
}

} // namespace galaxy::test
