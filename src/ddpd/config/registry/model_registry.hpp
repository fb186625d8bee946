// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// The model registry: every model type of a config's `model:` section (and of
// `simulation.plant.model`) is one entry, in its own file under model_types/, and is read,
// built and written back only through here; what only some types have (a rest window, an
// observation, ...) is asked through model_capabilities.hpp. Adding a model type is one new
// file (its ModelSpec subclass and its entry) plus one line in DDPD_MODEL_TYPES below.
//
// A ModelConfig is the part every model has (type, dt, delay, sizes) plus the type's own
// resolved section (ModelSpec, immutable, shared by copies of the config).

#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "ddpd/config/registry/model_capabilities.hpp"
#include "ddpd/config/yaml_reader.hpp"
#include "ddpd/core/window.hpp"
#include "ddpd/model/delayed_dynamics.hpp"
#include "ddpd/models/delay_interpolation.hpp"

namespace ddpd::io {

struct ModelConfig;

// Rewrites an input path (relative to the working directory) for a resolved config written
// elsewhere (config/problem_config.hpp, RecordedInputPath).
using PathMap = std::function<std::string(const std::string&)>;

// The type-specific part of a resolved model section: what every model has. A type's spec
// also derives from the interfaces of model_capabilities.hpp that the type has.
class ModelSpec {
 public:
  virtual ~ModelSpec() = default;
  virtual std::shared_ptr<const DelayedDynamics> BuildDynamics(const ModelConfig& model) const = 0;
  // Adds the type's own keys to the resolved config (after type, dt and, for a type that has
  // the key, delay): only keys the section accepts, so that the resolved config reads back.
  virtual void AddJson(const ModelConfig&, nlohmann::json&) const {}
  // Adds what the type derives (a network's sizes and recorded observation) to the problem
  // description of result.json (ModelDerivedJson), not to the config.
  virtual void AddDerivedJson(const ModelConfig&, nlohmann::json&) const {}
  // Rewrites the section's input paths (as AddJson wrote them) with map.
  virtual void MapInputPaths(nlohmann::json&, const PathMap&) const {}
  // Files the section reads (e.g. a network's weights file): an output must never replace them.
  virtual std::vector<std::string> InputFiles() const { return {}; }
  // The names of the state components (what an observation's expressions may use); empty when
  // the type has none of its own (then x1, ..., xn).
  virtual std::vector<std::string> StateNames(const ModelConfig&) const { return {}; }
  // The names of the controls; empty when the type has none of its own (then u1, ..., um).
  virtual std::vector<std::string> ControlNames(const ModelConfig&) const { return {}; }
};

struct ModelConfig {
  std::string type;
  double dt = 0.05;     // s
  double delay = 0.0;   // s, = delay_steps dt unless fractional (HasFractionalDelay)
  int delay_steps = 0;  // k, the window: for a fractional delay the oldest lag it reads
  int state_dim = 0, control_dim = 0;
  std::shared_ptr<const ModelSpec> spec;  // null until a section was read without errors
  // Set before the section is read: the expressions of an expression cost on this model, whose
  // lag() and delay() an ode or discrete model carries (expr::ScanCostLags).
  std::vector<std::string> cost_texts;

  // The spec as its concrete type or as one of its interfaces (model_capabilities.hpp), or null.
  template <class Spec>
  const Spec* As() const {
    return dynamic_cast<const Spec*>(spec.get());
  }
};

// What reading a section established: n and m (sizes of weights, states and controls can be
// checked), and k (initial_history can be checked).
struct ModelSizesKnown {
  bool dims = false;
  bool delay = false;
};

struct ModelTypeEntry {
  const char* name;
  std::vector<std::string> keys;  // the section's keys besides `type`
  bool has_rest_history;          // initial_state: at_rest is defined
  // Reads the section (its `type` already read) into model, spec included, logging issues on
  // section.log(); returns what became known.
  ModelSizesKnown (*read)(MapReader& section, ModelConfig& model);
};

// The registry: each X(Name) is the entry `const ModelTypeEntry& NameModelType()` defined in
// io/model_types/, in the order the types are listed to users.
#define DDPD_MODEL_TYPES(X) X(Cstr) X(Linear) X(Rnn) X(Pendulum) X(Cartpole) X(Ode) X(Discrete)
#define DDPD_DECLARE_MODEL_TYPE(Name) const ModelTypeEntry& Name##ModelType();
DDPD_MODEL_TYPES(DDPD_DECLARE_MODEL_TYPE)
#undef DDPD_DECLARE_MODEL_TYPE

const std::vector<const ModelTypeEntry*>& ModelTypes();
std::vector<std::string> ModelTypeNames();
// "cstr | linear | rnn | pendulum"
std::string ModelTypeList(const char* separator = " | ");

// Reads a model section (`type` and the type's keys). A missing or unknown type still marks
// every type's keys as known, so that only real typos are reported.
ModelSizesKnown ReadModelSection(MapReader& section, ModelConfig& model);

// The resolved section as written into result.json: type, dt, delay (for a type that has the
// key) and the type's own keys, every default filled in; it reads back as the same section.
// map (if set) rewrites its input paths.
nlohmann::json ToJson(const ModelConfig& model, const PathMap& map = {});
// What is derived from the section, not part of it: delay_steps, state_dim, control_dim and the
// type's own (AddDerivedJson).
nlohmann::json ModelDerivedJson(const ModelConfig& model);

// The files the section reads, as (kind, path): its own (ModelSpec::InputFiles, as `kind`)
// and, for a network that records the plant it was trained on, that plant's, recursively
// ("plant recorded in PATH").
std::vector<std::pair<std::string, std::string>> ModelInputFiles(const ModelConfig& model,
                                                                 const std::string& kind);

// Throws std::logic_error if the section was not read successfully.
std::shared_ptr<const DelayedDynamics> BuildDynamics(const ModelConfig& model);

// Shared by the model and cost type readers.
// A matrix as a list of rows, as configs give it.
nlohmann::json MatrixJson(const Matrix& m);
// Reads `dt` (required, or with fallback) and checks > 0; returns whether it is usable.
bool ReadTimeStep(MapReader& section, ModelConfig& model, bool required, double fallback);
// Sets delay and k from `delay` (seconds, >= 0), logging at `delay`. A whole number of steps
// delay / dt (core/delay_steps.hpp) is k itself. Any other is refused when the model's delay is
// whole steps only (no `fractional`, and `whole_only_why` says why in the message), else
// k is the window the interpolation reads (models/delay_interpolation.hpp,
// FractionalDelayWindow). Either way k is at most max_steps.
bool ReadDelaySteps(MapReader& section, ModelConfig& model, double delay, int max_steps,
                    std::optional<DelayInterpolation> fractional = std::nullopt,
                    const std::string& whole_only_why = "");
// Whether the model's delay lies between window slots (delay / dt is not a whole number of
// steps), so that it is read interpolated and is not k dt.
bool HasFractionalDelay(const ModelConfig& model);
// A model without delay (k = 0) of fixed sizes, e.g. the pendulum: a `delay` other than 0 is an
// issue naming the model ("the pendulum"); sets dt, k = 0, n, m and the spec. Everything known.
ModelSizesKnown ReadUndelayedModel(MapReader& section, ModelConfig& model, const std::string& name,
                                   double dt, int state_dim, int control_dim,
                                   std::shared_ptr<const ModelSpec> spec);

}  // namespace ddpd::io
