"""The version of endoik (a leaf, so that any module may report it)."""

__version__ = "0.1.0"
