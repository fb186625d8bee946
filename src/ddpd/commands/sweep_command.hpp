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
// value is exit 2 with nothing written. With --warm the values are solved one after another in
// the given order, each from the controls of the previous solved value (its result records
// initial_controls.file = that value's trajectory.csv, which holds exactly those controls), as
// scripts/sweep_delay.sh --warm does. The files of a value are the bytes `ddpd solve` writes for
// the same config, value and output path, whatever -j is.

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
