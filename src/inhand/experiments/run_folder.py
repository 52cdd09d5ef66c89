"""A fresh output folder for every run.

A run never mixes with another: by default it gets a new timestamped folder
``out/<experiment>/<YYYYmmdd-HHMMSS>[-n]``; a folder named with ``--out`` must be empty or hold
only an earlier run's outputs, which are removed first (and the caller says so). What counts as an
earlier run's outputs is read from its ``results.json``: the files its manifest lists, the
skeleton's own files, and, for a run killed before it could list them, the files written after
it started. Anything else in the folder is refused by name; nothing outside the folder is touched.
"""

from __future__ import annotations

import json
import os
import shutil
import socket
import time
from datetime import datetime
from pathlib import Path

from inhand.errors import ConfigError
from inhand.experiments.results import ensure_out_dir

__all__ = ["SKELETON_FILES", "claim_out_dir", "earlier_run_entries"]

SKELETON_FILES: frozenset[str] = frozenset({"results.json", "error.log", ".results.json.tmp"})
"""Files the skeleton itself writes into every run folder."""

_TMP_PREFIX = ".inhand-"  # temporaries of write_atomic


def _started_epoch(doc: dict[str, object]) -> float | None:
    manifest = doc.get("manifest")
    if not isinstance(manifest, dict) or not isinstance(manifest.get("started_at"), str):
        return None
    try:
        return datetime.fromisoformat(str(manifest["started_at"])).timestamp()
    except ValueError:
        return None


def earlier_run_entries(folder: Path) -> tuple[set[str], list[str]]:
    """The entries of ``folder`` that an earlier run wrote, and the others (sorted).

    With no readable ``results.json`` nothing counts as an earlier run's output.
    """
    entries = {p.name for p in folder.iterdir()}
    try:
        doc = json.loads((folder / "results.json").read_text())
    except (OSError, ValueError):
        return set(), sorted(entries)
    if not isinstance(doc, dict) or "experiment" not in doc:
        return set(), sorted(entries)
    known = set(SKELETON_FILES) | {n for n in entries if n.startswith(_TMP_PREFIX)}
    manifest = doc.get("manifest")
    listed = manifest.get("files") if isinstance(manifest, dict) else None
    artifacts = doc.get("artifacts")
    for names in (listed, artifacts):
        if isinstance(names, list):
            known |= {str(n).split("/")[0] for n in names}
    started = _started_epoch(doc)
    if started is not None and not isinstance(listed, list):  # killed before listing its files
        known |= {n for n in entries if (folder / n).lstat().st_mtime >= started - 1.0}
    ours = entries & known
    return ours, sorted(entries - ours)


def _running_pid(folder: Path) -> int | None:
    """The pid of a run on this computer still writing into ``folder``, else None."""
    try:
        doc = json.loads((folder / "results.json").read_text())
        manifest = doc["manifest"]
        pid, host = int(manifest["pid"]), manifest["host"]
    except (OSError, ValueError, KeyError, TypeError):
        return None
    if doc.get("status") != "running" or host != socket.gethostname() or pid == os.getpid():
        return None
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return None
    except PermissionError:
        return pid
    return pid


def _clear(folder: Path, names: set[str]) -> None:
    """Remove ``names`` from ``folder``, results.json last: a clear cut short still leaves a
    folder the next run recognises as an earlier run's."""
    for name in sorted(names, key=lambda n: n == "results.json"):
        path = folder / name
        if path.is_dir() and not path.is_symlink():
            shutil.rmtree(path)
        else:
            path.unlink(missing_ok=True)


def _named_folder(folder: Path) -> str:
    """Make ``folder`` ready for a run; returns the note to print ("" when it was empty)."""
    if folder.exists() and not folder.is_dir():
        raise ConfigError(f"output folder {str(folder)!r} is not writable: it is a file")
    if not folder.exists() or not any(folder.iterdir()):
        ensure_out_dir(folder)
        return ""
    ours, others = earlier_run_entries(folder)
    busy = _running_pid(folder)
    if busy is not None:
        raise ConfigError(
            f"output folder {str(folder)!r} is in use by a run still going (pid {busy}); "
            "name another folder"
        )
    if others:
        shown = ", ".join(others[:8]) + (f" and {len(others) - 8} more" if len(others) > 8 else "")
        raise ConfigError(
            f"output folder {str(folder)!r} holds files that are not an earlier run's outputs "
            f"({shown}); name a new or empty folder, or leave out --out for a fresh one"
        )
    _clear(folder, ours)
    ensure_out_dir(folder)
    return f"{folder} held an earlier run: cleared"


def _fresh_folder(parent: Path) -> Path:
    """A new folder ``parent/<YYYYmmdd-HHMMSS>[-n]`` (created here, so no two runs share it)."""
    ensure_out_dir(parent)
    stamp = time.strftime("%Y%m%d-%H%M%S")
    for n in range(1, 1000):
        folder = parent / (stamp if n == 1 else f"{stamp}-{n}")
        try:
            folder.mkdir()
        except FileExistsError:
            continue
        return ensure_out_dir(folder)
    raise ConfigError(f"no free run folder under {str(parent)!r} for {stamp}")


def claim_out_dir(
    out_dir: str | Path | None, experiment: str, root: str | Path = "out"
) -> tuple[Path, str]:
    """The run's folder and a note for the user.

    ``None`` gives a fresh timestamped folder under ``root/experiment``; a named folder must be
    new, empty, or an earlier run's (then cleared, and the note says so). ConfigError naming the
    folder for a file, an unwritable path, or a folder holding anything else.
    """
    if out_dir is None:
        return _fresh_folder(Path(root) / experiment), ""
    folder = Path(out_dir)
    return folder, _named_folder(folder)
