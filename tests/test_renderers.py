"""The renderer interface (issue 18): renderers named by entry point, module:object or file,
what they return checked with a clear per-frame error, a renderer's own gate, the image
metrics, and the weak-field peer scored identically by the CLI and the Python API."""

import csv
import json
import os
import shutil
import subprocess
import sys
import textwrap

import numpy as np
import pytest

import benchmarks
import scene as sc
from benchmarks import _cli, renderers
from benchmarks.harness import _core, _metrics
from peers.weak_field import renderer as weak
from scene import Status

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

SIZE = "16x9"  # as tests/test_harness.py: the compiled programs are shared
W, H = 16, 9

# A user's renderer module: a good one (weak field, renamed), a perturbed one of the same
# name (its deflection computed with 2 R), and faulty ones.
MODULE = textwrap.dedent(
    """
    import numpy as np
    from peers.weak_field import WeakField

    class Mine(WeakField):
        name = "mine"
        version = "0.3"

    class Perturbed(Mine):  # the classic slip: R where M = R/2 belongs
        def deflection(self, alpha, r_obs, r_sphere, *, observer="canonic", r_start=None,
                       R=1.0):
            return super().deflection(alpha, r_obs, r_sphere, observer=observer, R=2 * R)

    class Faulty:
        name, version = "faulty", "1"
        def render(self, scene):
            h, w = scene.camera.height, scene.camera.width
            if scene.name == "far-1e4":
                raise RuntimeError("boom")
            land = np.zeros((h, w, 3)); land[..., 0] = 1.0
            land[0, 0] = np.nan
            return {"status": np.zeros((h, w), np.int32), "landing": land}

    class Codes:
        name, version = "codes", "1"
        def render(self, scene):
            h, w = scene.camera.height, scene.camera.width
            land = np.zeros((h, w, 3)); land[..., 2] = 1.0
            return {"status": np.full((h, w), 7), "landing": land}

    class Knobbed(Mine):  # a quality knob for sweep: the bending's scale
        knobs = {"scale": [0.5, 0.8]}

        def __init__(self, scale=1.0):
            self.config = {"scale": scale}

        def with_config(self, **fields):
            return Knobbed(**fields)

        def deflection(self, alpha, r_obs, r_sphere, *, observer="canonic", r_start=None,
                       R=1.0):
            s = self.config["scale"]
            return super().deflection(alpha, r_obs, r_sphere, observer=observer, R=s * R)

    good, perturbed, faulty, codes, knobbed = Mine(), Perturbed(), Faulty(), Codes(), Knobbed()
    def factory():
        return Mine()
    not_a_renderer = object()
    """
)


@pytest.fixture(scope="module")
def user_module(tmp_path_factory):
    d = tmp_path_factory.mktemp("user")
    p = d / "myrenderer.py"
    p.write_text(MODULE)
    return str(p)


def _run(capsys, *argv):
    rc = _cli.main([*argv, "--no-progress"])
    out = capsys.readouterr()
    return rc, out.out, out.err


def test_every_named_configuration_is_an_entry_point_of_the_installed_suite():
    """A named configuration is registered in pyproject.toml's renderer group (README, "Where
    new work goes": the fourth place a new family touches), as the object
    `benchmarks.renderers:<name with _ for ->`, which is that configuration's FastRenderer."""
    import tomllib

    import fastpath

    with open(os.path.join(os.path.dirname(os.path.dirname(__file__)), "pyproject.toml"),
              "rb") as f:  # fmt: skip
        group = tomllib.load(f)["project"]["entry-points"][renderers.GROUP]
    built_in = {n: v for n, v in group.items() if v.startswith("benchmarks.renderers:")}
    assert set(built_in) == set(fastpath.configurations())
    for name, value in built_in.items():
        obj = getattr(renderers, value.partition(":")[2])
        assert obj.name == name and obj.config == fastpath.resolve(name), name


