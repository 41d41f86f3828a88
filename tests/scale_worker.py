"""Worker for tests/test_scale.py (not collected): renders a small scene with the reference
(elliptic and Kerr-Schild), per-ray deflections and a real-time frame, in a process whose devices or
distributed setup the test chose, and saves the results.

    python tests/scale_worker.py OUT.npz                 # devices from XLA_FLAGS
    BH_COORDINATOR=... BH_NUM_PROCESSES=2 BH_PROCESS_ID=i python tests/scale_worker.py OUT
"""

import sys

import jax

jax.config.update("jax_enable_x64", True)

import reference  # noqa: E402

reference.initialize_from_env()

import dataclasses  # noqa: E402

import numpy as np  # noqa: E402

import fastpath  # noqa: E402
import reference  # noqa: E402
import scene as sc  # noqa: E402


def results() -> dict:
    s = sc.default()
    s = dataclasses.replace(s, camera=dataclasses.replace(s.camera, width=24, height=14))
    out = {}
    for form in ("elliptic", "kerr_schild"):
        r = reference.render(s, reference.ReferenceConfig(formulation=form, chunk=128))
        out[f"{form}_status"] = np.asarray(r.status)
        out[f"{form}_landing"] = np.asarray(r.landing)
        out[f"{form}_dphi"] = np.asarray(r.dphi)
    st, d = reference.deflection(np.linspace(0.1, 3.0, 37), 4.0, 50.0, formulation="kerr_schild")
    out["deflection_status"], out["deflection_dphi"] = np.asarray(st), np.asarray(d)
    # The real-time shader splits rows over the local devices (height 14: 7 rows each).
    out["frame"] = np.asarray(fastpath.display(s, "sigma"))
    out["devices"] = np.asarray([len(jax.local_devices()), jax.process_count()])
    return out


if __name__ == "__main__":
    np.savez(f"{sys.argv[1]}.{jax.process_index()}.npz", **results())
