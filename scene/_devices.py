"""The one-axis mesh over this process's devices, shared by the reference (rays split over
devices) and the real-time shader (rows split over devices). On XLA CPU one device runs on
one core: start Python with XLA_FLAGS=--xla_force_host_platform_device_count=<cores> to use
them all (README, "Many devices, many hosts")."""

import functools as ft

import jax
import numpy as np
from jax.sharding import Mesh

MESH_AXIS = "rays"


@ft.cache
def local_mesh() -> Mesh:
    """One-axis mesh (axis `MESH_AXIS`) over `jax.local_devices()`; built once (cached).

    **Returns:**

    A `jax.sharding.Mesh` of shape (number of local devices,).
    """
    return Mesh(np.asarray(jax.local_devices()), (MESH_AXIS,))
