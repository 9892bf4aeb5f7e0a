"""run.h5: the record of one run.

Root attributes: scene, isfaa_version, integrator, kernel, eos, physics, dim,
n_particles, units, status (running | finished | unstable | unconverged | failed),
status_reason, status_step (the step that ended the run), status_time (its start time).
"unstable": the state became unphysical; "unconverged": the implicit solve failed down
to the smallest step; "failed": max_steps reached.  All three are results, not crashes.
A "finished" run's status_reason is empty at t_end, or "stopped at t = ...: ..." when a
scene's stop condition ended it earlier (e.g. an accreting star reaching its Chandrasekhar
mass), with a last snapshot there.
Groups: ``parameters`` (one attribute per resolved parameter, plus ``json``),
``timeseries`` (one dataset per column, one row per step, row 0 = initial state),
``snapshots`` (index, time, file), ``summary`` (wall time, steps, errors against the
analytic solution, time per section).  Rewritten atomically at every snapshot.
"""
from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import h5py
import numpy as np

from ..io.atomic import atomic_path

RUN_FILE = "run.h5"


@dataclass
class RunRecord:
    meta: dict[str, Any]
    parameters: dict[str, Any]
    series: dict[str, list] = field(default_factory=dict)
    snapshots: list[tuple[int, float, str]] = field(default_factory=list)
    summary: dict[str, Any] = field(default_factory=dict)

    def append(self, row: dict[str, float]) -> None:
        n = len(next(iter(self.series.values()))) if self.series else 0
        for key, value in row.items():
            if key not in self.series:
                self.series[key] = [np.nan] * n
            self.series[key].append(value)
        for key, col in self.series.items():
            if len(col) == n:
                col.append(np.nan)

    def arrays(self) -> dict[str, np.ndarray]:
        return {k: np.asarray(v, dtype=float) for k, v in self.series.items()}

    def truncate(self, t: float) -> None:
        """Drop time-series rows after time ``t`` (used on resume)."""
        keep = int(np.searchsorted(np.asarray(self.series["t"]), t * (1 + 1e-12), side="right"))
        for key in self.series:
            self.series[key] = self.series[key][:keep]


def _attr(value):
    return "none" if value is None else value


def write_run(directory: Path, rec: RunRecord) -> None:
    with atomic_path(directory / RUN_FILE) as tmp:
        with h5py.File(tmp, "w") as f:
            for k, v in rec.meta.items():
                f.attrs[k] = _attr(v)
            g = f.create_group("parameters")
            for k, v in rec.parameters.items():
                g.attrs[k] = _attr(v)
            g.attrs["json"] = json.dumps(rec.parameters)
            ts = f.create_group("timeseries")
            for k, v in rec.arrays().items():
                ts.create_dataset(k, data=v)
            sn = f.create_group("snapshots")
            sn.create_dataset("index", data=np.array([s[0] for s in rec.snapshots], dtype=np.int64))
            sn.create_dataset("time", data=np.array([s[1] for s in rec.snapshots], dtype=float))
            sn.create_dataset("file", data=np.array([s[2] for s in rec.snapshots], dtype="S"))
            sm = f.create_group("summary")
            for k, v in rec.summary.items():
                sm.attrs[k] = _attr(v)


def read_run(directory: Path) -> RunRecord:
    path = Path(directory) / RUN_FILE
    if not path.is_file():
        raise FileNotFoundError(f"'{directory}' holds no {RUN_FILE}")
    with h5py.File(path, "r") as f:
        meta = {k: _plain(v) for k, v in f.attrs.items()}
        params = json.loads(f["parameters"].attrs["json"])
        series = {k: f["timeseries"][k][()].tolist() for k in f["timeseries"]}
        sn = f["snapshots"]
        snaps = [(int(i), float(t), s.decode()) for i, t, s in zip(sn["index"][()], sn["time"][()], sn["file"][()])]
        summary = {k: _plain(v) for k, v in f["summary"].attrs.items()}
    return RunRecord(meta, params, series, snaps, summary)


def _plain(v):
    if isinstance(v, bytes):
        return v.decode()
    if isinstance(v, np.generic):
        return v.item()
    return v
