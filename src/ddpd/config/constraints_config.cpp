// SPDX-License-Identifier: BSD-3-Clause
#include "ddpd/config/constraints_config.hpp"

#include <cmath>
#include <limits>

namespace ddpd::io {
namespace {

// One bound value: YAML's .inf / -.inf are numbers here, NaN is not.
std::optional<double> ReadBound(IssueLog& log, const YAML::Node& node, const std::string& key) {
  double value = 0;
  if (!node.IsScalar() || !YAML::convert<double>::decode(node, value)) {
    log.Add(node, key, "expected a number (-.inf and .inf allowed), found " + Describe(node));
    return std::nullopt;
  }
  if (std::isnan(value)) {
    log.Add(node, key, "expected a number (-.inf and .inf allowed), found NaN");
    return std::nullopt;
  }
  return value;
}

// A scalar (the same bound on every control) or m numbers.
std::optional<Vector> ReadBounds(MapReader& map, const std::string& key, int m, bool sized,
                                 double fallback) {
  if (!map.Has(key))
    return sized ? std::optional<Vector>(Vector::Constant(m, fallback)) : std::nullopt;
  const YAML::Node node = map.Get(key);
  const std::string path = map.PathOf(key);
  if (node.IsScalar()) {
    const auto value = ReadBound(map.log(), node, path);
    if (!value || !sized) return std::nullopt;
    return Vector::Constant(m, *value);
  }
  if (!node.IsSequence()) {
    map.log().Add(node, path, "expected a number or a list of m numbers, found " + Describe(node));
    return std::nullopt;
  }
  if (sized && static_cast<int>(node.size()) != m) {
    map.log().Add(node, path,
                  "expected a number or a list of m = " + std::to_string(m) +
                      " numbers (one per control), found " + std::to_string(node.size()));
    return std::nullopt;
  }
  Vector values(node.size());
  bool ok = true;
  for (std::size_t e = 0; e < node.size(); ++e) {
    const auto value = ReadBound(map.log(), node[e], path + "[" + std::to_string(e) + "]");
    if (value) values[static_cast<Eigen::Index>(e)] = *value;
    ok = ok && value.has_value();
  }
  if (!ok || !sized) return std::nullopt;
  return values;
}

nlohmann::json BoundJson(const Vector& v) {
  nlohmann::json list = nlohmann::json::array();
  for (Eigen::Index c = 0; c < v.size(); ++c) {
    if (std::isinf(v[c]))
      list.push_back(v[c] > 0 ? ".inf" : "-.inf");
    else
      list.push_back(v[c]);
  }
  return list;
}

}  // namespace

void ReadConstraints(MapReader& root, const ModelConfig& model, bool sized, ControlBounds& bounds,
                     PathConstraintsConfig& expressions) {
  if (!root.Has("constraints")) return;
  const int m = model.control_dim;
  MapReader constraints = root.Map("constraints");
  if (constraints.Has("control")) {
    MapReader control = constraints.Map("control");
    constexpr double kInf = std::numeric_limits<double>::infinity();
    if (!control.Has("lower") && !control.Has("upper"))
      control.log().Add(control.node(), control.PathOf("lower"),
                        "missing required key (expected lower and/or upper)");
    const auto lower = ReadBounds(control, "lower", m, sized, -kInf);
    const auto upper = ReadBounds(control, "upper", m, sized, kInf);
    if (lower && upper) {
      for (int c = 0; c < m; ++c)
        if ((*lower)[c] > (*upper)[c]) {
          const std::string key = control.Has("upper") ? "upper" : "lower";
          control.log().Add(control.Get(key), control.PathOf(key),
                            "expected lower <= upper for control " + std::to_string(c + 1) +
                                ", found lower " + DescribeNumber((*lower)[c]) + " > upper " +
                                DescribeNumber((*upper)[c]));
          break;
        }
      bounds.lower = *lower;
      bounds.upper = *upper;
    }
    control.Finish();
  }
  ReadPathConstraints(constraints, model, sized, expressions);
  constraints.Finish();
}

nlohmann::json ToJson(const ControlBounds& bounds) {
  return {{"control", {{"lower", BoundJson(bounds.lower)}, {"upper", BoundJson(bounds.upper)}}}};
}

}  // namespace ddpd::io
