"""Bad input, systematically (issue 6): every scene field, every CLI flag that takes a value,
every public API argument; textures missing, unreadable, corrupt and wrongly shaped; unknown
scene names; baselines written by an incompatible version. Each is refused before any
computation with a message naming the field (or flag, or argument), the value and the rule.
No case here renders anything."""

import json
import math

import numpy as np
import pytest

import fastpath
import reference
import scene as sc
from benchmarks import _cli
from benchmarks.commands import _regress as rg
from benchmarks.harness import _catalogue as cat

# ------------------------------------------------------------------ scene files, every field
BASE = {
    "spacetime": {"R": 1.0},
    "sky": {"r_sphere": 20.0, "texture_width": 16},
    "camera": {
        "width": 4,
        "height": 3,
        "fov_deg": 60.0,
        "yaw_deg": 0.0,
        "pitch_deg": 0.0,
        "roll_deg": 0.0,
    },
}
OBSERVERS = {
    "canonic": {"kind": "canonic", "r": 4.0, "theta_deg": 0.0, "phi_deg": 0.0},
    "rain": {"kind": "rain", "r": 4.0, "theta_deg": 0.0, "phi_deg": 0.0},
    "fall": {"kind": "fall", "r": 4.0, "r_start": 8.0, "theta_deg": 0.0, "phi_deg": 0.0},
    "orbit": {
        "kind": "orbit",
        "r": 6.0,
        "r_turn": 6.0,
        "L": math.sqrt(0.5 * 36.0 / 4.5),
        "psi_deg": 0.0,
        "zeta_deg": 0.0,
        "outgoing": False,
    },
    "generic": {
        "kind": "generic",
        "r": 4.0,
        "theta_deg": 0.0,
        "phi_deg": 0.0,
        "u": [1.0 / math.sqrt(0.75), 0.0, 0.0, 0.0],
    },
}


def _data(kind="canonic", **over):
    d = {k: dict(v) for k, v in BASE.items()}
    d["observer"] = dict(OBSERVERS[kind])
    for sec, fields in over.items():
        d[sec].update(fields)
    return d


def _fields():
    """(kind, section, key) for every field of every section and observer kind."""
    out = [("canonic", sec, k) for sec, fields in BASE.items() for k in fields]
    for kind, fields in OBSERVERS.items():
        out += [(kind, "observer", k) for k in fields if k != "kind"]
    return out


def test_the_base_scenes_are_valid():
    """The fixtures themselves load, so every refusal below is the bad field's doing."""
    for kind in OBSERVERS:
        sc.from_dict(_data(kind))


@pytest.mark.parametrize("kind, section, key", _fields())
def test_every_scene_field_refuses_a_wrong_type(kind, section, key):
    """A string where a number (or a bool, or a list) belongs: the message names the field
    and the value."""
    with pytest.raises(ValueError) as e:
        sc.from_dict(_data(kind, **{section: {key: "banana"}}))
    msg = str(e.value)
    assert f"{section}.{key}" in msg and "banana" in msg, msg


