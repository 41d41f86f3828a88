"""The harness judges disk images by crossing order (issue 34, part 1): `compare disk/<name>`
reports per order k the radius and azimuth errors by band, the pixels on the disk in one
render only, the crossing-order confusion, g on the disk and each order's flux; renderers
return the crossings through the interface (`RendererResult.disk_*`), checked."""

import csv
import json
import math
import os

import numpy as np
import pytest

import scene as sc
from benchmarks import _cli, renderers
from benchmarks.harness import _catalogue as cat
from benchmarks.harness._disk_metrics import disk_compare, order_flux, visible_order

SIZE = (48, 27)  # tests/test_disk.py's default camera: its compiled programs are these
# CIE Y of linear sRGB (ITU-R BT.709 primaries, D65): the row of the standard's matrix
Y_ROW = np.array([0.2126, 0.7152, 0.0722])


def _scene(name="static-10"):
    return cat.load(f"disk/{name}", width=SIZE[0], height=SIZE[1], disk=True).frames[0]


def _crossings(s, seed=0):
    """A synthetic set of crossings on the scene's camera (radii across the disk, some ended,
    azimuths anywhere, g near 1), as a reference result's disk fields."""
    rng = np.random.default_rng(seed)
    H, W, K = s.camera.height, s.camera.width, int(s.disk.max_order) + 1
    r = rng.uniform(2.0, 25.0, (H, W, K))
    r[rng.random((H, W, K)) < 0.2] = np.nan
    az = rng.uniform(-math.pi, math.pi, (H, W, K))
    hit = np.isfinite(r) & (r >= float(s.disk.r_inner)) & (r <= float(s.disk.r_outer))
    g = np.where(hit, rng.uniform(0.7, 1.3, (H, W, K)), 0.0)
    return sc.RenderResult(status=np.zeros((H, W), np.int32), landing=np.zeros((H, W, 3)),
                           colour=None, dphi=None, impact=None, steps=None, null_residual=None,
                           ang_mom_residual=None, disk_radius=r, disk_phi=az, disk_hit=hit,
                           disk_g=g)  # fmt: skip


def _with(res, **fields):
    return sc.RenderResult(**{**{k: getattr(res, k) for k in res.__dataclass_fields__}, **fields})


def test_disk_metrics_measure_what_was_changed():
    """Against crossings changed in known ways, the metrics give the change: radii scaled by
    1 + 1e-3 on order 0 give |dr|/r = 1e-3 there (to rounding: 4 ulps of 1) and 0 elsewhere;
    azimuths turned by 0.01 rad give 0.01 (folded into [0, pi]; a turn by 2 pi + 0.01 too);
    order 0 taken off n pixels whose visible order was 0 moves them to their next order in
    the confusion (row k=0, column their next visible order), and takes their luminance (CIE
    Y of the scene's emission, BT.709's Y row) from order 0's flux; an unchanged render gives
    0 everywhere."""
    s = _scene()
    ref = _crossings(s)
    same, _ = disk_compare(s, ref, ref)
    assert same["order_mismatch"] == 0 and all(
        o["hit_mismatch"] == 0 and o["flux_rel"] == 0.0 and o["radius_rel"]["all"]["max"] == 0.0
        for o in same["orders"].values()
    )
    r = np.array(ref.disk_radius)
    r[..., 0] *= 1.0 + 1e-3
    got, maps = disk_compare(s, ref, _with(ref, disk_radius=r))
    o0 = got["orders"]["0"]["radius_rel"]["all"]
    assert abs(o0["median"] - 1e-3) <= 4 * 2.2e-16 and abs(o0["max"] - 1e-3) <= 4 * 2.2e-16
    assert got["orders"]["1"]["radius_rel"]["all"]["max"] == 0
    assert np.allclose(maps["disk_radius_rel_k0"][ref.disk_hit[..., 0]], 1e-3, rtol=0, atol=1e-15)
    for turn in (0.01, 2 * math.pi + 0.01):
        got, _ = disk_compare(s, ref, _with(ref, disk_phi=np.asarray(ref.disk_phi) + turn))
        az = got["orders"]["0"]["azimuth_rad"]["all"]
        assert abs(az["max"] - 0.01) <= 1e-12 and abs(az["median"] - 0.01) <= 1e-12, turn
    vis = visible_order(ref.disk_hit)
    take = np.argwhere(vis == 0)[:7]
    hit = np.array(ref.disk_hit)
    hit[take[:, 0], take[:, 1], 0] = False
    got, _ = disk_compare(s, ref, _with(ref, disk_hit=hit))
    nxt = visible_order(hit)[take[:, 0], take[:, 1]]
    cm = np.array(got["order_confusion"])
    assert got["order_mismatch"] == 7 and got["orders"]["0"]["hit_mismatch"] == 7
    for j in set(nxt.tolist()):
        assert cm[1, j + 1] == int(np.sum(nxt == j))
    em = sc.disk_emission(s, ref.disk_radius[take[:, 0], take[:, 1], 0],
                          ref.disk_phi[take[:, 0], take[:, 1], 0],
                          ref.disk_g[take[:, 0], take[:, 1], 0])  # fmt: skip
    lost = float(np.sum(np.asarray(em) @ Y_ROW))
    f_ref = order_flux(s, ref)[0]
    # colour-science's sRGB Y row equals BT.709's to its 4 printed digits (1e-4 relative)
    assert abs(got["orders"]["0"]["flux_fast"] - (f_ref - lost)) <= 1e-4 * f_ref


