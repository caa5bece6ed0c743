// The accuracy study's knobs on the answer users come for: the `paper`
// example's outcome per cluster (broken or not, when, final D_agg,
// sub-cluster count, and the largest dR/dt swing that drove it), one
// numerical setting at a time against its finest level, for both of the
// paper's gammas. Four knobs sharing one run memo, so each can be run on
// its own (`--knob outcome_dem_step`) and the shared default run is
// computed once when several run together.
#pragma once

#include "study_command.hpp"

namespace sonodem::study {

KnobResult knob_outcome_grid(const StudyOptions& options);         // acoustic grid spacing
KnobResult knob_outcome_courant(const StudyOptions& options);      // acoustic time step
KnobResult knob_outcome_bubble_model(const StudyOptions& options); // Rayleigh-Plesset against Keller-Miksis
KnobResult knob_outcome_dem_step(const StudyOptions& options);     // DEM step fraction of the Rayleigh time

}  // namespace sonodem::study
