"""Measurements and the plot of ``docs/rigid_body.md``: Lagrangian RK4 against pymunk bodies and joints.

Run from the repository root::

    python docs/rigid_body_plot.py            # writes docs/rigid_body.png, prints the numbers

Every number in ``docs/rigid_body.md`` is printed by this script (about 30 s on one core).
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import os
import tempfile

import control as ct
import matplotlib
import numpy as np

from segway_env import CostWeights, SegwayParams
from segway_env.dynamics import energy, linearize, rk4_step
from segway_env.rigid import RigidSegway
from segway_env.terrain import Terrain
from segway_env.wheeled import WheeledSegway, WheelParams

matplotlib.use("Agg")
import matplotlib.pyplot as plt

DT = 0.01
STEPS = 1000  # 10 s
TARGET = np.array([1.0, 0.0, 0.0, 0.0])
S0 = np.array([0.0, 0.0, 0.05, 0.0])


def lqr_gain(params: SegwayParams) -> np.ndarray:
    weights = CostWeights()
    A, B = linearize(params)
    K, _, _ = ct.lqr(A, B, weights.state_matrix, weights.input_matrix(500.0))
    return np.asarray(K)[0]


GAIN = lqr_gain(SegwayParams())


def control(s: np.ndarray) -> float:
    return float(np.clip(-GAIN @ (s - TARGET), -500.0, 500.0))


def rk4_run(params: SegwayParams, substeps: int = 10) -> tuple[np.ndarray, np.ndarray]:
    """Closed-loop LQR run: states (STEPS+1, 4) and the work-energy residual (J) per period."""
    s, h = S0.copy(), DT / substeps
    states, residual = [s], [0.0]
    e0, work = float(energy(s, params)), 0.0
    for _ in range(STEPS):
        force = control(s)
        for _ in range(substeps):  # the work of F − b ẋ, trapezoid on each RK4 sub-step
            nxt = rk4_step(s, force, h, params, 1)
            work += 0.5 * h * ((force - params.b * s[1]) * s[1] + (force - params.b * nxt[1]) * nxt[1])
            s = nxt
        states.append(s)
        residual.append(float(energy(s, params)) - e0 - work)
    return np.array(states), np.array(residual)


def pymunk_run(params: SegwayParams, substeps: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Closed-loop LQR on pymunk: states, work-energy residual (J), pivot gap (m) per period."""
    world, h = RigidSegway(params, S0), DT / substeps
    states, residual, gaps = [world.state], [0.0], [0.0]
    e0, work = world.energy(), 0.0
    for _ in range(STEPS):
        force = control(world.state)
        for _ in range(substeps):  # one sub-step at a time: the same physics as advance(dt, substeps)
            v0 = world.cart.velocity.x
            world.advance(force=force, push=0.0, dt=h, substeps=1)
            # the friction is held over the sub-step at -b v0; the cart's displacement is v1 h
            work += (force - params.b * v0) * world.cart.velocity.x * h
        states.append(world.state)
        residual.append(world.energy() - e0 - work)
        gaps.append(world.pivot_gap)
    return np.array(states), np.array(residual), np.array(gaps)


def free_swing(substeps: int | None) -> np.ndarray:
    """|E(t) − E0| in J of a frictionless 1 rad swing about the hanging position (None: RK4, 1 ms)."""
    p = SegwayParams(b=0.0)
    s0 = np.array([0.0, 0.0, math.pi - 1.0, 0.0])
    e0 = float(energy(s0, p))
    out = [0.0]
    if substeps is None:
        s = s0.copy()
        for _ in range(STEPS):
            s = rk4_step(s, 0.0, DT, p, 10)
            out.append(abs(float(energy(s, p)) - e0))
    else:
        world = RigidSegway(p, s0)
        for _ in range(STEPS):
            world.advance(force=0.0, push=0.0, dt=DT, substeps=substeps)
            out.append(abs(world.energy() - e0))
    return np.array(out)


