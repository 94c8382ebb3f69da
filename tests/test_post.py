"""post / plot / convert on a finished and on an interrupted run."""

from __future__ import annotations

import json
import re
import xml.etree.ElementTree as ET

import numpy as np

from sphvortex.cli import main
from sphvortex.io.rundir import RunDir


def _vtu_points(path):
    """Point count and array names from a .vtu header (the data is appended raw binary)."""
    head = path.read_bytes().split(b"<AppendedData")[0].decode()
    n = int(re.search(r'NumberOfPoints="(\d+)"', head).group(1))
    return n, re.findall(r'<DataArray[^>]*Name="([^"]+)"', head)


def test_post_recomputes_summary(tmp_path, capsys):
    run = tmp_path / "r"
    assert main(["run", "test-oscillators", "-q", "-d", str(run), "--tf", "0.5"]) == 0
    first = json.loads((run / "summary.json").read_text())
    (run / "summary.json").unlink()
    pages = sorted((run / "plots").glob("diagnostics_*.png"))
    # grouped by family: the oscillators' energy, their x0 and dt, the particle count
    assert [p.name for p in pages] == [
        "diagnostics_conservation.png",
        "diagnostics_other.png",
        "diagnostics_particles.png",
    ]
    for p in pages:
        p.unlink()
    assert main(["post", str(run)]) == 0
    again = json.loads((run / "summary.json").read_text())
    assert again["figures"] == first["figures"] and again["completed"] is True
    assert all(p.stat().st_size > 1000 for p in pages)
    for p in pages:
        p.unlink()
    assert main(["plot", str(run)]) == 0
    assert all(p.is_file() for p in pages)


def test_post_on_interrupted_run(tmp_path):
    run = tmp_path / "r"
    assert main(["run", "test-oscillators", "-q", "-d", str(run), "--blowup-step", "5"]) == 1
    assert main(["post", str(run)]) == 0
    s = json.loads((run / "summary.json").read_text())
    assert s["completed"] is False
    assert len(RunDir(run).diagnostics()["t"]) == 5  # steps 0..4 were good


def test_convert_to_vtk(tmp_path, capsys):
    run = tmp_path / "r"
    assert (
        main(
            [
                "run",
                "test-oscillators",
                "-q",
                "-d",
                str(run),
                "--n",
                "6",
                "--pfreq",
                "5",
                "--max-steps",
                "20",
                "--tf",
                "100",
            ]
        )
        == 0
    )
    capsys.readouterr()
    assert main(["convert", str(run), "--to", "vtk"]) == 0
    pvd = run / "vtk" / "test-oscillators_particles.pvd"
    assert f"vtk: {pvd}" in capsys.readouterr().out
    entries = ET.parse(pvd).getroot().findall(".//DataSet")
    snaps = RunDir(run).snapshots()
    assert len(entries) == len(snaps) == 5  # steps 0, 5, 10, 15, 20
    times = [float(e.get("timestep")) for e in entries]
    want = [RunDir(run).read(p)[0]["t"] for p in snaps]
    assert np.allclose(times, want, rtol=1e-12)
    n, names = _vtu_points(run / "vtk" / entries[2].get("file"))
    assert n == 6 and "v" in names


def test_vtk_vectors_are_three_component_arrays_readable_by_meshio(tmp_path):
    # ParaView's glyphs and stream tracers take a 3-component point array: 2D velocity
    # is written as (u_x, u_y, 0), and meshio (an independent reader) sees it so
    import meshio  # a test dependency: missing, the test fails rather than skips

    run = tmp_path / "tg"
    argv = ["run", "taylor-green", "-q", "-d", str(run), "--nx", "12", "--max-steps", "2", "--vtk"]
    assert main(argv) == 0
    vtu = sorted((run / "vtk").glob("*_fluid.vtu"))[-1]
    mesh = meshio.read(vtu)
    u = mesh.point_data["u"]
    _, groups = RunDir(run).read(RunDir(run).snapshots()[-1])
    assert u.shape == (len(groups["fluid"]["u"]), 3) and np.all(u[:, 2] == 0.0)
    np.testing.assert_array_equal(u[:, :2], groups["fluid"]["u"])
    np.testing.assert_array_equal(mesh.points[:, :2], groups["fluid"]["x"])
