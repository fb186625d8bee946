#!/usr/bin/env python3
# SPDX-License-Identifier: BSD-3-Clause
"""Whole-process timing of several ddpd binaries, interleaved: each round runs every binary once
(in a rotating order), so that load changes hit all alike. Prints per binary the median wall
time, CPU time (user + system, from the kernel's accounting of the child) and minor page faults
over the rounds, the ratios to the first binary, and the load average before and after.

Usage: scripts/bench_process.py [--rounds N] [--args 'ARGS'] LABEL=BINARY ...
  ARGS default: "solve configs/cstr_paper.yaml -q -o OUT" with OUT a temporary directory per
  binary (removed at the end); the literal OUT in --args is replaced by that directory.
Unlike `MODE=process scripts/bench_compare.sh` no /usr/bin/time runs inside the measurement,
so the wall time is the process's own (fork, exec, run, exit, wait).
"""
import argparse
import os
import resource
import shlex
import statistics
import subprocess
import sys
import tempfile
import time


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=31)
    parser.add_argument("--args", default="solve configs/cstr_paper.yaml -q -o OUT")
    parser.add_argument("binaries", nargs="+", metavar="LABEL=BINARY")
    options = parser.parse_args()
    os.chdir(os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
    binaries = []
    for item in options.binaries:
        label, _, path = item.partition("=")
        if not path:
            label, path = os.path.basename(item), item
        if not os.access(path, os.X_OK):
            sys.exit(f"bench_process.py: {path} is not executable")
        binaries.append((label, os.path.abspath(path)))

    scratch = tempfile.TemporaryDirectory()
    samples = {label: [] for label, _ in binaries}
    load_before = os.getloadavg()
    for r in range(options.rounds):
        shift = r % len(binaries)
        for label, path in binaries[shift:] + binaries[:shift]:
            out = os.path.join(scratch.name, label)
            command = [path] + [a.replace("OUT", out) for a in shlex.split(options.args)]
            before = resource.getrusage(resource.RUSAGE_CHILDREN)
            start = time.perf_counter()
            subprocess.run(command, check=True, stdout=subprocess.DEVNULL)
            wall = time.perf_counter() - start
            after = resource.getrusage(resource.RUSAGE_CHILDREN)
            cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
            samples[label].append((wall, cpu, after.ru_minflt - before.ru_minflt))
    load_after = os.getloadavg()

    print(f"{options.rounds} interleaved rounds of: BINARY {options.args}")
    print(f"load average before {load_before[0]:.2f} {load_before[1]:.2f} {load_before[2]:.2f}, "
          f"after {load_after[0]:.2f} {load_after[1]:.2f} {load_after[2]:.2f}; {os.cpu_count()} cores")
    print(f"{'binary':<16} {'wall ms':>9} {'CPU ms':>9} {'faults':>7} {'first/it wall':>14} {'first/it CPU':>13}")
    first = None
    for label, _ in binaries:
        wall = statistics.median(s[0] for s in samples[label]) * 1e3
        cpu = statistics.median(s[1] for s in samples[label]) * 1e3
        faults = statistics.median(s[2] for s in samples[label])
        first = first or (wall, cpu)
        print(f"{label:<16} {wall:9.2f} {cpu:9.2f} {faults:7.0f} {first[0] / wall:13.2f}x {first[1] / cpu:12.2f}x")


if __name__ == "__main__":
    main()
