"""Tests of seat_sim.excitations: floor excitation streams (pure numpy/scipy, no ROS)."""

import math

import numpy as np
import pytest
from scipy import integrate, signal

from seat_sim.excitations import (
    EXCITATION_KINDS,
    ISO7096_CLASSES,
    AdamsSweep,
    BandLimitedRandom,
    Iso7096Em,
    ReplayExcitation,
    RmsSweep,
    SineDwell,
    adams_sweep,
    adams_sweep_phase,
    iso7096_band_rms,
    iso7096_spectrum_rms,
    iso7096_target_psd,
    make_excitation,
    paper_sweep,
    sos_noise_gain,
    step5,
    step5_derivatives,
)

pytestmark = pytest.mark.unit

TWO_PI = 2.0 * math.pi


def _sine_record(fs=500.0, seconds=20.0, freq=3.0, amp=1.5, offset=9.81):
    t = np.arange(round(seconds * fs)) / fs
    return offset + amp * np.sin(TWO_PI * freq * t)


# ---------------------------------------------------------------- streaming contract

CHUNK_CASES = [
    ("sine", {"frequency_hz": 3.3, "amplitude_m": 0.004, "ramp_s": 0.5, "duration_s": 3.0}),
    ("sine", {"frequency_hz": 1.7, "amplitude_m": 0.002}),
    ("sweep", {}),
    ("sweep", {"quantity": "velocity", "duration_s": 2.0}),
    ("rms_sweep", {"duration_s": 10.0, "law": "log"}),
    ("random", {"duration_s": 5.0, "seed": 3}),
    ("em", {"em_class": "EM7", "duration_s": 5.0, "seed": 4}),
    ("em", {"em_class": "EM5", "seed": 4, "oversample": 1}),
    ("replay", {"samples_mps2": _sine_record(seconds=4.0), "source_fs": 500.0}),
    ("replay", {"samples_mps2": _sine_record(seconds=4.0), "source_fs": 333.3, "loop": True}),
]


@pytest.mark.parametrize(("kind", "params"), CHUNK_CASES)
def test_chunking_invariance_and_reset(kind, params):
    fs = 200.0
    exc = make_excitation(kind, fs, **params)
    assert exc.name == kind
    total = 4321  # runs past the end of the finite streams
    acc_all, freq_all = exc.generate(total)
    assert acc_all.shape == freq_all.shape == (total,)
    assert np.all(np.isfinite(acc_all))
    assert np.any(acc_all != 0.0)
    assert exc.samples_done == total

    exc.reset()
    assert exc.samples_done == 0
    parts = [exc.generate(n) for n in (0, 1, 7, 256, 1000, 3, total - 1267)]
    acc = np.concatenate([p[0] for p in parts])
    freq = np.concatenate([p[1] for p in parts])
    np.testing.assert_array_equal(acc, acc_all)
    np.testing.assert_array_equal(freq, freq_all)  # NaN positions must match too

    if exc.n_samples is not None and not getattr(exc, "loop", False):
        end = exc.n_samples
        assert end == round(exc.duration_s * fs)
        if end < total:
            assert np.all(acc_all[end:] == 0.0)
            assert np.all(np.isnan(freq_all[end:]))
            assert exc.finished


def test_random_kinds_are_seeded():
    for kind, extra in (("random", {}), ("em", {"em_class": "EM3"})):
        a = make_excitation(kind, 200.0, seed=11, **extra).generate(2000)[0]
        b = make_excitation(kind, 200.0, seed=11, **extra).generate(2000)[0]
        c = make_excitation(kind, 200.0, seed=12, **extra).generate(2000)[0]
        np.testing.assert_array_equal(a, b)
        assert np.max(np.abs(a - c)) > 0.1 * np.std(a)


def test_none_seed_is_kept_for_reset():
    exc = BandLimitedRandom(200.0, 1.0, 10.0, 1.0, seed=None)
    first = exc.generate(500)[0]
    exc.reset()
    np.testing.assert_array_equal(exc.generate(500)[0], first)


