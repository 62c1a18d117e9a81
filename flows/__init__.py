"""Prefect flows: thin tasks over hgc functions, one module per pipeline stage."""
