"""The ``threshold`` evaluator (paper §V): a scoring evaluator plus a per-step limit.

It wraps another evaluator (``aif`` by default, ``baseline`` works too): the
ranking and scores are the inner evaluator's, but a robot whose value at any
step (per plane) exceeds the limit is deemed unsuitable — infeasible, with a
reason naming the step, window and plane. The limit is either a given number
(``threshold=``, in the inner evaluator's per-step unit: nats of G for
``aif``) or, by default, a *reference robot* (``dx_limit_m=``; by default the context's
``reference_dx_m``, a robot of the cell's mean stiffness whose repeatability
is the task's diametral clearance, realized by the Δx model in use — the
clearance itself under the paper's model): a twin of each candidate on the same realized
path with ``Δx = dx_limit_m`` at every point, scored in the same call (same
grid). A robot is rejected only at a step where its Δx exceeds the limit and
its value exceeds its twin's at that step, so a robot whose every Δx is below
the limit is never rejected, by construction (per-step G alone is not
monotone in Δx where a nominal point sits on a cell edge);
``tests/test_threshold.py`` sweeps it. See docs/evaluators.md.
"""

from __future__ import annotations

from typing import Any, Sequence

import numpy as np

from agile_core.errors import AgileError, ConfigError
from agile_core.deviation import probability_of_best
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
        """The calibration limit: dx_limit_m; by default the context's reference robot (a robot of the cell's
        mean stiffness whose repeatability is the task's clearance, under the Δx model in use), else the
        task's (diametral) clearance itself."""
        return self._limit(context)[0]

    def _limit(self, context: EvaluationContext) -> tuple[float, str]:
        """(:meth:`dx_limit_for`, where it came from, as the reasons print it)."""
        if self.dx_limit_m is not None:
            return self.dx_limit_m, ""
        ref = context.reference_dx_m
        if ref is not None and np.isfinite(ref) and ref > 0:
            return float(ref), " (reference robot: repeatability = task clearance, this cell)"
        c = context.clearance_m
        if not (c is not None and np.isfinite(c) and c > 0):
            raise AgileError(
                f"evaluator 'threshold': no threshold= or dx_limit_m= given, and task '{context.task}' "
                f"has no positive clearance to calibrate from (clearance_m={c!r}); pass one of them"
            )
        return float(c), " (task clearance)"

    def calibrated_threshold(self, nominal_world: NominalPath, context: EvaluationContext) -> float:
        """A single number for the limit: the given one, or the nominal-path reference robot's worst step.

        Only for reports: with ``dx_limit_m`` the rejection compares every step with the candidate's own
        reference twin (:meth:`evaluate`).
        """
        if self.threshold is not None:
            return self.threshold
        limit = self.dx_limit_for(context)
        ref = self.inner_for(context).step_scores(
            nominal_world, [reference_candidate(len(nominal_world), limit)], context)
        return float(ref.values[0].max())

    def _limits(self, nominal_world: NominalPath, candidates: Sequence[Candidate], context: EvaluationContext):
        """Per candidate, the (n_planes, n_steps) limit (None if infeasible), the inner step values, a label."""
        inner = self.inner_for(context)
        if self.threshold is not None:
            steps = inner.step_scores(nominal_world, candidates, context)
            return [None if v is None else np.full_like(v, self.threshold) for v in steps.values], steps, "given"
        limit, source = self._limit(context)
        twins = [Candidate(spec=reference_candidate(1, limit).spec.model_copy(update={"name": f"{c.name}~reference"}),
                           path=c.path, dx_m=np.full(len(np.asarray(c.dx_m)), limit), feasible=c.feasible)
                 for c in candidates]
        steps = inner.step_scores(nominal_world, [*candidates, *twins], context)
        n = len(candidates)
        values = steps.values[:n]
        ref = steps.values[n:]
        steps = StepScores(values=values, policy_step=steps.policy_step, window=steps.window,
                           plane_names=steps.plane_names, quantity=steps.quantity)
        label = f"dx_limit_m={limit:g}{source}"
        return [None if v is None or r is None else r for v, r in zip(values, ref)], steps, label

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
        """The inner evaluator's Scores, with over-limit robots turned unsuitable (P(best) over the rest)."""
        inner = self.inner_for(context)
        scores = inner.evaluate(nominal_world, candidates, context)
        limits, steps, source = self._limits(nominal_world, candidates, context)
        out: list[Score] = []
        cands_dx = [c.dx_m for c in candidates]
        dx_limit = None if self.threshold is not None else self.dx_limit_for(context)
        for sc, vals, lim in zip(scores, steps.values, limits):
            extra = {"threshold_source": source, "quantity": steps.quantity}
            if lim is not None:
                extra["threshold"] = float(lim.max()) if self.threshold is None else self.threshold
            if vals is None or lim is None or not sc.feasible:
                out.append(sc.model_copy(update={"breakdown": {**sc.breakdown, **extra}}))
                continue
            # Relative slack of 1e-9: the twin and the robot share path and grid, so equal Δx gives equal G.
            over = vals > lim + 1e-9 * np.abs(lim)  # (n_planes, n_steps)
            if self.threshold is None:
                # Only where the robot is worse than the reference in Δx (at either end of the policy step): per-step
                # G alone is not monotone where a nominal point sits on a cell edge (a sharper belief has less
                # entropy for the same miss), so this guard makes "never rejects a robot nowhere worse" exact.
                dx = np.asarray(cands_dx[len(out)], dtype=float)
                worse = np.maximum(dx[steps.policy_step], dx[steps.policy_step + 1]) > dx_limit
                over &= worse[None, :]
            extra["max_step_value"] = float(vals.max())
            extra["steps_over"] = int(over.any(axis=0).sum())
            if not over.any():
                out.append(sc.model_copy(update={"breakdown": {**sc.breakdown, **extra}}))
                continue
            cols = np.flatnonzero(over.any(axis=0))
            t = int(cols[0])
            p = int(np.argmax(np.where(over[:, t], vals[:, t] - lim[:, t], -np.inf)))
            first = {
                "step": int(steps.policy_step[t]),
                "window": int(steps.window[t]),
                "plane": p,
                "value": float(vals[p, t]),
                "limit": float(lim[p, t]),
            }
            what = "the threshold" if self.threshold is not None else "the reference robot's"
            reason = (
                f"unsuitable: per-step {steps.quantity} {vals[p, t]:.6g} exceeds {what} {lim[p, t]:.6g} at step "
                f"{first['step']} (window {first['window']}, {steps.plane_names[p]}; {source}); "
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
            # P(best) among the robots that remain, on the same outcome samples as the inner evaluator.
            dx_last = [float(np.asarray(candidates[i].dx_m)[-1]) for i in ok]
            prob = probability_of_best([out[i].name for i in ok], np.array([out[i].score for i in ok]), dx_last,
                                       context.outcome_samples)
            for k, i in enumerate(ok):
                out[i] = out[i].model_copy(update={"probability": float(prob[k])})
        return out
