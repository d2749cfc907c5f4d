"""Curves mode's model: the document, its edits, mouse interactions, solves (Qt-free)."""