def test_renderers_are_found_by_entry_point_module_and_file(user_module):
    r = renderers.load("sigma")
    assert isinstance(r, renderers.FastRenderer) and r.config.table == "sigma"
    assert renderers.load("weak-field") is weak  # the peer, registered in pyproject.toml
    assert renderers.load("peers.weak_field:renderer") is weak
    assert renderers.load(f"{user_module}:good").name == "mine"
    assert renderers.load(f"{user_module}:factory").version == "0.3"  # called once
    assert renderers.resolve(["sigma"], ["sigma.grading=1"])["sigma"].config.grading == 1


def test_set_works_on_the_families_as_before():
    """--set on a family's own field, on a field under its former name (FastConfig's `frame`,
    now `standard_frame`), and on `table` (another family, from the former record's fields);
    a field another family holds is refused naming that family."""
    import fastpath

    got = renderers.resolve(["thesis"], ["thesis.frame=thesis"])["thesis"].config
    assert got == fastpath.configurations()["thesis-frame"]
    got = renderers.resolve(["thesis"], ["thesis.table=sigma"])["thesis"].config
    assert got == fastpath.FastConfig(table="sigma")  # thesis's table_size, as before
    assert isinstance(got, fastpath.SigmaConfig) and got.table_size == 2000
    # a family that holds few fields takes those it holds and leaves the rest, as the former
    # record's unused fields were left (sigma's 2048 samples once refused the switch)
    got = renderers.resolve(["sigma-f64"], ["sigma-f64.table=exact"])["sigma-f64"].config
    assert got == fastpath.ExactConfig(dtype="float64")
    got = renderers.resolve(["sigma"], ["sigma.table=psi"])["sigma"].config
    assert isinstance(got, fastpath.PsiConfig) and (got.table_size, got.dtype) == (2048, "float32")
    with pytest.raises(ValueError, match="table must be one of"):
        renderers.resolve(["sigma"], ["sigma.table=grid"])
    with pytest.raises(ValueError, match="has no field 'interp'"):
        renderers.resolve(["thesis"], ["thesis.interp=cubic"])


@pytest.mark.parametrize(
    "spec, expect",
    [
        ("nope", "unknown renderer 'nope'"),
        ("peers.weak_field:missing", "has no attribute 'missing'"),
        ("no_such_module_xyz:obj", "importing 'no_such_module_xyz' failed"),
        ("/no/such/file.py:obj", "no file"),
        ("{mod}:not_a_renderer", "name must be a non-empty str"),
        ("peers.weak_field:", "expected package.module:object"),
    ],
)
def test_bad_renderer_specs_name_the_problem(user_module, spec, expect):
    with pytest.raises(ValueError, match=expect):
        renderers.load(spec.format(mod=user_module))


def _scene(name="far-1e4"):
    return benchmarks.catalogue(name, size=(W, H)).frames[0]


@pytest.mark.parametrize(
    "bad, expect",
    [
        ({"status": np.zeros((H, W + 1), np.int32)}, "'status' has shape"),
        ({"status": np.full((H, W), 9)}, "unknown code"),
        ({"landing": np.full((H, W, 3), np.nan)}, "finite unit vector"),
        ({"landing": np.full((H, W, 3), 2.0)}, "finite unit vector"),
        ({"colour": np.zeros((H, W, 4))}, "'colour' has shape"),
        ({"status": None}, "no 'status'"),
        ({"g": np.zeros((H, W))}, r"'g' \(nu_observed / nu_emitted\) must be finite and > 0"),
        ({"g": np.ones((H, 1))}, "'g' has shape"),
        ({"magnification": np.full((H, W), np.inf)}, "'magnification' must be finite where"),
        ({"magnification": np.ones((1, W))}, "'magnification' has shape"),
    ],
)
def test_check_result_says_what_is_wrong(bad, expect):
    s = _scene()
    good = weak.render(s)
    with pytest.raises(renderers.RendererError, match=expect):
        renderers.check_result(s, {**good, **bad})


