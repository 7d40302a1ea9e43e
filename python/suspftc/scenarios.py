"""The scenarios shipped with suspftc (the source tree's scenarios/ folder).

    suspftc.scenarios.paper("active")          scenarios/paper/active.yaml
    suspftc.scenarios.paper("heave-fault", set={"duration_s": 2.0})
    suspftc.scenarios.load("examples/iso-road")
    suspftc.scenarios.names("paper")           ["active", "force-fault", ...]
    suspftc.scenarios.path("campaigns/sensor-faults")   the file, e.g. for Campaign

An installed package holds its own copy (suspftc/data/scenarios); the build tree's package
reads the source tree's, so that an edit there is seen at once.
"""
from __future__ import annotations

import os
from typing import List

from . import load_scenario, Scenario, Sets


def directory() -> str:
    """The folder the shipped scenarios are read from."""
    installed = os.path.join(os.path.dirname(os.path.abspath(__file__)), "data", "scenarios")
    if os.path.isdir(installed):
        return installed
    try:
        from ._build_tree import SCENARIOS_DIR
    except ImportError:
        raise FileNotFoundError(
            f"no shipped scenarios: {installed} is missing (install the package with "
            "cmake --install, or import it from the build tree)") from None
    return SCENARIOS_DIR


def names(group: str = "paper") -> List[str]:
    """The scenarios of a group (paper, examples, faults, fleets, campaigns), by name."""
    folder = os.path.join(directory(), group)
    if not os.path.isdir(folder):
        groups = sorted(d for d in os.listdir(directory())
                        if os.path.isdir(os.path.join(directory(), d)))
        raise ValueError(f"'{group}' is not a scenario group; expected one of: {', '.join(groups)}")
    return sorted(f[:-5] for f in os.listdir(folder) if f.endswith(".yaml"))


def path(name: str) -> str:
    """The file of a shipped scenario or campaign spec, "group/name" (".yaml" optional)."""
    group, _, base = name.rpartition("/")
    if not group:
        raise ValueError(f"'{name}': expected group/name, e.g. paper/active")
    base = base[:-5] if base.endswith(".yaml") else base
    known = names(group)
    if base not in known:
        raise ValueError(f"'{base}' is not a scenario of {group}; expected one of: "
                         f"{', '.join(known)}")
    return os.path.join(directory(), group, base + ".yaml")


def load(name: str, set: Sets = None) -> Scenario:
    """A shipped scenario ("group/name") with overrides, as load_scenario."""
    return load_scenario(path(name), set=set)


def paper(name: str = "active", set: Sets = None) -> Scenario:
    """One of the paper's scenarios: active, passive, observer, heave-fault, heave-fault-ftc,
    force-fault (scenarios/paper/)."""
    return load("paper/" + name, set=set)
