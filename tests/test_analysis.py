"""The analysis pipeline against exact answers (the issue's accuracy criteria)."""

import numpy as np
import pytest
import scipy.signal

from seat_analysis import analysis, comfort, weighting
from seat_sim import excitations, model
from seat_sim.params import SeatParams

pytestmark = pytest.mark.unit
# the estimator is checked against an exact response: the default seat, linear friction
LINEAR_SEAT = SeatParams(friction="equivalent")

G = 9.80665


def run(floor, seat, fs, t0=1000.0, **settings):
    t = t0 + np.arange(len(floor)) / fs
    return analysis.analyze_records(t, floor + G, t, seat + G, settings)


def spectrum_error(res, params, f_lo=1.0, f_hi=8.0):
    spec = res.spectrum_arrays()
    f = np.asarray(spec["frequency_hz"])
    sel = (f >= f_lo) & (f <= f_hi)
    exact = np.abs(model.frequency_response(params, f[sel]))
    return np.max(np.abs(np.asarray(spec["magnitude"])[sel] / exact - 1))


@pytest.fixture(
    scope="module",
    params=[LINEAR_SEAT, LINEAR_SEAT.replace(K1=60e3, C1=2500.0, C2=600.0)],
    ids=["default", "stiff"],
)
def random_case(request):
    params = request.param
    fs = 200.0
    floor, _ = excitations.BandLimitedRandom(fs, 0.5, 20.0, 1.0, seed=7).generate(int(400 * fs))
    seat = model.simulate(params, floor, fs).cushion_acceleration
    noise = 0.05 * np.std(seat) * np.random.default_rng(3).standard_normal(len(seat))
    return params, fs, floor, seat + noise, run(floor, seat + noise, fs)


def test_random_input_with_noise_meets_accuracy(random_case):
    params, fs, floor, _seat, res = random_case
    assert res.method == "welch"
    assert spectrum_error(res, params) < 0.02
    f_r, peak = model.resonance(params)
    assert abs(res.resonance_frequency_hz - f_r) < 0.06
    assert res.peak_transmissibility == pytest.approx(peak, rel=0.015)
    # SEAT against the exact spectral SEAT for this floor PSD
    f, gff = scipy.signal.welch(floor, fs, nperseg=int(20 * fs))
    sel = (f > 0.3) & (f < 0.45 * fs)
    exact_seat = comfort.seat_value_from_spectra(
        f[sel], gff[sel], model.frequency_response(params, f[sel]), "Wk"
    )
    assert res.seat_value == pytest.approx(exact_seat, rel=0.03)
    assert res.coherence_at_peak > 0.95


def test_sweep_meets_accuracy_through_whole_record_estimate():
    params, fs = LINEAR_SEAT, 200.0
    floor, _ = excitations.RmsSweep(fs, 0.5, 20.0, 2.0, duration_s=120.0).generate(int(120 * fs))
    seat = model.simulate(params, floor, fs).cushion_acceleration
    res = run(floor, seat, fs)
    assert res.method == "whole_record" and res.excitation == "sweep"
    assert spectrum_error(res, params) < 0.03
    f_r, peak = model.resonance(params)
    assert abs(res.resonance_frequency_hz - f_r) < 0.06
    assert res.peak_transmissibility == pytest.approx(peak, rel=0.03)
    # plain Welch on the same sweep is biased (../shared/paper/NOTES.md): the method choice matters
    welch = run(floor, seat, fs, method="welch", resolution_hz=0.1)
    assert spectrum_error(welch, params, 0.8, 1.6) > 0.05


