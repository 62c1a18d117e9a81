"""Batched records: frozen dataclasses whose fields are arrays with one row per record."""

from __future__ import annotations

from dataclasses import fields

import numpy as np


class RowRecords:
    """Mixin for a frozen dataclass of arrays that share their first axis (one row per record)."""

    def __len__(self) -> int:
        return len(getattr(self, fields(self)[0].name))

    def select(self, index: np.ndarray):
        """The rows at ``index`` (int array or bool mask), in that order, as the same type."""
        return type(self)(**{f.name: getattr(self, f.name)[index] for f in fields(self)})

    @classmethod
    def concat(cls, parts: list):
        """The rows of ``parts`` (a non-empty list of this type) one after another."""
        return cls(**{f.name: np.concatenate([getattr(p, f.name) for p in parts]) for f in fields(cls)})
