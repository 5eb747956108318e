"""Reproduce the paper's figures on the corrected model and check its claims (``segway-paper --out DIR``).

Writes, into ``DIR``:

- ``fig04_05_open_loop_impulse.png``: open-loop response to a force impulse (paper Figs. 4–5);
- ``fig07_08_lqr_step.png``: LQR on a 1 m step, cart and tilt (Figs. 7–8);
- ``fig10_11_observer_estimates.png``: Kalman estimates of position and tilt (Figs. 10–11);
- ``fig13_14_observer_output_error.png``: estimated output and estimation error (Figs. 13–14);
- ``fig15_16_mrac_sine.png``: MRAC tracking a sinusoid under rider-mass uncertainty (Figs. 15–16);
- ``fig17_18_bode_mass.png``: Bode plots of the LQR loop across rider masses, with ‖T‖∞ (Figs. 17–18);
- ``fig19_20_step_mass.png``: LQR step responses across rider masses (Figs. 19–20);
- ``paper_check.md``: one row per claim of the paper, our number, and whether the claim holds.

Every simulation is the nonlinear env (:mod:`segway_env`) or, where the paper's claim is about the
linear model, the linearisation; the controllers are the agents of :mod:`baselines`. The run is
deterministic (fixed seeds) and takes well under a minute.
"""

from __future__ import annotations

import argparse
import os
import tempfile
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import control
import gymnasium as gym
import numpy as np
from numpy.typing import NDArray

import segway_env  # noqa: F401 - registers the env ids
from baselines import (
    LQRAgent,
    LQRFeedForwardAgent,
    MRACAgent,
    ObserverLQRAgent,
    PIDAgent,
    closed_loop,
    rollout,
    step_metrics,
)
from baselines.rollout import Episode
from eval.frequency import hinf_norm, reference_transfer
from segway_env import SegwayParams
from segway_env.dynamics import OUTPUT_MATRIX, linearize, rk4_step

__all__ = ["FIGURES", "Claim", "main", "reproduce"]

FloatArray = NDArray[np.float64]

#: The figure files :func:`reproduce` writes.
FIGURES = (
    "fig04_05_open_loop_impulse.png",
    "fig07_08_lqr_step.png",
    "fig10_11_observer_estimates.png",
    "fig13_14_observer_output_error.png",
    "fig15_16_mrac_sine.png",
    "fig17_18_bode_mass.png",
    "fig19_20_step_mass.png",
)
#: Rider masses of the uncertainty figures, kg (the evaluator's sweep range).
MASSES = (40.0, 70.0, 100.0, 130.0, 160.0)
_ZERO = [0.0, 0.0, 0.0, 0.0]
#: MRAC learning rate (force in N) of Figs. 15–16: fast enough to show convergence within 10 s.
FAST_RATE = 5e5


@dataclass(frozen=True)
class Claim:
    """One row of ``paper_check.md``: where in the paper, what it claims, what we get, and the verdict."""

    where: str
    claim: str
    ours: str
    verdict: str


# ---------------------------------------------------------------------------------------------- file output
def _write_atomic(path: Path, write: Callable[[str], None]) -> None:
    """Call ``write(tmp)`` on a temporary file next to ``path``, then move it into place."""
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=path.suffix)
    os.close(fd)
    try:
        write(tmp)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def _save(fig: Any, path: Path) -> None:
    import matplotlib.pyplot as plt

    fig.tight_layout()
    _write_atomic(path, lambda tmp: fig.savefig(tmp, dpi=110, format="png"))
    plt.close(fig)


def _step_env(agent: Any, rider_mass: float, reference: str = "step", **env_kwargs: Any) -> Episode:
    env = gym.make(agent.env_id, rider_mass_range=None, **env_kwargs)
    return rollout(
        agent, env, seed=0, options={"reference": reference, "rider_mass": rider_mass, "initial_state": _ZERO}
    )


def _verdict(holds: bool, yes: str, no: str) -> str:
    """``yes`` if the claim holds on our numbers, else ``no``: every verdict is computed, none typed in."""
    return yes if holds else no


