// SPDX-License-Identifier: BSD-3-Clause
#include "ddpd/commands/interrupt_notice.hpp"

#include <signal.h>
#include <unistd.h>

#include <cstring>

namespace ddpd::commands {
namespace {

// Read by the handler: written only while SIGINT and SIGTERM are held (OutputNotice).
volatile sig_atomic_t written = 0;
char written_to[4096] = "";

void Say(const char* text) {
  for (size_t left = std::strlen(text); left > 0;) {  // write() is async-signal-safe
    const ssize_t n = ::write(STDERR_FILENO, text, left);
    if (n <= 0) return;
    text += n;
    left -= static_cast<size_t>(n);
  }
}

extern "C" void OnInterrupt(int signal_number) {
  Say(signal_number == SIGINT ? "ddpd: interrupted by SIGINT; " : "ddpd: interrupted by SIGTERM; ");
  if (written) {
    Say("the complete result was written to ");
    Say(written_to);
    Say("\n");
  } else {
    Say("nothing was written\n");
  }
  // SA_RESETHAND restored the default action: the signal, pending until the handler returns,
  // ends the process with the usual status.
  ::raise(signal_number);
}

sigset_t HeldSignals() {
  sigset_t held;
  sigemptyset(&held);
  sigaddset(&held, SIGINT);
  sigaddset(&held, SIGTERM);
  return held;
}

}  // namespace

void InstallInterruptNotice() {
  for (int signal_number : {SIGINT, SIGTERM}) {
    struct sigaction previous {};
    if (::sigaction(signal_number, nullptr, &previous) != 0 || previous.sa_handler == SIG_IGN)
      continue;
    struct sigaction action {};
    action.sa_handler = OnInterrupt;
    sigemptyset(&action.sa_mask);
    action.sa_flags = SA_RESETHAND;
    ::sigaction(signal_number, &action, nullptr);
  }
}

OutputNotice::OutputNotice(const std::string& what) {
  const sigset_t held = HeldSignals();
  ::pthread_sigmask(SIG_BLOCK, &held, nullptr);
  std::strncpy(written_to, what.c_str(), sizeof written_to - 1);
  written_to[sizeof written_to - 1] = '\0';
}

void OutputNotice::Written() { written = 1; }

OutputNotice::~OutputNotice() {
  const sigset_t held = HeldSignals();
  ::pthread_sigmask(SIG_UNBLOCK, &held, nullptr);  // a pending interrupt is delivered here
}

}  // namespace ddpd::commands
