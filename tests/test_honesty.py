"""The honesty rule (DESIGN.md): a controller sees only what a real robot would have.

(a) During real trials of every registered controller (inhand.control.registry, each in the
    short setting of the experiment that exercises it) every Observation (and Task) a controller
    receives holds plain numbers, arrays and sensor readings only: no MjModel / MjData / MjSpec,
    no SimPlant, no Truth, nothing from the simulator or the scene.
(b) After the trial no controller instance references the simulator through its attributes.
(c) The controllers run unchanged on a "replay plant": the recorded observations are fed to
    fresh controllers in a separate process where inhand.sim, inhand.experiments and the scene
    builders cannot be imported and every entry point of mujoco raises. They return the same
    finite commands and statuses as in the real run.

The import rules are the import-linter contracts in pyproject.toml.
"""

from __future__ import annotations

import dataclasses
import enum
import json
import pickle
import subprocess
import sys
import types
from collections.abc import Iterator, Mapping
from functools import partial
from pathlib import Path
from typing import Any

import mujoco
import numpy as np
import pytest

from inhand.control.interface import Observation, Task
from inhand.control.registry import CONTROLLERS
from inhand.experiments.registry import get_experiment
from inhand.experiments.skeleton import run_experiment
from inhand.models.hands.allegro import allegro_robot_model
from inhand.sensors.readings import Force3, JointState, Reading
from inhand.sim.plant import SimPlant
from inhand.sim.truth import Truth

#: Modules whose objects a controller must never hold: the simulator, the simulated world, the
#: experiment harness around it.
FORBIDDEN_MODULES = (
    "mujoco",
    "inhand.sim",
    "inhand.experiments",
    "inhand.runtime",
    "inhand.viz",
    "inhand.models.objects",
    "inhand.models.scene",
)
SIM_TYPES = (mujoco.MjModel, mujoco.MjData, mujoco.MjSpec, SimPlant, Truth)
_PLAIN = (bool, int, float, str, type(None), np.floating, np.integer, np.bool_)


def _forbidden_module(module: str | None) -> bool:
    m = module or ""
    return any(m == f or m.startswith(f + ".") for f in FORBIDDEN_MODULES)


# --- (a) what an observation may contain: a whitelist -----------------------------------------


def observation_violations(value: Any, path: str = "observation") -> list[str]:
    """Paths of everything in an Observation (or Task) that is not a plain number, string,
    numeric array, reading, mapping or sequence of those."""
    out: list[str] = []
    seen: set[int] = set()

    def walk(v: Any, p: str) -> None:
        if isinstance(v, SIM_TYPES) or _forbidden_module(type(v).__module__):
            out.append(f"{p}: {type(v).__module__}.{type(v).__qualname__}")
            return
        if isinstance(v, _PLAIN):
            return
        if id(v) in seen:
            return
        seen.add(id(v))
        if isinstance(v, np.ndarray):
            if v.dtype.kind not in "biuf":
                out.append(f"{p}: array of dtype {v.dtype}")
            return
        task_part = dataclasses.is_dataclass(v) and type(v).__module__.startswith("inhand.control.")
        if isinstance(v, (Observation, Reading, Task)) or task_part:
            for f in dataclasses.fields(v):
                walk(getattr(v, f.name), f"{p}.{f.name}")
            extra = set(vars(v)) - {f.name for f in dataclasses.fields(v)}
            if extra:
                out.append(f"{p}: attributes beyond its fields: {sorted(extra)}")
            return
        if isinstance(v, Mapping):
            for k, item in v.items():
                walk(k, f"{p}[key {k!r}]")
                walk(item, f"{p}[{k!r}]")
            return
        if isinstance(v, (list, tuple)):
            for i, item in enumerate(v):
                walk(item, f"{p}[{i}]")
            return
        out.append(f"{p}: {type(v).__module__}.{type(v).__qualname__} is not plain data")

    walk(value, path)
    return out


# --- (b) what a controller may reference: anything but the simulated world --------------------