# ---------------------------------------------------------------------------------------------- sections
def _open_loop(out: Path, claims: list[Claim]) -> None:
    """Figs. 4–5: a 1 N·s force impulse on the upright, uncontrolled, nonlinear and linear."""
    import matplotlib.pyplot as plt

    p = SegwayParams()
    A, B = linearize(p)
    dt, horizon, impulse = 0.001, 2.0, 1.0
    t = np.arange(0.0, horizon + dt / 2, dt)
    s = np.zeros(4)
    traj = [s]
    for k in range(1, len(t)):
        force = impulse / 0.01 if k * dt <= 0.01 + 1e-12 else 0.0  # 100 N for 10 ms
        s = rk4_step(s, force, dt, p)
        traj.append(s)
        if abs(s[2]) > np.pi / 2:  # the rider is on the floor; stop plotting the nonlinear model
            break
    states = np.array(traj)
    tn = t[: len(states)]
    lin = control.impulse_response(control.ss(A, B * impulse, np.eye(4), np.zeros((4, 1))), T=t)
    lin_out = np.asarray(lin.outputs).reshape(4, -1)
    xl, thl = lin_out[0], lin_out[2]
    eig = np.linalg.eigvals(A)
    fig, ax = plt.subplots(2, 1, figsize=(7, 6), sharex=True)
    ax[0].plot(tn, states[:, 0], label="nonlinear model")
    ax[0].plot(t, xl, "--", label="linearisation")
    ax[0].set_ylabel("cart position x [m]")
    ax[0].set_ylim(-2.0, 2.0)
    ax[0].set_title("Figs. 4–5: open loop, 1 N·s force impulse at t = 0 (no controller)")
    ax[0].legend()
    ax[1].plot(tn, states[:, 2], label="nonlinear model")
    ax[1].plot(t, thl, "--", label="linearisation")
    ax[1].axhline(-0.6, color="grey", lw=0.8, ls=":", label="env fall angle")
    ax[1].set_ylim(-np.pi / 2 - 0.1, 0.3)
    ax[1].set_ylabel("tilt θ [rad]")
    ax[1].set_xlabel("time [s]")
    ax[1].legend()
    _save(fig, out / FIGURES[0])

    t01 = float(tn[np.argmax(np.abs(states[:, 2]) > 0.1)])
    t06 = float(tn[np.argmax(np.abs(states[:, 2]) > 0.6)])
    claims.append(
        Claim(
            "§3.2, Eq. 15",
            "The upright equilibrium is unstable in open loop.",
            f"eigenvalues of A: {', '.join(f'{v.real:.4f}' for v in sorted(eig, key=lambda v: v.real))} rad/s",
            _verdict(bool(eig.real.max() > 1e-6), f"holds (a pole at +{eig.real.max():.4f} rad/s)", "wrong"),
        )
    )
    claims.append(
        Claim(
            "§3.2, Fig. 5",
            "After an impulse the angle increases exponentially from 9 s onwards.",
            f"after a 1 N·s impulse |θ| passes 0.1 rad at t = {t01:.2f} s and the fall angle 0.6 rad at {t06:.2f} s "
            "(time constant 1/7.6 s = 0.13 s)",
            _verdict(
                t01 >= 9.0,
                "holds",
                "wrong (docs/model.md erratum 6): the angle diverges within about a second, not from 9 s",
            ),
        )
    )


def _ranks(claims: list[Claim]) -> None:
    A, B = linearize(SegwayParams())
    ctrb = control.ctrb(A, B)
    obsv = control.obsv(A, OUTPUT_MATRIX)
    claims.append(
        Claim(
            "§4.1, Eqs. 16–19",
            "The controllability and observability matrices have rank 4.",
            f"rank ctrb = {np.linalg.matrix_rank(ctrb)}, rank obsv (C = [x, θ]) = {np.linalg.matrix_rank(obsv)}",
            _verdict(np.linalg.matrix_rank(ctrb) == 4 == np.linalg.matrix_rank(obsv), "holds", "wrong"),
        )
    )
    claims.append(
        Claim(
            "§4.1, Eq. 17",
            "C₀ (printed) has B₂ = 0.0324, B₄ = 0.0187.",
            f"Table 1 gives B₂ = {B[1, 0]:.4f}, B₄ = {B[3, 0]:.4f}; Eq. 16 also omits AB from [B A²B …]",
            _verdict(
                abs(B[1, 0] - 0.0324) < 5e-5,
                "holds",
                "wrong numbers (docs/model.md errata 4, 5): they follow from M = 30, m = 50, b = 0.22 with θ flipped",
            ),
        )
    )


