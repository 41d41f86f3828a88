"""The public functions of `benchmarks` (its docstring lists them): the catalogue at any size
and the comparison of two renders, partial results included."""

from . import renderers
from .harness import _catalogue as cat
from .harness import _metrics as metrics


def catalogue(name_or_path=None, *, size=None, width=None, height=None):
    """A catalogue scene, or the whole catalogue, at a size.

    **Arguments:**

    - `name_or_path`: a catalogue name (`catalogue_names()`; the disk catalogue's as
      "disk/<name>") or a TOML file, with or without a [disk]; None for the whole (sky)
      catalogue.
    - `size`: (width, height) in pixels, or `width` and `height` apart; None: the scenes' own.

    **Returns:**

    An `Entry` (its `frames`, one `scene.Scene` each, the sequence `values` and the frames'
    `hashes`), or without a name a list of Entries, one per catalogue scene (a sequence is one
    Entry with several frames).

    **Raises:**

    ValueError for an unknown name, a size given both ways, or a size that is not a pair.
    """
    if size is not None:
        if width is not None or height is not None:
            raise ValueError("give size=(width, height) or width/height, not both.")
        try:
            width, height = (int(v) for v in size)
        except (TypeError, ValueError):
            raise ValueError(f"size must be (width, height), got {size!r}.") from None
    if name_or_path is None:
        return [cat.load(n, width=width, height=height) for n in cat.names()]
    return cat.load(name_or_path, width=width, height=height, disk=True)


def catalogue_frames(names=None, *, size=None, width=None, height=None) -> list:
    """Every frame of the catalogue (or of some of its scenes), in catalogue order.

    A scene of one frame gives one, a sequence one per value; each frame's `.name` is how
    results name it ("typical", "fall-crossing[4]").

    **Arguments:**

    - `names`: catalogue names or TOML files (a str for one); None for the whole catalogue.
    - `size`, `width`, `height`: as `catalogue`.

    **Returns:**

    A list of `scene.Scene`.
    """
    if isinstance(names, str):
        names = [names]
    entries = (
        catalogue(size=size, width=width, height=height)
        if names is None
        else [catalogue(n, size=size, width=width, height=height) for n in names]
    )
    return [s for e in entries for s in e.frames]


def compare(reference, candidate, *, band: int = 2, scene=None, maps: bool = False):
    """Per-pixel comparison of a candidate render with a reference render of the same scene
    (`benchmarks.harness._metrics.compare`: angular error statistics overall, near status edges and
    where the reference is well conditioned, the status confusion, CIEDE2000, NMSE, DSSIM).

    Either may be partial: anything with `status` (H, W) and `landing` (H, W, 3), as
    attributes or mapping keys (a renderer's answer, `benchmarks.renderers`). Given `scene`,
    the candidate is checked as the harness checks renderers (`renderers.check_result`:
    RendererError on bad shapes, codes or landings) and a missing colour is sampled from the
    sky; without it, missing colours leave the colour metrics None. The reference's
    uncertainty (`uncertainty`, else estimated from `dphi`, else unknown: every pixel counts as
    ill-conditioned) sets the "conditioned" band.

    **Arguments:**

    - `reference`: the reference's render (`status` (H, W), `landing` (H, W, 3); optionally
      `colour` (H, W, 3), `dphi` (H, W), `uncertainty` (H, W)).
    - `candidate`: the render to judge, the same fields (a renderer's answer).
    - `band`: the width in pixels of the band around status edges (default 2).
    - `scene`: the `scene.Scene` both render, to check the candidate and sample its sky.
    - `maps`: also return the per-pixel maps.

    **Returns:**

    The summary (a dict of the statistics), or `(summary, maps)` when `maps` is True.

    **Raises:**

    ValueError for a result without status or landing; `renderers.RendererError` for a
    candidate the checks refuse (given `scene`).
    """
    ref, cand = _Partial(reference), _Partial(candidate)
    if scene is not None:
        cand = renderers.check_result(scene, candidate)
    summary, m = metrics.compare(ref, cand, band=band)
    return (summary, m) if maps else summary


class _Partial:
    def __init__(self, res):
        def get(k):
            return renderers.result_field(res, k)

        for k in ("status", "landing"):
            if get(k) is None:
                raise ValueError(f"a result needs {k!r} (status (H, W) and landing (H, W, 3)).")
        self.status, self.landing = get("status"), get("landing")
        self.colour, self.dphi, self.uncertainty = get("colour"), get("dphi"), get("uncertainty")
