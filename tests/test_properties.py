"""Property-based tests (hypothesis): whatever a user feeds agile ends in a valid model or one AgileError line.

Four input models, each >= 500 generated cases, derandomized (the same cases on
every run, so CI is reproducible) and with an explicit per-case time limit
(a case that takes longer than ``CASE_S`` is a hang and fails the test):

* robot YAML files (``agile_core.robots.load_robot_file``), built by mutating the
  shipped robots and by raw text/bytes: random structures and types, units off
  by 1e3, missing and extra fields, huge/tiny/NaN/inf numbers, non-UTF-8 bytes,
  alias bombs, Python tags;
* task YAML files (``AssemblyTask``: file, geometry model, geometry build);
* CLI option strings (``--target-pose``, ``--robots``);
* ``-o KEY=VALUE`` evaluator options, through the evaluator's construction and
  one evaluation on a short path.

"Valid model" means more than "no exception": a robot's poses are finite rigid
transforms, a task's geoms have finite positive sizes, a target pose is rigid
and inside the cell, an evaluator's scores are finite or None.
"""

from __future__ import annotations

import contextlib
import math
import signal
import tempfile
import time
from pathlib import Path

import numpy as np
import pytest
import yaml
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from agile_core.errors import AgileError

PROJECT = Path(__file__).resolve().parents[1]
EXAMPLES = 500
CASE_S = 5.0  # a single case slower than this is a hang
SETTINGS = settings(max_examples=EXAMPLES, deadline=None, derandomize=True, database=None,
                    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large,
                                           HealthCheck.function_scoped_fixture, HealthCheck.filter_too_much])


class CaseTimeout(BaseException):
    pass


@contextlib.contextmanager
def time_limit(seconds: float = CASE_S):
    """Fail (CaseTimeout) instead of hanging: SIGALRM after ``seconds`` of wall time."""
    def _alarm(signum, frame):
        raise CaseTimeout(f"a single case took more than {seconds} s")

    previous = signal.signal(signal.SIGALRM, _alarm)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)


def check_one_line(exc: AgileError) -> str:
    text = str(exc)
    assert text and "\n" not in text, f"not one line: {text!r}"
    assert len(text) < 600, f"an error line of {len(text)} characters: {text[:200]}..."
    assert "Traceback" not in text
    return text


# -- building blocks -------------------------------------------------------------------------------------

SPECIAL_FLOATS = [0.0, -0.0, 1e-300, -1e-300, 5e-324, 1e300, -1e300, 1.7976931348623157e308, math.inf, -math.inf,
                  math.nan]
numbers = st.one_of(
    st.integers(min_value=-10**6, max_value=10**6),
    st.integers(min_value=-10**40, max_value=10**40),
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from(SPECIAL_FLOATS),
)
scalars = st.one_of(st.none(), st.booleans(), numbers, st.text(max_size=20),
                    st.sampled_from(["", "1e3", "0x10", "1_000", "yes", "no", "~", "NaN", "-.inf", "1,5", "١٢"]))
junk = st.recursive(scalars, lambda inner: st.one_of(st.lists(inner, max_size=4),
                                                     st.dictionaries(st.text(max_size=6), inner, max_size=3)),
                    max_leaves=8)


def _paths(doc, prefix=()):
    """Every key path in a nested dict/list document."""
    yield prefix
    if isinstance(doc, dict):
        for k, v in doc.items():
            yield from _paths(v, (*prefix, k))
    elif isinstance(doc, list):
        for i, v in enumerate(doc):
            yield from _paths(v, (*prefix, i))


def _get(doc, path):
    for p in path:
        doc = doc[p]
    return doc


