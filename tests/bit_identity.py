"""Snapshot of every number a restructuring must leave unchanged (issue 32's invariant): run it
at the commit before and the commit after, then compare the two files bit for bit.

    python tests/bit_identity.py snapshot OUT.npz     # writes OUT.npz (arrays by name)
    python tests/bit_identity.py compare A.npz B.npz  # counts, lists every array that differs

What it holds, at 24x14 pixels on every catalogue scene's frames (disk scenes included):
- `fastpath.render` of every named configuration that accepts the frame (every field it
  returns), `fastpath.display` where the configuration has one, its table's arrays, the table
  coordinate, the texel words;
- `fastpath.deflection` and `reference.deflection` on one ray set per radial observer kind,
  and `reference.uncertainty`;
- `reference.render` of every frame (every field).
Both runs must be made on one machine (bit equality holds only between numbers made on one
CPU: docs/testing.md). Not a test: it takes minutes and compares two commits."""

import os
import sys

os.environ.setdefault("JAX_ENABLE_X64", "1")

import numpy as np  # noqa: E402

W, H = 24, 14


def _put(out, key, value):
    if value is None:
        return
    if hasattr(value, "_fields") or hasattr(value, "__dataclass_fields__"):
        names = value._fields if hasattr(value, "_fields") else value.__dataclass_fields__
        for f in names:
            _put(out, f"{key}.{f}", getattr(value, f))
        return
    try:
        a = np.asarray(value)
    except Exception:
        return
    if a.dtype == object or a.dtype.kind not in "biufc":
        return
    out[key] = a


def snapshot(path, scenes=None, configs=None, rays=True):
    """Write the arrays to path (.npz, atomically). scenes: the catalogue names to take (default
    every one, disk scenes included) with only their first frame when given; configs: the fast
    path's configurations (default every one); rays: also the per-ray functions."""
    import benchmarks
    import fastpath
    import reference

    out = {}
    refused = []
    from benchmarks.harness._catalogue import disk_names

    names = [*benchmarks.catalogue_names(), *disk_names()] if scenes is None else scenes
    entries = [benchmarks.catalogue(n, width=W, height=H) for n in names]
    configs = sorted(fastpath.configurations()) if configs is None else configs
    for entry in entries:
        for i, scn in enumerate(entry.frames if scenes is None else entry.frames[:1]):
            tag = f"{entry.name}[{i}]"
            _put(out, f"ref/{tag}", reference.render(scn))
            for name in configs:
                reason = fastpath.supports(scn, name)
                if reason is not True:
                    refused.append(f"{tag} {name}: {reason}")
                    continue
                table = fastpath.table_for(scn, name)
                _put(out, f"fast/{tag}/{name}/table", table)
                _put(out, f"fast/{tag}/{name}/render", fastpath.render(scn, name, table=table))
                if fastpath.has_display(name):
                    _put(out, f"fast/{tag}/{name}/frame", fastpath.display(scn, name, table=table))
                    words = fastpath.texel_words(scn, name, table=table)
                    _put(out, f"fast/{tag}/{name}/texel", words)
                if fastpath.reads_table(name):
                    _put(out, f"fast/{tag}/{name}/coordinate",
                         fastpath.table_coordinate(scn, name, table=table))  # fmt: skip
    alpha = np.linspace(0.0, np.pi, 97)
    kinds = (("canonic", 6.0, None), ("rain", 0.7, None), ("fall", 2.5, 8.0)) if rays else ()
    for kind, r, r_start in kinds:
        kw = {"observer": kind, "r_start": r_start}
        _put(out, f"refdefl/{kind}", reference.deflection(alpha, r, 40.0, **kw))
        _put(out, f"refunc/{kind}", reference.uncertainty(alpha, r, 40.0, **kw))
        for name in configs:
            try:
                got = fastpath.deflection(alpha, r, 40.0, config=name, **kw)
            except ValueError as e:
                refused.append(f"deflection {kind} {name}: {e}")
                continue
            _put(out, f"fastdefl/{kind}/{name}", got)
    tmp = path + ".tmp.npz"
    np.savez_compressed(tmp, **out)
    os.replace(tmp, path)
    print(f"{len(out)} arrays to {path}; {len(refused)} refusals")


def compare(a, b):
    x, y = np.load(a), np.load(b)
    only = sorted(set(x.files) ^ set(y.files))
    diff = []
    for k in sorted(set(x.files) & set(y.files)):
        p, q = x[k], y[k]
        if p.shape != q.shape or p.dtype != q.dtype or p.tobytes() != q.tobytes():
            diff.append(k)
    print(f"{len(x.files)} and {len(y.files)} arrays; {len(diff)} differ; {len(only)} in one only")
    for k in diff + only:
        print("  ", k)
    return 1 if diff or only else 0


if __name__ == "__main__":
    if sys.argv[1] == "snapshot":
        snapshot(sys.argv[2])
    else:
        sys.exit(compare(sys.argv[2], sys.argv[3]))
