"""The provenance of a run, written under ``manifest`` in ``results.json``.

What a paper's reader needs to rerun it: the package version, the git commit of the source when
it is a checkout (None when git or the repository is absent, never an error), the command line,
the start and end times (ISO 8601, UTC), the computer and process that ran it, and the files the
run left in its folder.
"""

from __future__ import annotations

import os
import socket
import subprocess
import sys
from collections.abc import Sequence
from dataclasses import dataclass, field
from datetime import UTC, datetime
from functools import cache
from importlib import metadata
from pathlib import Path
from typing import Any

__all__ = ["RunManifest", "git_commit", "now_iso", "package_version"]


def now_iso() -> str:
    """The current time, ISO 8601 in UTC to the second."""
    return datetime.now(UTC).isoformat(timespec="seconds")


def package_version() -> str:
    """The installed version of inhand ("unknown" when it is not installed)."""
    try:
        return metadata.version("inhand")
    except metadata.PackageNotFoundError:
        import inhand

        return str(getattr(inhand, "__version__", "unknown"))


def _git(args: Sequence[str], cwd: Path) -> str | None:
    try:
        done = subprocess.run(
            ["git", *args], cwd=cwd, capture_output=True, text=True, timeout=5, check=False
        )
    except (OSError, subprocess.SubprocessError):
        return None
    return done.stdout.strip() if done.returncode == 0 else None


@cache
def git_commit() -> str | None:
    """The commit of the source tree inhand is imported from, "+dirty" appended when it has
    uncommitted changes; None when git or the repository is absent."""
    here = Path(__file__).resolve().parent
    commit = _git(["rev-parse", "HEAD"], here)
    if not commit:
        return None
    status = _git(["status", "--porcelain", "--untracked-files=no"], here)
    return commit + ("+dirty" if status else "")


@dataclass
class RunManifest:
    """Where a run came from (the ``manifest`` object of ``results.json``).

    Attributes:
        command: the command line (argv) that started the run.
        started_at: start time, ISO 8601 UTC.
        ended_at: end time, ISO 8601 UTC (None while running).
        inhand_version: the package version.
        git_commit: the source commit, None when unknown.
        host: the computer's name.
        pid: the process id of the run.
        files: every entry the run left in its folder (None while running).
    """

    command: list[str]
    started_at: str = field(default_factory=now_iso)
    ended_at: str | None = None
    inhand_version: str = field(default_factory=package_version)
    git_commit: str | None = field(default_factory=git_commit)
    host: str = field(default_factory=socket.gethostname)
    pid: int = field(default_factory=os.getpid)
    files: list[str] | None = None

    @classmethod
    def start(cls, command: Sequence[str] | None = None) -> RunManifest:
        """A manifest for a run starting now (``command`` defaults to ``sys.argv``)."""
        return cls(command=[str(a) for a in (sys.argv if command is None else command)])

    def finish(self, out_dir: Path) -> None:
        """Stamp the end time and list what the run left in ``out_dir``."""
        self.ended_at = now_iso()
        self.files = sorted(p.name for p in out_dir.iterdir() if not p.name.startswith(".inhand-"))

    def to_dict(self) -> dict[str, Any]:
        """The JSON object."""
        return {
            "inhand_version": self.inhand_version,
            "git_commit": self.git_commit,
            "command": list(self.command),
            "started_at": self.started_at,
            "ended_at": self.ended_at,
            "host": self.host,
            "pid": self.pid,
            "files": None if self.files is None else list(self.files),
        }