def _lqr_step(out: Path, claims: list[Claim]) -> None:
    """Figs. 7–8: the LQR on a 1 m step at the nominal rider."""
    import matplotlib.pyplot as plt

    agent = LQRAgent()
    ep = _step_env(agent, 100.0)
    m = step_metrics(ep)
    fig, ax = plt.subplots(2, 1, figsize=(7, 6), sharex=True)
    ax[0].plot(ep.time, ep.references, "k--", lw=1, label="reference r")
    ax[0].plot(ep.time, ep.states[:, 0], label="cart x (LQR)")
    ax[0].set_ylabel("cart position [m]")
    ax[0].set_title(f"Figs. 7–8: LQR, 1 m step, 100 kg rider (2 % settling {m['settling_time']:.2f} s)")
    ax[0].legend()
    ax[1].plot(ep.time, ep.states[:, 2], color="C1", label="tilt θ")
    ax[1].axhline(0.0, color="k", lw=0.6)
    ax[1].set_ylabel("tilt θ [rad]")
    ax[1].set_xlabel("time [s]")
    ax[1].legend()
    _save(fig, out / FIGURES[1])
    theta_settle = float(ep.time[np.nonzero(np.abs(ep.states[:, 2]) > 0.01)[0][-1] + 1])
    claims.append(
        Claim(
            "§4.2, Fig. 7",
            "Under LQR the cart converges to about 1 m with a slight overshoot and a rapidly damped transient.",
            f"x(10 s) = {ep.states[-1, 0]:.4f} m, overshoot {100 * m['overshoot']:.1f} %, 2 % settling "
            f"{m['settling_time']:.2f} s; the cart first backs off to {ep.states[:, 0].min():.2f} m "
            "(non-minimum phase, not mentioned by the paper)",
            _verdict(abs(ep.states[-1, 0] - 1.0) < 0.02 and m["overshoot"] < 0.1, "holds", "does not hold"),
        )
    )
    claims.append(
        Claim(
            "§4.2, Fig. 8",
            "The tilt is stabilised at about 0 rad with rapidly damped oscillations.",
            f"max |θ| = {m['max_tilt']:.3f} rad, |θ| < 0.01 rad from t = {theta_settle:.2f} s",
            _verdict(theta_settle < 5.0, "holds", "does not hold"),
        )
    )


