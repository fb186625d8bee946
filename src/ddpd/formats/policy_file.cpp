// SPDX-License-Identifier: BSD-3-Clause
#include "ddpd/formats/policy_file.hpp"

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <vector>

#include "ddpd/config/config_error.hpp"
#include "ddpd/config/registry/model_types/rnn.hpp"
#include "ddpd/formats/input_file.hpp"
#include "ddpd/formats/json_reader.hpp"
#include "ddpd/formats/number_format.hpp"

namespace ddpd::io {
namespace {

using nlohmann::json;

// Short description of a JSON value for "found ..." in messages.
std::string Describe(const json& v) {
  if (v.is_array())
    return "a list of " + std::to_string(v.size()) + (v.size() == 1 ? " entry" : " entries");
  if (v.is_object()) return "an object";
  return Excerpt(v.dump());  // a string may be huge, or hold control characters
}

class PolicyReader {
 public:
  // document: once parsed, errors name the line and column of the value at fault.
  explicit PolicyReader(std::string path, const JsonDocument* document = nullptr)
      : path_(std::move(path)), document_(document) {}

  [[noreturn]] void Fail(const std::string& key, const std::string& message) const {
    throw ConfigError({{document_ ? document_->Locate(key) : path_, key, message}});
  }
  const json& At(const json& node, const std::string& key, const std::string& path) const {
    if (!node.is_object() || !node.contains(key))
      Fail(path, "missing (is this a ddpd solve result.json?)");
    return node.at(key);
  }
  double Number(const json& node, const std::string& path) const {
    if (!node.is_number() || !std::isfinite(node.get<double>()))
      Fail(path, "expected a finite number, found " + Describe(node));
    return node.get<double>();
  }
  // rows x cols matrix from a list of `rows` lists of `cols` numbers (cols -1: any).
  Matrix Rows(const json& node, const std::string& path, int rows, int cols) const {
    if (!node.is_array() || (rows >= 0 && static_cast<int>(node.size()) != rows))
      Fail(path, "expected a list of " + std::to_string(rows) + " rows, found " + Describe(node));
    // Every row's length is checked before the matrix is allocated, so that its size is that
    // of numbers present in the file, never just a declared dimension.
    for (size_t r = 0; r < node.size(); ++r)
      if (!node[r].is_array() || static_cast<int>(node[r].size()) != cols)
        Fail(path + "[" + std::to_string(r) + "]",
             "expected a list of " + std::to_string(cols) + " numbers, found " + Describe(node[r]));
    Matrix out(static_cast<Eigen::Index>(node.size()), cols);
    for (size_t r = 0; r < node.size(); ++r) {
      const json& row = node[r];
      const std::string at = path + "[" + std::to_string(r) + "]";
      for (int c = 0; c < cols; ++c)
        out(static_cast<Eigen::Index>(r), c) = Number(row[c], at + "[" + std::to_string(c) + "]");
    }
    return out;
  }

 private:
  std::string path_;
  const JsonDocument* document_;
};

// 64-bit FNV-1a over the little-endian bytes of integers and of doubles' bit patterns.
class Digest {
 public:
  void Add(uint64_t bits) {
    for (int b = 0; b < 8; ++b) {
      hash_ ^= (bits >> (8 * b)) & 0xffu;
      hash_ *= 0x100000001b3ull;
    }
  }
  void Add(const double* values, Eigen::Index count) {
    for (Eigen::Index i = 0; i < count; ++i) {
      uint64_t bits;
      std::memcpy(&bits, values + i, sizeof bits);
      Add(bits);
    }
  }
  std::string Hex() const {
    char text[17];
    std::snprintf(text, sizeof text, "%016llx", static_cast<unsigned long long>(hash_));
    return std::string("fnv1a64:") + text;
  }

