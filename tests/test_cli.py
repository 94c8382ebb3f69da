"""Command line and configuration layer: one-line errors, precedence, no tracebacks."""

from __future__ import annotations

import subprocess
import sys

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import sphvortex as sv
from sphvortex.cli import main
from sphvortex.config import Param, resolve, run_params


def _err_line(capsys):
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    return err[0]


@pytest.mark.parametrize(
    ("argv", "names"),
    [
        (["run", "no-such-case"], "CASE"),
        (["run", "test-oscillators", "--bogus", "1"], "unrecognized arguments: --bogus"),
        (["run", "test-oscillators", "--tf", "-1"], "tf"),
        (["run", "test-oscillators", "--tf", "abc"], "tf"),
        (["run", "test-oscillators", "--tf", "nan"], "tf"),
        (["run", "test-oscillators", "--n", "2.5"], "n"),
        (["run", "test-oscillators", "--n", "0"], "n"),
        (["run", "test-oscillators", "--integrator", "rk7"], "integrator"),
        (["run", "test-oscillators", "--threads", "0"], "threads"),
        (["run", "test-oscillators", "--pfreq", "2", "--output-dt", "0.1"], "pfreq"),
        (["run", "test-oscillators", "--config", "/nonexistent.toml"], "config"),
        (["run", "test-oscillators", "-v", "loud"], "verbose"),
        (["run", "test-oscillators", "--restart", "/nonexistent"], "restart"),
        (["post", "/nonexistent"], "DIR"),
        (["frobnicate"], "invalid choice"),
    ],
)
def test_bad_input_is_one_line_exit_2(argv, names, capsys, tmp_path):
    assert main([*argv, "-d", str(tmp_path / "o")] if argv[0] == "run" else argv) == 2
    line = _err_line(capsys)
    assert line.startswith("sphvortex: error:")
    assert names in line


def test_allowed_range_is_named(capsys):
    assert main(["run", "test-oscillators", "--cfl", "20"]) == 2
    line = _err_line(capsys)
    assert "cfl" in line and "0.0 < x <= 10.0" in line


