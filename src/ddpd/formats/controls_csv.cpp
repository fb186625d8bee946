// SPDX-License-Identifier: BSD-3-Clause
#include "ddpd/formats/controls_csv.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <vector>

#include "ddpd/config/config_error.hpp"
#include "ddpd/core/read_number.hpp"
#include "ddpd/formats/column_names.hpp"
#include "ddpd/formats/input_file.hpp"

namespace ddpd::io {
namespace {

// The fields of one line, trimmed; starts[f] is the 1-based column where field f begins
// (after leading spaces), for messages.
std::vector<std::string> SplitCsvLine(const std::string& line, std::vector<int>* starts = nullptr) {
  std::vector<std::string> fields;
  if (starts) starts->clear();
  std::size_t begin = 0;
  while (true) {
    const std::size_t end = std::min(line.find(',', begin), line.size());
    std::string field = line.substr(begin, end - begin);
    std::size_t lead = 0;
    while (lead < field.size() && field[lead] == ' ') ++lead;
    field.erase(0, lead);
    while (!field.empty() && (field.back() == '\r' || field.back() == ' ')) field.pop_back();
    fields.push_back(field);  // "a,b," has an empty third field
    if (starts) starts->push_back(static_cast<int>(begin + lead) + 1);
    if (end == line.size()) break;
    begin = end + 1;
  }
  return fields;
}

}  // namespace

namespace {

// "u1..u2" for numbered controls (as ddpd names a built-in model's), else the names listed.
std::string ColumnsWanted(const std::vector<std::string>& names) {
  if (names == NumberedNames("u", static_cast<int>(names.size())))
    return "u1..u" + std::to_string(names.size());
  std::string list;
  for (const std::string& name : names) list += (list.empty() ? "" : ", ") + name;
  return list;
}

// The header column of each name, or empty if one is missing (then *missing is its name).
std::vector<int> FindColumns(const std::vector<std::string>& header,
                             const std::vector<std::string>& names, std::string* missing) {
  std::vector<int> columns;
  for (const std::string& name : names) {
    int found = -1;
    for (size_t h = 0; h < header.size(); ++h)
      if (header[h] == name) found = static_cast<int>(h);
    if (found < 0) {
      if (missing) *missing = name;
      return {};
    }
    columns.push_back(found);
  }
  return columns;
}

}  // namespace

Matrix ReadControlsCsv(const std::string& path, const std::vector<std::string>& names, int horizon,
                       const std::string& config_location, const std::string& horizon_location,
                       const ControlsCsvUse& use) {
  const std::string& key = use.key;
  const std::string columns_wanted = ColumnsWanted(names);
  // A file that cannot be read has no line to point at: the config line that names it.
  auto fail_file = [&](const std::string& message) {
    return ConfigError(
        {{config_location.empty() ? path : config_location, key, path + ": " + message}});
  };
  // A directory opens as a stream but reads as nothing ("the file is empty" would mislead);
  // /dev/zero would be read until memory runs out.
  const InputText input =
      ReadInputText(path, "a CSV file with columns " + columns_wanted, use.kind);
  if (!input.error.empty()) throw fail_file(input.error);
  std::istringstream in(input.text);
  return ReadControlsCsv(in, path, names, horizon, horizon_location, use);
}

Matrix ReadControlsCsv(const std::string& path, int control_dim, int horizon,
                       const std::string& config_location, const std::string& horizon_location) {
  return ReadControlsCsv(path, NumberedNames("u", control_dim), horizon, config_location,
                         horizon_location);
}

Matrix ReadControlsCsv(std::istream& in, const std::string& source, int control_dim, int horizon,
                       const std::string& horizon_location) {
  return ReadControlsCsv(in, source, NumberedNames("u", control_dim), horizon, horizon_location);
}

Matrix ReadControlsCsv(std::istream& in, const std::string& source,
                       const std::vector<std::string>& names, int horizon,
                       const std::string& horizon_location, const ControlsCsvUse& use) {
  const int control_dim = static_cast<int>(names.size());
  const std::string& key = use.key;
  const std::string columns_wanted = ColumnsWanted(names);
  auto fail = [&](int line, int column, const std::string& message) {
    return ConfigError(
        {{source + ":" + std::to_string(line) + (column > 0 ? ":" + std::to_string(column) : ""),
          key, message}});
  };
  std::string line;
  if (!std::getline(in, line))
    throw fail(1, 0, "the file is empty; expected a header row with " + columns_wanted);
  const auto header = SplitCsvLine(line);
  std::string missing;
  std::vector<int> columns = FindColumns(header, names, &missing);
  std::vector<std::string> used = names;
  // A named model's controls in a file of an earlier ddpd (or typed by hand) as u1..um.
  const std::vector<std::string> numbered = NumberedNames("u", control_dim);
  if (columns.empty() && control_dim > 0 && names != numbered) {
    columns = FindColumns(header, numbered, nullptr);
    used = numbered;
  }
  if (columns.empty() && control_dim > 0)
    throw fail(1, 0,
               "expected a header with columns " + columns_wanted +
                   " (m = " + std::to_string(control_dim) + "), found no column '" + missing +
                   "' in " + Quoted(line));
  Matrix controls(control_dim, horizon);
  int row = 0, line_number = 1;
  std::vector<int> starts;
  while (row < horizon && std::getline(in, line)) {
    ++line_number;
    if (line.empty() || line == "\r") continue;
    const auto fields = SplitCsvLine(line, &starts);
    bool empty_controls = true;
    for (int c : columns)
      empty_controls =
          empty_controls && (c >= static_cast<int>(fields.size()) || fields[c].empty());
    if (empty_controls) continue;  // the final state row of a trajectory.csv has no control
    for (int c = 0; c < control_dim; ++c) {
      const int col = columns[c];
      double value = 0;
      const bool present = col < static_cast<int>(fields.size());
      const std::string text = present ? fields[col] : "";
      if (!ReadFiniteNumber(text.data(), text.data() + text.size(), value))
        throw fail(
            line_number, present ? starts[col] : static_cast<int>(line.size()) + 1,
            "column " + used[c] + ": expected a finite number, found " +
                (present ? Quoted(text)
                         : "no field (the row has " + std::to_string(fields.size()) + " fields)"));
      controls(c, row) = value;
    }
    ++row;
  }
  if (row < horizon && !use.rows_reason.empty())
    throw fail(line_number, 0,
               "expected " + std::to_string(horizon) + " rows (" + use.rows_reason + "), found " +
                   std::to_string(row));
  if (row < horizon)
    throw fail(line_number, 0,
               "expected " + std::to_string(horizon) + " control rows (horizon" +
                   (horizon_location.empty() ? "" : " at " + horizon_location) + "), found " +
                   std::to_string(row));
  return controls;
}

}  // namespace ddpd::io
