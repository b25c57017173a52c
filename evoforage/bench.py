"""``evoforage bench``: where the time of a fitness evaluation goes (filled in by issue 4)."""

from __future__ import annotations


def register(subparsers) -> None:
    pass
