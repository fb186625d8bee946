// SPDX-License-Identifier: BSD-3-Clause
// libFuzzer target: an initial-controls CSV (`initial_controls: {file: ...}`,
// formats/controls_csv.hpp), from its text. The reader needs m and N from the config; a few fixed
// sizes are tried so that the seeds (trajectory.csv files, m = 1 and 2) meet both a fitting
// and a non-fitting request.

#include <cstddef>
#include <cstdint>
#include <sstream>
#include <string>

#include "ddpd/formats/controls_csv.hpp"
#include "fuzz_common.hpp"

using namespace ddpd;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  for (const auto& [m, N] :
       {std::pair{1, 1}, std::pair{1, 50}, std::pair{2, 3}, std::pair{2, 100}}) {
    std::istringstream in(text);
    fuzz::CleanErrorOr([&, m = m, N = N] {
      const Matrix u = io::ReadControlsCsv(in, "fuzz.csv", m, N);
      fuzz::Check(u.rows() == m && u.cols() == N, "controls are not m x N");
      fuzz::Check(u.allFinite(), "controls are not finite");
    });
  }
  return 0;
}
