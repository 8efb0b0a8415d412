"""Raising the package's errors from Python code."""

from __future__ import annotations

from ._casimir import SceneError


def scene_error(key: str, message: str) -> SceneError:
    """A ``SceneError`` about ``key``, worded as the command line words it."""
    err = SceneError(f"{key}: {message}")
    err.key = key
    err.message = message
    return err
