"""Utilities every layer uses: errors, argument checks, resource limits, JSON, compilation."""