def test_check_result_samples_the_colour_and_keeps_the_landing():
    s = _scene()
    got = renderers.check_result(s, weak.render(s))
    on = np.asarray(got.status) == Status.SPHERE
    want = np.asarray(sc.sample(s.sky.texture, got.landing))
    np.testing.assert_array_equal(got.colour[on], want[on].astype(np.float32))
    assert np.all(got.colour[~on] == 0)


def test_a_builtin_builds_its_table_once_a_frame(monkeypatch):
    """`render_frame` asks `supports` and then `render`: a built-in hands the table the first
    built to the second (bit for bit the frame of a table of its own), for that scene object
    and that render only."""
    import fastpath

    real, calls = fastpath.SigmaConfig.make_table, []
    monkeypatch.setattr(fastpath.SigmaConfig, "make_table",
                        lambda *a, **k: calls.append(1) or real(*a, **k))  # fmt: skip
    s = _scene()
    rend = renderers.builtins()["sigma"]
    res, refused, err = renderers.render_frame(rend, s)
    assert (refused, err, len(calls)) == (None, None, 1)
    own = fastpath.render(s, "sigma")
    for k in ("status", "landing", "colour"):
        np.testing.assert_array_equal(np.asarray(getattr(res, k)), np.asarray(getattr(own, k)))
    assert rend.supports(s) is True and len(calls) == 3
    rend.render(_scene())  # an equal scene, but another object: its own table
    assert len(calls) == 4
    rend.render(s)  # the table went with the render it was built for
    assert len(calls) == 5


@pytest.mark.slow  # ~31 s here; make test keeps the test of declining and raising above
def test_a_failing_renderer_gets_per_frame_errors_and_the_run_goes_on(
    capsys, tmp_path, user_module
):
    out = str(tmp_path / "c")
    rc, printed, _ = _run(
        capsys, "compare", "far-1e4", "asymptotic", "typical", "--size", SIZE,
        "--renderer", f"{user_module}:faulty", "--renderer", "weak-field", "--out", out,
    )  # fmt: skip
    assert rc == 0
    with open(os.path.join(out, "compare.json")) as f:
        res = {(r["frame"], r["config_name"]): r for r in json.load(f)["results"]}
    assert "RuntimeError: boom" in res[("far-1e4", "faulty")]["error"]
    assert "finite unit vector" in res[("asymptotic", "faulty")]["error"]
    assert res[("typical", "weak-field")]["refused"].startswith("weak field: the observer")
    assert res[("far-1e4", "weak-field")]["summary"]["pixels"] == W * H
    assert "ERROR" in printed and "not supported, weak field" in printed
    with open(os.path.join(out, "compare.csv")) as f:
        header = f.readline().strip().split(",")
    assert {"renderer_version", "error", "nmse_R", "dssim_G"} <= set(header)


def test_the_cli_and_the_python_api_score_alike(capsys, tmp_path):
    """--renderer and benchmarks.compare on the same frames give the same statistics."""
    out = str(tmp_path / "c")
    rc, _, _ = _run(
        capsys, "compare", "far-1e4", "asymptotic", "--size", SIZE,
        "--renderer", "weak-field", "--out", out,
    )  # fmt: skip
    assert rc == 0
    with open(os.path.join(out, "compare.json")) as f:
        cli = {r["frame"]: r["summary"] for r in json.load(f)["results"]}
    for name in ("far-1e4", "asymptotic"):
        e = benchmarks.catalogue(name, size=(W, H))
        s, h = e.frames[0], e.hashes[0]
        ref = _core.reference_result(s, h, cache_dir=os.path.join(out, "reference-cache"))
        api = benchmarks.compare(ref, weak.render(s), scene=s)
        api = json.loads(json.dumps(api))  # as stored
        cli[name].pop("reference_check")
        assert api == cli[name]
    # partial results without a scene: no colours, so no colour metrics
    part = benchmarks.compare(ref, weak.render(s))
    assert part["delta_e_2000"] is None and part["image"] is None
    assert part["error_rad"] == api["error_rad"]