@pytest.mark.parametrize(
    "kind, over, field, rule",
    [
        ("canonic", {"spacetime": {"R": 0.0}}, "spacetime.R", "> 0"),
        ("canonic", {"spacetime": {"R": math.inf}}, "spacetime.R", "finite"),
        ("canonic", {"sky": {"r_sphere": 0.5}}, "sky.r_sphere", "> R"),
        ("canonic", {"sky": {"r_sphere": math.nan}}, "sky.r_sphere", "finite or inf"),
        ("canonic", {"sky": {"texture_width": 7}}, "sky.texture_width", "even integer >= 4"),
        ("canonic", {"sky": {"texture_width": 2}}, "sky.texture_width", "even integer >= 4"),
        ("canonic", {"sky": {"texture": 3}}, "sky.texture", "file path"),
        ("canonic", {"sky": {"shift": "redshift"}}, "sky.shift", "one of ['none', 'doppler']"),
        ("canonic", {"sky": {"shift": True}}, "sky.shift", "one of"),
        ("canonic", {"sky": {"spectrum": "mallett2019"}}, "sky.spectrum", "only to sky.shift"),
        (
            "canonic",
            {"sky": {"shift": "doppler", "spectrum": "rgb"}},
            "sky.spectrum",
            "one of ['mallett2019']",
        ),
        ("canonic", {"camera": {"width": 0}}, "width", ">= 1"),
        ("canonic", {"camera": {"height": -2}}, "height", ">= 1"),
        ("canonic", {"camera": {"width": 3.5}}, "camera.width", "integer"),
        ("canonic", {"camera": {"fov_deg": 0.0}}, "fov_deg", "(0, 180)"),
        ("canonic", {"camera": {"fov_deg": 180.0}}, "fov_deg", "(0, 180)"),
        ("canonic", {"camera": {"yaw_deg": math.inf}}, "camera.yaw_deg", "finite"),
        ("canonic", {"camera": {"pitch_deg": math.nan}}, "camera.pitch_deg", "finite"),
        ("canonic", {"camera": {"roll_deg": math.inf}}, "camera.roll_deg", "finite"),
        ("canonic", {"observer": {"r": 0.0}}, "observer.r", "> 0"),
        ("canonic", {"observer": {"r": 1.0}}, "horizon", "r = R"),
        ("canonic", {"observer": {"theta_deg": 91.0}}, "observer.theta", "[-pi/2, pi/2]"),
        ("canonic", {"observer": {"phi_deg": math.inf}}, "observer.phi_deg", "finite"),
        ("canonic", {"observer": {"kind": "warp"}}, "observer.kind", "one of"),
        ("canonic", {"observer": {"r_start": 8.0}}, "observer.r_start", "do not apply"),
        ("fall", {"observer": {"r_start": 2.0}}, "r_start", ""),
        ("orbit", {"observer": {"r_turn": 0.5}}, "r_turn", ""),
        ("orbit", {"observer": {"outgoing": 1}}, "observer.outgoing", "true or false"),
        ("generic", {"observer": {"u": [1.0, 0.0, 0.0]}}, "observer.u", "4 numbers"),
        ("generic", {"observer": {"u": [1.0, 0.0, 0.0, 0.0]}}, "4-velocity", "unit timelike"),
        (
            "generic",
            {"observer": {"u": [-1.0 / math.sqrt(0.75), 0.0, 0.0, 0.0]}},
            "4-velocity",
            "future-pointing",
        ),
    ],
)
def test_every_scene_rule_is_named(kind, over, field, rule):
    with pytest.raises(ValueError) as e:
        sc.from_dict(_data(kind, **over))
    msg = str(e.value)
    assert field in msg and rule in msg, msg


def test_scene_structure_errors(tmp_path):
    with pytest.raises(ValueError, match="unknown scene field"):
        sc.from_dict({**_data(), "colour": {}})
    with pytest.raises(ValueError, match=r"\[camera\] must be a table"):
        sc.from_dict({**_data(), "camera": 3})
    with pytest.raises(ValueError, match="observer.r is required"):
        sc.from_dict({**_data(), "observer": {"kind": "rain"}})
    with pytest.raises(ValueError, match="name must be a string"):
        sc.from_dict({**_data(), "name": 3})
    with pytest.raises(ValueError, match="scene file not found"):
        sc.load(str(tmp_path / "missing.toml"))
    (tmp_path / "bad.toml").write_text("[camera\nwidth = 3")
    with pytest.raises(ValueError, match="not valid TOML"):
        sc.load(str(tmp_path / "bad.toml"))


def test_every_problem_of_a_scene_file_is_reported_at_once(tmp_path):
    # Seven independent mistakes in one file: one error lists all seven (issue 18, part 9),
    # so a user fixes the file in one edit, not seven runs.
    (tmp_path / "bad.toml").write_text(
        "colour = 1\n[sky]\nr_sphere = 0.5\ntexture_width = 7\n"
        '[observer]\nkind = "fall"\nr = "four"\n'
        "[camera]\nwidth = 0\nfov_deg = 200\nyaw = 3\n"
    )
    with pytest.raises(sc.SceneError) as e:
        sc.load(str(tmp_path / "bad.toml"))
    want = [
        "unknown scene field(s) ['colour']",
        "camera.yaw",
        "sky.r_sphere must be > R",
        "sky.texture_width must be an even integer",
        "observer.r must be a number",
        "observer.r_start is required",
        "camera.width must be an integer >= 1",
        "camera.fov_deg must lie in (0, 180)",
    ]
    assert len(e.value.problems) == len(want), e.value.problems
    for w in want:
        assert w in str(e.value), (w, str(e.value))
    assert isinstance(e.value, ValueError)  # callers that catch ValueError keep working


