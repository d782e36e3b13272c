"""ISO 2631-1 weighting (exact H, streaming FIR, offline) and clause-6 metrics."""

import math

import numpy as np
import pytest
import scipy.signal

from seat_analysis import comfort
from seat_analysis import weighting as wt

pytestmark = pytest.mark.unit

KINDS = ("Wk", "Wd")
RNG_SEED = 20250611


def _ulp(v: float) -> float:
    """Unit of the last printed digit of a Table 3 entry (3 s.f., integers from 100 up)."""
    return 1.0 if v >= 100 else 10.0 ** (math.floor(math.log10(v)) - 2)


# ------------------------------------------------------------------ exact formula
@pytest.mark.parametrize("kind", KINDS)
def test_formula_matches_iso_table3(kind):
    table = wt.ISO2631_TABLE3[kind]
    assert tuple(table) == wt.THIRD_OCTAVE_HZ
    for f, printed in table.items():
        exact = 1000.0 * float(wt.weighting_factor(kind, f))
        if (kind, f) in wt.TABLE3_MISPRINTS:
            # documented outlier: printed value is off, the formula rounds to the note
            assert abs(printed / exact - 1) > 0.03
            assert round(exact) == wt.TABLE3_MISPRINTS[(kind, f)]
            continue
        # the standard's own rounding: within one unit of the last printed digit
        assert abs(printed - exact) <= _ulp(printed), (kind, f, printed, exact)


def test_only_known_misprint_is_excluded():
    assert set(wt.TABLE3_MISPRINTS) == {("Wd", 10.0)}


def test_iso8041_reference_frequency_values():
    # ISO 8041 reference values at 100 rad/s (15.915 Hz): Wk 0.7718, Wd 0.1261
    f_ref = 100.0 / (2 * math.pi)
    assert float(wt.weighting_factor("Wk", f_ref)) == pytest.approx(0.7718, abs=6e-5)
    assert float(wt.weighting_factor("Wd", f_ref)) == pytest.approx(0.1261, abs=6e-5)


def test_response_structure():
    f = np.array([0.01, 1.0, 10.0, 1000.0])
    for kind in KINDS:
        h = wt.weighting_response(kind, f)
        assert h.dtype == complex and h.shape == f.shape
        assert abs(h[0]) < 1e-3 and abs(h[-1]) < 1e-3  # band limiting at both ends
        np.testing.assert_allclose(wt.weighting_response(kind, -f), np.conj(h))
    # Wd has no upward step: Wk / Wd between them is the step alone at low frequency,
    # (f5/f6)^2 (../shared/paper/NOTES.md) times the a-v transitions' ratio, which is 1 well
    # below 2 Hz
    r = wt.weighting_factor("Wk", 0.05) / wt.weighting_factor("Wd", 0.05)
    assert r == pytest.approx((2.37 / 3.35) ** 2, rel=2e-3)
    assert np.asarray(wt.weighting_factor("Wk", 5.0)).shape == ()


# ------------------------------------------------------------------ streaming filter
def _band_freqs(fs):
    return [f for f in wt.THIRD_OCTAVE_HZ if f <= 0.4 * fs + 1e-9]


@pytest.mark.parametrize("fs", [200, 500, 1000, 2000])
@pytest.mark.parametrize("kind", KINDS)
def test_realised_response_matches_exact(kind, fs):
    flt = wt.WeightingFilter(kind, fs)
    f = np.geomspace(0.5, min(80.0, 0.4 * fs), 300)
    exact = wt.weighting_response(kind, f)
    realised = flt.frequency_response(f) * np.exp(2j * np.pi * f * flt.delay_s)
    mag_err = np.max(np.abs(np.abs(realised) / np.abs(exact) - 1))
    phase_err = np.max(np.abs(np.angle(realised / exact)))
    assert mag_err < 1e-3  # requirement 1 %; the design holds 2e-4
    assert phase_err < 1e-3  # rad
    assert flt.accuracy <= 2.5e-4
    assert flt.delay_samples == round(flt.delay_s * fs)
    assert flt.delay_s <= 0.16


@pytest.mark.parametrize("fs", [200, 500, 1000, 2000])
@pytest.mark.parametrize("kind", KINDS)
def test_sine_in_every_band_gives_the_weighting_factor(kind, fs):
    flt = wt.WeightingFilter(kind, fs)
    settle = 6.0  # s: the start transient decays as exp(-1.78 t)
    worst = 0.0
    for f in _band_freqs(fs):
        cycles = max(2, math.ceil(5.0 * f))  # >= 2 cycles and ~5 s
        n_settle = int(settle * fs) + flt.delay_samples
        n_meas = int(round(cycles * fs / f))  # whole cycles
        t = np.arange(n_settle + n_meas) / fs
        x = 1.7 * np.sin(2 * np.pi * f * t)
        flt.reset()
        y = flt.process(x)
        ratio = np.sqrt(np.mean(y[n_settle:] ** 2)) / (1.7 / math.sqrt(2))
        exact = float(wt.weighting_factor(kind, f))
        err = abs(ratio / exact - 1)
        worst = max(worst, err)
        assert err < 0.01, (kind, fs, f, ratio, exact)
        if (kind, f) not in wt.TABLE3_MISPRINTS:
            table = wt.ISO2631_TABLE3[kind][f] / 1000.0
            assert ratio == pytest.approx(table, rel=0.03)
    assert worst < 2e-3  # target: well within 1 %