def test_a_renderers_own_gate_fails_when_it_is_perturbed(capsys, tmp_path, user_module):
    base = str(tmp_path / "baselines")
    common = ["far-1e4", "asymptotic", "--size", SIZE, "--baselines", base]
    # written one scene at a time: an update of a subset joins the baseline, the frames it
    # does not name stay as they were
    for scene_ in ("far-1e4", "asymptotic"):
        rc, _, _ = _run(
            capsys, "regress", scene_, "--size", SIZE, "--baselines", base, "--renderer",
            f"{user_module}:good", "--update", "--out", str(tmp_path / "u"),
        )  # fmt: skip
        assert rc == 0
        with open(os.path.join(base, "mine.json")) as f:
            doc = json.load(f)
        if scene_ == "far-1e4":
            first = doc["frames"]["far-1e4"]
    assert doc["renderer"] == {"name": "mine", "version": "0.3", "config": None}
    assert sorted(doc["frames"]) == ["asymptotic", "far-1e4"]
    assert doc["frames"]["far-1e4"] == first
    assert [u["frames"] for u in doc["updates"]] == [["asymptotic"]]
    rc, _, err = _run(
        capsys, "regress", *common, "--renderer", f"{user_module}:good", "--out",
        str(tmp_path / "g"),
    )  # fmt: skip
    assert rc == 0, err
    rc, _, err = _run(
        capsys, "regress", *common, "--renderer", f"{user_module}:perturbed", "--out",
        str(tmp_path / "p"),
    )  # fmt: skip
    # 2 R doubles the bending (0.3 -> 0.6 rad at b ~ 6 R): errors far beyond the gate's 2-10 %
    assert rc == 1 and "scene 'far-1e4', config 'mine': metric error median grew" in err
    rc, _, err = _run(capsys, "regress", "far-1e4", "--renderer", f"{user_module}:good")
    assert rc == 2 and "--baselines DIR" in err


def test_out_is_checked_before_any_work(capsys, tmp_path):
    f = tmp_path / "file"
    f.write_text("x")
    for out, why in ((str(f), "a file, not a folder"), (str(f / "sub"), "cannot write there")):
        rc, _, err = _run(capsys, "compare", "typical", "--out", out)
        assert rc == 2 and why in err and repr(out) in err
    from reference.__main__ import main as ref_main

    assert ref_main(["render", "--out", str(f / "sub")]) == 2
    assert "cannot write there" in capsys.readouterr().err


def test_image_metrics_closed_forms():
    rng = np.random.default_rng(3)
    a = rng.uniform(0.1, 1.0, (20, 30, 3))
    assert _metrics.nmse(a, a).tolist() == [0.0, 0.0, 0.0]
    assert np.allclose(_metrics.dssim(a, a), 0.0, atol=1e-15)  # SSIM(x, x) = 1 (rounding)
    # a scaled image: NMSE = (1 - k)^2 exactly in real arithmetic (float64: ~1e-16 relative)
    np.testing.assert_allclose(_metrics.nmse(a, 0.7 * a), (0.3**2,) * 3, rtol=1e-13)
    # constant images x = p, y = q: no variance, SSIM = (2pq + c1) / (p^2 + q^2 + c1) with
    # c1 = (K1 L)^2, L = p (the reference's maximum); the Gaussian filter of a constant is that
    # constant to a few ulp
    p, q = 0.8, 0.5
    c1 = (_metrics.SSIM_K1 * p) ** 2
    want = (1 - (2 * p * q + c1) / (p * p + q * q + c1)) / 2
    got = _metrics.dssim(np.full((12, 12, 1), p), np.full((12, 12, 1), q))
    np.testing.assert_allclose(got, [want], rtol=1e-12)


