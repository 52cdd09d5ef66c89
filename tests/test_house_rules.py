"""House rules checked over the whole package, generically (new modules are picked up).

(a) every name in every ``__all__`` imports;
(b) only ``inhand.sim`` steps the simulator (``mj_step``, ``mj_step1``, ``mj_step2``,
    ``mujoco.rollout``);
(c) no module uses the global numpy (or stdlib) RNG: an ``np.random.Generator`` is passed in;
(d) no string holds MJCF (``<mujoco``, ``<worldbody``): models are built with MjSpec.

Each scanner is a function of source text, and each has a self-check on a planted violation, so
these tests can fail.
"""

from __future__ import annotations

import ast
import importlib
import pkgutil
from collections.abc import Callable, Iterator
from pathlib import Path

import pytest

import inhand

PACKAGE_DIR = Path(inhand.__file__).resolve().parent
SRC_DIR = PACKAGE_DIR.parent

# --- discovery ------------------------------------------------------------------------------


def _walk_module_names() -> tuple[list[str], list[str]]:
    """Every module under inhand (by pkgutil), and the packages that failed to import."""
    failed: list[str] = []
    names = ["inhand"]
    for info in pkgutil.walk_packages(inhand.__path__, prefix="inhand.", onerror=failed.append):
        names.append(info.name)
    return sorted(set(names)), failed


MODULE_NAMES, WALK_FAILURES = _walk_module_names()


def _source_files() -> list[Path]:
    return sorted(PACKAGE_DIR.rglob("*.py"))


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(SRC_DIR).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def _sources() -> Iterator[tuple[str, str]]:
    """(module name, source text) of every .py file under src/inhand."""
    for path in _source_files():
        yield _module_name(path), path.read_text(encoding="utf-8")


# --- (a) every __all__ name imports ---------------------------------------------------------


def test_the_package_walk_found_modules_and_no_walk_errors() -> None:
    assert "inhand.errors" in MODULE_NAMES
    assert "inhand.spatial.rotations" in MODULE_NAMES
    assert WALK_FAILURES == [], f"packages that failed to import while walking: {WALK_FAILURES}"


def test_every_source_file_is_a_walked_module() -> None:
    """pkgutil misses modules in folders without __init__.py; catch that here."""
    missing = sorted({_module_name(p) for p in _source_files()} - set(MODULE_NAMES))
    assert missing == [], f"modules not reachable as packages (missing __init__.py?): {missing}"


@pytest.mark.parametrize("module_name", MODULE_NAMES)
def test_every_all_name_imports(module_name: str) -> None:
    module = importlib.import_module(module_name)
    exported = getattr(module, "__all__", None)
    if exported is None:
        return
    assert isinstance(exported, list | tuple), f"{module_name}.__all__ must be a list or tuple"
    assert all(isinstance(n, str) for n in exported), f"{module_name}.__all__ holds non-strings"
    dupes = sorted({n for n in exported if list(exported).count(n) > 1})
    assert dupes == [], f"{module_name}.__all__ lists {dupes} more than once"
    missing = [n for n in exported if not hasattr(module, n)]
    assert missing == [], f"{module_name}.__all__ names that do not exist: {missing}"


# --- shared AST helpers ---------------------------------------------------------------------


def _import_aliases(tree: ast.AST) -> dict[str, str]:
    """Local name -> fully qualified name, from the module's absolute imports."""
    aliases: dict[str, str] = {}
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for a in node.names:
                if a.asname:
                    aliases[a.asname] = a.name
                else:
                    top = a.name.split(".")[0]
                    aliases[top] = top
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            for a in node.names:
                aliases[a.asname or a.name] = f"{node.module}.{a.name}"
    return aliases


def _dotted(node: ast.expr, aliases: dict[str, str]) -> str | None:
    """The qualified name of ``a.b.c`` with its base resolved through the imports, else None."""
    attrs: list[str] = []
    while isinstance(node, ast.Attribute):
        attrs.append(node.attr)
        node = node.value
    if not isinstance(node, ast.Name):
        return None
    base = aliases.get(node.id, node.id)
    return ".".join([base, *reversed(attrs)])


def _imported_names(tree: ast.AST) -> Iterator[tuple[ast.stmt, str]]:
    """Every absolutely imported qualified name, e.g. ``numpy.random.rand``."""
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for a in node.names:
                yield node, a.name
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            for a in node.names:
                yield node, f"{node.module}.{a.name}"


