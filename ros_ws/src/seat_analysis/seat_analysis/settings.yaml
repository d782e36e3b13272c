# seat_analysis.settings: the analysis pipeline's settings.
# One mapping a setting, in table order (seat_common.settings.load_specs).
# weighting: choices given in code (the weightings of seat_analysis.weighting.WEIGHTINGS).

rate_hz:
  type: double
  default: 0.0
  unit: Hz
  description: analysis sample rate; 0 = detect from the header stamps
  minimum: 0.0
  maximum: 10000.0

resolution_hz:
  type: double
  default: 0.05
  unit: Hz
  description: frequency resolution of the spectra (Welch segment = 1/resolution seconds)
  minimum: 0.005
  maximum: 2.0

window:
  type: string
  default: hann
  unit: '-'
  description: Welch segment window
  choices: [hann, hamming, blackman, boxcar]

overlap:
  type: double
  default: 0.5
  unit: '1'
  description: Welch segment overlap fraction
  minimum: 0.0
  maximum: 0.95

averaging:
  type: string
  default: linear
  unit: '-'
  description: linear (cumulative) or exponential (forgetting) averaging of segments
  choices: [linear, exponential]

forgetting_time_s:
  type: double
  default: 60.0
  unit: s
  description: time constant of exponential averaging
  minimum: 1.0
  maximum: 36000.0

method:
  type: string
  default: auto
  unit: '-'
  description: 'spectral method: auto (whole-record for sweeps, Welch otherwise), welch, whole_record'
  choices: [auto, welch, whole_record]

band_low_hz:
  type: double
  default: 0.5
  unit: Hz
  description: lower edge of the resonance search band
  minimum: 0.05
  maximum: 100.0

band_high_hz:
  type: double
  default: 20.0
  unit: Hz
  description: upper edge of the resonance search band
  minimum: 0.1
  maximum: 500.0

spectrum_max_hz:
  type: double
  default: 30.0
  unit: Hz
  description: highest frequency reported in the spectrum outputs
  minimum: 0.5
  maximum: 1000.0

coherence_threshold:
  type: double
  default: 0.8
  unit: '1'
  description: bins below this coherence are flagged; WARN when the peak is below it
  minimum: 0.0
  maximum: 1.0

peak_tr_limit:
  type: double
  default: 0.0
  unit: '1'
  description: WARN when peak transmissibility exceeds it (0 = no limit)
  minimum: 0.0
  maximum: 100.0

weighting:
  type: string
  default: Wk
  unit: '-'
  description: ISO 2631-1 frequency weighting of a_w, VDV, MTVV and SEAT

exposure_axes:
  type: string
  default: z
  unit: '-'
  description: 'seat axes of the daily exposure: z (the analysed stream, Wk) or xyz (also the seat
    message''s x and y, Wd, k = 1.4)'
  choices: [z, xyz]

dc_cutoff_hz:
  type: double
  default: 0.1
  unit: Hz
  description: high-pass removing gravity/DC from both streams
  minimum: 0.005
  maximum: 0.45

max_interp_gap_s:
  type: double
  default: 0.0
  unit: s
  description: longest stamp gap interpolated through (0 = 5 sample periods); longer gaps end the
    segment
  minimum: 0.0
  maximum: 10.0

latency_s:
  type: double
  default: 5.0
  unit: s
  description: largest lead of one stream over the other before the lagging one is treated as a gap
  minimum: 0.1
  maximum: 600.0

report_frequencies_hz:
  type: string
  default: 1,2,3,4,5,6,7,8,9,10
  unit: Hz
  description: comma-separated frequencies of the transmissibility report table
