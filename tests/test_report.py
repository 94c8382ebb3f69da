"""``sphvortex report RUN``: one self-contained report.html, and compare's page.

The unit tests read the HTML; the browser test loads the page in Debian's
headless Chromium (``/usr/bin/chromium``, driven by Playwright): it must
render, every image must decode, and nothing may be requested from anywhere
but the file itself. CI (``.ci/run``) installs the browser and sets
``SPHVORTEX_REQUIRE_BROWSER=1``: there a missing browser fails the test. On a
user's machine without ``/usr/bin/chromium`` it is skipped with the reason.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import tempfile
from html.parser import HTMLParser
from pathlib import Path

import pytest

from sphvortex.cases import Figure
from sphvortex.cli import main
from sphvortex.post.report import comparison_html, run_report_html, write_run_report

CHROMIUM = Path("/usr/bin/chromium")
#: flags that work on the project's machines (no sandbox as root, no GPU, no network chatter)
CHROMIUM_ARGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
]
NASTY = '<script>alert("x")</script> & "quotes"'


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    """A finished run of the test case (a fraction of a second), with its plot and summary."""
    run = tmp_path_factory.mktemp("report") / "run"
    assert main(["run", "test-oscillators", "-q", "-d", str(run), "--tf", "0.5"]) == 0
    assert _plots(run)
    return run


def _plots(run):
    return sorted((run / "plots").glob("*.png"))


@pytest.fixture
def mixed_run(run_dir, tmp_path):
    """A copy of the run whose summary.json holds one figure of every kind, and hostile text."""
    run = tmp_path / "mixed"
    shutil.copytree(run_dir, run)
    figures = [
        Figure("energy_drift", 1e-9, 0.0, 1e-6, source="energy invariant"),
        Figure("decay_rate", 1.3, 1.0, 0.05, relative=True, source="exact solution"),
        Figure.self_check("cd_impulse_gap", 0.01, 0.0, 0.05, source="impulse route"),
        Figure.self_check("cd_self_off", 0.2, 0.0, 0.05, source="another resolution"),
        Figure.unchecked("strouhal", 0.17, NASTY),
        Figure.unchecked("x<0>&y", float("nan"), "no snapshot"),
    ]
    summary = json.loads((run / "summary.json").read_text())
    summary.update(
        figures=[f.as_dict() for f in figures],
        passed=False,
        verdict="FAIL: 1 of 2 checked figures pass",
        counts={"checked": 2, "self-check": 2, "unchecked": 2, "passed": 1, "failed": 1},
    )
    (run / "summary.json").write_text(json.dumps(summary))
    return run, figures


class _Rows(HTMLParser):
    """The text of each cell of each row of the table of class ``figures``."""

    def __init__(self):
        super().__init__()
        self.rows: list[list[str]] = []
        self._in = self._cell = False

    def handle_starttag(self, tag, attrs):
        if tag == "table" and ("class", "figures") in attrs:
            self._in = True
        elif self._in and tag == "tr":
            self.rows.append([])
        elif self._in and tag in ("td", "th"):
            self.rows[-1].append("")
            self._cell = True

    def handle_endtag(self, tag):
        if tag == "table":
            self._in = False
        elif tag in ("td", "th"):
            self._cell = False

    def handle_data(self, data):
        if self._in and self._cell:
            self.rows[-1][-1] += data


def test_every_figure_appears_with_its_kind_and_verdict(mixed_run):
    run, figures = mixed_run
    text = run_report_html(run)
    parser = _Rows()
    parser.feed(text)
    header, *rows = parser.rows
    assert header[:4] == ["figure", "value", "kind", "verdict"]
    by_name = {r[0]: r for r in rows}
    assert len(rows) == len(figures)
    verdict = {"PASS": "PASS", "FAIL": "FAIL", "SELF-OK": "within", "SELF-OFF": "OUTSIDE"}
    for f in figures:
        row = by_name[f.name]  # the parser unescapes: the name as it was
        assert row[2] == f.kind
        assert row[3] == verdict.get(f.status, "not checked")
        if f.kind == "unchecked":
            assert f"unchecked: {f.reason}" in row[6]
        else:
            assert row[4].startswith(f"{f.reference:.6g} ± ")
    assert by_name["decay_rate"][4] == "1 ± 5 %"  # a relative tolerance in per cent
    # the verdict and the counts of each kind at the top, before the table
    top = text[: text.index('class="figures"')]
    assert "FAIL: 1 of 2 checked figures pass" in top and 'class="top v-fail"' in top
    for count in ("checked: 2 (1 passed, 1 failed)", "self-check: 2", "unchecked: 2"):
        assert count in top


def test_text_is_escaped(mixed_run):
    run, _ = mixed_run
    text = run_report_html(run)
    assert NASTY not in text and "<script" not in text
    assert "&lt;script&gt;alert(&quot;x&quot;)&lt;/script&gt; &amp; &quot;quotes&quot;" in text
    assert "x&lt;0&gt;&amp;y" in text


def test_the_page_is_self_contained(run_dir, tmp_path):
    out = write_run_report(run_dir, tmp_path / "r.html")
    text = out.read_text()
    assert "http" not in text.replace('http-equiv="Content-Security-Policy"', "")
    sources = re.findall(r"""\b(?:src|href)\s*=\s*["']?([^"'\s>]*)""", text)
    assert sources and all(s.startswith("data:") for s in sources)
    assert "<script" not in text and "@import" not in text and "url(" not in text
    assert text.count('<img src="data:image/png;base64,') == len(_plots(run_dir))
    # the case, the configuration, the versions and the commands that reproduce the run
    info = json.loads((run_dir / "run.json").read_text())
    assert "<h1>sphvortex report: test-oscillators</h1>" in text
    for key in ("tf", "integrator", "seed", "numpy", "numba", "python"):
        assert f"<td>{key}</td>" in text
    assert info["versions"]["numpy"] in text
    assert "sphvortex run test-oscillators -q -d" in text  # run.json's argv
    assert f"--config {run_dir.absolute() / 'config.toml'}" in text


def test_the_command_writes_refuses_to_overwrite_and_reports_bad_input(run_dir, tmp_path, capsys):
    run = tmp_path / "run"
    shutil.copytree(run_dir, run)
    assert main(["report", str(run)]) == 0
    out = run / "report.html"
    assert f"report: {out}" in capsys.readouterr().out
    first = out.read_text()
    # an existing report is refused in one line naming the file, and left as it was
    assert main(["report", str(run)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and str(out) in err and "--overwrite" in err
    assert out.read_text() == first
    assert main(["report", str(run), "--overwrite"]) == 0
    assert main(["report", str(run), "-o", str(tmp_path / "elsewhere.html")]) == 0
    assert (tmp_path / "elsewhere.html").read_text().startswith("<!DOCTYPE html>")
    capsys.readouterr()
    # a broken plot is left out with a line, not the whole report
    (run / "plots" / "broken.png").write_bytes(b"not a png")
    assert main(["report", str(run), "--overwrite"]) == 0
    assert "broken.png: not a PNG file, left out" in out.read_text()
    # no temporary file left beside the report
    assert not [p for p in run.iterdir() if p.name.startswith(".report.html.tmp")]
    # a missing directory, a directory without summary.json: one line, no traceback
    (tmp_path / "bare").mkdir()
    bad_runs = (
        (tmp_path / "nowhere", "no such run directory"),
        (tmp_path / "bare", "summary.json"),
    )
    for bad, word in bad_runs:
        assert main(["report", str(bad)]) == 2
        err = capsys.readouterr().err.strip()
        assert len(err.splitlines()) == 1 and err.startswith("sphvortex: error: RUN:")
        assert word in err and str(bad) in err
    assert main(["report", str(run), "-o", str(tmp_path)]) == 2
    assert "is a directory" in capsys.readouterr().err


def test_comparison_page_colours_the_figure_kinds_and_embeds_the_figures(run_dir):
    png = _plots(run_dir)[0]
    rows = [
        ("steps", ["10", "20"], "–", [None, None]),
        ("St", ["0.18 (PASS)", "0.3 (UNCHECKED)"], "0.1802", ["PASS", "UNCHECKED"]),
        ("mean Cd", ["1.5 (FAIL)", "–"], "1.33", ["FAIL", None]),
    ]
    text = comparison_html(
        "Cylinder <Re>", ["vortex method", "SPH"], rows, "a `code` note", [NASTY], [png]
    )
    assert "<h1>Cylinder &lt;Re&gt;</h1>" in text and "<code>code</code>" in text
    assert 'class="num s-pass"' in text and 'class="num s-fail"' in text
    assert 'class="badge unchecked">not checked<' in text and "(UNCHECKED)" not in text
    assert 'class="top v-fail"' in text and "FAIL: 1 of 2 checked figures pass" in text
    assert NASTY not in text and "http" not in text.replace("http-equiv", "")
    assert text.count('<img src="data:image/png;base64,') == 1


def _chromium_or_fail():
    if not CHROMIUM.exists():
        if os.environ.get("SPHVORTEX_REQUIRE_BROWSER") == "1":
            pytest.fail("/usr/bin/chromium is missing and SPHVORTEX_REQUIRE_BROWSER=1 (CI)")
        pytest.skip("no /usr/bin/chromium (Debian: apt-get install chromium) for the browser test")


def test_the_report_renders_in_headless_chromium(run_dir, tmp_path):
    _chromium_or_fail()
    from playwright.sync_api import sync_playwright

    report = write_run_report(run_dir, tmp_path / "report.html")
    comparison = tmp_path / "comparison.html"
    comparison.write_text(
        comparison_html(
            "Cylinder at Re = 140",
            ["vortex method"],
            [("St", ["0.18 (PASS)"], "0.1802", ["PASS"])],
            "references",
            [],
            _plots(run_dir)[:1],
        )
    )
    problems: list[str] = []
    with sync_playwright() as pw, tempfile.TemporaryDirectory() as profile:
        browser = pw.chromium.launch_persistent_context(
            profile,
            executable_path=str(CHROMIUM),
            args=CHROMIUM_ARGS,
            headless=True,
            viewport={"width": 1280, "height": 900},
            timeout=60_000,
        )
        try:
            page = browser.new_page()
            page.on(
                "console",
                lambda m: m.type == "error" and problems.append(f"console: {m.text}"),
            )
            page.on("pageerror", lambda e: problems.append(f"page error: {e}"))
            page.on("requestfailed", lambda r: problems.append(f"failed: {r.url[:80]}"))
            page.on(
                "request",
                lambda r: (
                    r.url.startswith(("file://", "data:"))
                    or problems.append(f"request: {r.url[:80]}")
                ),
            )
            for path, heading in ((report, "test-oscillators"), (comparison, "Re = 140")):
                page.goto(path.as_uri(), wait_until="load", timeout=30_000)
                assert "sphvortex report" in page.title() or "Cylinder" in page.title()
                assert heading in page.inner_text("h1")
                widths = page.evaluate(
                    "Array.from(document.images, i => i.complete ? i.naturalWidth : 0)"
                )
                assert widths and all(w > 0 for w in widths), widths
                shot = tmp_path / f"{path.stem}.png"
                page.screenshot(path=str(shot), full_page=True)
                assert shot.read_bytes().startswith(b"\x89PNG")
            verdict = page.goto(report.as_uri()) and page.inner_text(".verdict")
            assert "PASS" in verdict
        finally:
            browser.close()
    assert not problems, problems
