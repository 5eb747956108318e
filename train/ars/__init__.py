"""``python -m train.ars``: augmented random search (Mania et al. 2018, ARS V2-t) of a linear ``-v1`` policy, batched.

Why: a deep-RL learner makes one Python env step and one policy call per env step; this search
evaluates all its candidate policies on the same episodes as rows of the evaluator's batched runner
(:func:`eval.runner.run_scenario`, native vector envs), so one iteration of ``2·n_delta·episodes``
ten-second episodes is one batched run. The objective is
the evaluator's own ``J`` (falls charged as the board charges them), on *training* episodes only:

- every episode draws a disturbance family of the board (:func:`segway_env.randomisation.family_variants`),
  a rider mass uniform in 40–160 kg, a reference and maybe a large initial tilt
  (:class:`segway_env.formulation.TrainingReferences`), with a seed ``≥ 2**40`` (no scenario's);
- checkpoint choice: every ``validate_every`` iterations the current policy runs a validation set
  drawn the same way from :data:`segway_env.randomisation.VALIDATION_SEED` (seeds ``VALIDATION_SEED + i``);
  the best mean ``J`` there is the run's policy. The benchmark's scenarios play no part.

The policy is :class:`agents.linear_policy.LinearPolicyAgent`: ``a = clip(w · f / scale)`` on the
``-v1`` features ``f``; ``scale`` is the running standard deviation of ``f`` over the rollouts
(ARS V2), frozen at the end. ``--seeds 0 1 2`` trains one run per seed and ships the median seed
(by validation ``J``) to the zoo with every seed's board score in ``seeds.json``.

The modules: :mod:`~train.ars.config` (the settings and the objective), :mod:`~train.ars.episodes`
(training and validation episodes, the batched population), :mod:`~train.ars.state` (the resumable
checkpoint), :mod:`~train.ars.search` (the search loop), :mod:`~train.ars.ship` (shipping the median
seed) and :mod:`~train.ars.cli` (the command line).

Example::

    python -m train.ars --seeds 0 1 2 --iterations 60 --out out/ars --name ars-linear
"""
