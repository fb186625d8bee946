// SPDX-License-Identifier: BSD-3-Clause
// libFuzzer target: the policy of a `ddpd solve` result.json as `ddpd simulate --policy` reads
// it (formats/policy_file.hpp), from its text. A policy that loads must have the shapes its problem
// block declares.

#include <cstddef>
#include <cstdint>
#include <string>

#include "ddpd/formats/policy_file.hpp"
#include "fuzz_common.hpp"

using namespace ddpd;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  io::PolicyFile file;
  if (!fuzz::CleanErrorOr([&] { file = io::ParsePolicyText(text, "fuzz.json"); })) return 0;
  const ClosedLoopPolicy& p = file.policy;
  const int n = p.state_dim(), m = p.control_dim(), N = p.horizon();
  fuzz::Check(n >= 1 && m >= 1 && N >= 1, "a loaded policy has an empty size");
  fuzz::Check(p.nominal_states.rows() == n && p.nominal_states.cols() == N + 1,
              "nominal states are not n x (N+1)");
  fuzz::Check(p.nominal_controls.rows() == m && p.nominal_controls.cols() == N,
              "nominal controls are not m x N");
  fuzz::Check(static_cast<int>(p.gains.size()) == N, "not N gain matrices");
  for (const Matrix& K : p.gains)
    fuzz::Check(K.rows() == m && K.cols() == n * (file.delay_steps + 1) && K.allFinite(),
                "a gain is not a finite m x n(k+1) matrix");
  fuzz::Check(p.nominal_states.allFinite() && p.nominal_controls.allFinite(),
              "nominal trajectory not finite");
  return 0;
}
