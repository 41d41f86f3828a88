"""`render SCENE [--renderer reference|fast|M:O] [--config C]`: every frame of a catalogue scene or
TOML file, each written as the files of a render (`diskio.write_render`) under
<out>/<frame file stem>/."""

import os
import time

import diskio
import reference

from .. import renderers
from ..harness import _core as hz


def run(args) -> int:
    entries = hz.catalogue_entries([args.scene], args.size)
    rend = None
    if args.renderer != "reference":
        spec = args.config if args.renderer == "fast" else args.renderer
        (rend,) = renderers.resolve([spec], args.set).values()
    prov = diskio.provenance()
    for e, _i, s, hsh in hz.frames(entries):
        t0 = time.perf_counter()
        error = None
        if rend is None:
            res = reference.render(s, progress=args.progress)
            label, refused, ident = "reference", None, "reference"
        else:
            label, ident = rend.name, renderers.identity(rend)
            res, refused, error = renderers.render_frame(rend, s)
        dt = time.perf_counter() - t0
        d = os.path.join(args.out, hz.file_stem(s.name))
        info = {
            "scene": e.name,
            "frame": s.name,
            "scene_hash": hsh,
            "renderer": ident,
            "config_name": label,
            "seconds_including_compile": dt,
            "refused": refused,
            "error": error,
            "provenance": prov,
            "format_version": hz.FORMAT_VERSION,
        }
        diskio.write_render(d, res, info)
        what = f"ERROR {error}" if error else (f"not supported, {refused}" if refused else "")
        print(f"{s.name}: {label} {what or res.counts()} ({dt:.1f} s) -> {d}")
    return 0
