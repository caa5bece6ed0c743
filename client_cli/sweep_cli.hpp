// Sweeps on the command line: `--sweep FIELD=V1,V2,...`, validating a scene
// file that carries a sweep, the summary table, and the embedded run's
// refusal (sweeps run on the server, as child jobs).
#pragma once

#include <string>
#include <vector>

#include "cli_common.hpp"
#include "sonodem/v1/job_service.pb.h"

namespace sonodem::cli {

// Each flag is FIELD=V1,V2,... (e.g. particles.surface_energy_j_m2=0.2,2.0),
// one parameter per flag, in the order given. Throws CliError (usage) for
// a flag without "=" or a value that is not a number; the field itself
// and the value ranges are checked by the validator (server or local).
v1::Sweep parse_sweep_flags(const std::vector<std::string>& flags);

// `validate FILE` for a scene that sweeps: every child is validated, and
// the base scene with its sweep is printed (or the problems, field by field).
int cmd_validate_sweep(const GlobalOptions& g, const v1::Scene& scene, const std::string& file);

// Why `run` does not run a sweep, and what to type instead.
std::string embedded_sweep_refusal(const std::string& file, const std::string& what);

// The table of a sweep parent: one row per child, its state, swept values
// and the compared summary numbers.
std::string sweep_table_text(const v1::SweepSummary& table);

}  // namespace sonodem::cli
