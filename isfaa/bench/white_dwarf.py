"""White-dwarf equilibrium benchmark (issue 4, items 1-2; the seed's Figure 2).

A relaxed white dwarf is evolved from rest for ``t_end`` (default 15 s, ~10 t_dyn at
1.2 Msun) with the explicit KDK integrator and the implicit theta-method at Courant
multiples K; each run must keep rho_c within 2 % of its start, E_kin <= 1e-3 |E_grav|
and the energy drift <= 1e-3 |E_grav|.  Results: ``bench/results/wd/<label>/`` (run
files and snapshots), ``bench/results/wd_equilibrium.csv`` and the plots
``wd_energies.png`` (energies against time) and ``wd_timestep.png`` (dt / dt_Courant).

  isfaa bench wd_equilibrium                  # N = 1e4, explicit + K = 1, 10, 100, 1000
  ISFAA_WD_N=2000 ISFAA_WD_K=1,10 ISFAA_WD_SOLVER=direct isfaa bench wd_equilibrium
  ISFAA_WD_K=10 ISFAA_WD_PRECONDITIONER=block-jacobi isfaa bench wd_equilibrium
  ISFAA_WD_K=10,100 ISFAA_WD_PRECONDITIONER=block-jacobi,block-sgs isfaa bench wd_equilibrium
  ISFAA_WD_COLLECT=1 ISFAA_WD_K=1,10 isfaa bench wd_equilibrium   # table + plots of runs already made
                                                                  # (rows of runs not here are kept from
                                                                  # the table, else left out)
Implicit runs use ``jacobian_reuse`` = ISFAA_WD_REUSE (comma list; default ``steps``: one
factorisation or block inverse kept across steps while it still contracts; ``step``: a
fresh one at each step's start) and ``krylov_forcing`` = ISFAA_WD_FORCING (default
``constant``).  With several preconditioners or reuse modes (comma lists) the first
one's runs are ``implicit_K<K>``, the others' ``implicit_K<K>_<preconditioner>`` and
``..._reuse-<mode>``.  Collecting checks each run's parameters against the settings asked.
ISFAA_WD_RELAX_TOL relaxes the star further than the default 1e-4 (a quieter model: at
N = 2000 and K = 1000 the implicit run held 93 dt_Courant instead of 47 for its first 7 s
with 5e-6, and up to 185 with 1e-6); such a set of runs is kept apart,
explicit reference included: ``bench/results/wd_relax-<tol>/``, ``wd_equilibrium_relax-<tol>.csv``
and the plots with the same suffix.
"""
from __future__ import annotations

import csv
import os
from pathlib import Path

import numpy as np

RESULTS = Path("bench/results")
TOLERANCES = {"rho_c_max_rel_change": 0.02, "e_kin_max_over_e_grav": 1e-3, "energy_drift_over_e_grav": 1e-3}
# the table's columns and the type each is read back as (a kept row keeps its types)
COLUMN_TYPES = {"label": str, "relax_tol": float, "integrator": str, "preconditioner": str, "jacobian_reuse": str,
                "K": float, "status": str, "reason": str, "steps": int, "wall_time": float,
                "explicit_wall_time": float, "speed_vs_explicit": float, "mean_newton_iterations": float,
                "mean_linear_iterations": float, "rejected_steps": int, "mean_dt_over_dt_courant": float,
                "max_dt_over_dt_courant": float, **{k: float for k in TOLERANCES}, "virial_ratio": float,
                "holds_tolerances": bool, "created": str}
COLUMNS = tuple(COLUMN_TYPES)


def _settings() -> tuple[dict, list[float]]:
    n = int(float(os.environ.get("ISFAA_WD_N", "10000")))
    ks = [float(k) for k in os.environ.get("ISFAA_WD_K", "1,10,100,1000").split(",") if k]
    base = {"n": n, "mass": 1.2, "t_end": float(os.environ.get("ISFAA_WD_T_END", "15")), "snap_dt": 1.5}
    if os.environ.get("ISFAA_WD_GRAVITY"):
        base["gravity"] = os.environ["ISFAA_WD_GRAVITY"]
    if os.environ.get("ISFAA_WD_RELAX_TOL"):
        base["relax_tol"] = float(os.environ["ISFAA_WD_RELAX_TOL"])
    return base, ks


