// SPDX-License-Identifier: BSD-3-Clause
#include "ddpd/formats/rnn_weights_file.hpp"

#include <sys/stat.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <stdexcept>
#include <vector>

#include "ddpd/config/config_error.hpp"
#include "ddpd/formats/input_file.hpp"
#include "ddpd/formats/json_reader.hpp"
#include "ddpd/output/deferred_signals.hpp"
#include "ddpd/output/output_file.hpp"

namespace ddpd::io {
namespace {

using nlohmann::json;

// Limits that keep every size product ((k+1) n^2, n m) far from overflow and refuse absurd
// files before anything is allocated for them.
constexpr long long kMaxDelaySteps = 100'000;
constexpr long long kMaxStateDim = 100'000;
constexpr long long kMaxControlDim = 10'000;

// Short description of a JSON value for "found ..." in messages.
std::string Describe(const json& v) {
  switch (v.type()) {
    case json::value_t::null:
      return "null";
    case json::value_t::boolean:
      return std::string("the boolean ") + (v.get<bool>() ? "true" : "false");
    case json::value_t::string:
      return "the string " + Excerpt(v.dump());  // may be huge, or hold control characters
    case json::value_t::array:
      return "a list of " + std::to_string(v.size()) + (v.size() == 1 ? " entry" : " entries");
    case json::value_t::object:
      return "an object";
    case json::value_t::number_float:
    case json::value_t::number_integer:
    case json::value_t::number_unsigned:
      return "the number " + v.dump();
    default:
      return "a value of another kind";
  }
}

// Checked access to the parsed document; every failure throws a ConfigError naming the file,
// the key path and what is wrong.
class WeightsReader {
 public:
  // document: once parsed, errors name the line and column of the value at fault.
  explicit WeightsReader(std::string path, const JsonDocument* document = nullptr)
      : path_(std::move(path)), document_(document) {}

  [[noreturn]] void Fail(const std::string& key, const std::string& message) const {
    throw ConfigError({{document_ ? document_->Locate(key) : path_, key, message}});
  }

  // object[key]; path names it in the message (default: key itself, for top-level keys).
  const json& Required(const json& object, const std::string& key,
                       const std::string& path = "") const {
    if (!object.contains(key)) Fail(path.empty() ? key : path, "missing required key");
    return object.at(key);
  }

  long long Integer(const json& object, const std::string& key, long long lo, long long hi) const {
    const json& v = Required(object, key);
    if (!v.is_number_integer()) Fail(key, "expected an integer, found " + Describe(v));
    const long long value = v.get<long long>();
    if (value < lo || value > hi)
      Fail(key, "expected an integer in " + std::to_string(lo) + ".." + std::to_string(hi) +
                    ", found " + std::to_string(value));
    return value;
  }

  std::string Exact(const json& object, const std::string& key, const std::string& expected) const {
    const json& v = Required(object, key);
    if (!v.is_string() || v.get<std::string>() != expected)
      Fail(key, "expected the string \"" + expected + "\", found " + Describe(v));
    return expected;
  }

  double Number(const json& v, const std::string& key) const {
    if (!v.is_number()) Fail(key, "expected a finite number, found " + Describe(v));
    const double value = v.get<double>();
    if (!std::isfinite(value)) Fail(key, "expected a finite number, found " + Describe(v));
    return value;
  }

  Vector List(const json& v, const std::string& key, int size) const {
    if (!v.is_array() || static_cast<long long>(v.size()) != size)
      Fail(key, "expected a list of " + std::to_string(size) + " numbers, found " + Describe(v));
    Vector out(size);
    for (int e = 0; e < size; ++e) out[e] = Number(v[e], key + "[" + std::to_string(e) + "]");
    return out;
  }

  // rows x cols from a list of `rows` lists of `cols` numbers.
  Matrix Rows(const json& v, const std::string& key, int rows, int cols) const {
    if (!v.is_array() || static_cast<long long>(v.size()) != rows)
      Fail(key, "expected a " + std::to_string(rows) + " x " + std::to_string(cols) +
                    " matrix as a list of " + std::to_string(rows) + " rows, found " + Describe(v));
    // Every row's length is checked before the matrix is allocated, so that its size is that of
    // numbers present in the file: a 60 kB file of empty rows declaring state_dim = 20000 made
    // a 3.2 GB allocation (for 100000, 80 GB: exit 1 on bad_alloc).
    for (int r = 0; r < rows; ++r)
      if (!v[r].is_array() || static_cast<long long>(v[r].size()) != cols)
        Fail(key + "[" + std::to_string(r) + "]",
             "expected a list of " + std::to_string(cols) + " numbers, found " + Describe(v[r]));
    Matrix out(rows, cols);
    for (int r = 0; r < rows; ++r)
      out.row(r) = List(v[r], key + "[" + std::to_string(r) + "]", cols).transpose();
    return out;
  }

