"""Floor (base) excitations for the seat model (no ROS): a registry of kinds, one module each.

A kind is an :class:`Excitation` subclass decorated with :func:`register` in a module of
this package (found and imported here, so a new kind is one new file) or anywhere else that
is imported before the settings tables are read. Its ``run_settings`` and ``arguments``
become the simulator's parameters, the simulate flags and ``excitation_arguments``.
"""

from __future__ import annotations

import importlib
import pkgutil

from .adams import adams_sweep, adams_sweep_derivatives, adams_sweep_phase, step5, step5_derivatives
from .base import Excitation
from .iso7096 import (
    ISO7096_CLASSES,
    Iso7096Em,
    iso7096_band_rms,
    iso7096_spectrum_rms,
    iso7096_target_psd,
)
from .noise import ShapedNoise, sos_noise_gain
from .random import BandLimitedRandom
from .registry import (
    build,
    kind_class,
    kinds,
    make_excitation,
    register,
    settings_table,
    unregister,
)
from .replay import ReplayExcitation, load_replay
from .rms_sweep import RmsSweep
from .sine import SineDwell
from .sweep import PAPER_SWEEP_ARGS, AdamsSweep, paper_sweep

for _module in pkgutil.iter_modules(__path__):  # a kind in a new file of this package
    importlib.import_module(f"{__name__}.{_module.name}")

EXCITATION_KINDS: tuple[str, ...] = kinds()  # the kinds of this package

__all__ = [
    "EXCITATION_KINDS",
    "ISO7096_CLASSES",
    "PAPER_SWEEP_ARGS",
    "AdamsSweep",
    "BandLimitedRandom",
    "Excitation",
    "Iso7096Em",
    "ReplayExcitation",
    "RmsSweep",
    "ShapedNoise",
    "SineDwell",
    "adams_sweep",
    "adams_sweep_derivatives",
    "adams_sweep_phase",
    "build",
    "iso7096_band_rms",
    "iso7096_spectrum_rms",
    "iso7096_target_psd",
    "kind_class",
    "kinds",
    "load_replay",
    "make_excitation",
    "paper_sweep",
    "register",
    "settings_table",
    "sos_noise_gain",
    "step5",
    "step5_derivatives",
    "unregister",
]