def _model_tag() -> str:
    """Suffix of the run directory, table and plots of a non-default model ('' for the default)."""
    tol = os.environ.get("ISFAA_WD_RELAX_TOL")
    return f"_relax-{float(tol):g}" if tol else ""


def _run_dir(label: str) -> Path:
    return RESULTS / f"wd{_model_tag()}" / label


def _implicit_settings() -> list[tuple[str, dict]]:
    """(label suffix, settings) per preconditioner and ``jacobian_reuse``.  Newton-Krylov by
    default: GMRES sees the full (far-field) gravity, which steps beyond ~50 dt_Courant need
    (measured: the direct solver's near-field Jacobian cuts K = 1000 to ~50 with ~25 Newton
    iterations per step at N = 1000).  The first preconditioner and the first reuse mode
    give no suffix, the others ``_<preconditioner>`` and ``_reuse-<mode>``."""
    sets = {"solver": os.environ.get("ISFAA_WD_SOLVER", "newton-krylov"),
            "theta": float(os.environ.get("ISFAA_WD_THETA", "0.5"))}
    if os.environ.get("ISFAA_WD_FORCING"):  # constant (default) | eisenstat-walker
        sets["krylov_forcing"] = os.environ["ISFAA_WD_FORCING"]
    reuses = [r for r in os.environ.get("ISFAA_WD_REUSE", "steps").split(",") if r]
    kinds = [k for k in os.environ.get("ISFAA_WD_PRECONDITIONER", "").split(",") if k]
    if not kinds:  # pardiso, the run default
        return [("" if r == reuses[0] else f"_reuse-{r}", {**sets, "jacobian_reuse": r}) for r in reuses]
    return [(("" if kind == kinds[0] else f"_{kind}") + ("" if r == reuses[0] else f"_reuse-{r}"),
             {**sets, "jacobian_reuse": r, "preconditioner": kind, "krylov_maxiter": 200})
            for kind in kinds for r in reuses]


def _row(label: str, rec) -> dict:
    """The CSV row of a run record: its settings, status, summary and the tolerance verdict."""
    implicit = rec.parameters.get("integrator") == "implicit"
    row = {"label": label, "integrator": rec.parameters.get("integrator", "explicit"),
           "preconditioner": rec.parameters.get("preconditioner", "") if implicit else "",
           "jacobian_reuse": rec.parameters.get("jacobian_reuse", "") if implicit else "",
           "K": rec.parameters.get("courant_multiple", "") if implicit else "",
           "status": rec.meta["status"], "reason": rec.meta["status_reason"], "created": rec.meta.get("created", ""),
           "relax_tol": rec.parameters.get("relax_tol", ""),
           **rec.summary}
    if implicit:  # the K actually held (steps are cut where Newton fails) and the GMRES work
        series = rec.arrays()
        row["mean_linear_iterations"] = float(np.nansum(series["linear_iterations"][1:])) / max(row["steps"], 1)
        row["max_dt_over_dt_courant"] = float(np.nanmax(series["dt_over_dt_courant"][1:]))
    row["holds_tolerances"] = all(np.isfinite(row.get(k, np.nan)) and row.get(k, np.inf) <= tol
                                  for k, tol in TOLERANCES.items())
    return row


def _table_rows(path: Path) -> dict[str, dict]:
    """The rows of an earlier table by label (numbers as floats, empty cells kept empty):
    what a collection keeps for runs whose directories are not on this machine."""
    if not path.exists():
        return {}
    with open(path, newline="") as fh:
        rows = list(csv.DictReader(fh))
    return {r["label"]: {k: _cell(k, v) for k, v in r.items()} for r in rows}


def _cell(column: str, text: str):
    """A CSV cell back as the type the table was written from (``COLUMN_TYPES``; an empty
    cell stays empty)."""
    kind = COLUMN_TYPES.get(column, str)
    if kind is str or text == "":
        return text
    if kind is bool:
        return text == "True"
    return int(float(text)) if kind is int else float(text)