def test_a_renderers_disk_fields_are_checked():
    """`check_result` takes the crossings (H, W, K), derives the hits from the disk's radii
    when absent, composites the colour from them when the renderer gives none, and refuses a
    wrong shape, a radius <= 0 and a g <= 0 on the disk, naming the field."""
    s = _scene()
    ref = _crossings(s)
    H, W = s.camera.height, s.camera.width
    base = {"status": np.zeros((H, W), np.int32), "landing": np.tile([1.0, 0, 0], (H, W, 1))}
    res = renderers.check_result(s, dict(base, disk_radius=ref.disk_radius,
                                         disk_phi=ref.disk_phi))  # fmt: skip
    assert np.array_equal(res.disk_hit, ref.disk_hit) and res.disk_g is None
    assert not np.array_equal(res.colour, renderers.check_result(s, base).colour)
    bad = [
        ({"disk_radius": ref.disk_radius[..., :1], "disk_phi": ref.disk_phi}, "disk_radius"),
        ({"disk_radius": -ref.disk_radius, "disk_phi": ref.disk_phi}, "> 0 or NaN"),
        ({"disk_radius": ref.disk_radius}, "no 'disk_phi'"),
        ({"disk_radius": ref.disk_radius, "disk_phi": ref.disk_phi, "disk_g": -ref.disk_g},
         "disk_g"),
    ]  # fmt: skip
    for extra, msg in bad:
        with pytest.raises(renderers.RendererError, match=msg):
            renderers.check_result(s, dict(base, **extra))


class ColourOnly:
    """The sigma renderer's colour and sky, without its crossings (a renderer that returns
    only the picture)."""

    name, version = "colour-only", "1"

    def render(self, scene):
        res = renderers.builtins()["sigma"].render(scene)
        return {"status": res.status, "landing": res.landing, "colour": res.colour}


colour_only = ColourOnly()


