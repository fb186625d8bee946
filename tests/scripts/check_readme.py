#!/usr/bin/python3
# SPDX-License-Identifier: BSD-3-Clause
"""Claims of the user documentation (README.md and docs/*.md) a new user relies on: the CSTR's
equations as written in docs/config.md reproduce ddpd's rollout; every built-in model's equation
is given there; the tools the examples use are installed by scripts/setup.sh or marked optional
with their package; the README's exit-code table has the interrupt codes, and -q with -v is
documented as a usage error. Usage: check_readme.py DDPD_BINARY SOURCE_DIR"""

import glob
import json
import math
import os
import re
import subprocess
import sys
import tempfile

ddpd, source = sys.argv[1], sys.argv[2]
readme = open(os.path.join(source, "README.md"), encoding="utf-8").read()
config_page = open(os.path.join(source, "docs", "config.md"), encoding="utf-8").read()
pages = {path: open(path, encoding="utf-8").read()
         for path in [os.path.join(source, "README.md")] + sorted(glob.glob(os.path.join(source, "docs", "*.md")))}
setup = open(os.path.join(source, "scripts", "setup.sh")).read()
failures = []


def check(condition, what):
    print(("ok:   " if condition else "FAIL: ") + what)
    if not condition:
        failures.append(what)


# The CSTR block, evaluated as written, against ddpd's rollout of constant controls.
block = re.search(r"Its right-hand side F.*?```\n(.*?)```", config_page, re.S)
check(block is not None, "docs/config.md gives the CSTR's right-hand side")
lines = [l for l in block.group(1).splitlines() if l.strip()] if block else []


def rhs(x, xd, u):
    env = {"exp": math.exp, "x1": x[0], "x2": x[1], "x3": x[2], "x4": x[3], "x1d": xd[0], "x2d": xd[1],
           "u1": u[0], "u2": u[1]}
    for line in lines:
        name, expression = (p.strip() for p in line.split("=", 1))
        expression = expression.replace("x1(t - tau)", "x1d").replace("x2(t - tau)", "x2d")
        env[name] = eval(expression, {"__builtins__": {}}, env)  # noqa: S307 -- the page's own text
    return [env["dx1"], env["dx2"], env["dx3"], env["dx4"]]


with tempfile.TemporaryDirectory() as tmp:
    u = [0.3, -0.2]
    history = ",".join(f"[{0.15 - 0.01 * j}, -0.03, 0.1, {0.002 * j}]" for j in range(11))  # newest first
    with open(os.path.join(tmp, "cstr.yaml"), "w") as f:
        f.write("model: {type: cstr, dt: 0.05, delay: 0.5}\n"
                f"initial_history: [{history}]\nhorizon: 25\n"
                "cost: {state_weight: 1, control_weight: 0.1, terminal_weight: 1}\n"
                f"solver: {{max_iterations: 0}}\ninitial_controls: {u}\n")
    done = subprocess.run([ddpd, "solve", os.path.join(tmp, "cstr.yaml"), "-q", "--format", "json",
                           "-o", os.path.join(tmp, "r")], capture_output=True, text=True)
    # max_iterations 0 only evaluates the controls: written, not converged (exit 5).
    check(done.returncode == 5, "ddpd solve of the CSTR rollout " + done.stderr)
    result = json.load(open(os.path.join(tmp, "r", "result.json"))) if done.returncode == 5 else None
if result and lines:
    dt, k = result["problem"]["dt"], result["problem"]["delay_steps"]
    window = [list(x) for x in result["history"]["x"]]  # x_{-k} .. x_0, oldest first
    ours = window[:]
    for i in range(25):
        x, xd = ours[-1], ours[-1 - k]
        f = rhs(x, xd, u)
        ours.append([a + dt * b for a, b in zip(x, f)])
    theirs = window[:-1] + result["trajectory"]["x"]
    # 25 Euler steps of the same formulas in another order of operations: agreement to ~1e-15
    # per step, amplified by the reactor's growth; 1e-10 relative still catches any wrong term.
    worst = max(abs(a - b) / max(1.0, abs(b)) for xa, xb in zip(ours, theirs) for a, b in zip(xa, xb))
    check(len(ours) == len(theirs) and worst < 1e-10,
          f"docs/config.md's CSTR equations reproduce ddpd's rollout (worst relative difference {worst:.2e})")

for model, equation in (("linear", "x_{i+1} = Σ_j A_j x_{i-j} + B u_i + c"),
                        ("rnn", "x_{i+1} = tanh(W_u u_i + b_u + Σ_{j=0}^{k} tanh(W_j x_{i−j} + b_j))"),
                        ("pendulum", "θ̈ = −(g/l) sin θ − c/(m l²) θ̇ + u")):
    check(equation in config_page, f"docs/config.md gives the {model} model's equation")

# Tools the examples use: installed by setup.sh, or marked optional with their package, on
# every page that mentions them.
for tool, package in (("gnuplot", "gnuplot-nox"), ("pandas", "python3-pandas")):
    installed = re.search(r"\b" + re.escape(package) + r"\b", setup) is not None
    unmarked = []
    for path, text in pages.items():
        for m in re.finditer(r"\b" + tool + r"\b", text):
            if not re.search(r"optional.{0,120}apt-get install " + re.escape(package),
                             text[max(0, m.start() - 200):m.start() + 200], re.S):
                unmarked.append(os.path.relpath(path, source))
    check(installed or not unmarked,
          f"{tool}: installed by setup.sh or marked optional with {package}" +
          (f" (not marked in {', '.join(sorted(set(unmarked)))})" if unmarked else ""))

# -q with -v, and the interrupt exit codes.
for name in ("README.md", os.path.join("docs", "cli.md")):
    text = pages[os.path.join(source, name)]
    check("`-q` and `-v` exclude each other" in text, f"{name}: -q with -v is documented (a usage error)")
    check(re.search(r"^\| 130 \| interrupted by SIGINT.*143", text, re.M) is not None, f"{name}: exit codes 130 and 143")
print(f"check_readme.py: {len(failures)} failure(s)")
sys.exit(1 if failures else 0)
