// Bracketing and Brent's method, after Numerical Recipes (3rd ed.) 10.1-10.3, with the function
// value at the bracket's middle reused (NR evaluates it again) and evaluations counted.
#include "galaxy/fit/brent.h"

#include "galaxy/core/error.h"

#include <algorithm>
#include <cmath>
#include <string>
#include <utility>

namespace galaxy {

namespace {

constexpr double kGold = 1.618034;   // golden ratio, the default magnification (NR: GOLD)
constexpr double kCGold = 0.3819660; // 2 - golden ratio, the golden-section fraction (NR: CGOLD)
constexpr double kTiny = 1.0e-20;    // guards the parabola's denominator (NR: TINY)

double withSign(double a, double b) { return b >= 0.0 ? std::fabs(a) : -std::fabs(a); }

// Calls f, counts the call and refuses non-finite values (documented in brent.h).
struct Counted {
    const Function1D& f;
    int& count;
    double operator()(double x) const
    {
        ++count;
        const double y = f(x);
        if (!std::isfinite(y))
            throw InputError("objective returned " + std::to_string(y) + " at x = " + std::to_string(x));
        return y;
    }
};

void checkSettings(const BrentSettings& s)
{
    if (!(s.rel_tol > 0.0) || !(s.abs_tol >= 0.0) || s.max_iterations < 1 || !(s.grow_limit > 1.0) ||
        s.max_bracket_evaluations < 3)
        throw InputError("Brent settings: need rel_tol > 0, abs_tol >= 0, max_iterations >= 1, "
                         "grow_limit > 1, max_bracket_evaluations >= 3");
}

} // namespace

Bracket bracketMinimum(const Function1D& func, double a, double b, const BrentSettings& s, std::optional<double> fa0)
{
    checkSettings(s);
    if (!std::isfinite(a) || !std::isfinite(b) || a == b)
        throw InputError("bracketMinimum: need finite a != b, got a = " + std::to_string(a) + ", b = " + std::to_string(b));
    Bracket br;
    const Counted f{func, br.evaluations};
    double ax = a, bx = b;
    double fa = fa0 ? *fa0 : f(ax);
    if (!std::isfinite(fa))
        throw InputError("bracketMinimum: f(a) is not finite");
    double fb = f(bx);
    // Go downhill from a to b.
    if (fb > fa) {
        std::swap(ax, bx);
        std::swap(fa, fb);
    }
    double cx = bx + kGold * (bx - ax);
    double fc = f(cx);
    while (fb > fc) {
        if (br.evaluations >= s.max_bracket_evaluations) {
            // Still descending: report the best point, not a bracket.
            br = {ax, cx, cx, fa, fc, fc, br.evaluations, false};
            return br;
        }
        // Parabolic extrapolation through a, b, c; u is its minimum, ulim the farthest we allow.
        const double r = (bx - ax) * (fb - fc);
        const double q = (bx - cx) * (fb - fa);
        double u = bx - ((bx - cx) * q - (bx - ax) * r) / (2.0 * withSign(std::max(std::fabs(q - r), kTiny), q - r));
        const double ulim = bx + s.grow_limit * (cx - bx);
        double fu;
        if ((bx - u) * (u - cx) > 0.0) {
            // Parabolic u between b and c.
            fu = f(u);
            if (fu < fc) { // minimum between b and c
                br = {bx, u, cx, fb, fu, fc, br.evaluations, true};
                return br;
            }
            if (fu > fb) { // minimum between a and u
                br = {ax, bx, u, fa, fb, fu, br.evaluations, true};
                return br;
            }
            u = cx + kGold * (cx - bx); // parabola useless: default magnification
            fu = f(u);
        } else if ((cx - u) * (u - ulim) > 0.0) {
            // Parabolic u between c and its limit.
            fu = f(u);
            if (fu < fc) {
                bx = cx;
                cx = u;
                u = cx + kGold * (cx - bx);
                fb = fc;
                fc = fu;
                fu = f(u);
            }
        } else if ((u - ulim) * (ulim - cx) >= 0.0) {
            u = ulim; // limit the parabolic u to its maximum
            fu = f(u);
        } else {
            u = cx + kGold * (cx - bx); // reject parabolic u, default magnification
            fu = f(u);
        }
        ax = bx;
        bx = cx;
        cx = u;
        fa = fb;
        fb = fc;
        fc = fu;
    }
    br = {ax, bx, cx, fa, fb, fc, br.evaluations, true};
    return br;
}

LineMinimum brentMinimize(const Function1D& func, const Bracket& br, const BrentSettings& s)
{
    checkSettings(s);
    if (!br.found)
        throw InputError("brentMinimize: the bracket was not found");
    LineMinimum m;
    const Counted f{func, m.evaluations};
    double a = std::min(br.a, br.c), b = std::max(br.a, br.c);
    double x = br.b, w = br.b, v = br.b;
    double fx = br.fb, fw = br.fb, fv = br.fb;
    double d = 0.0, e = 0.0; // e: the step before last
    for (m.iterations = 0; m.iterations < s.max_iterations; ++m.iterations) {
        const double xm = 0.5 * (a + b);
        const double tol1 = s.rel_tol * std::fabs(x) + s.abs_tol;
        const double tol2 = 2.0 * tol1;
        // Done when the bracket [a, b] is within tol of x.
        if (std::fabs(x - xm) <= tol2 - 0.5 * (b - a)) {
            m.converged = true;
            break;
        }
        if (std::fabs(e) > tol1) {
            // Trial parabola through x, v, w.
            const double r = (x - w) * (fx - fv);
            double q = (x - v) * (fx - fw);
            double p = (x - v) * q - (x - w) * r;
            q = 2.0 * (q - r);
            if (q > 0.0)
                p = -p;
            q = std::fabs(q);
            const double etemp = e;
            e = d;
            // Accept it only if it falls in (a, b) and moves less than half the step before last.
            if (std::fabs(p) >= std::fabs(0.5 * q * etemp) || p <= q * (a - x) || p >= q * (b - x)) {
                e = (x >= xm ? a - x : b - x);
                d = kCGold * e;
            } else {
                d = p / q;
                const double u = x + d;
                if (u - a < tol2 || b - u < tol2)
                    d = withSign(tol1, xm - x);
            }
        } else {
            // Golden section into the larger part.
            e = (x >= xm ? a - x : b - x);
            d = kCGold * e;
        }
        const double u = std::fabs(d) >= tol1 ? x + d : x + withSign(tol1, d);
        const double fu = f(u); // the one evaluation per iteration
        // Housekeeping: a, b, v, w, x.
        if (fu <= fx) {
            if (u >= x) a = x; else b = x;
            v = w; w = x; x = u;
            fv = fw; fw = fx; fx = fu;
        } else {
            if (u < x) a = u; else b = u;
            if (fu <= fw || w == x) {
                v = w; w = u;
                fv = fw; fw = fu;
            } else if (fu <= fv || v == x || v == w) {
                v = u;
                fv = fu;
            }
        }
    }
    m.x = x;
    m.f = fx;
    return m;
}

LineMinimum lineMinimize(const Function1D& f, double x0, double step, const BrentSettings& s, std::optional<double> f0)
{
    if (!std::isfinite(step) || step == 0.0)
        throw InputError("lineMinimize: the trial step must be finite and non-zero");
    const Bracket br = bracketMinimum(f, x0, x0 + step, s, f0);
    if (!br.found) {
        LineMinimum m;
        m.x = br.b;
        m.f = br.fb;
        m.evaluations = br.evaluations;
        return m;
    }
    LineMinimum m = brentMinimize(f, br, s);
    m.evaluations += br.evaluations;
    return m;
}

} // namespace galaxy