@st.composite
def mutated(draw, base: dict, n_max: int = 3):
    """``base`` with 1..n_max random edits: delete, replace by junk, rescale a number, add an extra field."""
    import copy

    doc = copy.deepcopy(base)
    for _ in range(draw(st.integers(1, n_max))):
        paths = [p for p in _paths(doc) if p]
        if not paths:
            break
        path = draw(st.sampled_from(paths))
        parent, key = _get(doc, path[:-1]), path[-1]
        op = draw(st.sampled_from(["delete", "replace", "scale", "scale", "extra", "type"]))
        value = parent[key]
        if op == "delete":
            del parent[key]
        elif op == "replace":
            parent[key] = draw(junk)
        elif op == "scale" and isinstance(value, (int, float)) and not isinstance(value, bool):
            parent[key] = value * draw(st.sampled_from([1e3, 1e-3, 1e6, -1.0, 0.0, math.nan, math.inf, 1e300]))
        elif op == "scale" and isinstance(value, list):
            parent[key] = [v * 1e3 if isinstance(v, (int, float)) else v for v in value]
        elif op == "type":
            parent[key] = draw(st.sampled_from([str(value), [value], {"value": value}, None, True]))
        elif op == "extra":
            target = parent if isinstance(parent, dict) else doc
            target[draw(st.text(min_size=1, max_size=12))] = draw(junk)
    return doc


HOSTILE_TEXTS = [
    # billion laughs: 10 levels of 10 aliases -> 10^10 strings if anything expanded it
    "a: &a [lol, lol, lol, lol, lol, lol, lol, lol, lol]\n"
    + "".join(f"{chr(98 + i)}: &{chr(98 + i)} [{', '.join(['*' + chr(97 + i)] * 10)}]\n" for i in range(9))
    + "name: *j\n",
    "base: &b {pos_m: *b}\n",  # alias before its anchor is complete (an error)
    "&x [*x]\n",  # a list that contains itself
    "name: !!python/object/apply:os.system ['echo pwned > /tmp/agile-pwned']\n",
    "!!python/object/new:os.system [echo pwned]\n",
    "name: robot\nmodel: robosuite:Panda\nstiffness_n_per_m: " + "9" * 5000 + "\nrepeatability_mm: 0.1\n",
    "[" * 5000 + "]" * 5000,
    "name: x\n" + "  " * 2000 + "deep: 1\n",
    "\ufeffname: bom\n",
    "stiffness_n_per_m: 2026-13-45\n",
    "%YAML 9.9\n---\nname: x\n",
    "--- a\n--- b\n",
]


@st.composite
def yaml_bytes(draw, base: dict):
    """A YAML file: a mutated document, then maybe corrupted as text or bytes; or a hostile document."""
    kind = draw(st.sampled_from(["mutated"] * 6 + ["truncated", "inserted", "bytes", "hostile", "junk"]))
    if kind == "hostile":
        return draw(st.sampled_from(HOSTILE_TEXTS)).encode("utf-8")
    if kind == "bytes":
        return draw(st.binary(max_size=300))
    if kind == "junk":
        return yaml.safe_dump(draw(junk), allow_unicode=True).encode("utf-8")
    text = yaml.safe_dump(draw(mutated(base)), allow_unicode=True, sort_keys=False).encode("utf-8")
    if kind == "truncated":
        return text[: draw(st.integers(0, len(text)))]
    if kind == "inserted":
        at = draw(st.integers(0, len(text)))
        return text[:at] + draw(st.binary(min_size=1, max_size=8) | st.sampled_from([b"\xff", b"\xc3", b"\t", b": ",
                                                                                       b"&a ", b"*a", b"!!"])) + text[at:]
    return text


# -- robot YAML --------------------------------------------------------------------------------------------

ROBOT_BASES = [yaml.safe_load(p.read_text()) for p in sorted((PROJECT / "robots").glob("*.yaml"))]


@pytest.fixture(scope="module")
def model_names():
    from agile_core.registry import Registry

    return Registry.build().model_names()


