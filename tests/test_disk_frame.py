"""The real-time disk frame (issue 33, part 2): `fastpath.display` of disk scenes with the sigma
family, the same crossings as `fastpath.render`, its colour the render's composite of its own
sky sampler, tone mapped."""

import dataclasses
import math

import colour
import jax.numpy as jnp
import numpy as np
import pytest

import diskio
import fastpath
import scene as sc
from fastpath import _disk_frame, _disk_programs, _sigma, _sigma_disk
from scene import Status
from scene import _shift as sh


def _disk_scene(emission="texture", opacity="opaque", shift="doppler", sky_shift="none",
                size=(40, 24)):  # fmt: skip
    """A static observer (canonic) at 12 R, 60 deg from the pole (latitude 30): the direct
    image, the lensed far side and the photon ring's k = 1, 2 in one small frame."""
    data = {
        "observer": {"kind": "canonic", "r": 12.0, "theta_deg": 30.0},
        "sky": {"r_sphere": 2000.0, "texture_width": 64, "shift": sky_shift},
        "camera": {"width": size[0], "height": size[1], "fov_deg": 70.0},
        "disk": {
            "r_inner": 3.0,
            "r_outer": 11.0,
            "emission": emission,
            "opacity": opacity,
            "shift": shift,
        },  # fmt: skip
    }
    if emission == "blackbody":
        data["disk"]["temperature"] = 8000.0
    return sc.from_dict(data, name="disk-frame")


def _channels(rgba):
    rgba = np.asarray(rgba)
    return np.stack([(rgba >> (8 * k)) & 255 for k in range(3)], -1).astype(int)


def test_the_frame_reads_the_renders_crossings():
    """The frame's crossings are `render`'s, number for number: the thin disk's K crossings
    (r, azimuth, hit, g) from the same programs on the same uniforms; the opaque disk's shown
    crossing is the first of them on the disk, with its radius, azimuth and g."""
    s = _disk_scene(opacity="thin")
    res = fastpath.render(s, "sigma")
    cfg = fastpath.resolve("sigma")
    table = fastpath.table_for(s, "sigma")
    sf = _sigma.sigma_uniforms(table, s.observer, s.camera, cfg, s.observer.radial)
    du = _sigma_disk.disk_uniforms(fastpath.disk_table_for(s, "sigma", table=table), s,
                                   jnp.float32)  # fmt: skip
    r, az, g, hit = (np.asarray(a) for a in _disk_frame.frame_crossings(sf, du, False))
    want = [np.asarray(getattr(res, f)) for f in ("disk_radius", "disk_phi", "disk_g",
                                                  "disk_hit")]  # fmt: skip
    for got, w in zip((r, az, g, hit), want, strict=True):
        assert np.array_equal(got, w, equal_nan=got.dtype != bool)
    assert hit[..., 0].sum() > 100 and hit[..., 1].sum() > 5  # the view has both orders
    r1, az1, g1, shown = (np.asarray(a) for a in _disk_frame.frame_crossings(sf, du, True))
    first = np.argmax(want[3], axis=-1)
    assert np.array_equal(shown, want[3].any(-1))
    pick = lambda a: np.take_along_axis(a, first[..., None], -1)[..., 0]  # noqa: E731
    for got, w in zip((r1, az1, g1), want[:3], strict=True):
        assert np.array_equal(got[shown], pick(w)[shown])


def test_the_gathered_later_stencils_are_every_pixels_stencils():
    """The crossings k >= 1 read on the gathered blocks (`_disk_programs.stencils`) are, number
    for number, those of every stencil on every pixel: gathered into room for every block (the
    blocks not holding a ray that reaches phi_0 + pi padded and dropped), by default (a frame
    that does not gather, `gathers`: every pixel's), and into 4 blocks (fewer than the view needs:
    every pixel's stencils instead)."""
    s = _disk_scene(opacity="thin")
    cfg = fastpath.resolve("sigma")
    table = fastpath.table_for(s, "sigma")
    sf = _sigma.sigma_uniforms(table, s.observer, s.camera, cfg, s.observer.radial)
    du = _sigma_disk.disk_uniforms(fastpath.disk_table_for(s, "sigma", table=table), s,
                                   jnp.float32)  # fmt: skip
    pg = _disk_programs.geometry_program(sf, du)
    n_blocks = _disk_programs.n_blocks(pg.xn.size)
    count = int(_disk_programs.first_stencil_program(du, pg, n_blocks)[3])
    assert 4 < count < n_blocks  # all three paths below are taken
    want = _disk_programs.crossings_program(du, pg, *_disk_programs.stencil_program(du, pg))
    for capacity in (n_blocks, None, 4):
        xs, end = _disk_programs.stencils(du, pg, capacity)
        got = _disk_programs.crossings_program(du, pg, xs, end)
        for g, w in zip(got, want, strict=True):
            assert np.array_equal(np.asarray(g), np.asarray(w), equal_nan=g.dtype != bool)
    assert np.asarray(want[2])[..., 1].sum() > 5  # the view has crossings k = 1 on the disk


