"""Matplotlib figures, one module per family; each takes study data and returns a Figure."""
