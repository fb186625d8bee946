#!/usr/bin/python3
# SPDX-License-Identifier: BSD-3-Clause
"""The exact gradient of the paper CSTR's J (configs/cstr_paper.yaml: dt 0.05, delay 0.5, N 100,
the history window cost) at the controls of a ddpd result, independent of ddpd's solver: the
rollout and the cost are written again here in numpy and differentiated by complex steps
(exact to rounding). With --lower/--upper the gradient is projected on the box (the KKT
residual of a bounded solve); with --curvature also J's second derivative along the gradient.
Checks itself: J here must equal ddpd's to rounding, else it says so and exits 1.

Usage: cstr_true_gradient.py RESULT_JSON [--lower L --upper U] [--curvature]
e.g.   build/ddpd solve configs/cstr_paper.yaml --set solver.method=ilqr -o out/ilqr --format json
       python3 scripts/cstr_true_gradient.py out/ilqr/result.json"""

import argparse
import json
import sys

import numpy as np

DT, K, N = 0.05, 10, 100
X0 = np.array([0.15, -0.03, 0.1, 0.0])  # the initial state, held over the history
STATE_WEIGHT, CONTROL_WEIGHT, TERMINAL_WEIGHT = np.ones(4), np.array([0.1, 0.1]), np.ones(4)


def arrhenius(temperature):
    return np.exp(25 * temperature / (temperature + 2))


def rollout(controls):
    """controls (..., N, 2), real or complex -> states (..., N+1+K, 4), history first."""
    shape = controls.shape[:-2]
    states = np.zeros(shape + (N + 1 + K, 4), dtype=controls.dtype)
    states[..., : K + 1, :] = X0
    for i in range(N):
        x, xd, u = states[..., K + i, :], states[..., i, :], controls[..., i, :]
        r1 = (x[..., 0] + 0.5) * arrhenius(x[..., 1])
        r2 = (x[..., 2] + 0.25) * arrhenius(x[..., 3])
        f = np.stack([0.5 - x[..., 0] - r1,
                      -2 * (x[..., 1] + 0.25) - u[..., 0] * (x[..., 1] + 0.25) + r1,
                      xd[..., 0] - x[..., 2] - r2 + 0.25,
                      xd[..., 1] - 2 * x[..., 3] - u[..., 1] * (x[..., 3] + 0.25) + r2 - 0.25], axis=-1)
        states[..., K + i + 1, :] = x + DT * f
    return states


def cost(controls):
    states = rollout(controls)
    total = 0
    for i in range(N):
        window = states[..., i : i + K + 1, :]
        total = total + 0.5 * np.sum(window * window * STATE_WEIGHT, axis=(-1, -2)) \
            + 0.5 * np.sum(controls[..., i, :] ** 2 * CONTROL_WEIGHT, axis=-1)
    window = states[..., N : N + K + 1, :]
    return total + 0.5 * np.sum(window * window * TERMINAL_WEIGHT, axis=(-1, -2))


def gradient(controls, h=1e-20):
    """Complex-step derivative of every control at once (one batched rollout)."""
    n = controls.size
    batch = np.repeat(controls.reshape(1, -1).astype(complex), n, axis=0)
    batch[np.arange(n), np.arange(n)] += 1j * h
    return (cost(batch.reshape(n, N, 2)).imag / h).reshape(N, 2)


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("result")
    parser.add_argument("--lower", type=float)
    parser.add_argument("--upper", type=float)
    parser.add_argument("--curvature", action="store_true")
    args = parser.parse_args()
    result = json.load(open(args.result))
    controls = np.array(result["trajectory"]["u"], dtype=float)
    if controls.shape != (N, 2):
        sys.exit(f"{args.result}: expected the paper CSTR's 100 x 2 controls, found {controls.shape}")
    ours, theirs = float(cost(controls)), result["summary"]["final_cost"]
    print(f"J: ddpd {theirs!r}, here {ours!r} (relative difference {(ours - theirs) / theirs:.2e})")
    if abs(ours - theirs) > 1e-12 * abs(theirs):
        print("not the paper CSTR's problem (J differs): nothing to say about its gradient")
        return 1
    g = gradient(controls)
    if args.lower is not None or args.upper is not None:
        lower = -np.inf if args.lower is None else args.lower
        upper = np.inf if args.upper is None else args.upper
        g = np.where((controls <= lower) & (g > 0), 0, g)  # a bound that blocks descent
        g = np.where((controls >= upper) & (g < 0), 0, g)
        print("projected on the box [%g, %g]:" % (lower, upper))
    step, control = np.unravel_index(np.abs(g).argmax(), g.shape)
    print(f"gradient: 2-norm {np.linalg.norm(g):.3g}, largest |dJ/du| {np.abs(g).max():.3g} "
          f"(u{control + 1} at step {step}, t = {step * DT:g})")
    if args.curvature and np.linalg.norm(g) > 0:
        direction = g / np.linalg.norm(g)
        for h in (1e-9, 1e-8, 1e-7):  # d2J/ds2 along the gradient by differences of gradients
            gp, gm = gradient(controls + h * direction), gradient(controls - h * direction)
            print(f"curvature along the gradient (difference step {h:g}): "
                  f"{np.sum((gp - gm) * direction) / (2 * h):.3g}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
