"""What the loaded plugins registered: task kinds, tasks, robot-model families, evaluators."""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any, Callable

from agile_core.errors import AgileWarning, UnknownNameError
from agile_core.plugins import PluginFailure, PluginHost


@dataclass
class RobotFamily:
    name: str
    models: list[str]
    factory: Callable[..., Any]
    plugin: str


@dataclass
class Registry:
    host: PluginHost
    kinds: dict[str, Any] = field(default_factory=dict)
    kind_plugin: dict[str, str] = field(default_factory=dict)
    tasks: dict[str, Any] = field(default_factory=dict)
    task_plugin: dict[str, str] = field(default_factory=dict)
    families: dict[str, RobotFamily] = field(default_factory=dict)
    evaluators: dict[str, Callable[..., Any]] = field(default_factory=dict)
    evaluator_plugin: dict[str, str] = field(default_factory=dict)

    @classmethod
    def build(cls, host: PluginHost | None = None) -> "Registry":
        host = host or PluginHost()
        reg = cls(host)
        current = {"plugin": "?"}

        def register_kind(kind):
            name = getattr(kind, "name", None)
            if not isinstance(name, str) or not name:
                raise TypeError(f"register(kind): expected a TaskKind with a 'name', got {kind!r}")
            if name in reg.kinds:
                raise ValueError(f"task kind '{name}' already registered by plugin '{reg.kind_plugin[name]}'")
            reg.kinds[name] = kind
            reg.kind_plugin[name] = current["plugin"]

        def register_task(task):
            name = getattr(task, "name", None)
            if not isinstance(name, str) or not name:
                raise TypeError(f"register(task): expected a Task with a 'name', got {task!r}")
            if name in reg.tasks:
                raise ValueError(f"task '{name}' already registered by plugin '{reg.task_plugin[name]}'")
            reg.tasks[name] = task
            reg.task_plugin[name] = current["plugin"]

        def register_family(family, models, factory):
            if family in reg.families:
                raise ValueError(f"robot-model family '{family}' already registered by '{reg.families[family].plugin}'")
            reg.families[family] = RobotFamily(family, sorted(models), factory, current["plugin"])

        def register_evaluator(name, factory):
            if name in reg.evaluators:
                raise ValueError(f"evaluator '{name}' already registered by '{reg.evaluator_plugin[name]}'")
            if not callable(factory):
                raise TypeError(f"register('{name}', factory): factory must be callable, got {factory!r}")
            reg.evaluators[name] = factory
            reg.evaluator_plugin[name] = current["plugin"]

        kinds_view = MappingProxyType(reg.kinds)
        for hook, kwargs in (
            ("agile_register_task_kinds", {"register": register_kind}),
            ("agile_register_tasks", {"register": register_task, "kinds": kinds_view}),
            ("agile_register_robot_models", {"register": register_family}),
            ("agile_register_evaluators", {"register": register_evaluator}),
        ):
            # Track which plugin is registering so duplicates name the culprit.
            for impl in reversed(getattr(host.pm.hook, hook).get_hookimpls()):
                current["plugin"] = impl.plugin_name
                try:
                    with warnings.catch_warnings(record=True) as caught:  # AgileWarning -> a CLI "warning:" line
                        warnings.simplefilter("always", AgileWarning)
                        impl.function(**{k: kwargs[k] for k in impl.argnames})
                    host.warnings += [str(w.message) for w in caught if issubclass(w.category, AgileWarning)]
                    for w in caught:
                        if not issubclass(w.category, AgileWarning):
                            warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)
                except Exception as exc:  # noqa: BLE001 - one plugin must not take the rest down
                    info = host.infos.get(impl.plugin_name)
                    src = f"{info.source} {info.origin}" if info else "?"
                    host.failures.append(PluginFailure(impl.plugin_name, src, hook, f"{type(exc).__name__}: {exc}"))
        return reg

    @property
    def failures(self) -> list[PluginFailure]:
        return self.host.failures

    # -- look-ups with errors that list the choices --------------------------
    def task(self, name: str):
        try:
            return self.tasks[name]
        except KeyError:
            raise UnknownNameError.of("task", name, self.tasks, none="none (no task plugin loaded)",
                                      hint="see `agile tasks list`") from None

    def kind(self, name: str):
        try:
            return self.kinds[name]
        except KeyError:
            raise UnknownNameError.of("task kind", name, self.kinds) from None

    def model_names(self) -> list[str]:
        return [f"{f.name}:{m}" for f in self.families.values() for m in f.models]

    def evaluator_factory(self, name: str) -> tuple[Callable[..., Any], str]:
        """(factory, plugin name) of a registered evaluator."""
        try:
            return self.evaluators[name], self.evaluator_plugin[name]
        except KeyError:
            raise UnknownNameError.of("evaluator", name, self.evaluators) from None

    def evaluator(self, name: str, **options):
        """A new evaluator, its options checked against what its factory declares."""
        from agile_core.boundary import build_evaluator

        factory, plugin = self.evaluator_factory(name)
        return build_evaluator(name, plugin, factory, options)

    def robot_model(self, spec):
        """Build the RobotModel for a validated spec (model already checked at load)."""
        from agile_core.boundary import build_robot_model

        fam = self.families.get(spec.family)
        if fam is None or spec.model_name not in fam.models:
            raise UnknownNameError.of("robot model", spec.model, self.model_names(), context=f"robot '{spec.name}': ")
        return build_robot_model(fam, spec)

    def nominal_from_policy(self, task, policy_file):
        """The reversed rollout of a policy file, from the plugin that implements ``agile_nominal_from_policy``."""
        from agile_core.errors import AgileError

        hook = self.host.pm.hook.agile_nominal_from_policy
        if not hook.get_hookimpls():
            raise AgileError(f"--policy {policy_file}: no learning plugin is loaded to roll it out; "
                             "see `agile plugins list`")
        path = hook(task=task, policy_file=policy_file)
        if path is None:
            raise AgileError(f"--policy {policy_file}: no loaded plugin can read this policy file")
        return path


_DEFAULT: Registry | None = None


def default_registry() -> Registry:
    """The process-wide registry from entry points and drop-ins (built once)."""
    global _DEFAULT
    if _DEFAULT is None:
        _DEFAULT = Registry.build()
    return _DEFAULT


def reset_default_registry() -> None:
    global _DEFAULT
    _DEFAULT = None