# ---------------------------------------------------------------- sine dwell


def test_sine_dwell_amplitude_and_frequency():
    fs, f, x_amp = 1000.0, 2.0, 0.005
    exc = SineDwell(fs, f, x_amp, duration_s=10.0)
    acc, freq = exc.generate(exc.n_samples)
    t = np.arange(acc.size) / fs
    peak = (TWO_PI * 2.0) ** 2 * 0.005  # 0.78957 m/s^2
    assert exc.acceleration_amplitude_mps2 == pytest.approx(peak, rel=1e-12)
    np.testing.assert_allclose(acc, -peak * np.sin(TWO_PI * f * t), rtol=0, atol=1e-12)
    assert np.max(np.abs(acc)) == pytest.approx(peak, rel=1e-4)
    assert np.sqrt(np.mean(acc**2)) == pytest.approx(peak / math.sqrt(2.0), rel=1e-4)
    spec = np.abs(np.fft.rfft(acc))
    assert np.fft.rfftfreq(acc.size, 1.0 / fs)[np.argmax(spec)] == pytest.approx(2.0)
    assert np.all(freq == 2.0)


def test_sine_dwell_ramp_is_smooth_and_exact():
    fs, f, x_amp = 2000.0, 1.5, 0.005
    exc = SineDwell(fs, f, x_amp, ramp_s=1.0)
    acc = exc.generate(round(3.0 * fs))[0]
    t = np.arange(acc.size) / fs
    disp, vel, acc_k = exc.kinematics_at(t)
    np.testing.assert_array_equal(acc, acc_k)
    assert acc[0] == 0.0 and disp[0] == 0.0 and vel[0] == 0.0
    steady = t >= 1.0
    w = TWO_PI * f
    np.testing.assert_allclose(acc[steady], -(w**2) * x_amp * np.sin(w * t[steady]), atol=1e-12)
    num = np.gradient(np.gradient(disp, t), t)
    inner = slice(5, -5)
    assert np.max(np.abs(num[inner] - acc[inner])) < 1e-4 * np.max(np.abs(acc))
    # half-way up the ramp the displacement envelope is STEP5(0.5) = 0.5
    assert np.max(np.abs(disp[(t > 0.4) & (t < 0.6)])) <= 0.5 * x_amp * 1.2


# ---------------------------------------------------------------- ADAMS SWEEP


def test_step5_values():
    # STEP5 = h0 + dh L^3 (10 - 15 L + 6 L^2)
    x = np.array([-1.0, 0.0, 0.25, 0.5, 0.75, 1.0, 2.0])
    np.testing.assert_allclose(
        step5(x, 0.0, 0.0, 1.0, 1.0), [0, 0, 0.103515625, 0.5, 0.896484375, 1, 1], atol=1e-15
    )
    # shifted and scaled: x0 = 2, x1 = 6, h0 = 2, h1 = -1 at L = 0.25 -> 2 - 3 * 0.103515625
    assert step5(3.0, 2.0, 2.0, 6.0, -1.0) == pytest.approx(2.0 - 3.0 * 0.103515625, abs=1e-15)
    _h, d1, d2 = step5_derivatives(np.array([0.5, 0.25, 0.0, 2.5]), 0.0, 0.0, 2.0, 1.0)
    # L = 0.25: dh/dx = 30 L^2 (1-L)^2 / 2 = 0.52734375; L = 0.125: 60 L (1-L)(1-2L) / 4
    assert d1[0] == pytest.approx(30 * 0.25**2 * 0.75**2 / 2.0)
    assert d2[1] == pytest.approx(60 * 0.125 * 0.875 * 0.75 / 4.0)
    assert d1[2] == d1[3] == d2[2] == d2[3] == 0.0


