"""`drift [--dtau X]... [--size WxH] [--config C]`: the thesis's §6 trajectories against the
exact worldlines, and what their drift does to the frames. drift.json, drift.csv, frames.csv.

The harness renders every catalogue frame from the exact observer states; the program stepped
its observer with the §6 integrators, one state per frame of proper time dtau (the thesis does
not give dtau: --dtau, repeatable, shows the order). Along the catalogue's fall (from rest at
3 R through the horizon, "fall-crossing") and its two orbits ("orbit": circular at 4 R;
"orbit-eccentric": from apoapsis 20 R) each integrator's state k (at tau_k = k dtau) is
compared with the exact state at tau_k:

- position: |r - r_exact| (and the orbital angle's |phi - phi_exact|);
- velocity: |dr/dtau - (dr/dtau)_exact|;
- proper time: tau_exact(state) - tau_k, when the exact worldline is where the state is (at its
  r for the fall, its phi for the orbits): how early (< 0) or late the program arrives;
- the observer's frame: its Killing energy E (from the state, as `scene.orbit_state` builds
  it) against the worldline's, which with r and L fixes the boost.

Integrators: §6.2 Verlet free fall (`fastpath.fall_verlet` against the cycloid,
`fastpath.fall_exact`); §6.3 the controlled fall (`fastpath.controlled_fall`: no integrator,
the closed-form state at each r, so its drift is zero; checked, not assumed); §6.4 RK4 with the
Euler/trapezoid time step (`fastpath.orbit_rk4` against `reference.orbit_exact`, Dopri8 at
rtol 1e-12).

What the drift does per pixel: at each catalogue frame's radius (the fall's sequence, the
orbits' frame) the fast path (--config, default sigma: regular through r = R and accurate, so
what differs is the state) renders the scene from the integrated state at the nearest tau_k
and from the exact state at the same tau_k; per pixel the angle between the two landing
points and the pixels whose status differs."""

import math

import numpy as np

import fastpath
import reference
import scene as sc

from ..harness import _catalogue as cat
from ..harness import _core as hz
from ..harness._output import write_results

DEFAULT_DTAU = (0.1, 0.05)  # proper time per frame, units of R


def _fall_tau(r, r_start, R=1.0):
    """Proper time from rest at r_start to radius r on the cycloid (fastpath.fall_exact's
    inverse): r = (r0/2)(1 + cos eta), tau = sqrt(r0^3/(4R)) (eta + sin eta)."""
    eta = np.arccos(np.clip(2.0 * np.asarray(r, float) / r_start - 1.0, -1.0, 1.0))
    return math.sqrt(r_start**3 / (4 * R)) * (eta + np.sin(eta))


def _radial_state_observer(r, v, R=1.0):
    """The observer of a radial integrator state (r, dr/dtau): energy from the state,
    E^2 = v^2 + h(r) (as `scene.orbit_state` does for orbits), u^v = 1/(E - v), through the
    horizon-regular radial tetrad. None when the state is no timelike observer (E^2 < 0)."""
    hr = 1.0 - R / r
    E2 = v * v + hr
    if E2 < 0 or (r < R and v >= 0):
        return None
    E = math.sqrt(E2)
    return sc.generic(r, 0.0, 0.0, [1.0 / (E - v), v, 0.0, 0.0], R=R)


def _stats(x):
    x = np.abs(np.asarray(x, float))
    x = x[np.isfinite(x)]
    if x.size == 0:
        return {"max": None, "final": None}
    return {"max": float(x.max()), "final": float(x[-1])}


def fall_drift(r_start, dtau, r_min):
    """§6.2 Verlet against the cycloid, and §6.3 the controlled fall, from rest at r_start
    down to r_min (the catalogue's last frame: toward r = 0 every error diverges with the
    velocity, which is the end of the fall, not its drift)."""
    r, v = fastpath.fall_verlet(r_start, dtau, 100_000)
    tau = np.arange(r.size) * dtau
    tau_c = math.pi * math.sqrt(r_start**3 / 4)
    keep = tau <= tau_c
    r, v, tau = r[keep], v[keep], tau[keep]
    r_ex = fastpath.fall_exact(r_start, tau)
    keep = np.cumprod(r_ex >= r_min * (1 - 1e-12)).astype(bool)
    r, v, tau, r_ex = r[keep], v[keep], tau[keep], r_ex[keep]
    v_ex = -np.sqrt(np.maximum(1.0 / r_ex - 1.0 / r_start, 0.0))
    t_ex = _fall_tau(np.minimum(r, r_start), r_start)
    E = np.sqrt(np.maximum(v * v + 1.0 - 1.0 / r, 0.0))
    E_ex = math.sqrt(1.0 - 1.0 / r_start)
    # §6.3: the controlled fall's observer at each exact radius, against sc.fall there
    ctl = fastpath.controlled_fall(r_ex[r_ex > 0.05], r_start)
    ctl_err = max(
        float(np.max(np.abs(np.asarray(o.u) - np.asarray(sc.fall(float(o.r), r_start).u))))
        if float(o.r) < r_start
        else 0.0
        for o in ctl
    )
    return {
        "verlet": {
            "tau": tau, "r": r, "v": v, "r_exact": r_ex, "v_exact": v_ex,
            "dr": r - r_ex, "dv": v - v_ex, "dtau": t_ex - tau, "dE": E - E_ex,
        },
        "controlled": {"max_abs_du": ctl_err, "states": len(ctl)},
    }  # fmt: skip


