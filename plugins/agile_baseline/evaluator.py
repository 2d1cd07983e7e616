"""The ``baseline`` evaluator: worst-case displacement along the path, no belief model.

The honest simpler competitor to the AIF: a robot is as good as the largest
displacement it may make anywhere on the path, where the displacement at a
point is the force-normalized error Δx (paper eqs. 4-6, static or
configuration model, whatever the candidate carries) plus how far its
realized object position lies from the nominal one (the IK's residual and any
stall the deviation model predicts, ``Candidate.offset_m``; ``max_off_path_mm``
in the breakdown). Lower is better.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

from agile_core.evaluation import check_candidate, check_nominal
from agile_core.interfaces import Candidate, EvaluationContext, NominalPath, Score, StepScores

class BaselineEvaluator:
    """Score = max over path points of (Δx + |realized − nominal|), in mm."""

    name = "baseline"

    def __init__(self, include_residual: bool = True):
        self.include_residual = bool(include_residual)

    def _displacements(self, nominal: NominalPath, candidates: Sequence[Candidate]):
        pos = check_nominal(nominal, self.name)
        n = len(pos)
        out: list[tuple[np.ndarray, np.ndarray, np.ndarray] | None] = []
        for c in candidates:
            if not c.feasible:
                out.append(None)
                continue
            dx, real = check_candidate(c, n, self.name)
            resid = np.zeros(n) if real is None or not self.include_residual else np.linalg.norm(real - pos, axis=1)
            out.append((dx + resid, dx, resid))  # (n,) each, metres
        return out

    def evaluate(self, nominal_world: NominalPath, candidates: Sequence[Candidate],
                 context: EvaluationContext | None = None) -> list[Score]:
        """One Score per candidate: score = worst displacement in mm (no probability: it is a ranking)."""
        scores = []
        for c, d in zip(candidates, self._displacements(nominal_world, candidates)):
            if d is None:
                scores.append(
                    Score(name=c.name, feasible=False, score=None, reasons=list(c.reasons) or ["infeasible"])
                )
                continue
            disp, dx, resid = d
            k = int(np.argmax(disp))
            scores.append(
                Score(
                    name=c.name,
                    feasible=True,
                    score=float(disp[k] * 1e3),
                    probability=None,
                    dx_mm=float(dx.max() * 1e3),
                    reasons=list(c.reasons),
                    breakdown={
                        "evaluator": self.name,
                        "include_residual": self.include_residual,
                        "worst_point": k,
                        "worst_displacement_mm": float(disp[k] * 1e3),
                        "max_dx_mm": float(dx.max() * 1e3),
                        "max_off_path_mm": float(resid.max() * 1e3),  # IK residual and any predicted stall
                        "mean_displacement_mm": float(disp.mean() * 1e3),
                    },
                )
            )
        return scores

    def scores_and_steps(self, nominal_world: NominalPath, candidates: Sequence[Candidate],
                         context: EvaluationContext | None = None):
        """``(evaluate(...), step_scores(...))``."""
        return self.evaluate(nominal_world, candidates), self.step_scores(nominal_world, candidates)

    def step_scores(self, nominal_world: NominalPath, candidates: Sequence[Candidate],
                    context: EvaluationContext | None = None) -> StepScores:
        """Displacement (mm) at the end of every step, for the threshold evaluator."""
        n = len(nominal_world)
        vals = [None if d is None else d[0][None, 1:] * 1e3 for d in self._displacements(nominal_world, candidates)]
        return StepScores(
            values=vals,
            policy_step=np.arange(n - 1),
            window=np.zeros(n - 1, dtype=int),
            plane_names=["path"],
            quantity="displacement_mm",
        )
