#include "plan/expected_error.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <utility>

#include "plan/effect_plan.hpp"

namespace sonodem {
namespace {

// (knob value, error) pairs, measured; x increasing.
using Table = std::vector<std::pair<double, double>>;

// Log-log interpolation; clamps outside the table and reports it.
double interpolate(const Table& table, double x, bool& clamped) {
  clamped = x < table.front().first || x > table.back().first;
  x = std::clamp(x, table.front().first, table.back().first);
  for (std::size_t k = 1; k < table.size(); ++k) {
    const auto [x0, e0] = table[k - 1];
    const auto [x1, e1] = table[k];
    if (x <= x1) {
      if (e0 <= 0 || e1 <= 0) return x - x0 < x1 - x ? e0 : e1;
      const double w = std::log(x / x0) / std::log(x1 / x0);
      return std::exp(std::log(e0) + w * (std::log(e1) - std::log(e0)));
    }
  }
  return table.back().second;
}

void add(std::vector<ExpectedError>& out, const std::string& knob, double value, const Table& table,
         const std::string& measure) {
  bool clamped = false;
  const double e = interpolate(table, value, clamped);
  out.push_back({knob, fmt::format("{:g}", value), e,
                 clamped ? measure + fmt::format(" (outside the measured {:g} to {:g}: nearest end)",
                                                 table.front().first, table.back().first)
                         : measure});
}

}  // namespace

std::vector<ExpectedError> expected_errors(const Scene& s) {
  std::vector<ExpectedError> out;
  const EffectPlan plan = plan_effects_as_resolved(s);
  // Study tables, `sonodem-study accuracy` (full), 2026-12-14, 2-core EPYC.
  if (plan.acoustic_stage) {
    const auto& a = s.numerics.acoustic;
    if (a.time_scheme == "leapfrog" && a.spatial_order >= 4) {
      // acoustic_grid: crucible mode (1,1), leapfrog, order 6, C = 0.5:
      // second order in h (the leapfrog time error at a fixed Courant
      // fraction dominates the order 4 and 6 stencils).
      add(out, "numerics.acoustic.grid_spacing_m", a.grid_spacing_m,
          {{0.25e-3, 2.158e-6}, {0.5e-3, 8.634e-6}, {1e-3, 3.457e-5}, {2e-3, 1.383e-4}, {4e-3, 5.608e-4}},
          "eigenfrequency of the crucible's mode (1,1), at Courant fraction 0.5");
      // courant_fraction: crucible mode (0,2) at 2.5 mm, order 6.
      add(out, "numerics.acoustic.courant_fraction", a.courant_fraction,
          {{0.05, 4.239e-7}, {0.1, 1.7e-6}, {0.2, 6.803e-6}, {0.4, 2.722e-5}, {0.5, 4.254e-5}, {0.8, 1.088e-4},
           {0.99, 1.667e-4}},
          "eigenfrequency of the crucible's mode (0,2) at 2.5 mm");
    } else {
      out.push_back({"numerics.acoustic.spatial_order", fmt::format("{} ({})", a.spatial_order, a.time_scheme), 7.74e-4,
                     "eigenfrequency of mode (1,1) at 2.5 mm with order 2, leapfrog (the study tabulates leapfrog; "
                     "order 2 has 3.8x the error of orders 4 and 6)"});
    }
    add(out, "outputs.probe_samples_per_period", s.outputs.probe_samples_per_period,
        {{5, 0.5131}, {10, 0.4541}, {20, 0.3891}, {40, 0.2021}, {160, 0.04065}, {640, 1e-3}},
        "peak and valley of the sampled pressure 1 cm under the tip, against every acoustic step (the DEM "
        "always follows every step)");
  }
  if (plan.bubble_model) {
    add(out, "numerics.bubble.relative_tolerance", s.numerics.bubble.relative_tolerance,
        {{1e-10, 2.566e-8}, {1e-9, 2.34e-7}, {1e-8, 1.851e-6}, {1e-7, 1.046e-5}, {1e-6, 5.007e-5}, {1e-4, 6.91e-5}},
        "R(t) of a Rayleigh-Plesset bubble at 0.15 MPa, max |R - R_ref| / R0 over 3 periods");
  }
  if (plan.dem) {
    const double f = s.numerics.dem.time_step_fraction;
    add(out, "numerics.dem.time_step_fraction", f,
        {{0.05, 3.253e-5}, {0.1, 1.271e-4}, {0.2, 5.222e-4}, {0.3, 1.126e-3}, {0.4, 2.009e-3}},
        "contact time of a Hertz impact (second order in the step)");
    add(out, "numerics.dem.time_step_fraction", f, {{0.1, 1e-6}, {0.2, 3.6e-5}, {0.3, 7.3e-5}, {0.4, 9.6e-5}},
        "final D_agg of a 55-particle cluster broken by a 20 m/s pulse, against the 0.1 step (at the breakup "
        "threshold the outcome is chaotic: 1.6% at 0.3, and 0.4 changes the fragment sizes)");
  }
  return out;
}

}  // namespace sonodem
