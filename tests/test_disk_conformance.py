"""The disk crossing set (issue 34, part 3): `conformance --rays disk-v1` scores a renderer's
per-ray disk intersection `radius_at` against exact radii shipped with the suite (mpmath at
40 digits), with the reference's certified bound, tiers as the deflection sets'; the set is
checksummed, a declined call is declined, any other exception an error."""

import csv
import json
import math
import os
import shutil

import numpy as np
import pytest

from benchmarks import _cli, _rayset, renderers
from benchmarks.commands import _disk_conformance as dc

REGIMES = {"far", "photon sphere", "horizon", "interior", "grazing", "turning point",
           "ordinary", "static, sky at inf", "edge ulps"}  # fmt: skip


class EllipticDisk:
    """The elliptic reference's radius as a renderer of the interface (`DiskRayRenderer`)."""

    name, version = "elliptic-disk", "1"

    def radius_at(self, alpha, phi, r_obs, r_sphere, *, observer, r_start, R):
        import reference

        return reference.radius_at(alpha, phi, r_obs, r_sphere, observer=observer,
                                   r_start=r_start, R=R)  # fmt: skip


class Picky(EllipticDisk):
    """Declines (or fails on) every observer but the canonic one."""

    name = "picky"

    def __init__(self, exc):
        self.exc = exc

    def radius_at(self, alpha, phi, r_obs, r_sphere, *, observer, r_start, R):
        if observer != "canonic":
            raise self.exc("canonic observers only")
        return super().radius_at(alpha, phi, r_obs, r_sphere, observer=observer,
                                 r_start=r_start, R=R)  # fmt: skip


elliptic = EllipticDisk()


def _keys(cols) -> set:
    """The set's (regime, k) keys as `score` names them."""
    return {f"{g}/k={k}" for g, k in zip(cols["regime"], cols["k"].tolist(), strict=True)}


def _run(capsys, *argv):
    rc = _cli.main([*argv, "--no-progress"])
    out = capsys.readouterr()
    return rc, out.out, out.err


@pytest.mark.shipped
def test_the_shipped_disk_set_and_the_reference_on_it():
    """The set's checksum (`load_set`), its regimes (rays-v2's nine) and orders (k = 0, 1, 2,
    each with radii and with rays that have ended); its rows are what the manifest says: a
    radius within [1.5, 1000] R before the ray's end angle, or the first crossing past the end
    (end angle in (phi - pi, phi)); a sample of rows recomputed here from mpmath (exact
    arithmetic at 40 digits: the same floats on any CPU); and the elliptic reference, computed
    here, meets the "reference" tier on every regime and order against the shipped radii:
    |dr|/r within 1e-10 plus its own certified bound / r on each row (the bound covers the
    rounding of any correct float64 evaluation, docs/physics.md §18), no end mismatch farther
    than 1e-10 rad from the end angle where the bound says the row is certain."""
    import reference

    manifest, cols = dc.load_set()
    assert manifest["name"] == "disk-v1" and manifest["rows"] == cols["alpha"].size >= 5000
    assert set(manifest["regimes"]) == REGIMES == set(cols["regime"].tolist())
    r, end, phi = cols["radius"], cols["end_angle_rad"], cols["phi"]
    has = np.isfinite(r)
    for k in range(3):
        assert has[cols["k"] == k].sum() >= 300 and (~has[cols["k"] == k]).sum() >= 100, k
    assert np.all((r[has] >= 1.5) & (r[has] <= 1000.0) & (end[has] >= phi[has]))
    assert np.all((end[~has] <= phi[~has]) & (end[~has] > phi[~has] - math.pi))
    assert np.sum(np.isinf(cols["radius_uncertainty"])) == manifest["uncertain_rows"] > 0
    for i in np.random.default_rng(34).choice(r.size, 12, replace=False):
        rst = None if math.isnan(cols["r_start"][i]) else float(cols["r_start"][i])
        kw = {"observer": str(cols["observer"][i]), "r_start": rst}
        args = (cols["alpha"][i], phi[i], cols["r_obs"][i], cols["r_sphere"][i])
        got = reference.radius_at(*args, formulation="mpmath", digits=40, **kw)
        assert np.array_equal(got, r[i], equal_nan=True), i
        e = reference.end_angle(args[0], args[2], args[3], digits=40, **kw)
        assert e == end[i], i
    per = dc.score(elliptic, cols)
    assert set(per) == _keys(cols) and len(per) >= 26  # (turning point's rays end before k = 2)
    assert sum(v["rows_scored"] for v in per.values()) >= 3000
    assert all(v["tier"] == "reference" for v in per.values() if v["rows_scored"]), {
        k: (v["end_mismatches"], v["rel_error"]["max"]) for k, v in per.items()
    }