def orbit_drift(r_turn, L, dtau, n_max=200_000):
    """§6.4 RK4 (Euler/trapezoid time step) against `reference.orbit_exact`, from rest in r
    at r_turn, over one revolution of the integrated orbital angle (or n_max frames)."""
    r, ph, v = fastpath.orbit_rk4(r_turn, L, dtau, n_max)
    tau = np.arange(r.size) * dtau
    E_ex = math.sqrt((1 - 1 / r_turn) * (1 + L * L / r_turn**2))
    turn = np.nonzero(ph >= 2 * math.pi)[0]
    n = int(turn[0]) + 1 if turn.size else r.size
    r, ph, v, tau = r[:n], ph[:n], v[:n], tau[:n]
    # one exact solve on a grid 20 times finer than the frames, past their end by a fifth:
    # every 20th point is a frame's tau, and the proper time at which the exact worldline
    # reaches the state's orbital angle (phi increasing on both) is interpolated on all of it
    m = int(math.ceil((tau[-1] * 1.2 + dtau) / dtau))
    fine = np.arange(20 * m + 1) * (dtau / 20)
    f_r, f_ph, f_v = reference.orbit_exact(r_turn, L, fine, R=1.0)
    ex_r, ex_ph, ex_v = f_r[::20][:n], f_ph[::20][:n], f_v[::20][:n]
    t_at = np.interp(ph, f_ph, fine, right=np.nan)
    E = np.sqrt(np.maximum(v * v + (1 - 1 / r) * (1 + L * L / r**2), 0.0))
    return {
        "tau": tau, "r": r, "phi": ph, "v": v, "r_exact": ex_r, "phi_exact": ex_ph,
        "v_exact": ex_v, "dr": r - ex_r, "dphi": ph - ex_ph, "dv": v - ex_v,
        "dtau": t_at - tau, "dE": E - E_ex,
    }  # fmt: skip


def _pixels(s_int, s_ex, cfg):
    """Per pixel, the integrated state's frame against the exact state's, same renderer."""
    a, b = fastpath.render(s_int, cfg), fastpath.render(s_ex, cfg)
    sa, sb = np.asarray(a.status), np.asarray(b.status)
    both = (sa == sc.Status.SPHERE) & (sb == sc.Status.SPHERE)
    err = sc.angle_between(np.asarray(a.landing)[both], np.asarray(b.landing)[both])
    return {
        "median_rad": float(np.median(err)) if err.size else None,
        "p99_rad": float(np.percentile(err, 99)) if err.size else None,
        "max_rad": float(err.max()) if err.size else None,
        "status_differs": int((sa != sb).sum()),
        "pixels": int(sa.size),
    }


def _with_observer(s, observer):
    return sc.Scene(s.spacetime, observer, s.sky, s.camera, name=s.name)


def _frame(trajectory, s, dtau, k, r_exact, r_state, o_int, o_ex, cfg):
    """One catalogue frame's record: its integrated state's render against the exact one's."""
    rec = {"trajectory": trajectory, "frame": s.name, "dtau": dtau, "k": k,
           "r_exact": float(r_exact), "r_state": float(r_state)}  # fmt: skip
    if o_int is None:
        rec.update(refused="the integrated state is no timelike observer")
        return rec
    try:
        rec.update(_pixels(_with_observer(s, o_int), _with_observer(s, o_ex), cfg))
    except ValueError as e:
        rec.update(refused=str(e))
    return rec


