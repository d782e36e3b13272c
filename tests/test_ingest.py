"""seat_analysis.ingest: aligning floor/seat accelerometer streams onto one uniform grid."""

import math
import time

import numpy as np
import pytest
from scipy import signal

from seat_analysis.ingest import (
    AlignedBlock,
    StreamAligner,
    align_records,
    estimate_rate,
    flat_counters,
    snap_rate,
)

pytestmark = pytest.mark.unit

EPOCH = 1.7e9  # realistic absolute header stamps (float64 resolution ~0.24 us)
G = 9.81


# ----------------------------------------------------------------------------- helpers
def collect(blocks):
    """Concatenated (times, floor, seat, segment start indices) of a list of blocks."""
    if not blocks:
        return np.empty(0), np.empty(0), np.empty(0), []
    for b in blocks:
        assert isinstance(b, AlignedBlock)
        assert b.floor.shape == b.seat.shape and b.floor.ndim == 1 and len(b) > 0
    t = np.concatenate([b.times_s for b in blocks])
    f = np.concatenate([b.floor for b in blocks])
    s = np.concatenate([b.seat for b in blocks])
    starts, pos = [], 0
    for b in blocks:
        if b.starts_new_segment:
            starts.append(pos)
        pos += len(b)
    return t, f, s, starts


def feed_in_time_order(al, ft, fv, st, sv, chunk_s=0.05, seat_delay_s=0.0, per_sample=False):
    """Live-like feeding: every chunk_s of 'wall time' push what has 'arrived', then pull.

    A seat sample stamped t arrives at t + seat_delay_s (floor samples at their stamp).
    """
    blocks = []
    t_start = min(ft[0], st[0])
    t_end = max(ft[-1], st[-1] + seat_delay_s)
    fi = si = 0
    now = t_start
    while fi < ft.size or si < st.size:
        now += chunk_s
        fj = int(np.searchsorted(ft, now, side="right")) if now <= t_end else ft.size
        sj = int(np.searchsorted(st + seat_delay_s, now, side="right")) if now <= t_end else st.size
        if per_sample:
            for i in range(fi, fj):
                al.push_sample("floor", float(ft[i]), float(fv[i]))
            for i in range(si, sj):
                al.push_sample("seat", float(st[i]), float(sv[i]))
        else:
            al.push("floor", ft[fi:fj], fv[fi:fj])
            al.push("seat", st[si:sj], sv[si:sj])
        fi, si = fj, sj
        blocks += al.pull()
    return blocks + al.flush()


def fit_sine(t, x, freq):
    """Amplitude and phase of x ~ A sin(2 pi f t + phi) (+ constant), least squares."""
    w = 2 * np.pi * freq * (t - t[0])
    m = np.column_stack([np.sin(w), np.cos(w), np.ones_like(w)])
    (a, b, _), *_ = np.linalg.lstsq(m, x, rcond=None)
    return math.hypot(a, b), math.atan2(b, a)


def wrap(phi):
    return (phi + np.pi) % (2 * np.pi) - np.pi


def uniform_stamps(rate, duration, start=EPOCH):
    return start + np.arange(int(round(duration * rate))) / rate


def jittered_stamps(rate, duration, rng, frac=0.10, start=EPOCH):
    n = int(round(duration * rate))
    return start + (np.arange(n) + rng.uniform(-frac, frac, n)) / rate


def sine(t, freq, amp=1.0, phase=0.0):
    return amp * np.sin(2 * np.pi * freq * (t - EPOCH) + phase)


# ------------------------------------------------------------------- rate helpers
def test_rate_snapping_and_robust_estimate():
    assert snap_rate(1000.3) == 1000.0
    assert snap_rate(499.0) == 500.0
    assert snap_rate(1023.0) == 1024.0
    assert snap_rate(1000.0 / 3.0) == pytest.approx(1000.0 / 3.0, rel=1e-12)  # not snapped
    assert snap_rate(1010.0) == 1010.0  # 1 %: not snapped
    t = uniform_stamps(333.3333333333333, 2.0)
    t = np.delete(t, [50, 51, 52, 300])  # drops must not bias the estimate
    assert estimate_rate(t) == pytest.approx(1000.0 / 3.0, rel=1e-7)  # epoch-stamp ulp
    rng = np.random.default_rng(3)
    assert estimate_rate(jittered_stamps(2000.0, 0.1, rng)) == pytest.approx(2000.0, rel=0.005)
    assert math.isnan(estimate_rate([1.0]))


