"""The gate on disk frames (issue 34, part 4): `regress` checks the disk's summary by crossing
order against baselines (benchmarks/baselines/ for the built-ins, a folder of a renderer's
own), with tolerances derived as the sky's are (benchmarks/commands/_regress_disk.py)."""

import copy
import json
import os

import numpy as np
import pytest

import scene as sc
from benchmarks import renderers
from benchmarks.commands import _regress as rg
from benchmarks.commands import _regress_disk as rd
from benchmarks.harness import _catalogue as cat

SIZE = (48, 27)  # the gate's CI size: the shipped baselines' frames and their programs
Q = ("median", "p90", "p99", "p99.9", "max")


def _stats(v):
    return {"count": 10, "mean": v, **{q: v for q in Q}}


def _summary(r_rel=1e-6, hits=100, mismatch=0, flux=1e-3, de=0.01):
    """A disk summary (`disk_compare`'s layout) with every statistic of order 0 at r_rel."""
    order = {"hits_reference": hits, "hits_fast": hits, "hit_mismatch": mismatch,
             "radius_rel": {"all": _stats(r_rel)}, "azimuth_rad": {"all": _stats(1e-7)},
             "g_rel": None, "flux_reference": 1.0, "flux_fast": 1.0 + flux,
             "flux_rel": flux}  # fmt: skip
    return {"orders": {"0": order}, "delta_e_2000": _stats(de), "order_mismatch": mismatch,
            "order_confusion": [[10, 0], [mismatch, hits - mismatch]]}  # fmt: skip


def test_check_disk_passes_an_unchanged_frame_and_names_each_change():
    """Each tolerance as the module docstring derives it: |dr|/r's p90 may grow to
    base * 1.02 + 1e-6 (+ 2 r), the tails' to base * 1.10 + 1e-6; the reference's crossings
    may not change; hit mismatches may grow by 2 m; |flux_rel| to 1.10 |base| + 1e-6."""
    tol = rg.TOLERANCES
    base = _summary()
    assert rd.check_disk("f", base, copy.deepcopy(base), None, tol) == []
    # 1e-6 * 1.02 + 1e-6 = 2.02e-6 for the median and p90; 2.1e-6 for the tails
    ok = _summary(r_rel=2.0e-6)
    assert rd.check_disk("f", base, ok, None, tol) == []
    bad = _summary(r_rel=2.05e-6)  # above the median's and p90's 2.02e-6, below the tails'
    fails = rd.check_disk("f", base, bad, None, tol)
    assert len(fails) == 2 and all("disk k=0 |dr|/r" in f for f in fails)
    assert {f.split("|dr|/r ")[1].split()[0] for f in fails} == {"median", "p90"}
    # the renderer's own rounding (against its float64 twin) widens each by 2 r
    rnd = {"orders": {"0": {"radius_rel": {"all": _stats(1e-7)}}}, "order_mismatch": 0}
    assert rd.check_disk("f", base, bad, rnd, tol) == []
    # the reference's crossings may not move at all
    moved = _summary(hits=101)
    assert any("reference's crossings on the disk changed: 100 -> 101" in f
               for f in rd.check_disk("f", base, moved, None, tol))  # fmt: skip
    # hit mismatches: 0 -> 1 fails without rounding-decided hits, passes with m = 1 (2 m = 2)
    more = _summary(mismatch=1)
    fails = rd.check_disk("f", base, more, None, tol)
    assert any("hit mismatch grew from 0 to 1" in f for f in fails)
    assert any("order confusion changed (2 entries moved, 0 allowed" in f for f in fails)
    rnd_m = {"orders": {"0": {"hit_mismatch": 1}}, "order_mismatch": 1}
    assert rd.check_disk("f", base, more, rnd_m, tol) == []
    # flux: |1e-3| * 1.1 + 1e-6 = 1.101e-3
    assert rd.check_disk("f", base, _summary(flux=-1.1e-3), None, tol) == []
    assert any("|flux_rel| grew" in f for f in rd.check_disk("f", base, _summary(flux=1.2e-3),
                                                              None, tol))  # fmt: skip
    # the disk image: 0.01 * 1.02 + 1e-3 = 0.0112 for the median
    assert any("disk dE2000 median" in f for f in rd.check_disk("f", base, _summary(de=0.012),
                                                                 None, tol))  # fmt: skip
    # a renderer of colour only: the disk image is its one check; crossings appearing fail
    colour_only = {"orders": None, "delta_e_2000": _stats(0.01)}
    assert rd.check_disk("f", colour_only, copy.deepcopy(colour_only), None, tol) == []
    assert any("crossings' presence changed" in f
               for f in rd.check_disk("f", colour_only, base, None, tol))  # fmt: skip


