#pragma once
// Reads a control sequence from a CSV with a header row naming columns u1..um (any other
// columns are ignored, so a trajectory.csv of a previous solve warm-starts a new one).
// Rows are taken in file order; the first N rows with all u columns filled are used.

#include <istream>
#include <string>

#include "ddpd/core/window.hpp"

namespace ddpd::io {

// m x N. Throws ConfigError naming the file, line and problem.
Matrix ReadControlsCsv(const std::string& path, int control_dim, int horizon);
// The same from a stream; source names it in the issues (as path does above).
Matrix ReadControlsCsv(std::istream& in, const std::string& source, int control_dim, int horizon);

}  // namespace ddpd::io