def reference_violations(root: Any, path: str = "controller") -> list[str]:
    """Paths from ``root`` (through attributes, dataclass fields, containers, bound methods and
    closures) to any object of a forbidden module or a simulator type. Cycles are guarded."""
    out: list[str] = []
    seen: set[int] = set()

    def children(v: Any) -> Iterator[tuple[str, Any]]:
        if isinstance(v, Mapping):
            for k, item in v.items():
                yield f"[key {k!r}]", k
                yield f"[{k!r}]", item
        elif isinstance(v, (list, tuple, set, frozenset)):
            for i, item in enumerate(v):
                yield f"[{i}]", item
        elif isinstance(v, np.ndarray):
            if v.dtype.kind == "O":
                for i, item in enumerate(v.ravel()):
                    yield f"[{i}]", item
        elif isinstance(v, types.MethodType):
            yield ".__self__", v.__self__
            yield ".__func__", v.__func__
        elif isinstance(v, types.FunctionType):
            for i, cell in enumerate(v.__closure__ or ()):
                yield f".<closure {i}>", cell.cell_contents
            for i, d in enumerate(v.__defaults__ or ()):
                yield f".<default {i}>", d
            for k, d in (v.__kwdefaults__ or {}).items():
                yield f".<kwdefault {k}>", d
        elif isinstance(v, partial):
            yield ".func", v.func
            yield ".args", v.args
            yield ".keywords", v.keywords
        else:
            if hasattr(v, "__dict__") and not isinstance(v, type):
                for k, item in vars(v).items():
                    yield f".{k}", item
            for k in getattr(type(v), "__slots__", ()):
                if hasattr(v, k):
                    yield f".{k}", getattr(v, k)

    def walk(v: Any, p: str) -> None:
        if isinstance(v, types.ModuleType):
            if _forbidden_module(v.__name__):
                out.append(f"{p}: the module {v.__name__}")
            return
        if isinstance(v, type):
            if _forbidden_module(v.__module__):
                out.append(f"{p}: the class {v.__module__}.{v.__qualname__}")
            return
        if isinstance(v, SIM_TYPES) or _forbidden_module(type(v).__module__):
            out.append(f"{p}: {type(v).__module__}.{type(v).__qualname__}")
            return
        if isinstance(v, (*_PLAIN, enum.Enum)) or id(v) in seen:
            return
        seen.add(id(v))
        if isinstance(v, types.FunctionType) and _forbidden_module(v.__module__):
            out.append(f"{p}: function {v.__module__}.{v.__qualname__}")
        for suffix, child in children(v):
            walk(child, p + suffix)

    walk(root, path)
    return out


# --- the checkers can fail ----------------------------------------------------------------------


def _plain_observation(**readings: Reading) -> Observation:
    return Observation(
        t=0.0,
        joints=JointState(t=0.0, q=np.zeros(16)),
        q_command=np.zeros(16),
        readings={"index_force": Force3(t=0.0, force_S=np.ones(3)), **readings},
    )


def test_observation_checker_accepts_plain_data_and_flags_the_simulator() -> None:
    assert observation_violations(_plain_observation()) == []
    data = mujoco.MjData(allegro_robot_model())
    bad = Observation(
        t=0.0, joints=JointState(t=0.0, q=np.zeros(16)), q_command=np.zeros(16),
        readings={"sim": data},
    )  # fmt: skip
    assert observation_violations(bad) == ["observation.readings['sim']: mujoco._structs.MjData"]
    truth = Truth(t=0.0, X_WP=np.eye(4), X_PO=np.eye(4))
    assert observation_violations({"nested": [truth]}) != []
    assert observation_violations({"arr": np.array([object()])}) != []

    @dataclasses.dataclass(frozen=True, kw_only=True)
    class Sneaky(Reading):
        data: Any = None

    assert observation_violations(_plain_observation(x=Sneaky(t=0.0, data=data))) != []
    assert observation_violations({"x": object()}) != []  # not whitelisted


def test_reference_checker_flags_paths_to_the_simulator() -> None:
    model = allegro_robot_model()

    class Holder:
        def __init__(self) -> None:
            self.ok = {"a": np.zeros(3), "b": [1.0, (2.0, "x")]}
            self.cycle = self

    h = Holder()
    assert reference_violations(h) == []
    h.hidden = {"k": [lambda: model]}  # type: ignore[attr-defined]
    assert reference_violations(h) == [
        "controller.hidden['k'][0].<closure 0>: mujoco._structs.MjModel"
    ]

    class Bound:
        def __init__(self, m: Any) -> None:
            self.m = m

        def read(self) -> None: ...

    h2 = Holder()
    h2.cb = Bound(mujoco.MjData(model)).read  # type: ignore[attr-defined]
    assert reference_violations(h2) == ["controller.cb.__self__.m: mujoco._structs.MjData"]
    h3 = Holder()
    h3.mod = mujoco  # type: ignore[attr-defined]
    assert reference_violations(h3) == ["controller.mod: the module mujoco"]