# --------------------------------------------------------------- pass-through & DC
def test_identical_rates_same_stamps_pass_through_exactly():
    rng = np.random.default_rng(0)
    t = uniform_stamps(1000.0, 10.0)
    x = G + rng.standard_normal(t.size)
    y = G + 0.5 * rng.standard_normal(t.size)
    fs, f, s, c, starts = align_records(t, x, t, y, dc_removal="none")
    assert fs == 1000.0 and c["detected_rate_hz"] == 1000.0
    np.testing.assert_array_equal(f, x)
    np.testing.assert_array_equal(s, y)
    assert list(starts) == [0]
    assert c["samples"] == t.size and c["interpolated_samples"] == 0 and c["gaps"] == 0
    assert c["received"] == {"floor": t.size, "seat": t.size} and c["rejected_samples"] == 0

    # default high-pass: exactly the documented filter, started in steady state at the
    # mean of the first dc_init_s = 2 s, identical for both streams
    fs, fh, sh, c, _ = align_records(t, x, t, y)
    sos = signal.butter(2, 0.1, "highpass", fs=1000.0, output="sos")
    zi = signal.sosfilt_zi(sos)
    for got, raw in ((fh, x), (sh, y)):
        ref, _ = signal.sosfilt(sos, raw, zi=zi * raw[:2000].mean())
        np.testing.assert_allclose(got, ref, rtol=0, atol=1e-12)
    blocks = StreamAligner(dc_removal="none").flush()
    assert blocks == []


@pytest.mark.parametrize("mode", ["highpass", "mean"])
def test_gravity_offset_removed_without_start_transient(mode):
    t = uniform_stamps(1000.0, 20.0)
    x = G + sine(t, 5.0, 1.0)
    y = G + sine(t, 5.0, 0.7, -0.5)
    _, f, s, c, _ = align_records(t, x, t, y, dc_removal=mode)
    assert c["samples"] == t.size
    for out, amp in ((f, 1.0), (s, 0.7)):
        # gravity gone (the running mean of "mean" lags a little: ~A / (w t) early on)
        assert abs(out[2000:].mean()) < (1e-3 if mode == "highpass" else 1e-2)
        # no 9.81 step transient: only the ~(f_c / f) A one of a sine switched on at t0
        assert np.max(np.abs(out)) < 1.05 * amp
    tt = t[5000:]
    a_f, p_f = fit_sine(tt, f[5000:], 5.0)
    a_s, p_s = fit_sine(tt, s[5000:], 5.0)
    assert a_s / a_f == pytest.approx(0.7, rel=1e-3)
    assert wrap(p_s - p_f) == pytest.approx(-0.5, abs=1e-3)
    _, fn, _, _, _ = align_records(t, x, t, y, dc_removal="none")
    assert fn.mean() == pytest.approx(G, abs=1e-3)  # the offset really was there


def test_highpass_effect_at_half_hertz_is_identical_on_both_streams():
    # 0.5 Hz: the documented |H| = 0.9992 on each stream, ratio and phase untouched
    t = uniform_stamps(200.0, 120.0)
    x = G + sine(t, 0.5, 1.0)
    y = G + sine(t, 0.5, 1.6, 0.4)
    _, f, s, _, _ = align_records(t, x, t, y)
    sl = slice(40 * 200, None)
    a_f, p_f = fit_sine(t[sl], f[sl], 0.5)
    a_s, p_s = fit_sine(t[sl], s[sl], 0.5)
    assert a_f == pytest.approx(0.9992, abs=5e-4)
    assert a_s / a_f == pytest.approx(1.6, rel=1e-4)
    assert wrap(p_s - p_f) == pytest.approx(0.4, abs=1e-4)