def run(args) -> int:
    dtaus = args.dtau or list(DEFAULT_DTAU)
    for d in dtaus:
        if not (math.isfinite(d) and 0 < d <= 1.0):
            raise ValueError(f"--dtau must lie in (0, 1] (units of R), got {d}.")
    cfg_name = args.config or "sigma"
    cfg = hz.fast_config(cfg_name)
    w, h = args.size
    fall = cat.load("fall-crossing", width=w, height=h)
    r_start = float(fall.data[0]["observer"]["r_start"])
    orbits = [cat.load(n, width=w, height=h) for n in ("orbit", "orbit-eccentric")]
    rows, frames, out = [], [], {"fall": {}, "orbits": {}}
    for dtau in dtaus:
        fd = fall_drift(r_start, dtau, min(float(f.observer.r) for f in fall.frames))
        ver = fd["verlet"]
        summary = {k: _stats(ver[k]) for k in ("dr", "dv", "dtau", "dE")}
        out["fall"][str(dtau)] = {
            "r_start": r_start,
            "summary": summary,
            "controlled": fd["controlled"],
            "series": {k: np.asarray(v).tolist() for k, v in ver.items()},
        }
        rows.append({"trajectory": "fall-crossing", "integrator": "verlet (§6.2)", "dtau": dtau,
                     "frames": int(ver["tau"].size),
                     **{f"max_abs_{k}": summary[k]["max"] for k in summary}})  # fmt: skip
        rows.append({"trajectory": "fall-crossing", "integrator": "controlled (§6.3)",
                     "dtau": dtau, "frames": fd["controlled"]["states"],
                     "max_abs_dr": 0.0, "max_abs_dv": fd["controlled"]["max_abs_du"],
                     "max_abs_dtau": 0.0, "max_abs_dE": 0.0})  # fmt: skip
        for s in fall.frames:
            r_cat = float(s.observer.r)
            k = int(round(float(_fall_tau(r_cat, r_start)) / dtau))
            k = min(k, ver["tau"].size - 1)  # the last frame: the nearest state above r_min
            o_int = _radial_state_observer(float(ver["r"][k]), float(ver["v"][k]))
            o_ex = sc.fall(float(ver["r_exact"][k]), r_start) if ver["r_exact"][k] < r_start \
                else sc.canonic(r_start)  # fmt: skip
            frames.append(_frame("fall-crossing", s, dtau, k, ver["r_exact"][k], ver["r"][k],
                                 o_int, o_ex, cfg))  # fmt: skip
        for e in orbits:
            s = e.frames[0]
            ob = e.data[0]["observer"]
            r_turn, L = float(ob["r_turn"]), float(ob["L"])
            zeta = math.radians(float(ob.get("zeta_deg", 0.0)))
            psi0 = math.radians(float(ob.get("psi_deg", 0.0)))
            od = orbit_drift(r_turn, L, dtau)
            summary = {k: _stats(od[k]) for k in ("dr", "dphi", "dv", "dtau", "dE")}
            out["orbits"].setdefault(e.name, {})[str(dtau)] = {
                "r_turn": r_turn, "L": L, "summary": summary,
                "series": {k: np.asarray(v).tolist() for k, v in od.items()},
            }  # fmt: skip
            rows.append({"trajectory": e.name, "integrator": "rk4 euler/trapezoid (§6.4)",
                         "dtau": dtau, "frames": int(od["tau"].size),
                         **{f"max_abs_{k}": summary[k]["max"] for k in summary}})  # fmt: skip
            # the catalogue frame's radius, first reached (inbound for the eccentric orbit);
            # a circular orbit is always there: after one revolution
            r_cat = float(s.observer.r)
            hit = np.nonzero(od["r_exact"] <= r_cat + 1e-12)[0] if r_cat < r_turn else []
            k = int(hit[0]) if len(hit) else od["tau"].size - 1
            o_int = fastpath.orbit_observer(od["r"][k], psi0 + od["phi"][k], od["v"][k], L, zeta)
            o_ex = fastpath.orbit_observer(
                od["r_exact"][k], psi0 + od["phi_exact"][k], od["v_exact"][k], L, zeta
            )
            frames.append(_frame(e.name, s, dtau, k, od["r_exact"][k], od["r"][k], o_int, o_ex,
                                 cfg))  # fmt: skip
    for r in rows:
        print(
            f"{r['trajectory']:16s} {r['integrator']:28s} dtau {r['dtau']:<5g} frames "
            f"{r['frames']:6d}  max |dr| {r['max_abs_dr']:.1e}"
            + (f"  |dphi| {r['max_abs_dphi']:.1e}" if "max_abs_dphi" in r else "")
            + f"  |dv| {r['max_abs_dv']:.1e}  |dtau| {r['max_abs_dtau']:.1e}  "
            f"|dE| {r['max_abs_dE']:.1e}"
        )
    for f in frames:
        if "refused" in f:
            print(f"  {f['frame']:20s} dtau {f['dtau']:<5g} {f['refused']}")
        else:
            print(
                f"  {f['frame']:20s} dtau {f['dtau']:<5g} r {f['r_exact']:.3f} (state "
                f"{f['r_state']:.3f}): per pixel median {f['median_rad']:.1e} p99 "
                f"{f['p99_rad']:.1e} max {f['max_rad']:.1e} rad, {f['status_differs']} status"
            )
    doc = {
        "format_version": hz.FORMAT_VERSION,
        "dtau": dtaus,
        "renderer": cfg_name,
        "size": [w, h],
        **out,
        "rows": rows,
        "frames": frames,
    }
    write_results(args.out, "drift", doc, rows, tables={"frames.csv": frames})
    return 0
