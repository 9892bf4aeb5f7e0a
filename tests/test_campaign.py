"""Campaigns: schemas generated from isfaa.params, rejection of bad campaign files before
any job (message naming the key), the Snakemake workflow (lint, dry run, a mini campaign
SIGKILLed after its first run and resumed), and summary.csv equal to the runs' run.h5."""
import copy
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import h5py
import jsonschema
import pytest
import yaml

from isfaa.campaign.collect import add_speed_vs_explicit, read_csv
from isfaa.campaign.plan import load_campaign, plan_campaign
from isfaa.campaign.schema import CampaignError, campaign_schema, check, parameter_schema
from isfaa.campaign.verdict import EQUAL_ERROR, verdict_text, verdicts
from isfaa.campaign.warm import warm_runs
from isfaa.cli.main import main
from isfaa.params import COMMON, ParameterError, resolve
from isfaa.run.runfile import read_run
from isfaa.scenes import available_scenes

ROOT = Path(__file__).resolve().parents[1]
SCENES = available_scenes()
GOOD = {"groups": [{"scene": "sedov", "fixed": {"nx": 8},
                    "integrators": [{"integrator": "explicit"},
                                    {"integrator": "implicit", "sweep": {"courant_multiple": [1, 5]}}]}]}


def snakemake(*args, cwd, timeout=240, **kw):
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    cmd = [sys.executable, "-m", "snakemake", "-s", str(ROOT / "Snakefile"), "-d", str(cwd), *args]
    return subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=timeout, **kw)


# -- schemas ----------------------------------------------------------------------
def test_parameter_schema_is_generated_from_params(capsys):
    schema = parameter_schema()
    jsonschema.Draft202012Validator.check_schema(schema)
    for name, scene in SCENES.items():
        props = schema["$defs"][name]["properties"]
        assert set(props) == set(COMMON) | set(scene.params)
        for key, p in {**COMMON, **scene.params}.items():
            assert props[key]["default"] == p.default
    assert main(["schema"]) == 0
    assert json.loads(capsys.readouterr().out) == json.loads(json.dumps(schema))
    assert main(["schema", "--campaign"]) == 0
    assert json.loads(capsys.readouterr().out)["title"] == "isfaa campaign"


@pytest.mark.parametrize("values", [{"nx": 24}, {"nx": "abc"}, {"nx": 2}, {"dim": 4}, {"theta": 1.5},
                                    {"integrator": "warp"}, {"bogus": 1}, {"t_end": -1.0}, {"balsara": True}])
def test_schema_agrees_with_cli_validation(values):
    """The JSON schema and isfaa run's own checks accept and reject the same values."""
    try:
        resolve(SCENES["sedov"].params, [values])
        cli_ok = True
    except ParameterError:
        cli_ok = False
    schema_ok = jsonschema.Draft202012Validator(parameter_schema()["$defs"]["sedov"]).is_valid(values)
    assert schema_ok == cli_ok


def _bad(path, value):
    """GOOD with ``value`` at ``path`` (keys and list indices into the first group; a
    leading "top" addresses the file's top level instead)."""
    data = copy.deepcopy(GOOD)
    node, keys = (data, path[1:]) if path[0] == "top" else (data["groups"][0], path)
    for key in keys[:-1]:
        node = node[key] if isinstance(key, int) else node.setdefault(key, {})
    node[keys[-1]] = value
    return data


@pytest.mark.parametrize("data, words", [
    (_bad(("top", "colour"), "red"), ["(top level)", "'colour'"]),
    (_bad(("top", "threads"), "2"), ["threads", "integer"]),
    (_bad(("scene",), "nosuch"), ["groups[0].scene", "'nosuch'"]),
    (_bad(("fixed", "nx"), "abc"), ["groups[0].fixed.nx", "integer"]),
    (_bad(("fixed", "bogus"), 1), ["groups[0].fixed", "'bogus'"]),
    (_bad(("sweep", "nx"), []), ["groups[0].sweep.nx", "non-empty"]),
    (_bad(("sweep", "gama"), [1.4]), ["groups[0].sweep", "'gama'"]),
    (_bad(("integrators", 1, "sweep", "theta"), [0.2]), ["groups[0].integrators[1].sweep.theta[0]", "0.5"]),
    (_bad(("integrators", 1, "integrator"), "rk4"), ["groups[0].integrators[1].integrator", "'rk4'"]),
    (_bad(("resources", "mem"), "1G"), ["groups[0].resources", "'mem'"]),
    (_bad(("integrators",), []), ["groups[0].integrators", "non-empty"]),
])
def test_bad_campaign_rejected_naming_the_key(data, words):
    with pytest.raises(CampaignError) as err:
        check(data, campaign_schema())
    for w in words:
        assert w in str(err.value)


