"""The installed package's version, read once from its metadata (pyproject.toml is the one place it is set)."""

from __future__ import annotations

from importlib import metadata


def package_version() -> str:
    try:
        return metadata.version("crabster_plan")
    except metadata.PackageNotFoundError:  # run from a source tree that was never installed
        return "0+unknown"