def test_paper_adams_sweep_that_stops_at_full_amplitude():
    """sweep(time, 5, 0, 0.1, 20, 20, 0.01): a displacement chirp cut off at 20 Hz."""
    params, fs = LINEAR_SEAT, 200.0
    floor, _ = excitations.paper_sweep(fs).generate(int(20 * fs))
    seat = model.simulate(params, floor, fs).cushion_acceleration
    res = run(floor, seat, fs)
    f_r, peak = model.resonance(params)
    assert res.excitation == "sweep"
    assert res.peak_transmissibility == pytest.approx(peak, rel=0.015)
    assert spectrum_error(res, params, 1.0, 8.0) < 0.03
    # the 20 s chirp crosses the flat resonance (+-1 % over 1.2-1.9 Hz) in about a second:
    # |H| ripples by ~1 % there, which moves the fitted peak by up to ~0.15 Hz
    assert abs(res.resonance_frequency_hz - f_r) < 0.2


def test_sine_dwell_reads_the_tone_and_warns():
    params, fs = LINEAR_SEAT, 200.0
    floor, _ = excitations.SineDwell(fs, 2.0, 0.005).generate(int(60 * fs))
    seat = model.simulate(params, floor, fs).cushion_acceleration
    a = analysis.SeatAnalysis()
    t = np.arange(len(floor)) / fs
    a.push("floor", t, floor + G)
    a.push("seat", t, seat + G)
    a.process(final=True)
    res = a.result()
    assert abs(res.resonance_frequency_hz - 2.0) <= 0.1
    assert res.peak_transmissibility == pytest.approx(
        abs(complex(model.frequency_response(params, 2.0))), rel=0.01
    )
    level, message = a.status(res)
    assert level == "WARN" and "narrowband" in message


@pytest.mark.parametrize("f_band", [0.5, 1.0, 4.0, 12.5, 31.5, 80.0])
def test_weighted_aw_of_a_pure_sine_is_the_weighting_factor(f_band):
    fs, amp = 500.0, 1.0
    n = int(max(60.0, 40 / f_band) * fs)
    t = np.arange(n) / fs
    x = amp * np.sin(2 * np.pi * f_band * t)
    res = run(x, 0.5 * x, fs)
    factor = weighting.weighting_factor("Wk", f_band)
    # the pipeline's a_w includes its start transient; compare on the settled stream
    assert res.floor.aw == pytest.approx(factor * amp / np.sqrt(2), rel=0.03)
    assert res.seat_value == pytest.approx(0.5, rel=0.01)


