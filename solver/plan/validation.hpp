// Turning a user's scene into one the solver can run: derived defaults are
// filled in, then every field is checked against its valid range. Every
// problem is reported at once (field path, value, valid range), so a user
// fixes a scene in one round.
#pragma once

#include "scene/field_violation.hpp"
#include "scene/scene.hpp"

namespace sonodem {

// Fills the defaults that depend on other fields (those left as kUnset):
// initial radius, maximum bubble step, sample interval. Fields whose inputs
// are themselves invalid stay unset (validate() reports the inputs).
void resolve_defaults(Scene& scene);

// Checks a scene whose defaults were resolved. Empty = valid.
FieldViolations validate(const Scene& scene);

// The Rayleigh time of the scene's particles (docs/physics.md section 4):
// T_R = pi R sqrt(rho / G) / (0.1631 nu + 0.8766), G = E / (2 (1 + nu)).
double rayleigh_time_s(const Particles& particles);

// resolve_defaults() then validate(): what the server and the CLI call.
FieldViolations prepare_scene(Scene& scene);

}  // namespace sonodem
