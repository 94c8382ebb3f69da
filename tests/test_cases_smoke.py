"""Every registered case runs a few steps through the command line."""

from __future__ import annotations

import json

import pytest

import sphvortex as sv
from sphvortex.cli import main


@pytest.mark.parametrize(
    ("name", "method"), [(n, m) for n in sorted(sv.cases) for m in sv.cases[n].methods]
)
def test_case_smoke(name, method, tmp_path):
    """Every method of every case: the first with ``smoke_args``, others with their own."""
    case = sv.cases[name]
    assert case.description and case.runtime and case.time_unit
    out = tmp_path / name
    args = case.smoke_args
    if method != case.methods[0]:
        args = ("--method", method, *case.smoke_args_by_method.get(method, case.smoke_args))
    argv = ["run", name, "-q", "-d", str(out), "--max-steps", "3", *args]
    assert main(argv) == 0
    info = json.loads((out / "run.json").read_text())
    assert info["completed"] is True and info["steps"] == 3
    d = sv.RunDir(out).diagnostics()
    assert list(d["step"]) == [0, 1, 2, 3]
    assert (out / "summary.json").is_file()
    # the diagnostics plot always, and every plot the case lists
    assert (out / "plots" / "diagnostics.png").is_file()
    for p in case().plot(sv.RunDir(out)):
        assert p.is_file() and p.stat().st_size > 1000, p
