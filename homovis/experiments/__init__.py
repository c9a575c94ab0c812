"""Experiments: each module runs one study and returns plain data (figures: ``homovis.figures``)."""