def test_sweep_phase_hand_values():
    # x0 = 1, f0 = 0.5, x1 = 3, f1 = 4.5 -> (f1 - f0)/(2 (x1 - x0)) = 1
    x = np.array([0.5, 2.0, 3.0, 4.0])
    phi, dphi, d2phi = adams_sweep_phase(x, 1.0, 0.5, 3.0, 4.5)
    # 0.5*0.5; 0.5*1 + 1*1 + 0.5; 0.5*2 + 1*4 + 0.5 = 4.5*3 - 4*4/2; 4.5*4 - 8
    np.testing.assert_allclose(phi, [0.25, 2.0, 5.5, 10.0], atol=1e-14)
    np.testing.assert_allclose(dphi, [0.5, 2.5, 4.5, 4.5], atol=1e-14)
    np.testing.assert_allclose(d2phi, [0.0, 2.0, 0.0, 0.0], atol=1e-14)


def test_sweep_phase_continuity_at_x0_and_x1():
    x0, f0, x1, f1 = 0.7, 0.3, 5.2, 17.0
    eps = 1e-9
    for xb in (x0, x1):
        phi, dphi, _ = adams_sweep_phase(np.array([xb - eps, xb, xb + eps]), x0, f0, x1, f1)
        assert abs(phi[2] - phi[0]) < 2.1 * eps * max(f0, f1) + 1e-12
        assert abs(phi[1] - phi[0]) < 1.1 * eps * max(f0, f1) + 1e-12
        assert abs(dphi[2] - dphi[0]) < 1e-6


def test_adams_sweep_hand_value():
    # x = 1.25: phi = 0.5*0.25 + 1*0.0625 + 0.5 = 0.6875 cycles; ramp L = 0.5 -> 0.5
    v = adams_sweep(np.array([0.5, 1.0, 1.25]), 5.0, 1.0, 0.5, 3.0, 4.5, 0.5)
    assert v[0] == 0.0 and v[1] == 0.0  # zero before/at x0 (ramp not started)
    assert v[2] == pytest.approx(5.0 * 0.5 * -0.9238795325112867, abs=1e-12)


def test_paper_sweep_preset():
    exc = paper_sweep(100.0)
    assert exc.duration_s == 20.0 and exc.n_samples == 2000
    assert exc.quantity == "displacement" and exc.amplitude_si == pytest.approx(0.005)
    acc, freq = exc.generate(exc.n_samples)
    # t = 10 s: phi = 0.1*10 + 19.9/40*100 = 50.75 cycles -> sin = -1; f = 0.1 + 19.9/2
    disp = exc.sweep_at(10.0)
    assert disp == pytest.approx(-0.005, abs=1e-12)
    assert freq[1000] == pytest.approx(10.05, abs=1e-12)
    # cos(2 pi 50.75) = 0, so the acceleration is +A (2 pi f)^2 there
    assert acc[1000] == pytest.approx(0.005 * (TWO_PI * 10.05) ** 2, rel=1e-9)
    assert freq[0] == pytest.approx(0.1) and acc[0] == 0.0
    assert paper_sweep(100.0, duration_s=10.0).n_samples == 1000


def test_sweep_analytic_acceleration_matches_numerical():
    fs = 20000.0
    exc = AdamsSweep(fs, 5.0, 0.5, 0.2, 4.0, 12.0, 0.3, duration_s=5.0)
    t = np.arange(exc.n_samples) / fs
    disp, _, acc_k = exc.kinematics_at(t)
    acc, freq = exc.generate(exc.n_samples)
    np.testing.assert_array_equal(acc, acc_k)
    num = np.gradient(np.gradient(disp, t), t)
    keep = np.ones(t.size, bool)
    keep[:4] = keep[-4:] = False
    keep[np.abs(t - 4.0) < 4.0 / fs] = False  # phi'' jumps at x1: acceleration steps there
    err = np.max(np.abs(num[keep] - acc[keep]))
    assert err < 1e-4 * np.max(np.abs(acc))  # max |acc| ~ (2 pi 12)^2 * 5 mm = 28 m/s^2
    # the frequency output is d phi/dt (phi' has a kink at x0 too)
    keep[np.abs(t - 0.5) < 4.0 / fs] = False
    phi = adams_sweep_phase(t, 0.5, 0.2, 4.0, 12.0)[0]
    np.testing.assert_allclose(np.gradient(phi, t)[keep], freq[keep], atol=1e-6)


