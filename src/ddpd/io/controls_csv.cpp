#include "ddpd/io/controls_csv.hpp"

#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <vector>

#include "ddpd/io/config_error.hpp"

namespace ddpd::io {
namespace {

std::vector<std::string> SplitCsvLine(const std::string& line) {
  std::vector<std::string> fields;
  std::stringstream in(line);
  for (std::string field; std::getline(in, field, ',');) {
    while (!field.empty() && (field.back() == '\r' || field.back() == ' ')) field.pop_back();
    while (!field.empty() && field.front() == ' ') field.erase(0, 1);
    fields.push_back(field);
  }
  if (!line.empty() && line.back() == ',') fields.emplace_back();
  return fields;
}

}  // namespace

Matrix ReadControlsCsv(const std::string& path, int control_dim, int horizon) {
  const std::string key = "initial_controls.file";
  auto fail = [&](int line, const std::string& message) {
    return ConfigError({{path + (line > 0 ? ":" + std::to_string(line) : ""), key, message}});
  };
  // A directory opens as a stream but reads as nothing ("the file is empty" would mislead).
  std::error_code ignored;
  if (std::filesystem::is_directory(path, ignored))
    throw fail(0, "is a directory; expected a CSV file with columns u1..u" + std::to_string(control_dim));
  std::ifstream in(path);
  if (!in) throw fail(0, "cannot open the initial controls file");
  return ReadControlsCsv(in, path, control_dim, horizon);
}

Matrix ReadControlsCsv(std::istream& in, const std::string& source, int control_dim, int horizon) {
  const std::string key = "initial_controls.file";
  auto fail = [&](int line, const std::string& message) {
    return ConfigError({{source + (line > 0 ? ":" + std::to_string(line) : ""), key, message}});
  };
  std::string line;
  if (!std::getline(in, line)) throw fail(1, "the file is empty; expected a header row with u1..u" + std::to_string(control_dim));
  const auto header = SplitCsvLine(line);
  std::vector<int> columns;
  for (int c = 1; c <= control_dim; ++c) {
    const std::string name = "u" + std::to_string(c);
    int found = -1;
    for (size_t h = 0; h < header.size(); ++h)
      if (header[h] == name) found = static_cast<int>(h);
    if (found < 0) throw fail(1, "header has no column '" + name + "' (expected u1..u" + std::to_string(control_dim) + ")");
    columns.push_back(found);
  }
  Matrix controls(control_dim, horizon);
  int row = 0, line_number = 1;
  while (row < horizon && std::getline(in, line)) {
    ++line_number;
    if (line.empty() || line == "\r") continue;
    const auto fields = SplitCsvLine(line);
    bool empty_controls = true;
    for (int c : columns) empty_controls = empty_controls && (c >= static_cast<int>(fields.size()) || fields[c].empty());
    if (empty_controls) continue;  // the final state row of a trajectory.csv has no control
    for (int c = 0; c < control_dim; ++c) {
      const int col = columns[c];
      double value = 0;
      const std::string text = col < static_cast<int>(fields.size()) ? fields[col] : "";
      const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), value);
      if (text.empty() || error != std::errc() || end != text.data() + text.size() || !std::isfinite(value))
        throw fail(line_number, "column u" + std::to_string(c + 1) + ": expected a finite number, found '" + text + "'");
      controls(c, row) = value;
    }
    ++row;
  }
  if (row < horizon)
    throw fail(line_number, "has " + std::to_string(row) + " control rows; the horizon needs " + std::to_string(horizon));
  return controls;
}

}  // namespace ddpd::io
