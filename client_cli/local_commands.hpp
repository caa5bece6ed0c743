// Commands that need no server: example scenes, validation, and the
// embedded run (the solver in this process, results to an HDF5 file).
#pragma once

#include <string>

#include "cli_common.hpp"
#include "sonodem/v1/scene.pb.h"

namespace sonodem::cli {

// Reads a scene file ("-" = stdin). Throws CliError (invalid scene) with
// protobuf's message when the JSON does not fit the Scene message.
v1::Scene load_scene(const std::string& path);

int cmd_scene_example(const GlobalOptions& g, const std::string& name);
int cmd_scene_list(const GlobalOptions& g);
int cmd_validate(const GlobalOptions& g, const std::string& file);
// threads 0: all cores (independent particle systems run in parallel).
int cmd_run(const GlobalOptions& g, const std::string& file, const std::string& out_path, int threads = 0,
            const std::string& acoustic_cache_dir = "");

}  // namespace sonodem::cli
