"""The report (issue 5): from a reduced harness run, every figure (PDF and PNG) and table
(CSV and LaTeX) is produced, and the tables hold the numbers of the JSON they came from."""

import csv
import json
import os

import pytest

from benchmarks import _cli
from benchmarks.harness import _catalogue as cat
from benchmarks.harness import _core

SIZE = "16x9"  # the harness tests' size: compiled programs are shared
# The report's scenes here: what its figures single out (typical: Fig. 2-4, 7b; fall-crossing:
# Fig. 8) and one of each other kind (far, inside the horizon, a shifted sky). The whole
# catalogue goes through compare in tests/test_harness.py and through regress in make test.
REPORT_SCENES = ["typical", "fall-crossing", "far-1e4", "horizon-in-1e-2", "orbit-doppler"]


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    data = str(tmp_path_factory.mktemp("data"))
    from reports._build import REPORT_CONFIGS

    # the report's configurations but the program-as-it-ran pair, whose figure (Fig. 7, the
    # cone) has its own command below: what each figure needs, to keep CI near 12 minutes
    configs = [a for c in REPORT_CONFIGS if not c.startswith("thesis-gpu")
               for a in ("--config", c)]  # fmt: skip
    runs = [
        [
            "compare",
            *REPORT_SCENES,
            "--images",
            "--size",
            SIZE,
            *configs,
            "--out",
            f"{data}/compare",
        ],  # fmt: skip
        [
            "sweep",
            "--size",
            SIZE,
            "--repeats",
            "1",
            "--factors",
            "root,scheme",
            "--out",
            f"{data}/sweep",
        ],
        ["horizon", "--size", SIZE, "--max-k", "1", "--frames", "3", "--out", f"{data}/horizon"],
        ["geodesics", "--psi-deg", "30,120", "--max-phi-pi", "1", "--out", f"{data}/geodesics"],
        [
            "timing",
            "--size",
            SIZE,
            "--repeats",
            "1",
            "--config",
            "thesis",
            "--config",
            "sigma",
            "--out",
            f"{data}/timing",
        ],
        # the resolved cone at its smallest odd size and the frame at the harness's size
        [
            "cone",
            "--config",
            "thesis",
            "--config",
            "thesis-gpu",
            "--size",
            "21",
            "--wide",
            SIZE,
            "--out",
            f"{data}/cone",
        ],  # fmt: skip
        ["drift", "--dtau", "0.2", "--size", SIZE, "--out", f"{data}/drift"],
        # the shift: one shifted frame, three radii along the fall
        ["shift", "orbit-doppler", "--size", SIZE, "--points", "3", "--out", f"{data}/shift"],
        # the star field's aliasing: two frames of the orbit, a 4-sample truth
        [
            "antialias",
            "--trajectory",
            "orbit",
            "--size",
            SIZE,
            "--frames",
            "2",
            "--spp",
            "4",
            "--timing-size",
            SIZE,
            "--repeats",
            "1",
            "--out",
            f"{data}/antialias",
        ],  # fmt: skip
    ]
    for argv in runs:
        assert _cli.main([*argv, "--no-progress"]) == 0, argv
    import reports

    out = str(tmp_path_factory.mktemp("report"))
    manifest = reports.build(data, out)
    return data, out, manifest


@pytest.mark.slow  # the report's harness run, ~170 s: make test-all
def test_every_figure_and_table_is_produced(report):
    data, out, manifest = report
    figs = os.path.join(out, "figures")
    stems = [
        "fig1_geodesics",
        "fig2_crossing",
        "fig4_cdf",
        "fig5_pareto",
        "fig6_horizon",
        "fig7_precision",
        "fig7_cone",
        "fig8_fall",
        "fig9_drift",
        "fig10_shift",
        "fig11_antialias",
    ]
    for name in REPORT_SCENES:
        e = cat.load(name)
        stems += [f"fig3_{_core.file_stem(f.name)}" for f in e.frames]
    for stem in stems:
        for ext in ("pdf", "png"):
            p = os.path.join(figs, f"{stem}.{ext}")
            assert os.path.getsize(p) > 1000, p
        assert os.path.isfile(os.path.join(out, "data", f"{stem}.json"))  # data beside it
    assert os.path.getsize(os.path.join(figs, "fig8_fall.gif")) > 1000
    tables = ("catalogue", "sweep", "horizon", "geodesics", "timing", "cone", "drift", "shift",
              "antialias", "antialias_magnification")  # fmt: skip
    for t in tables:
        for ext in ("csv", "tex"):
            assert os.path.isfile(os.path.join(out, "tables", f"{t}.{ext}"))
    md = _read(os.path.join(out, "index.md"))
    html = _read(os.path.join(out, "index.html"))
    assert md.splitlines()[2] == manifest["summary"]
    for stem in ("fig1_geodesics", "fig5_pareto", "fig8_fall"):
        assert f"figures/{stem}.png" in md and f"figures/{stem}.png" in html
    assert "(data/compare.json)" in manifest["summary"] and "href='data/sweep.json'" in html


