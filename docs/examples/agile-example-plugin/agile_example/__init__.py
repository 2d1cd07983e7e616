"""Example third-party plugin: prefer the robot with the most manipulability margin.

It ranks robots by the inverse of the smallest Yoshikawa manipulability along
their realized path (lower score is better, like every agile evaluator), so a
robot working close to a singularity loses. Install it with
``pip install -e docs/examples/agile-example-plugin`` and it appears in
``agile plugins list``; use it with ``agile allocate TASK --evaluator manipulability``.
"""

from __future__ import annotations

import math

from agile_core.hookspecs import hookimpl
from agile_core.interfaces import Score


class ManipulabilityEvaluator:
    name = "manipulability"

    def evaluate(self, nominal, candidates, context):
        scores = []
        for c in candidates:
            if not c.feasible or c.path is None:
                scores.append(Score(name=c.name, feasible=False, score=None, reasons=list(c.reasons) or ["no path"]))
                continue
            w_min = float(c.path.manipulability.min())
            scores.append(Score(name=c.name, feasible=True, score=1.0 / max(w_min, 1e-12),
                                breakdown={"min_manipulability": w_min}))
        feasible = [s for s in scores if s.feasible]
        if feasible:
            best = min(s.score for s in feasible)
            z = sum(math.exp(-(s.score - best)) for s in feasible)
            for s in feasible:
                s.probability = math.exp(-(s.score - best)) / z
        return scores


@hookimpl
def agile_register_evaluators(register):
    register("manipulability", ManipulabilityEvaluator)
