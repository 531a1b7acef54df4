"""Pictures of motions and runs."""