def _observer(out: Path, claims: list[Claim]) -> None:
    """Figs. 10–11 and 13–14: the Kalman estimates, the estimated output, the estimation error."""
    import matplotlib.pyplot as plt

    agent = ObserverLQRAgent()
    env = gym.make("SegwayMeasured-v0", rider_mass_range=None)
    obs, info = env.reset(seed=0, options={"reference": "step", "initial_state": [0.0, 0.0, 0.02, 0.0]})
    wrong: Any = ((info["state"] + np.array([0.2, 0.0, -0.02, 0.0]))[None, :],)
    times, true, est, meas = [], [], [], []
    state = wrong
    for _ in range(1000):
        action, state = agent.predict(obs[None, :], state=state)
        times.append(info["time"])
        true.append(info["state"])
        est.append(agent.last_estimate[0].copy())
        meas.append(obs[:2].astype(np.float64))
        obs, _, terminated, _, info = env.step(action[0])
        if terminated:
            break
    t, s, e, y = np.array(times), np.array(true), np.array(est), np.array(meas)
    err = s - e
    late = t >= 1.0
    rms = np.sqrt(np.mean(err[late] ** 2, axis=0))

    fig, ax = plt.subplots(2, 1, figsize=(7, 6), sharex=True)
    for i, (k, label, unit) in enumerate(((0, "cart position", "m"), (2, "tilt θ", "rad"))):
        ax[i].plot(t, y[:, i], ".", ms=1.5, color="0.6", label="measured y (noisy)")
        ax[i].plot(t, s[:, k], label="true")
        ax[i].plot(t, e[:, k], "--", label="Kalman estimate")
        ax[i].set_ylabel(f"{label} [{unit}]")
        ax[i].legend(loc="lower right" if k == 0 else "upper right")
    ax[0].set_title("Figs. 10–11: Kalman-LQR, 1 m step, estimate started 0.2 m off")
    ax[1].set_xlabel("time [s]")
    _save(fig, out / FIGURES[2])

    # The paper's noise-free "error ~ 1e-16": the filter on its own linear model, exact start.
    Ad, Bd, K, M, C = agent.Ad, agent.Bd, agent.K, agent.M, OUTPUT_MATRIX
    x_lin = np.zeros(4)
    s_pred = np.zeros(4)
    lin_err = []
    for _ in range(1000):
        post = s_pred + M @ (C @ x_lin - C @ s_pred)
        force = float(-(K @ (post - np.array([1.0, 0.0, 0.0, 0.0])))[0])
        lin_err.append(np.abs(C @ (x_lin - post)).max())
        x_lin = Ad @ x_lin + Bd[:, 0] * force
        s_pred = Ad @ post + Bd[:, 0] * force
    lin_max = float(np.max(lin_err))
    clean = rollout(
        ObserverLQRAgent(),
        gym.make("SegwayMeasured-v0", rider_mass_range=None, sensor_noise_std=0.0),
        seed=0,
        options={"reference": "step", "initial_state": _ZERO},
    )
    clean_pred = np.array([m_[0][0] for m_ in clean.memories])  # memories[k]: a-priori estimate of states[k + 1]
    clean_max = float(np.abs((clean_pred - clean.states[1:]) @ C.T).max())

    fig, ax = plt.subplots(2, 1, figsize=(7, 6), sharex=True)
    ax[0].plot(t, s[:, 0], label="true x")
    ax[0].plot(t, e[:, 0], "--", label="estimated x̂")
    ax[0].plot(t, s[:, 2], label="true θ")
    ax[0].plot(t, e[:, 2], "--", label="estimated θ̂")
    ax[0].set_ylabel("output [m, rad]")
    ax[0].set_title("Figs. 13–14: estimated output and its error (noise 5 mm, 2 mrad)")
    ax[0].legend(ncol=2)
    ax[1].plot(t, err[:, 0], color="k", lw=0.8, label="x − x̂ [m]")
    ax[1].plot(t, err[:, 2], color="g", lw=0.8, label="θ − θ̂ [rad]")
    ax[1].set_ylim(-0.05, 0.05)
    ax[1].set_ylabel("estimation error")
    ax[1].set_xlabel("time [s]")
    ax[1].legend()
    _save(fig, out / FIGURES[3])
    claims.append(
        Claim(
            "§4.3, Figs. 10–11",
            "The estimate follows the true position and tilt without significant deviation.",
            f"from a 0.2 m / 0.02 rad wrong start, after 1 s RMS error {1000 * rms[0]:.1f} mm and "
            f"{1000 * rms[2]:.2f} mrad (sensor noise 5 mm, 2 mrad)",
            _verdict(bool(rms[0] < 0.01 and rms[2] < 0.004), "holds (to the sensor-noise level)", "does not hold"),
        )
    )
    claims.append(
        Claim(
            "§4.4, Fig. 14",
            "The output estimation error is of the order of 1e-16 (RMSE ≈ 0).",
            f"linear plant = filter model, no noise, exact start: max error {lin_max:.1e}; nonlinear plant, no "
            f"noise: {clean_max:.1e}; with the env's sensor noise: RMS {1000 * rms[0]:.1f} mm, {1000 * rms[2]:.2f} mrad",
            _verdict(
                lin_max < 1e-12 and clean_max > 1e-9,
                "holds only in the trivial case (the filter's own linear model, no noise, exact start); "
                "with nonlinearity or noise the error is physical, not 1e-16",
                "see numbers",
            ),
        )
    )