def test_bad_toml(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text("tf = = 3\n")
    assert main(["run", "test-oscillators", "--config", str(bad)]) == 2
    assert "not valid TOML" in _err_line(capsys)
    wrong = tmp_path / "wrong.toml"
    wrong.write_text('tf = "soon"\n')
    assert main(["run", "test-oscillators", "--config", str(wrong)]) == 2
    assert "tf: got 'soon'" in _err_line(capsys)
    unknown = tmp_path / "unknown.toml"
    unknown.write_text("viscosity = 3\n")
    assert main(["run", "test-oscillators", "--config", str(unknown)]) == 2
    assert "viscosity" in _err_line(capsys)


def test_precedence(tmp_path):
    case = sv.cases["test-oscillators"]()
    assert resolve(case)["tf"] == 2.0  # the case default
    assert resolve(case, {"tf": 3.0})["tf"] == 3.0  # TOML over default
    assert resolve(case, {"tf": 3.0}, {"tf": "4"})["tf"] == 4.0  # flag over TOML
    cfg = tmp_path / "c.toml"
    cfg.write_text("[run]\ntf = 0.3\n[case]\nn = 3\n")
    out = tmp_path / "o"
    assert (
        main(["run", "test-oscillators", "-q", "-d", str(out), "--config", str(cfg), "--tf", "0.2"])
        == 0
    )
    resolved = sv.RunDir(out).config
    assert resolved["tf"] == 0.2 and resolved["n"] == 3 and resolved["case"] == "test-oscillators"


def test_list_shows_every_case(capsys):
    assert main(["list"]) == 0
    out = capsys.readouterr().out
    for name, cls in sv.cases.items():
        line = next(ln for ln in out.splitlines() if ln.startswith(name + " "))
        assert cls.runtime in line and cls.description in line


def test_case_help_states_time_unit(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["run", "test-oscillators", "--help"])
    assert exc.value.code == 0
    out = capsys.readouterr().out
    assert "1/omega" in out and "--tf" in out and "--n" in out


def test_console_script_exit_code(tmp_path):
    r = subprocess.run(
        [sys.executable, "-m", "sphvortex.cli", "run", "no-such-case"],
        capture_output=True,
        text=True,
    )
    assert r.returncode == 2
    assert r.stderr.count("\n") == 1 and "unknown case 'no-such-case'" in r.stderr


_values = st.one_of(
    st.text(max_size=8),
    st.integers(-(10**20), 10**20),
    st.floats(allow_nan=True),
    st.booleans(),
    st.none(),
    st.lists(st.integers(), max_size=3),
)


@settings(max_examples=300, deadline=None)
@given(
    key=st.sampled_from(
        [p.name for p in run_params(sv.cases["test-oscillators"]())]
        + ["n", "blowup_step", "bogus", ""]
    ),
    value=_values,
)
def test_resolve_never_tracebacks(key, value):
    case = sv.cases["test-oscillators"]()
    try:
        cfg = resolve(case, {key: value})
    except sv.ConfigError as exc:
        assert exc.parameter
        assert "\n" not in str(exc)
    else:
        assert set(cfg) >= {"tf", "seed", "n"}


@settings(
    max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(
    flag=st.sampled_from(
        [
            "--tf",
            "--dt",
            "--cfl",
            "--n",
            "--seed",
            "--threads",
            "--pfreq",
            "--max-steps",
            "--output-dt",
            "--keep-checkpoints",
            "--method",
        ]
    ),
    value=st.text(alphabet="0123456789.-e+xinfa ", min_size=1, max_size=6),
)
def test_cli_never_tracebacks(flag, value, tmp_path, capsys):
    out = tmp_path / "h"
    rc = main(
        [
            "run",
            "test-oscillators",
            "-q",
            "--overwrite",
            "-d",
            str(out),
            "--max-steps",
            "2",
            flag,
            value,
        ]
        if flag != "--max-steps"
        else ["run", "test-oscillators", "-q", "--overwrite", "-d", str(out), flag, value]
    )
    err = capsys.readouterr().err
    assert rc in (0, 2)
    if rc == 2:
        assert err.count("\n") == 1 and err.startswith("sphvortex: error:")


@pytest.mark.parametrize("value", ["1,2,3", [1, 2, 3]])
def test_list_param(value):
    p = Param("ns", [1], "list", list, low=1, item=int)
    assert p.coerce(value) == [1, 2, 3]
    with pytest.raises(sv.ConfigError, match="ns"):
        p.coerce("1,0")


@pytest.mark.parametrize("name", sorted(sv.cases))
def test_every_case_rejects_an_unregistered_scheme(name, capsys, tmp_path):
    assert main(["run", name, "-q", "-d", str(tmp_path), "--scheme", "no-such-scheme"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("sphvortex: error: scheme: got 'no-such-scheme'")


def test_schemes_default_to_the_first_registered(tmp_path):
    for name in sorted(sv.cases):
        case = sv.cases[name]()
        cfg = resolve(case, {}, {})
        choices = case.scheme_choices(cfg["method"])
        assert cfg["scheme"] == (choices[0] if choices else None), name


def test_config_of_another_case_is_refused(tmp_path, capsys):
    other = tmp_path / "other.toml"
    other.write_text('case = "vlasov"\n[params]\nn = 10\n')
    assert (
        main(["run", "test-oscillators", "-q", "-d", str(tmp_path / "r"), "--config", str(other)])
        == 2
    )
    assert "config: the file configures case 'vlasov'" in capsys.readouterr().err


def test_unwritable_directory_is_a_one_line_error(tmp_path, capsys):
    blocker = tmp_path / "file"
    blocker.write_text("")
    assert main(["run", "test-oscillators", "-q", "-d", str(blocker / "sub")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("sphvortex: error: directory: cannot create")


def test_misspelled_case_and_option_get_a_suggestion(capsys):
    from sphvortex.cli import main

    assert main(["run", "cylindr"]) == 2
    assert "did you mean 'cylinder'?" in capsys.readouterr().err
    assert main(["run", "cylinder", "--resolutoin", "3"]) == 2
    assert "did you mean '--resolution'?" in capsys.readouterr().err


def test_help_states_each_default_once(capsys):
    from sphvortex.cli import main

    with pytest.raises(SystemExit):
        main(["run", "cylinder", "--help"])
    out = capsys.readouterr().out
    assert "default None" not in out


def test_a_given_schedule_replaces_the_case_default_of_the_other_kind():
    import sphvortex as sv
    from sphvortex.config import resolve

    case = sv.cases["cylinder"]()
    cfg = resolve(case, {}, {"pfreq": 10})
    assert cfg["pfreq"] == 10 and cfg["output_dt"] is None
    cfg = resolve(case, {}, {"checkpoint_every": 7})
    assert cfg["checkpoint_every"] == 7 and cfg["checkpoint_dt"] is None
    with pytest.raises(sv.ConfigError, match="not both"):
        resolve(case, {}, {"pfreq": 10, "output_dt": 1.0})


def test_without_a_terminal_the_log_says_compiling_and_reports_by_wall_time(
    tmp_path, monkeypatch, capsys
):
    import sphvortex.simulation as sim
    from sphvortex.cli import main

    monkeypatch.setattr(sim, "_cached", lambda dirs: False)
    out = tmp_path / "r"
    assert main(["run", "vlasov", "-d", str(out), "--no-progress", "--tf", "0.2",
                 "--log-every", "100000", "--log-wall", "1e-6"]) == 0  # fmt: skip
    err = capsys.readouterr().err
    assert "compiling the numba kernels" in err and "kernels compiled and cached in" in err
    # the first step at once, then every step (the wall schedule fires each time)
    steps = [ln for ln in err.splitlines() if ln.startswith("step ")]
    assert steps[0].startswith("step 1 ") and len(steps) > 3
