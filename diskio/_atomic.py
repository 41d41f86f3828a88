"""Atomic writes: a temporary file in the target's folder, then `os.replace`, so a reader (or a
resumed run) sees the old file or the new one, never a part. Results are for sharing: files
are made 0644 (mkstemp makes 0600)."""

import csv
import io
import json
import math
import os
import tempfile

import numpy as np


def temporary_path(path: str) -> str:
    """A new, empty temporary file beside `path` (same folder, so `os.replace` is atomic),
    named after it and keeping its extension (image writers choose the format by it). The
    folder is created when missing."""
    d = os.path.dirname(os.path.abspath(path))
    os.makedirs(d, exist_ok=True)
    base, ext = os.path.splitext(os.path.basename(path))
    fd, tmp = tempfile.mkstemp(prefix=f".{base}.", suffix=ext, dir=d)
    os.close(fd)
    return tmp


def check_out_dir(path: str, flag: str = "--out") -> str:
    """Make sure a folder exists and this process can write files into it, before any work.

    Creates it and a temporary file in it (removed again).

    **Arguments:**

    - `path`: the folder.
    - `flag`: the command-line option the errors name (default "--out").

    **Returns:**

    The folder's absolute path.

    **Raises:**

    - `ValueError` naming the path and the reason (a file in the way, no permission, a
      read-only or virtual file system such as /proc).
    """
    p = os.path.abspath(path)
    try:
        os.makedirs(p, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=".write-check.", dir=p)
        os.close(fd)
        os.remove(tmp)
    except FileExistsError:
        raise ValueError(f"{flag} {path!r}: a file, not a folder, is in the way ({p}).") from None
    except OSError as e:
        raise ValueError(
            f"{flag} {path!r}: cannot write there: {e.strerror or e} ({e.filename or p})."
        ) from None
    return p


def publish(tmp: str, path: str) -> None:
    """Move a finished temporary file onto `path` (0644, atomic)."""
    os.chmod(tmp, 0o644)
    os.replace(tmp, path)


def write_bytes(path: str, data: bytes) -> None:
    """Atomic write of bytes (a temporary file beside `path`, then `os.replace`; made 0644).

    **Arguments:**

    - `path`: the file to write (its folder is created when missing).
    - `data`: the bytes.
    """
    tmp = temporary_path(path)
    try:
        with open(tmp, "wb") as f:
            f.write(data)
        publish(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)


def write_text(path: str, text: str) -> None:
    """Atomic write of UTF-8 text (`write_bytes`).

    **Arguments:**

    - `path`: the file to write.
    - `text`: the text.
    """
    write_bytes(path, text.encode())


def _jsonable(x):
    if isinstance(x, np.integer):
        return int(x)
    if isinstance(x, np.floating):
        return float(x)
    if isinstance(x, np.ndarray):
        return x.tolist()
    raise TypeError(f"not JSON serialisable: {type(x).__name__}")


def _nonfinite(obj, where="$"):
    """The path of the first NaN or infinity in obj (JSON-like), or None."""
    if isinstance(obj, float | np.floating):
        return None if math.isfinite(obj) else f"{where} = {float(obj)!r}"
    if isinstance(obj, np.ndarray) and obj.dtype.kind in "fc":
        bad = np.argwhere(~np.isfinite(obj))
        if not len(bad):
            return None
        value = obj[tuple(bad[0])]
        value = float(value) if obj.dtype.kind == "f" else complex(value)
        return f"{where}[{', '.join(map(str, bad[0]))}] = {value!r}"
    if isinstance(obj, dict):
        for k, v in obj.items():
            found = _nonfinite(v, f"{where}.{k}")
            if found:
                return found
    elif isinstance(obj, list | tuple):
        for i, v in enumerate(obj):
            found = _nonfinite(v, f"{where}[{i}]")
            if found:
                return found
    return None


def write_json(path: str, obj) -> None:
    """Atomic, strict JSON (sorted keys, indent 2, a final newline).

    numpy scalars and arrays are converted; NaN and infinities are refused, naming where they
    are (JSON has no such numbers: write None for a value that is undefined).

    **Arguments:**

    - `path`: the file to write.
    - `obj`: the JSON-like object (dicts, lists, tuples, strings, numbers, None, numpy scalars
      and arrays).

    **Raises:**

    - `ValueError` naming the first NaN or infinity in `obj`.
    - `TypeError` for a value JSON cannot hold.
    """
    bad = _nonfinite(obj)
    if bad:
        raise ValueError(
            f"refusing to write {path!r}: {bad} (strict JSON has no NaN or infinity; use None "
            "for an undefined value)."
        )
    text = json.dumps(obj, indent=2, sort_keys=True, default=_jsonable, allow_nan=False) + "\n"
    write_text(path, text)


def _cell(v):
    if v is None:
        return ""
    if isinstance(v, float):
        return repr(v)
    return v


def write_csv(path: str, rows: list) -> None:
    """Atomic CSV of dict rows.

    The columns are the union of the rows' keys, in first-seen order; None is an empty cell,
    floats are written exactly (repr).

    **Arguments:**

    - `path`: the file to write.
    - `rows`: a list of dicts, one per row.
    """
    cols = []
    for r in rows:
        cols += [k for k in r if k not in cols]
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=cols, lineterminator="\n")
    w.writeheader()
    for r in rows:
        w.writerow({k: _cell(v) for k, v in r.items()})
    write_text(path, buf.getvalue())