def test_a_sequence_reports_each_problem_once_with_its_frames(tmp_path):
    (tmp_path / "seq.toml").write_text(
        '[observer]\nkind = "canonic"\n[camera]\nwidth = 2.5\n'
        '[sequence]\nfield = "observer.r"\nvalues = [3.0, -2.0]\n'
    )
    with pytest.raises(sc.SceneError) as e:
        cat.load(str(tmp_path / "seq.toml"))
    msg = str(e.value)
    assert "camera.width must be an integer, got 2.5. (seq[0], seq[1])" in msg, msg
    assert "observer.r must be finite and > 0, got r=-2.0. (seq[1])" in msg, msg
    assert len(e.value.problems) == 2, e.value.problems


# ------------------------------------------------------------------------------ textures
def _tex_scene(tmp_path, name):
    d = _data()
    d["sky"] = {"r_sphere": 20.0, "texture": name}
    return sc.from_dict(d, base_dir=str(tmp_path))


def test_texture_missing_unreadable_corrupt_and_wrongly_shaped(tmp_path):
    from diskio import write_image

    with pytest.raises(ValueError, match="sky.texture: no such file"):
        _tex_scene(tmp_path, "nope.exr")
    (tmp_path / "adir.exr").mkdir()  # exists, cannot be read as a file
    with pytest.raises(ValueError, match="sky.texture"):
        _tex_scene(tmp_path, "adir.exr")
    (tmp_path / "corrupt.png").write_bytes(b"\x89PNG\r\n\x1a\nthis is not a png")
    with pytest.raises(ValueError, match="sky.texture: (OpenImageIO cannot read|could not)"):
        _tex_scene(tmp_path, "corrupt.png")
    (tmp_path / "empty.exr").write_bytes(b"")
    with pytest.raises(ValueError, match="sky.texture"):
        _tex_scene(tmp_path, "empty.exr")
    write_image(str(tmp_path / "line.exr"), np.zeros((1, 8, 3), np.float32))
    with pytest.raises(ValueError, match="1x1|8x1.*at least 2x2"):
        _tex_scene(tmp_path, "line.exr")
    nan = np.zeros((4, 8, 3), np.float32)
    nan[1, 2, 0] = np.nan
    write_image(str(tmp_path / "nan.exr"), nan)
    with pytest.raises(ValueError, match="NaN or Inf texels"):
        _tex_scene(tmp_path, "nan.exr")
    with pytest.raises(ValueError, match="texture_width applies only"):
        d = _data()
        d["sky"] = {"r_sphere": 20.0, "texture": "x.exr", "texture_width": 16}
        sc.from_dict(d, base_dir=str(tmp_path))


# ------------------------------------------------------------------------- catalogue names
def test_unknown_scene_names():
    with pytest.raises(ValueError, match="unknown scene 'nope'.*catalogue: asymptotic"):
        cat.load("nope")
    with pytest.raises(ValueError, match="unknown scene 'typical.tom'"):
        cat.load("typical.tom")


# ------------------------------------------------------------------------------- CLI flags
def _cli_err(capsys, *argv):
    with pytest.raises(SystemExit) as e:
        _cli.main(list(argv))
    return e.value.code, capsys.readouterr().err


@pytest.mark.parametrize(
    "argv, expect",
    [
        (["compare", "--size", "16by9"], "WIDTHxHEIGHT"),
        (["compare", "--size", "0x9"], "size must be positive, got '0x9'"),
        (["sweep", "--repeats", "0"], "--repeats: must be an integer >= 1, got '0'"),
        (["sweep", "--timing-size", "axb"], "WIDTHxHEIGHT"),
        (["horizon", "--max-k", "-1"], "--max-k: must be an integer >= 1, got '-1'"),
        (["horizon", "--frames", "x"], "--frames: must be an integer >= 1, got 'x'"),
        (["horizon", "--trajectory-size", "1x"], "WIDTHxHEIGHT"),
        (["timing", "--repeats", "0"], "--repeats: must be an integer >= 1, got '0'"),
        (["timing", "--cpu-devices", "0"], "--cpu-devices: must be an integer >= 1, got '0'"),
        (["geodesics", "--r-obs", "four"], "invalid float"),
        (["frobnicate"], "invalid choice"),
    ],
)
def test_cli_flags_refused_by_the_parser(capsys, argv, expect):
    code, err = _cli_err(capsys, *argv)
    assert code == 2 and expect in err, err