def wheeled_flat(substeps: int, iterations: int) -> tuple[np.ndarray, np.ndarray]:
    """Largest |wheeled − cart model| over 10 s against M + J/R² and against the plain M."""
    p, wheel = SegwayParams(), WheelParams()
    eq = dataclasses.replace(p, M=p.M + wheel.moment / wheel.radius**2)
    world = WheeledSegway(p, wheel, Terrain().profile(np.random.default_rng(0)), S0, iterations=iterations)
    s_eq, s_nom = S0.copy(), S0.copy()
    w_eq, w_nom = np.zeros(4), np.zeros(4)
    for _ in range(STEPS):
        world.advance(force=control(world.state), push=0.0, dt=DT, substeps=substeps)
        s_eq = rk4_step(s_eq, control(s_eq), DT, eq, 2)
        s_nom = rk4_step(s_nom, control(s_nom), DT, p, 2)
        w_eq = np.maximum(w_eq, np.abs(world.state - s_eq))
        w_nom = np.maximum(w_nom, np.abs(world.state - s_nom))
    return w_eq, w_nom


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--out", default="docs/rigid_body.png")
    args = parser.parse_args()
    p = SegwayParams()
    t = np.arange(STEPS + 1) * DT
    ref, ref_res = rk4_run(p)
    runs = {n: pymunk_run(p, n) for n in (2, 5, 10, 20, 50)}
    print("closed loop, LQR on a 1 m step, 10 s, max |pymunk - RK4| per state [x, xdot, theta, thetadot]:")
    errs = {}
    for n, (states, res, gaps) in runs.items():
        errs[n] = np.abs(states - ref).max(axis=0)
        print(
            f"  h = {DT / n * 1e3:4.1f} ms: {np.array2string(errs[n], precision=6)}"
            f"  work-energy residual max {np.abs(res).max():.3g} J, pivot gap max {gaps.max():.2e} m"
        )
    print(f"  RK4 (h = 1 ms) work-energy residual max {np.abs(ref_res).max():.3g} J")
    swings = {"RK4, h = 1 ms": free_swing(None)} | {
        f"pymunk, h = {DT / n * 1e3:g} ms": free_swing(n) for n in (10, 20, 40)
    }
    print("free 1 rad swing, b = 0, 10 s: energy lost")
    for label, drift in swings.items():
        print(f"  {label}: {drift[-1]:.4g} J (max {drift.max():.4g} J)")
    for n, it in ((10, 10), (20, 30)):
        w_eq, w_nom = wheeled_flat(n, it)
        print(
            f"wheeled, flat, {n} sub-steps / {it} iterations, 10 s: vs M + J/R² {np.array2string(w_eq, precision=5)}, "
            f"vs M {np.array2string(w_nom, precision=5)}"
        )

    fig, axes = plt.subplots(2, 3, figsize=(15, 8.5))
    ax = axes[0, 0]
    ax.plot(t, ref[:, 0], "k-", lw=2.5, label="x, Lagrangian RK4")
    ax.plot(t, runs[10][0][:, 0], "C1--", lw=1.5, label="x, pymunk h = 1 ms")
    ax.plot(t, 10 * ref[:, 2], "C0-", lw=2.5, label="10·θ, Lagrangian RK4")
    ax.plot(t, 10 * runs[10][0][:, 2], "C3--", lw=1.5, label="10·θ, pymunk h = 1 ms")
    ax.set(xlabel="t (s)", ylabel="x (m), 10·θ (rad)", title="LQR on a 1 m step: both backends")
    ax.legend(fontsize=8)
    ax = axes[0, 1]
    for n, style in ((5, ":"), (10, "-"), (50, "--")):
        ax.semilogy(
            t[1:], np.abs(runs[n][0][1:, 0] - ref[1:, 0]), "C1" + style, label=f"|Δx| (m), h = {DT / n * 1e3:g} ms"
        )
        ax.semilogy(
            t[1:], np.abs(runs[n][0][1:, 2] - ref[1:, 2]), "C0" + style, label=f"|Δθ| (rad), h = {DT / n * 1e3:g} ms"
        )
    ax.set(xlabel="t (s)", ylabel="|pymunk − RK4|", title="Difference along the run")
    ax.legend(fontsize=7, ncol=2)
    ax = axes[0, 2]
    hs = np.array([DT / n for n in errs]) * 1e3
    ex = np.array([errs[n][0] for n in errs])
    eth = np.array([errs[n][2] for n in errs])
    ax.loglog(hs, ex, "o-", color="C1", label="max |Δx| (m)")
    ax.loglog(hs, eth, "s-", color="C0", label="max |Δθ| (rad)")
    ax.loglog(hs, ex[2] * hs / hs[2], "k:", label="slope 1 (first order)")
    ax.set(xlabel="pymunk sub-step h (ms)", ylabel="max over 10 s", title="Convergence: the gap is solver error")
    ax.set_xticks(hs, [f"{h:g}" for h in hs])
    ax.minorticks_off()
    ax.legend(fontsize=8)
    ax = axes[1, 0]
    for label, drift in swings.items():
        ax.semilogy(t[1:], np.maximum(drift[1:], 1e-12), label=label)
    ax.set(xlabel="t (s)", ylabel="|E(t) − E(0)| (J)", title="Energy drift, free 1 rad swing, b = 0 (E swing = 766 J)")
    ax.legend(fontsize=8)
    ax = axes[1, 1]
    ax.plot(t, ref_res, "k-", lw=2, label="Lagrangian RK4, h = 1 ms")
    for n in (5, 10, 20):
        ax.plot(t, runs[n][1], label=f"pymunk, h = {DT / n * 1e3:g} ms")
    ax.set(xlabel="t (s)", ylabel="E − E(0) − ∫(F − bẋ)ẋ dt (J)", title="Energy drift while balancing (LQR, 1 m step)")
    ax.legend(fontsize=8, loc="center right")
    ax = axes[1, 2]
    for n in (5, 10, 20):
        ax.semilogy(t[1:], np.maximum(runs[n][2][1:], 1e-12), label=f"h = {DT / n * 1e3:g} ms")
    ax.set(xlabel="t (s)", ylabel="pivot gap (m), floor 1e-12", title="pymunk joint: rider anchor to platform")
    ax.legend(fontsize=8)
    for a in axes.flat:
        a.grid(True, which="both", alpha=0.3)
    fig.suptitle("SegwayRigid-v0 (pymunk) against Segway-v0 (Lagrangian, RK4): 100 kg rider, Table 1 parameters")
    fig.tight_layout()
    directory = os.path.dirname(os.path.abspath(args.out))
    fd, tmp = tempfile.mkstemp(suffix=".png", dir=directory)
    os.close(fd)
    try:
        fig.savefig(tmp, dpi=90)
        os.chmod(tmp, 0o644)
        os.replace(tmp, args.out)
    finally:
        if os.path.exists(tmp):
            os.remove(tmp)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
