"""Exceptions raised for bad input: every one names the file (if any) and the fault."""

from __future__ import annotations

from pathlib import Path


class MeshDataError(ValueError):
    """A mesh or mesh file is unusable: the message says which one and what is wrong."""

    def __init__(self, fault: str, source: str | Path | None = None):
        self.fault = fault
        self.source = None if source is None else str(source)
        message = fault if self.source is None else f"{self.source}: {fault}"
        super().__init__(message)