def _read(path):
    with open(path) as f:
        return f.read()


def _num(cell):
    """A CSV cell back to the JSON value: empty is None (no pixel to measure)."""
    return None if cell == "" else float(cell)


def _csv(path):
    with open(path) as f:
        return list(csv.DictReader(f))


@pytest.mark.slow  # the report's harness run, ~170 s: make test-all
def test_tables_hold_the_numbers_of_their_json(report):
    data, out, _ = report
    with open(os.path.join(data, "compare", "compare.json")) as f:
        cmp = json.load(f)
    rows = {
        (r["frame"], r["renderer"]): r for r in _csv(os.path.join(out, "tables", "catalogue.csv"))
    }
    assert len(rows) == len(cmp["results"])
    for r in cmp["results"]:
        row = rows[(r["frame"], r["config_name"])]
        if r["summary"] is None:
            assert row["note"].startswith("not supported: ")
            continue
        a = r["summary"]["error_rad"]["all"]
        assert _num(row["p99 (rad)"]) == a["p99"] and _num(row["max (rad)"]) == a["max"]
        assert int(row["misclassified"]) == r["summary"]["misclassified"]
    with open(os.path.join(data, "sweep", "sweep.json")) as f:
        sweep = json.load(f)
    srows = _csv(os.path.join(out, "tables", "sweep.csv"))
    assert [r["point"] for r in srows] == [p["label"] for p in sweep["points"]]
    for r, p in zip(srows, sweep["points"], strict=True):
        assert float(r["frame ms (measured)"]) == p["timing"]["frame_ms"]
        w, h = p["timing"]["size"]  # the time per 1920x1080 frame, scaled by pixel count
        assert float(r["ms per 1920x1080"]) == p["timing"]["frame_ms"] * 1920 * 1080 / (w * h)
        assert _num(r["p99 (rad)"]) == p["summary"]["error_rad"]["all"]["p99"]
    with open(os.path.join(data, "timing", "timing.json")) as f:
        timing = json.load(f)
    for r in _csv(os.path.join(out, "tables", "timing.csv")):
        assert float(r["frame ms"]) == timing["configs"][r["renderer"]]["frame_ms"]
    with open(os.path.join(data, "geodesics", "geodesics.json")) as f:
        geo = json.load(f)
    grows = _csv(os.path.join(out, "tables", "geodesics.csv"))
    want = [e["max"] for ray in geo["rays"] for e in ray["error"].values()]
    assert [float(r["max |du| (1/R)"]) for r in grows] == want
    with open(os.path.join(data, "cone", "cone.json")) as f:
        cone = json.load(f)
    crows = _csv(os.path.join(out, "tables", "cone.csv"))
    assert len(crows) == len(cone["results"])
    for r, c in zip(crows, cone["results"], strict=True):
        assert (r["scene"], r["renderer"]) == (c["scene"], c["config_name"])
        assert _num(r["peak rad"]) == c["cone"]["direction"]["peak"]
        assert _num(r["frame p99"]) == c["frame"]["summary"]["error_rad"]["all"]["p99"]
    with open(os.path.join(data, "drift", "drift.json")) as f:
        drift = json.load(f)
    drows = _csv(os.path.join(out, "tables", "drift.csv"))
    assert [_num(r["max |dr| (R)"]) for r in drows] == [r["max_abs_dr"] for r in drift["rows"]]
    with open(os.path.join(data, "shift", "shift.json")) as f:
        shift = json.load(f)
    srows = _csv(os.path.join(out, "tables", "shift.csv"))
    want = [None if r["refused"] else r["g_rel_p99"] for r in shift["rows"]]
    assert [None if r["g min"] == "refused" else _num(r["p99"]) for r in srows] == want
    with open(os.path.join(data, "antialias", "antialias.json")) as f:
        aa = json.load(f)
    # the command itself (tests/test_antialias.py has its rules): every method measured on
    # every frame, with flicker, a frame time, the magnification and the middle frame's images
    from benchmarks.commands import _antialias

    t = aa["trajectories"]["orbit"]
    assert aa["methods"] == list(_antialias.METHODS) and set(t["methods"]) == set(aa["methods"])
    for m, v in t["methods"].items():
        assert len(v["frames"]) == 2 and v["summary"]["flicker"] is not None, m
        assert v["timing"]["frame_ms"] > 0 and v["timing"]["size"] == [16, 9]
    assert len(t["magnification"]) == 2 and t["magnification"][0]["pixels"] > 0
    assert os.path.isfile(os.path.join(data, "antialias", "images", "orbit", "truth.exr"))
    arows = _csv(os.path.join(out, "tables", "antialias.csv"))
    want = [(t, m, v["summary"]["nmse_mean"], v["summary"]["flicker"])
            for t, tr in aa["trajectories"].items()
            for m, v in ((m, tr["methods"][m]) for m in aa["methods"])]  # fmt: skip
    got = [(r["trajectory"], r["method"], _num(r["NMSE"]), _num(r["flicker"])) for r in arows]
    assert got == want
    tex = _read(os.path.join(out, "tables", "catalogue.tex"))
    assert r"\begin{tabular}" in tex and r"\toprule" in tex