def test_plan_rejects_what_isfaa_run_rejects_across_parameters():
    # block-Jacobi is only a preconditioner: with the direct solver the run would refuse
    # it, so the plan must too (before any job starts)
    data = copy.deepcopy(GOOD)
    data["groups"][0]["integrators"][1].setdefault("fixed", {})["preconditioner"] = "block-jacobi"
    with pytest.raises(CampaignError, match="'preconditioner'"):
        plan_campaign(data)


def test_plan_rejects_a_run_directory_inside_another():
    # a sibling that sweeps only K would own scene~sedov/integrator~implicit/courant_multiple~5,
    # the parent directory of the theta-swept run .../courant_multiple~5/theta~0.5
    data = copy.deepcopy(GOOD)
    data["groups"][0]["integrators"].append({"integrator": "implicit", "sweep": {"courant_multiple": [5]}})
    data["groups"][0]["integrators"][1]["sweep"] = {"courant_multiple": [5], "theta": [0.5]}
    with pytest.raises(CampaignError, match="would lie inside run"):
        plan_campaign(data)


def test_plan_runs_paths_and_resources():
    runs = plan_campaign(GOOD)
    assert list(runs) == ["scene~sedov/integrator~explicit",
                          "scene~sedov/integrator~implicit/courant_multiple~1",
                          "scene~sedov/integrator~implicit/courant_multiple~5"]
    run = runs["scene~sedov/integrator~implicit/courant_multiple~5"]
    assert run.particles == 64 and run.mem_mb > 0 and run.runtime > 0 and run.threads == 1
    assert run.set_args() == "--set nx=8 --set integrator=implicit --set courant_multiple=5"


def test_shipped_campaigns_validate():
    smoke = plan_campaign(load_campaign(ROOT / "campaigns/smoke.yaml"))
    assert len(smoke) >= 6 and {r.swept["integrator"] for r in smoke.values()} == {"explicit", "implicit"}
    default = plan_campaign(load_campaign(ROOT / "campaigns/default.yaml"))
    assert {r.scene for r in default.values()} == {"sedov", "freefall", "heat_pulse", "white_dwarf"}
    assert len(default) == 3 + 3 + 4 + 3
    # the warm-up runs one explicit and one implicit run per scene: the rest differ only in numbers
    for scene in ("sedov", "freefall", "heat_pulse", "white_dwarf"):
        assert [r.swept["integrator"] for r in warm_runs(default.values(), scene)] == ["explicit", "implicit"]


@pytest.mark.parametrize("name, scenes", [("speed_accuracy", {"white_dwarf"}), ("wd_accretion", {"wd_accretion"}),
                                         ("wd_speed", {"white_dwarf"}), ("heat_pulse", {"heat_pulse"})])
def test_white_dwarf_campaigns_validate(name, scenes):
    missing = scenes - set(SCENES)
    if missing:
        pytest.skip(f"scene(s) {', '.join(sorted(missing))} not registered in this tree")
    runs = plan_campaign(load_campaign(ROOT / f"campaigns/{name}.yaml"))
    assert runs


def test_speed_vs_explicit_pairs_each_run_with_its_groups_explicit_run():
    # a group sweeping mdot over both integrators, and a second group of the same scene with
    # another fixed n: each implicit run is set against the explicit run with its mdot and n
    # (and nothing against a group without an explicit run)
    from isfaa.campaign.plan import Run

    def run(path, group, integrator, **over):
        swept = {"integrator": integrator, **{k: v for k, v in over.items() if k == "mdot"}}
        return Run(path, group, "wd_accretion", swept, {**over, **swept}, 100, 1, 100, 10)

    runs = [run("e1", "a", "explicit", n=100, mdot=1.0), run("e2", "a", "explicit", n=100, mdot=2.0),
            run("i1", "a", "implicit", n=100, mdot=1.0, courant_multiple=10.0),
            run("i2", "a", "implicit", n=100, mdot=2.0, courant_multiple=10.0),
            run("j1", "b", "implicit", n=200, mdot=1.0, courant_multiple=10.0)]
    rows = [{"wall_time": w} for w in (100.0, 300.0, 20.0, 60.0, 5.0)]
    add_speed_vs_explicit(runs, rows)
    assert [r.get("speed_vs_explicit") for r in rows] == [1.0, 1.0, 5.0, 5.0, None]
    assert [r.get("explicit_wall_time") for r in rows] == [100.0, 300.0, 100.0, 300.0, None]


