#include "ddpd/sim/closed_loop_policy.hpp"

#include <algorithm>

namespace ddpd {

void ApplyFeedbackSelection(const FeedbackSelection& selection, ClosedLoopPolicy& policy) {
  using Mode = FeedbackSelection::Mode;
  if (selection.mode == Mode::kAll) return;
  const int n = policy.state_dim(), blocks = policy.num_blocks();
  for (Matrix& gain : policy.gains) {
    for (int j = 0; j < blocks; ++j) {
      const bool block_kept =
          selection.mode == Mode::kSelected &&
          (selection.all_blocks || std::count(selection.blocks.begin(), selection.blocks.end(), j) > 0);
      for (int c = 0; c < n; ++c) {
        const bool kept = block_kept && (selection.all_states || std::count(selection.states.begin(),
                                                                            selection.states.end(), c) > 0);
        if (!kept) gain.col(j * n + c).setZero();
      }
    }
  }
}

}  // namespace ddpd
