"""No run data is lost or mixed: refusals, restarts, abandoned timelines, run.json's state."""

from __future__ import annotations

import json

import h5py
import numpy as np
import pytest

import sphvortex as sv
from sphvortex.cli import main
from sphvortex.errors import ConfigError
from sphvortex.io.rundir import RunDir


def _run(d, *extra):
    return main(["run", "test-oscillators", "-d", str(d), "-q", *extra])


def _final(d):
    run = RunDir(d)
    attrs, groups = run.read(run.snapshots()[-1])
    return (d / "diagnostics.csv").read_text(), groups["particles"]["x"], attrs["t"]


def test_a_completed_run_is_never_replaced_without_overwrite(tmp_run, capsys):
    assert _run(tmp_run, "--output-dt", "0.5") == 0
    before = sorted(p.name for p in tmp_run.glob("snapshots/*.h5"))
    capsys.readouterr()
    assert _run(tmp_run) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "holds a completed run" in err and str(tmp_run) in err
    assert "5 snapshots" in err and "--overwrite" in err
    assert sorted(p.name for p in tmp_run.glob("snapshots/*.h5")) == before
    with pytest.raises(ConfigError, match="holds a completed run"):
        sv.run("test-oscillators", tmp_run, post=False)
    assert _run(tmp_run, "--overwrite") == 0


def test_restart_refuses_a_changed_physical_parameter(tmp_run, capsys):
    assert _run(tmp_run, "--max-steps", "5") == 0
    capsys.readouterr()
    assert _run(tmp_run, "--restart", "latest", "--n", "9") == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("sphvortex: error: n:") and "same physics" in err
    assert _run(tmp_run, "--restart", "latest", "--seed", "3") == 2
    with pytest.raises(ConfigError, match="integrator"):
        sv.run("test-oscillators", tmp_run, restart="latest", integrator="euler", post=False)
    # run control may change, and the change is recorded
    assert _run(tmp_run, "--restart", "latest", "--tf", "3.0") == 0
    info = json.loads((tmp_run / "run.json").read_text())
    assert info["restarts"][-1]["changed"] == {"tf": [2.0, 3.0]}
    assert info["state"] == "completed" and info["t"] == 3.0


def test_restart_of_another_case_is_refused_by_api_and_cli(tmp_run, tmp_path, capsys):
    assert _run(tmp_run, "--max-steps", "3") == 0
    with pytest.raises(ConfigError, match="not 'sph-euler-1d'"):
        sv.run("sph-euler-1d", tmp_run, restart="latest")
    assert main(["run", "sph-euler-1d", "--restart", str(tmp_run), "-q"]) == 2
    # the API takes the run directory from the checkpoint, as the command line does
    ckpt = sorted((tmp_run / "checkpoints").glob("ckpt_*.h5"))[-1]
    run = sv.run("test-oscillators", restart=ckpt, post=False)
    assert run.path == tmp_run and json.loads((tmp_run / "run.json").read_text())["completed"]


def test_restart_from_an_older_checkpoint_sets_the_later_timeline_aside(tmp_path):
    ref, run = tmp_path / "ref", tmp_path / "run"
    opts = ("--checkpoint-every", "5", "--keep-checkpoints", "100", "--output-dt", "0.5")
    assert _run(ref, *opts) == 0
    assert _run(run, *opts) == 0
    cks = sorted((run / "checkpoints").glob("ckpt_*.h5"))
    old = cks[2]  # step 10
    later = {p.name for p in cks[3:]}
    assert _run(run, "--restart", str(old)) == 0
    aside = run / "abandoned-000000010"
    assert {p.name for p in (aside / "checkpoints").glob("*.h5")} == later
    assert (aside / "diagnostics.csv").is_file() and list((aside / "snapshots").glob("*.h5"))
    rows = (aside / "diagnostics.csv").read_text().splitlines()
    assert int(rows[1].split(",")[0]) == 11
    # the new timeline is the uninterrupted run's, and is what 'latest' and post see
    a, b = _final(run), _final(ref)
    assert a[0] == b[0] and np.array_equal(a[1], b[1]) and a[2] == b[2]
    latest = sorted((run / "checkpoints").glob("ckpt_*.h5"), key=lambda p: int(p.stem[5:]))[-1]
    with h5py.File(latest) as h5:
        assert h5.attrs["step"] == int(json.loads((run / "run.json").read_text())["steps"])


def test_restart_from_the_latest_sets_nothing_aside(tmp_run):
    assert _run(tmp_run, "--max-steps", "7", "--checkpoint-every", "5") == 0
    assert _run(tmp_run, "--restart", "latest") == 0
    assert not list(tmp_run.glob("abandoned-*"))


def test_checkpoint_rotation_goes_by_step(tmp_run):
    # step 1e9 sorts after 999999999 by number only once the name has 10 digits
    from sphvortex.simulation import checkpoints_by_step

    d = tmp_run / "checkpoints"
    d.mkdir(parents=True)
    for s in (5, 999_999_999, 1_000_000_000, 40):
        (d / f"ckpt_{s:09d}.h5").touch()
    assert [int(p.stem[5:]) for p in checkpoints_by_step(d)] == [5, 40, 999_999_999, 1_000_000_000]


def test_an_unexpected_exception_marks_the_run_failed(tmp_run, monkeypatch):
    from conftest import Oscillators

    def broken(self, t, dt, step):
        if step == 3:
            raise RuntimeError("a bug")
        return Oscillators.__base__.step(self, t, dt, step)

    monkeypatch.setattr(Oscillators, "step", broken)
    with pytest.raises(RuntimeError):
        sv.run("test-oscillators", tmp_run, post=False)
    info = json.loads((tmp_run / "run.json").read_text())
    assert info["state"] == "failed" and "RuntimeError: a bug" in info["status"]


def test_parameters_are_checked_before_the_directory_exists(tmp_path, capsys):
    out = tmp_path / "c"
    assert main(["run", "cylinder", "--probes", "1,2,3", "-d", str(out)]) == 2
    assert "probes" in capsys.readouterr().err and not out.exists()
    assert main(["run", "taylor-green", "--re", "1e-300", "-d", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "re:" in err and "Warning" not in err and not out.exists()


def test_summary_is_strict_json_with_counts(tmp_run):
    assert _run(tmp_run) == 0
    text = (tmp_run / "summary.json").read_text()
    assert "NaN" not in text and "Infinity" not in text
    s = json.loads(text)
    assert s["counts"] == {
        "checked": 1,
        "self-check": 0,
        "unchecked": 0,
        "passed": 1,
        "failed": 0,
    }
    assert s["passed"] is True and s["verdict"].startswith("PASS")


def test_compare_reuses_only_the_same_study(tmp_path, capsys):
    from sphvortex.post.compare import study_runs

    d = tmp_path / "vm"
    d.mkdir()
    (d / "config.toml").write_text('case = "cylinder"\nmethod = "vm"\nre = 100.0\n')
    (d / "run.json").write_text('{"completed": true}')
    runs = dict(study_runs(140.0, "quick", tmp_path))
    new = tmp_path / "vm-2"
    assert new in runs and runs[new][:3] == ["cylinder", "--method", "vm"]
    assert "holds another run (re = 100.0" in capsys.readouterr().out


def test_a_vanishing_mach_number_is_refused_by_range(tmp_path, capsys):
    # Mach 1e-300 overflowed c0^2 while the model was built; the range now refuses it
    out = tmp_path / "m"
    assert main(["run", "taylor-green", "--mach", "1e-300", "--nx", "12", "-d", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "mach" in err and "0.005 <= x <= 0.5" in err
    assert not out.exists()
