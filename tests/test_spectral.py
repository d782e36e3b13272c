"""seat_analysis.spectral: the transmissibility estimator shared by the analyzer and analyze_bag.

Accuracy is checked against the exact complex response of the linear seat model
(seat_sim.model.frequency_response) on simulated records, including a sine sweep, where
plain Welch is biased (NOTES.md, "Transmissibility estimation"). The simulator is an
exact first-order-hold discretisation, so the sampled-data response is H(f) sinc^2(f/fs):
about 0.5 % below H at 8 Hz for fs = 200 Hz; the tolerances below include that.
"""

import math

import numpy as np
import pytest
from scipy import signal

from seat_analysis.spectral import (
    Spectrum,
    TransmissibilityEstimator,
    classify_frequency_track,
    damping_ratio,
    estimate_transmissibility,
    fit_sdof,
    resonance,
    sdof_peak,
    sdof_transmissibility,
    transmissibility_at,
    zeta_from_peak,
)
from seat_sim import model
from seat_sim.excitations import BandLimitedRandom, RmsSweep, SineDwell
from seat_sim.params import SeatParams

pytestmark = pytest.mark.unit

FS = 200.0
DEFAULT = SeatParams(friction="equivalent")  # the default seat, linear friction: exact H
STIFF = DEFAULT.replace(K1=60000.0, C1=2000.0)


def _random_input(duration_s, seed=3, fs=FS):
    return BandLimitedRandom(fs, 0.5, 20.0, 1.0, seed=seed).generate(int(duration_s * fs))[0]


def _with_noise(y, fraction, seed):
    rng = np.random.default_rng(seed)
    return y + fraction * np.std(y) * rng.standard_normal(y.size)


def _band(f, lo=1.0, hi=8.0):
    return (f >= lo) & (f <= hi)


def _rel_err(spec, params):
    f = spec.frequency_hz
    b = _band(f)
    exact = np.abs(model.frequency_response(params, f[b]))
    return spec.magnitude[b] / exact - 1.0


@pytest.fixture(scope="module")
def random_records():
    """400 s of 0.5-20 Hz random floor input through two seats, 5 % output noise."""
    x = _random_input(400.0)
    out = {}
    for name, p in (("default", DEFAULT), ("stiff", STIFF)):
        y = model.simulate(p, x, FS).cushion_acceleration
        out[name] = (p, x, _with_noise(y, 0.05, seed=11))
    return out


@pytest.fixture(scope="module")
def sweep_record():
    """The rig protocol: 0.5-20 Hz linear sweep, 2 m/s^2 r.m.s., 60 s, then 5 s at rest."""
    sweep = RmsSweep(FS, 0.5, 20.0, 2.0, 60.0)
    x, inst_f = sweep.generate(int(65.0 * FS))
    y = model.simulate(DEFAULT, x, FS).cushion_acceleration
    return x, y, inst_f


# --------------------------------------------------------------------------- conventions


@pytest.mark.parametrize(
    "window,overlap,detrend,res",
    [
        ("hann", 0.5, "constant", 0.1),
        ("hamming", 0.25, "linear", 0.25),
        (("tukey", 0.3), 0.75, False, 0.2),
    ],
)
def test_welch_mode_matches_scipy_welch_and_csd(window, overlap, detrend, res):
    rng = np.random.default_rng(0)
    n = 12345
    x = rng.standard_normal(n) + 0.3  # a residual DC, removed per segment
    y = signal.lfilter([0.2, 0.5, 0.1], [1.0, -0.4], x) + 0.1 * rng.standard_normal(n)
    est = TransmissibilityEstimator(
        100.0, res, window=window, overlap=overlap, detrend=detrend, method="welch"
    )
    est.update(x, y)
    s = est.result()
    kw = dict(fs=100.0, window=window, nperseg=est.nperseg, noverlap=est.noverlap, detrend=detrend)
    f, gxx = signal.welch(x, **kw)
    _, gyy = signal.welch(y, **kw)
    _, gxy = signal.csd(x, y, **kw)
    assert est.nperseg == round(100.0 / res) and est.noverlap == int(overlap * est.nperseg)
    assert s.method == "welch" and s.n_segments == 1 + (n - est.nperseg) // (
        est.nperseg - est.noverlap
    )
    np.testing.assert_allclose(s.frequency_hz, f, rtol=0, atol=1e-12)
    np.testing.assert_allclose(s.gxx, gxx, rtol=1e-10, atol=1e-14 * gxx.max())
    np.testing.assert_allclose(s.gyy, gyy, rtol=1e-10, atol=1e-14 * gyy.max())
    np.testing.assert_allclose(s.gxy, gxy, rtol=1e-10, atol=1e-14 * np.abs(gxy).max())
    # scipy's csd(x, y) is conj(X) Y: H1 = csd(x, y) / welch(x)
    np.testing.assert_allclose(s.h1[1:], (gxy / gxx)[1:], rtol=1e-9)
    np.testing.assert_allclose(s.h2[1:], (gyy / np.conj(gxy))[1:], rtol=1e-9)
    np.testing.assert_allclose(s.coherence[1:], (np.abs(gxy) ** 2 / (gxx * gyy))[1:], rtol=1e-9)
    assert np.all(s.coherence[1:] <= 1.0)
    np.testing.assert_allclose(s.magnitude, np.abs(s.h1))
    np.testing.assert_allclose(s.phase_rad, np.angle(s.h1))