def test_sweep_quantities():
    fs = 5000.0
    t = np.arange(round(3.0 * fs)) / fs
    acc_q = AdamsSweep(fs, 2.0, 0.0, 1.0, 3.0, 6.0, 0.1, quantity="acceleration",
                       amplitude_unit_scale=1.0)  # fmt: skip
    np.testing.assert_allclose(acc_q.generate(t.size)[0], acc_q.sweep_at(t), atol=0)
    vel_q = AdamsSweep(fs, 2.0, 0.0, 1.0, 3.0, 6.0, 0.1, quantity="velocity")
    num = np.gradient(vel_q.sweep_at(t), t)
    acc = vel_q.generate(t.size)[0]
    assert np.max(np.abs(num[3:-3] - acc[3:-3])) < 1e-3 * np.max(np.abs(acc))
    with pytest.raises(ValueError):
        vel_q.kinematics_at(t)


# ---------------------------------------------------------------- r.m.s. sweep


def test_rms_sweep_level_frequency_and_continuity():
    fs = 200.0
    exc = RmsSweep(fs)  # 0.5 -> 20 Hz, 2 m/s^2 r.m.s., 60 s, linear, 1 s ramps
    acc, freq = exc.generate(exc.n_samples)
    t = np.arange(acc.size) / fs
    steady = (t >= 1.0) & (t <= 59.0)
    rms = np.sqrt(np.mean(acc[steady] ** 2))
    assert rms == pytest.approx(2.0, rel=0.01)
    assert np.max(np.abs(acc)) <= 2.0 * math.sqrt(2.0) * (1 + 1e-12)
    assert freq[0] == 0.5
    assert abs(freq[-1] - 20.0) <= 19.5 / exc.n_samples + 1e-12
    assert exc.frequency_at(0.0) == 0.5 and exc.frequency_at(60.0) == pytest.approx(20.0)
    assert exc.frequency_at(30.0) == pytest.approx(10.25)
    # quiet start and end
    assert acc[0] == 0.0 and abs(acc[-1]) < 1e-4
    assert np.all(np.abs(acc) <= exc.amplitude_mps2 * exc.envelope_at(t) + 1e-12)
    # continuous phase: no sample step larger than a tone at the local frequency allows
    # (sin(2 pi f(t) t) would reach 39.5 Hz and break this)
    bound = exc.amplitude_mps2 * TWO_PI * 20.0 / fs
    assert np.max(np.abs(np.diff(acc))) <= 1.01 * bound
    np.testing.assert_allclose(np.gradient(exc.phase_at(t), t)[1:-1], freq[1:-1], rtol=1e-6)


def test_rms_sweep_log_law():
    exc = RmsSweep(500.0, law="log", duration_s=30.0, ramp_s=0.5)
    assert exc.frequency_at(15.0) == pytest.approx(math.sqrt(0.5 * 20.0))
    t = np.linspace(0.0, 30.0, 30001)
    np.testing.assert_allclose(np.gradient(exc.phase_at(t), t)[1:-1],
                               exc.frequency_at(t)[1:-1], rtol=1e-5)  # fmt: skip
    acc = exc.generate(exc.n_samples)[0]
    tt = np.arange(acc.size) / 500.0
    assert np.sqrt(np.mean(acc[(tt > 0.5) & (tt < 29.5)] ** 2)) == pytest.approx(2.0, rel=0.01)


# ---------------------------------------------------------------- ISO 7096


