"""Expanded sweeps remembered between workflow invocations: what the DAG needs, not the points.

Every Snakemake invocation parses the workflow, and to build its DAG the workflow needs of each
sweep its chunk names, the point ids of each chunk (a rule parameter: a changed point set reruns
the chunk), its configuration hash and its field and kinematics options.  Expanding every point
of config.yaml for that (26,887 parameter sets resolved and hashed) is most of what a small
rebuild costs.  A :class:`SweepPlan` holds exactly those items; :class:`SweepPlans` keeps one
per sweep in ``<results>/sweeps/plans/<sweep>-<key>.json``.

The key is the hash of the whole configuration, of the code that expands and checks sweeps
(:data:`PLAN_TARGETS`, with everything it can call) and of :data:`PLAN_VERSION`: a change to any
of them expands the sweep afresh.  A plan is written only after its sweep passed the check the
caller gives (the workflow's resource check), so a plan that exists stands for a sweep that was
expanded and checked under the same key.  A plan file that cannot be read, or that names
another sweep or key, is ignored and rewritten.  Jobs do not read plans: a job that simulates
or aggregates points expands its sweep itself.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Mapping

from .identity import config_hash
from .io import write_json
from .provenance import code_hash
from .sweeps import Sweep, SweepIndex, sweep_names

__all__ = ["PLAN_TARGETS", "PLAN_VERSION", "SweepPlan", "SweepPlans", "plan_key"]

#: the code whose output a plan records (fingerprinted with everything it can call by name), and what
#: it imports inside a function, which a fingerprint does not follow: the C. elegans gait of a
#: viscosity, which places the points of the sweeps on Fang-Yen's fits (analysis.gaits imports it
#: where it is used, to keep xarray and pandas out of workflow parsing)
PLAN_TARGETS = (
    "undulate.pipeline.sweeps:expand_sweep",
    "undulate.pipeline.config:check_sweep_resources",
    "undulate.pipeline.sweep_plan:SweepPlan",
    "undulate.analysis.fang_yen:gait_at_viscosity",
)
#: bumped when the file's layout changes
PLAN_VERSION = 1


@dataclass(frozen=True)
class SweepPlan:
    """The items of an expanded :class:`~undulate.pipeline.sweeps.Sweep` the workflow reads."""

    name: str
    config_hash: str
    kinematics: dict[str, Any] | None
    fields: dict[str, Any]
    chunks: Mapping[str, tuple[str, ...]]

    @classmethod
    def of(cls, sweep: Sweep) -> "SweepPlan":
        return cls(
            name=sweep.name,
            config_hash=sweep.config_hash,
            kinematics=sweep.kinematics,
            fields=sweep.fields.to_dict(),
            chunks={chunk: tuple(ids) for chunk, ids in sweep.chunks().items()},
        )

    def chunk_ids(self, chunk: str) -> list[str]:
        """Point ids of one chunk (KeyError naming the sweep if there is no such chunk)."""
        try:
            return list(self.chunks[chunk])
        except KeyError:
            raise KeyError(f"sweep {self.name!r} has no chunk {chunk!r}; it has {len(self.chunks)} chunks") from None

    @property
    def chunk_names(self) -> list[str]:
        return list(self.chunks)

    @property
    def n_points(self) -> int:
        """Points of the sweep, over all its chunks."""
        return sum(len(ids) for ids in self.chunks.values())

    def to_json(self, key: str) -> dict[str, Any]:
        return {
            "version": PLAN_VERSION,
            "key": key,
            "name": self.name,
            "config_hash": self.config_hash,
            "kinematics": self.kinematics,
            "fields": self.fields,
            "chunks": {chunk: list(ids) for chunk, ids in self.chunks.items()},
        }

    @classmethod
    def from_json(cls, data: Mapping[str, Any]) -> "SweepPlan":
        return cls(
            name=str(data["name"]),
            config_hash=str(data["config_hash"]),
            kinematics=data["kinematics"],
            fields=dict(data["fields"]),
            chunks={str(chunk): tuple(str(i) for i in ids) for chunk, ids in data["chunks"].items()},
        )


def plan_key(config: Mapping[str, Any]) -> str:
    """Hash of the configuration, the expansion code and the plan layout."""
    return config_hash({"config": config, "code": code_hash(*PLAN_TARGETS), "version": PLAN_VERSION})


def _round_trips(plan: SweepPlan, key: str) -> bool:
    """Whether the plan reads back exactly as it is (a tuple in the options would come back a list,
    and a rule parameter that changes its type would rerun its jobs once)."""
    data = plan.to_json(key)
    return SweepPlan.from_json(json.loads(json.dumps(data))) == SweepPlan.from_json(data) == plan


class SweepPlans:
    """The sweeps of one config as plans: from memory, from ``directory``, or expanded and checked.

    ``check(sweep)`` runs on every sweep that is expanded here (it raises to refuse the sweep);
    nothing is written for a sweep it refuses.
    """

    def __init__(self, config: Mapping[str, Any], directory: str | Path, check: Callable[[Sweep], None]):
        self.config = config
        self.directory = Path(directory)
        self.check = check
        self._sweeps = SweepIndex(config)
        self._plans: dict[str, SweepPlan] = {}
        self._key: str | None = None

    @property
    def names(self) -> list[str]:
        return sweep_names(self.config)

    @property
    def key(self) -> str:
        if self._key is None:
            self._key = plan_key(self.config)
        return self._key

    def path(self, name: str) -> Path:
        return self.directory / f"{name}-{self.key}.json"

    def __getitem__(self, name: str) -> SweepPlan:
        plan = self._plans.get(name)
        if plan is None:
            plan = self._read(name)
        if plan is None:
            sweep = self._sweeps[name]
            self.check(sweep)
            plan = SweepPlan.of(sweep)
            self._write(plan)
        self._plans[name] = plan
        return plan

    def _read(self, name: str) -> SweepPlan | None:
        try:
            data = json.loads(self.path(name).read_text(encoding="utf-8"))
            plan = SweepPlan.from_json(data)
        except (OSError, ValueError, KeyError, TypeError, AttributeError):
            return None
        if data.get("version") != PLAN_VERSION or data.get("key") != self.key or plan.name != name:
            return None
        return plan

    def _write(self, plan: SweepPlan) -> None:
        if not _round_trips(plan, self.key):
            return  # correct without a file, only slower
        try:
            write_json(self.path(plan.name), plan.to_json(self.key), indent=None)
        except OSError:
            return  # a read-only results directory: plans are an optimisation
        for old in self.directory.glob(f"{plan.name}-*.json"):
            if old != self.path(plan.name) and old.name[len(plan.name) + 1 : -len(".json")].isalnum():
                old.unlink(missing_ok=True)  # a plan of an earlier config or code