def test_h1_phase_sign_is_output_lag():
    # y is x delayed by 3 samples: H1 = exp(-j 2 pi f 3/fs), a lag (negative phase)
    rng = np.random.default_rng(1)
    x = rng.standard_normal(20000)
    y = np.concatenate([np.zeros(3), x[:-3]])
    s = estimate_transmissibility(x, y, 100.0, resolution_hz=0.5, method="welch")
    b = _band(s.frequency_hz, 1.0, 10.0)
    expected = -2 * np.pi * s.frequency_hz[b] * 3 / 100.0
    np.testing.assert_allclose(s.phase_rad[b], expected, atol=0.02)
    np.testing.assert_allclose(s.magnitude[b], 1.0, atol=0.02)


@pytest.mark.parametrize(
    "kwargs",
    [
        dict(method="welch"),
        dict(method="welch", averaging="exponential", forgetting_time_s=7.0),
        dict(method="whole_record"),
        dict(method="whole_record", whole_record_oversample=3, detrend="linear"),
        dict(method="auto", f_max_hz=20.0),
    ],
)
def test_incremental_equals_batch(kwargs):
    rng = np.random.default_rng(2)
    n = 13001
    x = rng.standard_normal(n) + 0.2
    y = signal.lfilter([0.3, 0.2], [1.0, -0.5], x) + 0.05 * rng.standard_normal(n)
    batch = TransmissibilityEstimator(50.0, 0.2, **kwargs)
    batch.update(x, y)
    inc = TransmissibilityEstimator(50.0, 0.2, **kwargs)
    i = 0
    while i < n:
        k = int(rng.choice([0, 1, 2, 7, 33, 249, 250, 251, 1000, 3001]))
        inc.update(x[i : i + k], y[i : i + k])  # includes zero-length blocks
        i += k
    a, b = batch.result(), inc.result()
    assert a.n_segments == b.n_segments and a.method == b.method
    assert inc.samples == batch.samples == n
    for name in ("gxx", "gyy", "gxy", "h1", "h2", "coherence"):
        va, vb = getattr(a, name), getattr(b, name)
        scale = np.nanmax(np.abs(va))
        np.testing.assert_allclose(vb, va, rtol=0, atol=1e-10 * scale, err_msg=name)


