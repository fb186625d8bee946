// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// Reads a control sequence from a CSV with a header row naming the controls' columns (any
// other columns are ignored, so a trajectory.csv of a previous solve warm-starts a new one):
// the model's own control names, or u1..um (a built-in model's, and what a file of an earlier
// ddpd names a model's controls). Rows are taken in file order; the first N rows with all
// control columns filled are used.

#include <istream>
#include <string>
#include <vector>

#include "ddpd/core/window.hpp"

namespace ddpd::io {

// m x N. Throws ConfigError naming the file, line (and column of a bad value) and problem.
// config_location / horizon_location ("file:line:column" of initial_controls.file and of
// horizon in the config) locate a file that cannot be read and the expected row count.
Matrix ReadControlsCsv(const std::string& path, int control_dim, int horizon,
                       const std::string& config_location = "",
                       const std::string& horizon_location = "");
// The same from a stream; source names it in the issues (as path does above).
Matrix ReadControlsCsv(std::istream& in, const std::string& source, int control_dim, int horizon,
                       const std::string& horizon_location = "");
// What a controls file is read for, as its messages say: the config key naming it, what it is,
// and (when not the horizon) why it needs that many rows.
struct ControlsCsvUse {
  std::string key = "initial_controls.file";
  std::string kind = "initial controls file";
  std::string rows_reason;  // empty: "horizon"
};
// The same for controls named `names` (m entries; u1..um also accepted).
Matrix ReadControlsCsv(const std::string& path, const std::vector<std::string>& names, int horizon,
                       const std::string& config_location = "",
                       const std::string& horizon_location = "", const ControlsCsvUse& use = {});
Matrix ReadControlsCsv(std::istream& in, const std::string& source,
                       const std::vector<std::string>& names, int horizon,
                       const std::string& horizon_location = "", const ControlsCsvUse& use = {});

}  // namespace ddpd::io
