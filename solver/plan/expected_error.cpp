#include "plan/expected_error.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <span>
#include <stdexcept>

#include "plan/effect_plan.hpp"
#include "plan/study_tables.generated.hpp"

namespace sonodem {
namespace {

// (knob value, error) pairs, measured by the accuracy study; settings
// increasing (study_tables.generated.hpp).
using Table = std::span<const study_tables::Point>;

// Log-log interpolation; clamps outside the table and reports it.
double interpolate(const Table& table, double x, bool& clamped) {
  clamped = x < table.front().setting || x > table.back().setting;
  x = std::clamp(x, table.front().setting, table.back().setting);
  for (std::size_t k = 1; k < table.size(); ++k) {
    const auto [x0, e0] = table[k - 1];
    const auto [x1, e1] = table[k];
    if (x <= x1) {
      if (e0 <= 0 || e1 <= 0) return x - x0 < x1 - x ? e0 : e1;
      const double w = std::log(x / x0) / std::log(x1 / x0);
      return std::exp(std::log(e0) + w * (std::log(e1) - std::log(e0)));
    }
  }
  return table.back().error;
}

// The measured error at exactly this setting.
double error_at(const Table& table, double setting) {
  for (const auto& p : table)
    if (p.setting == setting) return p.error;
  throw std::logic_error(fmt::format("the study table has no point at {:g}", setting));
}

void add(std::vector<ExpectedError>& out, const std::string& knob, double value, const Table& table,
         const std::string& measure) {
  bool clamped = false;
  const double e = interpolate(table, value, clamped);
  out.push_back({knob, fmt::format("{:g}", value), e,
                 clamped ? measure + fmt::format(" (outside the measured {:g} to {:g}: nearest end)",
                                                 table.front().setting, table.back().setting)
                         : measure});
}

}  // namespace

std::vector<ExpectedError> expected_errors(const Scene& s) {
  std::vector<ExpectedError> out;
  const EffectPlan plan = plan_effects_as_resolved(s);
  // The accuracy study's tables (study_tables.generated.hpp says which run
  // measured each).
  if (plan.acoustic_stage) {
    const auto& a = s.numerics.acoustic;
    if (a.time_scheme == "leapfrog" && a.spatial_order >= 4) {
      // acoustic_grid: crucible mode (1,1), leapfrog, order 6, C = 0.5:
      // second order in h (the leapfrog time error at a fixed Courant
      // fraction dominates the order 4 and 6 stencils).
      add(out, "numerics.acoustic.grid_spacing_m", a.grid_spacing_m, study_tables::kAcousticGridSpacingM,
          "eigenfrequency of the crucible's mode (1,1), at Courant fraction 0.5");
      // courant_fraction: crucible mode (0,2) at 2.5 mm, order 6.
      add(out, "numerics.acoustic.courant_fraction", a.courant_fraction, study_tables::kAcousticCourantFraction,
          "eigenfrequency of the crucible's mode (0,2) at 2.5 mm");
    } else {
      out.push_back({"numerics.acoustic.spatial_order", fmt::format("{} ({})", a.spatial_order, a.time_scheme),
                     error_at(study_tables::kAcousticSpatialOrder, 2),
                     "eigenfrequency of mode (1,1) at 2.5 mm with order 2, leapfrog (the study tabulates leapfrog; "
                     "order 2 has 3.8x the error of orders 4 and 6)"});
    }
    add(out, "outputs.probe_samples_per_period", s.outputs.probe_samples_per_period,
        study_tables::kProbeSamplesPerPeriod,
        "peak and valley of the sampled pressure 1 cm under the tip, against every acoustic step (the DEM "
        "always follows every step)");
  }
  if (plan.bubble_model) {
    add(out, "numerics.bubble.relative_tolerance", s.numerics.bubble.relative_tolerance,
        study_tables::kBubbleRelativeTolerance,
        "R(t) of a Rayleigh-Plesset bubble at 0.15 MPa, max |R - R_ref| / R0 over 3 periods");
  }
  if (plan.dem) {
    const double f = s.numerics.dem.time_step_fraction;
    add(out, "numerics.dem.time_step_fraction", f, study_tables::kDemTimeStepHertzImpact,
        "contact time of a Hertz impact (second order in the step)");
    add(out, "numerics.dem.time_step_fraction", f, study_tables::kDemTimeStepBrokenCluster,
        "final D_agg of a 55-particle cluster broken by a 20 m/s pulse, against the 0.1 step (at the breakup "
        "threshold the outcome is chaotic: 1.6% at 0.3, and 0.4 changes the fragment sizes)");
  }
  return out;
}

}  // namespace sonodem
