"""`geodesics [--r-obs R] [--psi-deg A,B,...]`: the thesis's Fig. 4.2, |u - u_exact| of
Verlet, RK2, RK4 (pi/100) and RK4 (pi/400) along typical geodesics of the canonic observer
(`fastpath.orbit_path` against `reference.orbit_u`). geodesics.json, geodesics.csv."""

import math

import jax.numpy as jnp
import numpy as np

import fastpath
import reference

from ..harness import _core as hz
from ..harness._output import write_results

GEODESIC_SCHEMES = (  # (label, scheme, steps per pi): the thesis's three at pi/100, and finer
    ("verlet pi/100", "verlet", 100),
    ("rk2 pi/100", "rk2", 100),
    ("rk4 pi/100", "rk4", 100),
    ("rk4 pi/400", "rk4", 400),
)


def run(args) -> int:
    """The thesis's Fig. 4.2: |u_scheme - u_exact| along typical geodesics of the canonic
    observer at r_obs, from phi = 0 until the exact ray leaves [1/r_sphere, 1/R]."""
    if not args.r_obs > 1.0:
        raise ValueError(
            f"--r-obs must be > R = 1 (the canonic table's observer), got {args.r_obs}."
        )
    try:
        psis = [float(x) for x in args.psi_deg.split(",")]
    except ValueError:
        raise ValueError(
            f"--psi-deg must be comma-separated degrees, got {args.psi_deg!r}."
        ) from None
    if any(not 0 < p < 180 for p in psis):
        raise ValueError(f"--psi-deg values must lie in (0, 180), got {psis}.")
    if not (args.r_sphere > 1.0 and args.r_sphere != args.r_obs):
        raise ValueError(
            f"--r-sphere must be > R = 1 and differ from --r-obs, got {args.r_sphere}."
        )
    if not (math.isfinite(args.max_phi_pi) and 0 < args.max_phi_pi <= 100):
        raise ValueError(f"--max-phi-pi must lie in (0, 100], got {args.max_phi_pi}.")
    u0, u_lo = 1.0 / args.r_obs, 1.0 / args.r_sphere
    fine = 400  # common grid: pi/400 (every scheme's nodes are a subset)
    rays, rows = [], []
    for psi in psis:
        _, v0, _, _ = fastpath.initial_data(jnp.asarray(math.radians(psi)), args.r_obs, 1.0, False)
        n = int(args.max_phi_pi * fine)
        phi = np.arange(n + 1) * math.pi / fine
        truth = reference.orbit_u(phi, u0, float(v0), u_min=u_lo, u_max=1.0)
        ray = {"psi_deg": psi, "du0": float(v0), "phi": [], "u_exact": [], "error": {}}
        end = int(np.argmax(np.isnan(truth))) if np.isnan(truth).any() else n + 1
        for label, scheme, per_pi in GEODESIC_SCHEMES:
            stride = fine // per_pi
            m = (end - 1) // stride
            u = np.asarray(fastpath.orbit_path(u0, float(v0), math.pi / per_pi, m, scheme))
            err = np.abs(u - truth[: m * stride + 1 : stride])
            ray["error"][label] = {
                "phi": phi[: m * stride + 1 : stride].tolist(),
                "abs_error_u": err.tolist(),
                "max": float(err.max()),
            }
            rows.append(
                {
                    "psi_deg": psi,
                    "scheme": label,
                    "steps": m,
                    "max_abs_error_u": float(err.max()),
                    "final_abs_error_u": float(err[-1]),
                }
            )
        ray["phi"] = phi[:end].tolist()
        ray["u_exact"] = truth[:end].tolist()
        ray["ends"] = (
            "horizon" if end <= n and truth[end - 1] > 0.5 else "sphere" if end <= n else "max_phi"
        )
        rays.append(ray)
        print(
            f"psi {psi:6.2f} deg ({ray['ends']}): "
            + ", ".join(f"{k} max |du| {v['max']:.1e}" for k, v in ray["error"].items())
        )
    out = {
        "format_version": hz.FORMAT_VERSION,
        "r_obs": args.r_obs,
        "r_sphere": args.r_sphere,
        "R": 1.0,
        "truth": "reference.orbit_u (diffrax Dopri8, rtol 1e-13)",
        "rays": rays,
    }
    write_results(args.out, "geodesics", out, rows)
    return 0