@pytest.mark.slow
@SETTINGS
@given(data=st.data())
def test_robot_yaml_is_a_valid_robot_or_one_error(data, model_names):
    from agile_core.geometry import is_rigid
    from agile_core.robot_spec import implausible
    from agile_core.robots import load_robot_file

    content = data.draw(yaml_bytes(data.draw(st.sampled_from(ROBOT_BASES))))
    with tempfile.TemporaryDirectory() as d:
        path = Path(d) / "robot.yaml"
        path.write_bytes(content)
        with time_limit():
            try:
                spec = load_robot_file(path, model_names)
            except AgileError as exc:
                assert str(path) in check_one_line(exc)
                event("one-line error")
                return
    event("valid robot")
    assert spec.model in model_names and not implausible(spec)
    for pose in (spec.base, spec.tool):
        assert is_rigid(pose.matrix())
    assert math.isfinite(spec.stiffness_n_per_m) and math.isfinite(spec.repeatability_mm)


# -- task YAML ---------------------------------------------------------------------------------------------

TASK_BASES = [yaml.safe_load(p.read_text()) for p in sorted((PROJECT / "tasks").glob("*/task.yaml"))]


@pytest.fixture(scope="module")
def kinds():
    from agile_core.registry import Registry

    return Registry.build().kinds


@pytest.mark.slow
@SETTINGS
@given(data=st.data())
def test_task_yaml_is_a_valid_task_or_one_error(data, kinds):
    from agile_tasks.task import AssemblyTask

    base = data.draw(st.sampled_from(TASK_BASES))
    content = data.draw(yaml_bytes(base))
    with tempfile.TemporaryDirectory() as d:
        folder = Path(d) / base["name"]
        folder.mkdir()
        (folder / "task.yaml").write_bytes(content)
        task = AssemblyTask(folder, kinds)
        with time_limit():
            try:
                geoms = task.geoms()
                T_grasp = task.T_object_grasp
                clearance = task.clearance_m
                spec = task.spec
            except AgileError as exc:
                check_one_line(exc)
                event("one-line error")
                return
    event("valid task")
    assert geoms and all(g["body"] in ("part", "object") for g in geoms)
    for g in geoms:
        if g["type"] == "mesh":
            assert Path(g["mesh_file"]).is_file()
            continue
        size = np.asarray(g["size_m"], dtype=float)
        assert np.all(np.isfinite(size)) and np.all(size > 0), g
        assert np.all(np.isfinite(g.get("pos_m", [0, 0, 0])))
    assert np.all(np.isfinite(T_grasp)) and math.isfinite(clearance)
    assert spec.env.max_steps > 0 and spec.ppo.frames >= 0


# -- CLI option strings ------------------------------------------------------------------------------------

number_texts = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.integers(-10**6, 10**6).map(str),
    st.sampled_from(["", " ", "nan", "inf", "-inf", "1e400", "-1e-400", "0x10", "1_0", "١", "½", "0.1.2", "+0", "e3",
                     "1e3", "100", "-600", "0.05", "30", "1e308"]),
)


plausible = st.floats(min_value=-7.0, max_value=7.0).map(lambda v: f"{v:.6g}")


@st.composite
def pose_texts(draw):
    kind = draw(st.sampled_from(["text", "numbers", "plausible", "plausible"]))
    if kind == "text":
        return draw(st.text(max_size=40))
    if kind == "numbers":
        parts = draw(st.lists(number_texts, min_size=0, max_size=6))
    else:  # metre-sized values, some past 5 m, sometimes one junk entry
        parts = draw(st.lists(plausible, min_size=3, max_size=4))
        if draw(st.integers(0, 4)) == 0:
            parts[draw(st.integers(0, len(parts) - 1))] = draw(number_texts)
    return draw(st.sampled_from([",", ",", ", ", ";", " "])).join(parts)


@SETTINGS
@given(text=pose_texts())
def test_target_pose_string_is_a_pose_in_the_cell_or_one_error(text):
    from agile_core.geometry import MAX_PART_DISTANCE_M, is_rigid
    from agile_core.robot_context import target_pose_matrix

    with time_limit():
        try:
            T = target_pose_matrix(text)
        except AgileError as exc:
            check_one_line(exc)
            event("one-line error")
            return
    event("valid pose")
    assert T.shape == (4, 4) and is_rigid(T)
    assert np.linalg.norm(T[:3, 3]) <= MAX_PART_DISTANCE_M


