"""``sphvortex compare``: one report from a vortex-method and an SPH run of ``cylinder``."""

from __future__ import annotations

import pytest

import sphvortex as sv
from sphvortex.cli import main

_VM = ("--resolution", "32", "--re", "140", "--dt", "0.05", "--tf", "0.3", "--output-dt", "0.1")
_SPH = ("--method", "sph", "--resolution", "8", "--upstream", "2", "--downstream", "3",
        "--width", "4", "--tf", "0.2", "--output-dt", "0.1")  # fmt: skip


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    base = tmp_path_factory.mktemp("compare")
    out = {}
    for name, args in (("vm", _VM), ("sph", _SPH)):
        out[name] = base / name
        argv = ["run", "cylinder", "-q", "--threads", "1", "-d", str(out[name]), *args]
        assert main(argv) == 0
    return base, out


def test_compare_writes_the_figures_and_the_table(runs):
    base, out = runs
    dest = base / "report"
    assert main(["compare", str(out["vm"]), str(out["sph"]), "-o", str(dest)]) == 0
    for name in ("forces.png", "vorticity.png", "vm_wake.png", "streakline.png"):
        assert (dest / name).stat().st_size > 1000, name
    text = (dest / "report.md").read_text()
    rows = {line.split("|")[1].strip(): line for line in text.splitlines() if line.startswith("|")}
    # the table carries each run's own numbers
    for run in (out["vm"], out["sph"]):
        d = sv.RunDir(run).diagnostics()
        assert f" {int(d['n_particles'][-1])} " in rows["particles at the end"]
        assert f" {int(d['step'][-1])} " in rows["steps"]
    assert "32 panels" in rows["resolution"] and "D/dx = 8" in rows["resolution"]
    assert "0.1802" in rows["St"]  # Williamson's fit at Re = 140
    # report.html: the same table with each figure's kind, the figures embedded, nothing fetched
    page = (dest / "report.html").read_text()
    assert page.count('<img src="data:image/png;base64,') == 4
    assert "<h1>Cylinder at Re = 140: vortex method vs SPH</h1>" in page
    assert "32 panels" in page and "0.1802" in page and 'class="badge ' in page
    assert "http" not in page.replace("http-equiv", "") and "<script" not in page


def test_compare_rejects_other_cases_and_mixed_reynolds_numbers(runs, tmp_path, capsys):
    _, out = runs
    other = tmp_path / "lo"
    assert main(["run", "lamb-oseen", "-q", "-d", str(other), "--max-steps", "1"]) == 0
    assert main(["compare", str(out["vm"]), str(other), "-o", str(tmp_path / "r")]) != 0
    assert "runs" in capsys.readouterr().err
    re100 = tmp_path / "re100"
    argv = ["run", "cylinder", "-q", "-d", str(re100), *_VM[:2], "--re", "100", *_VM[4:]]
    assert main(argv) == 0
    assert main(["compare", str(out["vm"]), str(re100), "-o", str(tmp_path / "r2")]) != 0
    assert "different Re" in capsys.readouterr().err


def test_compare_needs_runs_or_re(capsys):
    assert main(["compare"]) != 0
    assert "DIR" in capsys.readouterr().err
    assert main(["compare", "somewhere", "--re", "140"]) != 0
    assert "either run directories or --re" in capsys.readouterr().err
    assert main(["compare", "--re", "-5"]) != 0
    assert "re" in capsys.readouterr().err


def test_study_reuses_completed_runs_and_continues_unfinished(tmp_path):
    import json

    import tomli_w

    from sphvortex.post.compare import STUDIES, study_runs

    for method, done in (("vm", True), ("sph", False)):
        d = tmp_path / method
        d.mkdir()
        (d / "run.json").write_text(json.dumps({"completed": done}))
        # the study's own configuration, as config.toml holds it
        cfg = {"case": "cylinder", "method": method, "re": 140.0, **STUDIES["quick"][method]}
        (d / "config.toml").write_text(tomli_w.dumps(cfg))
    runs = dict(study_runs(140.0, "quick", tmp_path))
    assert runs[tmp_path / "vm"] == []
    assert runs[tmp_path / "sph"][:3] == ["cylinder", "--restart", "latest"]
    fresh = dict(study_runs(1000.0, "paper", tmp_path / "new"))
    argv = fresh[tmp_path / "new" / "sph"]
    assert argv[:5] == ["cylinder", "--method", "sph", "--re", "1000"]
    assert "--paper" in argv and set(STUDIES) == {"quick", "paper"}
    # another Re, or another value of one of the study's options, is another run
    other = tmp_path / "other"
    for method in ("vm", "sph"):
        (other / method).mkdir(parents=True)
        (other / method / "run.json").write_text(json.dumps({"completed": True}))
        cfg = {"case": "cylinder", "method": method, "re": 140.0, **STUDIES["quick"][method]}
        cfg["tf"] = 2 * cfg["tf"] if method == "vm" else cfg["tf"]
        cfg["re"] = 140.0 if method == "vm" else 100.0
        (other / method / "config.toml").write_text(tomli_w.dumps(cfg))
    moved = dict(study_runs(140.0, "quick", other))
    assert set(moved) == {other / "vm-2", other / "sph-2"}