def test_the_disk_set_is_checksummed_and_its_generator_is_the_crossing_set(tmp_path):
    """A tampered set is refused, an unknown one named; the set's rows are
    `_rayset.crossings`' at its seed, in its order (each ray's phi = phi_0 + k pi)."""
    d = tmp_path / "set"
    d.mkdir()
    for f in ("disk-v1.csv", "disk-v1.json"):
        shutil.copyfile(os.path.join(dc.conf.SET_DIR, f), d / f)
    text = (d / "disk-v1.csv").read_text()
    (d / "disk-v1.csv").write_text(text.replace(",canonic,", ",rain,", 1))
    with pytest.raises(ValueError, match="does not match its manifest"):
        dc.load_set(str(d))
    with pytest.raises(ValueError, match="unknown disk conformance set 'disk-v9'"):
        dc.load_set(name="disk-v9")
    _, cols = dc.load_set()
    gen = _rayset.crossings(np.random.default_rng(dc.SEED), 0, fraction=dc.FRACTION)
    # the set's rows are the generator's, in its order, some left out: matched in order, the
    # angles within 4 ulps (NumPy's power, in the offsets 10^-u from the shadow's edge, runs
    # CPU-specific SIMD kernels of <= 1-4 ulps: docs/testing.md), the rest exactly
    j, n = 0, gen["alpha"].size
    for i in range(cols["alpha"].size):
        want = (cols["regime"][i], cols["observer"][i], cols["r_obs"][i], cols["k"][i])
        while j < n and not (
            (gen["regime"][j], gen["kind"][j], gen["r_obs"][j], gen["k"][j]) == want
            and abs(gen["alpha"][j] - cols["alpha"][i]) <= 4 * np.spacing(cols["alpha"][i])
            and abs(gen["phi"][j] - cols["phi"][i]) <= 4 * np.spacing(cols["phi"][i])
        ):
            j += 1
        assert j < n, f"row {i} is not the generator's"
        j += 1
    # each kept row's phi is its ray's phi_0 + k pi (phi_0 in [0, pi))
    phi0 = cols["phi"] - cols["k"] * math.pi
    assert np.all((phi0 >= -1e-12) & (phi0 < math.pi))


def test_disk_conformance_scores_declines_and_names_errors(capsys, tmp_path):
    """One line per regime and order; a renderer without radius_at is "not supported"; the
    thesis configuration (no disk table per ray) declines with its reason; `Declined` declines
    a call's rows and the rest is scored; a plain ValueError is an ERROR saying how to
    decline; --require fails a (regime, k) that misses the tier. On the canonic observers'
    rows, the elliptic reference meets the "reference" tier (tests its own answers against the
    shipped mpmath radii, as the shipped test does on every row)."""
    _, cols = dc.load_set()
    hz_rows = {k: v[cols["regime"] == "horizon"] for k, v in cols.items()}  # (every kind)
    per = dc.score(Picky(renderers.Declined), hz_rows)
    hz = per["horizon/k=0"]
    assert set(hz["declined"]) == {"canonic observers only"} and hz["rows_taken"] > 0
    assert not hz["errors"] and hz["tier"] == "reference", hz
    n_hz = hz_rows["alpha"].size
    assert sum(v["rows_declined"] + v["rows_taken"] for v in per.values()) == n_hz
    per = dc.score(Picky(ValueError), hz_rows)
    assert per["horizon/k=0"]["tier"] is None
    assert "ValueError: canonic observers only (to decline a scene or rays, raise " \
        "benchmarks.renderers.Declined)" in per["horizon/k=0"]["errors"][0]  # fmt: skip
    out = str(tmp_path / "conf")
    rc, printed, err = _run(capsys, "conformance", "--rays", "disk-v1", "--renderer",
                            f"{__file__}:elliptic", "--config", "thesis",
                            "--require", "reference", "--out", out)  # fmt: skip
    assert rc == 0, err
    assert "conformance set disk-v1 (" in printed
    lines = [ln for ln in printed.splitlines() if ln.startswith("elliptic-disk")]
    n = len(_keys(cols))
    # every (regime, k) with a radius to score meets the tier; those whose rows all ended
    # (interior's and ordinary's k = 2, say) say so and get none
    assert len(lines) == n and all(("tier reference" in ln) != ("no radius in both" in ln)
                                   for ln in lines), lines  # fmt: skip
    assert sum("tier reference" in ln for ln in lines) >= 20
    thesis = [ln for ln in printed.splitlines() if ln.startswith("thesis ")]
    why = "not supported: config of the psi family: the thesis"
    assert len(thesis) == n and all(why in ln for ln in thesis)
    with open(os.path.join(out, "conformance.csv")) as f:
        rows = list(csv.DictReader(f))
    assert {r["renderer"] for r in rows} == {"elliptic-disk", "thesis"} and len(rows) == 2 * n
    mine = [r for r in rows if r["renderer"] == "elliptic-disk"]
    assert sum(int(r["rows"]) for r in mine) == cols["alpha"].size
    with open(os.path.join(out, "conformance.json")) as f:
        doc = json.load(f)
    assert doc["set"]["sha256"] == dc.load_set()[0]["sha256"]
    assert set(doc["renderers"]["elliptic-disk"]["orders"]) == _keys(cols)


