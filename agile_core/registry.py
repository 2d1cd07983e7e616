"""What the loaded plugins registered: tasks, robot-model families, evaluators."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Callable

from agile_core.errors import UnknownNameError
from agile_core.plugins import PluginHost, PluginFailure


@dataclass
class RobotFamily:
    name: str
    models: list[str]
    factory: Callable[..., Any]
    plugin: str


@dataclass
class Registry:
    host: PluginHost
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

        def register_task(task):
            if task.name in reg.tasks:
                raise ValueError(f"task '{task.name}' already registered by plugin '{reg.task_plugin[task.name]}'")
            reg.tasks[task.name] = task
            reg.task_plugin[task.name] = current["plugin"]

        def register_family(family, models, factory):
            if family in reg.families:
                raise ValueError(f"robot-model family '{family}' already registered by '{reg.families[family].plugin}'")
            reg.families[family] = RobotFamily(family, sorted(models), factory, current["plugin"])

        def register_evaluator(name, factory):
            if name in reg.evaluators:
                raise ValueError(f"evaluator '{name}' already registered by '{reg.evaluator_plugin[name]}'")
            reg.evaluators[name] = factory
            reg.evaluator_plugin[name] = current["plugin"]

        for hook, fn in (
            ("agile_register_tasks", register_task),
            ("agile_register_robot_models", register_family),
            ("agile_register_evaluators", register_evaluator),
        ):
            # Track which plugin is registering so duplicates name the culprit.
            for impl in reversed(getattr(host.pm.hook, hook).get_hookimpls()):
                current["plugin"] = impl.plugin_name
                try:
                    impl.function(register=fn)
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
            raise UnknownNameError(
                f"unknown task '{name}'; available: {', '.join(sorted(self.tasks)) or 'none (no task plugin loaded)'}"
            ) from None

    def model_names(self) -> list[str]:
        return [f"{f.name}:{m}" for f in self.families.values() for m in f.models]

    def evaluator(self, name: str, **options):
        try:
            factory = self.evaluators[name]
        except KeyError:
            raise UnknownNameError(
                f"unknown evaluator '{name}'; available: {', '.join(sorted(self.evaluators)) or 'none'}"
            ) from None
        return factory(**options)

    def robot_model(self, spec):
        """Build the RobotModel for a validated spec (model already checked at load)."""
        fam = self.families.get(spec.family)
        if fam is None or spec.model_name not in fam.models:
            raise UnknownNameError(
                f"robot '{spec.name}': unknown robot model '{spec.model}'; available: {', '.join(self.model_names())}"
            )
        return fam.factory(spec)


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