def test_chunking_invariance_of_filter():
    rng = np.random.default_rng(RNG_SEED)
    fs = 1000
    x = rng.standard_normal(25_000)
    whole = wt.WeightingFilter("Wk", fs).process(x)
    flt = wt.WeightingFilter("Wk", fs)
    sizes = [0, 1, 1, 7, 127, 128, 129, 5000, 3, 0, 999]  # 5000 takes the oaconvolve path
    parts, i = [], 0
    while i < len(x):
        n = sizes[len(parts) % len(sizes)] if len(parts) < 40 else int(rng.integers(1, 400))
        parts.append(flt.process(x[i : i + n]))
        i += n
    chunked = np.concatenate(parts)
    assert chunked.shape == whole.shape
    np.testing.assert_allclose(chunked, whole, rtol=0, atol=1e-12)
    # reset() really returns to rest
    flt.reset()
    np.testing.assert_allclose(flt.process(x[:3000]), whole[:3000], rtol=0, atol=1e-12)


@pytest.mark.parametrize("fs", [200, 1000])
def test_whole_records_are_bit_identical_to_block_by_block(fs, monkeypatch):
    """process() batches the whole partitions of a long block (the offline path); its output
    is exactly the per-partition path's, also across NaN and odd cuts.
    """
    rng = np.random.default_rng(RNG_SEED + fs)
    x = rng.standard_normal(60 * fs)
    x[20 * fs] = np.nan
    flt = wt.WeightingFilter("Wk", fs)
    assert len(x) // flt.P > wt._BULK_BLOCKS  # the whole record takes the batched path

    def run(cuts):
        flt.reset()
        parts, i = [], 0
        for c in cuts:
            parts.append(flt.process(x[i : i + c]))
            i += c
        return np.concatenate(parts)

    for cuts in ([len(x)], [3, 40 * fs + 1, len(x)], [flt.P * 9, 17, len(x)]):
        batched = run(cuts)
        with monkeypatch.context() as m:
            m.setattr(wt, "_BULK_BLOCKS", len(x))
            np.testing.assert_array_equal(batched, run(cuts))


@pytest.mark.parametrize("fs", [200, 1000])
@pytest.mark.parametrize("kind", KINDS)
def test_offline_weight_agrees_with_streaming(kind, fs):
    rng = np.random.default_rng(RNG_SEED + fs)
    x = scipy.signal.lfilter(*scipy.signal.butter(2, 30, fs=fs), rng.standard_normal(40 * fs))
    flt = wt.WeightingFilter(kind, fs)
    stream = flt.process(x)
    offline = wt.weight(x, fs, kind)
    d = flt.delay_samples
    diff = stream[d:] - offline[: len(x) - d]
    assert np.sqrt(np.mean(diff**2)) < 1e-3 * np.sqrt(np.mean(offline**2))
    # same along another axis of a 2-D array
    two = wt.weight(np.stack([x, 2 * x], axis=1), fs, kind, axis=0)
    np.testing.assert_allclose(two[:, 1], 2 * offline, atol=1e-12)


def test_non_finite_samples_do_not_crash_and_wash_out():
    fs = 500
    flt = wt.WeightingFilter("Wd", fs)
    x = np.sin(2 * np.pi * 3 * np.arange(20 * fs) / fs)
    x[1000] = np.nan
    x[1001] = np.inf
    y = flt.process(x)
    assert np.isnan(y[1001])
    clean = wt.WeightingFilter("Wd", fs).process(np.where(np.isfinite(x), x, 0.0))
    tail = 1002 + len(flt.taps) + 2 * flt.P
    assert np.all(np.isfinite(y[tail:]))
    # after the bad samples leave the taps, the output is that of the zeroed input
    np.testing.assert_allclose(y[tail:], clean[tail:], atol=1e-9)