def test_compare_judges_a_disk_scene_by_crossing_order(capsys, tmp_path):
    """`compare disk/static-10`: per order the columns the README lists; "exact" (the elliptic
    solution per pixel) within 1e-10 of the reference's radii (tests/test_disk.py's bound for
    it: rounding of two constructions of one ray) with no order mismatch; sigma within issue
    33's k = 0 targets (median <= 1e-6, p99 <= 1e-4); a renderer of colour only gets its disk
    image scored and no crossing columns; the error map gains the disk's channels."""
    out = str(tmp_path / "cmp")
    rc = _cli.main(["compare", "disk/static-10", "--size", f"{SIZE[0]}x{SIZE[1]}", "--config",
                    "sigma", "--config", "exact", "--renderer", f"{__file__}:colour_only",
                    "--out", out, "--no-progress"])  # fmt: skip
    printed = capsys.readouterr().out
    assert rc == 0 and "disk, by crossing order k:" in printed
    with open(os.path.join(out, "compare.csv")) as f:
        rows = {r["config"]: r for r in csv.DictReader(f)}
    ex, sg, co = rows["exact"], rows["sigma"], rows["colour-only"]
    for k in range(3):
        for col in ("hit_mismatch", "radius_rel_all_median", "radius_rel_edge_p99",
                    "azimuth_interior_max", "g_rel_all_p99", "flux_rel"):  # fmt: skip
            assert f"disk_k{k}_{col}" in ex, col
    assert ex["disk_order_mismatch"] == "0" and float(ex["disk_k0_radius_rel_all_max"]) <= 1e-10
    # the disk image's own dE2000 and NMSE / DSSIM columns, for colour-only's too (its
    # crossings' columns empty)
    for col in ("disk_dE2000_p99", "disk_nmse_G", "disk_dssim_R"):
        assert ex[col] != "" and co[col] != "", col
    assert float(sg["disk_k0_radius_rel_all_median"]) <= 1e-6
    assert float(sg["disk_k0_radius_rel_all_p99"]) <= 1e-4
    assert not co.get("disk_order_mismatch") and not co.get("disk_k0_hit_mismatch")
    with open(os.path.join(out, "compare.json")) as f:
        res = {r["config_name"]: r for r in json.load(f)["results"]}
    assert res["colour-only"]["summary"]["disk"]["orders"] is None
    d = res["exact"]["summary"]["disk"]
    assert d["order_names"] == ["none", "k=0", "k=1", "k=2"] and len(d["order_confusion"]) == 4
    import diskio

    _, chans, _ = diskio.read_image(os.path.join(out, "maps", "exact", "disk-static-10.exr"))
    assert {"disk_order_mismatch", "disk_radius_rel_k0", "disk_radius_rel_k2"} <= set(chans)


def test_the_file_route_takes_a_disk_renderers_crossings(capsys, tmp_path):
    """`export` states the disk in camera.json; answers with crossings (answer.npz arrays, or
    answer.exr channels disk_radius.k<k>, ...) and no colour are scored by crossing order as
    in the process: "exact"'s crossings written to files give its compare numbers (float64
    in npz: the same radius error; float32 channels in EXR: |dr|/r within float32's rounding,
    2^-24 relative, of them); a missing order's channel is named."""
    import fastpath

    folder = tmp_path / "exp"
    size = f"{SIZE[0]}x{SIZE[1]}"
    assert _cli.main(["export", str(folder), "disk/static-10", "disk/face-on", "--size", size,
                      "--no-progress"]) == 0  # fmt: skip
    with open(folder / "disk-static-10" / "camera.json") as f:  # the frame "disk/static-10"
        cam = json.load(f)
    assert cam["disk"]["max_order"] == 2 and "disk_radius" in cam["disk"]["answer.npz"]
    import diskio

    for name, kind in (("static-10", "npz"), ("face-on", "exr")):
        s = _scene(name)
        res = fastpath.render(s, "exact")
        keys = ("status", "landing", "disk_radius", "disk_phi", "disk_hit", "disk_g")
        fields = {k: np.asarray(getattr(res, k)) for k in keys}
        d = folder / f"disk-{name}"
        if kind == "npz":
            np.savez(d / "answer.npz", **fields)
            continue
        chans = [fields["status"].astype(np.float32)] + [
            fields["landing"][..., c] for c in range(3)
        ]
        names = ["status", "landing.x", "landing.y", "landing.z"]
        for f in ("disk_radius", "disk_phi", "disk_g", "disk_hit"):
            for k in range(3):
                chans.append(fields[f][..., k].astype(np.float32))
                names.append(f"{f}.k{k}")
        img = np.stack(chans, axis=-1).astype(np.float32)
        diskio.write_image(str(d / "answer.exr"), img, channels=tuple(names))
    out = str(tmp_path / "score")
    rc = _cli.main(["score", str(folder), "--name", "files-exact", "--out", out, "--no-progress"])
    got = capsys.readouterr()
    printed = got.out
    assert rc == 0 and "disk, by crossing order k:" in printed, got.err
    with open(os.path.join(out, "score.csv")) as f:
        rows = {r["frame"]: r for r in csv.DictReader(f)}
    npz, exr = rows["disk/static-10"], rows["disk/face-on"]
    assert npz["disk_order_mismatch"] == "0" and float(npz["disk_k0_radius_rel_all_max"]) <= 1e-10
    assert exr["disk_order_mismatch"] == "0" and float(exr["disk_k0_radius_rel_all_max"]) <= 2**-23
    # a missing order's channel is named with its file
    img, names, _ = diskio.read_image(str(folder / "disk-face-on" / "answer.exr"))
    keep = [i for i, n in enumerate(names) if n != "disk_radius.k2"]
    diskio.write_image(str(folder / "disk-face-on" / "answer.exr"), img[..., keep],
                       channels=tuple(names[i] for i in keep))  # fmt: skip
    rc = _cli.main(["score", str(folder), "--name", "files-exact", "--out", out, "--no-progress"])
    printed = capsys.readouterr().out
    assert rc == 1 and "['disk_radius.k2'] missing" in printed, printed


