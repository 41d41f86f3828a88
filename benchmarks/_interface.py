"""The renderer interface as types (issue 32), public in `benchmarks.renderers`: the
runtime-checkable protocols a renderer satisfies (`Renderer`, `FrameRenderer`,
`RayRenderer`; the optional `SupportsScenes`, `Configurable`, `Precomputes`), the typed
record `RendererResult` its `render` returns, and the exceptions of the interface
(`Declined`, `RendererError`)."""

import dataclasses
import typing

import numpy as np


@dataclasses.dataclass(frozen=True)
class RendererResult:
    """What a renderer's `render(scene)` returns, as a typed record (any object with these
    attributes, or a mapping with these keys, is read the same way: `check_result`). H, W:
    the scene's camera height and width.

    **Fields:**
    - `status`: (H, W) integer `scene.Status` codes;
    - `landing`: (H, W, 3) unit vectors, global Cartesian as `reference.render`'s, read where
      status is SPHERE;
    - `colour`: optional (H, W, 3) linear sRGB (else the harness samples the sky at landing);
    - `dphi`: optional (H, W) swept angle (rad);
    - `g`: optional (H, W) frequency ratio nu_observed / nu_emitted, finite and > 0 where
      SPHERE, scored where the sky has shift = "doppler";
    - `magnification`: optional (H, W) signed lensing magnification, finite where SPHERE."""

    status: np.ndarray
    landing: np.ndarray
    colour: np.ndarray | None = None
    dphi: np.ndarray | None = None
    g: np.ndarray | None = None
    magnification: np.ndarray | None = None


@typing.runtime_checkable
class Renderer(typing.Protocol):
    """What every renderer has: `name` (letters, digits, ".", "_", "-": it names result files
    and baselines) and `version` (recorded with every result and baseline). A renderer is
    also a `FrameRenderer`, a `RayRenderer` or both; the optional capabilities are
    `SupportsScenes`, `Configurable` and `Precomputes`."""

    name: str
    version: str


@typing.runtime_checkable
class FrameRenderer(Renderer, typing.Protocol):
    """A renderer of whole frames: `render(scene)` -> a `RendererResult` (or an object or
    mapping with its fields). Raise `Declined(reason)` to decline the scene."""

    def render(self, scene: typing.Any) -> typing.Any: ...


@typing.runtime_checkable
class RayRenderer(Renderer, typing.Protocol):
    """A renderer of rays: `deflection(alpha, r_obs, r_sphere, *, observer, r_start, R)` ->
    (status, dphi) arrays broadcast over the inputs, as `reference.deflection`. Raise
    `Declined(reason)` to decline a call's rays (one observer kind, one sky sphere, one side
    of the horizon per call)."""

    def deflection(
        self,
        alpha: typing.Any,
        r_obs: typing.Any,
        r_sphere: typing.Any,
        *,
        observer: str = "canonic",
        r_start: typing.Any = None,
        R: float = 1.0,
    ) -> tuple[typing.Any, typing.Any]: ...


@typing.runtime_checkable
class SupportsScenes(typing.Protocol):
    """Optional: `supports(scene)` -> True, or the reason (str) the renderer declines it."""

    def supports(self, scene: typing.Any) -> bool | str: ...


@typing.runtime_checkable
class Configurable(typing.Protocol):
    """Optional: `config` (a dataclass or a dict of settings, recorded with each result) and
    `with_config(**fields)`, the renderer with those settings changed (`--set`)."""

    config: typing.Any

    def with_config(self, **fields: typing.Any) -> typing.Any: ...


@typing.runtime_checkable
class Precomputes(typing.Protocol):
    """Optional: `precompute()` builds what every frame reuses (a table), so that `bench.gpu`
    times it apart from the frame."""

    def precompute(self) -> None: ...


class RendererError(Exception):
    """A renderer raised, or returned something the interface does not allow."""


class Declined(ValueError):  # noqa: N818 (what a renderer says, not a failure)
    """Raised by a renderer's `render(scene)` or `deflection(...)` to decline, with the reason
    as its message: `raise Declined("static observers only")`. The scene (or that call's
    rays) is then "not supported, <reason>", never a failure. A ValueError, so that code
    which catches ValueError to refuse input keeps working."""


def decline_hint(e: BaseException) -> str:
    """A renderer's exception as the harness reports it: type and message, and for a plain
    ValueError the way to decline instead (a ValueError is an error unless it is Declined)."""
    hint = (
        " (to decline a scene or rays, raise benchmarks.renderers.Declined)"
        if type(e) is ValueError
        else ""
    )
    return f"{type(e).__name__}: {e}{hint}"
