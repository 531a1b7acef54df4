"""Applications: path tracking, comparison of inverses, the atlas, constrained planning."""
