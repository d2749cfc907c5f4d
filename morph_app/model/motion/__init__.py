"""Motion mode's model: two clips, their blend settings and what the views draw (Qt-free)."""
