"""Evaluator plugin ``threshold`` (paper §V): a robot whose per-step G exceeds a threshold is unsuitable."""

from __future__ import annotations

from agile_core.hookspecs import hookimpl


@hookimpl
def agile_register_evaluators(register):
    from agile_threshold.evaluator import ThresholdEvaluator

    register("threshold", ThresholdEvaluator)
