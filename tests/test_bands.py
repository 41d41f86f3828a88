"""GHW 2019's bands (issue 31, part 4): `reference.ghw_bands` against the published edges
(Gralla, Holz & Wald 2019, PRD 100, 024018: b_c = 3 sqrt 3 M, the lensed horizon's edge at
2.85 M, n = 3/4 at 5.02 M and 6.17 M, n = 5/4 at 5.19 M and 5.23 M) and against the same
edges computed independently to 25 digits (mpmath at 40 digits, two quadratures of the orbit
integral: tanh-sinh with the periapsis substituted away, and Carlson's R_F; derived from the
physics alone by a separate check, not from this code; the method is in docs/physics.md §18)."""

import math

import reference

# (b / M, to 25 digits; R = 2M)
INDEPENDENT = {
    "n=1/4": 2.847696331395062116076309,
    "n=3/4 below b_c": 5.015135494198334590206329,
    "n=5/4 below b_c": 5.187808174876074847609117,
    "n=5/4 above b_c": 5.227938608533837234820553,
    "n=3/4 above b_c": 6.167566764768006324399389,
}
PUBLISHED = {  # GHW 2019, to the two decimals they give
    "b_c": 5.196, "n=1/4": 2.85, "n=3/4 below b_c": 5.02, "n=5/4 below b_c": 5.19,
    "n=5/4 above b_c": 5.23, "n=3/4 above b_c": 6.17,
}  # fmt: skip


def test_ghw_band_edges():
    """Each edge to 1e-13 relative of the independent value: n(b) is computed to ~20 eps n
    (Carlson's R_F 8 eps, the legs' sites), and the root moves by that over |dn/db| >= 0.1 / M
    at these edges (the flattest, n = 1/4: n(b +- 1e-3 M) = 0.249892, 0.250108), i.e. <= 1e-14
    M; 1e-13 leaves a factor 4 over b ~ 2.8 M. Rounded as GHW print them, each is theirs."""
    e = {k: 2.0 * v for k, v in reference.ghw_bands(R=1.0).items()}  # in units of M
    assert abs(e["b_c"] - 3.0 * math.sqrt(3.0)) <= 4 * 2.2e-16 * e["b_c"]
    for k, v in INDEPENDENT.items():
        assert abs(e[k] - v) <= 1e-13 * v, (k, e[k], v)
    for k, v in PUBLISHED.items():
        digits = len(repr(v).split(".")[1])
        assert round(e[k], digits) == v, (k, e[k], v)
    # the bands' order: direct image, lensing ring, photon ring, lensing ring, direct image
    order = ["n=1/4", "n=3/4 below b_c", "n=5/4 below b_c", "b_c", "n=5/4 above b_c",
             "n=3/4 above b_c"]  # fmt: skip
    assert [e[k] for k in order] == sorted(e.values())
    # R is the unit: at R = 2 (M = 1) the edges are b/M themselves
    e2 = reference.ghw_bands(R=2.0)
    for k, v in INDEPENDENT.items():
        assert abs(e2[k] - v) <= 1e-13 * v, (k, e2[k], v)


def test_bands_command_writes_the_table_and_the_figure(tmp_path, capsys):
    """`python -m reference bands` writes the edges (the values of `ghw_bands` in M, beside
    GHW's printed ones) as JSON, CSV and LaTeX, and the figure as PDF and PNG; a bad
    --points is refused with the value and the rule (exit 2)."""
    import csv
    import json

    from reference.__main__ import main

    out = tmp_path / "bands"
    assert main(["bands", "--out", str(out), "--points", "50"]) == 0
    for f in ("bands.json", "bands.csv", "bands.tex", "bands.pdf", "bands.png"):
        assert (out / f).stat().st_size > 0, f
    e = reference.ghw_bands(R=2.0)
    with open(out / "bands.json") as fh:
        doc = json.load(fh)
    assert doc["edges_b_over_M"] == e
    with open(out / "bands.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert {r["edge"]: float(r["b_over_M"]) for r in rows} == e
    assert {r["edge"]: float(r["ghw2019_b_over_M"]) for r in rows} == PUBLISHED
    assert "5.187808174876" in (out / "bands.tex").read_text()
    assert main(["bands", "--out", str(out), "--points", "3"]) == 2
    assert "--points must be >= 10, got 3" in capsys.readouterr().err


def test_luminet_command_and_the_reports_disk_sections(tmp_path, capsys):
    """`python -m reference luminet` draws Luminet's isoradials (r = 6, 10, 20, 30 M at 80 deg,
    direct and secondary images) by the reference beside his eq. 13: the curves agree within
    2e-11 M in b (each radius to radius_uncertainty's bound, <= 3.2e-13 r measured in
    tests/test_radius.py's test of Luminet's form, i.e. 1e-11 M at 30 M, on either side,
    over |dr/db| >= 0.99 along these curves (measured); the brackets' own tolerances are
    1e-14 M). With the bands command's output
    the report gains its Fig. 12 and 13 and their tables; bad arguments are refused."""
    import json

    import reports
    from reference.__main__ import main

    data = tmp_path / "data"
    assert main(["luminet", "--out", str(data / "luminet"), "--angles", "12"]) == 0
    assert main(["bands", "--out", str(data / "bands"), "--points", "50"]) == 0
    with open(data / "luminet" / "luminet.json") as fh:
        doc = json.load(fh)
    assert len(doc["curves"]) == 8 and doc["inclination_deg"] == 80.0
    assert 0 < doc["max_abs_db_over_M"] <= 2e-11
    assert all(r["compared"] >= 4 for r in doc["rows"])  # Luminet's form where b > b_c
    direct6 = next(c for c in doc["curves"] if c["n"] == 0 and c["r_over_M"] == 6.0)
    assert min(b for b in direct6["b_ours_over_M"] if b is not None) < 3.0  # in front
    m = reports.build(str(data), str(tmp_path / "report"))
    for stem in ("fig12_bands", "fig13_luminet"):
        for ext in ("pdf", "png"):
            assert (tmp_path / "report" / "figures" / f"{stem}.{ext}").stat().st_size > 1000
    for t in ("bands", "luminet"):
        assert (tmp_path / "report" / "tables" / f"{t}.csv").is_file()
    assert "compare" in m["missing"] and "luminet" not in m["missing"]
    capsys.readouterr()
    assert main(["luminet", "--out", str(data / "x"), "--inclination", "90"]) == 2
    assert "--inclination must be in (0, 90) deg, got 90.0" in capsys.readouterr().err
