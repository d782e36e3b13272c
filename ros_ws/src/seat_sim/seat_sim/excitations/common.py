"""Run settings read by more than one excitation kind (each kind lists the ones it reads in
its ``run_settings``; the registry merges them into one table with the kinds that use them).
"""

from __future__ import annotations

from seat_common.settings import SettingSpec

AMPLITUDE_MM = SettingSpec("amplitude_mm", 5.0, "mm", "floor displacement amplitude", 0.0, 500.0)
RMS_MPS2 = SettingSpec("rms_mps2", 2.0, "m/s^2", "floor acceleration r.m.s.", 0.0, 100.0)
F_START = SettingSpec("f_start", 0.5, "Hz", "sweep start frequency", 0.01, 500.0)
F_END = SettingSpec("f_end", 20.0, "Hz", "sweep end frequency", 0.01, 500.0)
SWEEP_DURATION = SettingSpec("sweep_duration", 60.0, "s", "length of one sweep", 0.1, 86400.0)
SEED = SettingSpec("seed", 0, "-", "random generator seed, replayed by reset", 0, 2**31 - 1)
