// The 1-D minimisers of the wall and edge searches (private to src/contact/: white-box test):
// the least of a known function, an end that is the least, and the early stop of a caller that
// only asks whether the function goes down to a threshold.
#include <catch2/catch.hpp>
#include <cmath>

#include "../../src/contact/superquadric_line_search.hpp"

using namespace wearstep::sq_detail;

namespace {

// g(x) = cosh(x - 1) - 1.5: least -0.5 at x = 1, convex everywhere.
struct Cosh {
  int calls = 0, calls3 = 0;
  double operator()(double x) {
    ++calls;
    return std::cosh(x - 1.0) - 1.5;
  }
  void d3(double x, double& f, double& f1, double& f2) {
    ++calls3;
    f = std::cosh(x - 1.0) - 1.5;
    f1 = std::sinh(x - 1.0);
    f2 = std::cosh(x - 1.0);
  }
};

}  // namespace

TEST_CASE("scan and Newton: the least, an end, and a stop at a threshold", "[superquadric]") {
  double least = 0.0;
  bool refined = false;
  {
    Cosh c;
    const double x = scan_newton_minimise([&](double t) { return c(t); },
                                          [&](double t, double& f, double& f1, double& f2) { c.d3(t, f, f1, f2); }, 0.0,
                                          3.0, 8, 1e-12, 1e-15, least, &refined);
    CHECK(refined);
    CHECK(x == Approx(1.0).margin(1e-10));
    CHECK(least == Approx(-0.5).margin(1e-15));
    // A threshold below the least changes nothing, to the bit.
    Cosh c2;
    double least2 = 0.0;
    bool refined2 = false;
    const double x2 = scan_newton_minimise([&](double t) { return c2(t); },
                                           [&](double t, double& f, double& f1, double& f2) { c2.d3(t, f, f1, f2); },
                                           0.0, 3.0, 8, 1e-12, 1e-15, least2, &refined2, nullptr, -0.6);
    CHECK(x2 == x);
    CHECK(least2 == least);
    CHECK(refined2);
    CHECK(c2.calls3 == c.calls3);
  }
  {
    // Stop at 0: the scan already holds a value at or below it (x = 1.125 of the points 0.375 k),
    // which is returned without a Newton step and without the least.
    Cosh c;
    const double x = scan_newton_minimise([&](double t) { return c(t); },
                                          [&](double t, double& f, double& f1, double& f2) { c.d3(t, f, f1, f2); }, 0.0,
                                          3.0, 8, 1e-12, 1e-15, least, &refined, nullptr, 0.0);
    CHECK_FALSE(refined);
    CHECK(x == 1.125);
    CHECK(least == std::cosh(0.125) - 1.5);
    CHECK(c.calls3 == 0);
    // On [1.97, 3] every value is above 0 (the least, at the end 1.97, is cosh(0.97) - 1.5 =
    // 0.0105): no stop.
    Cosh d;
    const double xe = scan_newton_minimise([&](double t) { return d(t); },
                                           [&](double t, double& f, double& f1, double& f2) { d.d3(t, f, f1, f2); },
                                           1.97, 3.0, 8, 1e-12, 1e-15, least, &refined, nullptr, 0.0);
    CHECK(refined);
    CHECK(xe == 1.97);
    CHECK(least > 0.0);
    // The end is the scan's best point: Newton's step leaves the interval there, and the end's
    // values are the ones already computed (one g3 call, not two).
    CHECK(d.calls3 == 1);
  }
}

TEST_CASE("Brent's method: the least, and a stop at a threshold", "[superquadric]") {
  int calls = 0;
  auto g = [&](double x) {
    ++calls;
    return (x - 0.7) * (x - 0.7) - 0.01;  // least -0.01 at 0.7, at or below 0 on [0.6, 0.8]
  };
  double least = 0.0;
  const double x = brent_minimise(g, 0.0, 1.0, 1e-10, 100, least);
  CHECK(x == Approx(0.7).margin(1e-8));
  CHECK(least == Approx(-0.01).margin(1e-15));
  const int full = calls;
  calls = 0;
  double first = 0.0;
  const double xs = brent_minimise(g, 0.0, 1.0, 1e-10, 100, first, 0.0);
  CHECK(first <= 0.0);
  CHECK(first == g(xs));
  CHECK(xs >= 0.6 - 1e-12);
  CHECK(xs <= 0.8 + 1e-12);
  CHECK(calls - 1 < full);  // (less the check's own call) it stopped before converging
}
