"""The shared evaluator of segway-gym: scenarios, metrics, frequency analysis and the leaderboard.

Kept minimal on purpose: importing :mod:`eval` loads nothing, so the heavy plotting code is only
imported by whoever needs it. The paper reproduction lives apart, in the :mod:`paper` package. Start with
:mod:`eval.scenarios`, :mod:`eval.runner` and :mod:`eval.leaderboard`.
"""
