"""Which implicit runs beat explicit at equal error: one sentence per implicit run.

Each implicit run is set against its group's explicit run with the same settings (the row's
``explicit_run``, see ``collect.add_speed_vs_explicit``):

  speed-up     S = t_wall(explicit) / t_wall(implicit)
  error ratio  R = |e(implicit)| / |e(explicit)|,  e the group's main error measure against
               the analytic or reference solution (the first of ``ERROR_KEYS`` its rows hold)

A run *beats explicit at equal error* when it finished, S > 1 and R <= 1 + EQUAL_ERROR
(at most 10 % more error than the explicit run; a smaller error counts as equal).
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

# error against the analytic/reference solution, first key present per group
ERROR_KEYS = ("max_shell_error_at_0.9tc", "max_shell_error_to_0.75tc", "l1_density_error",
              "shock_radius_rel_error", "temperature_max_error", "rho_c_max_rel_change", "t_runaway_rel_error",
              "energy_rel_error")
EQUAL_ERROR = 0.10  # "equal error": R <= 1 + EQUAL_ERROR
SETTING_NAMES = {"courant_multiple": "K"}


def error_key(rows: list[dict[str, Any]]) -> str | None:
    """The main error measure of a group: the first of ERROR_KEYS its rows hold."""
    present = {k for r in rows for k, v in r.items() if v is not None}
    return next((k for k in ERROR_KEYS if k in present), None)


@dataclass(frozen=True, kw_only=True)
class Verdict:
    """One implicit run against its explicit reference."""

    run: str
    group: str
    settings: str                 # e.g. "K = 30, theta = 0.5"
    particles: int | None
    status: str
    reason: str
    speed_up: float | None        # S
    wall_time: float | None
    explicit_wall_time: float | None
    error_key: str | None
    error_ratio: float | None     # R
    explicit_status: str

    @property
    def compared(self) -> bool:
        return self.status == "finished" and self.explicit_status == "finished" and self.speed_up is not None

    @property
    def equal_error(self) -> bool:
        return self.error_ratio is not None and self.error_ratio <= 1.0 + EQUAL_ERROR

    @property
    def beats(self) -> bool:
        return self.compared and self.speed_up > 1.0 and self.equal_error

    @property
    def outcome(self) -> str:
        if self.status != "finished":
            return f"{self.status} ({self.reason}) -> does not beat explicit"
        if not self.compared:
            return f"the explicit run is {self.explicit_status} -> no comparison"
        if self.error_ratio is None:
            return "no error measure -> no comparison at equal error"
        if self.beats:
            return "beats explicit at equal error"
        if self.speed_up > 1.0:
            return "faster, but at more than equal error -> does not beat explicit"
        return ("slower at equal error" if self.equal_error else "slower and less accurate") + \
            " -> does not beat explicit"

    def sentence(self) -> str:
        who = f"{self.group}" + (f" ({self.particles} particles)" if self.particles else "") + \
              f", implicit {self.settings}"
        if not self.compared or self.error_ratio is None:
            return f"{who}: {self.outcome}."
        pace = f"{self.speed_up:.2f}x " + ("faster than" if self.speed_up > 1.0 else "the speed of")
        return (f"{who}: {pace} explicit ({self.wall_time:.3g} s against {self.explicit_wall_time:.3g} s), "
                f"{self.error_key} {self.error_ratio:.2f}x explicit's -> {self.outcome}.")

    def short(self) -> str:
        """For a plot: e.g. 'K = 30, theta = 0.5: 1.45x, err 0.74x'."""
        if not self.compared or self.error_ratio is None:
            return f"{self.settings}: {self.status}"
        return f"{self.settings}: {self.speed_up:.2f}x, err {self.error_ratio:.2f}x"


def run_settings(path: str) -> str:
    """The swept settings after the integrator in a run path, e.g.
    '.../integrator~implicit/courant_multiple~30/theta~0.5' -> 'K = 30, theta = 0.5'."""
    parts = path.split("/")
    lead = next((i for i, p in enumerate(parts) if p.startswith("integrator~")), len(parts) - 1)
    pairs = [p.split("~", 1) for p in parts[lead + 1:] if "~" in p]
    return ", ".join(f"{SETTING_NAMES.get(k, k)} = {v}" for k, v in pairs) or "defaults"


def verdicts(rows: list[dict[str, Any]]) -> list[Verdict]:
    """A Verdict for every implicit row with an explicit reference, in row order."""
    by_run = {r["run"]: r for r in rows}
    keys = {g: error_key([r for r in rows if r["group"] == g]) for g in {r["group"] for r in rows}}
    out = []
    for row in rows:
        ref = by_run.get(row.get("explicit_run"))
        if row.get("integrator") != "implicit" or ref is None:
            continue
        key = keys[row["group"]]
        out.append(Verdict(run=row["run"], group=row["group"], settings=run_settings(row["run"]),
                           particles=row.get("n_particles"), status=row.get("status") or "",
                           reason=row.get("status_reason") or "", speed_up=row.get("speed_vs_explicit"),
                           wall_time=row.get("wall_time"), explicit_wall_time=row.get("explicit_wall_time"),
                           error_key=key, error_ratio=_ratio(row.get(key), ref.get(key)) if key else None,
                           explicit_status=ref.get("status") or ""))
    return out


def _ratio(err: float | None, ref: float | None) -> float | None:
    if err is None or ref is None:
        return None
    if ref == 0.0:
        return 1.0 if err == 0.0 else float("inf")
    return abs(err) / abs(ref)


def verdict_text(rows: list[dict[str, Any]], campaign: str) -> str:
    """verdict.md: the definitions, one sentence per implicit run by group, the tally."""
    found = verdicts(rows)
    lines = [f"# Campaign '{campaign}': which implicit runs beat explicit at equal error", "",
             "Speed-up: the explicit run's wall time over the implicit run's (the same group and settings; "
             "one thread a run, the campaign's jobs sharing the cores; numba compiled beforehand by the "
             "campaign's warm-up job).  Error: the group's main error measure against the analytic or "
             "reference solution, as a ratio to the explicit run's.  **Equal error**: at most "
             f"{1 + EQUAL_ERROR:.2f}x the explicit run's error ({EQUAL_ERROR:.0%} more, or less).  A run "
             "**beats explicit at equal error** when it finished, is faster (speed-up > 1) and has equal error.",
             ""]
    for group in dict.fromkeys(v.group for v in found):
        gv = [v for v in found if v.group == group]
        lines += [f"## {group} (error measure: {gv[0].error_key})", ""] + [f"- {v.sentence()}" for v in gv] + [""]
    winners = [f"{v.group} {v.settings} ({v.speed_up:.2f}x)" for v in found if v.beats]
    lines.append(f"Beat explicit at equal error: {len(winners)} of {len(found)} implicit runs"
                 + (": " + "; ".join(winners) + "." if winners else "."))
    return "\n".join(lines) + "\n"


def write_verdict(rows: list[dict[str, Any]], path: Path, campaign: str) -> None:
    path = Path(path)
    tmp = path.with_name(f".{path.name}.tmp")
    tmp.write_text(verdict_text(rows, campaign))
    tmp.replace(path)
