"""Labels and table bookkeeping of the white-dwarf benchmark (isfaa/bench/white_dwarf.py):
rows of different settings never share a label, and a collection keeps the rows of runs
not on this machine exactly as they were."""
import csv

from isfaa.bench import white_dwarf as wd


def test_each_preconditioner_and_reuse_mode_gets_its_own_label(monkeypatch):
    monkeypatch.setenv("ISFAA_WD_PRECONDITIONER", "block-jacobi,block-sgs")
    monkeypatch.setenv("ISFAA_WD_REUSE", "steps,step")
    got = {suffix: (s["preconditioner"], s["jacobian_reuse"]) for suffix, s in wd._implicit_settings()}
    assert got == {"": ("block-jacobi", "steps"), "_reuse-step": ("block-jacobi", "step"),
                   "_block-sgs": ("block-sgs", "steps"), "_block-sgs_reuse-step": ("block-sgs", "step")}


def test_default_is_pardiso_with_steps_reuse(monkeypatch):
    monkeypatch.delenv("ISFAA_WD_PRECONDITIONER", raising=False)
    monkeypatch.delenv("ISFAA_WD_REUSE", raising=False)
    [(suffix, s)] = wd._implicit_settings()
    assert suffix == "" and s["jacobian_reuse"] == "steps" and "preconditioner" not in s


def test_earlier_table_rows_read_back_with_their_types(tmp_path):
    row = {c: "" for c in wd.COLUMNS} | {"label": "implicit_K50", "integrator": "implicit", "K": "50.0",
                                           "wall_time": "881.6", "holds_tolerances": "True", "jacobian_reuse": "steps"}
    path = tmp_path / "t.csv"
    with open(path, "w", newline="") as fh:
        w = csv.DictWriter(fh, wd.COLUMNS)
        w.writeheader()
        w.writerow(row)
    back = wd._table_rows(path)["implicit_K50"]
    assert back["K"] == 50.0 and back["wall_time"] == 881.6 and back["holds_tolerances"] is True
    assert back["jacobian_reuse"] == "steps" and back["reason"] == ""
    assert wd._table_rows(tmp_path / "missing.csv") == {}


def test_kept_rows_keep_their_own_explicit_reference():
    # a row kept from an earlier session was timed on another machine: its speed stays
    # relative to that session's explicit run; fresh rows use this call's explicit run
    kept = {"label": "implicit_K10", "integrator": "implicit", "wall_time": 744.0,
            "explicit_wall_time": 455.0, "speed_vs_explicit": 455.0 / 744.0}
    explicit = {"label": "explicit", "integrator": "explicit", "wall_time": 1357.0}
    fresh = {"label": "implicit_K50", "integrator": "implicit", "wall_time": 1834.0}
    rows = [explicit, kept, fresh]
    wd._speeds(rows, {"implicit_K10": kept})
    assert kept["speed_vs_explicit"] == 455.0 / 744.0 and kept["explicit_wall_time"] == 455.0
    assert fresh["speed_vs_explicit"] == 1357.0 / 1834.0 and fresh["explicit_wall_time"] == 1357.0
    assert explicit["speed_vs_explicit"] == 1.0


def test_table_is_written_whole_and_read_back(tmp_path):
    path = tmp_path / "wd.csv"
    wd._write_table(path, [{"label": "explicit", "integrator": "explicit", "wall_time": 1.5}])
    assert not path.with_suffix(".csv.tmp").exists()
    assert wd._table_rows(path)["explicit"]["wall_time"] == 1.5


def test_a_quieter_model_is_a_separate_set_of_runs(monkeypatch):
    # runs from another relaxed model (explicit reference included) must not overwrite or mix
    # with the default model's directories, table and plots
    monkeypatch.delenv("ISFAA_WD_RELAX_TOL", raising=False)
    assert "relax_tol" not in wd._settings()[0]
    assert wd._run_dir("explicit") == wd.RESULTS / "wd" / "explicit"
    monkeypatch.setenv("ISFAA_WD_RELAX_TOL", "5e-6")
    assert wd._settings()[0]["relax_tol"] == 5e-6
    assert wd._run_dir("explicit") == wd.RESULTS / "wd_relax-5e-06" / "explicit"
    assert wd._model_tag() == "_relax-5e-06"
