"""Multi-seed sweeps: train a grid of (algorithm × seed × hyperparameters), score every run with
the shared evaluator, and aggregate per agent family with an interquartile mean and a stratified
bootstrap interval over seeds (rliable-style). ``segway-sweep`` is the command line
(:mod:`sweep.cli`); the work runs in a local process pool or on Ray (``pip install
"segway-gym[ray]"``).
"""

from sweep.stats import iqm, stratified_bootstrap_ci

__all__ = ["iqm", "stratified_bootstrap_ci"]
