"""Score maps: every cell of a terrain scored for one heading, fast and checked, and its zoom."""
