"""Scenario loading: the CLI's validation and one-line errors (raised as uavpursuit.InputError)."""
from __future__ import annotations

import os

from . import _core

Scenario = _core.Scenario
InputError = _core.InputError
InputError.__doc__ = ("Bad input (a scenario, policy file, override or argument that breaks a rule): the CLI's one-line "
                      "message naming the file, the key and the rule. A ValueError.")


def load_scenario(path="3v1_fan", overrides=None, comms: str = "") -> Scenario:
    """Loads a scenario YAML, or a shipped scenario by name ('3v1_fan', '5v2', ...).

    overrides: a dict merged key by key over the file, e.g. {"rules": {"capture_radius_m": 80}} (the file's
    layout, docs/design.md "Scenario files"); comms: a channel override as `eval --comms` takes it
    ("loss: 0.2, latency_s: 0.5", "perfect"). Bad input raises InputError with the CLI's message."""
    return _core.load_scenario(os.fspath(path), overrides, comms or "")


def as_scenario(s, overrides=None, comms: str = "") -> Scenario:
    if isinstance(s, Scenario):
        if overrides or comms:
            raise ValueError("overrides/comms apply when loading: pass a path or name, not a Scenario")
        return s
    return load_scenario(s, overrides, comms)