def _speeds(rows: list[dict], earlier: dict[str, dict]) -> None:
    """speed_vs_explicit = explicit wall / row wall, with ``explicit_wall_time`` the explicit
    run it refers to: this call's explicit run for rows made here; a kept row keeps the
    explicit run of its own session (machines differ: the 1e4 explicit run took 455 s on
    one machine and 1357 s on another), so no row is compared with another machine's."""
    fresh = [r for r in rows if r is not earlier.get(r["label"])]
    explicit = next((r for r in fresh if r["label"] == "explicit"), None)
    for row in fresh:
        row["explicit_wall_time"] = explicit["wall_time"] if explicit else ""
        row["speed_vs_explicit"] = explicit["wall_time"] / row["wall_time"] if explicit else ""


def _write_table(path: Path, rows: list[dict]) -> None:
    """Write the CSV atomically (a temporary file renamed over the old table)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(".csv.tmp")
    with open(tmp, "w", newline="") as fh:
        w = csv.DictWriter(fh, COLUMNS, extrasaction="ignore")
        w.writeheader()
        w.writerows(rows)
    os.replace(tmp, path)


def _run(label: str, sets: dict) -> dict:
    from ..run.runfile import read_run
    from ..run.runner import plan_run, run_simulation

    out = _run_dir(label)
    if os.environ.get("ISFAA_WD_COLLECT") == "1":  # tabulate a run made earlier (e.g. in parallel)
        rec = read_run(out)
        differ = {k: (rec.parameters.get(k), v) for k, v in sets.items() if rec.parameters.get(k) != v}
        if differ or rec.meta["status"] != "finished":
            raise RuntimeError(f"{out} is not a finished run of these settings: status {rec.meta['status']}, "
                               f"(run, asked) differ in {differ}")
        return _row(label, rec)
    job = plan_run("white_dwarf", [sets], out, force=True)
    return _row(label, run_simulation(job, force=True, quiet=True))


def bench_wd_equilibrium() -> None:
    """ISFAA_WD_COLLECT=1: no runs, tabulate and plot the finished runs already in
    bench/results/wd/<label>/ (e.g. each run made by its own ``isfaa run`` on its own core)."""
    base, ks = _settings()
    runs = [("explicit", dict(base))]
    runs += [(f"implicit_K{k:g}{suffix}", {**base, "integrator": "implicit", "courant_multiple": k, **sets})
             for suffix, sets in _implicit_settings() for k in ks]
    table = RESULTS / f"wd_equilibrium{_model_tag()}.csv"
    rows, earlier = [], _table_rows(table)
    for label, sets in runs:
        if os.environ.get("ISFAA_WD_COLLECT") == "1" and not (_run_dir(label) / "run.h5").exists():
            if label in earlier:
                rows.append(earlier[label])
                print(f"wd {label}: no run here, row kept from the table (run created {earlier[label]['created']})")
            else:
                print(f"wd {label}: not run, left out of the table", flush=True)
            continue
        row = _run(label, sets)
        rows.append(row)
        print(f"wd n={base['n']} {label}: {row['status']} wall {row['wall_time']:.1f} s, {row['steps']} steps, "
              f"rho_c change {row.get('rho_c_max_rel_change', np.nan):.2e}, E_kin/|E_grav| "
              f"{row.get('e_kin_max_over_e_grav', np.nan):.2e}, drift {row.get('energy_drift_over_e_grav', np.nan):.2e}"
              f" -> {'holds' if row['holds_tolerances'] else 'misses'} the tolerances", flush=True)
    _speeds(rows, earlier)
    _write_table(table, rows)
    good = [r for r in rows if r["integrator"] == "implicit" and r["holds_tolerances"]]
    if good:
        best = max(good, key=lambda r: float(r["K"]))
        print(f"largest K asked that holds the tolerances: {best['K']:g} (held: mean dt "
              f"{best['mean_dt_over_dt_courant']:.1f}, max {best['max_dt_over_dt_courant']:.1f} dt_Courant), wall "
              f"{best['wall_time']:.1f} s = x{best['speed_vs_explicit'] or float('nan'):.2f} the explicit speed "
              f"(explicit {best['explicit_wall_time'] or float('nan'):.1f} s)")
    else:
        print("no implicit K held the tolerances")
    plot_runs([r["label"] for r in rows if (_run_dir(r["label"]) / "run.h5").exists()])


def plot_runs(labels: list[str]) -> None:
    """Seed Figure 2: energies and dt / dt_Courant against time for the runs ``labels``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from ..run.runfile import read_run

    fig, axes = plt.subplots(2, 1, figsize=(7, 6), sharex=True)
    fig2, ax2 = plt.subplots(figsize=(7, 3.5))
    for label in labels:
        s = read_run(_run_dir(label)).arrays()
        e_grav0 = abs(s["e_pot"][0])
        axes[0].plot(s["t"], s["e_kin"] / e_grav0, label=label)
        axes[1].plot(s["t"], (s["e_tot"] - s["e_tot"][0]) / e_grav0, label=label)
        ax2.plot(s["t"][1:], s["dt_over_dt_courant"][1:], ".-", ms=3, label=label)
    axes[0].set_ylabel("E_kin / |E_grav(0)|")
    axes[0].set_yscale("log")
    axes[1].set_ylabel("(E_tot - E_tot(0)) / |E_grav(0)|")
    axes[1].set_xlabel("t [s]")
    axes[0].legend(fontsize=7)
    ax2.set_yscale("log")
    ax2.set_xlabel("t [s]")
    ax2.set_ylabel("dt / dt_Courant")
    ax2.legend(fontsize=7)
    tag = _model_tag()
    for f, name in ((fig, f"wd_energies{tag}.png"), (fig2, f"wd_timestep{tag}.png")):
        f.tight_layout()
        f.savefig(RESULTS / name, dpi=120)
        plt.close(f)


