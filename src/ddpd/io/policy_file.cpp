#include "ddpd/io/policy_file.hpp"

#include <nlohmann/json.hpp>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <vector>

#include "ddpd/io/config_error.hpp"

namespace ddpd::io {
namespace {

using nlohmann::json;

class PolicyReader {
 public:
  explicit PolicyReader(std::string path) : path_(std::move(path)) {}

  [[noreturn]] void Fail(const std::string& key, const std::string& message) const {
    throw ConfigError({{path_, key, message}});
  }
  const json& At(const json& node, const std::string& key, const std::string& path) const {
    if (!node.is_object() || !node.contains(key)) Fail(path, "missing (is this a ddpd solve result.json?)");
    return node.at(key);
  }
  double Number(const json& node, const std::string& path) const {
    if (!node.is_number() || !std::isfinite(node.get<double>())) Fail(path, "expected a finite number");
    return node.get<double>();
  }
  // rows x cols matrix from a list of `rows` lists of `cols` numbers (cols -1: any).
  Matrix Rows(const json& node, const std::string& path, int rows, int cols) const {
    if (!node.is_array() || (rows >= 0 && static_cast<int>(node.size()) != rows))
      Fail(path, "expected a list of " + std::to_string(rows) + " rows");
    // Every row's length is checked before the matrix is allocated, so that its size is that
    // of numbers present in the file, never just a declared dimension.
    for (size_t r = 0; r < node.size(); ++r)
      if (!node[r].is_array() || static_cast<int>(node[r].size()) != cols)
        Fail(path + "[" + std::to_string(r) + "]", "expected a list of " + std::to_string(cols) + " numbers");
    Matrix out(static_cast<Eigen::Index>(node.size()), cols);
    for (size_t r = 0; r < node.size(); ++r) {
      const std::string at = path + "[" + std::to_string(r) + "]";
      for (int c = 0; c < cols; ++c) out(static_cast<Eigen::Index>(r), c) = Number(node[r][c], at);
    }
    return out;
  }

 private:
  std::string path_;
};

}  // namespace

PolicyFile LoadPolicyFile(const std::string& path) {
  const PolicyReader reader(path);
  // A directory opens as a stream, then fails inside the JSON parser with an I/O exception.
  std::error_code ignored;
  if (std::filesystem::is_directory(path, ignored))
    reader.Fail("--policy", "is a directory; expected a result.json written by ddpd solve");
  std::ifstream in(path);
  if (!in) reader.Fail("--policy", "cannot open the policy file");
  std::ostringstream text;
  text << in.rdbuf();
  return ParsePolicyText(text.str(), path);
}

PolicyFile ParsePolicyText(const std::string& text, const std::string& source) {
  const PolicyReader reader(source);
  json root;
  try {
    root = json::parse(text);
  } catch (const json::exception& e) {
    reader.Fail("--policy", std::string("not valid JSON: ") + e.what());
  }
  const json& problem = reader.At(root, "problem", "problem");
  auto integer = [&](const char* key) {
    const json& v = reader.At(problem, key, std::string("problem.") + key);
    // Below INT_MAX: N + 1 and k + 1 are computed in int.
    if (!v.is_number_integer() || v.get<long long>() < 0 || v.get<long long>() >= std::numeric_limits<int>::max())
      reader.Fail(std::string("problem.") + key, "expected an integer in 0.." + std::to_string(std::numeric_limits<int>::max() - 1));
    return static_cast<int>(v.get<long long>());
  };
  const int n = integer("state_dim"), m = integer("control_dim"), k = integer("delay_steps"),
            N = integer("horizon");
  if (n < 1 || m < 1 || N < 1) reader.Fail("problem", "state_dim, control_dim and horizon must be >= 1");
  PolicyFile file;
  file.delay_steps = k;
  file.dt = reader.Number(reader.At(problem, "dt", "problem.dt"), "problem.dt");
  const json& summary = reader.At(root, "summary", "summary");
  file.final_cost = reader.Number(reader.At(summary, "final_cost", "summary.final_cost"), "summary.final_cost");
  file.status = reader.At(summary, "status", "summary.status").is_string()
                    ? reader.At(summary, "status", "summary.status").get<std::string>()
                    : "";
  const json& trajectory = reader.At(root, "trajectory", "trajectory");
  file.policy.nominal_states = reader.Rows(reader.At(trajectory, "x", "trajectory.x"), "trajectory.x", N + 1, n).transpose();
  file.policy.nominal_controls = reader.Rows(reader.At(trajectory, "u", "trajectory.u"), "trajectory.u", N, m).transpose();
  const json& gains = reader.At(reader.At(root, "policy", "policy"), "gains", "policy.gains");
  if (!gains.is_array() || static_cast<int>(gains.size()) != N)
    reader.Fail("policy.gains", "expected " + std::to_string(N) + " steps");
  // Each K(i) (m x n(k+1)) is allocated only after its k+1 blocks were read: a declared k or n
  // alone once made a 200-byte file allocate gigabytes (and n (k+1) overflowed an int).
  file.policy.gains.reserve(N);
  std::vector<Matrix> blocks;
  for (int i = 0; i < N; ++i) {
    const std::string at = "policy.gains[" + std::to_string(i) + "]";
    if (!gains[i].is_array() || static_cast<int>(gains[i].size()) != k + 1)
      reader.Fail(at, "expected k+1 = " + std::to_string(k + 1) + " gain blocks");
    blocks.clear();
    for (int j = 0; j <= k; ++j) blocks.push_back(reader.Rows(gains[i][j], at + "[" + std::to_string(j) + "]", m, n));
    Matrix& K = file.policy.gains.emplace_back(m, static_cast<Eigen::Index>(n) * (k + 1));
    for (int j = 0; j <= k; ++j) K.middleCols(static_cast<Eigen::Index>(j) * n, n) = blocks[j];
  }
  return file;
}

}  // namespace ddpd::io
