"""Named blocks of a flat decision vector, and constraint rows with their bounds and names.

A transcription's decision vector is a concatenation of named blocks (scalars such as
``stiffness``, the ``durations`` vector, each segment's collocation states); :class:`Layout`
is the one place where such a vector is sliced, packed and unpacked. :class:`Rows` collects
constraint expressions with their bounds and names in the order they are added.
"""

from __future__ import annotations

import numpy as np

__all__ = ["Layout", "Rows"]


class Layout:
    """Named blocks of a flat vector: the one place where the vector is sliced."""

    def __init__(self):
        self.blocks = {}
        self.size = 0

    def add(self, name, shape):
        shape = tuple(shape)
        n = int(np.prod(shape)) if shape else 1
        self.blocks[name] = (self.size, shape)
        self.size += n
        return name

    def indices(self, name) -> np.ndarray:
        start, shape = self.blocks[name]
        n = int(np.prod(shape)) if shape else 1
        return np.arange(start, start + n).reshape(shape) if shape else np.array(start)

    def symbols(self, vector):
        """``{name: array of symbols}`` views of a symbolic vector."""
        out = {}
        for name, (start, shape) in self.blocks.items():
            n = int(np.prod(shape)) if shape else 1
            flat = [vector[start + i] for i in range(n)]
            out[name] = np.array(flat, dtype=object).reshape(shape) if shape else flat[0]
        return out

    def unpack(self, vector) -> dict:
        vector = np.asarray(vector, float).ravel()
        out = {}
        for name, (start, shape) in self.blocks.items():
            n = int(np.prod(shape)) if shape else 1
            block = vector[start:start + n]
            out[name] = block.reshape(shape) if shape else float(block[0])
        return out

    def pack(self, values: dict, fill=0.0) -> np.ndarray:
        vector = np.full(self.size, fill, float)
        for name, value in values.items():
            start, shape = self.blocks[name]
            n = int(np.prod(shape)) if shape else 1
            vector[start:start + n] = np.broadcast_to(np.asarray(value, float), shape).ravel()
        return vector


class Rows:
    """Constraint rows with bounds and names, in the order they are added."""

    def __init__(self):
        self.g, self.lbg, self.ubg, self.names = [], [], [], []

    def add(self, expr, lo, hi, name):
        self.g.append(expr)
        self.lbg.append(lo)
        self.ubg.append(hi)
        self.names.append(name)

    def equal(self, expr, name):
        self.add(expr, 0.0, 0.0, name)
