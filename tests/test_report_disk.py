"""The report's disk sections (issue 34, part 5; reports/_disk.py): Figs. 14-18 and their
tables from the harness's disk results, each number the JSON's."""

import csv
import json
import os

import numpy as np
import pytest

import reports
from benchmarks import _cli

SIZE = "48x27"  # tests/test_disk_compare.py's: the disk programs compiled there


def _compare(out, *args):
    assert _cli.main(["compare", *args, "--images", "--size", SIZE, "--out", str(out),
                      "--no-progress"]) == 0  # fmt: skip


def _ring_doc():
    """A ring.json as the `ring` command writes it (the report only tabulates it)."""
    view = {"width_b_R": {"major": [17.0, 0.26, 0.008]}, "width_ratio": {"major": [0.015, 0.031]},
            "flux_ratio": [3.2e-3, 2.8e-2], "flux_sr": [3e-4, 1e-6, 3e-8],
            "lensing_ring_over_direct": 3.2e-3}  # fmt: skip
    ghw = {"lensing_ring_width_M": 1.1123, "photon_ring_width_M": 0.0401,
           "photon_over_lensing": 0.0361, "published": {"lensing_ring_width_M": 1.113,
           "photon_ring_width_M": 0.040, "photon_over_lensing": 0.0359}}  # fmt: skip
    views = {"face-on": {"reference": view, "bruneton2020": "declines max_order 2"}}
    return {"lyapunov_limit": float(np.exp(-np.pi)), "ghw": ghw, "provenance": {"commit": "x"},
            "views": views}  # fmt: skip


@pytest.mark.slow  # 49 s in make test (two disk compares with images); CI's 12-minute aim
def test_the_reports_disk_sections_tabulate_the_harness_results(tmp_path, capsys):
    """compare on two disk scenes with --images and a ring.json give Figs. 14-17: the
    reference beside sigma with |dr|/r per order, the orders apart, the rings, the Pareto
    plot; the per-order table's values are compare.json's, the ring table's ring.json's, the
    Pareto points the medians of compare.json's."""
    data = tmp_path / "data"
    _compare(data / "compare-disk", "disk/face-on", "disk/m87", "--config", "sigma")
    os.makedirs(data / "ring")
    ring = _ring_doc()
    (data / "ring" / "ring.json").write_text(json.dumps(ring))
    capsys.readouterr()
    m = reports.build(str(data), str(tmp_path / "rep"))
    figs = tmp_path / "rep" / "figures"
    for stem in ("fig14_disk_sigma", "fig15_subimages", "fig16_ring", "fig17_disk_pareto"):
        assert (figs / f"{stem}.png").stat().st_size > 1000, stem
    assert "compare-disk-k1" in m["missing"] and "disk-fall" in m["missing"]
    with open(data / "compare-disk" / "compare.json") as f:
        res = {r["frame"]: r for r in json.load(f)["results"]}
    with open(tmp_path / "rep" / "tables" / "disk_orders.csv") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == 2 * 3  # two frames, orders 0..2
    for row in rows:
        o = res[row["frame"]]["summary"]["disk"]["orders"][row["k"]]
        assert int(row["hits (ref)"]) == o["hits_reference"]
        assert int(row["hit mismatch"]) == o["hit_mismatch"]
        med = o["radius_rel"]["all"]["median"]
        assert (row["|dr|/r median"] == "") == (med is None)
        if med is not None:
            assert float(row["|dr|/r median"]) == med
    with open(tmp_path / "rep" / "tables" / "ring.csv") as f:
        rr = list(csv.DictReader(f))
    ref = next(r for r in rr if r["renderer"] == "reference")
    assert [float(ref[f"k={k} width (R)"]) for k in range(3)] == [17.0, 0.26, 0.008]
    assert next(r for r in rr if r["renderer"] == "bruneton2020")["note"].startswith(
        "not supported"
    )
    with open(tmp_path / "rep" / "data" / "fig17_disk_pareto.json") as f:
        pareto = json.load(f)
    t = [1e3 * r["render_warm_s"] for r in res.values()]
    e = [r["summary"]["disk"]["orders"]["0"]["radius_rel"]["all"]["p99"] for r in res.values()]
    assert pareto["points"]["sigma"] == [float(np.median(t)), float(np.median(e))]
    assert pareto["front"] == ["sigma"]


@pytest.mark.slow  # twelve frames of the fall (~60 s); make test-all
def test_the_fall_looking_at_the_disk_is_a_strip_and_a_gif(tmp_path, capsys):
    """reports/scenes/disk-fall.toml through compare --images gives Fig. 18's strip and GIF,
    its frames' radii the scene's sequence."""
    data = tmp_path / "data"
    scene = os.path.join(os.path.dirname(reports.__file__), "scenes", "disk-fall.toml")
    _compare(data / "disk-fall", scene, "--config", "sigma")
    capsys.readouterr()
    reports.build(str(data), str(tmp_path / "rep"))
    figs = tmp_path / "rep" / "figures"
    assert (figs / "fig18_disk_fall.gif").stat().st_size > 1000
    with open(tmp_path / "rep" / "data" / "fig18_disk_fall.json") as f:
        doc = json.load(f)
    assert doc["r"] == [8.0, 5.0, 3.5, 2.5, 1.8, 1.3, 1.05, 1.0, 0.95, 0.8, 0.6, 0.4]
