"""Where plugin output enters core: options checked, calls guarded, results validated.

Every failure here is a one-line :class:`~agile_core.errors.AgileError`
naming the plugin and what it did wrong, never a traceback from inside it.
"""

from __future__ import annotations

import inspect
from typing import Any, Callable, Sequence

import numpy as np
from pydantic import TypeAdapter, ValidationError

from agile_core.errors import AgileError, ConfigError, PluginError
from agile_core.interfaces import Candidate, EvaluationContext, NominalPath, RobotPath, Score


def _describe(exc: BaseException) -> str:
    text = str(exc).splitlines()[0] if str(exc) else ""
    return f"{type(exc).__name__}: {text}" if text else type(exc).__name__


def declared_options(factory: Callable[..., Any]) -> tuple[dict[str, inspect.Parameter], bool]:
    """({name: parameter}, accepts **kwargs) of the keyword options a factory declares."""
    try:
        sig = inspect.signature(factory, eval_str=True)  # plugins with `from __future__ import annotations`
    except (NameError, SyntaxError):
        sig = inspect.signature(factory)
    except (TypeError, ValueError):
        return {}, True
    params = {
        n: p for n, p in sig.parameters.items()
        if p.kind in (p.KEYWORD_ONLY, p.POSITIONAL_OR_KEYWORD) and n != "self"
    }
    return params, any(p.kind is p.VAR_KEYWORD for p in sig.parameters.values())


def check_options(what: str, factory: Callable[..., Any], options: dict[str, Any]) -> dict[str, Any]:
    """``options`` checked against ``factory``'s keyword parameters: names, then annotated types.

    ``what`` names the plugin object in the message ("evaluator 'aif'").
    Factories with ``**kwargs`` accept extra names and check them themselves.
    """
    params, var_kw = declared_options(factory)
    valid = ", ".join(sorted(params)) or "none"
    unknown = sorted(set(options) - set(params))
    if unknown and not var_kw:
        raise ConfigError(f"unknown option(s) {', '.join(unknown)} for {what}; valid: {valid}")
    out = dict(options)
    for name, value in options.items():
        p = params.get(name)
        if p is None or p.annotation is inspect.Parameter.empty or isinstance(p.annotation, str):
            continue
        try:
            out[name] = TypeAdapter(p.annotation).validate_python(value, strict=False)
        except ValidationError as exc:
            msg = exc.errors()[0]["msg"]
            raise ConfigError(f"{what}: option {name}={value!r}: {msg}") from None
        except Exception:  # noqa: BLE001 - an annotation pydantic cannot check is left to the factory
            continue
    return out


def build_evaluator(name: str, plugin: str, factory: Callable[..., Any], options: dict[str, Any]):
    """``factory(**options)`` with the options checked first and the result checked after."""
    what = f"evaluator '{name}' (plugin '{plugin}')"
    opts = check_options(f"evaluator '{name}'", factory, options)
    try:
        ev = factory(**opts)
    except AgileError:
        raise
    except Exception as exc:  # noqa: BLE001 - the plugin's fault, reported as such
        raise PluginError(f"{what} failed to build: {_describe(exc)}") from None
    if not callable(getattr(ev, "evaluate", None)):
        raise PluginError(f"{what}: factory returned {type(ev).__name__}, which has no evaluate() method")
    try:
        ev.__agile_plugin__ = plugin
    except (AttributeError, TypeError):
        pass
    return ev


def _takes_context(fn: Callable[..., Any]) -> bool:
    """Evaluators written before the context argument take (nominal, candidates) only."""
    try:
        params = inspect.signature(fn).parameters
    except (TypeError, ValueError):
        return True
    return len(params) >= 3 or "context" in params or any(p.kind is p.VAR_POSITIONAL for p in params.values())


def call_plugin(what: str, fn: Callable[..., Any], *args, **kwargs):
    """Call into a plugin; anything it raises that is not an AgileError becomes a one-line PluginError."""
    try:
        return fn(*args, **kwargs)
    except AgileError:
        raise
    except Exception as exc:  # noqa: BLE001
        raise PluginError(f"{what} raised {_describe(exc)}") from None


def evaluate(ev, nominal: NominalPath, candidates: Sequence[Candidate], context: EvaluationContext) -> list[Score]:
    """``ev.evaluate(...)``, checked: one Score per candidate, same names, finite scores."""
    plugin = getattr(ev, "__agile_plugin__", None)
    what = f"evaluator '{getattr(ev, 'name', type(ev).__name__)}'" + (f" (plugin '{plugin}')" if plugin else "")
    args = (nominal, candidates, context) if _takes_context(ev.evaluate) else (nominal, candidates)
    scores = call_plugin(what, ev.evaluate, *args)
    try:
        scores = list(scores)
    except TypeError:
        raise PluginError(f"{what} returned {type(scores).__name__}; expected a list of Score") from None
    if len(scores) != len(candidates):
        raise PluginError(f"{what} returned {len(scores)} scores for {len(candidates)} robots; expected one per robot")
    for s, c in zip(scores, candidates):
        if not isinstance(s, Score):
            raise PluginError(
                f"{what} returned a {type(s).__name__} for robot '{c.name}'; expected agile_core.interfaces.Score"
            )
        if s.name != c.name:
            raise PluginError(f"{what} returned a score for '{s.name}' where robot '{c.name}' was expected")
        if s.feasible and (s.score is None or not np.isfinite(s.score)):
            raise PluginError(f"{what}: robot '{c.name}' is feasible but its score is {s.score!r}")
    return scores


def build_robot_model(family, spec):
    """``family.factory(spec)`` guarded and checked against the RobotModel protocol."""
    what = f"robot-model family '{family.name}' (plugin '{family.plugin}')"
    model = call_plugin(f"{what} building robot '{spec.name}'", family.factory, spec)
    missing = [m for m in ("solve_path", "fk", "jacobian_world") if not callable(getattr(model, m, None))]
    missing += [a for a in ("q_home", "joint_names") if not hasattr(model, a)]
    if missing:
        raise PluginError(f"{what}: the model built for robot '{spec.name}' lacks {', '.join(missing)} "
                          "(see agile_core.interfaces.RobotModel)")
    return model


def solve_path(model, T_world_object: np.ndarray, T_flange_object: np.ndarray, spin_free: bool) -> RobotPath:
    """``model.solve_path(...)`` guarded; the RobotPath's shapes checked against the n poses asked for."""
    name = model.spec.name
    what = f"robot model of '{name}'"
    kwargs = {"spin_free": True} if spin_free else {}
    path = call_plugin(what + " solve_path", model.solve_path, T_world_object, T_flange_object, **kwargs)
    if not isinstance(path, RobotPath):
        raise PluginError(f"{what}: solve_path returned {type(path).__name__}; expected agile_core.interfaces.RobotPath")
    n = len(T_world_object)
    for attr, shape in (("T_world_object", (n, 4, 4)), ("T_world_flange", (n, 4, 4)),
                        ("pos_residual_m", (n,)), ("rot_residual_rad", (n,)), ("manipulability", (n,))):
        got = np.shape(getattr(path, attr))
        if got != shape:
            raise PluginError(f"{what}: solve_path returned {attr} of shape {got}; expected {shape}")
    if np.ndim(path.q) != 2 or len(path.q) != n:
        raise PluginError(f"{what}: solve_path returned q of shape {np.shape(path.q)}; expected ({n}, dof)")
    return path