@pytest.fixture(scope="module")
def shipped_robots(model_names):
    from agile_core.robots import load_robots

    return load_robots((), model_names)


@SETTINGS
@given(parts=st.lists(st.one_of(st.sampled_from(["panda", "ur5e", "iiwa", " panda ", "PANDA", "", " "]),
                                st.text(max_size=10)), max_size=6),
       sep=st.sampled_from([",", ", ", ",,", ";"]))
def test_robots_option_is_a_set_of_distinct_robots_or_one_error(parts, sep, shipped_robots):
    from agile_core.robots import select_robots

    text = sep.join(parts)
    with time_limit():
        try:
            chosen = select_robots(shipped_robots, text)
        except AgileError as exc:
            check_one_line(exc)
            event("one-line error")
            return
    event("valid robot set")
    names = [r.spec.name for r in chosen]
    assert names and len(set(names)) == len(names) and set(names) <= set(shipped_robots)


# -- -o KEY=VALUE evaluator options -------------------------------------------------------------------------

OPTION_KEYS = ["mode", "noise", "state_cells", "obs_cells", "cell_size_m", "include_residual", "threshold", "inner",
               "dx_limit_m"]
value_texts = st.one_of(
    number_texts,
    st.sampled_from(["paper", "exact", "constant", "accumulating", "aif", "baseline", "threshold", "true", "false",
                     "null", "~", "[1, 2]", "{a: 1}", "&a [*a]", "!!python/object/apply:os.system [true]", "'",
                     "2", "3", "10", "16", "64", "100000", "1000000000", "1e-9", "0.00016", "-1", "0"]),
    st.text(max_size=12),
)


WELL_TYPED = {  # values each option's evaluator accepts, so that half the cases get as far as scoring
    "aif": {"mode": st.sampled_from(["paper", "exact"]), "noise": st.sampled_from(["constant", "accumulating"]),
            "state_cells": st.integers(2, 40).map(str), "obs_cells": st.integers(1, 8).map(str),
            "cell_size_m": st.floats(1e-5, 1e-2).map(lambda v: f"{v:.3g}")},
    "baseline": {"include_residual": st.sampled_from(["true", "false", "yes", "no"])},
    "threshold": {"threshold": st.floats(1e-3, 1e4).map(lambda v: f"{v:.4g}"),
                  "dx_limit_m": st.floats(1e-6, 1e-2).map(lambda v: f"{v:.3g}"),
                  "inner": st.sampled_from(["aif", "baseline"])},
}


@st.composite
def option_items(draw, name: str):
    items = []
    if draw(st.booleans()):  # well-typed: a few of the evaluator's own options with values of their type
        table = WELL_TYPED[name]
        for key in draw(st.lists(st.sampled_from(sorted(table)), max_size=3, unique=True)):
            items.append(f"{key}={draw(table[key])}")
        return items
    for _ in range(draw(st.integers(0, 4))):
        key = draw(st.one_of(st.sampled_from(OPTION_KEYS), st.text(max_size=8)))
        sep = draw(st.sampled_from(["=", "=", "=", ":", ""]))
        items.append(f"{key}{sep}{draw(value_texts)}")
    return items


@pytest.fixture(scope="module")
def evaluation_inputs():
    from agile_core.interfaces import EvaluationContext
    from agile_core.registry import Registry
    from aif_paths import paper_candidates, peg_path

    registry = Registry.build()
    nominal = peg_path(step_mm=4.0)
    candidates = paper_candidates(len(nominal))
    context = EvaluationContext(task="synthetic_peg", clearance_m=2e-4, make_evaluator=registry.evaluator)
    return registry, nominal, candidates, context