# ------------------------------------------------------------------ metrics
def test_metrics_of_a_weighted_sine():
    fs, f, amp, kind = 1000, 5.0, 2.0, "Wk"
    t = np.arange(int(40 * fs)) / fs
    x = 9.81 + amp * np.sin(2 * np.pi * f * t)  # gravity offset, as an IMU reports it
    aw_full = wt.weight(x - 9.81, fs, kind)
    steady = aw_full[10 * fs :]  # 30 s = 150 whole cycles after the transient
    m = comfort.ComfortMetrics(fs)
    m.update(steady)
    w = float(wt.weighting_factor(kind, f))
    T = len(steady) / fs
    assert m.aw == pytest.approx(w * amp / math.sqrt(2), rel=1e-3)
    assert m.crest_factor == pytest.approx(math.sqrt(2), rel=1e-3)
    assert m.peak == pytest.approx(w * amp, rel=1e-3)
    assert m.vdv == pytest.approx(w * amp * (3 * T / 8) ** 0.25, rel=1e-3)
    assert m.mtvv == pytest.approx(w * amp / math.sqrt(2), rel=1e-3)
    assert m.duration_s == pytest.approx(T) and m.samples == len(steady)
    # whole record, gravity removed by metrics_of_record: start transient barely matters
    rec = comfort.metrics_of_record(x, fs, kind)
    assert set(rec) == {"aw", "vdv", "mtvv", "crest_factor"}
    assert rec["aw"] == pytest.approx(w * amp / math.sqrt(2), rel=0.01)


def test_mtvv_of_bursts():
    fs, f, amp = 1000, 8.0, 3.0
    quiet = np.zeros(5 * fs)

    def burst(seconds):
        t = np.arange(int(seconds * fs)) / fs
        return amp * np.sin(2 * np.pi * f * t)  # whole cycles of 8 Hz

    long_burst = np.concatenate([quiet, burst(2.0), quiet])
    m = comfort.ComfortMetrics(fs, tau_s=1.0)
    m.update(long_burst)
    assert m.mtvv == pytest.approx(amp / math.sqrt(2), rel=1e-6)
    assert m.aw == pytest.approx(amp / math.sqrt(2) * math.sqrt(2.0 / 12.0), rel=1e-6)
    assert m.crest_factor > 3  # a transient signal: MTVV/aw and crest factor are large

    short = np.concatenate([quiet, burst(0.25), quiet])
    m = comfort.ComfortMetrics(fs, tau_s=1.0)
    m.update(short)
    assert m.mtvv == pytest.approx(amp / math.sqrt(2) * math.sqrt(0.25), rel=1e-6)

    t_hist, rms_hist = m.running_rms_history()
    assert len(t_hist) == 102 and t_hist[0] == pytest.approx(0.1) and np.all(np.diff(t_hist) > 0)
    assert np.max(rms_hist) <= m.mtvv + 1e-12

    # exponential running r.m.s. (ISO 8041) of a steady sine settles on its r.m.s.
    m = comfort.ComfortMetrics(fs, tau_s=1.0, running="exponential")
    m.update(burst(12.0))
    assert m.mtvv == pytest.approx(amp / math.sqrt(2), rel=0.01)
    assert m.running_rms == pytest.approx(amp / math.sqrt(2), rel=0.01)


def test_mtvv_needs_a_full_tau():
    m = comfort.ComfortMetrics(100.0, tau_s=1.0)
    m.update(np.ones(99))
    assert math.isnan(m.mtvv)
    m.update(np.ones(1))
    assert m.mtvv == pytest.approx(1.0)
    m.reset()
    assert m.samples == 0 and m.aw == 0.0 and math.isnan(m.crest_factor)
    assert math.isnan(comfort.metrics_of_record(np.ones(50), 100.0, kind=None)["mtvv"])


@pytest.mark.parametrize("running", ["linear", "exponential"])
def test_chunking_invariance_of_metrics(running):
    rng = np.random.default_rng(RNG_SEED)
    fs = 500
    a = rng.standard_normal(12_000) * np.linspace(0.2, 2.0, 12_000)
    whole = comfort.ComfortMetrics(fs, running=running)
    r_whole = whole.update(a)
    chunked = comfort.ComfortMetrics(fs, running=running)
    parts, i = [], 0
    while i < len(a):
        n = int(rng.integers(0, 700))
        parts.append(chunked.update(a[i : i + n]))
        i += n
    np.testing.assert_allclose(np.concatenate(parts), r_whole, rtol=1e-12, atol=1e-12)
    for key, value in whole.as_dict().items():
        assert chunked.as_dict()[key] == pytest.approx(value, rel=1e-12), key
    for u, v in zip(whole.running_rms_history(), chunked.running_rms_history(), strict=True):
        np.testing.assert_allclose(u, v, rtol=1e-12)


def test_non_finite_metrics_do_not_crash():
    m = comfort.ComfortMetrics(100.0)
    m.update(np.array([1.0, np.nan, np.inf, 2.0] * 50))
    assert math.isnan(m.aw) and math.isnan(m.vdv)


