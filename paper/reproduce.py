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
from collections.abc import Sequence
from pathlib import Path

import control
import numpy as np
from numpy.typing import NDArray

import segway_env  # noqa: F401 - registers the env ids
from baselines import LQRAgent, LQRFeedForwardAgent, closed_loop, step_metrics
from eval.cli_checks import OutputPathError, prepare_output_dir
from eval.frequency import hinf_norm, reference_transfer
from paper.common import FIGURES, MASSES, Claim
from paper.common import save as _save
from paper.common import step_env as _step_env
from paper.common import verdict as _verdict
from paper.common import write_atomic as _write_atomic
from paper.sections import mrac_sine as _mrac_sine
from paper.sections import observer as _observer
from paper.sections import step_mass as _step_mass
from segway_env import SegwayParams
from segway_env.dynamics import OUTPUT_MATRIX, linearize, rk4_step

__all__ = ["FIGURES", "Claim", "main", "reproduce"]

FloatArray = NDArray[np.float64]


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
    try:
        prepare_output_dir(args.out)  # before the figures are computed, not after
    except OutputPathError as exc:
        parser.exit(2, f"segway-paper: error: {exc}\n")
    claims = reproduce(args.out)
    print(f"wrote {len(FIGURES)} figures and paper_check.md ({len(claims)} claims) to {args.out}")
    for c in claims:
        print(f"- {c.where}: {c.verdict}")
    return 0


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
