"""Shapes of several parts: the pairing view and the window around it."""