@pytest.mark.parametrize(
    "argv, expect",
    [
        (["compare", "nope"], "unknown scene 'nope'"),
        (["compare", "typical", "--config", "nope"], "unknown renderer 'nope'"),
        (["compare", "typical", "--set", "thesis.bogus=1"], "no field 'bogus'"),
        (["compare", "typical", "--set", "thesis.table_size=abc"], "not a valid int"),
        (["compare", "typical", "--set", "thesis.table_size=1"], "table_size must be"),
        (["compare", "typical", "--set", "table_size=1"], "NAME.FIELD=VALUE"),
        (["render", "typical", "--renderer", "gpu"], "unknown renderer 'gpu'"),
        (["compare", "typical", "--renderer", "peers.weak_field:nope"], "no attribute 'nope'"),
        (["compare", "typical", "--band", "-1"], "band width"),
        (["sweep", "--factors", "bogus"], "bogus"),
        (["sweep", "--scene", "nope"], "unknown scene 'nope'"),
        (["geodesics", "--r-sphere", "0.5"], "--r-sphere must be > R = 1"),
        (["geodesics", "--r-obs", "0.5"], "--r-obs must be > R = 1"),
        (["geodesics", "--psi-deg", "200"], "--psi-deg values must lie in (0, 180)"),
        (["geodesics", "--max-phi-pi", "0"], "--max-phi-pi must lie in (0, 100]"),
        (["regress", "nope"], "nope"),
        (["cone", "--config", "sigma"], "cone measures the thesis's psi-table"),
        (["cone", "--size", "10"], "--size must be an odd integer >= 9"),
        (["drift", "--dtau", "0"], "--dtau must lie in (0, 1]"),
        (["drift", "--config", "nope"], "unknown fast-path configuration 'nope'"),
    ],
)
def test_cli_values_refused_with_exit_2(capsys, tmp_path, argv, expect):
    rc = _cli.main(argv + ["--out", str(tmp_path)] if argv[0] != "regress" else argv)
    err = capsys.readouterr().err
    assert rc == 2 and expect in err, err


def test_reference_cli_bad_input(capsys, tmp_path):
    from reference.__main__ import main

    for argv, expect in (
        (["render", str(tmp_path / "missing.toml")], "scene file not found"),
        (["render", "--width", "0"], "camera.width must be an integer >= 1, got 0"),
        (["render", "--rtol", "1.0"], "rtol"),
    ):
        try:
            rc = main(argv + ["--out", str(tmp_path)])
        except SystemExit as e:
            rc = e.code
        err = capsys.readouterr().err
        assert rc == 2 and expect in err, (argv, err)


# ------------------------------------------------------------------------- API arguments
@pytest.mark.parametrize(
    "family, field, value, rule",
    [
        ("psi", "table_size", 1, "integer >= 2"),
        ("psi", "table_size", True, "integer >= 2"),
        ("psi", "step", 0.0, "(0, pi/4]"),
        ("psi", "step", 1, "(0, pi/4]"),
        ("psi", "scheme", "euler", "one of"),
        ("psi", "root", "bisect", "one of"),
        ("psi", "newton_iters", 0, "[1, 50]"),
        ("psi", "max_phi", 1e9, "(step, 100 pi]"),
        ("psi", "dtype", "bfloat16", "one of"),
        ("psi", "tilt", "none", "'thesis' or 'exact'"),
        ("psi", "arithmetic", "simd", "one of"),
        ("psi", "storage", "r8", "one of"),
        ("psi", "filtering", "4bit", "one of"),
        ("psi", "addressing", "corners", "one of"),
        ("psi", "standard_frame", "lab", "one of"),
        ("sigma", "table_size", 1, "integer >= 2"),
        ("sigma", "dtype", "bfloat16", "one of"),
        ("sigma", "interp", "quintic", "one of"),
        ("sigma", "grading", 3, "one of"),
        ("sigma", "footprint", "iso", "one of"),
        ("sigma", "probes", 0, "[1, 32]"),
        ("exact", "dtype", "bfloat16", "one of"),
    ],
)
def test_fast_config_fields(family, field, value, rule):
    """Each family's class validates its own fields, named with the value and the rule; the
    former record's constructor (`FastConfig(table=..., **fields)`) reaches the same rules."""
    cls = {"psi": fastpath.PsiConfig, "sigma": fastpath.SigmaConfig, "exact": fastpath.ExactConfig}
    for make in (lambda: cls[family](**{field: value}),
                 lambda: fastpath.FastConfig(table=family, **{field: value})):  # fmt: skip
        with pytest.raises(ValueError) as e:
            make()
        msg = str(e.value)
        assert field in msg and rule in msg and repr(value) in msg, msg


