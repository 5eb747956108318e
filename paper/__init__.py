"""The paper reproduction of segway-gym, apart from the evaluator (``segway-paper --out DIR``).

Regenerates the figures of Kankeu Kenne et al., "Adaptive and robust control for uncertainty
management in autonomous vehicles: the case of Segway", on the corrected model and checks the
paper's claims against our numbers: :func:`paper.reproduce.reproduce` and the console entry
point :func:`paper.reproduce.main`. It uses the evaluator's frequency tools
(:mod:`eval.frequency`) but the evaluator does not depend on it.
"""

from __future__ import annotations

__all__: list[str] = []
