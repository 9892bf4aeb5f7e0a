"""Scene lookup by name: the built-in scenes plus any registered by other packages
through the ``isfaa.scenes`` entry-point group (value: ``module:SceneClass``)."""
from __future__ import annotations

from importlib.metadata import entry_points

from ..params import ParameterError
from .base import Scene
from .burn_box import BurnBox
from .freefall import FreeFall
from .heat_pulse import HeatPulseScene
from .sedov import Sedov
from .wd_accretion import WDAccretion
from .wd_ignition import WDIgnition
from .white_dwarf import WhiteDwarf

BUILTIN = (Sedov, FreeFall, HeatPulseScene, WhiteDwarf, WDAccretion, BurnBox, WDIgnition)


def available_scenes() -> dict[str, Scene]:
    scenes = {cls.name: cls() for cls in BUILTIN}
    for ep in entry_points(group="isfaa.scenes"):
        cls = ep.load()
        if not (isinstance(cls, type) and issubclass(cls, Scene)):
            raise TypeError(f"entry point '{ep.name}' does not name a Scene subclass")
        scenes.setdefault(cls.name, cls())
    return scenes


def get_scene(name: str) -> Scene:
    scenes = available_scenes()
    if name not in scenes:
        raise ParameterError(f"unknown scene '{name}'; available: {', '.join(sorted(scenes))}")
    return scenes[name]
