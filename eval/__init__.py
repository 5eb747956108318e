"""The shared evaluator of segway-gym: scenarios, metrics, frequency analysis and the leaderboard.

Kept minimal on purpose: importing :mod:`eval` loads nothing, so ``eval.paper`` (the paper
reproduction) and the heavy plotting code are only imported by whoever needs them. Start with
:mod:`eval.scenarios`, :mod:`eval.runner` and :mod:`eval.leaderboard`.
"""
