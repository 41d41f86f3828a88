"""The harness (`python -m benchmarks <command>`, one module per command, listed in
`benchmarks.commands.COMMANDS`), the scene catalogue (`benchmarks/scenes/`), the CI baselines
(`benchmarks/baselines/`) and the `make bench` scripts. Speed goals live here, never in unit
tests.

Public API, imported on first use (this package imports nothing at import, so that a bench
script can set XLA's CPU device count before JAX starts):

- `catalogue(name_or_path=None, *, size=None, width=None, height=None)`: a catalogue scene
  (or TOML file) as an `Entry` (its `frames`, sequence `values` and `hashes`); without a
  name, the whole catalogue as a list of Entries, one per scene (a sequence is one Entry
  with several frames);
- `catalogue_frames(names=None, *, size=None, ...)`: every frame of the catalogue (or of
  the scenes named) as a `scene.Scene`, named as results name it ("fall-crossing[4]");
- `catalogue_names()`: the catalogue's scene names;
- `compare(reference, candidate, *, band=2, scene=None, maps=False)`: the per-pixel
  comparison of two renders, partial results (status + landing) included;
- `benchmarks.renderers`: the renderer interface as types (`Renderer`, `FrameRenderer`,
  `RayRenderer`, `SupportsScenes`, `Configurable`, `Precomputes`: runtime-checkable
  protocols; `RendererResult`: what `render` returns) and its machinery (`load`,
  `check_result`, `render_frame`, `RendererError`, `Declined`)."""

_LAZY = {
    "catalogue": ("_api", "catalogue"),
    "catalogue_frames": ("_api", "catalogue_frames"),
    "catalogue_names": ("harness._catalogue", "names"),
    "compare": ("_api", "compare"),
}


def __getattr__(name):
    if name in _LAZY:
        import importlib

        module, attr = _LAZY[name]
        return getattr(importlib.import_module(f"{__name__}.{module}"), attr)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