def _mrac_sine(out: Path, claims: list[Claim]) -> None:
    """Figs. 15–16: MRAC on a 1 m, 1 rad/s sinusoid, riders of 40, 100 and 160 kg.

    Drawn with the paper's pure law (:meth:`baselines.MRACAgent.paper_table2`) at Γ = 5·10⁵, the
    rate at which the convergence the paper describes is visible within 10 s; the model-following
    error of Table 2's 5·10³ and of the agent's default robust law is reported beside it.
    """
    import matplotlib.pyplot as plt

    masses = (40.0, 100.0, 160.0)
    fig, ax = plt.subplots(3, 1, figsize=(8, 8.5), sharex=True)
    err_first: dict[float, float] = {}
    err_last: dict[float, float] = {}
    err_table2: dict[float, float] = {}
    err_default: dict[float, float] = {}
    for j, mass in enumerate(masses):
        ep = _step_env(MRACAgent.paper_table2(gamma_x=FAST_RATE, gamma_r=FAST_RATE), mass, reference="sine")
        sm = np.array([mem[0][0] for mem in ep.memories])  # memories[k][0]: s_m at the time of states[k + 1]
        e = ep.states[1:] - sm
        t = ep.time[1:]
        err_first[mass] = float(np.abs(e[t <= 2.0, 0]).max())
        err_last[mass] = float(np.abs(e[t >= 8.0, 0]).max())
        tab = _step_env(MRACAgent.paper_table2(), mass, reference="sine")
        e2 = tab.states[1:] - np.array([mem[0][0] for mem in tab.memories])
        err_table2[mass] = float(np.abs(e2[tab.time[1:] >= 8.0, 0]).max())
        dflt = _step_env(MRACAgent(), mass, reference="sine")
        e3 = dflt.states[1:] - np.array([mem[0][0] for mem in dflt.memories])
        err_default[mass] = float(np.abs(e3[dflt.time[1:] >= 8.0, 0]).max())
        color = f"C{j}"
        if j == 0:
            ax[0].plot(ep.time, ep.references, "k--", lw=0.8, label="reference r")
            ax[0].plot(t, sm[:, 0], color="k", lw=2.5, alpha=0.3, label="reference model x_m")
            ax[1].plot(t, sm[:, 2], color="k", lw=2.5, alpha=0.3, label="reference model θ_m")
        ax[0].plot(t, ep.states[1:, 0], color=color, lw=1, label=f"x, {mass:.0f} kg")
        ax[1].plot(t, ep.states[1:, 2], color=color, lw=1, label=f"θ, {mass:.0f} kg")
        ax[2].semilogy(t, np.abs(e[:, 0]) + 1e-6, color=color, lw=1, label=f"Γ = 5e5, {mass:.0f} kg")
        ax[2].semilogy(
            tab.time[1:],
            np.abs(e2[:, 0]) + 1e-6,
            color=color,
            lw=0.8,
            ls=":",
            label=f"Γ = 5e3 (Table 2), {mass:.0f} kg",
        )
    ax[0].set_ylabel("cart position [m]")
    ax[0].set_title("Figs. 15–16: MRAC (Γ = 5e5), 1 m, 1 rad/s sine, riders 40 / 100 / 160 kg")
    ax[0].legend(ncol=3, fontsize=7, loc="lower left")
    ax[1].set_ylabel("tilt θ [rad]")
    ax[1].legend(ncol=2, fontsize=7, loc="lower left")
    ax[2].set_ylabel("|x − x_m| [m]")
    ax[2].set_ylim(1e-5, 1.0)
    ax[2].set_xlabel("time [s]")
    ax[2].legend(ncol=2, fontsize=7, loc="upper right")
    _save(fig, out / FIGURES[4])
    txt = "; ".join(
        f"{m:.0f} kg: {100 * err_first[m]:.1f} cm → {100 * err_last[m]:.1f} cm (last 2 s with Table 2's 5e3: "
        f"{100 * err_table2[m]:.1f} cm, with the agent's default: {100 * err_default[m]:.1f} cm)"
        for m in masses
    )
    off = [m for m in masses if m != 100.0]
    converges = all(err_last[m] < err_first[m] for m in off)
    claims.append(
        Claim(
            "§5.2.2, Figs. 15–16",
            "With the Table 2 rates the MRAC output converges to the reference model despite mass uncertainty.",
            f"max |x − x_m| in the first 2 s → last 2 s, Γ = 5e5: {txt}",
            _verdict(converges, "holds with Γ = 5·10⁵ (force in N)", "does not hold with Γ = 5·10⁵")
            + _verdict(
                all(err_table2[m] > 2 * err_last[m] for m in off),
                "; with Table 2's 5·10³ in this scaling the error does not shrink within 10 s",
                "; Table 2's 5·10³ does as well",
            )
            + "; the paper's pure law at 5·10⁵ is fragile to unmodelled delay, so the agent's default is a "
            "robust law (normalised, dead zone, projection; see MRACAgent)",
        )
    )