@pytest.mark.slow  # ~80-160 s here (three sigma points timed, the reference's bound); test-all
def test_sweep_on_a_disk_scene_scores_each_point_by_order(tmp_path, capsys):
    """sweep --scene disk/<name>: every sigma point carries the disk's summary by order and
    the (time, |dr|/r p99 at k = 0) front is among them; the thesis's base point, whose table
    has no radius along the ray, is recorded with that reason and stays off every front."""
    size = f"{SIZE[0]}x{SIZE[1]}"
    out = tmp_path / "sw"
    rc = _cli.main(["sweep", "--scene", "disk/static-10", "--factors", "grading", "--size", size,
                    "--timing-size", size, "--repeats", "1", "--out", str(out),
                    "--no-progress"])  # fmt: skip
    printed = capsys.readouterr().out
    assert rc == 0 and "not supported" in printed and "disk k=0 |dr|/r p99" in printed
    with open(out / "sweep.json") as f:
        doc = json.load(f)
    pts = {p["label"]: p for p in doc["points"]}
    assert set(pts) == {"thesis", "sigma", "sigma-grading=1", "sigma-grading=2"}
    assert "no radius along the ray" in pts["thesis"]["refused"]
    assert pts["thesis"]["summary"] is None and not pts["thesis"]["pareto_disk_p99"]
    for label in ("sigma", "sigma-grading=1", "sigma-grading=2"):
        o = pts[label]["summary"]["disk"]["orders"]["0"]
        assert o["hits_reference"] > 0 and o["radius_rel"]["all"]["p99"] is not None
    assert doc["pareto_disk_p99"] and set(doc["pareto_disk_p99"]) <= set(pts) - {"thesis"}


@pytest.mark.slow  # ~40-70 s here (15 frames, three renderers); test-all
def test_horizon_judges_disk_frames_by_crossing_order(capsys, tmp_path):
    """`horizon --disk`: at r = R(1 +- 0.1), for static and falling observers (and the
    raindrop at r = R), a disk (3-20 R) 10 deg below the observer is in every frame, and each
    frame is judged by crossing order: "exact" within 1e-10 of the reference's radii with no
    order mismatch (the bound of the compare test above: two constructions of one ray), sigma
    within issue 33's k = 0 p99 target (1e-4) on every frame, inside the horizon too; the
    thesis declines each frame naming the disk."""
    out = str(tmp_path / "hzd")
    rc = _cli.main(["horizon", "--disk", "--size", f"{SIZE[0]}x{SIZE[1]}", "--max-k", "1",
                    "--config", "sigma", "--config", "exact", "--config", "thesis",
                    "--out", out, "--no-progress"])  # fmt: skip
    printed = capsys.readouterr().out
    assert rc == 0 and "k0 |dr|/r median" in printed
    with open(os.path.join(out, "horizon-disk.json")) as f:
        doc = json.load(f)
    assert doc["disk"]["theta_deg"] == 10.0 and "shadow_trajectory" not in doc
    pts = {(p["observer"], p["r_over_R_minus_1"], p["config_name"]): p for p in doc["points"]}
    points = [("canonic", 0.1), ("canonic", -0.1), ("rain", 0.1), ("rain", -0.1), ("rain", 0.0)]
    for obs, x in points:
        assert "disk" in pts[(obs, x, "thesis")]["refused"]
        ex = pts[(obs, x, "exact")]["summary"]["disk"]
        sg = pts[(obs, x, "sigma")]["summary"]["disk"]
        assert ex["order_mismatch"] == 0, (obs, x)
        assert ex["orders"]["0"]["radius_rel"]["all"]["max"] <= 1e-10, (obs, x)
        assert sg["orders"]["0"]["radius_rel"]["all"]["p99"] <= 1e-4, (obs, x)
    with open(os.path.join(out, "horizon-disk.csv")) as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == 3 * len(points) and "disk_k1_radius_rel_all_median" in rows[0]