def _answer(folder, rend, exr_frames=()):
    """Answer an exported folder with an in-process renderer, as an outside renderer would:
    answer.npz (float64), answer.exr (float32, with the camera's dir.* channels) for the
    frames in exr_frames, unsupported.txt where it declines."""
    import diskio
    from benchmarks.commands import _file_route

    for _e, _i, s, _h in _file_route.scored_frames(folder):
        d = os.path.join(folder, _core.file_stem(s.name))
        ok = rend.supports(s)
        if ok is not True:
            with open(os.path.join(d, "unsupported.txt"), "w") as f:
                f.write(ok)
            continue
        a = rend.render(s)
        if s.name in exr_frames:
            with np.load(os.path.join(d, "rays.npz")) as z:
                dirs = z["dir"]
            img = np.concatenate([a["status"][..., None], a["landing"], dirs], axis=-1)
            names = ("status", "landing.x", "landing.y", "landing.z", "dir.x", "dir.y", "dir.z")
            diskio.write_image(
                os.path.join(d, "answer.exr"), img.astype(np.float32), channels=names
            )
        else:
            np.savez(os.path.join(d, "answer.npz"), **a)


def test_export_then_score_equals_compare(capsys, tmp_path):
    """The file route scores as --renderer does: identical statistics from float64 answers,
    within float32's rounding from EXR ones; the camera is checked first."""
    ex, out = str(tmp_path / "ex"), str(tmp_path / "c")
    frames = ["far-1e4", "asymptotic", "typical"]
    rc, _, _ = _run(capsys, "export", ex, *frames, "--size", SIZE)
    assert rc == 0
    with open(os.path.join(ex, "far-1e4", "camera.json")) as f:
        cam = json.load(f)
    assert cam["tetrad"]["rows"] == ["u", "e_right", "e_up", "e_forward"]
    assert "row 0 = top" in cam["camera"]["pixel_centre"] and cam["sky"]["r_sphere"] == "inf"
    import diskio

    img, names, _ = diskio.read_image(os.path.join(ex, "asymptotic", "rays.exr"))
    assert {"alpha", "dir.x", "dir.y", "dir.z"} <= set(names) and img.shape == (H, W, 7)
    _answer(ex, weak, exr_frames=("far-1e4",))
    rc, _, _ = _run(capsys, "score", ex, "--name", "weak-field", "--version", "1.0", "--out", out)
    assert rc == 0
    rc, _, _ = _run(capsys, "compare", *frames, "--size", SIZE, "--renderer", "weak-field",
                    "--out", str(tmp_path / "cmp"))  # fmt: skip
    assert rc == 0

    def load(p):
        with open(p) as f:
            return {r["frame"]: r for r in json.load(f)["results"]}

    files, direct = (
        load(os.path.join(out, "score.json")),
        load(str(tmp_path / "cmp" / "compare.json")),
    )
    assert files["typical"]["refused"] == direct["typical"]["refused"]
    assert files["asymptotic"]["summary"] == direct["asymptotic"]["summary"]  # npz: float64
    a, b = files["far-1e4"]["summary"], direct["far-1e4"]["summary"]
    assert a["confusion"] == b["confusion"]
    # float32 landing components: 6e-8 relative each, so the angle moves by < 2e-7 rad
    for k in ("median", "p99", "max"):
        assert abs(a["error_rad"]["all"][k] - b["error_rad"]["all"][k]) < 2e-7
    # a camera with a half-pixel shift is refused before any geodesic is judged
    d = os.path.join(ex, "far-1e4")
    with np.load(os.path.join(d, "rays.npz")) as z:
        dirs = np.roll(z["dir"], 1, axis=1)
    img, names, _ = diskio.read_image(os.path.join(d, "answer.exr"))
    img[..., [names.index(f"dir.{c}") for c in "xyz"]] = dirs
    diskio.write_image(os.path.join(d, "answer.exr"), img, channels=tuple(names))
    rc, printed, err = _run(capsys, "score", ex, "--name", "weak-field", "--out",
                            str(tmp_path / "s2"))  # fmt: skip
    assert rc == 1 and "score: 1 of" in err and "far-1e4" in err  # a rejected frame fails
    msg = load(str(tmp_path / "s2" / "score.json"))["far-1e4"]["error"]
    # the file route's own failure, named with its file; no "render() raised"
    assert msg.startswith("answer rejected: ") and "far-1e4/answer.exr: camera mismatch" in msg
    assert "render() raised" not in msg and "check the pixel centres" in printed