def test_near_disk_edges_counts_crossings_within_the_margin():
    """EDGE_MARGIN = 1e-6 relative: a crossing at r_inner (1 + 5e-7) or r_outer (1 - 5e-7)
    counts (on any order), one at r_inner (1 + 2e-6) or an ended ray (NaN) does not."""
    (s,) = cat.load("disk/static-10", width=4, height=1, disk=True).frames
    ri, ro = float(s.disk.r_inner), float(s.disk.r_outer)
    r = np.full((1, 4, 3), np.nan)
    r[0, 0, 0] = ri * (1 + 5e-7)
    r[0, 1, 2] = ro * (1 - 5e-7)
    r[0, 2, 0] = ri * (1 + 2e-6)
    res = sc.RenderResult(status=np.zeros((1, 4), np.int32), landing=np.zeros((1, 4, 3)),
                          colour=None, dphi=None, impact=None, steps=None, null_residual=None,
                          ang_mom_residual=None, disk_radius=r)  # fmt: skip
    assert rd.near_disk_edges(s, res) == 2


class _Scaled:
    """A renderer of its own (not a built-in): sigma's render with every crossing radius
    scaled by 1 + eps (a deliberate defect of eps in |dr|/r)."""

    version = "1"

    def __init__(self, eps):
        self.eps, self.name = eps, f"scaled-{eps:g}"
        self.sigma = renderers.resolve(["sigma"])["sigma"]

    def render(self, scene):
        res = renderers.render_frame(self.sigma, scene)[0]
        fields = {k: getattr(res, k) for k in res.__dataclass_fields__}
        fields["disk_radius"] = np.asarray(res.disk_radius) * (1.0 + self.eps)
        return fields


def test_a_renderers_own_baselines_gate_a_disk_frame(tmp_path):
    """A renderer of its own writes baselines for a disk frame and passes against them; the
    same renderer with its radii 1e-4 further out fails, naming the scene, the order and the
    metric: |dr|/r's median was sigma's ~1e-7 here, and 1e-4 is far beyond
    base * 1.02 + 1e-6."""
    base = str(tmp_path / "b")
    # one --out: the gate recomputes every unit but reads the reference's render from its cache
    kw = {"baselines": base, "scenes": ["disk/static-10"], "size": SIZE, "out": str(tmp_path)}
    rg.regress({"mine": _Scaled(0.0)}, update=True, **kw)
    with open(os.path.join(base, "mine.json")) as f:
        doc = json.load(f)
    frame = doc["frames"]["disk/static-10"]
    assert frame["summary"]["disk"]["orders"]["0"]["hits_reference"] > 0
    failures, _ = rg.regress({"mine": _Scaled(0.0)}, **kw)
    assert failures == []
    failures, _ = rg.regress({"mine": _Scaled(1e-4)}, **kw)
    assert any("scene 'disk/static-10', config 'mine': metric disk k=0 |dr|/r median" in f
               for f in failures), failures  # fmt: skip


def test_the_shipped_baselines_hold_every_disk_frame():
    """benchmarks/baselines/ holds every frame of the disk catalogue for both built-ins (the
    gate in make test checks them), sigma's with its crossings and its rounding against
    sigma-f64, the thesis's refused (its table has no radius along the ray)."""
    names = set(cat.disk_names())
    assert names and all(n.startswith("disk/") for n in names)
    for cfg in ("sigma", "thesis"):
        doc = rg.load_baseline(os.path.join(rg.DEFAULT_BASELINES, f"{cfg}.json"))
        assert names <= set(doc["frames"]), cfg
    sigma = rg.load_baseline(os.path.join(rg.DEFAULT_BASELINES, "sigma.json"))["frames"]
    thesis = rg.load_baseline(os.path.join(rg.DEFAULT_BASELINES, "thesis.json"))["frames"]
    for n in names:
        assert sigma[n]["summary"]["disk"]["orders"] is not None, n
        assert sigma[n]["disk_rounding"] is not None, n
        assert "no radius along the ray" in thesis[n]["refused"], n


@pytest.mark.parametrize("name", ["disk/orbit"])
def test_a_disk_frame_is_named_apart_from_the_skys(name):
    """The disk catalogue's "orbit" and the sky's are two frames: "disk/orbit" and "orbit"
    (one baseline entry each, one file stem each)."""
    from benchmarks.harness import _core as hz

    (d,) = cat.load(name, width=4, height=3, disk=True).frames
    (o,) = cat.load("orbit", width=4, height=3).frames
    assert (d.name, o.name) == ("disk/orbit", "orbit")
    assert hz.file_stem(d.name) == "disk-orbit" != hz.file_stem(o.name)