def _bode(out: Path, claims: list[Claim]) -> None:
    """Figs. 17–18: Bode plots of the LQR loop from r to x and to θ across rider masses."""
    import matplotlib.pyplot as plt

    agent = LQRAgent()
    omega = np.logspace(-2, np.log10(0.9 * np.pi / agent.dt), 500)
    fig, ax = plt.subplots(2, 2, figsize=(11, 6.5), sharex=True)
    norms_x, norms_t, peaks = {}, {}, {}
    bw, dc = {}, {}
    for j, mass in enumerate(MASSES):
        cl = closed_loop(agent, SegwayParams(m=mass))
        tx, tt = cl["x", "r"], cl["theta", "r"]
        norms_x[mass] = float(control.norm(tx, "inf", method="scipy"))
        norms_t[mass] = float(control.norm(tt, "inf", method="scipy"))
        hx = np.asarray(tx.frequency_response(omega).complex).ravel()
        ht = np.asarray(tt.frequency_response(omega).complex).ravel()
        peaks[mass] = float(omega[np.argmax(np.abs(ht))])
        bw[mass] = float(omega[np.argmax(np.abs(hx) < 1 / np.sqrt(2))])
        dc[mass] = float(np.abs(hx[0]))
        lab = f"{mass:.0f} kg, ‖T‖∞ = {norms_x[mass]:.3f}"
        ax[0, 0].semilogx(omega, 20 * np.log10(np.abs(hx)), color=f"C{j}", label=lab)
        ax[1, 0].semilogx(omega, np.degrees(np.unwrap(np.angle(hx))), color=f"C{j}")
        ax[0, 1].semilogx(
            omega, 20 * np.log10(np.abs(ht)), color=f"C{j}", label=f"{mass:.0f} kg, ‖T‖∞ = {norms_t[mass]:.3f}"
        )
        ax[1, 1].semilogx(omega, np.degrees(np.unwrap(np.angle(ht))), color=f"C{j}")
    ax[0, 0].set_title("Fig. 17: LQR loop, r → cart x (ṙ path off, paper Eq. 56)")
    ax[0, 1].set_title("Fig. 18: LQR loop, r → tilt θ (rad/m, ṙ path off)")
    ax[0, 0].set_ylabel("magnitude [dB]")
    ax[1, 0].set_ylabel("phase [deg]")
    ax[0, 0].set_ylim(-60, 5)
    for a in ax[1]:
        a.set_xlabel("ω [rad/s]")
    for a in ax.ravel():
        a.grid(True, which="both", lw=0.3)
    ax[0, 0].legend(fontsize=8)
    ax[0, 1].legend(fontsize=8)
    _save(fig, out / FIGURES[5])
    worst = max(norms_x, key=lambda k: norms_x[k])
    # The paper's loop (Eq. 56, B_m = B K_r) feeds the position reference only, as LQRAgent (Eq. 59) does;
    # the lqr-ff row also feeds the reference rate forward: give its number beside.
    ff = LQRFeedForwardAgent()
    with_rate = hinf_norm(reference_transfer(closed_loop(ff, SegwayParams(m=100.0))[["x"], ["r", "r_dot"]]))
    claims.append(
        Claim(
            "§6.1, Fig. 17",
            "Cart position: unity gain over 0.01–0.2 rad/s, low-pass above, curves superimposed across masses.",
            "−3 dB bandwidth " + ", ".join(f"{m:.0f} kg: {bw[m]:.2f}" for m in MASSES) + " rad/s",
            _verdict(
                all(abs(dc[m] - 1.0) < 0.01 for m in MASSES) and min(bw.values()) > 0.2,
                "holds (low-pass, unity gain below 0.2 rad/s); the curves separate around the bandwidth",
                "does not hold",
            ),
        )
    )
    claims.append(
        Claim(
            "§6.1, Fig. 18",
            "Pendulum: band-pass with a resonance peak at 1 rad/s.",
            "peak of |T_rθ| at " + ", ".join(f"{m:.0f} kg: {peaks[m]:.2f}" for m in MASSES) + " rad/s",
            _verdict(
                all(0.7 < peaks[m] < 1.4 for m in MASSES),
                "holds",
                f"band-pass holds; the peak is at {min(peaks.values()):.1f}–{max(peaks.values()):.1f} rad/s, not 1 rad/s",
            ),
        )
    )
    claims.append(
        Claim(
            "§6.1, Eq. 57",
            "‖T‖∞ < 1 is not violated under mass uncertainty.",
            "‖T_rx‖∞ = "
            + ", ".join(f"{m:.0f} kg: {norms_x[m]:.4f}" for m in MASSES)
            + " (control.norm, method='scipy'), position reference only as in Eq. 56; ‖T_rθ‖∞ ≤ "
            + f"{max(norms_t.values()):.3f} rad/m. With lqr-ff's ṙ feed-forward "
            + f"‖T_rx‖∞ = {with_rate:.2f} at 100 kg: the sine is amplified, not just passed",
            _verdict(
                norms_x[worst] < 1.0,
                "holds",
                "wrong: ‖T_rx‖∞ ≥ |T(0)| = 1 for any loop with zero steady-state error, and it reaches "
                f"{norms_x[worst]:.3f} at {worst:.0f} kg (the overshooting light rider)",
            ),
        )
    )


