"""Evaluator plugin ``baseline``: rank robots by worst-case displacement along the path (docs/evaluators.md)."""

from __future__ import annotations

from agile_core.hookspecs import hookimpl


@hookimpl
def agile_register_evaluators(register):
    from agile_baseline.evaluator import BaselineEvaluator

    register("baseline", BaselineEvaluator)