# ------------------------------------------------------------- starts and latency
def test_output_starts_at_the_later_stream():
    t = uniform_stamps(1000.0, 6.0)
    ts = t[500:]  # seat starts 0.5 s later, same grid
    x, y = sine(t, 3.0), sine(ts, 3.0, 0.5)
    blocks = StreamAligner(dc_removal="none").flush()
    assert blocks == []
    al = StreamAligner(dc_removal="none")
    al.push("floor", t, x)
    al.push("seat", ts, y)
    tt, f, s, starts = collect(al.flush())
    assert tt[0] == pytest.approx(ts[0], abs=1e-6)
    np.testing.assert_array_equal(f, x[500:])
    np.testing.assert_array_equal(s, y)
    assert starts == [0]

    # floor starts later and off the seat's grid: grid anchored at the floor's first stamp
    tf = uniform_stamps(1000.0, 5.0, start=EPOCH + 0.7003)
    al = StreamAligner(dc_removal="none")
    al.push("floor", tf, sine(tf, 3.0))
    al.push("seat", t, sine(t, 3.0, 0.5))
    tt, f, s, _ = collect(al.flush())
    assert tt[0] == pytest.approx(tf[0], abs=1e-6)
    np.testing.assert_array_equal(f, sine(tf, 3.0))
    # interpolated seat; tolerance = float64 resolution of epoch stamps (0.24 us) x slope
    np.testing.assert_allclose(s, sine(tt, 3.0, 0.5), atol=5e-6)


@pytest.mark.parametrize("per_sample", [False, True])
def test_seat_delivered_two_seconds_late_gives_identical_output(per_sample):
    rng = np.random.default_rng(1)
    t = jittered_stamps(1000.0, 12.0, rng)
    x = G + rng.standard_normal(t.size)
    y = G + 0.5 * rng.standard_normal(t.size)
    ref = collect(feed_in_time_order(StreamAligner(), t, x, t, y))
    late_al = StreamAligner()
    late = collect(feed_in_time_order(late_al, t, x, t, y, seat_delay_s=2.0, per_sample=per_sample))
    for a, b in zip(ref[:3], late[:3]):
        np.testing.assert_array_equal(a, b)
    assert ref[3] == late[3] == [0]
    assert late_al.counters["samples"] == ref[0].size > 0.99 * t.size
    assert late_al.counters["rejected_samples"] == 0


# ----------------------------------------------------------------------- jitter
@pytest.mark.parametrize("freq", [2.0, 15.0])
def test_stamp_jitter_preserves_ratio_and_phase(freq):
    rng = np.random.default_rng(int(freq))
    tf = jittered_stamps(1000.0, 20.0, rng)
    ts = jittered_stamps(1000.0, 20.0, rng)
    x = G + sine(tf, freq, 1.0)
    y = G + sine(ts, freq, 0.6, -0.4)
    fs, f, s, c, _ = align_records(tf, x, ts, y)
    assert fs == 1000.0 and c["detected_rate_hz"] == 1000.0
    tt = max(tf[0], ts[0]) + np.arange(f.size) / fs
    sl = slice(4000, None)
    a_f, p_f = fit_sine(tt[sl], f[sl], freq)
    a_s, p_s = fit_sine(tt[sl], s[sl], freq)
    assert a_s / a_f == pytest.approx(0.6, rel=0.01)
    assert abs(wrap(p_s - p_f) + 0.4) < 0.02
    # and the samples themselves are the true signal at the grid times (interpolated on
    # the real stamps: ignoring the jitter would be off by up to 2 pi f * 0.1 ms = 1e-2 at
    # 15 Hz; what remains is the ~0.5 us float64 resolution of epoch stamps x the slope)
    _, fn, sn, _, _ = align_records(tf, x, ts, y, dc_removal="none")
    np.testing.assert_allclose(fn, G + sine(tt, freq, 1.0), atol=1e-4)
    np.testing.assert_allclose(sn, G + sine(tt, freq, 0.6, -0.4), atol=1e-4)