def test_iso7096_table_and_target_values():
    assert set(ISO7096_CLASSES) == {f"EM{i}" for i in range(1, 10)}
    # EM1 at 2 Hz: (4/3)^8 = 9.98872 -> HP^2 = 0.908996; (0.8)^8 = 0.167772 -> LP^2 = 0.856331
    assert iso7096_target_psd("EM1", 2.0) == pytest.approx(2.82 * 0.908996 * 0.856331, rel=1e-5)
    assert iso7096_target_psd("em1", np.array([0.0]))[0] == 0.0
    assert iso7096_band_rms("EM5") == 1.94 and ISO7096_CLASSES["EM5"]["band_hz"][1] == 17.78
    # the spectra reproduce the nominal band r.m.s. ...
    for c in ("EM1", "EM2", "EM3", "EM4", "EM5", "EM8", "EM9"):
        assert iso7096_spectrum_rms(c) == pytest.approx(iso7096_band_rms(c), rel=0.02), c
    # ... except EM7 (NOTES: integrates to about 2.26, nominal 2.36) and EM6, whose nominal
    # 1.65 is its integral over 0.89-17.78 Hz rather than 0.89-11.22 Hz
    assert iso7096_spectrum_rms("EM7") == pytest.approx(2.255, abs=0.005)
    assert iso7096_spectrum_rms("EM6") == pytest.approx(1.417, abs=0.005)
    assert iso7096_spectrum_rms("EM6", (0.89, 17.78)) == pytest.approx(1.65, abs=0.005)


@pytest.mark.parametrize("em_class", sorted(ISO7096_CLASSES))
def test_iso7096_realised_psd_matches_target(em_class):
    # The exact PSD of the digital stream, in the class band where the target is significant.
    lo, hi = ISO7096_CLASSES[em_class]["band_hz"]
    f = np.linspace(lo, hi, 1500)
    g = iso7096_target_psd(em_class, f)
    sig = g >= 0.05 * g.max()
    exc = Iso7096Em(200.0, em_class)
    assert exc.oversample == 5
    assert np.max(np.abs(exc.realised_psd(f)[sig] / g[sig] - 1.0)) < 0.01


def test_iso7096_plain_bilinear_warping_is_visible():
    # Without oversampling a 200 Hz bilinear design of EM5 (first-order low-pass) is ~5 % low
    # at the top of its band: the reason for the internal 1 kHz shaping rate.
    f = np.array([17.78])
    plain = Iso7096Em(200.0, "EM5", oversample=1).realised_psd(f)[0]
    assert plain / iso7096_target_psd("EM5", f)[0] < 0.97


def _generator_psd(exc, f):
    """Exact one-sided PSD of an Iso7096Em stream from its own noise level and filters: white
    noise of variance sigma^2 at fs_i has the one-sided PSD 2 sigma^2 / fs_i; keeping every
    m-th sample folds the images f + k fs (k < m) of the shaped PSD onto 0..fs/2.
    """
    f = np.asarray(f, dtype=float)
    total = np.zeros(f.shape)
    for k in range(exc.oversample):
        fk = f + k * exc.fs
        h = signal.sosfreqz(exc._sos, worN=fk, fs=exc.internal_fs)[1]
        if exc._aa_sos is not None:
            h = h * signal.sosfreqz(exc._aa_sos, worN=fk, fs=exc.internal_fs)[1]
        total += 2.0 * exc._sigma**2 / exc.internal_fs * np.abs(h) ** 2
    return total


