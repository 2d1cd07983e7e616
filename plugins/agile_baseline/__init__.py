"""Evaluator plugin ``baseline``: rank robots by worst-case displacement along the path (docs/evaluators.md)."""

from __future__ import annotations

from agile_core.hookspecs import hookimpl


def _factory(**options):
    from agile_baseline.evaluator import BaselineEvaluator

    return BaselineEvaluator(**options)


@hookimpl
def agile_register_evaluators(register):
    register("baseline", _factory)
