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

from agile_core.errors import AgileError, ConfigError
from agile_core.evaluation import softmax_neg
from agile_core.interfaces import (BeliefEvaluator, Candidate, EvaluationContext, NominalPath, Score, StepEvaluator,
                                   StepScores)
from agile_core.robot_spec import RobotSpec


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

    def __init__(self, threshold: float | None = None, inner: Any = "aif", dx_limit_m: float | None = None,
                 **inner_options):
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
        elif inner_options:
            raise ConfigError(
                f"evaluator 'threshold': options {sorted(inner_options)} are for the inner evaluator; "
                "pass them only with inner=<name>"
            )
        else:
            self._check_inner(inner)
        self._inner_spec = inner
        self._inner_options = dict(inner_options)
        self._inner: Any = None if isinstance(inner, str) else inner
        self.threshold = None if threshold is None else float(threshold)
        self.dx_limit_m = None if dx_limit_m is None else float(dx_limit_m)

    @staticmethod
    def _check_inner(inner) -> None:
        if not isinstance(inner, StepEvaluator):
            raise ConfigError(
                f"evaluator 'threshold' wraps evaluators with per-step values (aif, baseline); "
                f"'{getattr(inner, 'name', inner)}' has no step_scores()"
            )

    def inner_for(self, context: EvaluationContext):
        """The wrapped evaluator, built on first use through the context's evaluator factory."""
        if self._inner is None:
            if context.make_evaluator is None:
                raise AgileError(f"evaluator 'threshold': no evaluator factory in the context to build "
                                 f"inner='{self._inner_spec}'")
            try:
                inner = context.make_evaluator(self._inner_spec, **self._inner_options)
            except ConfigError as exc:
                raise ConfigError(
                    f"evaluator 'threshold' (options: dx_limit_m, inner, threshold) passes the other options to "
                    f"inner='{self._inner_spec}': {exc}"
                ) from None
            self._check_inner(inner)
            self._inner = inner
        return self._inner

    def dx_limit_for(self, context: EvaluationContext) -> float:
        """The calibration limit: dx_limit_m, or by default the task's (diametral) clearance."""
        if self.dx_limit_m is not None:
            return self.dx_limit_m
        c = context.clearance_m
        if not (c is not None and np.isfinite(c) and c > 0):
            raise AgileError(
                f"evaluator 'threshold': no threshold= or dx_limit_m= given, and task '{context.task}' "
                f"has no positive clearance to calibrate from (clearance_m={c!r}); pass one of them"
            )
        return float(c)

    def calibrated_threshold(self, nominal_world: NominalPath, context: EvaluationContext) -> float:
        """The threshold in force for this path: the given one, or the reference robot's worst step."""
        if self.threshold is not None:
            return self.threshold
        limit = self.dx_limit_for(context)
        ref = self.inner_for(context).step_scores(
            nominal_world, [reference_candidate(len(nominal_world), limit)], context)
        return float(ref.values[0].max())

    def step_scores(self, nominal_world: NominalPath, candidates: Sequence[Candidate],
                    context: EvaluationContext) -> StepScores:
        """The inner evaluator's per-step values."""
        return self.inner_for(context).step_scores(nominal_world, candidates, context)

    def step_beliefs(self, nominal_world: NominalPath, candidates: Sequence[Candidate],
                     context: EvaluationContext) -> dict[str, np.ndarray]:
        """The inner evaluator's belief grids, if it has them."""
        inner = self.inner_for(context)
        return inner.step_beliefs(nominal_world, candidates, context) if isinstance(inner, BeliefEvaluator) else {}

    def evaluate(self, nominal_world: NominalPath, candidates: Sequence[Candidate],
                 context: EvaluationContext) -> list[Score]:
        """The inner evaluator's Scores, with over-threshold robots turned unsuitable (σ(−G) over the rest)."""
        inner = self.inner_for(context)
        scores = inner.evaluate(nominal_world, candidates, context)
        steps = inner.step_scores(nominal_world, candidates, context)
        thr = self.calibrated_threshold(nominal_world, context)
        out: list[Score] = []
        for sc, vals in zip(scores, steps.values):
            extra = {
                "threshold": thr,
                "threshold_source": "given"
                if self.threshold is not None
                else f"dx_limit_m={self.dx_limit_for(context):g}"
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
