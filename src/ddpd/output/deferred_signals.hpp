// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// Holds back SIGINT and SIGTERM while results are staged and renamed into place, so that an
// interrupt lands either before anything was written (the default action ends the process
// with nothing on disk) or after the rename (the complete result stays): never in between,
// where it would leave a half-written staging directory or temporary file behind. On leaving
// the scope the previous mask is restored, which delivers a pending signal right then (with
// its usual disposition, so a Ctrl-C still ends the run with the usual status).
//
// pthread_sigmask affects the calling thread only. ddpd writes its outputs from the main
// thread after every worker thread has been joined, so no other thread could take the signal.

#include <signal.h>

namespace ddpd::io {

class DeferredSignals {
 public:
  DeferredSignals() {
    sigset_t held;
    sigemptyset(&held);
    sigaddset(&held, SIGINT);
    sigaddset(&held, SIGTERM);
    active_ = pthread_sigmask(SIG_BLOCK, &held, &previous_) == 0;
  }
  ~DeferredSignals() {
    if (active_) pthread_sigmask(SIG_SETMASK, &previous_, nullptr);
  }
  DeferredSignals(const DeferredSignals&) = delete;
  DeferredSignals& operator=(const DeferredSignals&) = delete;

 private:
  sigset_t previous_;
  bool active_ = false;
};

}  // namespace ddpd::io
