"""Campaign figures from ``summary.csv`` (and the runs' time series):

``front``      wall time against error, one curve per scene and theta (implicit, K along
               the curve), explicit runs as stars with dotted lines at their wall time and
               1.1x their error (below and left of both: faster at equal error); each
               implicit point labelled with its speed-up and error against explicit, rings
               on those that beat explicit at equal error (isfaa.campaign.verdict), the
               count in the title
``stability``  run status over K x theta (Mdot x K when the group sweeps ``mdot``), the
               achieved mean dt/dt_Courant written in each cell
``energy``     relative total-energy drift against time, every run of every group
``histories``  each group's headline series (the first of HISTORY_KEYS its runs record:
               central temperature, hottest particle, central density) against time, every
               run; and, where runs record a runaway, t_runaway against the swept starting
               temperature beside the one-zone reference (t_runaway_onezone)
"""
from __future__ import annotations

from collections import defaultdict
from pathlib import Path
from typing import Any

from ..run.runfile import read_run
from .verdict import EQUAL_ERROR, error_key, verdicts

HISTORY_KEYS = ("T_c", "T_max", "rho_c")  # the headline series, in order of preference
RUNAWAY_TEMPERATURES = ("core_temperature", "temperature")  # x of the runaway panel

STATUS_COLOURS = {"finished": "tab:green", "unconverged": "tab:orange", "unstable": "tab:red",
                  "failed": "tab:purple", "running": "tab:gray"}


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _by(rows, key):
    out = defaultdict(list)
    for r in rows:
        out[r[key]].append(r)
    return dict(out)


def _panels(plt, n):
    fig, axes = plt.subplots(1, max(n, 1), figsize=(5.2 * max(n, 1), 4.2), squeeze=False)
    return fig, axes[0]


def plot_front(rows: list[dict[str, Any]], out: Path) -> None:
    plt = _pyplot()
    groups = _by(rows, "group")
    judged = {v.run: v for v in verdicts(rows)}
    fig, axes = _panels(plt, len(groups))
    for ax, (group, grows) in zip(axes, groups.items()):
        key = error_key(grows)
        ok = [r for r in grows if r["status"] == "finished" and key and r.get(key) is not None]
        implicit = [dict(r, curve=(r.get("theta"), r.get("solver") or "")) for r in ok if r["integrator"] == "implicit"]
        for (theta, solver), trows in sorted(_by(implicit, "curve").items(), key=lambda kv: str(kv[0])):
            trows.sort(key=lambda r: r.get("courant_multiple") or 1)
            x = [r["wall_time"] for r in trows]
            y = [abs(r[key]) for r in trows]
            ax.plot(x, y, "o-", label=f"implicit theta={theta}" + (f", {solver}" if solver else ""))
            for r, xi, yi in zip(trows, x, y):
                ax.annotate(_point_label(r, judged.get(r["run"])), (xi, yi), fontsize=7,
                            xytext=(3, 3), textcoords="offset points")
        wins = [r for r in ok if r["run"] in judged and judged[r["run"]].beats]
        if wins:
            ax.plot([r["wall_time"] for r in wins], [abs(r[key]) for r in wins], "o", ms=13, mfc="none",
                    mec="tab:green", mew=2, label="beats explicit at equal error")
        exp = [r for r in ok if r["integrator"] == "explicit"]
        if exp:
            ax.plot([r["wall_time"] for r in exp], [abs(r[key]) for r in exp], "k*", ms=12, label="explicit")
        for i, r in enumerate(exp):  # below and left of both lines: faster at equal error
            ax.axhline((1 + EQUAL_ERROR) * abs(r[key]), color="k", ls=":", lw=0.8,
                       label=None if i else f"explicit wall time, {1 + EQUAL_ERROR:.2g}x its error")
            ax.axvline(r["wall_time"], color="k", ls=":", lw=0.8)
        ax.set(xscale="log", yscale="log", xlabel="wall time [s]", ylabel=f"|{key}|" if key else "error",
               title=f"{group} ({len(ok)}/{len(grows)} finished)\n{_tally(group, judged.values())}")
        ax.title.set_fontsize(10)
        ax.xaxis.set_minor_formatter(plt.NullFormatter())  # log minor labels overlap on a short range
        ax.margins(0.2)
        ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)


def _point_label(row: dict[str, Any], verdict) -> str:
    """'K=30' and, against explicit, '1.45x, err 0.74x'."""
    k = f"K={row.get('courant_multiple') or 1:g}"
    if verdict is None or verdict.speed_up is None or verdict.error_ratio is None:
        return k
    return f"{k}: {verdict.speed_up:.2g}x, err {verdict.error_ratio:.2g}x"


def _tally(group: str, judged) -> str:
    """The short verdict of a group's panel, e.g. '2/3 implicit beat explicit at equal error'."""
    gv = [v for v in judged if v.group == group]
    if not gv:
        return "no implicit run against explicit"
    return f"{sum(v.beats for v in gv)}/{len(gv)} implicit beat explicit at equal error"


