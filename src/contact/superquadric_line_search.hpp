#pragma once
// 1-D minimisers of the wall and edge searches (private to src/contact/): Brent's method, and a
// scan followed by damped Newton that hands over to Brent where Newton cannot go on. Templates
// over the function and its derivatives, so each search's lambdas inline into them.
#include <algorithm>
#include <cmath>
#include <limits>

namespace wearstep::sq_detail {

// Brent's minimisation of g on [lo, hi] (golden section with parabolic steps); it stops at the
// first value at or below stop_at.
template <class G>
double brent_minimise(G&& g, double lo, double hi, double tol, int max_iter, double& g_min,
                      double stop_at = -std::numeric_limits<double>::infinity()) {
  constexpr double golden = 0.3819660112501051;
  double a = lo, b = hi;
  double x = a + golden * (b - a), w = x, v = x;
  double fx = g(x), fw = fx, fv = fx;
  if (fx <= stop_at) {
    g_min = fx;
    return x;
  }
  double d = 0.0, e = 0.0;
  for (int it = 0; it < max_iter; ++it) {
    const double xm = 0.5 * (a + b);
    const double tol1 = tol, tol2 = 2.0 * tol;
    if (std::abs(x - xm) <= tol2 - 0.5 * (b - a)) break;
    bool golden_step = true;
    if (std::abs(e) > tol1) {
      double r = (x - w) * (fx - fv);
      double q = (x - v) * (fx - fw);
      double p = (x - v) * q - (x - w) * r;
      q = 2.0 * (q - r);
      if (q > 0.0) p = -p;
      q = std::abs(q);
      const double e_old = e;
      e = d;
      if (std::abs(p) < std::abs(0.5 * q * e_old) && p > q * (a - x) && p < q * (b - x)) {
        d = p / q;
        const double u = x + d;
        if (u - a < tol2 || b - u < tol2) d = xm >= x ? tol1 : -tol1;
        golden_step = false;
      }
    }
    if (golden_step) {
      e = x >= xm ? a - x : b - x;
      d = golden * e;
    }
    const double u = std::abs(d) >= tol1 ? x + d : x + (d >= 0.0 ? tol1 : -tol1);
    const double fu = g(u);
    if (fu <= stop_at) {
      g_min = fu;
      return u;
    }
    if (fu <= fx) {
      (u >= x ? a : b) = x;
      v = w;
      fv = fw;
      w = x;
      fw = fx;
      x = u;
      fx = fu;
    } else {
      (u < x ? a : b) = u;
      if (fu <= fw || w == x) {
        v = w;
        fv = fw;
        w = u;
        fw = fu;
      } else if (fu <= fv || v == x || v == w) {
        v = u;
        fv = fu;
      }
    }
  }
  g_min = fx;
  return x;
}

// Minimum of g over [lo, hi]: a scan of n+1 points, then damped Newton from the best of them,
// where g3(x, g, g1, g2) gives g and its first two derivatives (g_round: how far rounding moves
// g). A step that raises g beyond rounding is halved (up to 6 times), one whose predicted
// decrease is below rounding is taken as it is; a step past lo or hi ends the search on that
// end if g rises from it. Newton stops when its step is below tol. It hands over to Brent's
// method between the best point's neighbours where g is not convex at an iterate, no halving
// helps or 12 steps have not converged (then *refined is false; when it is true, g3's last
// call was at the point returned, so callers may keep what it computed there). Newton is used
// rather than Brent alone because the minimum is flat to rounding long before tol, so Brent's
// last steps would be slow golden-section ones. g_scan (may be nullptr): the scan's n+1 values
// g(lo + k (hi - lo) / n), already computed by the caller. stop_at: a caller that only needs to
// know whether g goes down to stop_at gets the first point found there (*refined false), not
// the minimum; the scan's values count.
template <class G, class G3>
double scan_newton_minimise(G&& g, G3&& g3, double lo, double hi, int n, double tol, double g_round, double& g_min,
                            bool* refined = nullptr, const double* g_scan = nullptr,
                            double stop_at = -std::numeric_limits<double>::infinity()) {
  if (refined) *refined = false;
  int best = 0;
  double gb = std::numeric_limits<double>::infinity();
  const double step = (hi - lo) / n;
  for (int k = 0; k <= n; ++k) {
    const double gk = g_scan ? g_scan[k] : g(lo + k * step);
    if (gk < gb) {
      gb = gk;
      best = k;
    }
  }
  if (gb <= stop_at) {
    g_min = gb;
    return lo + best * step;
  }
  const double a = lo + std::max(0, best - 1) * step, b = lo + std::min(n, best + 1) * step;
  double x = lo + best * step, gx, g1, g2;
  g3(x, gx, g1, g2);  // (g3's g may differ from g's by rounding: the comparisons below use g3's)
  auto stopped = [&](double xs, double gs) {
    if (!(gs <= stop_at)) return false;
    g_min = gs;
    x = xs;
    return true;
  };
  if (stopped(x, gx)) return x;
  for (int it = 0; it < 12; ++it) {
    if (!(g2 > 0.0)) break;
    double d = -g1 / g2;
    if (!(std::abs(d) > tol)) {
      g_min = gx;
      if (refined) *refined = true;
      return x;
    }
    if (!(-0.5 * g1 * d > g_round) && x + d >= a && x + d <= b) {
      // The decrease is below rounding, so g cannot judge the step; g1 and g2 still can (the
      // step is the model's, near its minimum): take it.
      x += d;
      g3(x, gx, g1, g2);
      if (stopped(x, gx)) return x;
      continue;
    }
    bool accepted = false;
    for (int half = 0; half < 7 && !accepted; ++half, d *= 0.5) {
      const double xn = x + d;
      if (!(xn >= a && xn <= b)) {
        const double end = xn < a ? a : b;
        if (half == 0 && (end == lo || end == hi)) {
          // (At the first trial of an iterate g3's last call was at x: an iterate on the end
          // itself, a scan's end point, has its values already.)
          double ge = gx, g1e = g1, g2e = g2;
          if (end != x) {
            g3(end, ge, g1e, g2e);
            if (stopped(end, ge)) return x;
          }
          if (ge <= gx + g_round && (end == lo ? g1e >= 0.0 : g1e <= 0.0)) {
            g_min = ge;
            if (refined) *refined = true;
            return end;
          }
        }
        continue;
      }
      double gn, g1n, g2n;
      g3(xn, gn, g1n, g2n);
      if (stopped(xn, gn)) return x;
      if (gn <= gx + g_round) {
        x = xn;
        gx = gn;
        g1 = g1n;
        g2 = g2n;
        accepted = true;
      }
    }
    if (!accepted) break;
  }
  double gm;
  const double xb = brent_minimise(g, a, b, tol, 100, gm, stop_at);
  if (gm <= gb) {
    g_min = gm;
    return xb;
  }
  g_min = gb;
  return lo + best * step;
}

}  // namespace wearstep::sq_detail