def _row(run, integrator, status="finished", **values):
    group = run.split("/")[0]
    return {"run": run, "group": group, "scene": group, "integrator": integrator, "status": status,
            "status_reason": "" if status == "finished" else "step 3: Newton did not converge",
            "n_particles": 100, **values}


def test_verdict_compares_each_implicit_run_with_its_explicit_run_at_equal_error():
    ref = "heat/integrator~explicit"
    imp = "heat/integrator~implicit/courant_multiple~{}/theta~0.5"
    rows = [_row(ref, "explicit", wall_time=10.0, temperature_max_error=-2e-3, energy_rel_error=1e-16),
            # 4x faster, error 5 % above explicit's (the signed error's size counts): beats
            _row(imp.format(30), "implicit", wall_time=2.5, temperature_max_error=2.1e-3),
            # 5x faster at 2x the error; then slower at less error; then faster but unconverged
            _row(imp.format(100), "implicit", wall_time=2.0, temperature_max_error=4e-3),
            _row(imp.format(3), "implicit", wall_time=20.0, temperature_max_error=1e-3),
            _row(imp.format(300), "implicit", "unconverged", wall_time=1.0, temperature_max_error=None),
            # another group: its own explicit run and error measure; equal error exactly at the bound
            _row("sedov/integrator~explicit", "explicit", wall_time=1.0, l1_density_error=0.1),
            _row("sedov/integrator~implicit/courant_multiple~5", "implicit", wall_time=0.5,
                 l1_density_error=0.1 * (1 + EQUAL_ERROR)),
            # no explicit run to compare with: no verdict
            _row("alone/integrator~implicit/courant_multiple~5", "implicit", wall_time=1.0)]
    for r in rows:
        if "/integrator~" in r["run"] and not r["run"].startswith("alone"):
            r["explicit_run"] = ref if r["group"] == "heat" else "sedov/integrator~explicit"
            r["explicit_wall_time"] = 10.0 if r["group"] == "heat" else 1.0
            r["speed_vs_explicit"] = r["explicit_wall_time"] / r["wall_time"]
    found = verdicts(rows)
    assert [v.run for v in found] == [r["run"] for r in rows[1:5]] + [rows[6]["run"]]
    assert [v.beats for v in found] == [True, False, False, False, True]
    assert found[0].error_key == "temperature_max_error" and found[0].error_ratio == pytest.approx(1.05)
    assert found[4].error_key == "l1_density_error"
    assert found[0].sentence() == ("heat (100 particles), implicit K = 30, theta = 0.5: 4.00x faster than explicit "
                                   "(2.5 s against 10 s), temperature_max_error 1.05x explicit's -> beats "
                                   "explicit at equal error.")
    assert "faster, but at more than equal error" in found[1].sentence()
    assert "slower at equal error" in found[2].sentence()
    assert "unconverged (step 3: Newton did not converge) -> does not beat explicit" in found[3].sentence()
    text = verdict_text(rows, "test")
    assert "at most 1.10x the explicit run's error" in text
    assert text.count("\n- ") == 5
    assert text.rstrip().endswith("Beat explicit at equal error: 2 of 5 implicit runs: heat K = 30, theta = 0.5 "
                                  "(4.00x); sedov K = 5 (2.00x).")


# -- the workflow -------------------------------------------------------------------
def test_lint_clean_and_dry_run_lists_jobs(tmp_path):
    lint = snakemake("--lint", "--config", "campaign=smoke", cwd=ROOT)
    assert lint.returncode == 0, lint.stdout + lint.stderr
    assert "Congratulations" in lint.stdout + lint.stderr
    dry = snakemake("-n", "--config", "campaign=smoke", "results=" + str(tmp_path / "results"), cwd=ROOT)
    assert dry.returncode == 0, dry.stderr
    runs = plan_campaign(load_campaign(ROOT / "campaigns/smoke.yaml"))
    for path in runs:
        assert f"{tmp_path}/results/smoke/{path}/run.h5" in dry.stdout
    assert not (tmp_path / "results").exists()


