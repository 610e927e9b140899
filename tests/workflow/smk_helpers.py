"""Running the workflow from tests: each run in its own working directory (its own ``.snakemake``
with locks and metadata), the repository's Snakefile, tests/ on PYTHONPATH for the fake solver."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import yaml

REPO = Path(__file__).resolve().parents[2]
TESTS = REPO / "tests"


def snakemake_exe() -> str | None:
    exe = shutil.which("snakemake") or str(Path(sys.executable).with_name("snakemake"))
    return exe if Path(exe).exists() else None


SNAKEMAKE = snakemake_exe()


def smk_env(extra: dict | None = None, pythonpath: tuple = ()) -> dict:
    path = os.pathsep.join([*map(str, pythonpath), str(TESTS), os.environ.get("PYTHONPATH", "")])
    # the test doubles register their simulators when imported (a config only names them)
    return {**os.environ, "PYTHONPATH": path, "UNDULATE_PLUGINS": "fake_solver", **(extra or {})}


def smk_command(workdir: Path, *args: str) -> list[str]:
    """``snakemake -s <repo>/Snakefile -d <workdir> ARGS`` (targets before ``--config``).

    The Snakefile's ``configfile: config/config.yaml`` and the registry's ``data/`` inputs are
    paths relative to the working directory, so ``workdir`` gets links to both folders.
    """
    workdir = Path(workdir)
    workdir.mkdir(parents=True, exist_ok=True)
    for folder in ("config", "data"):
        if not (workdir / folder).exists():
            (workdir / folder).symlink_to(REPO / folder)
    return [SNAKEMAKE, "-s", str(REPO / "Snakefile"), "-d", str(workdir), *args]


def smk(
    workdir: Path,
    *args: str,
    env: dict | None = None,
    pythonpath: tuple = (),
    timeout: float = 300,
    cwd: Path | None = None,
):
    return subprocess.run(
        smk_command(workdir, *args),
        cwd=cwd or REPO,
        capture_output=True,
        text=True,
        env=smk_env(env, pythonpath),
        timeout=timeout,
    )


def write_cfg(folder: Path, data: dict, name: str = "extra.yaml") -> str:
    path = Path(folder) / name
    path.write_text(yaml.safe_dump(data))
    return str(path)


def sim_lines(log: Path) -> list[str]:
    """One line per point the fake solver simulated (``FAKE_SOLVER_LOG``)."""
    return log.read_text().splitlines() if log.exists() else []
