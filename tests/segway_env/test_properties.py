"""Property tests: over parameters, initial states and action sequences, nothing non-finite leaves the env."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from segway_env import SegwayEnv, SegwayParams
from segway_env.config import MAX_POLE_DT, EnvConfig
from segway_env.dynamics import rk4_step, segway_rhs

positive = st.floats(min_value=0.1, max_value=500.0, allow_nan=False)
params_st = st.builds(
    SegwayParams,
    M=positive,
    m=positive,
    b=st.floats(min_value=0.0, max_value=50.0),
    l=st.floats(min_value=0.1, max_value=5.0),
    I=st.floats(min_value=0.01, max_value=50.0),
    g=st.floats(min_value=0.1, max_value=30.0),
)
actions_st = st.lists(st.floats(min_value=-1e6, max_value=1e6, allow_nan=False), min_size=1, max_size=60)


@settings(max_examples=60, deadline=None)
@given(
    params=params_st,
    state=st.tuples(st.floats(-5.0, 5.0), st.floats(-50.0, 50.0), st.floats(-0.6, 0.6), st.floats(-50.0, 50.0)),
    actions=actions_st,
    observe=st.sampled_from(["state", "measured"]),
)
def test_env_outputs_are_always_finite(
    params: SegwayParams, state: tuple[float, float, float, float], actions: list[float], observe: str
) -> None:
    # the control period must resolve the plant's unstable pole (EnvConfig refuses a longer one)
    dt = min(0.01, 0.9 * MAX_POLE_DT / EnvConfig(params=params, dt=1e-6).unstable_pole)
    env = SegwayEnv(params=params, rider_mass_range=None, observe=observe, dt=dt)
    obs, _ = env.reset(seed=0, options={"initial_state": list(state)})
    assert np.all(np.isfinite(obs)) and env.observation_space.contains(obs)
    for a in actions:
        obs, reward, terminated, _, info = env.step(np.array([a], dtype=np.float32))
        assert np.all(np.isfinite(obs)) and np.isfinite(reward) and env.observation_space.contains(obs)
        assert np.all(np.isfinite(info["state"]))
        if terminated:
            break


@settings(max_examples=100, deadline=None)
@given(
    params=params_st,
    state=st.lists(st.floats(-10.0, 10.0), min_size=4, max_size=4),
    force=st.floats(-1e4, 1e4),
)
def test_rhs_finite_and_rk4_consistent(params: SegwayParams, state: list[float], force: float) -> None:
    d = segway_rhs(0.0, state, force, params)
    assert np.all(np.isfinite(d))
    # one tiny RK4 step moves the state along the derivative: (step - s)/h - f = (h/2) J f + O(h²), plus rounding.
    # J f is estimated by a difference of f along f itself, so the bound follows the trajectory's curvature
    # (large where the derivative is small but changes fast, e.g. a fast spin through the upright).
    h = 1e-7
    step = rk4_step(state, force, h, params)
    curvature = segway_rhs(0.0, np.asarray(state) + h * d, force, params) - d  # ≈ h J f
    tol = 1e-3 * (1.0 + np.abs(d).max()) + np.abs(curvature).max()
    np.testing.assert_allclose((step - np.asarray(state)) / h, d, rtol=1e-3, atol=tol)
