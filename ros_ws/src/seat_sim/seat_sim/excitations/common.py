"""Run settings read by more than one excitation kind (common.yaml; each kind lists the ones
it reads in its ``run_settings``; the registry merges them into one table with the kinds that
use them).
"""

from __future__ import annotations

from seat_common.settings import load_specs

COMMON_SETTINGS = load_specs("seat_sim.excitations", "common.yaml")
AMPLITUDE_MM = COMMON_SETTINGS["amplitude_mm"]
RMS_MPS2 = COMMON_SETTINGS["rms_mps2"]
F_START = COMMON_SETTINGS["f_start"]
F_END = COMMON_SETTINGS["f_end"]
SWEEP_DURATION = COMMON_SETTINGS["sweep_duration"]
SEED = COMMON_SETTINGS["seed"]
