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
    # strict JSON: a NaN or Infinity token would be refused here
    summary = json.loads((out / "summary.json").read_text(), parse_constant=_no_constant)
    _check_kinds(summary)
    # the diagnostics plot always, and every plot the case lists
    assert list((out / "plots").glob("diagnostics_*.png"))
    for p in case().plot(sv.RunDir(out)):
        assert p.is_file() and p.stat().st_size > 1000, p


def _no_constant(token):
    raise ValueError(f"summary.json holds {token}: not strict JSON")


def _check_kinds(summary: dict) -> None:
    """Every figure is checked, self-check or unchecked, and says what it is."""
    counts = {"checked": 0, "self-check": 0, "unchecked": 0}
    for f in summary["figures"]:
        counts[f["kind"]] += 1
        if f["kind"] == "unchecked":
            assert f["reason"] and f["passed"] is None and f["within"] is None, f
            assert f["status"] == "UNCHECKED", f
        else:
            assert f["reference"] is not None and f["tolerance"] is not None, f
            assert f["tolerance"] >= 0.0, f
        if f["kind"] == "self-check":
            assert f["passed"] is None and f["status"] in ("SELF-OK", "SELF-OFF"), f
        if f["kind"] == "checked":
            assert f["status"] == ("PASS" if f["passed"] else "FAIL"), f
    for k, n in counts.items():
        assert summary["counts"][k] == n
    checked = [f for f in summary["figures"] if f["kind"] == "checked"]
    if not summary["reached_tf"] or not checked:
        assert summary["passed"] is None
    else:
        assert summary["passed"] is all(f["passed"] for f in checked)
