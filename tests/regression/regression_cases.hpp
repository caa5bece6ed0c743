// The stored regression cases: a few small scenes that together enter every
// stage and every effect model (single bubble RP and KM, the acoustic stage
// linear and nonlinear at two orders and both time schemes, the bubble
// field, the DEM with each normal law, both tangential laws and every fluid
// force, the coupled scene). Their outputs are stored under
// tests/regression/data; a change that moves a number shows up there.
//
// The scenes are built in C++ (not scene files) so the regression suite runs
// in the solver-only build, which has no protobuf.
#pragma once

#include <ostream>
#include <string>
#include <vector>

#include "scene/scene.hpp"

namespace sonodem::regression {

struct RegressionCase {
  std::string name;  // also the data file's stem
  Scene scene;       // as a user would write it (defaults not yet resolved)
  int threads = 1;
};

std::vector<RegressionCase> regression_cases();

// GoogleTest names a case by its name in messages, not as a byte dump.
inline void PrintTo(const RegressionCase& c, std::ostream* os) { *os << c.name; }

}  // namespace sonodem::regression
