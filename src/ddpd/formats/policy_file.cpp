// SPDX-License-Identifier: BSD-3-Clause
#include "ddpd/formats/policy_file.hpp"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <vector>

#include "ddpd/config/config_error.hpp"
#include "ddpd/formats/input_file.hpp"
#include "ddpd/formats/json_reader.hpp"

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

}  // namespace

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
  const json& gains = reader.At(reader.At(root, "policy", "policy"), "gains", "policy.gains");
  if (!gains.is_array() || static_cast<int>(gains.size()) != N)
    reader.Fail("policy.gains", "expected a list of horizon = " + std::to_string(N) +
                                    " steps, found " + Describe(gains));
  // Every step's block count first: k comes from the file and sizes the allocation below.
  for (int i = 0; i < N; ++i)
    if (!gains[i].is_array() || static_cast<int>(gains[i].size()) != k + 1)
      reader.Fail("policy.gains[" + std::to_string(i) + "]",
                  "expected k+1 = " + std::to_string(k + 1) +
                      " gain blocks (problem.delay_steps = " + std::to_string(k) + "), found " +
                      Describe(gains[i]));
  // Each K(i) (m x n(k+1)) is allocated only after its k+1 blocks were read: declared sizes
  // alone once made a 200-byte file allocate gigabytes.
  file.policy.gains.reserve(N);
  std::vector<Matrix> blocks;
  for (int i = 0; i < N; ++i) {
    const std::string at = "policy.gains[" + std::to_string(i) + "]";
    blocks.clear();
    for (int j = 0; j <= k; ++j)
      blocks.push_back(reader.Rows(gains[i][j], at + "[" + std::to_string(j) + "]", m, n));
    Matrix& K = file.policy.gains.emplace_back(m, static_cast<Eigen::Index>(n) * (k + 1));
    for (int j = 0; j <= k; ++j) K.middleCols(static_cast<Eigen::Index>(j) * n, n) = blocks[j];
  }
  return file;
}

}  // namespace ddpd::io
