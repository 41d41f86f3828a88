"""The `ring` command (issue 34, part 2): GHW's bands beside the paper's values, and the widths
in b of each order's image measured on a radial cut, against the widths the crossings' radii
give directly."""

import csv
import json
import math
import os

from scipy.optimize import brentq

from benchmarks import _cli
from benchmarks.commands import _ring

# GHW 2019 print their band edges to 3 decimals in M: computed values lie within half a unit
# of the last digit (5e-4 M) of them
GHW_DIGITS = 5e-4


def test_ghw_bands_are_the_papers():
    """The edges computed by Brent's method on the total swept angle (`reference.ghw_bands`)
    round to GHW 2019's published edges, and the rings' widths follow from them."""
    t = _ring.ghw_table()
    for k, v in _ring.GHW_PUBLISHED_M.items():
        assert abs(t["edges_M"][k] - v) <= GHW_DIGITS, (k, t["edges_M"][k], v)
    # the published widths from the published edges: each a sum of differences of two
    # (lensing: four) rounded edges, so within 2 (4) half-units of the computed widths
    assert abs(t["photon_ring_width_M"] - t["published"]["photon_ring_width_M"]) <= 2 * GHW_DIGITS
    assert abs(t["lensing_ring_width_M"] - t["published"]["lensing_ring_width_M"]) <= 4 * GHW_DIGITS
    assert t["lyapunov_limit"] == math.exp(-math.pi)


def _b_where(r_target, k, r_obs, lo, hi):
    """The impact parameter (R) of the face-on view's ray whose crossing k lies at r_target:
    the disk's plane is crossed at phi = pi/2 + k pi seen from the pole (b from alpha:
    sin(alpha) = b sqrt(h) / r for a static observer)."""
    import reference

    sq = math.sqrt(1.0 - 1.0 / r_obs)

    def f(b):
        a = math.asin(b * sq / r_obs)
        r = float(reference.radius_at(a, math.pi / 2 + k * math.pi, r_obs, math.inf))
        return (r if math.isfinite(r) else 1e9) - r_target

    return brentq(f, lo, hi, xtol=1e-12)


def test_ring_widths_are_those_of_the_crossings(capsys, tmp_path):
    """`ring` (the reference alone, sizes whose programs tests/test_disk.py's share): on the
    face-on view (a disk from 3 to 20 R at 1000 R), the lensing ring's width in b is the span
    between the rays whose crossing k = 1 lies at r = 3 R and at r = 20 R (outside b_c, where
    r_1 rises with b), found here by root finding on `reference.radius_at`; the cut's pixels
    give it to their spacing (each end within one pixel's db, B_NARROW's 1 R over 2,048
    pixels: 2 db in all, plus the far observer's own approximation of b (1e-6 relative)). The
    ratios are the widths' and the flux's; the JSON and CSV hold every row."""
    out = str(tmp_path / "ring")
    rc = _cli.main(["ring", "--width", "2048", "--ring-size", "45", "--size", "48x27",
                    "--out", out, "--no-progress"])  # fmt: skip
    printed = capsys.readouterr().out
    assert rc == 0 and "Lyapunov limit e^-pi = 0.0432" in printed
    with open(os.path.join(out, "ring.json")) as f:
        doc = json.load(f)
    face = doc["views"]["face-on"]["reference"]
    b3 = _b_where(3.0, 1, 1000.0, 2.61, 3.2)
    b20 = _b_where(20.0, 1, 1000.0, b3, 3.3)
    db = (_ring.B_NARROW[1] - _ring.B_NARROW[0]) / 2048
    w = face["width_b_R"]["major"]
    assert abs(w[1] - (b20 - b3)) <= 2 * db + 1e-6, (w, b3, b20)
    fl = face["flux_sr"]
    assert face["width_ratio"]["major"] == [w[1] / w[0], w[2] / w[1]]
    # inclined: the major axis's widths are the face-on view's (crossings at phi_0 = pi/2 on
    # that line, whatever the inclination: to the pixels' db), the minor axis's differ
    inc = doc["views"]["inclined-60"]["reference"]["width_b_R"]
    assert all(abs(a - c) <= 2 * db for a, c in zip(inc["major"][1:], w[1:], strict=True))
    assert abs(inc["minor, far side"][1] - inc["minor, near side"][1]) > 10 * db
    assert face["flux_ratio"] == [fl[1] / fl[0], fl[2] / fl[1]]
    assert face["lensing_ring_over_direct"] == fl[1] / fl[0] and 0 < fl[1] < fl[0]
    with open(os.path.join(out, "ring.csv")) as f:
        rows = list(csv.DictReader(f))
    assert {(r["view"], r["k"]) for r in rows} == {(v, str(k)) for v in _ring.VIEWS
                                                    for k in range(3)}  # fmt: skip