# ---------------------------------------------------------------- different rates
@pytest.mark.parametrize(
    "rate_f,rate_s,configured,expected",
    [
        (1000.0, 500.0, None, 1000.0),
        (500.0, 1000.0 / 3.0, None, 500.0),
        (1000.0, 500.0, 500.0, 500.0),  # floor decimated by 2 through the FIR
        (500.0, 1000.0 / 3.0, 1000.0 / 3.0, 1000.0 / 3.0),  # floor 1.5x: FIR path, k = 2
        (500.0, 1000.0, None, 1000.0),  # the seat is the faster one
    ],
)
def test_different_rates_aligned_with_amplitude_ratio(rate_f, rate_s, configured, expected):
    rng = np.random.default_rng(7)
    tf = jittered_stamps(rate_f, 12.0, rng, frac=0.02)
    ts = jittered_stamps(rate_s, 12.0, rng, frac=0.02, start=EPOCH + 0.0013)
    x = sine(tf, 5.0, 1.0)
    y = sine(ts, 5.0, 0.8, -0.25)
    fs, f, s, c, starts = align_records(tf, x, ts, y, rate_hz=configured, dc_removal="none")
    assert fs == pytest.approx(expected, rel=1e-12)
    assert c["rate_hz"] == fs and c["detected_rate_hz"] == pytest.approx(max(rate_f, rate_s))
    assert list(starts) == [0] and c["gaps"] == 0
    assert f.size > 0.98 * 12.0 * fs
    # the first output time: the later start (FIR streams lose their half length there)
    al = StreamAligner(rate_hz=configured, dc_removal="none")
    al.push("floor", tf, x)
    al.push("seat", ts, y)
    tt, f2, _s2, _ = collect(al.flush())
    np.testing.assert_array_equal(f2, f)
    np.testing.assert_allclose(np.diff(tt), 1.0 / fs, atol=1e-6)
    assert tt[0] >= max(tf[0], ts[0]) - 1e-6 and tt[0] < max(tf[0], ts[0]) + 0.1
    a_f, p_f = fit_sine(tt, f, 5.0)
    a_s, p_s = fit_sine(tt, s, 5.0)
    assert a_s / a_f == pytest.approx(0.8, rel=0.01)
    assert abs(wrap(p_s - p_f) + 0.25) < 0.02
    np.testing.assert_allclose(f, sine(tt, 5.0, 1.0), atol=1e-3)
    np.testing.assert_allclose(s, sine(tt, 5.0, 0.8, -0.25), atol=1e-3)


def test_downsampling_is_anti_aliased():
    # floor 1000 Hz carrying 5 Hz + 150 Hz (in band at 500 Hz) + 400 Hz (above the output
    # Nyquist, would alias to 100 Hz); output configured at 500 Hz
    tf = uniform_stamps(1000.0, 8.0)
    ts = uniform_stamps(500.0, 8.0)
    x = sine(tf, 5.0) + sine(tf, 150.0, 0.5) + sine(tf, 400.0, 1.0)
    _, f, _, _, _ = align_records(tf, x, ts, sine(ts, 5.0), rate_hz=500.0, dc_removal="none")
    al = StreamAligner(rate_hz=500.0, dc_removal="none")
    al.push("floor", tf, x)
    al.push("seat", ts, sine(ts, 5.0))
    tt, f, _, _ = collect(al.flush())
    residual = f - sine(tt, 5.0) - sine(tt, 150.0, 0.5)
    assert np.sqrt(np.mean(residual**2)) < 1e-3  # 400 Hz suppressed (>= 60 dB)
    a150, _ = fit_sine(tt, f - sine(tt, 5.0), 150.0)
    assert a150 == pytest.approx(0.5, rel=1e-3)  # passband flat


# ------------------------------------------------------------------------ gaps
def test_short_gap_is_interpolated_and_counted():
    t = uniform_stamps(1000.0, 10.0)
    x, y = sine(t, 5.0), sine(t, 5.0, 0.5, 0.2)
    drop = [5000, 5001, 5002]
    keep = np.ones(t.size, bool)
    keep[drop] = False
    _fs, f, s, c, starts = align_records(t[keep], x[keep], t, y, dc_removal="none")
    assert c["interpolated_samples"] == 3
    assert c["gaps"] == 0 and list(starts) == [0] and c["stream_gaps"]["floor"] == 0
    assert f.size == t.size
    np.testing.assert_allclose(f[drop], x[drop], atol=1e-5)  # cubic across a 4-period hole
    np.testing.assert_array_equal(np.delete(f, drop), x[keep])
    np.testing.assert_array_equal(s, y)


@pytest.mark.parametrize("configured", [None, 500.0])
def test_long_gap_ends_the_segment(configured):
    t = uniform_stamps(1000.0, 12.0)
    x, y = sine(t, 5.0), sine(t, 5.0, 0.5, 0.2)
    keep = (t < EPOCH + 5.0) | (t >= EPOCH + 7.0)  # seat: 2 s missing
    al = StreamAligner(rate_hz=configured, dc_removal="none")
    blocks = feed_in_time_order(al, t, x, t[keep], y[keep])
    tt, f, s, starts = collect(blocks)
    c = al.counters
    assert c["gaps"] == 1 and c["segments"] == 2 and c["stream_gaps"] == {"floor": 0, "seat": 1}
    assert c["interpolated_samples"] == 0
    assert len(starts) == 2 and starts[0] == 0
    last_before, first_after = t[keep][t[keep] < EPOCH + 6.0][-1], t[keep][t[keep] > EPOCH + 6][0]
    inside = (tt > last_before + 1e-6) & (tt < first_after - 1e-6)
    assert not inside.any()  # nothing across the gap
    assert tt[starts[1] - 1] <= last_before + 1e-6 and tt[starts[1]] >= first_after - 1e-6
    if configured is None:
        assert f.size == keep.sum()
        np.testing.assert_array_equal(s, y[keep])
        np.testing.assert_array_equal(f, x[keep])
    else:
        np.testing.assert_allclose(f, sine(tt, 5.0), atol=1e-3)