@pytest.mark.slow  # the report's harness run, ~170 s: make test-all
def test_figures_are_deterministic(report, tmp_path):
    """The same data gives byte-identical PNG and PDF (no timestamps, fixed backend)."""
    from reports import _figures as F

    data, out, _ = report
    with open(os.path.join(data, "geodesics", "geodesics.json")) as f:
        geo = json.load(f)
    with open(os.path.join(data, "sweep", "sweep.json")) as f:
        sweep = json.load(f)
    for d in ("a", "b"):
        os.makedirs(tmp_path / d)
        F.geodesics_figure(str(tmp_path / d), geo)
        F.pareto_figure(str(tmp_path / d), sweep, 16.0)
    for name in ("fig1_geodesics.png", "fig1_geodesics.pdf", "fig5_pareto.png", "fig5_pareto.pdf"):
        assert (tmp_path / "a" / name).read_bytes() == (tmp_path / "b" / name).read_bytes()


def test_missing_results_are_a_clear_error(tmp_path, capsys):
    from reports._build import main

    assert main(["--data", str(tmp_path), "--out-root", str(tmp_path / "o")]) == 2
    assert "missing harness result" in capsys.readouterr().err  # none of them present
    assert main(["--run", "../x", "--data", str(tmp_path)]) == 2


def test_make_report_runs_the_configurations_the_report_draws():
    import re

    from reports._build import REPORT_CONFIGS

    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    with open(os.path.join(root, "Makefile")) as f:
        text = f.read()
    block = text.split("REPORT_CONFIGS :=", 1)[1].split("\nreport:", 1)[0]
    assert tuple(re.findall(r"--config (\S+)", block)) == REPORT_CONFIGS


def test_a_report_from_compare_alone_puts_every_renderer_side_by_side(tmp_path):
    """`python -m reports` builds the sections whose results exist: here a compare run without
    images of a built-in and a peer (issue 18); the catalogue table holds both, the missing
    commands are named, and nothing needs sweep/horizon/geodesics/timing."""
    data = tmp_path / "data"
    argv = ["compare", "typical", "asymptotic", "--size", SIZE, "--config", "sigma",
            "--renderer", "weak-field", "--out", str(data / "compare"),
            "--no-progress"]  # fmt: skip
    assert _cli.main(argv) == 0
    import reports

    m = reports.build(str(data), str(tmp_path / "r"))
    assert set(m["missing"]) == {
        "sweep", "horizon", "geodesics", "timing", "cone", "drift", "shift", "antialias",
        "bands", "luminet", "compare-disk", "compare-disk-k1", "disk-fall", "ring",
    }  # fmt: skip
    assert m["sections"] == ["Table: every catalogue scene, every renderer of the run"]
    with open(tmp_path / "r" / "tables" / "catalogue.csv") as f:
        rows = list(csv.DictReader(f))
    got = {(r["frame"], r["renderer"]): r for r in rows}
    assert set(got) == {(f, c) for f in ("typical", "asymptotic") for c in ("sigma", "weak-field")}
    assert got[("typical", "weak-field")]["note"].startswith("not supported: weak field")
    assert float(got[("asymptotic", "weak-field")]["median (rad)"]) > 0
    index = (tmp_path / "r" / "index.md").read_text()
    assert "Not in this run" in index and "weak-field" in index
