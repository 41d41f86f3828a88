"""How well the reference's truth is known, per frame (issue 17): a sample of pixels (random,
the band at the reference's status edges, and the most-winding ones) traced again through the
mpmath formulation (`reference.pixels_mpmath`), the reference's actual landing error there
beside its certified bound (`RenderResult.uncertainty`, docs/physics.md §13)."""

import numpy as np

import reference
import scene as sc
from scene import Status

from . import _metrics as metrics

SAMPLE = {"random": 48, "edge": 48, "winding": 32}  # pixels per frame, ~1.5 ms each


def sample_pixels(ref, seed: int, band: int = 2, sample=None) -> dict:
    """{kind: flat pixel indices}: random SPHERE pixels, pixels within `band` of the
    reference's own status edges, and the SPHERE pixels of largest |dphi| (deterministic in
    seed)."""
    sample = SAMPLE if sample is None else sample
    st = np.asarray(ref.status)
    on = (st == Status.SPHERE).reshape(-1)
    rng = np.random.default_rng(seed)
    sphere = np.flatnonzero(on)
    edge = np.flatnonzero(metrics.edge_band(st, st, band).reshape(-1) & on)
    dphi = np.abs(np.asarray(ref.dphi)).reshape(-1)
    winding = sphere[np.argsort(-dphi[sphere], kind="stable")][: sample["winding"]]

    def pick(pool, n):
        return np.sort(rng.choice(pool, min(n, pool.size), replace=False)) if pool.size else pool

    return {"random": pick(sphere, sample["random"]), "edge": pick(edge, sample["edge"]),
            "winding": np.sort(winding)}  # fmt: skip


def reference_check(s, ref, seed: int, band: int = 2, sample=None) -> dict:
    """The reference's actual error on the sampled pixels of frame s (its RenderResult ref):
    per kind and over all, the pixels checked, status mismatches against mpmath, the landing
    error's median and max (rad), how many exceed the reference's own bound and the largest
    error/bound."""
    picks = sample_pixels(ref, seed, band, sample)
    idx = np.unique(np.concatenate(list(picks.values()))).astype(np.int64)
    st_m, _, land_m = reference.pixels_mpmath(s, idx)
    st_r = np.asarray(ref.status).reshape(-1)[idx]
    land_r = np.asarray(ref.landing).reshape(-1, 3)[idx]
    unc = getattr(ref, "uncertainty", None)
    bound = None if unc is None else np.asarray(unc).reshape(-1)[idx]
    both = (st_m == Status.SPHERE) & (st_r == Status.SPHERE)
    err = np.where(both, sc.angle_between(land_m, land_r), np.nan)

    def stats(sel):
        e = err[sel & both]
        out = {
            "pixels": int(sel.sum()),
            "status_mismatches": int(np.sum(sel & (st_m != st_r))),
            "median_rad": float(np.median(e)) if e.size else None,
            "max_rad": float(e.max()) if e.size else None,
        }
        if bound is not None:
            b = bound[sel & both]
            out["over_bound"] = int(np.sum(e > b))
            out["max_error_over_bound"] = (
                float(np.max(e / np.maximum(b, 1e-300))) if e.size else None
            )
        return out

    result = {"all": stats(np.ones(idx.size, bool))}
    for kind, pix in picks.items():
        result[kind] = stats(np.isin(idx, pix))
    return result
