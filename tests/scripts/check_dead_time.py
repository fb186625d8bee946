#!/usr/bin/env python3
# SPDX-License-Identifier: BSD-3-Clause
"""Dead time on controls, as a user meets it: the shipped dead-time configs against the same
problems written with hand-made shift states, and simulate and mpc with dead time.

    check_dead_time.py DDPD SOURCE_DIR

1. Each of configs/fopdt_deadtime.yaml and configs/wood_berry_deadtime.yaml (and the FOPDT at a
   dead time of 10 steps) solves to the same J as its shift-state form written by
   scripts/augment_dead_time.py, to 1e-12 relative. Both are one problem with one optimum; the
   solver converges both to a relative cost change of 1e-12 (solver.cost_tolerance), from the
   same initial controls, so J agrees to that and to rounding of sums of about 400 terms
   (~1e-14). `ddpd check` passes on both shipped configs.
2. simulate: the solved policy run noiselessly on the model reproduces the solve's J (the
   plant applies the nominal controls; the carried past controls are the applied ones), to
   1e-12 relative. With process noise, feedback (gains on states and past controls) gives a
   lower mean cost than the open-loop controls, on two seeds.
3. mpc: noiseless, shrinking, a re-solve every step from the plant's window (its past controls
   included) gives the open-loop J to 1e-8 relative (each re-solve is warm-started from the
   last plan and stops within solver tolerance of its optimum, the tail of the same problem).
"""
import json
import os
import subprocess
import sys
import tempfile

DDPD, SOURCE = sys.argv[1], sys.argv[2]
PYTHON = os.environ.get("PYTHON", sys.executable)
failures = []


def run(*args, expect=(0,)):
    result = subprocess.run([DDPD, *args], capture_output=True, text=True)
    if result.returncode not in expect:
        raise SystemExit(f"ddpd {' '.join(args)}: exit {result.returncode}\n{result.stderr}")
    return result


def check(condition, message):
    print(("ok    " if condition else "FAIL  ") + message)
    if not condition:
        failures.append(message)


def close(a, b, relative):
    return abs(a - b) <= relative * max(abs(a), abs(b))


def solve_cost(config, out, *sets):
    run("solve", config, "-o", out, "-q", "--no-timings", *sum((["--set", s] for s in sets), []))
    with open(os.path.join(out, "result.json")) as f:
        summary = json.load(f)["summary"]
    return summary["final_cost"], summary["status"]


with tempfile.TemporaryDirectory() as work:
    cases = [("fopdt_deadtime.yaml", []), ("fopdt_deadtime.yaml", ["model.parameters.theta=0.5"]),
             ("wood_berry_deadtime.yaml", [])]
    for index, (name, sets) in enumerate(cases):
        config = os.path.join(SOURCE, "configs", name)
        shifted = os.path.join(work, f"shift{index}.yaml")
        subprocess.run([PYTHON, os.path.join(SOURCE, "scripts", "augment_dead_time.py"), config,
                        shifted, *sum((["--set", s] for s in sets), [])], check=True)
        native, native_status = solve_cost(config, os.path.join(work, f"native{index}"), *sets)
        by_hand, hand_status = solve_cost(shifted, os.path.join(work, f"hand{index}"))
        label = f"{name} {' '.join(sets)}".strip()
        check(native_status == "converged" and hand_status == "converged",
              f"{label}: both converge ({native_status}, {hand_status})")
        check(close(native, by_hand, 1e-12),
              f"{label}: native J {native!r} = shift-state J {by_hand!r} to 1e-12 relative "
              f"(differ by {abs(native - by_hand) / abs(by_hand):.1e})")
        if not sets:
            check(run("check", config, "-q", expect=(0, 4)).returncode == 0,
                  f"ddpd check {name}: derivatives agree with finite differences")

    # simulate and mpc on the FOPDT.
    config = os.path.join(SOURCE, "configs", "fopdt_deadtime.yaml")
    solved = os.path.join(work, "native0", "result.json")
    with open(solved) as f:
        solve_j = json.load(f)["summary"]["final_cost"]

    def simulate(out, *sets):
        run("simulate", config, "--policy", solved, "-o", os.path.join(work, out), "-q",
            *sum((["--set", s] for s in sets), []))
        with open(os.path.join(work, out, "summary.json")) as f:
            return json.load(f)["cost"]["mean"]

    noiseless = simulate("sim0")
    check(close(noiseless, solve_j, 1e-12),
          f"simulate, no noise: J {noiseless!r} = solve's {solve_j!r} to 1e-12 relative")
    for seed in (1, 2):
        noisy = ["simulation.samples=200", "simulation.noise=0.05", f"simulation.seed={seed}"]
        closed = simulate(f"sim_closed{seed}", *noisy)
        open_loop = simulate(f"sim_open{seed}", *noisy, "simulation.feedback=none")
        check(closed < open_loop,
              f"simulate, noise 0.05, seed {seed}: closed-loop mean J {closed:.6g} < open-loop "
              f"{open_loop:.6g}")

    run("mpc", config, "-o", os.path.join(work, "mpc"), "-q", "--set", "mpc.samples=1", "--set",
        "mpc.shrinking=true")
    with open(os.path.join(work, "mpc", "summary.json")) as f:
        mpc_j = json.load(f)["cost"]["mean"]
    check(close(mpc_j, solve_j, 1e-8),
          f"mpc, no noise, shrinking: J {mpc_j!r} = open-loop {solve_j!r} to 1e-8 relative")

if failures:
    print(f"{len(failures)} check(s) failed")
    sys.exit(1)
print("all dead-time checks passed")