 private:
  std::string path_;
  const JsonDocument* document_;
};

const std::set<std::string>& TopLevelKeys() {
  static const std::set<std::string> keys = {
      "format",       "version",    "delay_steps", "state_dim",   "visible_dim",
      "control_dim",  "activation", "dt",          "lag_weights", "lag_biases",
      "input_weight", "input_bias", "observation", "training"};
  return keys;
}

const std::vector<std::string>& ObservationKinds() {
  static const std::vector<std::string> kinds = {"pendulum", "cartpole_positions", "expressions",
                                                 "state", "none"};
  return kinds;
}
bool IsObservationKind(const std::string& kind) {
  for (const std::string& k : ObservationKinds())
    if (k == kind) return true;
  return false;
}
std::string ObservationKindList() {
  std::string list;
  for (const std::string& k : ObservationKinds()) list += (list.empty() ? "\"" : ", \"") + k + "\"";
  return list;
}

std::string ReadText(const WeightsReader& reader, const std::string& path) {
  InputText input = ReadInputText(path, "a ddpd weights file (JSON)", "weights file");
  if (!input.error.empty()) reader.Fail("", input.error);
  return std::move(input.text);
}

// ---------------------------------------------------------------------------------------------
// Writing: rows of a matrix on one line each, keys in the documented order.

std::string NumberText(double v) { return json(v).dump(); }  // shortest round-trip form

std::string ListText(const double* values, Eigen::Index size, Eigen::Index stride = 1) {
  std::string text = "[";
  for (Eigen::Index e = 0; e < size; ++e) text += (e ? ", " : "") + NumberText(values[e * stride]);
  return text + "]";
}

std::string VectorText(const Vector& v) { return ListText(v.data(), v.size()); }

std::string MatrixText(const Matrix& a, const std::string& indent) {
  std::string text = "[";
  for (Eigen::Index r = 0; r < a.rows(); ++r)
    text += std::string(r ? ",\n" + indent + " " : "") + ListText(a.data() + r, a.cols(), a.rows());
  return text + "]";
}

// A pretty-printed JSON value whose continuation lines are shifted by indent.
std::string Indented(const json& value, const std::string& indent) {
  const std::string text = value.dump(2);
  std::string out;
  for (char c : text) {
    out += c;
    if (c == '\n') out += indent;
  }
  return out;
}

// The weights files being read on this thread, outermost first (WeightsFileNesting).
struct NestedWeightsFile {
  std::string path;
  bool known;  // stat succeeded: device and inode identify the file
  dev_t device;
  ino_t inode;
};
thread_local std::vector<NestedWeightsFile> nested_weights_files;

}  // namespace

WeightsFileNesting::WeightsFileNesting(const std::string& path) {
  struct stat info {};
  NestedWeightsFile entry{path, ::stat(path.c_str(), &info) == 0, info.st_dev, info.st_ino};
  std::vector<NestedWeightsFile>& stack = nested_weights_files;
  const auto same = [&](const NestedWeightsFile& other) {
    return entry.known && other.known ? entry.device == other.device && entry.inode == other.inode
                                      : entry.path == other.path;
  };
  std::size_t cycle_start = stack.size();
  for (std::size_t i = 0; i < stack.size() && cycle_start == stack.size(); ++i)
    if (same(stack[i])) cycle_start = i;
  const auto chain = [&](std::size_t from) {
    std::string text;
    for (std::size_t i = from; i < stack.size(); ++i) text += stack[i].path + " -> ";
    return text + path;
  };
  if (cycle_start < stack.size()) {
    error_ =
        "expected a plant that is not the network itself, found a cycle of weights files, each "
        "recording the "
        "next as its plant (observation.plant): " +
        chain(cycle_start);
    return;
  }
  if (stack.size() >= static_cast<std::size_t>(kMaxWeightsFileNesting)) {
    error_ =
        "expected at most " + std::to_string(kMaxWeightsFileNesting) +
        " weights files nested through their recorded plants (observation.plant), found more: " +
        chain(0);
    return;
  }
  stack.push_back(std::move(entry));
  entered_ = true;
}

WeightsFileNesting::~WeightsFileNesting() {
  if (entered_) nested_weights_files.pop_back();
}

RnnWeightsFile LoadRnnWeightsFile(const std::string& path) {
  return ParseRnnWeightsText(ReadText(WeightsReader(path), path), path);
}

RnnWeightsFile ParseRnnWeightsText(const std::string& text, const std::string& path) {
  if (text.find_first_not_of(" \t\r\n") == std::string::npos)
    WeightsReader(path).Fail("", "the file is empty; expected a JSON object with \"format\": \"" +
                                     std::string(kRnnWeightsFormat) + "\"");
  // Syntax errors and repeated keys are rejected here, at FILE:LINE:COLUMN.
  const JsonDocument document = ParseJsonDocument(text, path);
  const WeightsReader reader(path, &document);
  const json& root = document.root;
  if (!root.is_object())
    reader.Fail("", "expected a JSON object with \"format\": \"" + std::string(kRnnWeightsFormat) +
                        "\", found " + Describe(root));
  for (const auto& [key, value] : root.items()) {
    (void)value;
    if (!TopLevelKeys().count(key)) {
      std::string valid;
      for (const auto& k : TopLevelKeys()) valid += (valid.empty() ? "" : ", ") + k;
      std::string close = ClosestMatch(key, {TopLevelKeys().begin(), TopLevelKeys().end()});
      reader.Fail(key, "unknown key" + (close.empty() ? "" : "; did you mean '" + close + "'?") +
                           " (valid keys: " + valid + ")");
    }
  }
  // Identity first: a file of another kind is reported as such, not as a list of missing keys.
  reader.Exact(root, "format", kRnnWeightsFormat);
  {
    const json& version = reader.Required(root, "version");
    if (!version.is_number_integer() || version.get<long long>() != kRnnWeightsVersion)
      reader.Fail("version", "expected version " + std::to_string(kRnnWeightsVersion) +
                                 " (the only one this ddpd reads), found " + Describe(version));
  }

  RnnWeightsFile file;
  RnnWeights& w = file.weights;
  w.delay_steps = static_cast<int>(reader.Integer(root, "delay_steps", 0, kMaxDelaySteps));
  w.state_dim = static_cast<int>(reader.Integer(root, "state_dim", 1, kMaxStateDim));
  w.visible_dim = static_cast<int>(reader.Integer(root, "visible_dim", 1, w.state_dim));
  w.control_dim = static_cast<int>(reader.Integer(root, "control_dim", 1, kMaxControlDim));
  reader.Exact(root, "activation", "tanh");
  const int n = w.state_dim, m = w.control_dim, blocks = w.delay_steps + 1;

  if (root.contains("dt")) {
    file.dt = reader.Number(root.at("dt"), "dt");
    if (!(file.dt > 0))
      reader.Fail("dt", "expected a time step > 0 (seconds), found " + root.at("dt").dump());
  }

  for (const char* key : {"lag_weights", "lag_biases"}) {
    const json& list = reader.Required(root, key);
    if (!list.is_array() || static_cast<int>(list.size()) != blocks)
      reader.Fail(key, "expected k+1 = " + std::to_string(blocks) + " entries (delay_steps = " +
                           std::to_string(w.delay_steps) + "), found " + Describe(list));
  }
  const json& lag_weights = root.at("lag_weights");
  const json& lag_biases = root.at("lag_biases");
  for (int j = 0; j < blocks; ++j) {
    const std::string index = "[" + std::to_string(j) + "]";
    w.lag_weights.push_back(reader.Rows(lag_weights[j], "lag_weights" + index, n, n));
    w.lag_biases.push_back(reader.List(lag_biases[j], "lag_biases" + index, n));
  }
  w.input_weight = reader.Rows(reader.Required(root, "input_weight"), "input_weight", n, m);
  w.input_bias = reader.List(reader.Required(root, "input_bias"), "input_bias", n);

  const json& observation = reader.Required(root, "observation");
  if (!observation.is_object())
    reader.Fail("observation", "expected an object with \"kind\", found " + Describe(observation));
  {
    const json& kind = reader.Required(observation, "kind", "observation.kind");
    if (!kind.is_string() || !IsObservationKind(kind.get<std::string>()))
      reader.Fail("observation.kind",
                  "expected one of " + ObservationKindList() + ", found " + Describe(kind));
    file.observation_kind = kind.get<std::string>();
  }
  file.observation_extra = json::object();
  for (const auto& [key, value] : observation.items())
    if (key != "kind" && !(file.observation_kind == "pendulum" && key == "scale"))
      file.observation_extra[key] = value;
  if (file.observation_kind == "pendulum") {
    if (!observation.contains("scale"))
      reader.Fail("observation.scale",
                  "missing required key (the pendulum observation is "
                  "scale (sin theta, -cos theta))");
    file.observation_scale = reader.Number(observation.at("scale"), "observation.scale");
    if (!(file.observation_scale > 0))
      reader.Fail("observation.scale",
                  "expected a number > 0, found " + observation.at("scale").dump());
    if (w.visible_dim != 2)
      reader.Fail("visible_dim",
                  "the pendulum observation has 2 visible coordinates, found visible_dim = " +
                      std::to_string(w.visible_dim));
  }

  if (file.observation_kind != "pendulum" && file.observation_kind != "none") {
    // The map is the plant's own or written over its states: the plant must be recorded.
    const json& plant = reader.Required(observation, "plant", "observation.plant");
    if (!plant.is_object() || !plant.contains("type") || !plant.at("type").is_string())
      reader.Fail(
          "observation.plant",
          "expected the plant's model section (an object with \"type\"), found " + Describe(plant));
  }
  if (file.observation_kind == "expressions") {
    const json& list = reader.Required(observation, "expressions", "observation.expressions");
    if (!list.is_array() || static_cast<int>(list.size()) != w.visible_dim)
      reader.Fail("observation.expressions",
                  "expected a list of visible_dim = " + std::to_string(w.visible_dim) +
                      " expressions, found " + Describe(list));
    for (std::size_t i = 0; i < list.size(); ++i)
      if (!list[i].is_string())
        reader.Fail("observation.expressions[" + std::to_string(i) + "]",
                    "expected a string, found " + Describe(list[i]));
  }
  if (file.observation_kind == "cartpole_positions" && w.visible_dim != 3)
    reader.Fail(
        "visible_dim",
        "the cartpole_positions observation has 3 visible coordinates, found visible_dim = " +
            std::to_string(w.visible_dim));

  const json& training = reader.Required(root, "training");
  if (!training.is_object())
    reader.Fail("training", "expected an object (a free-form record), found " + Describe(training));
  file.training = training;

  // Everything was checked above; this guards against the two checks drifting apart.
  if (const std::string why = w.Validate(); !why.empty()) reader.Fail("", why);
  return file;
}

json RnnWeightsToJson(const RnnWeightsFile& file) {
  const RnnWeights& w = file.weights;
  if (const std::string why = w.Validate(); !why.empty())
    throw std::invalid_argument("RnnWeightsToJson: invalid weights: " + why);
  json root = {{"format", kRnnWeightsFormat},  {"version", kRnnWeightsVersion},
               {"delay_steps", w.delay_steps}, {"state_dim", w.state_dim},
               {"visible_dim", w.visible_dim}, {"control_dim", w.control_dim},
               {"activation", "tanh"}};
  if (file.dt != 0) {
    if (!(file.dt > 0) || !std::isfinite(file.dt))
      throw std::invalid_argument(
          "RnnWeightsToJson: dt must be > 0 and finite (or 0: not recorded)");
    root["dt"] = file.dt;
  }
  auto rows_of = [](const Matrix& a) {
    json rows = json::array();
    for (Eigen::Index r = 0; r < a.rows(); ++r) {
      json row = json::array();
      for (Eigen::Index c = 0; c < a.cols(); ++c) row.push_back(a(r, c));
      rows.push_back(row);
    }
    return rows;
  };
  auto list_of = [](const Vector& v) {
    return json(std::vector<double>(v.data(), v.data() + v.size()));
  };
  json lag_weights = json::array(), lag_biases = json::array();
  for (int j = 0; j <= w.delay_steps; ++j) {
    lag_weights.push_back(rows_of(w.lag_weights[j]));
    lag_biases.push_back(list_of(w.lag_biases[j]));
  }
  root["lag_weights"] = lag_weights;
  root["lag_biases"] = lag_biases;
  root["input_weight"] = rows_of(w.input_weight);
  root["input_bias"] = list_of(w.input_bias);

  if (!IsObservationKind(file.observation_kind))
    throw std::invalid_argument("RnnWeightsToJson: observation kind must be one of " +
                                ObservationKindList());
  if (file.observation_kind != "pendulum" && file.observation_kind != "none" &&
      !(file.observation_extra.is_object() && file.observation_extra.contains("plant")))
    throw std::invalid_argument("RnnWeightsToJson: the " + file.observation_kind +
                                " observation needs its plant");
  if (!file.observation_extra.is_object() || file.observation_extra.contains("kind") ||
      (file.observation_kind == "pendulum" && file.observation_extra.contains("scale")))
    throw std::invalid_argument(
        "RnnWeightsToJson: observation_extra must be an object without kind (or scale, for "
        "pendulum)");
  json observation = file.observation_extra;
  observation["kind"] = file.observation_kind;
  if (file.observation_kind == "pendulum") {
    if (!(file.observation_scale > 0) || !std::isfinite(file.observation_scale))
      throw std::invalid_argument("RnnWeightsToJson: observation scale must be > 0 and finite");
    if (w.visible_dim != 2)
      throw std::invalid_argument(
          "RnnWeightsToJson: the pendulum observation needs visible_dim = 2");
    observation["scale"] = file.observation_scale;
  }
  root["observation"] = observation;
  if (!file.training.is_object() && !file.training.is_null())
    throw std::invalid_argument("RnnWeightsToJson: training must be an object");
  root["training"] = file.training.is_null() ? json::object() : file.training;
  return root;
}

bool LooksLikeWeightsFile(const std::string& prefix) {
  // The writer puts "format" first; another JSON writer may not, so the whole prefix is searched.
  const std::size_t start = prefix.find_first_not_of(" \t\r\n");
  if (start == std::string::npos || prefix[start] != '{') return false;
  for (std::size_t at = prefix.find("\"format\""); at != std::string::npos;
       at = prefix.find("\"format\"", at + 1)) {
    std::size_t value = prefix.find_first_not_of(" \t\r\n", at + 8);
    if (value == std::string::npos || prefix[value] != ':') continue;
    value = prefix.find_first_not_of(" \t\r\n", value + 1);
    if (value != std::string::npos && prefix.compare(value, 18, "\"ddpd-delayed-rnn\"") == 0)
      return true;
  }
  return false;
}

std::string CheckWeightsOutputPath(const std::string& path, const std::vector<InputFile>& inputs) {
  return CheckOutputFile(path, LooksLikeWeightsFile, "a ddpd weights file", inputs);
}

void SaveRnnWeightsFile(const std::string& path, const RnnWeightsFile& file) {
  const json root = RnnWeightsToJson(file);  // checks the contents
  const RnnWeights& w = file.weights;
  // Hand-laid text: the documented key order, one matrix row per line (a 32-unit network is
  // then a few hundred lines, not one number per line). Every number goes through nlohmann's
  // shortest round-trip formatting, so loading gives back the same doubles bit for bit.
  std::string text = "{\n";
  auto add = [&](const std::string& key, const std::string& value, bool last = false) {
    text += "  " + json(key).dump() + ": " + value + (last ? "\n" : ",\n");
  };
  for (const char* key : {"format", "version", "delay_steps", "state_dim", "visible_dim",
                          "control_dim", "activation", "dt"})
    if (root.contains(key)) add(key, root.at(key).dump());
  std::string lag_weights = "[", lag_biases = "[";
  for (int j = 0; j <= w.delay_steps; ++j) {
    lag_weights += std::string(j ? ",\n    " : "\n    ") + MatrixText(w.lag_weights[j], "    ");
    lag_biases += std::string(j ? ",\n    " : "\n    ") + VectorText(w.lag_biases[j]);
  }
  add("lag_weights", lag_weights + "\n  ]");
  add("lag_biases", lag_biases + "\n  ]");
  add("input_weight", MatrixText(w.input_weight, "  "));
  add("input_bias", VectorText(w.input_bias));
  add("observation", Indented(root.at("observation"), "  "));
  add("training", Indented(root.at("training"), "  "), /*last=*/true);
  text += "}\n";

  // Write aside, then rename over the target (under the directory's lock, after checking again
  // that the target is still absent or a weights file): readers see the old file or the new
  // one, never a partial one, and a file created at the path meanwhile is never replaced.
  WriteFileAtomically(path, text, [&] { return CheckWeightsOutputPath(path); });
}

}  // namespace ddpd::io
