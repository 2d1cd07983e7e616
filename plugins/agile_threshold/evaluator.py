"""The ``threshold`` evaluator (paper §V): a scoring evaluator plus a per-step limit.

It wraps another evaluator (``aif`` by default, ``baseline`` works too): the
ranking and scores are the inner evaluator's, but a robot whose value at any
step (per plane) exceeds the threshold is deemed unsuitable — infeasible,
with a reason naming the step, window and plane. The threshold is either
given (``threshold=``, in the inner evaluator's per-step unit: nats of G for
``aif``) or calibrated on the path itself (``dx_limit_m=``, by default the
task's diametral clearance): the largest per-step value of a reference robot
whose force-normalized error equals the limit, so robots that are locally
worse than that reference anywhere on the path are rejected. See
docs/evaluators.md.
"""

from __future__ import annotations

from typing import Any, Sequence

import numpy as np

from agile_aif.evaluator import softmax_neg
from agile_core.errors import AgileError, ConfigError
from agile_core.interfaces import Candidate, NominalPath, Score
from agile_core.spec import RobotSpec


def reference_candidate(n: int, dx_limit_m: float) -> Candidate:
    """A virtual robot on the nominal path with Δx = dx_limit_m at every point."""
    spec = RobotSpec(
        name="reference",
        model="reference:dx_limit",
        stiffness_n_per_m=1.0,
        repeatability_mm=dx_limit_m * 1e3,
        description="threshold calibration reference",
    )
    return Candidate(spec=spec, path=None, dx_m=np.full(n, float(dx_limit_m)))


class ThresholdEvaluator:
    """Rejects robots whose per-step value exceeds a threshold; otherwise the inner evaluator's scores."""

    name = "threshold"

    def __init__(self, threshold: float | None = None, inner: Any = "aif", dx_limit_m: float | None = None, **inner_options):
        if threshold is not None and dx_limit_m is not None:
            raise ConfigError(
                "evaluator 'threshold' takes one of threshold= (per-step value, nats of G for 'aif') "
                "or dx_limit_m= (calibrate on the path from a reference robot with that displacement error); "
                f"got both: threshold={threshold!r}, dx_limit_m={dx_limit_m!r}"
            )
        for key, val in (("threshold", threshold), ("dx_limit_m", dx_limit_m)):
            if val is not None and not (isinstance(val, (int, float)) and np.isfinite(val) and val > 0):
                raise ConfigError(f"evaluator 'threshold': {key} must be a positive number, got {val!r}")
        if isinstance(inner, str):
            if inner == self.name:
                raise ConfigError("evaluator 'threshold' cannot wrap itself; use inner='aif' or inner='baseline'")
            from agile_core.registry import default_registry

            inner = default_registry().evaluator(inner, **inner_options)
        elif inner_options:
            raise ConfigError(
                f"evaluator 'threshold': options {sorted(inner_options)} are for the inner evaluator; "
                "pass them only with inner=<name>"
            )
        if not hasattr(inner, "step_scores"):
            raise ConfigError(
                f"evaluator 'threshold' wraps evaluators with per-step values (aif, baseline); "
                f"'{getattr(inner, 'name', inner)}' has no step_scores()"
            )
        self.inner = inner
        self.threshold = None if threshold is None else float(threshold)
        self.dx_limit_m = None if dx_limit_m is None else float(dx_limit_m)

    def dx_limit_for(self, nominal_world: NominalPath) -> float:
        """The calibration limit: dx_limit_m, or by default the task's (diametral) clearance."""
        if self.dx_limit_m is not None:
            return self.dx_limit_m
        from agile_core.registry import default_registry

        try:
            task = default_registry().task(nominal_world.task)
            return float(task.clearance_m)
        except (AgileError, AttributeError):
            raise AgileError(
                f"evaluator 'threshold': no threshold= or dx_limit_m= given, and task '{nominal_world.task}' "
                "is not a registered task with a clearance_m to calibrate from; pass one of them"
            ) from None

    def calibrated_threshold(self, nominal_world: NominalPath) -> float:
        """The threshold in force for this path: the given one, or the reference robot's worst step."""
        if self.threshold is not None:
            return self.threshold
        limit = self.dx_limit_for(nominal_world)
        ref = self.inner.step_scores(nominal_world, [reference_candidate(len(nominal_world), limit)])
        return float(ref.values[0].max())

    def evaluate(self, nominal_world: NominalPath, candidates: Sequence[Candidate]) -> list[Score]:
        """The inner evaluator's Scores, with over-threshold robots turned unsuitable (σ(−G) over the rest)."""
        if hasattr(self.inner, "scores_and_steps"):
            scores, steps = self.inner.scores_and_steps(nominal_world, candidates)
        else:
            scores = self.inner.evaluate(nominal_world, candidates)
            steps = self.inner.step_scores(nominal_world, candidates)
        thr = self.calibrated_threshold(nominal_world)
        out: list[Score] = []
        for sc, vals in zip(scores, steps.values):
            extra = {
                "threshold": thr,
                "threshold_source": "given"
                if self.threshold is not None
                else f"dx_limit_m={self.dx_limit_for(nominal_world):g}"
                + ("" if self.dx_limit_m is not None else " (task clearance)"),
                "quantity": steps.quantity,
            }
            if vals is None or not sc.feasible:
                out.append(sc.model_copy(update={"breakdown": {**sc.breakdown, **extra}}))
                continue
            over = vals > thr  # (n_planes, n_steps)
            extra["max_step_value"] = float(vals.max())
            extra["steps_over"] = int(over.any(axis=0).sum())
            if not over.any():
                out.append(sc.model_copy(update={"breakdown": {**sc.breakdown, **extra}}))
                continue
            cols = np.flatnonzero(over.any(axis=0))
            t = int(cols[0])
            p = int(np.argmax(vals[:, t]))
            first = {
                "step": int(steps.policy_step[t]),
                "window": int(steps.window[t]),
                "plane": p,
                "value": float(vals[p, t]),
            }
            reason = (
                f"unsuitable: per-step {steps.quantity} {vals[p, t]:.6g} exceeds the threshold {thr:.6g} at step "
                f"{first['step']} (window {first['window']}, {steps.plane_names[p]}); "
                f"{len(cols)} of {vals.shape[1]} steps exceed it"
            )
            out.append(
                sc.model_copy(
                    update={
                        "feasible": False,
                        "score": None,
                        "probability": None,
                        "reasons": [*sc.reasons, reason],
                        "breakdown": {**sc.breakdown, **extra, "inner_score": sc.score, "first_violation": first},
                    }
                )
            )
        ok = [i for i, s in enumerate(out) if s.feasible and s.score is not None]
        if ok and all(scores[i].probability is not None for i in ok):
            prob = softmax_neg(np.array([out[i].score for i in ok]))
            for k, i in enumerate(ok):
                out[i] = out[i].model_copy(update={"probability": float(prob[k])})
        return out
