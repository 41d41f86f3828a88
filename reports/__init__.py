"""Figures and tables for papers from the harness's results (`python -m reports`,
`make report`). Plots and tabulates only; physics stays in the renderers."""

from ._build import build as build
