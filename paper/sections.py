"""The paper's observer, MRAC and mass-uncertainty figures (Figs. 10–11, 13–16, 19–20) and their claims."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from numpy.typing import NDArray

import segway_env  # noqa: F401 - registers the env ids
from baselines import LQRAgent, MRACAgent, ObserverLQRAgent, PIDAgent, rollout, step_metrics
from paper.common import FAST_RATE, FIGURES, MASSES, ZERO, Claim
from paper.common import save as _save
from paper.common import step_env as _step_env
from paper.common import verdict as _verdict
from segway_env.dynamics import OUTPUT_MATRIX

__all__ = ["mrac_sine", "observer", "step_mass"]

FloatArray = NDArray[np.float64]


def observer(out: Path, claims: list[Claim]) -> None:
    """Figs. 10–11 and 13–14: the Kalman estimates, the estimated output, the estimation error."""
    import matplotlib.pyplot as plt

    agent = ObserverLQRAgent()
    env = gym.make("SegwayMeasured-v0", rider_mass_range=None)
    obs, info = env.reset(seed=0, options={"reference": "step", "initial_state": [0.0, 0.0, 0.02, 0.0]})
    # The filter's a-priori state is [x, ẋ, θ, θ̇, d] (d: the terrain force at the cart, started at 0 N).
    wrong: Any = (np.r_[info["state"] + np.array([0.2, 0.0, -0.02, 0.0]), 0.0][None, :],)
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
    # The filter's own model (Af, Bf, Cf) carries the terrain-force state d after the plant's four.
    Ad, Bd, M, C = agent.Ad, agent.Bd, agent.M, OUTPUT_MATRIX
    x_lin = np.zeros(4)
    s_pred = np.zeros(agent.n_filter)
    target = np.zeros(agent.n_filter)
    target[0] = 1.0
    lin_err = []
    for _ in range(1000):
        post = s_pred + M @ (C @ x_lin - agent.Cf @ s_pred)
        force = float(-(agent.Kf @ (post - target))[0])
        lin_err.append(np.abs(C @ x_lin - agent.Cf @ post).max())
        x_lin = Ad @ x_lin + Bd[:, 0] * force
        s_pred = agent.Af @ post + agent.Bf[:, 0] * force
    lin_max = float(np.max(lin_err))
    clean = rollout(
        ObserverLQRAgent(),
        gym.make("SegwayMeasured-v0", rider_mass_range=None, sensor_noise_std=0.0),
        seed=0,
        options={"reference": "step", "initial_state": ZERO},
    )
    clean_pred = np.array([m_[0][0][:4] for m_ in clean.memories])  # memories[k]: a-priori estimate of states[k + 1]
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


def mrac_sine(out: Path, claims: list[Claim]) -> None:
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


def step_mass(out: Path, claims: list[Claim]) -> None:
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