# --- real trials, every call of every registered controller recorded ---------------------------


@dataclasses.dataclass
class Recorded:
    """Every registered controller's instances in the trials that exercise them."""

    violations: list[str]
    instances: list[Any]
    classes: dict[int, str]  # instance index -> controller registry name
    ctor: dict[int, bytes]  # instance index -> pickled (args, kwargs)
    events: dict[int, list[tuple]]  # ("reset", obs, task) / ("step", obs, q_target, code)
    statuses: dict[str, str]  # experiment -> result status
    nonfinite_telemetry: list[str]


def _record_calls(mp: pytest.MonkeyPatch, rec: Recorded, name: str, cls: type) -> None:
    """Wrap the class's __init__, reset and step (on the class: whichever module builds it)."""
    init, reset, step = cls.__init__, cls.reset, cls.step

    def init_(self: Any, *args: Any, **kwargs: Any) -> None:
        init(self, *args, **kwargs)
        self._honesty_id = len(rec.instances)
        rec.instances.append(self)
        rec.classes[self._honesty_id] = name
        rec.ctor[self._honesty_id] = pickle.dumps((args, kwargs))
        rec.events[self._honesty_id] = []

    def reset_(self: Any, observation: Observation, task: Task) -> None:
        rec.violations.extend(observation_violations(observation, f"{name}.reset observation"))
        rec.violations.extend(observation_violations(task, f"{name}.reset task"))
        rec.events[self._honesty_id].append(("reset", pickle.dumps(observation), task))
        reset(self, observation, task)

    def step_(self: Any, observation: Observation) -> Any:
        rec.violations.extend(observation_violations(observation, f"{name}.step"))
        blob = pickle.dumps(observation)
        command, status = step(self, observation)
        rec.nonfinite_telemetry.extend(
            f"{name} t={observation.t:.2f}: {k}"
            for k, v in status.telemetry.items()
            if not np.all(np.isfinite(np.asarray(v, dtype=float)))
        )
        rec.events[self._honesty_id].append(
            ("step", blob, np.array(command.q_target, dtype=float), status.code.value)
        )
        return command, status

    mp.setattr(cls, "__init__", init_)
    mp.setattr(cls, "reset", reset_)
    mp.setattr(cls, "step", step_)


@pytest.fixture(scope="module")
def recorded(tmp_path_factory: pytest.TempPathFactory) -> Recorded:
    rec = Recorded([], [], {}, {}, {}, {}, [])
    with pytest.MonkeyPatch.context() as mp:
        for name, entry in CONTROLLERS.items():
            _record_calls(mp, rec, name, entry.cls)
        for experiment in sorted({e.experiment for e in CONTROLLERS.values()}):
            exp = get_experiment(experiment)
            out = tmp_path_factory.mktemp(experiment)
            report = run_experiment(exp, exp.fast_config(), out, echo=False)
            # the trial ran to its end (met its criteria or not): not an error, not interrupted
            r = report.result
            met = all(c["passed"] for c in r.criteria) and not r.failure_reason
            completed = r.status == ("ok" if met else "failed") and "error" not in r.failure_reason
            rec.statuses[experiment] = (
                "completed" if completed else f"{r.status}: {r.failure_reason}"
            )
    return rec


def test_every_registered_controller_ran_in_its_trial(recorded: Recorded) -> None:
    assert set(recorded.classes.values()) == set(CONTROLLERS)
    assert recorded.statuses == {e: "completed" for e in recorded.statuses}
    for i, events in recorded.events.items():
        steps = sum(e[0] == "step" for e in events)
        assert steps >= 25, (recorded.classes[i], steps)


def test_no_telemetry_value_is_nan_in_a_real_trial(recorded: Recorded) -> None:
    assert recorded.nonfinite_telemetry == []


def test_every_observation_a_controller_receives_is_plain_data(recorded: Recorded) -> None:
    assert recorded.violations == []


def test_no_controller_references_the_simulator_after_the_trial(recorded: Recorded) -> None:
    for ctrl in recorded.instances:
        found = reference_violations(ctrl, type(ctrl).__name__)
        assert found == [], "\n".join(found)


