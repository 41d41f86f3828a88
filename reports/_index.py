"""The report's index: index.md and index.html from its sections (title, figure stem, table),
the summary, the timing table and the provenance."""

import html
import os
import re

import diskio


def _write(path, text):
    diskio.write_text(path, text)


def write_index(out, summary, sections, timing_md, prov, missing=()):
    """Write <out>/index.md and index.html."""
    md = ["# Pseudo ray tracing against the reference: figures and tables", "", summary, ""]
    md += [
        f"Provenance: commit {prov.get('commit')}, jax {prov['versions'].get('jax')}, "
        f"device {prov['device']}.",
        "",
    ]
    if missing:
        md += [
            "Not in this run (their sections are left out): "
            + ", ".join(f"`{m}`" for m in missing) + ".",
            "",
        ]  # fmt: skip
    for title, stem, tab in sections:
        md += [f"## {title}", ""]
        if stem:
            md += [
                f"![{stem}](figures/{stem}.png)",
                "",
                f"[PDF](figures/{stem}.pdf) · data in `data/`",
                "",
            ]
        if tab:
            md += [tab, ""]
    if timing_md:
        md += ["## Timing", "", timing_md, ""]
    md += [
        "Tables as CSV and LaTeX: `tables/`. Every figure of every catalogue frame: "
        "`figures/fig3_*.png`.",
        "",
    ]
    _write(os.path.join(out, "index.md"), "\n".join(md))
    h = [
        "<!doctype html><html><head><meta charset='utf-8'><title>Report</title>",
        "<style>body{font-family:sans-serif;max-width:1100px;margin:auto}img{max-width:100%}"
        "table{border-collapse:collapse;font-size:12px}td,th{border:1px solid #ccc;"
        "padding:2px 6px}</style></head><body>",
    ]

    def inline(text):
        t = html.escape(text)
        return re.sub(r"\[([^\]]+)\]\(([^)]+)\)", r"<a href='\2'>\1</a>", t)

    table_rows = []
    for line in md:
        if line.startswith("|"):
            if set(line) <= set("|-"):
                continue
            cells = [c.strip() for c in line.strip("|").split("|")]
            table_rows.append(
                "<tr>" + "".join(f"<td>{html.escape(c)}</td>" for c in cells) + "</tr>"
            )
            continue
        if table_rows:
            h.append("<table>" + "".join(table_rows) + "</table>")
            table_rows = []
        if line.startswith("# "):
            h.append(f"<h1>{html.escape(line[2:])}</h1>")
        elif line.startswith("## "):
            h.append(f"<h2>{html.escape(line[3:])}</h2>")
        elif line.startswith("!["):
            src = line[line.index("(") + 1 : -1]
            h.append(f"<img src='{html.escape(src)}'>")
        elif line:
            h.append(f"<p>{inline(line)}</p>")
    if table_rows:
        h.append("<table>" + "".join(table_rows) + "</table>")
    h.append("</body></html>")
    _write(os.path.join(out, "index.html"), "\n".join(h))