STATIC = (3.0, 6.0, 15.0)  # R: static observers, the sky at infinity, of the set


def test_sigmas_disk_table_per_ray_on_the_set():
    """The built-in sigma renderer (`FastRenderer.radius_at`, `fastpath.radius_at`) on the
    set's rows of static observers at 3, 6 and 15 R with the sky at infinity: no end mismatch,
    and k = 0 held to issue 33's float32 targets, median <= 1e-6 and p99 <= 1e-4 (the pixel's
    float32 sigma rounding through the table: tests/test_disk_rays.py's derivation; measured
    on these rows median 1.2e-7, p99 8.6e-6, max 8.4e-5). The scoring is conformance's own."""
    _, cols = dc.load_set()
    m = (cols["regime"] == "static, sky at inf") & np.isin(cols["r_obs"], STATIC)
    sub = {k: v[m] for k, v in cols.items()}
    sigma = renderers.builtins()["sigma"]
    assert isinstance(sigma, renderers.DiskRayRenderer)
    per = dc.score(sigma, sub)
    for k in range(3):
        assert per[f"static, sky at inf/k={k}"]["end_mismatches"] == 0, k
    k0 = per["static, sky at inf/k=0"]
    assert k0["rows_scored"] >= 150
    assert k0["rel_error"]["median"] <= 1e-6 and k0["rel_error"]["p99"] <= 1e-4, k0["rel_error"]


def test_sigma_places_the_crossings_of_nearly_radial_outward_rays():
    """A defect this set found, mended (issue 33; docs/physics.md §21): rays looking nearly
    straight away from the hole (alpha within 0.15 rad of pi at 20 and 30 R) read u = 1/r of
    the wrong sign at small phi (|dr|/r = 2.0, later NaN: the ray said ended). Their x = u -
    u_obs runs like -phi / b with b -> 0, and the cubic stencil across nodes of very different
    b, one of them the exactly radial node (all continuation), did not follow it; the table
    now holds x sqrt(1 - sigma^2), smooth there, and the radial nodes the extrapolation of
    their neighbours. Held to issue 33's k = 0 p99 target, 1e-4 (measured 2026-12-24: 1.1e-5
    and 1.7e-5 on the two rows, float32 sigma), with no end mismatch."""
    _, cols = dc.load_set()
    m = (cols["regime"] == "static, sky at inf") & np.isin(cols["r_obs"], (20.0, 30.0))
    m &= (cols["k"] == 0) & np.isfinite(cols["radius"]) & (cols["alpha"] > math.pi - 0.15)
    sub = {k: v[m] for k, v in cols.items()}
    per = dc.score(renderers.builtins()["sigma"], sub)["static, sky at inf/k=0"]
    # (a radius read past infinity, u <= 0, is NaN since 2026-12-24: an end mismatch then)
    assert per["rows_scored"] == int(m.sum()) >= 2
    assert per["end_mismatches"] == 0 and per["rel_error"]["max"] <= 1e-4, per