def plot_stability(rows: list[dict[str, Any]], out: Path) -> None:
    plt = _pyplot()
    groups = _by([r for r in rows if r["integrator"] == "implicit"], "group")
    fig, axes = _panels(plt, len(groups))
    for ax, (group, grows) in zip(axes, groups.items()):
        ykey = "mdot" if any(r.get("mdot") is not None for r in grows) else "theta"
        xs = sorted({r.get("courant_multiple") or 1 for r in grows})
        ys = sorted({r[ykey] for r in grows}, key=float)
        for r in grows:
            x, y = xs.index(r.get("courant_multiple") or 1), ys.index(r[ykey])
            ax.scatter(x, y, s=900, marker="s", color=STATUS_COLOURS.get(r["status"], "k"))
            if r.get("mean_dt_over_dt_courant") is not None:  # achieved K
                ax.annotate(f"{r['mean_dt_over_dt_courant']:.2g}", (x, y), ha="center", va="center", fontsize=7)
        ax.set_xticks(range(len(xs)), [f"{x:g}" for x in xs])
        ax.set_yticks(range(len(ys)), [f"{y:g}" for y in ys])
        ax.set(xlabel="K = dt / dt_Courant", ylabel="Mdot [Msun/yr]" if ykey == "mdot" else "theta",
               title=group, xlim=(-0.5, len(xs) - 0.5), ylim=(-0.5, len(ys) - 0.5))
    handles = [plt.Line2D([], [], marker="s", ls="", color=c, label=s) for s, c in STATUS_COLOURS.items()]
    fig.legend(handles=handles, loc="lower center", ncol=len(handles), fontsize=8)
    fig.tight_layout(rect=(0, 0.08, 1, 1))
    fig.savefig(out, dpi=110)
    plt.close(fig)


def plot_energy(rows: list[dict[str, Any]], results: Path, out: Path) -> None:
    plt = _pyplot()
    groups = _by(rows, "group")
    fig, axes = _panels(plt, len(groups))
    for ax, (group, grows) in zip(axes, groups.items()):
        for r in grows:
            s = read_run(Path(results) / r["run"]).arrays()
            e = s["e_tot"]
            ax.plot(s["t"], (e - e[0]) / abs(e[0]), lw=1, label=_run_label(r),
                    ls="-" if r["status"] == "finished" else ":")
        ax.set(xlabel="t", ylabel="(E - E0) / |E0|", title=group)
        ax.legend(fontsize=6, ncol=2)
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)


def _run_label(r: dict[str, Any]) -> str:
    return r["integrator"] + ("" if r["integrator"] == "explicit" else
                              f" K={r.get('courant_multiple') or 1:g} th={r['theta']}")


def _swept_label(r: dict[str, Any], skip: tuple[str, ...] = ()) -> str:
    """The run's swept parameters other than the integrator's and ``skip``, from its path
    ('scene~burn_box/group~hot/integrator~explicit/rho~2000000000' -> 'rho=2e+09')."""
    parts = [c.split("~", 1) for c in r["run"].split("/") if "~" in c]
    own = ("scene", "group", "integrator", "courant_multiple", "theta", *skip)
    return " ".join(f"{k}={_short(v)}" for k, v in parts if k not in own)


def _short(v: str) -> str:
    try:
        return f"{float(v):.3g}"
    except ValueError:
        return v


def plot_histories(rows: list[dict[str, Any]], results: Path, out: Path) -> None:
    plt = _pyplot()
    series = {r["run"]: read_run(Path(results) / r["run"]).arrays() for r in rows}
    groups = {}  # group -> (its headline key, its rows): only groups that record one
    for group, grows in _by(rows, "group").items():
        key = next((k for r in grows for k in HISTORY_KEYS if k in series[r["run"]]), None)
        if key is not None:
            groups[group] = (key, grows)
    runaway = [r for r in rows if r.get("t_runaway_onezone") is not None
               and any(r.get(k) is not None for k in RUNAWAY_TEMPERATURES)]
    fig, axes = _panels(plt, len(groups) + (1 if runaway else 0))
    for ax, (group, (key, grows)) in zip(axes, groups.items()):
        for r in grows:
            s = series[r["run"]]
            if key in s:
                ax.plot(s["t"], s[key], lw=1, label=f"{_run_label(r)} {_swept_label(r)}".strip(),
                        ls="-" if r["status"] == "finished" else ":")
        ax.set(xlabel="t", ylabel=key, title=group, yscale="log" if key.startswith("T") else "linear")
        ax.legend(fontsize=6, ncol=2)
    if not groups and not runaway:
        axes[0].text(0.5, 0.5, "no run records " + ", ".join(HISTORY_KEYS), ha="center", va="center")
        axes[0].set_axis_off()
    if runaway:
        _runaway_panel(axes[len(groups)], runaway)
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)


def _runaway_panel(ax, rows: list[dict[str, Any]]) -> None:
    """t_runaway against the starting temperature, one marker series per integrator and K,
    the one-zone reference (each run's own, at its starting density) as black crosses."""
    tkey = next(k for k in RUNAWAY_TEMPERATURES if any(r.get(k) is not None for r in rows))
    series = _by([dict(r, curve=f"{r['group']}: {_run_label(r)} {_swept_label(r, (tkey,))}".strip())
                  for r in rows], "curve")
    for label, srows in sorted(series.items()):
        pts = sorted((r[tkey], r["t_runaway"]) for r in srows if r.get("t_runaway") is not None)
        if pts:
            ax.plot(*zip(*pts), "o-", ms=5, lw=0.8, label=label)
    ref = sorted((r[tkey], r["t_runaway_onezone"]) for r in rows)
    ax.plot(*zip(*ref), "kx", ms=9, mew=1.5, label="one-zone (pynucastro)")
    ax.set(xlabel=f"{tkey} [K]", ylabel="t_runaway [s]", yscale="log", title="runaway time")
    ax.legend(fontsize=6)


def plot_all(rows: list[dict[str, Any]], results: Path, front: Path, stability: Path, energy: Path,
             histories: Path) -> None:
    plot_front(rows, front)
    plot_stability(rows, stability)
    plot_energy(rows, results, energy)
    plot_histories(rows, results, histories)