def bench_wd_accretion() -> None:
    """Issue 4 item 4: rho_c and T_c against Mdot at a large acceleration factor; the
    mass budget closes; nothing blows up.  ISFAA_WD_N (default 2000) particles."""
    from ..run.runner import plan_run, run_simulation

    n = int(float(os.environ.get("ISFAA_WD_N", "2000")))
    rows = []
    for mdot in (0.0, 1e-7, 3e-7, 1e-6):
        sets = {"n": n, "mass": 1.2, "mdot": mdot, "acceleration": 1e11, "t_end": 15.0, "snap_dt": 5.0}
        out = RESULTS / "wd_accretion" / f"mdot{mdot:g}"
        rec = run_simulation(plan_run("wd_accretion", [sets], out, force=True), force=True, quiet=True)
        s = rec.summary
        rows.append({"mdot": mdot, "status": rec.meta["status"], **s})
        print(f"wd_accretion n={n} mdot={mdot:g} Msun/yr x 1e11 ({s.get('accreted_mass_msun', np.nan):.3g} Msun in "
              f"{s.get('physical_time_yr', np.nan):.3g} yr): {rec.meta['status']}, rho_c x"
              f"{s.get('rho_c_final_over_initial', np.nan):.4f}, T_c x{s.get('T_c_final_over_initial', np.nan):.4f}, "
              f"mass budget {s.get('mass_budget_max_error', np.nan):.1e}, wall {s['wall_time']:.0f} s", flush=True)
    rho = [r.get("rho_c_final_over_initial", np.nan) for r in rows]
    tc = [r.get("T_c_final_over_initial", np.nan) for r in rows]
    print(f"rho_c monotonic in Mdot: {bool(np.all(np.diff(rho) > 0))}; T_c monotonic: {bool(np.all(np.diff(tc) > 0))}")
    RESULTS.mkdir(parents=True, exist_ok=True)
    cols = ("mdot", "status", "accreted_mass_msun", "physical_time_yr", "rho_c_final_over_initial",
            "T_c_final_over_initial", "mass_budget_max_error", "e_kin_max_over_e_grav", "wall_time")
    with open(RESULTS / "wd_accretion.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, cols, extrasaction="ignore")
        w.writeheader()
        w.writerows(rows)