class _Elliptic:
    """The elliptic reference as a renderer of the interface."""

    name, version = "elliptic-reference", "1"

    def deflection(self, alpha, r_obs, r_sphere, *, observer, r_start, R):
        import reference

        return reference.deflection(alpha, r_obs, r_sphere, observer=observer,
                                    r_start=r_start, R=R)  # fmt: skip


@pytest.mark.shipped
@pytest.mark.parametrize("name", ["rays-v1", "rays-v2"])
def test_the_shipped_conformance_sets_and_the_reference_on_them(name):
    """Each set's checksum, regimes and fates; and the elliptic reference, computed here, meets
    the "reference" tier on every regime against the answers shipped in the set (exact, from
    mpmath): its error within 1e-10 rad plus its certified bound on each ray, which holds on
    any CPU (the bound covers the rounding of any correct float64 evaluation, docs/physics.md
    §13), and no status differs where the set's bound says the fate is certain."""
    from benchmarks.commands import _conformance as cf

    manifest, cols = cf.load_set(name=name)
    assert manifest["name"] == name and manifest["rays"] == cols["alpha"].size >= 2000
    v1 = {"far", "photon sphere", "horizon", "interior", "grazing", "turning point", "ordinary"}
    want = v1 if name == "rays-v1" else v1 | {"static, sky at inf", "edge ulps"}
    assert set(manifest["regimes"]) == want
    assert all(manifest["fates"][s.name] > 0 for s in Status if s != Status.MAX_STEPS)
    if name == "rays-v2":
        static = cols["regime"] == "static, sky at inf"
        assert set(cols["observer"][static]) == {"canonic"}
        assert np.all(np.isinf(cols["r_sphere"][static]))
        assert {3.0, 6.0, 15.0, 30.0} <= set(cols["r_obs"][static].tolist())
        # the rays whose fate float64 may decide are flagged (bound inf) in the set
        assert np.sum(~np.isfinite(cols["uncertainty_rad"][cols["regime"] == "edge ulps"])) > 0
    per = cf.score(_Elliptic(), cols)
    assert all(r["tier"] == "reference" for r in per.values()), {
        k: (r["status_mismatches"], r["error_rad"]["max"]) for k, r in per.items()
    }


