"""What a fast-path pipeline provides: one record per kind of table (FastConfig.table), which
`_render` dispatches to. A new variant is a new module that builds one `Pipeline` and one entry
in `_render.PIPELINES`; nothing else compares configuration strings to choose it."""

import dataclasses
from collections.abc import Callable


@dataclasses.dataclass(frozen=True)
class Pipeline:
    """The functions of one pipeline (cfg: a FastConfig; table: what make_table returned).

    refusal(observer, cfg) -> str | None: why the pipeline declines an observer, before any
        table is built (None: it accepts);
    make_table(r_obs, r_sphere, R, cfg) -> table, or None for a pipeline without one;
    table_refusal(table, cfg, observer) -> str | None: why it declines once the table is
        known (the float16 limits of a sigma table);
    render(scene, cfg, table) -> (status, landing, colour, dphi), per pixel;
    deflection(observer, d, r_sphere, cfg, table) -> (status, dphi) of unit rest-space
        directions d (n, 3) (right, up, forward);
    frame(scene, cfg, table, texture) -> (height, width) uint32 RGBA8, the real-time shader,
        or None where there is none;
    texel_words(scene, cfg, table, texture) -> (k, w): the frame's per-pixel texel index and
        weights word (None with frame);
    coordinate(scene, cfg, table) -> the continuous table coordinate per pixel, or None;
    ratio(scene, cfg, table) -> the frequency ratio g per pixel (height, width) in the
        pipeline's dtype, read where the status is SPHERE (`_shift`; called only for a sky
        with shift = "doppler");
    footprint(scene, cfg, table) -> (status, landing, colour, dphi, magnification) with the
        sky filtered over each pixel's footprint (FastConfig.footprint = "aniso"), or None
        where the pipeline has no footprint."""

    name: str
    refusal: Callable
    make_table: Callable | None
    table_refusal: Callable
    render: Callable
    deflection: Callable
    frame: Callable | None
    texel_words: Callable | None
    coordinate: Callable | None
    ratio: Callable
    footprint: Callable | None = None


def accepts(*args) -> None:
    """A `Pipeline.refusal` or `table_refusal` for pipelines that decline nothing."""
    return None
