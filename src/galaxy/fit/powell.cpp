// Powell's direction-set method after Numerical Recipes (3rd ed.) 10.7 (powell + linmin).
#include "galaxy/fit/powell.h"

#include "galaxy/core/error.h"

#include <cmath>
#include <string>

namespace galaxy {

const char* toString(FitStatus s)
{
    switch (s) {
    case FitStatus::Converged: return "converged";
    case FitStatus::MaxIterations: return "max_iterations";
    case FitStatus::MaxEvaluations: return "max_evaluations";
    case FitStatus::Stopped: return "stopped";
    }
    return "unknown";
}

bool relativeDecreaseBelow(double f0, double f1, double ftol, double tiny)
{
    return 2.0 * std::fabs(f0 - f1) <= ftol * (std::fabs(f0) + std::fabs(f1)) + tiny;
}

namespace {

void checkPowell(const std::vector<double>& x0, const PowellSettings& s)
{
    const std::size_t n = x0.size();
    if (n == 0)
        throw InputError("powellMinimize: the start vector is empty");
    for (std::size_t i = 0; i < n; ++i)
        if (!std::isfinite(x0[i]))
            throw InputError("powellMinimize: start value " + std::to_string(i) + " is not finite");
    if (!(s.ftol > 0.0) || !(s.tiny >= 0.0) || s.max_iterations < 1 || s.max_evaluations < 0)
        throw InputError("powellMinimize: need ftol > 0, tiny >= 0, max_iterations >= 1, max_evaluations >= 0");
    if (!s.steps.empty() && s.steps.size() != n)
        throw InputError("powellMinimize: " + std::to_string(s.steps.size()) + " steps for " + std::to_string(n) + " parameters");
    for (double st : s.steps)
        if (!std::isfinite(st) || st == 0.0)
            throw InputError("powellMinimize: initial steps must be finite and non-zero");
}

// One minimisation: the point p, the direction set xi and the counters, step by step.
class Powell {
public:
    Powell(const Objective& func, const std::vector<double>& x0, const PowellSettings& s)
        : mFunc(func), mS(s), n(x0.size()), xi(n, std::vector<double>(n, 0.0)), p(x0), pt(x0), ptt(n), xit(n), trial(n)
    {
        // Initial directions: the unit vectors, scaled by the initial steps.
        for (std::size_t i = 0; i < n; ++i) xi[i][i] = s.steps.empty() ? 1.0 : s.steps[i];
    }
    FitResult run(const IterationCallback& callback);

private:
    double f(const std::vector<double>& x)
    {
        ++r.evaluations;
        const double y = mFunc(x);
        if (!std::isfinite(y)) throw InputError("objective returned " + std::to_string(y));
        return y;
    }
    double linmin(std::vector<double>& dir, double fp);
    void replaceDirection(double fp, double del, std::size_t ibig);
    bool outOfEvaluations() const { return mS.max_evaluations > 0 && r.evaluations >= mS.max_evaluations; }
    FitResult finish(FitStatus status)
    {
        r.x = p;
        r.f = fret;
        r.status = status;
        return r;
    }

    const Objective& mFunc;
    const PowellSettings& mS;
    const std::size_t n;
    FitResult r;
    std::vector<std::vector<double>> xi;
    std::vector<double> p, pt, ptt, xit, trial;
    double fret = 0.0;
};

// linmin: minimise along dir from p (trial step t = 1, one direction length), move p there and
// scale dir to the displacement. Returns the new f; f(p) = fp is known and not re-evaluated.
double Powell::linmin(std::vector<double>& dir, double fp)
{
    auto along = [&](double t) {
        for (std::size_t j = 0; j < n; ++j) trial[j] = p[j] + t * dir[j];
        return f(trial);
    };
    const LineMinimum m = lineMinimize(along, 0.0, 1.0, mS.line, fp);
    for (std::size_t j = 0; j < n; ++j) {
        dir[j] *= m.x;
        p[j] += dir[j];
    }
    return m.f;
}

// After a pass that still decreased f: the extrapolated point along the average direction moved, p - pt,
// and that direction in place of the one of largest decrease (del, ibig) unless Powell's test says the
// old set is better (NR 10.7.7).
void Powell::replaceDirection(double fp, double del, std::size_t ibig)
{
    for (std::size_t j = 0; j < n; ++j) {
        ptt[j] = 2.0 * p[j] - pt[j];
        xit[j] = p[j] - pt[j];
        pt[j] = p[j];
    }
    const double fptt = f(ptt);
    if (fptt >= fp) return;
    const double t = 2.0 * (fp - 2.0 * fret + fptt) * (fp - fret - del) * (fp - fret - del) - del * (fp - fptt) * (fp - fptt);
    if (t < 0.0) {
        fret = linmin(xit, fret);
        xi[ibig] = xi[n - 1]; // discard the direction of largest decrease
        xi[n - 1] = xit;
    }
}

FitResult Powell::run(const IterationCallback& callback)
{
    fret = f(p);
    r.f_start = fret;
    r.f_previous = fret;
    for (r.iterations = 0; r.iterations < mS.max_iterations;) {
        const double fp = fret;
        std::size_t ibig = 0; // direction of the largest decrease
        double del = 0.0;     // that decrease
        // One line search along every direction.
        for (std::size_t i = 0; i < n; ++i) {
            xit = xi[i];
            const double fptt = fret;
            fret = linmin(xit, fret);
            if (fptt - fret > del) {
                del = fptt - fret;
                ibig = i;
            }
            if (outOfEvaluations()) {
                r.f_previous = fp;
                ++r.iterations;
                return finish(FitStatus::MaxEvaluations);
            }
        }
        ++r.iterations;
        r.f_previous = fp;
        const bool converged = relativeDecreaseBelow(fp, fret, mS.ftol, mS.tiny);
        if (!converged) replaceDirection(fp, del, ibig);
        if (callback && !callback(IterationReport{r.iterations, fret, fp, r.evaluations, &p}))
            return finish(converged ? FitStatus::Converged : FitStatus::Stopped);
        if (converged)
            return finish(FitStatus::Converged);
        if (outOfEvaluations())
            return finish(FitStatus::MaxEvaluations);
    }
    return finish(FitStatus::MaxIterations);
}

} // namespace

FitResult powellMinimize(const Objective& func, const std::vector<double>& x0, const PowellSettings& s,
                         const IterationCallback& callback)
{
    checkPowell(x0, s);
    return Powell(func, x0, s).run(callback);
}

} // namespace galaxy
