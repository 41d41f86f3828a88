"""The report's tables (CSV exact, LaTeX booktabs, markdown) and data files."""

import csv
import io
import json
import os

import diskio


def _fmt(v, digits=2):
    if v is None:
        return "–"
    if isinstance(v, float):
        return f"{v:.{digits}e}"
    return str(v)


def table(tables_dir, stem, header, rows, caption):
    """A table as CSV (exact values, repr) and LaTeX (booktabs, 3 significant digits);
    returns the markdown form."""
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(header)
    for r in rows:
        w.writerow([repr(v) if isinstance(v, float) else ("" if v is None else v) for v in r])
    _write(os.path.join(tables_dir, f"{stem}.csv"), buf.getvalue())

    def tex(v):
        s = _fmt(v)
        return s.replace("_", r"\_").replace("–", "--").replace("%", r"\%")

    lines = [
        r"\begin{table}",
        r"\centering",
        r"\begin{tabular}{" + "l" * len(header) + "}",
        r"\toprule",
        " & ".join(tex(h) for h in header) + r" \\",
        r"\midrule",
    ]
    lines += [" & ".join(tex(v) for v in r) + r" \\" for r in rows]
    lines += [
        r"\bottomrule",
        r"\end{tabular}",
        rf"\caption{{{tex(caption)}}}",
        rf"\label{{tab:{stem}}}",
        r"\end{table}",
        "",
    ]
    _write(os.path.join(tables_dir, f"{stem}.tex"), "\n".join(lines))
    md = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    md += ["| " + " | ".join(_fmt(v) for v in r) + " |" for r in rows]
    return "\n".join(md)


def _write(path, text):
    diskio.write_text(path, text)


def _data(data_dir, stem, obj):
    diskio.write_json(os.path.join(data_dir, f"{stem}.json"), obj)


def load_result(path):
    """A harness result (JSON), or a ValueError naming the file and what writes it."""
    if not os.path.isfile(path):
        raise ValueError(
            f"missing harness result {path!r}: run `make report` (or the "
            "harness command that writes it) first."
        )
    try:
        with open(path) as f:
            return json.load(f)
    except json.JSONDecodeError as e:
        raise ValueError(f"harness result {path!r} is not valid JSON: {e}") from None


def maybe_result(path):
    """A harness result, or None when the command that writes it has not run."""
    return load_result(path) if os.path.isfile(path) else None