def test_gap_slightly_over_the_limit_is_not_interpolated():
    t = uniform_stamps(1000.0, 6.0)
    keep = np.ones(t.size, bool)
    keep[3000:3006] = False  # 7 periods > 5 periods
    _, f, _, c, starts = align_records(
        t[keep], sine(t[keep], 5.0), t, sine(t, 5.0), dc_removal="none"
    )
    assert c["gaps"] == 1 and c["interpolated_samples"] == 0 and len(starts) == 2
    assert f.size == keep.sum()
    _, _, _, c, starts = align_records(
        t[keep], sine(t[keep], 5.0), t, sine(t, 5.0), dc_removal="none", max_interp_gap_s=0.01
    )
    assert c["gaps"] == 0 and c["interpolated_samples"] == 6 and len(starts) == 1


# ------------------------------------------------------------------- rejections
def _dirty_floor(t, x):
    """t, x with garbage inserted; returns (stamps, values, expected per-reason counts)."""
    ts, vs = list(t), list(x)
    plan = [
        (100, "nan_value"),
        (200, "inf_value"),
        (300, "nan_stamp"),
        (400, "inf_stamp"),
        (500, "dup"),
        (600, "dup"),
        (700, "ooo"),
        (800, "ooo"),
        (900, "ooo"),
        (1000, "nan_value"),
        (1100, "dup"),
    ]
    for idx, kind in sorted(plan, reverse=True):
        stamp, val = t[idx], 123.0
        if kind == "nan_value":
            val = math.nan
        elif kind == "inf_value":
            val = -math.inf
        elif kind == "nan_stamp":
            stamp = math.nan
        elif kind == "inf_stamp":
            stamp = math.inf
        elif kind == "ooo":
            stamp = t[idx - 10]
        ts.insert(idx + 1, stamp)  # right after the sample idx
        vs.insert(idx + 1, val)
    return np.array(ts), np.array(vs), {"nan": 5, "dup": 3, "ooo": 3}


@pytest.mark.parametrize("per_sample", [False, True])
def test_bad_samples_rejected_and_counted_exactly(per_sample):
    t = uniform_stamps(1000.0, 4.0)
    x, y = sine(t, 5.0), sine(t, 5.0, 0.5)
    dt, dx, exp = _dirty_floor(t, x)
    _clean_fs, clean_f, clean_s, _, _ = align_records(t, x, t, y)
    al = StreamAligner()
    if per_sample:
        for a, b in zip(dt, dx):
            al.push_sample("floor", a, b)
    else:
        al.push("floor", dt, dx)
    al.push("seat", t, y)
    _, f, s, _ = collect(al.flush())
    c = al.counters
    assert c["rejected_nan"] == {"floor": exp["nan"], "seat": 0}
    assert c["rejected_duplicate"] == {"floor": exp["dup"], "seat": 0}
    assert c["rejected_out_of_order"] == {"floor": exp["ooo"], "seat": 0}
    assert c["rejected_samples"] == sum(exp.values())
    assert c["received"] == {"floor": dt.size, "seat": t.size}
    np.testing.assert_array_equal(f, clean_f)  # garbage left no trace
    np.testing.assert_array_equal(s, clean_s)


