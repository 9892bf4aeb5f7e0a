"""The ``isfaa bench`` command line (isfaa/bench/registry.py): every registered benchmark
has its own parser, ``--help`` works for each, options reach ``run`` parsed and checked,
and no name runs the default set.  Argparse only: nothing is benchmarked."""
import pkgutil
import subprocess
import sys
from pathlib import Path

import pytest

import isfaa.bench
from isfaa.bench import registry
from isfaa.bench.common import DEFAULT_OUT
from isfaa.cli.main import main

WRITERS = {"implicit_box", "newton_matrix", "residual_smoothness"}  # the benchmarks that write files


@pytest.mark.parametrize("name", list(registry.BENCHMARKS))
def test_every_benchmark_help_lists_its_options(name, capsys):
    with pytest.raises(SystemExit) as exit_:
        main(["bench", name, "--help"])
    assert exit_.value.code == 0
    text = capsys.readouterr().out
    assert text.startswith(f"usage: isfaa bench {name}") and "--threads" in text
    parser, module = registry.benchmark_parser(name)
    options = [a for a in parser._actions if a.option_strings and a.dest not in ("help", "threads")]
    assert options, f"{name} has no options of its own"
    for action in options:
        assert action.option_strings[-1] in text and action.help, f"{name} {action.option_strings}: no help"
    assert ("--out" in text) == (name in WRITERS)
    if name in WRITERS:
        assert parser.parse_args([]).out == DEFAULT_OUT


def test_bench_help_lists_every_benchmark_with_a_summary(capsys):
    with pytest.raises(SystemExit):
        main(["bench", "--help"])
    text = capsys.readouterr().out
    for name, summary in registry.BENCHMARKS.items():
        assert f"{name} " in text and summary in text
    for campaign in registry.CAMPAIGNS:  # the former sweeps, and the campaign files exist
        assert campaign in text
        assert (Path(__file__).parents[1] / "campaigns" / f"{campaign}.yaml").is_file()


def test_every_bench_module_with_a_run_is_registered():
    modules = {m.name for m in pkgutil.iter_modules(isfaa.bench.__path__)}
    assert set(registry.BENCHMARKS) <= modules
    for name in modules - set(registry.BENCHMARKS):
        source = (Path(isfaa.bench.__path__[0]) / f"{name}.py").read_text()
        assert "def add_arguments(" not in source, f"isfaa/bench/{name}.py is a benchmark missing from the registry"


def _record_runs(monkeypatch, names):
    """Replace each benchmark's ``run`` by a recorder of the options it gets."""
    calls = []
    for name in names:
        _, module = registry.benchmark_parser(name)
        monkeypatch.setattr(module, "run", lambda args, name=name: calls.append((name, args)))
    return calls


def test_no_name_runs_the_default_set_at_its_defaults(monkeypatch):
    calls = _record_runs(monkeypatch, registry.DEFAULT_SET)
    threads = []
    monkeypatch.setattr("isfaa.cli.main._set_threads", threads.append)
    assert main(["bench", "--threads", "1"]) == 0
    assert [name for name, _ in calls] == list(registry.DEFAULT_SET)
    sedov = dict(calls)["sedov"]
    assert (sedov.nx, sedov.t_end) == (104, 0.1)
    assert threads == [1] * len(registry.DEFAULT_SET)


def test_options_reach_the_benchmark_parsed(monkeypatch):
    calls = _record_runs(monkeypatch, ["tree", "newton_matrix"])
    threads = []
    monkeypatch.setattr("isfaa.cli.main._set_threads", threads.append)
    assert main(["bench", "--threads", "2", "tree", "--sizes", "1e3", "3000", "--opening-angle", "0.7",
                 "--threads", "1"]) == 0
    assert main(["bench", "newton_matrix", "--courant-multiples", "10", "300", "--far-field", "dense",
                 "--no-grad-h", "--preconditioners", "sgs", "--out", "elsewhere"]) == 0
    (_, tree), (_, nm) = calls
    assert tree.sizes == [1000, 3000] and tree.opening_angle == 0.7
    assert threads == [1, None]  # --threads after the name wins; none given: left alone
    assert nm.courant_multiples == [10.0, 300.0] and nm.far_field == "dense" and nm.grad_h is False
    assert nm.preconditioners == ["sgs"] and nm.out == Path("elsewhere")


@pytest.mark.parametrize("argv, message", [
    (["bench", "nosuch"], "unknown benchmark 'nosuch'; allowed: sedov"),
    (["bench", "sedov", "--nx", "0"], "argument --nx: '0': allowed: an integer >= 1"),
    (["bench", "freefall", "--n", "1.5"], "argument --n: '1.5': allowed: an integer >= 1"),
    (["bench", "morton", "--courant-multiple", "-1"], "'-1': allowed: a number > 0"),
    (["bench", "newton_matrix", "--far-field", "full"], "invalid choice: 'full'"),
    (["bench", "tree", "--sizes", "1000"], "the cost exponent needs at least 2"),
    (["bench", "newton_matrix", "--omega-ring2"], "--omega-ring2 needs --far-field dense"),
    (["bench", "newton_matrix", "--line-profile"], "--line-profile needs --far-field dense --omega-ring2"),
    (["bench", "newton_matrix", "--deflation", "16", "3"], "allowed RADIAL >= 4 (cubic splines) and DEGREE 1 or 2"),
    (["bench", "newton_matrix", "--deflation", "3", "1"], "allowed RADIAL >= 4"),
    (["bench", "implicit_box", "--sizes", "50000", "--solvers", "direct-pardiso"], "direct-pardiso N <= 3000"),
])
def test_bad_options_are_one_line_errors(argv, message, capsys):
    try:
        code = main(argv)
    except SystemExit as exit_:  # argparse's own errors
        code = exit_.code
    assert code == 2
    err = capsys.readouterr().err
    assert message in err and len([line for line in err.splitlines() if "error" in line]) == 1


def test_the_command_line_imports_no_benchmark_until_one_is_named():
    """Building ``isfaa``'s parser (every command does) must not import the benchmarks
    (newton_matrix compiles numba code at import)."""
    code = ("import sys; from isfaa.cli.main import _parser; _parser().parse_args(['bench']); "
            "print(sorted(m for m in sys.modules if m.startswith('isfaa.bench.')))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "['isfaa.bench.registry']"
