#include "galaxy/model/extinction.h"

#include "galaxy/core/error.h"

#include <cmath>
#include <sstream>

namespace galaxy {

double ccm89Ratio(double lambda_um, double r_v)
{
    if (!(r_v > 0.0) || !std::isfinite(r_v)) {
        throw InputError("R_V must be positive, got " + std::to_string(r_v));
    }
    if (!(lambda_um > 0.0) || !std::isfinite(lambda_um)) {
        throw InputError("wavelength must be positive, got " + std::to_string(lambda_um) + " um");
    }
    const double x = 1.0 / lambda_um;
    double a = 0.0, b = 0.0;
    if (x >= 0.3 && x < 1.1) {
        // Infrared, CCM89 eq. 2
        a = 0.574 * std::pow(x, 1.61);
        b = -0.527 * std::pow(x, 1.61);
    } else if (x >= 1.1 && x <= 3.3) {
        // Optical / near-infrared, CCM89 eq. 3 (y = x - 1.82)
        const double y = x - 1.82;
        a = 1.0 + y * (0.17699 + y * (-0.50447 + y * (-0.02427 + y * (0.72085 +
                y * (0.01979 + y * (-0.77530 + y * 0.32999))))));
        b = y * (1.41338 + y * (2.28305 + y * (1.07233 + y * (-5.38434 +
                y * (-0.62251 + y * (5.30260 + y * -2.09002))))));
    } else {
        std::ostringstream os;
        os << "wavelength " << lambda_um << " um is outside the CCM89 IR/optical range "
           << "0.303-3.33 um that galaxyvdb implements";
        throw InputError(os.str());
    }
    return a + b / r_v;
}

glm::vec3 extinctionRatios(const glm::vec3& wavelengths_um, double r_v)
{
    return glm::vec3(float(ccm89Ratio(wavelengths_um.x, r_v)), float(ccm89Ratio(wavelengths_um.y, r_v)),
                     float(ccm89Ratio(wavelengths_um.z, r_v)));
}

} // namespace galaxy