_REPLAY = r"""
import importlib, json, pickle, sys

# the simulated world cannot be imported at all ...
for name in ("inhand.sim", "inhand.experiments", "inhand.runtime", "inhand.viz", "inhand.loop",
             "inhand.models.objects", "inhand.models.scene"):
    sys.modules[name] = None
# ... and every entry point of MuJoCo raises (the sensor package imports mujoco for its
# simulated sensor models; a controller must never need it)
import mujoco

class _Poison:
    def __init__(self, name):
        self._name = name
    def __call__(self, *args, **kwargs):
        raise RuntimeError(f"a controller reached the simulator: mujoco.{self._name}")
    def __getattr__(self, attr):
        raise RuntimeError(f"a controller reached the simulator: mujoco.{self._name}.{attr}")

for name in dir(mujoco):
    if not name.startswith("_"):
        setattr(mujoco, name, _Poison(name))

import numpy as np
from inhand.control.registry import CONTROLLERS

with open(sys.argv[1], "rb") as fh:
    doc = pickle.load(fh)
report = {}
for key, name in doc["classes"].items():
    args, kwargs = pickle.loads(doc["ctor"][key])
    ctrl = CONTROLLERS[name].cls(*args, **kwargs)
    worst, ticks, bad, codes_differ = 0.0, 0, [], 0
    for event in doc["events"][key]:
        obs = pickle.loads(event[1])
        if event[0] == "reset":
            ctrl.reset(obs, event[2])
            continue
        command, status = ctrl.step(obs)
        q = np.asarray(command.q_target)
        ticks += 1
        if q.shape != event[2].shape or not np.all(np.isfinite(q)):
            bad.append(ticks)
            continue
        worst = max(worst, float(np.max(np.abs(q - event[2]))))
        codes_differ += status.code.value != event[3]
    report[f"{name}#{key}"] = {"ticks": ticks, "bad": bad, "max_diff_rad": worst,
                               "codes_differ": codes_differ}
leaked = sorted(m for m, mod in sys.modules.items()
                if mod is not None and m.startswith(("inhand.sim", "inhand.experiments")))
report["leaked_modules"] = leaked
print(json.dumps(report))
"""


def test_controllers_run_unchanged_on_a_replay_plant(recorded: Recorded, tmp_path: Path) -> None:
    doc = {"classes": recorded.classes, "ctor": recorded.ctor, "events": recorded.events}
    path = tmp_path / "replay.pkl"
    path.write_bytes(pickle.dumps(doc))
    proc = subprocess.run(
        [sys.executable, "-c", _REPLAY, str(path)],
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
    )
    assert proc.returncode == 0, proc.stderr[-3000:]
    report = json.loads(proc.stdout.strip().splitlines()[-1])
    assert report.pop("leaked_modules") == []
    assert {k.split("#")[0] for k in report} == set(CONTROLLERS)
    for key, r in report.items():
        i = int(key.split("#")[1])
        assert r["ticks"] == sum(e[0] == "step" for e in recorded.events[i]) > 0
        assert r["bad"] == [], f"{key}: non-finite or misshapen commands at ticks {r['bad']}"
        # the same observations give the same commands: nothing but the observation steered it
        assert r["max_diff_rad"] < 1e-12, (key, r)
        assert r["codes_differ"] == 0, (key, r)


_IMPORT_WITHOUT_MUJOCO = r"""
import sys
sys.modules["mujoco"] = None  # a robot computer without the simulator installed
import inhand.control.registry
import inhand.estimation
import inhand.loop
# the kinematics the controllers are given, including every chain's IK solver
import inhand.kinematics.tip_chain, inhand.kinematics.hand, inhand.kinematics.finger_ik
import inhand.kinematics.dls_ik, inhand.kinematics.planar_arm_chain
"""


def test_controllers_import_without_the_simulator_installed() -> None:
    proc = subprocess.run(
        [sys.executable, "-c", _IMPORT_WITHOUT_MUJOCO],
        capture_output=True,
        text=True,
        timeout=60,
        check=False,
    )
    assert proc.returncode == 0, proc.stderr[-2000:]


def test_every_controller_class_is_registered() -> None:
    """A class in inhand.control with reset and step is a controller: the replay must cover it."""
    import importlib
    import inspect
    import pkgutil

    import inhand.control

    found = set()
    for info in pkgutil.iter_modules(inhand.control.__path__, "inhand.control."):
        module = importlib.import_module(info.name)
        for _, cls in inspect.getmembers(module, inspect.isclass):
            if (
                cls.__module__ == info.name
                and callable(getattr(cls, "reset", None))
                and callable(getattr(cls, "step", None))
            ):
                found.add(cls)
    from inhand.control.interface import Controller

    assert found - {Controller} == {e.cls for e in CONTROLLERS.values()}
