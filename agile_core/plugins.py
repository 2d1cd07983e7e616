"""Discover, load and describe plugins.

Sources, in load order:

* the entry-point group ``agile`` (built-ins and third-party packages alike);
* ``*.py`` files in the folders of ``AGILE_PLUGINS_PATH`` (os.pathsep-separated).

``AGILE_LOAD_PLUGINS`` is an allow-list (comma-separated plugin names); set it
to an empty string to load none. A plugin that fails to import is recorded in
:attr:`PluginHost.failures` with its name and error; the rest keep working.

A likely user mistake that loads fine but not as meant (an ``AGILE_PLUGINS_PATH``
folder that does not exist, an allow-list naming no installed plugin) is a
line in :attr:`PluginHost.warnings`, with a did-you-mean; the CLI prints them.
"""

from __future__ import annotations

import difflib
import importlib.metadata as md
import importlib.util
import os
import sys
from dataclasses import dataclass, field
from pathlib import Path

import pluggy

from agile_core import hookspecs

ENTRY_POINT_GROUP = "agile"
ALLOW_ENV = "AGILE_LOAD_PLUGINS"
DROPIN_ENV = "AGILE_PLUGINS_PATH"


@dataclass
class PluginInfo:
    name: str
    version: str | None
    source: str  # "entry point" | "drop-in"
    origin: str  # distribution name or file path
    hooks: list[str] = field(default_factory=list)


@dataclass
class PluginFailure:
    name: str
    source: str
    stage: str  # "import" | hook name
    error: str

    def __str__(self) -> str:
        return f"plugin '{self.name}' ({self.source}) failed at {self.stage}: {self.error}"


def _allow_list() -> set[str] | None:
    raw = os.environ.get(ALLOW_ENV)
    if raw is None:
        return None
    return {n.strip() for n in raw.split(",") if n.strip()}


def _error_text(exc: BaseException) -> str:
    return f"{type(exc).__name__}: {exc}"


class PluginHost:
    """A pluggy manager plus what was loaded from where and what failed."""

    def __init__(self, *, entry_points: bool = True, dropin_dirs: list[Path] | None = None):
        self.pm = pluggy.PluginManager("agile")
        self.pm.add_hookspecs(hookspecs)
        self.infos: dict[str, PluginInfo] = {}
        self.failures: list[PluginFailure] = []
        self.warnings: list[str] = []
        self._available: set[str] = set()  # every plugin name seen, loaded or not
        allow = _allow_list()
        if entry_points:
            self._load_entry_points(allow)
        for d in dropin_dirs or []:
            self._load_dropins(Path(d), allow)
        for p in os.environ.get(DROPIN_ENV, "").split(os.pathsep):
            if not p:
                continue
            if not Path(p).is_dir():
                what = "does not exist" if not Path(p).exists() else "is not a directory"
                self.warnings.append(f"{DROPIN_ENV}: folder '{p}' {what}; no drop-in plugins loaded from it")
                continue
            self._load_dropins(Path(p), allow)
        if allow is not None:
            self._check_allow_list(allow)

    def _check_allow_list(self, allow: set[str]) -> None:
        available = sorted(self._available)
        for name in sorted(allow - self._available):
            close = difflib.get_close_matches(name, available, n=1, cutoff=0.6)
            hint = f"did you mean '{close[0]}'? " if close else ""
            self.warnings.append(f"{ALLOW_ENV} names '{name}', which is no installed plugin; {hint}"
                                 f"available: {', '.join(available) or 'none'}")

    # -- loading -------------------------------------------------------------
    def _load_entry_points(self, allow: set[str] | None) -> None:
        for ep in sorted(md.entry_points(group=ENTRY_POINT_GROUP), key=lambda e: e.name):
            self._available.add(ep.name)
            if allow is not None and ep.name not in allow:
                continue
            if ep.name in self.infos:
                continue  # the same distribution seen twice on sys.path
            dist = ep.dist.name if ep.dist else "?"
            version = ep.dist.version if ep.dist else None
            try:
                module = ep.load()
            except Exception as exc:  # noqa: BLE001 - any import error is the plugin's
                self.failures.append(PluginFailure(ep.name, f"entry point {ep.value}", "import", _error_text(exc)))
                continue
            self.add(module, ep.name, PluginInfo(ep.name, version, "entry point", dist))

    def _load_dropins(self, folder: Path, allow: set[str] | None) -> None:
        if not folder.is_dir():
            return
        for path in sorted(folder.glob("*.py")):
            name = path.stem
            self._available.add(name)
            if allow is not None and name not in allow:
                continue
            try:
                spec = importlib.util.spec_from_file_location(f"agile_dropin_{name}", path)
                if spec is None or spec.loader is None:
                    raise ImportError(f"cannot load {path} as a Python module")
                module = importlib.util.module_from_spec(spec)
                sys.modules[spec.name] = module
                spec.loader.exec_module(module)
            except Exception as exc:  # noqa: BLE001
                self.failures.append(PluginFailure(name, f"drop-in {path}", "import", _error_text(exc)))
                continue
            self.add(module, name, PluginInfo(name, None, "drop-in", str(path)))

    def add(self, module: object, name: str, info: PluginInfo | None = None) -> None:
        """Register an already-imported plugin object (also used by tests)."""
        self.pm.register(module, name=name)
        info = info or PluginInfo(name, None, "direct", repr(module))
        info.hooks = sorted(impl.name for impl in self.pm.get_hookcallers(module) or [])
        self.infos[name] = info

    # -- calling -------------------------------------------------------------
    def call_each(self, hook_name: str, **kwargs) -> None:
        """Call every implementation of ``hook_name`` separately.

        A plugin that raises is recorded and skipped, so one broken plugin
        cannot take the others' registrations down with it.
        """
        caller = getattr(self.pm.hook, hook_name)
        for impl in reversed(caller.get_hookimpls()):  # registration order
            try:
                impl.function(**{k: kwargs[k] for k in impl.argnames})
            except Exception as exc:  # noqa: BLE001
                info = self.infos.get(impl.plugin_name)
                source = f"{info.source} {info.origin}" if info else "?"
                self.failures.append(PluginFailure(impl.plugin_name, source, hook_name, _error_text(exc)))