def test_conformance_set_is_checksummed_and_scores_renderers(capsys, tmp_path):
    from benchmarks.commands import _conformance as cf

    # a tampered set is refused
    d = tmp_path / "set"
    d.mkdir()
    for f in ("rays-v1.csv", "rays-v1.json"):
        shutil.copyfile(os.path.join(cf.SET_DIR, f), d / f)
    text = (d / "rays-v1.csv").read_text().replace(",100.0,", ",100.5,", 1)
    (d / "rays-v1.csv").write_text(text)
    with pytest.raises(ValueError, match="does not match its manifest"):
        cf.load_set(str(d), name="rays-v1")
    with pytest.raises(ValueError, match="unknown conformance set 'rays-v9'"):
        cf.load_set(name="rays-v9")
    with pytest.raises(ValueError, match="rays-v1 is frozen"):
        cf.write_set(name="rays-v1")
    # the CLI: the weak field misses the table tier where it runs, declines where it cannot;
    # one line per regime, the declined calls grouped by reason in full in the CSV
    out = str(tmp_path / "conf")
    rc, printed, err = _run(capsys, "conformance", "--renderer", "weak-field", "--require",
                            "table", "--out", out)  # fmt: skip
    assert rc == 1 and "NONCONFORMING weak-field far" in err
    assert "conformance set rays-v2 (2875 rays" in printed
    lines = [ln for ln in printed.splitlines() if ln.startswith("weak-field")]
    assert len(lines) == 9 and max(len(ln) for ln in lines) < 220, lines
    assert (
        "photon sphere        450 rays  not supported: weak field: observers at r >= 10 R only "
        "(+2 more reasons)" in printed
    )
    with open(os.path.join(out, "conformance.csv")) as f:
        rows = {r["regime"]: r for r in csv.DictReader(f)}
    ps = rows["photon sphere"]
    assert ps["rays_declined"] == "450" and ps["declined_calls"] == "3"
    assert ps["declined"] == (
        "weak field: observers at r >= 10 R only [1 call]; weak-field: canonic observers "
        "only, got 'fall' [1 call]; weak-field: canonic observers only, got 'rain' [1 call]"
    )
    with open(os.path.join(out, "conformance.json")) as f:
        reg = json.load(f)["renderers"]["weak-field"]["regimes"]["photon sphere"]
    assert sum(len(v) for v in reg["declined"].values()) == 3  # reason -> the calls' labels
    rc, printed, _ = _run(capsys, "conformance", "--renderer", "weak-field", "--rays", "rays-v1",
                          "--out", str(tmp_path / "c1"))  # fmt: skip
    assert rc == 0 and "conformance set rays-v1 (2064 rays" in printed
    rc, _, err = _run(capsys, "conformance", "--renderer", "weak-field", "--require", "gold")
    assert rc == 2 and "--require must be one of" in err


def test_declining_is_declined_and_any_other_exception_an_error(capsys, tmp_path):
    """`Declined` from deflection declines the call's rays (the rest is scored); a plain
    ValueError is an ERROR that says how to decline; from render, Declined is "not
    supported", another exception an error."""
    from benchmarks.commands import _conformance as cf

    class Picky:
        name, version = "picky", "1"

        def __init__(self, exc):
            self.exc = exc

        def deflection(self, alpha, r_obs, r_sphere, *, observer, r_start, R):
            if observer != "canonic":
                raise self.exc("canonic observers only")
            import reference

            return reference.deflection(alpha, r_obs, r_sphere, R=R)

        def render(self, scene):
            raise self.exc("no frames today")

    _, cols = cf.load_set(name="rays-v1")
    per = cf.score(Picky(renderers.Declined), cols)
    hz = per["horizon"]
    assert hz["declined"] == {"canonic observers only": [
        "fall, r_sphere 50 outside the observer, inside the horizon",
        "fall, r_sphere 50 outside the observer, outside the horizon",
        "rain, r_sphere 50 outside the observer, inside the horizon",
        "rain, r_sphere 50 outside the observer, outside the horizon",
    ]} and hz["rays_taken"] > 0 and not hz["errors"] and hz["tier"] == "reference"  # fmt: skip
    per = cf.score(Picky(ValueError), cols)
    assert not per["horizon"]["declined"] and per["horizon"]["tier"] is None
    assert "ValueError: canonic observers only (to decline a scene or rays, raise " \
        "benchmarks.renderers.Declined)" in per["horizon"]["errors"][0]  # fmt: skip
    s = benchmarks.catalogue("typical", size=(8, 4)).frames[0]
    assert renderers.render_frame(Picky(renderers.Declined), s) == (None, "no frames today", None)
    res, refused, err = renderers.render_frame(Picky(ValueError), s)
    assert res is None and refused is None and "raise benchmarks.renderers.Declined" in err


