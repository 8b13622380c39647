"""What a result was made with: the machine, the versions of what computed it, the git commit.

>>> s = stamp()
>>> sorted(s) == ["cores", "cpu", "git", "machine", "python", "versions"]
True
"""

from __future__ import annotations

import os
import platform
import subprocess
import sys
from importlib import metadata
from pathlib import Path
from typing import Any

#: The distributions whose versions a result records, when installed.
PACKAGES = ("ropesway_gym", "numpy", "scipy", "numba", "gymnasium", "stable-baselines3", "sb3-contrib", "torch")


def cpu_name() -> str:
    """The processor's model name (``/proc/cpuinfo``), or ``platform.processor()`` where there is none."""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def git_commit(cwd: Path | None = None) -> str:
    """The short commit of the checkout the package runs from (``-dirty`` if it has changes), or ``"unknown"``."""
    where = cwd or Path(__file__).resolve().parent
    try:
        rev = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True, cwd=where,
                             check=True, timeout=10).stdout.strip()  # fmt: skip
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], capture_output=True,
                               text=True, cwd=where, check=True, timeout=10).stdout.strip()  # fmt: skip
    except (OSError, subprocess.SubprocessError):
        return "unknown"
    return rev + ("-dirty" if dirty else "")


def stamp() -> dict[str, Any]:
    """The machine (architecture, processor, cores), Python, the versions of :data:`PACKAGES` installed, the commit."""
    versions = {}
    for name in PACKAGES:
        try:
            versions[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            continue
    return {
        "machine": platform.machine(),
        "cpu": cpu_name(),
        "cores": os.cpu_count(),
        "python": sys.version.split()[0],
        "versions": versions,
        "git": git_commit(),
    }


def describe(s: dict[str, Any], commit: bool = True) -> str:
    """One line for a report: ``x86_64 (AMD EPYC ...), 2 cores, Python 3.11.7, torch 2.13.0, commit abc1234``."""
    torch = s["versions"].get("torch")
    return (f"{s['machine']} ({s['cpu']}), {s['cores']} cores, Python {s['python']}"
            + (f", torch {torch}" if torch else "") + (f", commit {s['git']}" if commit else ""))  # fmt: skip


def machine() -> str:
    """:func:`describe` of this machine without the commit (:func:`git_commit`)."""
    return describe(stamp(), commit=False)
