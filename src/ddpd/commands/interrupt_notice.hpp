// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// One line on stderr when SIGINT or SIGTERM ends a run, saying what was (not) written:
//   ddpd: interrupted by SIGINT; nothing was written
//   ddpd: interrupted by SIGINT; the complete result was written to out/x/
// after which the signal ends the process as usual (shells report 128 + signal: 130, 143).
// A signal that was ignored when ddpd started (e.g. SIGINT of a background job) stays ignored.

#include <string>

namespace ddpd::commands {

void InstallInterruptNotice();

// Holds SIGINT and SIGTERM while an output is written (the writers hold them too, around their
// rename), so that an interrupt lands before the write ("nothing was written") or after
// Written() ("the complete result was written to ..."), delivered when the scope ends.
class OutputNotice {
 public:
  explicit OutputNotice(const std::string& what);
  ~OutputNotice();
  void Written();  // the output is complete
  OutputNotice(const OutputNotice&) = delete;
  OutputNotice& operator=(const OutputNotice&) = delete;
};

}  // namespace ddpd::commands
