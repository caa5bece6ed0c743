// The handful of operations a kernel written once for one value (double)
// and for a vector of lanes (simd::Lanes) needs: LaneOps<T>. The bubble
// wall equations (bubble/bubble_models.hpp) and the Runge-Kutta-Merson step
// and its controller rules (bubble/rk_merson.hpp) are templates over T, so
// the single-bubble stage runs them on doubles and the bubble field on
// eight cells at a time from the same source: a change to an equation is
// made once.
//
// Why a traits struct and not overloaded free functions: a template's
// unqualified call sees only what was declared before the template (and
// what ADL finds, and simd's namespace is std::experimental's), so the
// lanes' overloads would have to be included into every scalar user.
// A class template specialised later (core/simd_math.hpp) is found at the
// point of use: the scalar code never includes <experimental/simd>.
//
// max and min are std::max and std::min exactly, (a < b) ? b : a and
// (b < a) ? b : a, including what they do with a NaN, so a kernel written
// with them gives the scalar code's results lane by lane.
#pragma once

#include <cmath>

namespace sonodem {

template <class T>
struct LaneOps;

template <>
struct LaneOps<double> {
  using Bool = bool;
  static double select(bool condition, double if_true, double if_false) {
    return condition ? if_true : if_false;
  }
  static double max(double a, double b) { return (a < b) ? b : a; }
  static double min(double a, double b) { return (b < a) ? b : a; }
  static double abs(double x) { return std::abs(x); }
  static bool isfinite(double x) { return std::isfinite(x); }
  static double pow(double base, double exponent) { return std::pow(base, exponent); }
};

}  // namespace sonodem