def test_workflow_rejects_bad_campaign_before_any_job(tmp_path):
    bad = _bad(("fixed", "nx"), "abc")
    (tmp_path / "bad.yaml").write_text(yaml.safe_dump(bad))
    res = snakemake("--cores", "1", "--config", f"campaign_file={tmp_path / 'bad.yaml'}", cwd=tmp_path)
    assert res.returncode != 0
    assert "groups[0].fixed.nx" in res.stderr + res.stdout
    assert not (tmp_path / "results").exists()


MINI = {"threads": 1, "groups": [{"scene": "sedov", "fixed": {"nx": 12, "t_end": 0.02, "snap_dt": 0.002},
                                  "integrators": [{"integrator": "explicit", "fixed": {"courant": 0.2}},
                                                  {"integrator": "implicit",
                                                   "sweep": {"courant_multiple": [1, 4]}}]}]}


def _statuses(results, runs):
    out = {}
    for path in runs:
        f = results / path / "run.h5"
        try:
            with h5py.File(f, "r") as h:
                out[path] = (h.attrs["status"], f.stat().st_mtime_ns)
        except (OSError, KeyError):
            pass
    return out


def test_kill_and_resume_mini_campaign(tmp_path):
    camp = tmp_path / "mini.yaml"
    camp.write_text(yaml.safe_dump(MINI))
    runs = plan_campaign(load_campaign(camp))
    results = tmp_path / "results" / "mini"
    # the profiles' settings: no working-directory lock (a SIGKILLed snakemake leaves a stale
    # one), rerun incomplete outputs; the rerun is then literally the same command
    args = ["--cores", "1", "--nolock", "--rerun-incomplete", "--config", f"campaign_file={camp}"]
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    cmd = [sys.executable, "-m", "snakemake", "-s", str(ROOT / "Snakefile"), "-d", str(tmp_path), *args]
    proc = subprocess.Popen(cmd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                            start_new_session=True)
    try:
        # a wall-clock guard, not a measurement: the first job compiles the numba kernels
        # (cold cache), which took > 150 s on one loaded core in CI
        deadline = time.monotonic() + 600
        while time.monotonic() < deadline and proc.poll() is None:
            seen = _statuses(results, runs)
            if any(s == "finished" for s, _ in seen.values()) and any(s == "running" for s, _ in seen.values()):
                break
            time.sleep(0.2)
        assert proc.poll() is None, "campaign ended before it could be killed"
        os.killpg(proc.pid, signal.SIGKILL)  # snakemake and its running job, as a lost node would
        proc.wait(10)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    before = _statuses(results, runs)
    finished = {p: m for p, (s, m) in before.items() if s == "finished"}
    interrupted = {p: m for p, (s, m) in before.items() if s == "running"}
    assert finished and interrupted and len(finished) < len(runs)
    assert not (results / "summary.csv").exists()

    res = snakemake(*args, cwd=tmp_path)
    assert res.returncode == 0, res.stderr[-3000:]
    after = _statuses(results, runs)
    assert all(s == "finished" for s, _ in after.values()) and set(after) == set(runs)
    for p, m in finished.items():
        assert after[p][1] == m, f"finished run {p} was redone"
    for p, m in interrupted.items():
        assert after[p][1] > m, f"interrupted run {p} was not redone"

    rows = read_csv(results / "summary.csv")
    assert [r["run"] for r in rows] == list(runs)
    for row in rows:
        rec = read_run(results / row["run"])
        assert row["status"] == rec.meta["status"] and row["status_step"] == rec.meta["status_step"]
        for key, value in rec.summary.items():
            assert row[key] == value, key  # bit for bit
        for key in runs[row["run"]].swept:
            assert row[key] == rec.parameters[key]
    for name in ("front", "stability", "energy", "histories"):
        assert (results / "plots" / f"{name}.png").stat().st_size > 1000
    # verdict.md from the same rows; here no implicit run has an explicit reference (the
    # explicit run alone sets courant), so it counts none
    assert (results / "verdict.md").read_text() == verdict_text(rows, "mini")
    assert not any(r.get("explicit_run") for r in rows if r["integrator"] == "implicit")
    assert "Beat explicit at equal error: 0 of 0 implicit runs." in verdict_text(rows, "mini")

    # a campaign run is the single `isfaa run` of the same parameters
    run = runs["scene~sedov/integrator~explicit"]
    single = tmp_path / "single"
    assert main(["run", run.scene, *run.set_args().split(), "--out", str(single), "--quiet"]) == 0
    one, camp_rec = read_run(single), read_run(results / run.path)
    assert one.parameters == camp_rec.parameters
    assert one.summary["steps"] == camp_rec.summary["steps"]
    assert one.series["t"] == camp_rec.series["t"]