def test_whole_record_equals_direct_dtft_band_average():
    # independent reference: the DTFT of the whole record by an explicit sum at the fine grid
    rng = np.random.default_rng(12)
    fs, res, m = 20.0, 0.5, 4  # nperseg 40, fine grid 0.125 Hz, chunk L = 160 samples
    n = 437  # 2.7 chunks: full chunks and a partial one
    x = rng.standard_normal(n)
    y = signal.lfilter([0.4, 0.3], [1.0, -0.3], x) + 0.2 * rng.standard_normal(n)
    est = TransmissibilityEstimator(
        fs, res, method="whole_record", detrend=False, whole_record_oversample=m
    )
    for i in range(0, n, 61):
        est.update(x[i : i + 61], y[i : i + 61])
    s = est.result()
    # the estimator tapers the record's last second (raised cosine, at most 5 % of it)
    mt = min(int(round(fs)), n // 20)
    taper = np.ones(n)
    taper[-mt:] = 1.0 - 0.5 * (1.0 - np.cos(np.pi * (np.arange(mt) + 0.5) / mt))
    x, y = x * taper, y * taper
    fine = np.arange(-m // 2, (s.frequency_hz.size - 1) * m + m // 2 + 1) * res / m
    e = np.exp(-2j * np.pi * np.outer(fine, np.arange(n)) / fs)
    X, Y = e @ x, e @ y
    w = np.array([0.5, 1.0, 1.0, 1.0, 0.5]) / m
    k = s.frequency_hz.size
    band = np.lib.stride_tricks.sliding_window_view
    gxx = band(np.abs(X) ** 2, 5)[::m][:k] @ w
    gxy = band(np.conj(X) * Y, 5)[::m][:k] @ w
    one_sided = np.where(np.arange(k) == 0, 1.0, 2.0)
    one_sided[-1] = 1.0  # the Nyquist bin (nperseg even)
    gxx, gxy = gxx * one_sided / (fs * n), gxy * one_sided / (fs * n)
    np.testing.assert_allclose(s.gxx, gxx, rtol=1e-10, atol=1e-12 * gxx.max())
    np.testing.assert_allclose(s.gxy, gxy, rtol=1e-10, atol=1e-12 * np.abs(gxy).max())
    assert s.n_segments == 1 and 1.0 <= s.n_effective <= m


@pytest.mark.parametrize("mode", ["constant", "linear"])
def test_whole_record_detrend_is_exact(mode):
    # the record's mean / linear trend is removed analytically from the running DTFT
    rng = np.random.default_rng(13)
    n = 5003
    x = rng.standard_normal(n)
    y = signal.lfilter([0.4, 0.3], [1.0, -0.3], x)
    t = np.arange(n)
    offset_x = 0.7 + (2e-4 * t if mode == "linear" else 0.0)
    offset_y = -0.4 + (-1e-4 * t if mode == "linear" else 0.0)
    est = TransmissibilityEstimator(50.0, 0.25, method="whole_record", detrend=mode)
    for i in range(0, n, 777):
        est.update((x + offset_x)[i : i + 777], (y + offset_y)[i : i + 777])
    ref = TransmissibilityEstimator(50.0, 0.25, method="whole_record", detrend=False)
    ref.update(signal.detrend(x + offset_x, type=mode), signal.detrend(y + offset_y, type=mode))
    a, b = est.result(), ref.result()
    for name in ("gxx", "gyy", "gxy"):
        va, vb = getattr(a, name), getattr(b, name)
        np.testing.assert_allclose(va, vb, rtol=0, atol=1e-9 * np.abs(vb).max(), err_msg=name)


# --------------------------------------------------------------------------- accuracy


@pytest.mark.parametrize("seat", ["default", "stiff"])
def test_random_input_h1_resonance_and_peak(random_records, seat):
    params, x, y = random_records[seat]
    est = TransmissibilityEstimator(FS)  # 0.05 Hz, Hann, 50 %, auto
    for i in range(0, x.size, 997):  # streaming, as the node feeds it
        est.update(x[i : i + 997], y[i : i + 997])
    s = est.result()
    assert s.method == "welch" and est.excitation == "random"
    err = _rel_err(s, params)
    assert np.max(np.abs(err)) < 0.02
    assert np.sqrt(np.mean(err**2)) < 0.008
    f_exact, peak_exact = model.resonance(params)
    f_r, peak = resonance(s)
    assert abs(f_r - f_exact) < 0.06
    assert peak == pytest.approx(peak_exact, rel=0.015)
    b = _band(s.frequency_hz)
    assert np.all(s.coherence[b] > 0.99)
    assert not np.any(s.low_coherence_mask(0.8)[b])
    # Table-1 style points
    table_f = np.array([1.0, 1.5, 2.0, 3.0, 4.0, 6.0, 8.0])
    pts = transmissibility_at(s, table_f)
    exact = np.abs(model.frequency_response(params, table_f))
    np.testing.assert_allclose(pts.magnitude, exact, rtol=0.02)
    assert np.all(pts.coherence > 0.99)


def test_sweep_whole_record_is_accurate_and_plain_welch_is_biased(sweep_record):
    x, y, inst_f = sweep_record
    f_exact, peak_exact = model.resonance(DEFAULT)
    est = TransmissibilityEstimator(FS)  # auto
    for i in range(0, x.size, 50):
        est.update(x[i : i + 50], y[i : i + 50])
    s = est.result()
    assert est.excitation == "sweep" and est.excitation_source == "detector"
    assert s.method == "whole_record" and est.active_method == "whole_record"
    err = _rel_err(s, DEFAULT)
    assert np.max(np.abs(err)) < 0.03
    f_r, peak = resonance(s)
    assert abs(f_r - f_exact) < 0.06
    assert peak == pytest.approx(peak_exact, rel=0.03)
    # the whole-record ratio is essentially exact against the sampled-data response
    f = s.frequency_hz[_band(s.frequency_hz)]
    sampled = np.abs(model.frequency_response(DEFAULT, f)) * np.sinc(f / FS) ** 2
    assert np.max(np.abs(s.magnitude[_band(s.frequency_hz)] / sampled - 1)) < 0.002
    # NOTES.md: Welch with 8-16 s segments reads |H| ~10 % high at 0.8-1.6 Hz on this sweep
    for seg_s in (8.0, 16.0):
        w = estimate_transmissibility(x, y, FS, resolution_hz=1.0 / seg_s, method="welch")
        b = _band(w.frequency_hz, 0.8, 1.6)
        bias = w.magnitude[b] / np.abs(model.frequency_response(DEFAULT, w.frequency_hz[b])) - 1
        assert bias.max() > 0.08, seg_s
    # ... and the same estimator's Welch estimate is off too: the sweep handling matters
    assert np.max(np.abs(_rel_err(est.result("welch"), DEFAULT))) > 0.05
    # the simulator's instantaneous-frequency track gives the same verdict as a hint
    assert classify_frequency_track(inst_f) == "sweep"
    # with 2 % output noise the whole-record estimate still holds
    noisy = estimate_transmissibility(x, _with_noise(y, 0.02, seed=7), FS)
    assert noisy.method == "whole_record"
    assert np.max(np.abs(_rel_err(noisy, DEFAULT))) < 0.03
    assert abs(resonance(noisy)[0] - f_exact) < 0.06


def test_sweep_hint_and_slower_sweep():
    sweep = RmsSweep(FS, 0.5, 20.0, 2.0, 120.0)
    x, inst_f = sweep.generate(int(123.0 * FS))
    y = model.simulate(STIFF, x, FS).cushion_acceleration
    est = TransmissibilityEstimator(FS)
    est.set_excitation_hint(classify_frequency_track(inst_f[: int(2 * FS)]))
    assert est.active_method == "whole_record" and est.excitation_source == "hint"
    est.update(x, y)
    s = est.result()
    assert s.method == "whole_record"
    assert np.max(np.abs(_rel_err(s, STIFF))) < 0.03
    f_exact, peak_exact = model.resonance(STIFF)
    f_r, peak = resonance(s)
    assert abs(f_r - f_exact) < 0.06
    assert peak == pytest.approx(peak_exact, rel=0.03)
    est.set_excitation_hint("random")
    assert est.active_method == "welch" and est.result().method == "welch"


def test_auto_keeps_welch_for_random_and_sine_dwell():
    x = _random_input(120.0, seed=8)
    est = TransmissibilityEstimator(FS)
    est.update(x, x)
    assert est.excitation == "random" and est.active_method == "welch"
    dwell = SineDwell(FS, frequency_hz=2.0, amplitude_m=0.005).generate(int(60 * FS))[0]
    est.reset()
    est.update(dwell, dwell)
    assert est.excitation == "narrowband" and est.active_method == "welch"
    assert classify_frequency_track(np.full(10, 2.0)) == "sine"
    assert classify_frequency_track(np.full(10, np.nan)) == "random"
    assert classify_frequency_track([]) is None


def test_exponential_averaging_tracks_a_seat_change():
    x = _random_input(600.0, seed=5)
    half = x.size // 2
    sim = model.LinearSimulator(DEFAULT, FS)
    y1 = sim.step(x[:half]).cushion_acceleration
    sim.set_params(STIFF)  # the seat changes halfway; the physical state carries over
    y2 = sim.step(x[half:]).cushion_acceleration
    y = _with_noise(np.concatenate([y1, y2]), 0.02, seed=6)
    exp_est = TransmissibilityEstimator(
        FS, 0.1, averaging="exponential", forgetting_time_s=30.0, method="welch"
    )
    lin_est = TransmissibilityEstimator(FS, 0.1, averaging="linear", method="welch")
    for est in (exp_est, lin_est):
        est.update(x, y)
    e_exp = _rel_err(exp_est.result(), STIFF)
    e_lin = _rel_err(lin_est.result(), STIFF)
    assert np.max(np.abs(e_exp)) < 0.03
    assert np.max(np.abs(e_lin)) > 0.15  # still half the old seat
    assert abs(resonance(exp_est.result())[0] - model.resonance(STIFF)[0]) < 0.06
    # effective averages: (1 + lam)/(1 - lam) for a long record, lam = exp(-step/tau)
    lam = math.exp(-(exp_est.nperseg - exp_est.noverlap) / FS / 30.0)
    assert exp_est.n_effective == pytest.approx((1 + lam) / (1 - lam), rel=1e-3)
    assert lin_est.n_effective == lin_est.n_segments


# --------------------------------------------------------------------------- state handling


def test_break_continuity_discards_partial_segment():
    rng = np.random.default_rng(4)
    fs, res = 50.0, 0.5  # nperseg 100, step 50
    a = rng.standard_normal(237)
    b = rng.standard_normal(412)
    ya, yb = 0.5 * a + 0.1 * rng.standard_normal(a.size), 0.5 * b
    est = TransmissibilityEstimator(fs, res, method="welch")
    est.update(a, ya)
    assert est.n_segments == 3 and est.pending_samples == 237 - 150
    est.break_continuity()
    assert est.n_segments == 3 and est.pending_samples == 0 and est.n_breaks == 1
    est.update(b, yb)
    kw = dict(fs=fs, nperseg=100, noverlap=50)
    ga, gb = signal.welch(a, **kw)[1], signal.welch(b, **kw)[1]
    ca, cb = signal.csd(a, ya, **kw)[1], signal.csd(b, yb, **kw)[1]
    s = est.result()
    assert s.n_segments == 3 + 7
    np.testing.assert_allclose(s.gxx, (3 * ga + 7 * gb) / 10, rtol=1e-10)
    np.testing.assert_allclose(s.gxy, (3 * ca + 7 * cb) / 10, rtol=1e-10, atol=1e-15)
    # without the break the segments would straddle the gap
    joined = TransmissibilityEstimator(fs, res, method="welch")
    joined.update(np.concatenate([a, b]), np.concatenate([ya, yb]))
    assert joined.n_segments == 11


def test_set_resolution_restarts_cleanly_and_reset():
    x = _random_input(60.0, seed=9)
    y = 0.8 * x
    est = TransmissibilityEstimator(FS, 0.1)
    est.update(x[:5000], y[:5000])
    assert est.n_segments > 0
    est.set_resolution(0.25)
    assert (est.n_segments, est.samples, est.pending_samples) == (0, 0, 0)
    assert est.nperseg == 800 and est.df_hz == pytest.approx(0.25)
    s0 = est.result()
    assert s0.n_segments == 0 and np.all(np.isnan(s0.magnitude))
    assert math.isnan(resonance(s0)[0])
    est.update(x, y)
    fresh = TransmissibilityEstimator(FS, 0.25)
    fresh.update(x, y)
    np.testing.assert_allclose(est.result().gxy, fresh.result().gxy, rtol=1e-12)
    with pytest.raises(ValueError):
        est.set_resolution(-1.0)
    assert est.nperseg == 800 and est.n_segments == fresh.n_segments  # unchanged
    est.reset()
    assert est.n_segments == 0 and est.samples == 0 and est.excitation == "unknown"


def test_low_coherence_bins_are_flagged_not_hidden(random_records):
    params, x, _ = random_records["default"]
    x = x[: int(200 * FS)]
    y = model.simulate(params, x, FS).cushion_acceleration
    # at 12 Hz the seat output is buried in independent narrowband noise
    noise = BandLimitedRandom(FS, 11.5, 12.5, 1.0, seed=99).generate(x.size)[0]
    y = _with_noise(y, 0.05, seed=98) + noise
    s = estimate_transmissibility(x, y, FS, resolution_hz=0.1)
    mask = s.low_coherence_mask(0.8)
    f = s.frequency_hz
    i12 = int(np.argmin(np.abs(f - 12.0)))
    assert s.coherence[i12] < 0.3 and mask[i12]
    assert not np.any(mask[_band(f, 1.0, 8.0)])
    assert np.isfinite(s.magnitude[i12])  # flagged, still reported
    # far above the 20 Hz input band (order-4 edge) the output is noise only -> flagged
    assert np.all(mask[f > 60.0])
    rows = s.rows()
    assert rows.shape == (4, f.size)
    np.testing.assert_array_equal(rows[3], s.coherence)


def test_update_ignores_empty_blocks_and_rejects_bad_ones():
    est = TransmissibilityEstimator(FS, 1.0)
    est.update([], [])
    est.update(np.zeros(0), np.zeros(0))
    assert est.samples == 0
    est.update(1.0, 2.0)  # a single sample is a block too
    assert est.samples == 1
    for bad in [
        ([1.0, 2.0], [1.0]),
        ([[1.0, 2.0]], [[1.0, 2.0]]),
        ([1.0, np.nan], [1.0, 2.0]),
        ([1.0, np.inf], [1.0, 2.0]),
        (["a"], [1.0]),
    ]:
        with pytest.raises(ValueError):
            est.update(*bad)
    assert est.samples == 1  # nothing was taken from a rejected block


@pytest.mark.parametrize(
    "kwargs",
    [
        dict(fs=0.0),
        dict(fs=-5.0),
        dict(fs=float("nan")),
        dict(fs="fast"),
        dict(resolution_hz=0.0),
        dict(resolution_hz=-0.1),
        dict(resolution_hz=60.0),
        dict(resolution_hz=1e-9),
        dict(overlap=1.0),
        dict(overlap=-0.1),
        dict(averaging="median"),
        dict(forgetting_time_s=0.0),
        dict(method="magic"),
        dict(f_max_hz=150.0),
        dict(f_max_hz=0.0),
        dict(window="no-such-window"),
        dict(detrend="quadratic"),
        dict(detrend=True),
        dict(whole_record_oversample=0),
        dict(whole_record_oversample=2.5),
    ],
)
def test_bad_constructor_arguments(kwargs):
    args = dict(fs=FS)
    args.update(kwargs)
    with pytest.raises(ValueError):
        TransmissibilityEstimator(**args)


def test_bad_arguments_elsewhere():
    est = TransmissibilityEstimator(FS, 0.5, method="welch")
    with pytest.raises(ValueError):
        est.set_excitation_hint("chirp")
    with pytest.raises(ValueError):
        est.result("whole_record")  # not kept in welch mode
    with pytest.raises(ValueError):
        est.result("bogus")
    f = np.linspace(0.5, 5, 50)
    mag = sdof_transmissibility(f, 2.0, 0.3)
    with pytest.raises(ValueError):
        resonance((f, mag), band=(5.0, 1.0))
    with pytest.raises(ValueError):
        resonance((f, mag[:-1]))
    with pytest.raises(ValueError):
        resonance((f[::-1], mag))
    with pytest.raises(ValueError):
        resonance("spectrum")
    with pytest.raises(ValueError):
        resonance((f, mag), fit_bins=1)
    with pytest.raises(ValueError):
        damping_ratio((f, mag), method="half_power")
    s = Spectrum.from_spectra(f, np.ones_like(f), mag**2, mag.astype(complex))
    with pytest.raises(ValueError):
        s.low_coherence_mask(1.5)
    with pytest.raises(ValueError):
        transmissibility_at(s, [0.1])
    with pytest.raises(ValueError):
        transmissibility_at((f, mag), [1.0])
    with pytest.raises(ValueError):
        Spectrum.from_spectra(f, np.ones(3), mag, mag)


# --------------------------------------------------------------------------- peak and damping


@pytest.mark.parametrize("params", [DEFAULT, STIFF, DEFAULT.replace(K1=15000.0, C1=1500.0)])
@pytest.mark.parametrize("df", [0.05, 0.1])
def test_resonance_is_sub_bin_on_exact_curves(params, df):
    f = np.arange(0.0, 20.0, df)
    mag = np.abs(model.frequency_response(params, f))
    f_exact, peak_exact = model.resonance(params)
    f_r, peak = resonance((f, mag))
    assert abs(f_r - f_exact) < 0.005
    assert peak == pytest.approx(peak_exact, rel=0.003)


@pytest.mark.parametrize("zeta", [0.1, 0.3, 0.6])
def test_sdof_formulas_and_exact_fit(zeta):
    r, peak = sdof_peak(zeta)
    rr = np.linspace(0.2, 2.0, 200001)
    dense = sdof_transmissibility(rr, 1.0, zeta)
    assert peak == pytest.approx(dense.max(), rel=1e-9)
    assert r == pytest.approx(rr[np.argmax(dense)], abs=1e-4)
    if zeta <= 0.1:  # the NOTES.md approximation holds for light damping
        assert peak == pytest.approx(math.sqrt(1 + 4 * zeta**2) / (2 * zeta), rel=0.01)
    assert zeta_from_peak(peak) == pytest.approx(zeta, rel=1e-8)
    f = np.arange(0.0, 20.0, 0.05)
    fit = fit_sdof((f, sdof_transmissibility(f, 2.0, zeta)))
    assert fit.damping_ratio == pytest.approx(zeta, rel=1e-4)
    assert fit.natural_frequency_hz == pytest.approx(2.0, rel=1e-4)
    assert resonance((f, sdof_transmissibility(f, 2.0, zeta)))[0] == pytest.approx(
        2.0 * r, abs=1e-3
    )


def _sdof_output(x, fs, fn, zeta):
    """Absolute acceleration of a base-excited single mass (exact FOH discretisation)."""
    w = 2 * np.pi * fn
    a = np.array([[0.0, 1.0], [-(w**2), -2 * zeta * w]])  # relative z, z'
    b = np.array([[0.0], [-1.0]])
    c = np.array([[-(w**2), -2 * zeta * w]])  # a0 + z'' = -(w^2 z + 2 zeta w z')
    d = np.array([[0.0]])
    ad, bd, cd, dd, _ = signal.cont2discrete((a, b, c, d), 1.0 / fs, method="foh")
    return signal.dlsim((ad, bd, cd, dd, 1.0 / fs), x)[1][:, 0]


@pytest.mark.parametrize("zeta", [0.1, 0.3, 0.6])
def test_damping_ratio_of_simulated_sdof_within_5_percent(zeta):
    x = _random_input(300.0, seed=21)
    y = _with_noise(_sdof_output(x, FS, 2.0, zeta), 0.05, seed=22)
    s = estimate_transmissibility(x, y, FS)
    assert damping_ratio(s) == pytest.approx(zeta, rel=0.05)
    assert damping_ratio(s, method="peak") == pytest.approx(zeta, rel=0.05)
    fit = fit_sdof(s)
    assert fit.natural_frequency_hz == pytest.approx(2.0, rel=0.02)
    assert fit.rms_relative_error < 0.02
    f_r, peak = resonance(s)
    r_exact, peak_exact = sdof_peak(zeta)
    assert abs(f_r - 2.0 * r_exact) < 0.06
    assert peak == pytest.approx(peak_exact, rel=0.015)


def test_two_mass_seat_damping_is_an_equivalent_value(random_records):
    params, x, y = random_records["default"]
    s = estimate_transmissibility(x, y, FS)
    zeta = damping_ratio(s)
    # the fitted single-mass curve reproduces the measured peak of the two-mass seat
    assert 0.3 < zeta < 1.0
    assert sdof_peak(zeta)[1] == pytest.approx(model.resonance(params)[1], rel=0.05)
    flat = Spectrum.from_spectra(s.frequency_hz, s.gxx, s.gxx, s.gxx.astype(complex))
    assert math.isnan(damping_ratio(flat))  # |H| = 1 everywhere: no resonance peak


def test_transmissibility_at_interpolates_between_bins():
    f = np.arange(0.0, 10.0, 0.5)
    h = sdof_transmissibility(f, 2.0, 0.3) * np.exp(-1j * 0.1 * f)
    s = Spectrum.from_spectra(f, np.ones_like(f), np.abs(h) ** 2, h)
    pts = transmissibility_at(s, [1.0, 1.25, 9.5])
    np.testing.assert_allclose(pts.magnitude[[0, 2]], np.abs(h[[2, 19]]))
    assert pts.magnitude[1] == pytest.approx(0.5 * (abs(h[2]) + abs(h[3])))
    np.testing.assert_allclose(pts.phase_rad, -0.1 * pts.frequency_hz, atol=1e-12)
    np.testing.assert_allclose(pts.coherence, 1.0)
