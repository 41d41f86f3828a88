"""Lookup-table renderer (thesis §4-§6): not implemented yet, see issue 3."""
