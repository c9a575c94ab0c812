"""homovis runtime."""
