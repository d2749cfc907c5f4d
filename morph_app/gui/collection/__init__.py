"""Collection mode: a folder of shapes on a 2-D map, their mean and its principal modes."""
