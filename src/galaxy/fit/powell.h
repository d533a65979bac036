#pragma once
// Powell's direction-set method (Numerical Recipes 10.7): minimises f over R^n with no derivatives,
// by line searches (fit/brent.h) along a set of directions that Powell's update steers towards
// conjugate directions, discarding the direction of largest decrease (NR's heuristic against
// linear dependence). This is the optimiser the paper uses (§6, [PFTV92]); fit/separable.h builds
// the footprint-aware block mode of the reconstruction on top of it.
//
//   galaxy::PowellSettings s;  s.ftol = 1e-10;
//   galaxy::FitResult r = galaxy::powellMinimize(rosenbrock, {-1.2, 1.0}, s,
//       [](const galaxy::IterationReport& it) { std::printf("%d %g\n", it.iteration, it.f); return true; });
//   // r.x ~ {1, 1}, r.evaluations, r.status == FitStatus::Converged
//
// Why our own and not a library: of Debian's packaged optimisers, NLopt (libnlopt-dev) has PRAXIS,
// Brent's Powell variant, and BOBYQA; dlib (libdlib-dev) has find_min_bobyqa; Ceres (libceres-dev)
// does least squares with Jacobians. All of them treat the parameter vector as one block: none lets
// us run the independent line searches of non-overlapping dust-map footprints in parallel, each
// evaluating only its own pixels, which is what makes the reconstruction tractable (fit/separable.h).
// PRAXIS would do for the paper-faithful dense mode, but owning the ~150 lines of Powell gives the
// dense and the separable mode the same line search, stopping rule, counters and callback.
#include "galaxy/fit/brent.h"

#include <cstdint>
#include <functional>
#include <vector>

namespace galaxy {

/// The function to minimise. It must return a finite value (penalties instead of infinities).
using Objective = std::function<double(const std::vector<double>&)>;

struct PowellSettings {
    /// Stop when an iteration decreases f by little: 2 |f0 - f1| <= ftol (|f0| + |f1|) + tiny (NR).
    double ftol = 1.0e-8;
    double tiny = 1.0e-25;
    int max_iterations = 200;          ///< outer iterations (one line search per direction each)
    std::int64_t max_evaluations = 0;  ///< 0: no limit; checked after each line search
    std::vector<double> steps;         ///< initial direction lengths per parameter; empty: all 1
    /// The line searches (trial step: the direction's length). Their tolerance is NR 2nd ed.'s
    /// linmin TOL: later iterations refine anyway, and on Rosenbrock it saves a third of the calls
    /// against Brent's default 3e-8 at the same final accuracy.
    BrentSettings line = {.rel_tol = 2.0e-4};
};

enum class FitStatus { Converged, MaxIterations, MaxEvaluations, Stopped };
const char* toString(FitStatus s);

/// What a per-iteration callback sees (valid only during the call).
struct IterationReport {
    int iteration = 0;            ///< 1 for the first completed iteration
    double f = 0;                 ///< after this iteration
    double f_previous = 0;        ///< before it
    std::int64_t evaluations = 0; ///< objective calls so far (for the separable mode: all calls)
    const std::vector<double>* x = nullptr;
};

/// Called after every iteration (convergence plots, progress); return false to stop (Stopped).
using IterationCallback = std::function<bool(const IterationReport&)>;

struct FitResult {
    std::vector<double> x;
    double f = 0;                  ///< f(x)
    double f_start = 0;            ///< f(x0)
    double f_previous = 0;         ///< f before the last iteration (the stopping test compares it to f)
    int iterations = 0;
    std::int64_t evaluations = 0;  ///< objective calls, f(x0) included
    FitStatus status = FitStatus::MaxIterations;
};

/// Minimises f from x0. Throws InputError for an empty or non-finite x0, bad settings, or a
/// non-finite objective value.
FitResult powellMinimize(const Objective& f, const std::vector<double>& x0, const PowellSettings& s = {},
                         const IterationCallback& callback = {});

/// The stopping rule of powellMinimize, shared with the separable mode.
bool relativeDecreaseBelow(double f0, double f1, double ftol, double tiny);

} // namespace galaxy