@pytest.mark.parametrize("em_class", sorted(ISO7096_CLASSES))
def test_iso7096_generator_is_exact(em_class):
    # the stream's PSD, from the generator's sigma and filters (sosfreqz), is the target in the
    # class band; its variance, sigma^2 times the chain's noise gain, is the target's power
    fs = 200.0
    exc = Iso7096Em(fs, em_class)
    lo, hi = exc.band_hz
    f = np.linspace(lo, hi, 1500)
    g = iso7096_target_psd(em_class, f)
    sig = g >= 0.05 * g.max()
    psd = _generator_psd(exc, f)
    assert np.max(np.abs(psd[sig] / g[sig] - 1.0)) < 0.01
    np.testing.assert_allclose(exc.realised_psd(f), psd, rtol=1e-12)
    chain = np.vstack([exc._sos, exc._aa_sos])
    variance = exc._sigma**2 * sos_noise_gain(chain)
    grid = np.linspace(0.0, fs / 2, 100_001)
    assert variance == pytest.approx(integrate.trapezoid(_generator_psd(exc, grid), grid), rel=1e-5)
    # the anti-alias low-pass at 0.4 fs removes the target's tail above it (EM5: 1 %)
    assert variance == pytest.approx(iso7096_spectrum_rms(em_class, (0.0, 0.4 * fs)) ** 2, rel=0.01)
    assert exc.spectrum_band_rms_mps2 == pytest.approx(iso7096_spectrum_rms(em_class))


def test_iso7096_generated_psd_and_band_rms():
    """60 s of EM6 against the exact PSD: the mean square, and the power in three sub-bands of
    the class band that hold a third of its power each.

    Tolerance: each periodogram bin of a Gaussian stream is G_k chi^2_2 / 2 (relative variance
    1), independent of the others for a record much longer than the correlation time, so a
    sum over bins k has the relative standard deviation eps = sqrt(sum G_k^2) / sum G_k
    (1 / sqrt(n) for n bins of equal G: n averages); the checks allow 4 eps. By Parseval
    the mean square is the sum over every bin.
    """
    fs, settle_s, seconds = 200.0, 2.0, 60.0
    exc = Iso7096Em(fs, "EM6", seed=106)
    n0, n = round(settle_s * fs), round(seconds * fs)
    x = np.concatenate([exc.generate(m)[0] for m in (n0 + 1234, n - 1234)])[n0:]
    f = np.fft.rfftfreq(n, 1.0 / fs)[1:-1]  # df = 1 / 60 s
    p = 2.0 * np.abs(np.fft.rfft(x)[1:-1]) ** 2 / (fs * n)  # one-sided periodogram
    g = iso7096_target_psd("EM6", f)  # what the stream must realise (exact to 0.2 %)

    def close(estimate, expected, gk, what):
        eps = math.sqrt(np.sum(gk**2)) / np.sum(gk)
        assert abs(estimate / expected - 1.0) < 4.0 * eps, (what, estimate / expected, eps)

    close(np.mean(x**2), np.sum(g) / seconds, g, "mean square")
    band = np.flatnonzero((f >= exc.band_hz[0]) & (f <= exc.band_hz[1]))
    thirds = np.searchsorted(np.cumsum(g[band]) / np.sum(g[band]), [1 / 3, 2 / 3])
    for sel in np.split(band, thirds):
        close(np.sum(p[sel]), np.sum(g[sel]), g[sel], f"{f[sel[0]]:.2f}-{f[sel[-1]]:.2f} Hz")


# ---------------------------------------------------------------- band-limited random


def _em_cascade(em_class, fs=200.0):
    exc = Iso7096Em(fs, em_class)
    return np.vstack([exc._sos, exc._aa_sos])


@pytest.mark.parametrize(
    "sos",
    [
        signal.butter(4, [0.5, 20.0], btype="bandpass", fs=200.0, output="sos"),
        signal.butter(3, 5.0, fs=100.0, output="sos"),
        # poles close to z = 1: a narrow low band at a high rate, the EM cascades at 1 kHz
        signal.butter(4, [0.5, 5.0], btype="bandpass", fs=2000.0, output="sos"),
        _em_cascade("EM7"),
        _em_cascade("EM1"),
    ],
    ids=["bandpass_200", "lowpass_100", "bandpass_2000", "em7_1000", "em1_1000"],
)
def test_noise_gain_is_exact(sos):
    # independent of any impulse response: the mean of |H|^2 over the unit circle (the
    # trapezoidal rule, exact to rounding for 2^18 points once h has decayed within them)
    _, h = signal.sosfreqz(sos, worN=2**18, whole=True)
    assert sos_noise_gain(sos) == pytest.approx(np.mean(np.abs(h) ** 2), rel=1e-9)


