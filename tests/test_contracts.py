"""The import contracts catch what they claim: a copy of the package with one forbidden import
added breaks them (and the unchanged copy keeps them), so a contract cannot silently pass."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
LINT_IMPORTS = Path(sys.executable).with_name("lint-imports")

#: (module that gets the import, the import, the contract that must break)
VIOLATIONS = [
    ("control/grasp_acquisition.py", "import mujoco", "never import the simulator"),
    (
        "control/circular_reorientation.py",
        "import inhand.models.hands.allegro",
        "never import the simulator",
    ),
    ("estimation/pose_filter.py", "import inhand.sim.plant", "never import the simulator"),
    (
        "control/dual_arm_rolling.py",
        "import inhand.control.grasp_acquisition",
        "do not import each other",
    ),
    ("kinematics/chain.py", "import inhand.control.interface", "Layers"),
]


def _copy_tree(tmp_path: Path) -> Path:
    shutil.copytree(ROOT / "src", tmp_path / "src", ignore=shutil.ignore_patterns("__pycache__"))
    shutil.copy(ROOT / "pyproject.toml", tmp_path / "pyproject.toml")
    return tmp_path


def _lint(tree: Path) -> subprocess.CompletedProcess[str]:
    env = {**os.environ, "PYTHONPATH": str(tree / "src"), "COLUMNS": "250"}
    return subprocess.run(
        [str(LINT_IMPORTS), "--no-cache", str(tree / "pyproject.toml")],
        cwd=tree,
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
    )


@pytest.fixture(scope="module")
def clean_copy(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return _copy_tree(tmp_path_factory.mktemp("contracts"))


def test_the_unchanged_copy_keeps_every_contract(clean_copy: Path) -> None:
    proc = _lint(clean_copy)
    assert proc.returncode == 0, proc.stdout[-2000:]
    assert "0 broken" in proc.stdout
    assert "Contracts: 3 kept" in proc.stdout


@pytest.mark.parametrize(("module", "statement", "contract"), VIOLATIONS)
def test_a_forbidden_import_breaks_its_contract(
    module: str, statement: str, contract: str, tmp_path: Path
) -> None:
    tree = _copy_tree(tmp_path)
    path = tree / "src" / "inhand" / module
    path.write_text(path.read_text() + f"\n{statement}  # noqa\n")
    proc = _lint(tree)
    assert proc.returncode != 0, f"{statement} in {module} kept every contract"
    broken = [line for line in proc.stdout.splitlines() if line.endswith(" BROKEN")]
    assert any(contract in line for line in broken), proc.stdout