def test_absurd_future_stamp_rejected_and_stream_survives():
    t = uniform_stamps(1000.0, 4.0)
    x, y = sine(t, 5.0), sine(t, 5.0, 0.5)
    ts = np.insert(t, 2001, t[2000] + 1e7)  # one stamp ~4 months ahead
    ys = np.insert(y, 2001, 0.0)
    _, f_ref, s_ref, _, _ = align_records(t, x, t, y)
    al = StreamAligner()
    blocks = []

    def b(i):  # seat index of floor index i
        return i if i <= 2001 else i + 1

    for i in range(0, t.size, 50):  # live-like interleaving
        al.push("floor", t[i : i + 50], x[i : i + 50])
        al.push("seat", ts[b(i) : b(i + 50)], ys[b(i) : b(i + 50)])
        blocks += al.pull()
    _, f, s, _ = collect(blocks + al.flush())
    assert al.counters["rejected_future"] == {"floor": 0, "seat": 1}
    assert al.counters["rejected_out_of_order"]["seat"] == 0
    np.testing.assert_array_equal(s, s_ref)
    np.testing.assert_array_equal(f, f_ref)
    # without the guard the absurd stamp is accepted and the stream dies (all later samples
    # are out of order): why the guard is on by default
    _, _, _, c, _ = align_records(t, x, ts, ys, max_future_s=None)
    assert c["rejected_out_of_order"]["seat"] == t.size - 2001


def test_push_never_raises_on_bad_data_only_on_programming_errors():
    al = StreamAligner()
    al.push("floor", [], [])
    al.push("seat", np.empty(0), np.empty(0))
    al.push("floor", 1.0, 2.0)  # scalars are one sample
    al.push("cushion", [2.0], [1.0])  # topic alias of "seat"
    al.push_sample("floor", None, 1.0)
    al.push_sample("floor", 3.0, "x")
    al.push_sample("seat", math.nan, 1.0)
    al.push("floor", [math.nan, math.inf, -math.inf], [1.0, 2.0, 3.0])
    assert al.pull() == [] and al.flush() == []
    c = al.counters
    assert c["received"] == {"floor": 6, "seat": 2}
    assert c["rejected_nan"] == {"floor": 5, "seat": 1}
    with pytest.raises(ValueError):
        al.push("floor", [1.0, 2.0], [1.0])
    with pytest.raises(ValueError):
        al.push("floor", np.zeros((2, 2)), np.zeros((2, 2)))
    with pytest.raises(ValueError):
        al.push("floor", ["a"], ["b"])
    with pytest.raises(ValueError):
        al.push("wheel", [1.0], [1.0])
    with pytest.raises(ValueError):
        al.push_sample("wheel", 1.0, 1.0)
    for bad in (
        {"rate_hz": 0.0},
        {"rate_hz": -5},
        {"dc_removal": "median"},
        {"dc_cutoff_hz": math.nan},
        {"latency_s": -1.0},
        {"dc_order": 3},
        {"detect_samples": 2},
        {"max_interp_gap_s": 0.0},
    ):
        with pytest.raises(ValueError):
            StreamAligner(**bad)


def test_random_garbage_never_raises_and_output_is_finite():
    rng = np.random.default_rng(11)
    al = StreamAligner()
    base = EPOCH
    n_out = 0
    for step in range(300):
        for name in ("floor", "seat"):
            n = int(rng.integers(0, 40))
            t = base + step * 0.02 + np.sort(rng.uniform(0, 0.02, n))
            v = G + rng.standard_normal(n)
            bad = rng.random(n)
            t[bad < 0.03] = np.nan
            v[(bad > 0.03) & (bad < 0.05)] = np.inf
            t[(bad > 0.05) & (bad < 0.07)] -= rng.uniform(
                0, 5, int(np.sum((bad > 0.05) & (bad < 0.07)))
            )
            t[(bad > 0.07) & (bad < 0.072)] = rng.choice([0.0, -1e12, 1e300, base + 1e6])
            if rng.random() < 0.05:
                t = t[:0]
                v = v[:0]
            al.push(name, t, v)
            if n and rng.random() < 0.3:
                al.push_sample(
                    name,
                    float(rng.choice([math.nan, 0.0, base + step * 0.02])),
                    float(rng.standard_normal()),
                )
        for b in al.pull():
            assert np.all(np.isfinite(b.floor)) and np.all(np.isfinite(b.seat))
            n_out += len(b)
    for b in al.flush():
        assert np.all(np.isfinite(b.floor)) and np.all(np.isfinite(b.seat))
        n_out += len(b)
    c = al.counters
    assert c["samples"] == n_out
    assert c["rejected_samples"] > 0


# --------------------------------------------------------- batching independence
def _messy_record(rate_f, rate_s, seed):
    rng = np.random.default_rng(seed)
    tf = jittered_stamps(rate_f, 9.0, rng)
    ts = jittered_stamps(rate_s, 9.0, rng, start=EPOCH + 0.37)
    x = G + rng.standard_normal(tf.size)
    y = G + 0.5 * rng.standard_normal(ts.size)
    kf = np.ones(tf.size, bool)
    kf[2000:2003] = False  # short gap in floor
    ks = (ts < EPOCH + 4.0) | (ts > EPOCH + 5.5)  # long gap in seat
    return tf[kf], x[kf], ts[ks], y[ks]