def _step_mass(out: Path, claims: list[Claim]) -> None:
    """Figs. 19–20: LQR step responses across rider masses; PID beside it for the §1 claim."""
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(2, 1, figsize=(7, 6.5), sharex=True)
    metrics = {}
    falls = []
    for j, mass in enumerate(MASSES):
        ep = _step_env(LQRAgent(), mass)
        metrics[mass] = step_metrics(ep)
        if ep.fell:
            falls.append(mass)
        ax[0].plot(ep.time, ep.states[:, 0], color=f"C{j}", label=f"{mass:.0f} kg")
        ax[1].plot(ep.time, ep.states[:, 2], color=f"C{j}", label=f"{mass:.0f} kg")
    ax[0].axhline(1.0, color="k", ls="--", lw=0.8)
    ax[0].set_ylabel("cart position [m]")
    ax[0].set_title("Figs. 19–20: LQR (designed for 100 kg), 1 m step, riders 40–160 kg")
    ax[0].legend(ncol=3, fontsize=8)
    ax[1].set_ylabel("tilt θ [rad]")
    ax[1].set_xlabel("time [s]")
    _save(fig, out / FIGURES[6])
    ts = [metrics[m]["settling_time"] for m in MASSES]
    os_ = [100 * metrics[m]["overshoot"] for m in MASSES]
    claims.append(
        Claim(
            "§6.2, Figs. 19–20",
            "The LQR step response stays stable and converges to the same final position for all masses, "
            "with minimal variation of overshoot and response time.",
            f"falls: {falls or 'none'} in 40–160 kg; final error ≤ {max(metrics[m]['steady_state_error'] for m in MASSES) * 1000:.1f} mm; "
            f"2 % settling {min(ts):.2f}–{max(ts):.2f} s; overshoot {min(os_):.1f}–{max(os_):.1f} %",
            _verdict(
                not falls and max(ts) < 1.3 * min(ts),
                "holds",
                f"stability and final position hold{' (no fall)' if not falls else ''}; the settling time varies by a "
                f"factor of {max(ts) / min(ts):.1f} and light riders overshoot",
            ),
        )
    )
    lqr, pid = _step_env(LQRAgent(), 100.0), _step_env(PIDAgent(), 100.0)
    pid_falls = [m for m in MASSES if _step_env(PIDAgent(), m, reference="sine").fell]
    claims.append(
        Claim(
            "§1, abstract",
            "PID control shows limited tracking performance compared to LQR.",
            f"1 m step, 100 kg: PID settles in {step_metrics(pid)['settling_time']:.2f} s (LQR "
            f"{step_metrics(lqr)['settling_time']:.2f} s), cost {-pid.rewards.sum():.2f} vs {-lqr.rewards.sum():.2f}; "
            f"on the 1 m, 1 rad/s sine the PID drops riders of {', '.join(f'{m:.0f}' for m in pid_falls)} kg",
            _verdict(
                step_metrics(pid)["settling_time"] > step_metrics(lqr)["settling_time"]
                and -pid.rewards.sum() > -lqr.rewards.sum(),
                "holds for our classically tuned cascade",
                "does not hold for our cascade",
            ),
        )
    )


