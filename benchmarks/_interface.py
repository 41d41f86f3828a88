"""The renderer interface as types (issue 32), public in `benchmarks.renderers`: the
runtime-checkable protocols a renderer satisfies (`Renderer`, `FrameRenderer`,
`RayRenderer`, `DiskRayRenderer`; the optional `SupportsScenes`, `Configurable`,
`Precomputes`), the typed record `RendererResult` its `render` returns, and the exceptions
of the interface (`Declined`, `RendererError`)."""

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
    - `magnification`: optional (H, W) signed lensing magnification, finite where SPHERE;
    - `disk_radius`, `disk_phi`, `disk_hit`, `disk_g`: optional, on a scene with a [disk]
      (issue 34), each (H, W, K) with K = disk.max_order + 1: crossing k's radius (units of R,
      NaN where the ray has ended before it), global azimuth atan2(y, x) (rad), whether it
      lies on the disk (default: r_inner <= r <= r_outer) and the disk matter's frequency ratio
      nu_obs / nu_emit (finite, > 0 on the disk), as `reference.render`'s; scored by crossing
      order (without them only the colour is scored)."""

    status: np.ndarray
    landing: np.ndarray
    colour: np.ndarray | None = None
    dphi: np.ndarray | None = None
    g: np.ndarray | None = None
    magnification: np.ndarray | None = None
    disk_radius: np.ndarray | None = None
    disk_phi: np.ndarray | None = None
    disk_hit: np.ndarray | None = None
    disk_g: np.ndarray | None = None


@typing.runtime_checkable
class Renderer(typing.Protocol):
    """The interface every renderer has. A renderer is also a `FrameRenderer`, a
    `RayRenderer` or both; the optional capabilities are `SupportsScenes`, `Configurable` and
    `Precomputes`.

    **Members:**
    - `name`: str of letters, digits, ".", "_", "-" (it names result files and baselines);
    - `version`: non-empty str, recorded with every result and baseline."""

    name: str
    version: str


@typing.runtime_checkable
class FrameRenderer(Renderer, typing.Protocol):
    """The interface of a renderer of whole frames.

    **Members:**
    - `name`, `version`: as `Renderer`;
    - `render(scene)`: takes a `scene.Scene` and returns a `RendererResult` (or any object
      or mapping with its fields); raises `Declined(reason)` to decline the scene."""

    def render(self, scene: typing.Any) -> typing.Any: ...


@typing.runtime_checkable
class RayRenderer(Renderer, typing.Protocol):
    """The interface of a renderer of rays.

    **Members:**
    - `name`, `version`: as `Renderer`;
    - `deflection(alpha, r_obs, r_sphere, *, observer, r_start, R)`: alpha (N,) viewing
      angles (rad), r_obs and r_sphere broadcast to (N,), observer "canonic" | "rain" |
      "fall"; returns (status (N,) `scene.Status` codes, dphi (N,) swept angle, rad) as
      `reference.deflection`; raises `Declined(reason)` to decline the call's rays (one
      observer kind, one sky sphere, one side of the horizon per call)."""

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
class DiskRayRenderer(Renderer, typing.Protocol):
    """The interface of a renderer's per-ray disk intersection (issue 34: scored on the disk
    crossing set, `conformance --rays disk-v1`).

    **Members:**
    - `name`, `version`: as `Renderer`;
    - `radius_at(alpha, phi, r_obs, r_sphere, *, observer, r_start, R)`: the radius (units of
      R) of each backward ray after it has swept the orbital angle phi (rad, windings
      included) from the observer, as `reference.radius_at`: alpha, phi (N,), r_obs and
      r_sphere broadcast to (N,), observer "canonic" | "rain" | "fall"; returns (N,) radii,
      NaN where the ray has ended before phi (reached the sky sphere, the horizon, or escaped);
      raises `Declined(reason)` to decline the call's rows (one observer kind, one sky sphere,
      one side of the horizon per call). A disk in the observer's equatorial plane is crossed
      at phi = phi_0 + k pi, k = 0, 1, 2, ...: the k-th crossing's radius is radius_at there."""

    def radius_at(
        self,
        alpha: typing.Any,
        phi: typing.Any,
        r_obs: typing.Any,
        r_sphere: typing.Any,
        *,
        observer: str = "canonic",
        r_start: typing.Any = None,
        R: float = 1.0,
    ) -> typing.Any: ...


@typing.runtime_checkable
class SupportsScenes(typing.Protocol):
    """The optional interface of a renderer that says which scenes it takes.

    **Members:**
    - `supports(scene)`: True, or the reason (non-empty str) it declines the scene (reported
      as "not supported, <reason>", never as a failure)."""

    def supports(self, scene: typing.Any) -> bool | str: ...


@typing.runtime_checkable
class Configurable(typing.Protocol):
    """The optional interface of a renderer with settings.

    **Members:**
    - `config`: a dataclass or a dict of its settings, recorded with each result;
    - `with_config(**fields)`: the renderer with those settings changed (`--set`)."""

    config: typing.Any

    def with_config(self, **fields: typing.Any) -> typing.Any: ...


@typing.runtime_checkable
class Precomputes(typing.Protocol):
    """The optional interface of a renderer with a precomputation.

    **Members:**
    - `precompute()`: builds what every frame reuses (a table), so that `bench.gpu` times it
      apart from the frame; returns nothing."""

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
    ValueError the way to decline instead (a ValueError is an error unless it is Declined).

    **Arguments:**
    - `e`: the exception the renderer raised.

    **Returns:** the message (str), "<type>: <message>[ (hint)]"."""
    hint = (
        " (to decline a scene or rays, raise benchmarks.renderers.Declined)"
        if type(e) is ValueError
        else ""
    )
    return f"{type(e).__name__}: {e}{hint}"