@pytest.mark.parametrize(
    "kw,rates",
    [
        ({}, (1000.0, 1000.0)),
        ({}, (1000.0, 500.0)),
        ({"rate_hz": 500.0}, (1000.0, 500.0)),
        ({"dc_removal": "mean"}, (500.0, 1000.0 / 3.0)),
    ],
)
def test_batch_sizes_and_interleaving_do_not_change_the_output(kw, rates):
    tf, x, ts, y = _messy_record(*rates, seed=5)
    fs, f_ref, s_ref, c_ref, starts_ref = align_records(tf, x, ts, y, **kw)
    assert len(starts_ref) == 2 and c_ref["samples"] == f_ref.size > 0

    def check(blocks, al):
        tt, f, s, starts = collect(blocks)
        np.testing.assert_array_equal(f, f_ref)
        np.testing.assert_array_equal(s, s_ref)
        assert starts == list(starts_ref)
        assert al.counters == c_ref
        np.testing.assert_allclose(np.diff(tt)[np.diff(tt) < 1.5 / fs], 1.0 / fs, atol=1e-6)

    # per-sample callbacks with a pull every 20 ms
    al = StreamAligner(**kw)
    check(feed_in_time_order(al, tf, x, ts, y, chunk_s=0.02, per_sample=True), al)
    # random batch lengths (0..0.3 s), random interleaving, random pull moments; neither
    # stream runs more than 3 s ahead of the other (the latency_s limit is 5 s)
    rng = np.random.default_rng(9)
    al = StreamAligner(**kw)
    blocks, pos = [], {"floor": EPOCH, "seat": EPOCH}
    data = {"floor": (tf, x), "seat": (ts, y)}
    while min(pos.values()) < EPOCH + 10.0:
        name = "floor" if rng.random() < 0.5 else "seat"
        other = "seat" if name == "floor" else "floor"
        new = min(pos[name] + rng.uniform(0.0, 0.3), pos[other] + 3.0)
        t, v = data[name]
        sl = slice(
            int(np.searchsorted(t, pos[name], side="right")),
            int(np.searchsorted(t, new, side="right")),
        )
        if rng.random() < 0.2:
            for a, b in zip(t[sl], v[sl]):
                al.push_sample(name, a, b)
        else:
            al.push(name, t[sl], v[sl])
        pos[name] = new
        if rng.random() < 0.4:
            blocks += al.pull()
    check(blocks + al.flush(), al)


def test_reset_forgets_everything():
    tf, x, ts, y = _messy_record(1000.0, 1000.0, seed=2)
    _fs, f_ref, _, c_ref, _ = align_records(tf, x, ts, y)
    al = StreamAligner()
    al.push("floor", tf[:3000], x[:3000])
    al.push("seat", ts[:100] + 1000.0, y[:100])
    al.pull()
    al.reset()
    assert al.counters["samples"] == 0 and al.rate_hz is None
    al.push("floor", tf, x)
    al.push("seat", ts, y)
    _, f, _, _ = collect(al.flush())
    np.testing.assert_array_equal(f, f_ref)
    assert al.counters == c_ref