def test_band_limited_random_rms_and_flat_psd():
    fs = 200.0
    exc = BandLimitedRandom(fs, 0.5, 20.0, 1.0, seed=5)
    x = exc.generate(round(600 * fs))[0]
    assert np.sqrt(np.mean(x**2)) == pytest.approx(1.0, rel=0.03)
    f, p = signal.welch(x, fs=fs, nperseg=round(20 * fs))
    inband = (f >= 2.0) & (f <= 15.0)
    assert np.mean(p[inband]) == pytest.approx(exc.psd_level, rel=0.05)
    assert np.max(p[inband]) < 1.5 * exc.psd_level  # flat: no bump inside the band
    assert np.mean(p[(f > 40.0) & (f < 60.0)]) < 0.01 * exc.psd_level
    y = BandLimitedRandom(fs, 2.0, 5.0, 0.3, seed=6).generate(round(600 * fs))[0]
    assert np.sqrt(np.mean(y**2)) == pytest.approx(0.3, rel=0.03)


# ---------------------------------------------------------------- replay


@pytest.mark.parametrize(("source_fs", "fs"), [(500.0, 200.0), (100.0, 250.0), (333.3, 200.0)])
def test_replay_resampling_preserves_sine_and_removes_gravity(source_fs, fs):
    rec = _sine_record(fs=source_fs, seconds=20.0, freq=3.0, amp=1.5, offset=9.81)
    exc = ReplayExcitation(fs, rec, source_fs=source_fs)
    assert exc.offset_removed_mps2 == pytest.approx(9.81, abs=1e-3)
    assert exc.duration_s == pytest.approx(20.0, abs=2.0 / source_fs)
    acc, freq = exc.generate(exc.n_samples)
    assert np.all(np.isnan(freq))
    t = np.arange(acc.size) / fs
    inner = (t > 1.0) & (t < 19.0)
    assert abs(np.mean(acc[inner])) < 0.01
    np.testing.assert_allclose(acc[inner], 1.5 * np.sin(TWO_PI * 3.0 * t[inner]), atol=0.015)
    seg = acc[(t >= 1.0) & (t < 19.0)]
    spec = np.abs(np.fft.rfft(seg * np.hanning(seg.size)))
    assert np.fft.rfftfreq(seg.size, 1.0 / fs)[np.argmax(spec)] == pytest.approx(3.0, abs=0.06)


def test_replay_end_and_loop():
    rec = np.array([1.0, 2.0, 3.0, 6.0])  # mean 3
    once = ReplayExcitation(100.0, rec)
    np.testing.assert_array_equal(once.generate(6)[0], [-2.0, -1.0, 0.0, 3.0, 0.0, 0.0])
    assert once.duration_s == pytest.approx(0.04)
    looped = ReplayExcitation(100.0, rec, loop=True)
    np.testing.assert_array_equal(looped.generate(9)[0], [-2, -1, 0, 3, -2, -1, 0, 3, -2])
    raw = ReplayExcitation(100.0, rec, remove_dc=False)
    np.testing.assert_array_equal(raw.generate(4)[0], rec)


# ---------------------------------------------------------------- factory and arguments


def test_factory_kinds_and_defaults():
    assert EXCITATION_KINDS == ("sine", "sweep", "rms_sweep", "random", "em", "replay")
    sweep = make_excitation("sweep", 100.0)
    assert isinstance(sweep, AdamsSweep)
    assert (sweep.f0, sweep.f1, sweep.x1, sweep.dx, sweep.duration_s) == (
        0.1,
        20.0,
        20.0,
        0.01,
        20.0,
    )
    rnd = make_excitation("random", 100.0)
    assert (rnd.f_low_hz, rnd.f_high_hz, rnd.rms_mps2) == (0.5, 20.0, 1.0)
    assert isinstance(make_excitation("em", 100.0, em_class="EM9"), Iso7096Em)
    assert isinstance(make_excitation("rms_sweep", 100.0), RmsSweep)
    assert make_excitation("sine", 100.0, frequency_hz=4.0).amplitude_m == 0.005
    rep = make_excitation("replay", 100.0, samples_mps2=[0.0, 1.0, 2.0])
    assert isinstance(rep, ReplayExcitation)