def _references(tree: ast.AST, aliases: dict[str, str]) -> Iterator[tuple[ast.expr, str]]:
    """Every name or attribute chain, resolved (calls, and aliases like ``f = mujoco.mj_step``)."""
    for node in ast.walk(tree):
        if isinstance(node, ast.Attribute | ast.Name):
            name = _dotted(node, aliases)
            if name is not None:
                yield node, name


def _find_uses(
    tree: ast.AST, aliases: dict[str, str], module: str, is_bad: Callable[[str], bool]
) -> list[str]:
    """``module:line: name`` for every reference or import whose qualified name is bad."""
    found = {
        f"{module}:{n.lineno}: {name}" for n, name in _references(tree, aliases) if is_bad(name)
    }
    found |= {
        f"{module}:{n.lineno}: import {name}" for n, name in _imported_names(tree) if is_bad(name)
    }
    return sorted(found)


# --- (b) only inhand.sim steps the simulator ------------------------------------------------

STEP_FUNCTIONS = frozenset({"mj_step", "mj_step1", "mj_step2"})


def _is_stepping(name: str) -> bool:
    parts = name.split(".")
    if parts[-1] in STEP_FUNCTIONS:
        return True
    return parts[:2] == ["mujoco", "rollout"]


def find_sim_stepping(source: str, module: str) -> list[str]:
    """Places in ``source`` (module ``module``) that step MuJoCo outside ``inhand.sim``."""
    if module == "inhand.sim" or module.startswith("inhand.sim."):
        return []
    tree = ast.parse(source)
    return _find_uses(tree, _import_aliases(tree), module, _is_stepping)


def test_only_sim_steps_the_simulator() -> None:
    bad = [v for m, src in _sources() for v in find_sim_stepping(src, m)]
    assert bad == [], "only inhand.sim may call mj_step / mj_step1 / mj_step2 / rollout:\n" + (
        "\n".join(bad)
    )


@pytest.mark.parametrize(
    "snippet",
    [
        "import mujoco\nmujoco.mj_step(m, d)\n",
        "import mujoco as mj\nmj.mj_step1(m, d)\n",
        "from mujoco import mj_step2\nmj_step2(m, d)\n",
        "import mujoco\nstep = mujoco.mj_step\n",
        "from mujoco import rollout\nrollout.rollout(m, d, x0, ctrl)\n",
        "import mujoco.rollout\n",
        "from mujoco.rollout import Rollout\n",
    ],
)
def test_stepping_scanner_detects_planted_violations(snippet: str) -> None:
    assert find_sim_stepping(snippet, "inhand.control.planted") != []
    assert find_sim_stepping(snippet, "inhand.sim.plant") == []
    assert find_sim_stepping(snippet, "inhand.sim") == []


def test_stepping_scanner_passes_clean_code() -> None:
    clean = "import mujoco\nmujoco.mj_forward(m, d)\nmujoco.mj_kinematics(m, d)\nx = 'mj_step'\n"
    assert find_sim_stepping(clean, "inhand.kinematics.planted") == []
    # A package merely named like sim is not inhand.sim.
    assert find_sim_stepping("import mujoco\nmujoco.mj_step(m, d)\n", "inhand.simulate") != []


# --- (c) no global RNG ----------------------------------------------------------------------

GLOBAL_NUMPY_RNG = frozenset(
    {
        "rand",
        "randn",
        "seed",
        "normal",
        "uniform",
        "choice",
        "randint",
        "random",
        "random_sample",
        "random_integers",
        "ranf",
        "sample",
        "shuffle",
        "permutation",
        "standard_normal",
        "multivariate_normal",
        "get_state",
        "set_state",
    }
)
GLOBAL_STDLIB_RNG = frozenset(
    {"random", "seed", "uniform", "gauss", "normalvariate", "choice", "choices", "randint"}
    | {"randrange", "shuffle", "sample", "getrandbits", "setstate", "getstate"}
)


def _is_global_rng(name: str) -> bool:
    parts = name.split(".")
    if len(parts) == 3 and parts[:2] == ["numpy", "random"]:
        return parts[2] in GLOBAL_NUMPY_RNG
    return len(parts) == 2 and parts[0] == "random" and parts[1] in GLOBAL_STDLIB_RNG


def find_global_rng(source: str, module: str) -> list[str]:
    """Places in ``source`` that use numpy's (or Python's) hidden global random state."""
    tree = ast.parse(source)
    aliases = _import_aliases(tree)
    aliases.setdefault("np", "numpy")  # so a missing import cannot hide np.random.rand
    return _find_uses(tree, aliases, module, _is_global_rng)


def test_no_global_rng() -> None:
    bad = [v for m, src in _sources() for v in find_global_rng(src, m)]
    assert bad == [], "pass an np.random.Generator instead of the global RNG:\n" + "\n".join(bad)


