#pragma once
// Fractal Perlin noise (paper [Per85]) shared by the synthetic galaxy and the reconstruction's shape.
//
//   double n = galaxy::fbm(glm::vec3(x, y, z) / scale + offset, 3); // about [-1, 1]
#include <glm/gtc/noise.hpp>
#include <glm/vec3.hpp>

namespace galaxy {

/// Sum of `octaves` glm::perlin octaves, each of half the amplitude and about twice the frequency of
/// the last (lacunarity 2.03, so the lattices do not line up). About [-1, 1].
inline double fbm(const glm::vec3& p, int octaves)
{
    double s = 0.0, a = 0.5;
    glm::vec3 q = p;
    for (int o = 0; o < octaves; ++o) {
        s += a * glm::perlin(q);
        q *= 2.03f;
        a *= 0.5;
    }
    return s;
}

} // namespace galaxy
