// The accuracy study's measured tables: the errors the expected errors
// read (expected_error.cpp) and the cost model's per-unit costs
// (CostCoefficients, cost_estimate.hpp).
//
// Not generated yet: the numbers that were pasted by hand into
// expected_error.cpp and cost_estimate.hpp, moved here unchanged, in the
// layout the study's table writer will write.
#pragma once

#include "plan/study_tables.hpp"

namespace sonodem::study_tables {

// acoustic_grid: crucible mode (1,1), leapfrog, order 6, C = 0.5.
inline constexpr Point kAcousticGridSpacingM[] = {
    {0.25e-3, 2.158e-6}, {0.5e-3, 8.634e-6}, {1e-3, 3.457e-5}, {2e-3, 1.383e-4}, {4e-3, 5.608e-4}};
// courant_fraction: crucible mode (0,2) at 2.5 mm, order 6.
inline constexpr Point kAcousticCourantFraction[] = {{0.05, 4.239e-7}, {0.1, 1.7e-6},    {0.2, 6.803e-6},
                                                     {0.4, 2.722e-5},  {0.5, 4.254e-5}, {0.8, 1.088e-4},
                                                     {0.99, 1.667e-4}};
// stencil_order: crucible mode (1,1) at 2.5 mm, leapfrog, C = 0.5.
inline constexpr Point kAcousticSpatialOrder[] = {{2, 7.74e-4}};
// probe_sampling: the pressure 1 cm under the tip.
inline constexpr Point kProbeSamplesPerPeriod[] = {{5, 0.5131},    {10, 0.4541},    {20, 0.3891},
                                                   {40, 0.2021},   {160, 0.04065}, {640, 1e-3}};
// bubble_tolerance: RP at 0.15 MPa, R(t).
inline constexpr Point kBubbleRelativeTolerance[] = {{1e-10, 2.566e-8}, {1e-9, 2.34e-7},  {1e-8, 1.851e-6},
                                                     {1e-7, 1.046e-5},  {1e-6, 5.007e-5}, {1e-4, 6.91e-5}};
// dem_time_step: a Hertz impact's contact time.
inline constexpr Point kDemTimeStepHertzImpact[] = {
    {0.05, 3.253e-5}, {0.1, 1.271e-4}, {0.2, 5.222e-4}, {0.3, 1.126e-3}, {0.4, 2.009e-3}};
// dem_time_step: the 55-particle cluster under a 20 m/s pulse, against the 0.1 step.
inline constexpr Point kDemTimeStepBrokenCluster[] = {{0.1, 1e-6}, {0.2, 3.6e-5}, {0.3, 7.3e-5}, {0.4, 9.6e-5}};

inline constexpr std::string_view kTablesSource =
    "pasted by hand from `sonodem study accuracy` (full), 2026-12-14, 2-core EPYC";
inline constexpr Table kTables[] = {
    {"acoustic_grid_spacing_m", kTablesSource, kAcousticGridSpacingM},
    {"acoustic_courant_fraction", kTablesSource, kAcousticCourantFraction},
    {"acoustic_spatial_order", kTablesSource, kAcousticSpatialOrder},
    {"probe_samples_per_period", kTablesSource, kProbeSamplesPerPeriod},
    {"bubble_relative_tolerance", kTablesSource, kBubbleRelativeTolerance},
    {"dem_time_step_hertz_impact", kTablesSource, kDemTimeStepHertzImpact},
    {"dem_time_step_broken_cluster", kTablesSource, kDemTimeStepBrokenCluster},
};

inline constexpr std::string_view kCostsSource =
    "pasted by hand from `sonodem study accuracy` (knob calibration, full run, one thread), 2 shared cores of an "
    "AMD EPYC";
inline constexpr double kWaveLeapfrogNsPerCellStep = 2.45;
inline constexpr double kWaveRk4NsPerCellStep = 11.0;
inline constexpr double kBubbleNsPerSubstep = 229.0;
inline constexpr double kBubbleCollapseFactor = 2.35;
inline constexpr double kSingleBubbleNsPerStep = 199.0;
inline constexpr double kSingleBubbleStepsPerMaxStep = 2.07;
inline constexpr double kDemNsPerParticleStep = 45.9;
inline constexpr double kDemNsPerContactStep = 47.3;
inline constexpr Cost kCosts[] = {
    {"wave_leapfrog_ns_per_cell_step", kWaveLeapfrogNsPerCellStep},
    {"wave_rk4_ns_per_cell_step", kWaveRk4NsPerCellStep},
    {"bubble_ns_per_substep", kBubbleNsPerSubstep},
    {"bubble_collapse_factor", kBubbleCollapseFactor},
    {"single_bubble_ns_per_step", kSingleBubbleNsPerStep},
    {"single_bubble_steps_per_max_step", kSingleBubbleStepsPerMaxStep},
    {"dem_ns_per_particle_step", kDemNsPerParticleStep},
    {"dem_ns_per_contact_step", kDemNsPerContactStep},
};

}  // namespace sonodem::study_tables
