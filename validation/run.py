"""Run, resume and check the documented validation runs (validation/manifest.toml).

Usage::

    python validation/run.py --list                 # entries, records, state
    python validation/run.py --headline             # run (or resume) the README's runs
    python validation/run.py --group sph            # one group
    python validation/run.py NAME [NAME ...]        # named entries
    python validation/run.py --check                # no runs: exit 1 if a record is
                                                    # missing, stale or out of band
    python validation/run.py --docs                 # rewrite docs/validation.md's tables

An entry whose current record is up to date is skipped. Otherwise its run
directory (``--root``/NAME-KEY-SHA, SHA the current commit) is continued
with ``--restart latest`` if it holds an unfinished run, or started; when it
completes, its summary becomes a new record (records are never
overwritten). A run cut off by the end of a session is continued by the
same command later. The exit status is 1 when a figure leaves its band, a
run fails, or (with ``--check``) a record is missing or stale.
"""

from __future__ import annotations

import argparse
import json
import shutil
import subprocess
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from records import (
    ROOT,
    _git,
    changed_sources,
    check_record,
    current_record,
    load_manifest,
    make_record,
    render_docs,
    staleness,
)

DOCS = ROOT / "docs" / "validation.md"


def _head() -> str:
    return _git("rev-parse", "HEAD").strip()


def _run_entry(entry, root: Path) -> tuple[bool, str]:
    """Run or resume ``entry`` at the current commit; returns (ok, message)."""
    outdir = root / f"{entry.name}-{entry.key}-{_head()[:10]}"
    # a run made on an earlier commit serves if none of the entry's sources changed since
    for other in sorted(root.glob(f"{entry.name}-{entry.key}-*")):
        sha = other.name.rsplit("-", 1)[-1]
        if other != outdir and (other / "run.json").is_file() and not changed_sources(entry, sha):
            outdir = other
            break
    info = outdir / "run.json"
    state = json.loads(info.read_text()) if info.is_file() else {}
    base = [sys.executable, "-m", "sphvortex", "run"]
    if entry.ranks > 1:
        mpiexec = shutil.which("mpiexec") or str(Path(sys.executable).parent / "mpiexec")
        base = [mpiexec, "-n", str(entry.ranks), *base]
    if state.get("completed"):
        cmd = None
    elif state:
        cmd = [*base, entry.argv[0], "--restart", "latest", "-d", str(outdir)]
    else:
        cmd = [*base, *entry.argv, "-d", str(outdir)]
    if cmd is not None:
        print(f"[{entry.name}] {' '.join(cmd)}", flush=True)
        r = subprocess.run([*cmd, "-q", "--no-progress"], check=False)
        if r.returncode != 0:
            return False, f"the run failed (exit {r.returncode}); see {outdir}/run.log"
    if not (outdir / "summary.json").is_file():
        subprocess.run([sys.executable, "-m", "sphvortex", "post", str(outdir)], check=False)
    path = make_record(entry, outdir)
    return True, f"record {path.relative_to(ROOT)}"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("names", nargs="*", help="entries to run (default: all selected)")
    ap.add_argument("--group", help="only the entries of this group")
    ap.add_argument("--headline", action="store_true", help="only the README's headline runs")
    ap.add_argument("--check", action="store_true", help="check the records, run nothing")
    ap.add_argument("--list", action="store_true", help="list entries and their records")
    ap.add_argument("--docs", action="store_true", help="rewrite docs/validation.md's tables")
    ap.add_argument("--root", default=str(ROOT / "validation_runs"), help="run directories")
    args = ap.parse_args(argv)
    entries = load_manifest()
    known = {e.name for e in entries}
    for n in args.names:
        if n not in known:
            print(f"run.py: error: no entry {n!r}; see --list", file=sys.stderr)
            return 2
    sel = [
        e
        for e in entries
        if (not args.names or e.name in args.names)
        and (args.group is None or e.group == args.group)
        and (not args.headline or e.headline)
    ]
    if args.docs:
        text = DOCS.read_text()
        new = render_docs(text, entries)
        if new != text:
            DOCS.write_text(new)
            print(f"wrote {DOCS.relative_to(ROOT)}")
        return 0
    bad = 0
    for e in sel:
        rec = current_record(e)
        stale = staleness(e, rec) if rec else None
        if args.list:
            state = "no record" if rec is None else (f"stale ({stale})" if stale else "current")
            print(f"{e.name:40s} {e.group:12s} ~{e.hours:g} h  {state}")
            continue
        if args.check or (rec is not None and stale is None):
            if rec is None:
                print(f"[{e.name}] MISSING: no record (python validation/run.py {e.name})")
                bad += 1
                continue
            problems = check_record(e, rec)
            if stale:
                problems.append(f"stale: {stale}")
            for p in problems:
                print(f"[{e.name}] {p}")
            if not problems:
                print(f"[{e.name}] ok ({rec['git_sha'][:10]})")
            bad += bool(problems)
            continue
        ok, msg = _run_entry(e, Path(args.root))
        print(f"[{e.name}] {msg}")
        if not ok:
            bad += 1
            continue
        problems = check_record(e, current_record(e))
        for p in problems:
            print(f"[{e.name}] {p}")
        bad += bool(problems)
    return 1 if bad else 0


if __name__ == "__main__":
    raise SystemExit(main())
