// The field violations of a refused scene as one line, for a failed
// assertion's message: "field = value (valid range); ...".
#pragma once

#include <string>

#include "scene/field_violation.hpp"

namespace sonodem::test_support {

inline std::string describe(const FieldViolations& v) {
  std::string out;
  for (const auto& f : v) out += f.field + " = " + f.value + " (valid " + f.valid_range + "); ";
  return out;
}

}  // namespace sonodem::test_support