@pytest.mark.parametrize("opacity", ["opaque", "thin"])
def test_the_emission_on_the_shown_blocks_is_every_pixels(opacity):
    """The shifted texture's emission computed on the blocks that show each crossing
    (`_disk_frame._shown_emission`, room for all of them and for every block) gives the frame
    computed on every pixel, bit for bit."""
    s = _disk_scene(opacity=opacity)
    cfg = fastpath.resolve("sigma")
    table = fastpath.table_for(s, "sigma")
    sf = _sigma.sigma_uniforms(table, s.observer, s.camera, cfg, s.observer.radial)
    du = _sigma_disk.disk_uniforms(fastpath.disk_table_for(s, "sigma", table=table), s,
                                   jnp.float32)  # fmt: skip
    look = _disk_frame.DiskLook.of(s)
    r, az, g, shown = _disk_frame.frame_crossings(sf, du, look.opaque)
    tabs = sc.shift_table("float32"), sc.blackbody_table("float32")
    sky_reading, readings = _disk_frame._reading_program(jnp.zeros((), jnp.float32), *tabs, r,
                                                         g, shown, look, False)  # fmt: skip
    rgba = cfg.display(s, table, fastpath.pack_texture(s.sky.texture))
    counts = [int(c) for c in np.asarray(_disk_programs.blocks_shown(shown))]
    n_blk = _disk_programs.n_blocks(r.shape[0] * r.shape[1])
    assert 0 < counts[0] < n_blk  # blocks shown and not: both kinds are gathered or left

    def frame(caps):
        return np.asarray(_disk_frame._composite_program(rgba, *tabs, r, az, shown, sky_reading,
                                                         readings, look, caps))  # fmt: skip

    want = frame((None,) * len(counts))
    assert np.array_equal(frame(tuple(max(4, c) for c in counts)), want)
    assert np.array_equal(frame((n_blk,) * len(counts)), want)


def _edge_of_pattern(r, az, disk, R):
    """Crossings within 1e-5 of a ring or sector edge of the procedural texture, where the
    frame's float32 pattern and the render's float64 one may pick different sides."""
    ring = (r - float(disk.r_inner)) / R
    sector = np.mod(az, 2 * math.pi) / (2 * math.pi / 16)
    near = lambda v: np.abs(v - np.round(v)) <= 1e-5  # noqa: E731
    return near(ring) | near(sector)