 private:
  uint64_t hash_ = 0xcbf29ce484222325ull;
};

std::string WeightsDigest(const RnnWeights& w) {
  Digest d;
  for (const int size : {w.delay_steps, w.state_dim, w.visible_dim, w.control_dim})
    d.Add(static_cast<uint64_t>(static_cast<int64_t>(size)));
  const auto add = [&d](const auto& m) {
    d.Add(static_cast<uint64_t>(m.rows()));
    d.Add(static_cast<uint64_t>(m.cols()));
    d.Add(m.data(), m.size());
  };
  for (const Matrix& m : w.lag_weights) add(m);
  for (const Vector& b : w.lag_biases) add(b);
  add(w.input_weight);
  add(w.input_bias);
  return d.Hex();
}

// A fingerprint value as a message shows it: strings bare, the rest as compact JSON.
std::string Shown(const json& v) {
  if (v.is_null()) return "(none)";
  if (v.is_number_float()) {  // as every output writes it: 2, not 2.0
    std::string text;
    AppendNumber(text, v.get<double>());
    return text;
  }
  return v.is_string() ? v.get<std::string>() : v.dump();
}

}  // namespace

nlohmann::json ModelFingerprint(const ModelConfig& model) {
  // The resolved section (config.model) holds only the config's keys; k, and a network's sizes
  // and observation, are derived (ModelDerivedJson, result.json's problem) and define the
  // dynamics too. The delay in seconds does not (it is k dt), unless it lies between slots.
  json fingerprint = ToJson(model);
  const json derived = ModelDerivedJson(model);
  if (!HasFractionalDelay(model)) fingerprint.erase("delay");
  fingerprint["delay_steps"] = derived.at("delay_steps");
  if (const auto* network = model.As<RnnModelSpec>()) {
    fingerprint.erase("weights");
    fingerprint["weights_digest"] = WeightsDigest(network->weights);
    for (const char* key : {"state_dim", "visible_dim", "control_dim", "observation"})
      if (derived.contains(key)) fingerprint[key] = derived.at(key);
    if (fingerprint.contains("observation")) fingerprint["observation"].erase("plant");
  }
  return fingerprint;
}

std::vector<ModelDifference> ModelDifferences(const nlohmann::json& policy_model,
                                              const nlohmann::json& config_model) {
  std::vector<ModelDifference> out;
  const auto at = [](const json& object, const std::string& key) {
    return object.is_object() && object.contains(key) ? object.at(key) : json();
  };
  std::map<std::string, int> keys;  // sorted: the order of the messages
  for (const json* side : {&policy_model, &config_model})
    if (side->is_object())
      for (auto it = side->begin(); it != side->end(); ++it) keys[it.key()];
  // Named entries (a parameter, a state's equation, the observation's kind) one by one.
  const std::map<std::string, std::string> named = {
      {"parameters", "parameter "}, {"equations", "equation "}, {"observation", "observation "}};
  // Another type: its own keys would only repeat that. Other state names: so would the
  // equations, which are keyed by them.
  const bool other_type = at(policy_model, "type") != at(config_model, "type");
  const bool other_states = at(policy_model, "states") != at(config_model, "states");
  for (const auto& [key, unused] : keys) {
    const json a = at(policy_model, key), b = at(config_model, key);
    if (a == b || (other_type && key != "type") || (other_states && key == "equations")) continue;
    const char* is = key == "equations" ? ": " : " = ";
    const auto kind = named.find(key);
    if (kind != named.end() && (a.is_object() || a.is_null()) && (b.is_object() || b.is_null())) {
      std::map<std::string, int> names;
      for (const json* side : {&a, &b})
        if (side->is_object())
          for (auto it = side->begin(); it != side->end(); ++it) names[it.key()];
      for (const auto& [name, unused_name] : names)
        if (at(a, name) != at(b, name))
          out.push_back(
              {kind->second + name + is + Shown(at(a, name)), name + is + Shown(at(b, name))});
      continue;
    }
    out.push_back({key + " = " + Shown(a), key + " = " + Shown(b)});
  }
  return out;
}

PolicyFile LoadPolicyFile(const std::string& path) {
  // A directory opens as a stream, then fails inside the JSON parser with an I/O exception.
  // Nor a FIFO or a device (/dev/zero would be read until memory runs out), nor above the cap.
  const InputText input = ReadInputText(path, "a result.json written by ddpd solve", "policy file");
  if (!input.error.empty()) PolicyReader(path).Fail("--policy", input.error);
  return ParsePolicyText(input.text, path);
}

PolicyFile ParsePolicyText(const std::string& text, const std::string& path) {
  // Syntax errors and repeated keys are rejected here, at FILE:LINE:COLUMN.
  const JsonDocument document = ParseJsonDocument(text, path);
  const PolicyReader reader(path, &document);
  const json& root = document.root;
  const json& problem = reader.At(root, "problem", "problem");
  auto integer = [&](const char* key) {
    const json& v = reader.At(problem, key, std::string("problem.") + key);
    // Bounded so that no size product below overflows an int (every size is also checked
    // against the lists the file holds before anything is allocated for it).
    if (!v.is_number_integer() || v.get<long long>() < 0 || v.get<long long>() > 100'000'000)
      reader.Fail(std::string("problem.") + key,
                  "expected an integer in 0..100000000, found " + Describe(v));
    return static_cast<int>(v.get<long long>());
  };
  const int n = integer("state_dim"), m = integer("control_dim"), k = integer("delay_steps"),
            N = integer("horizon");
  for (const auto& [key, value] :
       {std::pair<const char*, int>{"state_dim", n}, {"control_dim", m}, {"horizon", N}})
    if (value < 1) reader.Fail(std::string("problem.") + key, "expected an integer >= 1, found 0");
  PolicyFile file;
  file.path = path;
  for (const char* key : {"state_dim", "control_dim", "delay_steps", "horizon", "dt"})
    file.locations[std::string("problem.") + key] = document.Locate(std::string("problem.") + key);
  file.delay_steps = k;
  file.dt = reader.Number(reader.At(problem, "dt", "problem.dt"), "problem.dt");
  const json& summary = reader.At(root, "summary", "summary");
  file.final_cost =
      reader.Number(reader.At(summary, "final_cost", "summary.final_cost"), "summary.final_cost");
  file.status = reader.At(summary, "status", "summary.status").is_string()
                    ? reader.At(summary, "status", "summary.status").get<std::string>()
                    : "";
  const json& trajectory = reader.At(root, "trajectory", "trajectory");
  file.policy.nominal_states =
      reader.Rows(reader.At(trajectory, "x", "trajectory.x"), "trajectory.x", N + 1, n).transpose();
  file.policy.nominal_controls =
      reader.Rows(reader.At(trajectory, "u", "trajectory.u"), "trajectory.u", N, m).transpose();
  const json& policy = reader.At(root, "policy", "policy");
  if (policy.is_object() && policy.contains("model")) {
    if (!policy.at("model").is_object())
      reader.Fail("policy.model", "expected the model's fingerprint (an object), found " +
                                      Describe(policy.at("model")));
    file.model = policy.at("model");
    file.locations["policy.model"] = document.Locate("policy.model");
  }
  // The format version: none in a file of version 1.
  if (policy.is_object() && policy.contains("version")) {
    const json& v = policy.at("version");
    if (!v.is_number_integer() || v.get<long long>() < 1 ||
        v.get<long long>() > kPolicyFormatVersion)
      reader.Fail("policy.version", "expected 1 or " + std::to_string(kPolicyFormatVersion) +
                                        " (the policy versions this ddpd reads), found " +
                                        Describe(v));
    file.version = static_cast<int>(v.get<long long>());
  }
  // Version 2: the carried past controls, each a state after the model's n (formats header).
  Vector before_start;
  if (file.version >= 2) {
    const json& past = reader.At(policy, "past_controls", "policy.past_controls");
    const json& controls = reader.At(past, "controls", "policy.past_controls.controls");
    if (!controls.is_array() || controls.empty() || static_cast<int>(controls.size()) > m)
      reader.Fail("policy.past_controls.controls",
                  "expected a list of 1.." + std::to_string(m) +
                      " control indices (problem.control_dim = " + std::to_string(m) + "), found " +
                      Describe(controls));
    for (size_t h = 0; h < controls.size(); ++h) {
      const json& c = controls[h];
      const long long previous = h == 0 ? -1 : file.past_controls.back();
      if (!c.is_number_integer() || c.get<long long>() <= previous || c.get<long long>() >= m)
        reader.Fail("policy.past_controls.controls[" + std::to_string(h) + "]",
                    "expected a control index in " + std::to_string(previous + 1) + ".." +
                        std::to_string(m - 1) + " (ascending, 0-based), found " + Describe(c));
      file.past_controls.push_back(static_cast<int>(c.get<long long>()));
    }
    const int H = static_cast<int>(file.past_controls.size());
    const std::string at = "policy.past_controls.last_before_start";
    const json& last = reader.At(past, "last_before_start", at);
    if (!last.is_array() || static_cast<int>(last.size()) != H)
      reader.Fail(at, "expected a list of " + std::to_string(H) + " numbers (u_{-1} of each " +
                          "past control), found " + Describe(last));
    before_start.resize(H);
    for (int h = 0; h < H; ++h)
      before_start[h] = reader.Number(last[h], at + "[" + std::to_string(h) + "]");
  }
  const int H = static_cast<int>(file.past_controls.size()), n_full = n + H;
  if (H > 0) {  // p_0 = u_{-1}, p_t = ubar_{t-1}: the nominal of the carried controls
    Matrix states(n_full, N + 1);
    states.topRows(n) = file.policy.nominal_states;
    for (int h = 0; h < H; ++h) {
      states(n + h, 0) = before_start[h];
      states.row(n + h).tail(N) = file.policy.nominal_controls.row(file.past_controls[h]);
    }
    file.policy.nominal_states = std::move(states);
  }
  // gains[i][j] (m x n) and, in version 2, past_control_gains[i][j] (m x H): K_j(i)'s columns.
  const auto read_blocks = [&](const std::string& key) {
    const json& gains = reader.At(policy, key, "policy." + key);
    if (!gains.is_array() || static_cast<int>(gains.size()) != N)
      reader.Fail("policy." + key, "expected a list of horizon = " + std::to_string(N) +
                                       " steps, found " + Describe(gains));
    // Every step's block count first: k comes from the file and sizes the allocation below.
    for (int i = 0; i < N; ++i)
      if (!gains[i].is_array() || static_cast<int>(gains[i].size()) != k + 1)
        reader.Fail("policy." + key + "[" + std::to_string(i) + "]",
                    "expected k+1 = " + std::to_string(k + 1) +
                        " gain blocks (problem.delay_steps = " + std::to_string(k) + "), found " +
                        Describe(gains[i]));
    return &gains;
  };
  const json& gains = *read_blocks("gains");
  const json* past_gains = H > 0 ? read_blocks("past_control_gains") : nullptr;
  // Each K(i) (m x n(k+1)) is allocated only after its k+1 blocks were read: declared sizes
  // alone once made a 200-byte file allocate gigabytes.
  file.policy.gains.reserve(N);
  std::vector<Matrix> blocks, past_blocks;
  for (int i = 0; i < N; ++i) {
    const std::string at = "policy.gains[" + std::to_string(i) + "]";
    const std::string past_at = "policy.past_control_gains[" + std::to_string(i) + "]";
    blocks.clear();
    past_blocks.clear();
    for (int j = 0; j <= k; ++j) {
      blocks.push_back(reader.Rows(gains[i][j], at + "[" + std::to_string(j) + "]", m, n));
      if (past_gains)
        past_blocks.push_back(
            reader.Rows((*past_gains)[i][j], past_at + "[" + std::to_string(j) + "]", m, H));
    }
    Matrix& K = file.policy.gains.emplace_back(m, static_cast<Eigen::Index>(n_full) * (k + 1));
    for (int j = 0; j <= k; ++j) {
      K.middleCols(static_cast<Eigen::Index>(j) * n_full, n) = blocks[j];
      if (past_gains) K.middleCols(static_cast<Eigen::Index>(j) * n_full + n, H) = past_blocks[j];
    }
  }
  return file;
}

}  // namespace ddpd::io
