"""Run by tests/test_disk.py in a process of two XLA CPU devices: a disk frame with each device
gathering its own rays (`reference._local`) and with the single programs on the same two
devices (`_local.devices` taken as 1), compared bit for bit; prints the count of per-device
calls by caller (past `_gathered`)."""

import collections
import dataclasses
import os
import sys
import traceback

import jax

jax.config.update("jax_enable_x64", True)

import numpy as np  # noqa: E402

import reference  # noqa: E402
import reference._local as local  # noqa: E402
import scene as sc  # noqa: E402
from benchmarks.harness._catalogue import SCENE_DIR  # noqa: E402

assert len(jax.local_devices()) == 2, jax.local_devices()
calls = collections.Counter()
split = local.split


def counted(j, n):
    callers = [f.name for f in traceback.extract_stack(limit=4)[:-1] if f.name != "_gathered"]
    calls[callers[-1]] += 1
    return split(j, n)


local.split = counted
fields = ("colour", "status", "landing", "disk_radius", "disk_phi", "disk_hit", "disk_g")
for name in sys.argv[1:]:
    s = sc.load(os.path.join(SCENE_DIR, "disk", name + ".toml"))
    s = dataclasses.replace(s, camera=dataclasses.replace(s.camera, width=96, height=54))
    own = reference.render(s)
    devices, local.devices = local.devices, lambda: 1
    single = reference.render(s)
    local.devices = devices
    for f in fields:
        a, b = np.asarray(getattr(own, f)), np.asarray(getattr(single, f))
        assert a.dtype == b.dtype and np.array_equal(a, b, equal_nan=a.dtype.kind == "f"), f
print(dict(calls))
