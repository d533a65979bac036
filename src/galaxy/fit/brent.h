#pragma once
// One-dimensional minimisation: bracketing (Numerical Recipes 10.1, mnbrak) and Brent's method
// (NR 10.2/10.3: golden-section steps, accelerated by parabolic interpolation when it behaves).
// These are the line searches of fit/powell.h.
//
//   galaxy::BrentSettings s;                  // s.rel_tol = 1e-6 for a looser search
//   galaxy::LineMinimum m = galaxy::lineMinimize([](double x) { return std::cos(x); }, 3.0, 0.5, s);
//   // m.x ~ pi, m.evaluations = calls made to the function
//
// The function must return finite values: a NaN or an infinity throws InputError (an objective that
// wants to forbid a region should add a finite penalty, fit/penalty.h).
#include <functional>
#include <optional>

namespace galaxy {

using Function1D = std::function<double(double)>;

struct BrentSettings {
    double rel_tol = 3.0e-8;   ///< stop when the bracket is within rel_tol * |x| + abs_tol of x (NR: TOL)
    double abs_tol = 1.0e-12;  ///< absolute floor of that tolerance, for minima at x = 0 (NR: ZEPS)
    int max_iterations = 100;  ///< Brent iterations (NR: ITMAX)
    double grow_limit = 100.0; ///< largest parabolic extrapolation in bracketing, in steps (NR: GLIMIT)
    int max_bracket_evaluations = 60; ///< bracketing gives up after this many calls (unbounded below?)
};

/// Three abscissae a < b < c or a > b > c with f(b) <= f(a) and f(b) <= f(c), unless !found.
struct Bracket {
    double a = 0, b = 0, c = 0;
    double fa = 0, fb = 0, fc = 0;
    int evaluations = 0; ///< calls made while bracketing
    bool found = false;  ///< false: max_bracket_evaluations reached while f kept decreasing; b is the best
};

struct LineMinimum {
    double x = 0, f = 0;
    int evaluations = 0;  ///< calls to the function, bracketing included
    int iterations = 0;   ///< Brent iterations
    bool converged = false; ///< false: bracketing failed or max_iterations reached; x is the best seen
};

/// mnbrak: searches downhill from a (initial step b - a, growing by the golden ratio and by
/// parabolic extrapolation) for a bracket of a minimum. fa, when given, is f(a) and saves a call.
/// Throws InputError if a == b or either is not finite.
Bracket bracketMinimum(const Function1D& f, double a, double b, const BrentSettings& s = {},
                       std::optional<double> fa = std::nullopt);

/// Brent's method inside a found bracket. Throws InputError if !br.found.
LineMinimum brentMinimize(const Function1D& f, const Bracket& br, const BrentSettings& s = {});

/// Bracket from x0 with trial step `step`, then Brent. f0, when given, is f(x0).
LineMinimum lineMinimize(const Function1D& f, double x0, double step, const BrentSettings& s = {},
                         std::optional<double> f0 = std::nullopt);

} // namespace galaxy