# ---------------------------------------------------------------------------------------------- report
def _markdown(claims: Sequence[Claim]) -> str:
    def cell(text: str) -> str:
        return text.replace("|", "\\|").replace("\n", " ")

    lines = [
        "# Paper check",
        "",
        "Claims of Kankeu Kenne et al., *Adaptive and robust control for uncertainty management in autonomous "
        "vehicles: the case of Segway*, checked on the corrected model by `segway-paper`. Figures are in this directory; the derivation and errata are in the repository's docs/model.md.",
        "",
        "| Where | Paper's claim | Our number | Verdict |",
        "|---|---|---|---|",
    ]
    lines += [f"| {cell(c.where)} | {cell(c.claim)} | {cell(c.ours)} | {cell(c.verdict)} |" for c in claims]
    lines += [
        "",
        "Model errata (docs/model.md §6): Eq. 3 drops ½Iθ̇²; Eq. 6 has the hanging-pendulum sign; Eq. 12 shifts "
        "rows 2 and 4 one column left; Eqs. 17/19 are not computed from Table 1; Eq. 16 omits AB; Fig. 5's "
        "9 s divergence is not this model.",
        "",
    ]
    return "\n".join(lines)


def reproduce(out: str | os.PathLike[str]) -> list[Claim]:
    """Write every figure of :data:`FIGURES` and ``paper_check.md`` into ``out``; return the claims.

    Raises
    ------
    ValueError
        If ``out`` exists and is not a directory.
    """
    import matplotlib

    matplotlib.use("Agg")
    path = Path(out)
    if path.exists() and not path.is_dir():
        raise ValueError(f"out must be a directory, got the file {str(path)!r}; pass a directory path")
    path.mkdir(parents=True, exist_ok=True)
    claims: list[Claim] = []
    _open_loop(path, claims)
    _ranks(claims)
    _lqr_step(path, claims)
    _observer(path, claims)
    _mrac_sine(path, claims)
    _bode(path, claims)
    _step_mass(path, claims)
    text = _markdown(claims)

    def write(tmp: str) -> None:
        Path(tmp).write_text(text, encoding="utf-8")

    _write_atomic(path / "paper_check.md", write)
    return claims


def main(argv: Sequence[str] | None = None) -> int:
    """Console entry point ``segway-paper --out DIR``."""
    parser = argparse.ArgumentParser(
        prog="segway-paper", description="Regenerate the paper's figures on the corrected model and check its claims."
    )
    parser.add_argument("--out", default="figs", help="directory to write the PNG figures and paper_check.md into")
    args = parser.parse_args(argv)
    claims = reproduce(args.out)
    print(f"wrote {len(FIGURES)} figures and paper_check.md ({len(claims)} claims) to {args.out}")
    for c in claims:
        print(f"- {c.where}: {c.verdict}")
    return 0


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
