"""Evaluator plugin ``aif``: the paper's Active-Inference expected free energy (§III-C, §IV).

``registry.evaluator("aif", mode="paper"|"exact", noise="constant"|"accumulating",
state_cells=10, obs_cells=8, cell_size_m=1.6e-4)``; see docs/evaluators.md.
"""

from __future__ import annotations

from agile_core.hookspecs import hookimpl


@hookimpl
def agile_register_evaluators(register):
    from agile_aif.evaluator import AifEvaluator

    register("aif", AifEvaluator)
