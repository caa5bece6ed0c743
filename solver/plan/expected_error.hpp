// The expected error of a scene's numerics, knob by knob, read off the
// accuracy study's measured tables (`sonodem-study accuracy`, full run, on
// the project's machine; README "What accuracy costs"). Each entry says
// what the error is of, because the study measures each knob on its own
// reference problem: the numbers tell a user how much a setting gives away
// on that problem, not the error of their scene's every output.
//
// Knob values between the measured ones are interpolated log-log; outside
// the measured range the nearest end is used and the entry says so.
#pragma once

#include <string>
#include <vector>

#include "scene/scene.hpp"

namespace sonodem {

struct ExpectedError {
  std::string knob;     // the scene field, e.g. "numerics.dem.time_step_fraction"
  std::string setting;  // its value in this scene, as text
  double error = 0;     // relative, against the study's reference
  std::string measure;  // what the error is of
};

// The scene must have its defaults resolved (prepare_scene).
std::vector<ExpectedError> expected_errors(const Scene& scene);

}  // namespace sonodem
