"""Figures and tables for papers from the harness's results: not implemented yet, see issue 5."""
