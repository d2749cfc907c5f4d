"""Collection mode's model: a folder of shapes, their distance matrix, map and mean (Qt-free)."""