@SETTINGS
@given(data=st.data(), name=st.sampled_from(["aif", "baseline", "threshold"]))
def test_evaluator_options_give_an_evaluator_that_scores_or_one_error(data, name, evaluation_inputs):
    from agile_core import boundary
    from agile_core.cli.allocate import parse_options

    registry, nominal, candidates, context = evaluation_inputs
    items = data.draw(option_items(name))
    with time_limit(20.0):
        try:
            options = parse_options(items)
            evaluator = registry.evaluator(name, **options)
            scores = boundary.evaluate(evaluator, nominal, candidates, context)
        except AgileError as exc:
            check_one_line(exc)
            event("one-line error")
            return
    event("scored")
    assert len(scores) == len(candidates)
    for s in scores:
        assert s.score is None or math.isfinite(s.score)
        assert s.probability is None or 0.0 <= s.probability <= 1.0


# -- alias bombs cost neither memory nor time ----------------------------------------------------------------

def test_alias_bomb_is_refused_in_bounded_time_and_memory(tmp_path):
    import tracemalloc

    from agile_core.robots import load_robot_file

    path = tmp_path / "bomb.yaml"
    path.write_text(HOSTILE_TEXTS[0])
    tracemalloc.start()
    t0 = time.perf_counter()
    with pytest.raises(AgileError, match="alias bomb"):
        load_robot_file(path)
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    assert time.perf_counter() - t0 < 2.0 and peak < 20e6, (time.perf_counter() - t0, peak)


def test_python_tags_never_run(tmp_path):
    from agile_core.robots import load_robot_file

    marker = Path("/tmp/agile-pwned")
    marker.unlink(missing_ok=True)
    path = tmp_path / "tag.yaml"
    path.write_text(HOSTILE_TEXTS[3])
    with pytest.raises(AgileError, match="malformed YAML"):
        load_robot_file(path)
    assert not marker.exists()


# -- the whole command line: exit 0, or exit 1/2 with one error line -------------------------------------------

OPTION_VALUES = {
    "--target-pose": pose_texts(),
    "--capacity": number_texts,
    "--localization-mm": number_texts,
    "--realization": st.one_of(st.sampled_from(["static", "configuration", "Static", ""]), st.text(max_size=8)),
    "--evaluator": st.one_of(st.sampled_from(["aif", "baseline", "threshold", "AIF", ""]), st.text(max_size=8)),
    "-o": st.builds(lambda k, v: f"{k}={v}", st.sampled_from(OPTION_KEYS), value_texts),
    "--robots": st.one_of(st.sampled_from(["panda", "panda,ur5e", "panda,panda", "", ","]), st.text(max_size=10)),
}


@st.composite
def allocate_argv(draw):
    argv = ["allocate", draw(st.sampled_from(["peg_in_hole", "peg_in_hole", "no_such_task", ""]))]
    names = draw(st.lists(st.sampled_from(sorted(OPTION_VALUES)), min_size=1, max_size=3))
    if "--robots" not in names:
        argv += ["--robots", "panda"]  # one robot keeps the cases that run an allocation short
    for name in names:
        argv += [name, draw(OPTION_VALUES[name])]
    argv += draw(st.lists(st.sampled_from(["--assign", "--json", "--timings"]), max_size=2, unique=True))
    return argv


@pytest.mark.slow
@SETTINGS
@given(argv=allocate_argv())
def test_allocate_command_line_succeeds_or_prints_one_error(argv, cli):
    with time_limit(30.0):
        result = cli(*argv)
    assert result.exception is None or isinstance(result.exception, SystemExit), (
        f"{argv}: {type(result.exception).__name__}: {result.exception}")
    assert "Traceback" not in result.stderr and "Traceback" not in result.stdout
    event(f"exit {result.exit_code}")
    if result.exit_code == 0:
        assert result.stdout.strip()
        return
    assert result.exit_code in (1, 2), (argv, result.exit_code, result.output)
    lines = [ln for ln in result.stderr.strip().splitlines() if not ln.startswith("warning: ")]
    assert len(lines) == 1, (argv, result.stderr)
