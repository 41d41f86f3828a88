"""What a harness command leaves under --out (issue 32: one writer for every command): its
document `<name>.json` (strict JSON, with provenance), its table `<name>.csv` and any further
tables, each written atomically (`diskio`), and the one line that says what was written."""

import os

import diskio


def write_results(
    out_dir, name, doc, rows, *, tables=None, also=(), say=True, provenance=None
) -> list:
    """Write a command's results and say so.

    **Arguments:**

    - `out_dir`: the command's --out folder (made if missing).
    - `name`: the command's name: `<name>.json` and `<name>.csv` are written.
    - `doc`: the JSON document (a dict without "provenance": the writer adds it).
    - `rows`: the CSV's rows (dicts; `diskio.write_csv`'s columns).
    - `tables`: further CSVs, {file name: rows} (e.g. {"shadow.csv": frames}).
    - `also`: further things written before (file or folder names), named in the line.
    - `say`: print "wrote <out>/<name>.json, <name>.csv, ..." (default True).
    - `provenance`: the run's `diskio.provenance()`, where the command has read it already
      (default None: read here).

    **Returns:**

    The paths written, in order (JSON first).

    **Raises:**

    - `ValueError` for a document that carries its own "provenance" (the writer's alone).
    """
    if "provenance" in doc:
        raise ValueError(f"{name}: the document has its own 'provenance'; write_results adds it.")
    doc = {"provenance": provenance or diskio.provenance(), **doc}
    paths = [os.path.join(out_dir, f"{name}.json"), os.path.join(out_dir, f"{name}.csv")]
    diskio.write_json(paths[0], doc)
    diskio.write_csv(paths[1], rows)
    for fname, table in (tables or {}).items():
        paths.append(os.path.join(out_dir, fname))
        diskio.write_csv(paths[-1], table)
    if say:
        names = [os.path.basename(p) for p in paths[1:]] + list(also)
        print(f"wrote {os.path.join(out_dir, os.path.basename(paths[0]))}, {', '.join(names)}")
    return paths
