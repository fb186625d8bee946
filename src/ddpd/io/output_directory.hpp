#pragma once
// Output safety for every subcommand: files are written into a hidden staging directory next
// to the target and renamed into place at the end, so a failed or interrupted run leaves the
// previous result (or nothing) and never a partial one. An existing target directory is
// replaced as a whole, but only if it holds nothing but files ddpd writes (and PNG figures,
// which scripts/plot.py puts there); otherwise the run is refused before any work is done.

#include <string>
#include <utility>
#include <vector>

namespace ddpd::io {

// "" if directory may receive results, else why not.
std::string CheckOutputDirectory(const std::string& directory);

// (file name, contents) pairs; names must be among the files ddpd writes. Throws
// std::runtime_error on failure, leaving the target as it was.
void WriteFilesAtomically(const std::string& directory,
                          const std::vector<std::pair<std::string, std::string>>& files);

}  // namespace ddpd::io