@pytest.mark.parametrize(
    "fields, rule",
    [
        ({"table": "grid"}, "one of"),
        ({"colour": 1}, "no field"),
        ({"frame": "lab"}, "one of"),  # the former name of standard_frame
        ({"table": "sigma", "arithmetic": "polar"}, "psi table"),
        ({"table": "sigma", "step": 0.1}, "has no step"),
        ({"table": "psi", "interp": "cubic"}, "applies to sigma tables"),
        ({"table": "exact", "footprint": "aniso"}, "takes footprint='none'"),
    ],
)
def test_fast_config_fields_of_another_family_are_refused(fields, rule):
    """A field another family holds is refused unless at its former default (where it never
    changed a number), with the family and the rule; so is an unknown field."""
    with pytest.raises(ValueError) as e:
        fastpath.FastConfig(**fields)
    assert rule in str(e.value), str(e.value)
    with pytest.raises(ValueError) as e:
        fastpath.configurations()["thesis"].replace(interp="cubic")
    assert "no field 'interp'" in str(e.value) and "sigma" in str(e.value), str(e.value)


@pytest.mark.parametrize(
    "field, value, rule",
    [
        ("formulation", "newton", "one of"),
        ("solver", "euler", "one of"),
        ("rtol", 1e-20, "[1e-15, 1e-2]"),
        ("atol", 1, "[1e-15, 1e-2]"),
        ("max_steps", 8, "integer >= 16"),
        ("chunk", 0, "integer >= 1"),
        ("far_factor", 10.0, ">= 1e3"),
    ],
)
def test_reference_config_fields(field, value, rule):
    with pytest.raises(ValueError) as e:
        reference.ReferenceConfig(**{field: value})
    msg = str(e.value)
    assert field in msg and rule in msg, msg


def test_api_arguments():
    s = sc.default()
    with pytest.raises(ValueError, match="unknown fast-path configuration 'nope'"):
        fastpath.render(s, "nope")
    with pytest.raises(ValueError, match="display\\(\\) is the real-time shader"):
        fastpath.display(s, "exact")
    with pytest.raises(ValueError, match="no table coordinate"):
        fastpath.table_coordinate(s, "exact")
    with pytest.raises(ValueError, match=r"alpha must lie in \[0, pi\]"):
        fastpath.deflection(4.0, 4.0, 50.0)
    with pytest.raises(ValueError, match="r_sphere must be > R"):
        fastpath.deflection(0.5, 4.0, 0.5, config="sigma")
    with pytest.raises(ValueError, match="observer must be one of"):
        fastpath.deflection(0.5, 4.0, 50.0, observer="orbit")
    with pytest.raises(ValueError, match="observer must be one of"):
        reference.deflection(0.5, 4.0, 50.0, observer="orbit")
    with pytest.raises(ValueError, match="R must be finite and > 0"):
        reference.deflection(0.5, 4.0, 50.0, R=-1.0)
    with pytest.raises(ValueError, match="r = R"):
        fastpath.render(sc.Scene(s.spacetime, sc.rain(1.0), s.sky, s.camera, name="x"), "thesis")
    with pytest.raises(ValueError, match="float16 cannot resolve the shadow"):
        far = sc.from_dict(_data(observer={"r": 1e4}))
        fastpath.render(far, "sigma-f16")


# ---------------------------------------------------------------------------- baselines
def test_incompatible_and_corrupt_baselines(tmp_path):
    p = tmp_path / "b.json"
    with pytest.raises(ValueError, match="no baseline .* --update"):
        rg.load_baseline(str(p))
    p.write_text("{not json")
    with pytest.raises(ValueError, match="unreadable or not JSON"):
        rg.load_baseline(str(p))
    p.write_text(json.dumps({"format_version": 1, "config": {}, "size": [1, 1], "frames": {}}))
    with pytest.raises(ValueError, match="format_version 1.*incompatible version"):
        rg.load_baseline(str(p))
    p.write_text(json.dumps({"format_version": rg.hz.FORMAT_VERSION, "config": {}}))
    with pytest.raises(ValueError, match="lacks the field 'size'"):
        rg.load_baseline(str(p))
