// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// What the solver calls after every iteration, and how the call may stop the solve.

#include <functional>
#include <type_traits>
#include <utility>

#include "ddpd/solver/summary.hpp"

namespace ddpd {

namespace detail {
// Only these callables can be empty; another's own operator bool (a captureless lambda's is
// always true) says nothing about whether to call it.
template <typename F>
inline constexpr bool kCanBeEmpty = std::is_pointer_v<F> || std::is_member_pointer_v<F>;
template <typename Signature>
inline constexpr bool kCanBeEmpty<std::function<Signature>> = true;
}  // namespace detail

// Called with every iteration record (the initial rollout's too). A callable returning
// IterationDecision can stop the solve (status kStopped, reason kCallbackStop, unless the
// iteration already ended the solve for another reason); one returning void never stops it.
class IterationCallback {
 public:
  IterationCallback() = default;
  template <typename F,
            typename = std::enable_if_t<!std::is_same_v<std::decay_t<F>, IterationCallback>>>
  IterationCallback(F f) {  // NOLINT: implicit, so that lambdas convert as before
    using Result = std::invoke_result_t<F&, const IterationRecord&>;
    if constexpr (detail::kCanBeEmpty<F>)
      if (!f) return;  // a null pointer or an empty std::function is no callback
    if constexpr (std::is_void_v<Result>) {
      fn_ = [f = std::move(f)](const IterationRecord& r) mutable {
        f(r);
        return IterationDecision::kContinue;
      };
    } else {
      static_assert(std::is_convertible_v<Result, IterationDecision>,
                    "an iteration callback returns void or IterationDecision");
      fn_ = std::move(f);
    }
  }
  explicit operator bool() const { return static_cast<bool>(fn_); }
  IterationDecision operator()(const IterationRecord& record) const {
    return fn_ ? fn_(record) : IterationDecision::kContinue;
  }

 private:
  std::function<IterationDecision(const IterationRecord&)> fn_;
};

}  // namespace ddpd
