"""SymPy derivation of the paper's equations and the generator of homovis/generated/."""