def test_sweep_takes_a_renderers_knobs(capsys, tmp_path, user_module):
    out = str(tmp_path / "sw")
    rc, printed, err = _run(
        capsys, "sweep", "--scene", "asymptotic", "--size", SIZE, "--repeats", "1",
        "--factors", "root", "--renderer", f"{user_module}:knobbed", "--out", out,
    )  # fmt: skip
    assert rc == 0, err
    with open(os.path.join(out, "sweep.json")) as f:
        pts = {p["label"]: p for p in json.load(f)["points"]}
    assert {"mine", "mine-scale=0.5", "mine-scale=0.8"} <= set(pts)
    assert pts["mine-scale=0.8"]["config"]["config"] == {"scale": 0.8}
    # each knob value is its own render: three different error medians, each timed
    med = {k: pts[k]["summary"]["error_rad"]["all"]["median"] for k in pts if k.startswith("mine")}
    assert len(set(med.values())) == 3, med
    assert all(pts[k]["timing"]["frame_ms"] > 0 for k in med)


def test_the_interface_is_a_type_the_builtins_and_peers_satisfy():
    """`benchmarks.renderers`' protocols hold at run time: every built-in is a frame and a ray
    renderer that declines scenes and takes --set; the peers are what their docs say; an
    object without render or deflection is neither, and `load` refuses it."""
    from peers import bruneton, weak_field

    for rend in renderers.builtins().values():
        for proto in (renderers.FrameRenderer, renderers.RayRenderer,
                      renderers.DiskRayRenderer, renderers.SupportsScenes,
                      renderers.Configurable):  # fmt: skip
            assert isinstance(rend, proto), (rend.name, proto)
    assert isinstance(weak_field.renderer, renderers.FrameRenderer)
    assert isinstance(weak_field.renderer, renderers.RayRenderer)
    assert isinstance(bruneton.renderer, renderers.FrameRenderer)

    class NameOnly:
        name, version = "name-only", "1"

    assert isinstance(NameOnly(), renderers.Renderer)
    assert not isinstance(NameOnly(), renderers.FrameRenderer)
    assert not isinstance(NameOnly(), renderers.RayRenderer)
    assert not isinstance(NameOnly(), renderers.DiskRayRenderer)
    with pytest.raises(ValueError, match="neither render"):
        renderers.validate(NameOnly(), "name-only")


def test_a_type_checker_accepts_a_conforming_renderer_and_names_what_is_missing(tmp_path):
    """mypy, on a user's file written from the README: a class with name, version, render and
    deflection is a FrameRenderer and a RayRenderer; one without render is refused at the
    assignment, naming the missing member (and nothing else in the file is an error)."""
    user = tmp_path / "user_renderer.py"
    user.write_text(
        "import numpy as np\n"
        "from benchmarks.renderers import FrameRenderer, RayRenderer, RendererResult\n\n"
        "class Mine:\n"
        "    name = 'mine'\n"
        "    version = '1.0'\n\n"
        "    def render(self, scene) -> RendererResult:\n"
        "        h, w = scene.camera.height, scene.camera.width\n"
        "        return RendererResult(status=np.zeros((h, w), np.int32),\n"
        "                              landing=np.zeros((h, w, 3)))\n\n"
        "    def deflection(self, alpha, r_obs, r_sphere, *, observer='canonic', r_start=None,\n"
        "                   R=1.0):\n"
        "        return np.zeros(np.shape(alpha), np.int32), np.zeros(np.shape(alpha))\n\n"
        "class NoRender:\n"
        "    name = 'bad'\n"
        "    version = '1.0'\n\n"
        "ok: FrameRenderer = Mine()\n"
        "rays: RayRenderer = Mine()\n"
        "bad: FrameRenderer = NoRender()\n"
    )
    env = dict(os.environ, MYPYPATH=ROOT)
    run = subprocess.run(
        [sys.executable, "-m", "mypy", "--follow-imports=silent", "--ignore-missing-imports",
         "--no-error-summary", "--cache-dir", str(tmp_path / "cache"), str(user)],
        capture_output=True, text=True, env=env, cwd=tmp_path,
    )  # fmt: skip
    errors = [ln for ln in run.stdout.splitlines() if ": error:" in ln]
    assert len(errors) == 1 and "user_renderer.py:23:" in errors[0], run.stdout + run.stderr
    assert '"NoRender"' in errors[0] and "render" in run.stdout, run.stdout
