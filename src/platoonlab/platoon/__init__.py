"""Platoon: paths with arc length, Algorithm 1 references, gap measures (docs/model.md §8)."""

from platoonlab.platoon.path import Path, circle, from_csv, lemniscate

__all__ = ["Path", "circle", "from_csv", "lemniscate"]
