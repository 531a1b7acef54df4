"""The paper: its numbers, the experiment, singularities, symbolic derivation, reproduction."""