@pytest.mark.parametrize(
    "snippet",
    [
        "import numpy as np\nx = np.random.rand(3)\n",
        "import numpy as np\nnp.random.seed(0)\n",
        "import numpy\ny = numpy.random.normal(0.0, 1.0)\n",
        "import numpy as np\nz = np.random.uniform()\n",
        "import numpy as np\nc = np.random.choice([1, 2])\n",
        "import numpy as np\nk = np.random.randint(3)\n",
        "import numpy as np\nn = np.random.randn(2)\n",
        "from numpy import random\nrandom.rand()\n",
        "from numpy import random as npr\nnpr.normal()\n",
        "import numpy.random as npr\nnpr.uniform()\n",
        "from numpy.random import randn\n",
        "import random\nrandom.random()\n",
    ],
)
def test_rng_scanner_detects_planted_violations(snippet: str) -> None:
    assert find_global_rng(snippet, "inhand.sensors.planted") != []


def test_rng_scanner_passes_generators() -> None:
    clean = (
        "import numpy as np\n"
        "rng = np.random.default_rng(0)\n"
        "x = rng.normal(0.0, 1.0, 3)\n"
        "y = np.random.default_rng(1).uniform()\n"
        "def f(rng: np.random.Generator) -> float:\n"
        "    return float(rng.random())\n"
        "from numpy.random import Generator, default_rng\n"
        "normal = 3.0\n"
    )
    assert find_global_rng(clean, "inhand.sensors.planted") == []


# --- (d) no MJCF strings --------------------------------------------------------------------

MJCF_MARKERS = ("<mujoco", "<worldbody")


def find_mjcf_strings(source: str, module: str) -> list[str]:
    """String (and bytes) literals in ``source`` that hold MJCF XML, f-string parts included."""
    found = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Constant) and isinstance(node.value, str | bytes):
            text = node.value if isinstance(node.value, str) else node.value.decode("latin-1")
            for marker in MJCF_MARKERS:
                if marker in text.lower():
                    found.append(f"{module}:{node.lineno}: string contains {marker!r}")
    return found


def test_no_mjcf_strings() -> None:
    bad = [v for m, src in _sources() for v in find_mjcf_strings(src, m)]
    assert bad == [], "build models with MjSpec, not MJCF strings:\n" + "\n".join(bad)


@pytest.mark.parametrize(
    "snippet",
    [
        'XML = "<mujoco><worldbody/></mujoco>"\n',
        "XML = '''\n<mujoco model=\"hand\">\n</mujoco>\n'''\n",
        'def f(n):\n    return f"<worldbody>{n}</worldbody>"\n',
        'X = "<mu" "joco/>"\n',
        "X = b'<mujoco/>'\n",
    ],
)
def test_mjcf_scanner_detects_planted_violations(snippet: str) -> None:
    assert find_mjcf_strings(snippet, "inhand.models.planted") != []


def test_mjcf_scanner_passes_clean_code() -> None:
    clean = 'import mujoco\nspec = mujoco.MjSpec()\nbody = spec.worldbody.add_body(name="mujoco")\n'
    assert find_mjcf_strings(clean, "inhand.models.planted") == []


# --- experiments stay small: an experiment supplies only what is its own -----------------------

EXPERIMENT_FUNCTION_MAX_LINES = 60
EXPERIMENT_MODULE_MAX_LINES = 400


def oversized(source: str, name: str) -> list[str]:
    """Functions of more than 60 lines and modules of more than 400, as 'name:line what n'."""
    out = []
    lines = len(source.splitlines())
    if lines > EXPERIMENT_MODULE_MAX_LINES:
        out.append(f"{name} module {lines}")
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            n = (node.end_lineno or node.lineno) - node.lineno + 1
            if n > EXPERIMENT_FUNCTION_MAX_LINES:
                out.append(f"{name}:{node.lineno} {node.name} {n}")
    return out


def test_experiment_functions_and_modules_stay_small() -> None:
    found = []
    for path in sorted((PACKAGE_DIR / "experiments").rglob("*.py")):
        found += oversized(path.read_text(), str(path.relative_to(SRC_DIR)))
    assert found == []


def test_size_check_detects_a_long_function_and_a_long_module() -> None:
    body = "\n".join(f"    x{i} = {i}" for i in range(60))
    assert oversized(f"def f():\n{body}\n", "m") == ["m:1 f 61"]
    assert oversized("x = 1\n" * 401, "m") == ["m module 401"]
    assert oversized("def f():\n    return 1\n", "m") == []
