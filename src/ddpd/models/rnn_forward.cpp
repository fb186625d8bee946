#include "ddpd/models/rnn_forward.hpp"

namespace ddpd {

void RnnTanhInPlace(RnnTanh tanh, Eigen::Ref<Matrix> values) {
  auto a = values.array();
  if (tanh == RnnTanh::kStd) {
    a = a.tanh();
  } else {
    a = 1.0 - 2.0 / ((2.0 * a).exp() + 1.0);
  }
}

}  // namespace ddpd