def test_real_sensor_streams_rates_jitter_latency_and_gaps():
    """Floor at 1 kHz, seat at 500 Hz with stamp jitter, delivered late, with a gap."""
    params = LINEAR_SEAT
    fs_sim = 1000.0
    floor, _ = excitations.BandLimitedRandom(fs_sim, 0.5, 20.0, 1.0, seed=11).generate(
        int(300 * fs_sim)
    )
    seat = model.simulate(params, floor, fs_sim).cushion_acceleration
    t = 50.0 + np.arange(len(floor)) / fs_sim
    rng = np.random.default_rng(5)
    seat_t = t[::2] + rng.uniform(-0.1e-3, 0.1e-3, len(t[::2]))
    seat_v = seat[::2] + G
    keep = np.ones(len(seat_t), bool)
    keep[60000:60003] = False  # 3 samples lost: interpolated
    a = analysis.SeatAnalysis()
    for i in range(0, len(t), 5000):  # seat stream arrives 2 s behind the floor stream
        a.push("floor", t[i : i + 5000], floor[i : i + 5000] + G)
        j = max(0, (i - 2000) // 2)
        a.push(
            "seat",
            seat_t[j : (i + 3000) // 2][keep[j : (i + 3000) // 2]],
            seat_v[j : (i + 3000) // 2][keep[j : (i + 3000) // 2]],
        )
        a.process()
    a.push("seat", seat_t[(len(t) - 2000) // 2 :], seat_v[(len(t) - 2000) // 2 :])
    a.push("floor", [t[100], t[200]], [np.nan, 1.0])  # NaN + out-of-order: rejected
    a.process(final=True)
    res = a.result()
    assert res.sample_rate_hz == pytest.approx(1000.0)
    assert res.rejected_samples >= 2
    assert res.counters["interpolated_samples"] >= 1
    assert spectrum_error(res, params) < 0.02
    assert abs(res.resonance_frequency_hz - model.resonance(params)[0]) < 0.06


def test_streaming_and_offline_agree():
    params, fs = LINEAR_SEAT, 200.0
    floor, _ = excitations.BandLimitedRandom(fs, 0.5, 20.0, 1.0, seed=2).generate(int(200 * fs))
    seat = model.simulate(params, floor, fs).cushion_acceleration
    t = np.arange(len(floor)) / fs
    offline = analysis.analyze_records(t, floor + G, t, seat + G)
    live = analysis.SeatAnalysis()
    for i in range(len(t)):
        live.push_sample("floor", t[i], floor[i] + G)
        live.push_sample("seat", t[i], seat[i] + G)
        if i % 100 == 0:
            live.process()
    live.process(final=True)
    res = live.result()
    assert res.peak_transmissibility == pytest.approx(offline.peak_transmissibility, rel=1e-9)
    assert res.seat_value == pytest.approx(offline.seat_value, rel=1e-9)


def test_settings_validation_and_restart():
    with pytest.raises(ValueError, match="resolution_hz"):
        analysis.SeatAnalysis({"resolution_hz": 0.0})
    with pytest.raises(ValueError, match="band_low_hz"):
        analysis.SeatAnalysis({"band_low_hz": 30.0, "band_high_hz": 20.0})
    with pytest.raises(ValueError, match="unknown"):
        analysis.SeatAnalysis({"nonsense": 1})
    a = analysis.SeatAnalysis({"resolution_hz": 0.5})
    fs = 200.0
    floor, _ = excitations.BandLimitedRandom(fs, 0.5, 20.0, 1.0, seed=2).generate(int(60 * fs))
    t = np.arange(len(floor)) / fs
    a.push("floor", t, floor + G)
    a.push("seat", t, floor + G)
    a.process()
    assert a.segments_done > 50
    assert a.configure({"resolution_hz": 0.25}) == {"resolution_hz"}
    assert a.segments_done == 0


def test_status_levels():
    a = analysis.SeatAnalysis()
    assert a.status(a.result())[0] == "ERROR"  # no input at all
    fs = 200.0
    t = np.arange(int(30 * fs)) / fs
    a.push("floor", t, np.full(len(t), G))
    a.push("seat", t, np.full(len(t), G))
    a.process(final=True)
    level, message = a.status(a.result())
    assert level == "ERROR" and "zero" in message


@pytest.mark.parametrize(
    "band,edge", [((0.5, 20.0), ""), ((2.5, 20.0), "low"), ((0.5, 1.2), "high")]
)
def test_a_peak_at_the_search_band_edge_is_flagged(band, edge):
    fs = 200.0
    floor, _ = excitations.BandLimitedRandom(fs, 0.5, 20.0, 1.0, seed=5).generate(int(200 * fs))
    seat = model.simulate(LINEAR_SEAT, floor, fs).cushion_acceleration
    a = analysis.SeatAnalysis({"band_low_hz": band[0], "band_high_hz": band[1]})
    t = 1000.0 + np.arange(len(floor)) / fs
    a.push("floor", t, floor + G)
    a.push("seat", t, seat + G)
    a.process(final=True)
    res = a.result()
    assert res.peak_at_band_edge == edge
    level, message = a.status(res)
    assert level == ("WARN" if edge else "OK"), message
    if edge:
        assert f"{edge} edge of the search band" in message
        assert res.resonance_frequency_hz == pytest.approx(
            band[0 if edge == "low" else 1], abs=res.spectrum.frequency_hz[1]
        )
    else:
        assert "edge" not in message


def test_a_sweep_on_its_way_is_searched_only_where_it_has_been():
    # the live case: the simulator's excitation/frequency says how far the sweep has come
    fs = 200.0
    floor, freq = excitations.RmsSweep(fs, 0.5, 20.0, 2.0, duration_s=90.0).generate(int(90 * fs))
    seat = model.simulate(LINEAR_SEAT, floor, fs).cushion_acceleration
    a = analysis.SeatAnalysis({"resolution_hz": 0.05})
    t = 1000.0 + np.arange(len(floor)) / fs
    step = int(0.05 * fs)
    reached = []
    for k in range(0, len(floor), step):
        if np.isfinite(freq[k]):
            a.note_excitation_frequency(freq[k])
        a.push("floor", t[k : k + step], floor[k : k + step] + G)
        a.push("seat", t[k : k + step], seat[k : k + step] + G)
        if k % int(10 * fs) == 0 and k > int(20 * fs):
            a.process()
            res = a.result()
            if res.excitation == "sweep" and np.isfinite(res.resonance_frequency_hz):
                reached.append(
                    (float(freq[k]), res.resonance_frequency_hz, res.peak_transmissibility)
                )
    assert len(reached) >= 5
    f_exact, tr_exact = model.resonance(LINEAR_SEAT)
    for f_now, f_res, peak in reached:
        assert f_res <= f_now + 0.2, (f_now, f_res, peak)  # never beyond the sweep front
        if f_now > 4.0:  # once past the resonance: the seat's peak, not leakage
            assert abs(f_res - f_exact) < 0.1 and peak == pytest.approx(tr_exact, rel=0.02)


def test_a_sweep_search_band_ends_where_the_record_input_does():
    """The excitation-frequency hint may run ahead of the samples (a busy analyzer): the band
    ends at the highest bin the record's own input excites (within SWEEP_FRONT_DB).
    """
    from types import SimpleNamespace

    from seat_analysis import transmissibility

    f = np.arange(0, 25.0, 0.05)
    settings = {"band_low_hz": 0.5, "band_high_hz": 20.0}
    covered = SimpleNamespace(excitation="sweep", frequency_hz=f, gxx=np.ones_like(f))
    assert transmissibility.search_band(covered, settings, (0.5, 20.0)) == (0.5, 20.0)
    ahead = SimpleNamespace(excitation="sweep", frequency_hz=f, gxx=np.where(f <= 12.0, 1.0, 1e-4))
    lo, hi = transmissibility.search_band(ahead, settings, (0.5, 20.0))
    assert lo == 0.5 and hi == pytest.approx(12.0 + 3 * 0.05)
    # not a sweep: the settings' band
    ahead.excitation = "random"
    assert transmissibility.search_band(ahead, settings, (0.5, 20.0)) == (0.5, 20.0)


@pytest.mark.parametrize("n", [0, 7, 39, 40, 41, 59, 60, 61, 1234])
@pytest.mark.parametrize("kind", ["sweep", "sine", "random", "mixed"])
def test_excitation_frequencies_at_once_leave_the_state_of_one_by_one(n, kind):
    """analyze_records notes a record's frequency track at once: the same hint, swept range
    and kept track as the live intake's value by value (also after a first part).
    """
    rng = np.random.default_rng(n)
    f = {
        "sweep": np.linspace(0.5, 20.0, n),
        "sine": np.full(n, 2.0),
        "random": np.full(n, np.nan),
        "mixed": np.where(rng.random(n) < 0.3, np.nan, rng.choice([0.0, -0.0, 3.0, 2.0], n)),
    }[kind]
    for first in (0, 13, 45):
        one, many = analysis.SeatAnalysis(), analysis.SeatAnalysis()
        for x in np.r_[f[:first], f]:
            one.note_excitation_frequency(x)
        many.note_excitation_frequencies(f[:first])
        many.note_excitation_frequencies(f)
        assert many._hint == one._hint
        assert np.array(many._hint_track).tobytes() == np.array(one._hint_track).tobytes()
        assert [type(x) for x in many._swept] == [type(x) for x in one._swept]
        assert np.array(many._swept).tobytes() == np.array(one._swept).tobytes()


def _fields_of(res):
    import dataclasses

    return {f.name: getattr(res, f.name) for f in dataclasses.fields(res)}


def test_transmissibility_fields_name_everything_fill_writes(random_case):
    from seat_analysis import transmissibility
    from seat_analysis.result import AnalysisResult

    res = random_case[4]
    blank, filled = AnalysisResult(), AnalysisResult()
    transmissibility.fill(filled, res.spectrum, analysis.default_settings(), [np.inf, -np.inf])
    written = {k for k, v in _fields_of(filled).items() if repr(v) != repr(_fields_of(blank)[k])}
    assert written and written <= set(transmissibility.FIELDS)


def _same(a, b) -> bool:
    if isinstance(a, float) and isinstance(b, float):
        return a == b or (np.isnan(a) and np.isnan(b))
    return repr(a) == repr(b)


def test_result_fits_once_per_estimate_and_equals_a_fresh_fit(monkeypatch):
    """result() between two completed Welch segments reuses the peak/SDOF fits; every
    result equals the one computed from scratch (spectrum, peak, damping, report, duration).
    """
    from seat_analysis import transmissibility

    fs = 100.0
    floor, _ = excitations.BandLimitedRandom(fs, 0.5, 20.0, 1.0, seed=5).generate(int(70 * fs))
    seat = model.simulate(LINEAR_SEAT, floor, fs).cushion_acceleration
    t = 1000.0 + np.arange(len(floor)) / fs
    calls = []
    real = transmissibility.fields
    monkeypatch.setattr(transmissibility, "fields", lambda *a: calls.append(1) or real(*a))
    a = analysis.SeatAnalysis()
    step = int(3 * fs)
    segments, checked = set(), 0
    for k in range(0, len(t), step):
        a.push("floor", t[k : k + step], floor[k : k + step] + G)
        a.push("seat", t[k : k + step], seat[k : k + step] + G)
        a.process()
        res, again = a.result(), a.result()
        segments.add(a.segments_done)
        n = len(calls)
        fresh = uncached_result(a)
        del calls[n:]
        for name, value in _fields_of(fresh).items():
            assert _same(getattr(res, name), value), name
            assert _same(getattr(again, name), value), name
        checked += a.segments_done > 0
    assert checked >= 10 and len(segments - {0}) >= 5
    assert len(calls) == len(segments - {0})  # one fit per completed-segment count
    a.configure({"coherence_threshold": 0.5})  # a setting fill reads: fitted again
    assert a.result().report == uncached_result(a).report
    assert len(calls) == len(segments - {0}) + 2


def uncached_result(a):
    """The result of the analysis's state, computed from scratch."""
    import copy

    b = copy.deepcopy(a)
    b._transmissibility = None
    return b.result()


def test_a_live_stream_holds_bounded_memory():
    """A live record has no end: after the first segments, what the analysis holds stops
    growing (a running r.m.s. history kept per block grew without bound: ~20 MB an hour at
    1 kHz in the soak, bench/bench_soak.py).
    """
    import gc
    import tracemalloc

    fs, rng = 100.0, np.random.default_rng(5)
    a = analysis.SeatAnalysis({"resolution_hz": 0.5})
    t0 = 1.7e9

    def stream(seconds, start):
        for k in range(start, start + int(seconds)):
            t = t0 + (k + np.arange(int(fs)) / fs)
            floor = rng.standard_normal(len(t))
            for ti, f in zip(t, floor, strict=True):
                a.push_sample("floor", ti, f)
                a.push_sample("seat", ti, 9.8 + 1.2 * f)
            a.process()
            a.result()
        return start + int(seconds)

    k = stream(90, 0)  # numpy's cache of small buffers fills meanwhile
    gc.collect()
    tracemalloc.start()
    before = tracemalloc.get_traced_memory()[0]
    stream(240, k)
    gc.collect()
    grown = tracemalloc.get_traced_memory()[0] - before
    tracemalloc.stop()
    assert a.result().samples > 320 * fs
    assert grown < 144 * 1024, f"{grown / 1024:.0f} KB more after 240 s"
