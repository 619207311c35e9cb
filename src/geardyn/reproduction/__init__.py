"""Rebuilding the reference study: its published numbers, the tables, and the report."""
