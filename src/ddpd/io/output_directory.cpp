#include "ddpd/io/output_directory.hpp"

#include <unistd.h>

#include "ddpd/io/deferred_signals.hpp"

#include <filesystem>
#include <fstream>
#include <set>
#include <stdexcept>

namespace ddpd::io {
namespace fs = std::filesystem;
namespace {

const std::set<std::string>& OwnFiles() {
  static const std::set<std::string> files{
      "result.json",  "trajectory.csv", "iterations.csv", "feedforward.csv", "gains.csv",  // solve
      "samples.csv",  "stats.csv",      "summary.json"};                                   // simulate
  return files;
}

void WriteFile(const fs::path& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
  out.close();
  if (!out) throw std::runtime_error("cannot write " + path.string());
}

}  // namespace

std::string CheckOutputDirectory(const std::string& directory) {
  std::error_code error;
  const fs::path dir(directory);
  if (!fs::exists(dir, error)) return "";
  if (!fs::is_directory(dir, error)) return directory + " exists and is not a directory";
  for (const auto& entry : fs::directory_iterator(dir, error)) {
    const std::string name = entry.path().filename().string();
    const bool plot = entry.path().extension() == ".png";  // from scripts/plot.py
    if (!OwnFiles().count(name) && !plot)
      return directory + " holds '" + name +
             "', which ddpd did not write; results replace the whole directory, so choose "
             "another one (-o DIR) or remove it";
  }
  if (error) return "cannot read " + directory + ": " + error.message();
  return "";
}

void WriteFilesAtomically(const std::string& directory,
                          const std::vector<std::pair<std::string, std::string>>& files) {
  // From here until the function returns (or throws, after cleaning up), an interrupt waits.
  const DeferredSignals deferred;
  const fs::path target = fs::absolute(directory).lexically_normal();
  const fs::path parent = target.parent_path();
  const std::string tag = std::to_string(::getpid());
  const fs::path stage = parent / ("." + target.filename().string() + ".partial-" + tag);
  const fs::path old = parent / ("." + target.filename().string() + ".old-" + tag);
  fs::create_directories(parent);
  fs::remove_all(stage);
  try {
    fs::create_directory(stage);
    for (const auto& [name, text] : files) {
      if (!OwnFiles().count(name)) throw std::logic_error("not an output file name: " + name);
      WriteFile(stage / name, text);
    }
    if (fs::exists(target)) fs::rename(target, old);
    fs::rename(stage, target);
    fs::remove_all(old);
  } catch (...) {
    std::error_code ignored;
    fs::remove_all(stage, ignored);
    if (!fs::exists(target, ignored) && fs::exists(old, ignored)) fs::rename(old, target, ignored);
    throw;
  }
}

}  // namespace ddpd::io
