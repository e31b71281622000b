"""Exceptions of js10_env: every bad input raises one of these with the argument named."""

from __future__ import annotations


class Js10Error(Exception):
    """Base class of all js10_env errors."""


class ConfigError(Js10Error, ValueError):
    """A configuration value (gain, limit, option, model parameter) is not allowed."""


class InputError(Js10Error, ValueError):
    """A runtime input (state, command, action, wrench) has the wrong shape or is not finite."""


class ModelFileError(Js10Error, FileNotFoundError):
    """A model file is missing or cannot be read."""
