"""Right inverses of the Jacobian and augmenting maps (eqs. 11–26)."""
