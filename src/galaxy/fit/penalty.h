#pragma once
// Smooth (C^1) quadratic penalties that keep the fit in physically reasonable ranges, as the paper's
// error functional does (§6): negative dust densities, scattering depths beyond the P table's
// tau_max (10 in the paper) and star colours outside the RGB range [0, 1] are penalised, not
// forbidden, so the objective stays finite and continuous for Powell's line searches.
//
//   double f = ssd + galaxy::lowerPenalty(D, 0.0, w) + galaxy::upperPenalty(tau, tau_max, w)
//                  + galaxy::boundPenalty(rgb[c], 0.0, 1.0, w);
//
// For f = (x - a)^2 + w * min(x, 0)^2 with a < 0 the minimum is at x = a / (1 + w): the result
// sits outside the bound by |a| / (1 + w), so the weight sets how closely a bound is kept.
#include "galaxy/core/error.h"

#include <string>

namespace galaxy {

/// weight * (lo - x)^2 below lo, 0 above. Throws InputError for a negative weight.
inline double lowerPenalty(double x, double lo, double weight)
{
    if (!(weight >= 0.0))
        throw InputError("penalty weight must be >= 0, got " + std::to_string(weight));
    const double d = x < lo ? lo - x : 0.0;
    return weight * d * d;
}

/// weight * (x - hi)^2 above hi, 0 below. Throws InputError for a negative weight.
inline double upperPenalty(double x, double hi, double weight)
{
    if (!(weight >= 0.0))
        throw InputError("penalty weight must be >= 0, got " + std::to_string(weight));
    const double d = x > hi ? x - hi : 0.0;
    return weight * d * d;
}

/// Both sides of [lo, hi]. Throws InputError for lo > hi or a negative weight.
inline double boundPenalty(double x, double lo, double hi, double weight)
{
    if (!(lo <= hi))
        throw InputError("penalty bounds need lo <= hi, got [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
    return lowerPenalty(x, lo, weight) + upperPenalty(x, hi, weight);
}

} // namespace galaxy