@pytest.mark.parametrize(
    "emission, opacity, shift, sky_shift",
    [
        ("texture", "opaque", "doppler", "none"),
        ("texture", "thin", "none", "doppler"),
        ("blackbody", "opaque", "doppler", "doppler"),
        ("blackbody", "thin", "none", "none"),
    ],
)
def test_the_frame_is_the_tone_mapped_render_of_its_own_sky(emission, opacity, shift, sky_shift):
    """The disk frame against the render's composite (`scene.composite_disk`, the emission at
    exact nodes in float64) over the frame's own sky sampler (the sky-only frame's sRGB8,
    decoded and, with the sky's shift, shifted by the pipeline's g), tone mapped
    (`diskio.tone_map`) and encoded: within one 8-bit level, as the sky's shifted frame is
    (`test_shift`): the frame reads M(g) and the blackbody linearly at 1/256 octave (measured
    against the exact sums on 4e4 ratios in 1/8 to 8, 2026-12-24: M within 2.0e-4 of its
    largest entry, the blackbody within 6.7e-4 of its largest channel, `scene.blackbody_table`:
    at most 0.17 of a level), and its float32 composite, tone map and encoding move a value
    across at most one rounding boundary. Crossings within 1e-5 of an edge of the texture's
    pattern are left out (`_edge_of_pattern`)."""
    s = _disk_scene(emission, opacity, shift, sky_shift)
    got = _channels(fastpath.display(s, "sigma"))
    sky0 = dataclasses.replace(s, disk=None, sky=dataclasses.replace(s.sky, shift="none"))
    lin = colour.cctf_decoding(_channels(fastpath.display(sky0, "sigma")) / 255.0,
                               function="sRGB")  # fmt: skip
    res = fastpath.render(s, "sigma")
    if sky_shift == "doppler":
        on = np.asarray(res.status) == Status.SPHERE
        g = np.asarray(res.g, np.float64)
        lin[on] = np.einsum("nij,nj->ni", sh.shift_matrices(g[on], np), lin[on])
    r, az = (np.asarray(getattr(res, f), np.float64) for f in ("disk_radius", "disk_phi"))
    hit, gd = np.asarray(res.disk_hit), np.asarray(res.disk_g, np.float64)
    n = r.shape[0] * r.shape[1]
    K = r.shape[-1]
    comp = sc.composite_disk(s, lin.reshape(n, 3), r.reshape(n, K), az.reshape(n, K),
                             hit.reshape(n, K), gd.reshape(n, K))  # fmt: skip
    tone = diskio.tone_map(comp.astype(np.float64)).reshape(lin.shape)
    want = np.round(colour.cctf_encoding(tone, function="sRGB") * 255).astype(int)
    keep = ~np.any(hit & _edge_of_pattern(r, az, s.disk, float(s.R)), axis=-1)
    if emission == "blackbody":
        keep = np.ones_like(keep)
    assert hit.any(-1).sum() > 200 and keep.mean() > 0.99
    assert np.abs(got - want)[keep].max() <= 1


def test_a_disk_frame_reuses_its_tables_and_what_declines_it_says_why():
    """`display` takes the sky and disk tables to reuse between frames (the same pixels as
    building them); `disk_table_for` refuses a scene without a disk and the psi family; the
    thesis's frame declines the disk scene with its reason."""
    s = _disk_scene(size=(16, 10))
    table = fastpath.table_for(s, "sigma")
    dtab = fastpath.disk_table_for(s, "sigma", table=table)
    a = np.asarray(fastpath.display(s, "sigma"))
    b = np.asarray(fastpath.display(s, "sigma", table=table, disk_table=dtab))
    assert np.array_equal(a, b)
    with pytest.raises(ValueError, match=r"has no \[disk\]"):
        fastpath.disk_table_for(dataclasses.replace(s, disk=None), "sigma")
    for call in (lambda: fastpath.disk_table_for(s, "thesis"),
                 lambda: fastpath.display(s, "thesis")):  # fmt: skip
        with pytest.raises(ValueError, match=r"has a \[disk\]: .*the thesis's psi table"):
            call()


@pytest.mark.slow
@pytest.mark.parametrize("r_obs,r_sphere", [(0.5, 30.0), (10.0, 1e3), (1e4, np.inf)])
def test_a_disk_tables_rows_do_not_depend_on_the_batch_they_are_computed_in(r_obs, r_sphere):
    """The disk table's rows run at the sky table's node bucket (64 nodes at 512); at exactly
    64 nodes (another compiled program, ~10 s to compile: slow) the table is the same bit for
    bit, as the sky table's (tests/test_fastpath_sigma.py), with its orbits and ends."""
    import jax

    from fastpath._sigma_table import split_scale

    n = 64
    n_far = n // 4 if split_scale(r_obs, 1.0) is not None else 0
    args = tuple(np.asarray(v, np.float64) for v in (r_obs, r_sphere, 1.0))
    a = _sigma_disk._build(*args, n, 4, n_far, 3, 64)
    b = _sigma_disk._build(*args, n, 4, n_far, 3, 64, bucket=n)
    for x, y in zip(jax.tree.leaves(a), jax.tree.leaves(b), strict=True):
        x, y = np.asarray(x), np.asarray(y)
        assert x.shape == y.shape and x.dtype == y.dtype
        assert np.array_equal(x, y, equal_nan=x.dtype.kind == "f")