def test_seat_value_of_a_halving_seat():
    rng = np.random.default_rng(RNG_SEED)
    fs = 500
    floor = scipy.signal.lfilter(
        *scipy.signal.butter(4, [0.5, 20], "bandpass", fs=fs), rng.standard_normal(60 * fs)
    )
    seat = 0.5 * floor
    ff, fseat = wt.WeightingFilter("Wk", fs), wt.WeightingFilter("Wk", fs)
    mf, ms = comfort.ComfortMetrics(fs), comfort.ComfortMetrics(fs)
    for i in range(0, len(floor), 250):  # the streaming path, as the analyzer runs it
        mf.update(ff.process(floor[i : i + 250]))
        ms.update(fseat.process(seat[i : i + 250]))
    assert comfort.seat_value(ms.aw, mf.aw) == pytest.approx(0.5, rel=1e-9)
    assert math.isnan(comfort.seat_value(0.3, 0.0))


def test_spectral_seat_matches_time_domain_seat():
    from seat_sim import model
    from seat_sim.params import SeatParams

    rng = np.random.default_rng(RNG_SEED)
    fs = 200
    b, a = scipy.signal.butter(4, [0.5, 15.0], "bandpass", fs=fs)
    floor = scipy.signal.lfilter(b, a, rng.standard_normal(300 * fs))
    params = SeatParams(friction="equivalent")  # linear: the spectral SEAT is exact
    cushion = model.simulate(params, floor, fs).cushion_acceleration
    skip = 10 * fs  # seat and weighting start transients
    aw_seat = comfort.metrics_of_record(cushion[skip:], fs, "Wk")["aw"]
    aw_floor = comfort.metrics_of_record(floor[skip:], fs, "Wk")["aw"]
    seat_time = comfort.seat_value(aw_seat, aw_floor)

    f, g_ff = scipy.signal.welch(floor, fs, nperseg=16 * fs)
    H = model.frequency_response(params, f)
    seat_spec = comfort.seat_value_from_spectra(f, g_ff, H, "Wk")
    assert seat_spec == pytest.approx(seat_time, rel=0.03)
    # and it is a real check: an unweighted or differently weighted SEAT differs
    assert abs(comfort.seat_value_from_spectra(f, g_ff, H, "Wd") / seat_time - 1) > 0.03


# ------------------------------------------------------------------ bad arguments
@pytest.mark.parametrize(
    "call",
    [
        lambda: wt.weighting_response("Wb", 1.0),
        lambda: wt.weighting_factor("wk", 1.0),
        lambda: wt.WeightingFilter(None, 1000),
        lambda: wt.WeightingFilter("Wk", 0),
        lambda: wt.WeightingFilter("Wk", -500.0),
        lambda: wt.WeightingFilter("Wk", float("nan")),
        lambda: wt.WeightingFilter("Wk", float("inf")),
        lambda: wt.WeightingFilter("Wk", "1000"),
        lambda: wt.WeightingFilter("Wk", True),
        lambda: wt.WeightingFilter("Wk", 5.0),  # below the 10 Hz minimum
        lambda: wt.WeightingFilter("Wk", 1000).process(np.zeros((3, 2))),
        lambda: wt.weight(np.zeros(10), 0.0, "Wk"),
        lambda: wt.weight(np.zeros(10), 100.0, "W"),
        lambda: wt.weight(3.0, 100.0, "Wk"),
        lambda: comfort.ComfortMetrics(0.0),
        lambda: comfort.ComfortMetrics(100.0, tau_s=0.0),
        lambda: comfort.ComfortMetrics(100.0, running="peak"),
        lambda: comfort.ComfortMetrics(100.0, history_rate_hz=-1.0),
        lambda: comfort.ComfortMetrics(100.0).update(np.zeros((2, 2))),
        lambda: comfort.metrics_of_record(np.zeros(100), 100.0, kind="Wx"),
        lambda: comfort.seat_value(-0.1, 1.0),
        lambda: comfort.seat_value(0.1, float("nan")),
        lambda: comfort.seat_value("0.1", 1.0),
        lambda: comfort.seat_value_from_spectra([1, 2, 3], [1, 1], [1, 1, 1], "Wk"),
        lambda: comfort.seat_value_from_spectra([1, 3, 2], [1, 1, 1], [1, 1, 1], "Wk"),
        lambda: comfort.seat_value_from_spectra([1, 2, 3], [1, -1, 1], [1, 1, 1], "Wk"),
        lambda: comfort.seat_value_from_spectra([1, 2, 3], [1, 1, 1], [1, 1, 1], "Wz"),
    ],
)
def test_bad_arguments_raise_value_error(call):
    with pytest.raises(ValueError) as info:
        call()
    assert "\n" not in str(info.value) and str(info.value)
