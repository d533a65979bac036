#pragma once
// How close a render is to its target: PSNR per channel, and the scores fit.json reports (PSNR and SSD, with the
// unused channels of a single-band fit left out). Recon's checks and its colour map use them.
//
//   glm::dvec3 db = galaxy::psnr(render, target);                   // dB per channel, pixels finite in both
//   galaxy::ImageScores s = galaxy::scores(render, target, /*mono=*/true); // G only: R and B NaN (PSNR), 0 (SSD)
#include "galaxy/image/image_io.h"

#include <glm/vec3.hpp>

namespace galaxy {

/// PSNR (dB) of `a` against reference `ref` per channel over pixels finite in both: 10 log10(peak^2 / MSE),
/// peak = the reference channel's maximum. Infinity for identical images, NaN for a channel with no
/// finite pixel (the unused channels of a single-band fit). Throws InputError for images of different sizes.
glm::dvec3 psnr(const ImageRGB& a, const ImageRGB& ref);

struct ImageScores {
    glm::dvec3 psnr_db{0.0}; ///< psnr(render, target)
    glm::dvec3 ssd{0.0};     ///< sum of squared differences per channel over pixels finite in both
};

/// PSNR and SSD of a render against its target; `mono` (a single-band fit) leaves R and B out of both.
ImageScores scores(const ImageRGB& render, const ImageRGB& target, bool mono);

} // namespace galaxy
