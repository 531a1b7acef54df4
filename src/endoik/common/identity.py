"""Values derived from an immutable object, kept while the object lives."""

from __future__ import annotations

import weakref


class IdentityCache:
    """``build(obj)`` computed once per live object and found again by identity.

    For objects that are immutable but costly to hash (an equinox module hashes by
    flattening itself, a cost on every call): the entry is keyed by ``id`` and
    checked against a weak reference, so a new object at a recycled address is
    built afresh.  Past ``limit`` entries the cache starts over.
    """

    __slots__ = ("_entries", "_limit")

    def __init__(self, limit: int = 256):
        self._entries: dict = {}
        self._limit = limit

    def get(self, obj, build):
        hit = self._entries.get(id(obj))
        if hit is not None and hit[0]() is obj:
            return hit[1]
        if len(self._entries) > self._limit:
            self._entries.clear()
        value = build(obj)
        self._entries[id(obj)] = (weakref.ref(obj), value)
        return value