# ---------------------------------------------------------- latency limit (live)
def test_silent_stream_closes_after_latency_and_late_samples_are_rejected():
    t = uniform_stamps(1000.0, 20.0)
    x, y = sine(t, 5.0), sine(t, 5.0, 0.5)
    al = StreamAligner(latency_s=2.0, dc_removal="none")
    blocks = []
    for i in range(0, t.size, 20):
        al.push("floor", t[i : i + 20], x[i : i + 20])
        if i == 13000:  # ... then its backlog arrives
            back = (t >= EPOCH + 5.0) & (t < EPOCH + 13.0)
            al.push("seat", t[back], y[back])
        if t[i] < EPOCH + 5.0 or i >= 13000:  # seat silent for 8 s ...
            al.push("seat", t[i : i + 20], y[i : i + 20])
        blocks += al.pull()
        assert al._floor.tb.size < 3.5 * 1000  # bounded: ~latency_s of data
        if i == 8000:  # output did not wait for seat
            assert collect(blocks)[0][-1] > EPOCH + 4.9
    tt, f, s, starts = collect(blocks + al.flush())
    c = al.counters
    assert c["gaps"] == 1 and len(starts) == 2
    assert c["rejected_late"]["seat"] > 0 and c["rejected_late"]["floor"] == 0
    assert not ((tt > EPOCH + 5.0) & (tt < EPOCH + 10.9)).any()
    idx = np.rint((tt - EPOCH) * 1000.0).astype(int)  # on the input grid: exact
    np.testing.assert_array_equal(s, y[idx])
    np.testing.assert_array_equal(f, x[idx])
    # latency_s=None waits for the backlog instead: nothing lost
    al = StreamAligner(latency_s=None, dc_removal="none")
    for i in range(0, t.size, 20):
        al.push("floor", t[i : i + 20], x[i : i + 20])
        if i == 13000:
            al.push("seat", t[back], y[back])
        if t[i] < EPOCH + 5.0 or i >= 13000:
            al.push("seat", t[i : i + 20], y[i : i + 20])
        al.pull()
    al.flush()
    assert al.counters["samples"] == t.size and al.counters["gaps"] == 0


def test_partner_silent_before_rate_detection_keeps_memory_bounded():
    t = uniform_stamps(1000.0, 30.0)
    al = StreamAligner(latency_s=2.0, dc_removal="none")
    for i in range(0, t.size, 100):
        al.push("floor", t[i : i + 100], sine(t[i : i + 100], 5.0))
        assert al.pull() == []
    assert al._floor.tb.size <= 2100
    ts = t[-500:]
    al.push("seat", ts, sine(ts, 5.0))
    tt, f, _, _ = collect(al.flush())
    assert tt[0] == pytest.approx(ts[0], abs=1e-6) and f.size == 500


def test_flush_ends_a_record_and_the_next_one_starts_a_new_segment():
    t = uniform_stamps(1000.0, 6.0)
    x, y = sine(t, 5.0), sine(t, 5.0, 0.5)
    al = StreamAligner(dc_removal="none")
    al.push("floor", t[:3000], x[:3000])
    al.push("seat", t[:3000], y[:3000])
    first = al.flush()
    al.push("floor", t[3000:], x[3000:])
    al.push("seat", t[3000:], y[3000:])
    second = al.flush()
    _tt, f, s, starts = collect(first + second)
    assert starts == [0, 3000] and al.counters["gaps"] == 1
    np.testing.assert_array_equal(f, x)  # nothing lost at the seam
    np.testing.assert_array_equal(s, y)
    assert al.counters["rejected_samples"] == 0


def test_flat_counters_for_diagnostics():
    t = uniform_stamps(1000.0, 2.0)
    _, _, _, c, _ = align_records(t, sine(t, 5.0), t, sine(t, 5.0))
    flat = flat_counters(c)
    assert flat["received_floor"] == t.size and flat["samples"] == t.size
    assert flat["rejected_nan_seat"] == 0 and flat["detected_rate_hz"] == 1000.0
    assert all(not isinstance(v, dict) for v in flat.values())


# ------------------------------------------------------------------ performance
def test_per_sample_push_cost_2khz_two_streams(capsys):
    n = 20000  # 10 s at 2 kHz
    t = (uniform_stamps(2000.0, 10.0)).tolist()
    x = (G + np.sin(np.arange(n) * 0.01)).tolist()
    y = (G + 0.5 * np.sin(np.arange(n) * 0.01)).tolist()
    al = StreamAligner()
    push = al.push_sample
    out = 0
    cpu0 = time.process_time()
    for i in range(n):
        push("floor", t[i], x[i])
        push("seat", t[i], y[i])
        if i % 40 == 39:  # pull every 20 ms
            out += sum(len(b) for b in al.pull())
    out += sum(len(b) for b in al.flush())
    cpu = time.process_time() - cpu0
    al2 = StreamAligner()
    push = al2.push_sample
    cpu1 = time.process_time()
    for i in range(n):
        push("floor", t[i], x[i])
        push("seat", t[i], y[i])
    push_only = time.process_time() - cpu1
    with capsys.disabled():
        print(
            f"\n[ingest perf] 10 s of 2 x 2 kHz per-sample + 500 pulls: {cpu:.3f} s CPU; "
            f"push_sample alone {push_only / (2 * n) * 1e6:.2f} us/sample"
        )
    assert out == n
    assert cpu < 5.0  # generous: measured ~0.15 s
