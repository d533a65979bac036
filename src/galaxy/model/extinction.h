#pragma once
// Interstellar extinction law of Cardelli, Clayton & Mathis (1989), ApJ 345, 245 (MODEL.md §3).
#include <glm/vec3.hpp>

namespace galaxy {

/// A(lambda)/A(V) from CCM89: eq. 2 for the infrared (0.3 <= x < 1.1 um^-1) and the optical/NIR
/// polynomial eq. 3 (1.1 <= x <= 3.3 um^-1), x = 1/lambda. Throws InputError outside that range
/// (the UV branches are not needed for RGB) or for r_v <= 0.
double ccm89Ratio(double lambda_um, double r_v = 3.1);

/// r_c for three channel wavelengths.
glm::vec3 extinctionRatios(const glm::vec3& wavelengths_um, double r_v = 3.1);

} // namespace galaxy