BAD_ARGS = [
    lambda: make_excitation("chirp", 100.0),
    lambda: make_excitation("sine", 100.0, frequency=2.0),
    lambda: make_excitation("replay", 100.0),
    lambda: SineDwell(0.0, 2.0, 0.005),
    lambda: SineDwell(100.0, 60.0, 0.005),
    lambda: SineDwell(100.0, -1.0, 0.005),
    lambda: SineDwell(100.0, 2.0, -0.005),
    lambda: SineDwell(100.0, 2.0, 0.005, duration_s=0.0),
    lambda: SineDwell(100.0, 2.0, float("nan")),
    lambda: SineDwell(100.0, 2.0, 0.005, ramp_s=-1.0),
    lambda: AdamsSweep(100.0, 5.0, 2.0, 0.1, 1.0, 20.0, 0.01),
    lambda: AdamsSweep(100.0, 5.0, 0.0, 0.1, 20.0, 20.0, 0.0),
    lambda: AdamsSweep(30.0, 5.0, 0.0, 0.1, 20.0, 20.0, 0.01),
    lambda: AdamsSweep(100.0, 5.0, 0.0, 0.1, 20.0, 20.0, 0.01, quantity="force"),
    lambda: RmsSweep(100.0, law="cubic"),
    lambda: RmsSweep(100.0, duration_s=math.inf),
    lambda: RmsSweep(100.0, ramp_s=40.0),
    lambda: RmsSweep(30.0),
    lambda: RmsSweep(100.0, f_start_hz=0.0),
    lambda: Iso7096Em(200.0, "EM10"),
    lambda: Iso7096Em(200.0, 5),
    lambda: Iso7096Em(60.0, "EM5"),
    lambda: make_excitation(3, 100.0),
    lambda: Iso7096Em(200.0, "EM1", seed=-1),
    lambda: Iso7096Em(200.0, "EM1", oversample=0),
    lambda: BandLimitedRandom(200.0, 20.0, 5.0, 1.0),
    lambda: BandLimitedRandom(200.0, 1.0, 120.0, 1.0),
    lambda: BandLimitedRandom(200.0, 1.0, 20.0, 1.0, order=0),
    lambda: BandLimitedRandom(200.0, 1.0, 20.0, 1.0, order=2.5),
    lambda: ReplayExcitation(100.0, [1.0]),
    lambda: ReplayExcitation(100.0, [[1.0, 2.0], [3.0, 4.0]]),
    lambda: ReplayExcitation(100.0, [1.0, float("inf")]),
    lambda: ReplayExcitation(100.0, [1.0, 2.0], source_fs=-5.0),
    lambda: ReplayExcitation(100.0, ["a", "b"]),
    lambda: SineDwell(100.0, 2.0, 0.005).generate(-1),
    lambda: SineDwell(100.0, 2.0, 0.005).generate(2.5),
]


@pytest.mark.parametrize("build", BAD_ARGS)
def test_bad_arguments_raise_value_error(build):
    with pytest.raises(ValueError):
        build()


def test_error_messages_are_clear():
    with pytest.raises(ValueError, match=r"unknown excitation 'chirp': choose one of sine, sweep"):
        make_excitation("chirp", 100.0)
    with pytest.raises(ValueError, match="Nyquist"):
        SineDwell(100.0, 60.0, 0.005)
    with pytest.raises(ValueError, match="samples_mps2"):
        make_excitation("replay", 100.0)
