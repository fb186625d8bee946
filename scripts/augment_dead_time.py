#!/usr/bin/env python3
# SPDX-License-Identifier: BSD-3-Clause
"""Writes the hand-augmented form of a config whose model has dead time on its controls.

ddpd carries past controls in the window natively (delay(u, seconds) or lag(u, steps) of a
control). The classic workaround is to add one shift state per step of dead time,
    u_lag1[i+1] = u[i],  u_lag2[i+1] = u_lag1[i],  ...,
and read u_lagL instead of u(t - L dt). This script writes that form of an `ode` (Euler) or
`discrete` model as a `discrete` model, with the same cost, so that the two can be compared
(the same J to rounding) and timed against each other (scripts/bench_dead_time.sh).

    scripts/augment_dead_time.py IN.yaml OUT.yaml [--set model.parameters.NAME=VALUE ...]

Delays of states stay delays (lag(x, steps)); an `ode` model becomes x + dt*(dx/dt).
"""
import argparse
import math
import os
import re
import sys

import yaml

CALL = re.compile(r"\b(delay|lag)\s*\(\s*([A-Za-z_][A-Za-z0-9_]*)\s*,\s*([^()]*?)\s*\)")


def fail(message):
    print(f"augment_dead_time: {message}", file=sys.stderr)
    sys.exit(2)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("config")
    parser.add_argument("output")
    parser.add_argument("--set", action="append", default=[], metavar="model.parameters.NAME=V")
    args = parser.parse_args()
    # The output must never replace the input (or any file that is the same one).
    if os.path.exists(args.output) and os.path.samefile(args.config, args.output):
        fail(f"{args.output} is the input config; give another output path")
    with open(args.config) as f:
        config = yaml.safe_load(f)
    model = config.get("model", {})
    kind = model.get("type")
    if kind not in ("ode", "discrete"):
        fail(f"expected model.type ode or discrete, found {kind!r}")
    if kind == "ode" and model.get("integrator", "euler") != "euler":
        fail("the shift-state form is the same problem only with integrator: euler")
    parameters = dict(model.get("parameters") or {})
    for item in args.set:
        key, _, value = item.partition("=")
        if not key.startswith("model.parameters."):
            fail(f"--set supports model.parameters.NAME only, found {key!r}")
        parameters[key.split(".", 2)[2]] = float(value)
    dt = float(model.get("dt", 1.0))
    states = list(model["states"])
    controls = list(model.get("controls") or [])

    def steps(function, amount):
        value = eval(amount, {"__builtins__": {}, "pi": math.pi}, dict(parameters))
        count = value / dt if function == "delay" else value
        if abs(count - round(count)) > 1e-9:
            fail(f"{function}(..., {amount}) is not a whole number of steps")
        return int(round(count))

    longest = {c: 0 for c in controls}

    def replace(match):
        function, name, amount = match.groups()
        lag = steps(function, amount)
        if name in controls:
            if lag == 0:
                return name
            longest[name] = max(longest[name], lag)
            return f"{name}_lag{lag}"
        return f"lag({name}, {lag})" if lag else name

    equations = {}
    for state in states:
        text = CALL.sub(replace, str(model["equations"][state]))
        equations[state] = f"{state} + {dt!r}*({text})" if kind == "ode" else text
    shift_states = []
    for c in controls:
        for j in range(1, longest[c] + 1):
            shift_states.append(f"{c}_lag{j}")
            equations[f"{c}_lag{j}"] = c if j == 1 else f"{c}_lag{j - 1}"
    if not shift_states:
        fail("the model reads no past control: nothing to augment")

    history = config.pop("initial_control_history", "zeros")
    if isinstance(history, list):
        before = dict(zip(controls, history))
    elif history == "zeros":
        before = {c: 0.0 for c in controls}
    else:
        fail("initial_control_history: only zeros or a constant list are supported here")
    if "initial_state" not in config:
        fail("expected initial_state (initial_history is not supported here)")
    config["initial_state"] = list(config["initial_state"]) + [
        float(before[s.rsplit("_lag", 1)[0]]) for s in shift_states]

    config["model"] = {
        "type": "discrete",
        "dt": dt,
        "states": states + shift_states,
        "controls": controls,
        "parameters": parameters,
        "equations": equations,
    }
    cost = config.get("cost", {})
    if cost.get("type", "quadratic") == "quadratic":
        extra = [0.0] * len(shift_states)
        for key in ("state_weight", "terminal_weight"):
            weight = cost.get(key)
            if isinstance(weight, list) and weight and not isinstance(weight[0], list):
                cost[key] = list(weight) + extra
            else:
                fail(f"cost.{key}: only a diagonal list is supported here")
        if "target" in cost:
            cost["target"] = list(cost["target"]) + extra
    config.setdefault("output", {})["directory"] = config.get("output", {}).get(
        "directory", "out/augmented") + "_shift_states"
    with open(args.output, "w") as f:
        f.write(f"# {args.config} with its dead time written as {len(shift_states)} shift states "
                "(scripts/augment_dead_time.py)\n")
        yaml.safe_dump(config, f, sort_keys=False, width=100)


if __name__ == "__main__":
    main()
