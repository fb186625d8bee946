// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// `ddpd sweep CONFIG --param KEY --values LIST|START:STEP:STOP -o DIR [--warm] [-j N]
//  [--set key.path=value]... [--format json|csv|both] [--no-timings] [-q] [--max-memory SIZE]`
//
// Solves the config once per value of KEY (each value applied like --set KEY=VALUE, after the
// --set overrides) in one process, on -j threads, and writes DIR/<last part of KEY>_<VALUE>/
// (the files of `ddpd solve`, each directory staged and replaced as solve replaces its own)
// and DIR/sweep.csv (value,status,J,iterations,time_s,directory; one row per value, in the
// order given). Every value's config is read and checked before anything is solved: one bad
// value is exit 2 with nothing written. A value's problem is built when it is solved and freed
// once it is written (at most -j + 1 are held). With --warm the values are solved one after
// another in the given order, each from the controls of the previous written value, cut or
// padded (last control repeated) to its horizon (its result records initial_controls.file =
// that value's trajectory.csv), as scripts/sweep_delay.sh --warm does. The files of a value are
// the bytes `ddpd solve` writes for the same config, value and output path, whatever -j is.
//
// sweep.csv describes exactly the directories beside it: DIR is locked for the whole sweep
// (io::SweepLock; a second sweep into it is refused, exit 2, naming the holder), the previous
// table is removed before the first directory is replaced, the new one written last, and a
// value whose directory could not be written is `not_written`. Exit 0 when every value
// converged, 5 when one was written but did not converge; 3, 1, 2 as for solve, the most serious
// winning (2, 1, 3, 5).

#include <string>
#include <vector>

namespace ddpd::commands {

struct SweepCommandOptions {
  std::string config_path;
  std::string param;   // --param KEY
  std::string values;  // --values LIST | START:STEP:STOP
  std::string output_directory;
  std::vector<std::string> overrides;
  std::string format;  // overrides output.format
  std::string max_memory;
  int jobs = 0;  // 0: every core
  bool warm = false;
  bool quiet = false;
  bool no_timings = false;
};

int RunSweep(const SweepCommandOptions& options);

}  // namespace ddpd::commands
