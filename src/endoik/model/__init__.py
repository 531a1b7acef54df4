"""The model: driftless systems, bases of the controls, integrators, the kinematics (3)–(7)."""
