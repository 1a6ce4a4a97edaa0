"""SPAD LIDAR model for direct asteroid ranging and two-way inter-satellite ranging (study 03 §5.1–5.2).

Per-pixel primary-electron (PE) rates (Eqs. 4, 7, 12), Poisson trigger
statistics per time bin with one trigger per pixel and range gate (Eqs.
8–11), a Poisson draw of the number of triggered pixels per bin, a rolling
average over +-t_pulse/2, a 4-term Gaussian fit whose highest-amplitude term
is the detection, and a threshold from dark runs (E_pulse = 0): mean + k
standard deviations of the largest fitted amplitude.

Choices where the study is silent or inconsistent (all in the config):

* F_col is the collecting area over a hemisphere of radius R, A_col/(2 pi
  R^2) (Eq. 6 prints 2 pi R, which is not dimensionless; taken literally
  with R in metres it would give R times more signal, about 1e5 at 100 km,
  which is the order of the gap between this model's direct-ranging reach
  and the study's 150 km at 1.5 mJ).
* Efficiencies, array and optics the study does not state: eta_q 0.25
  (InGaAs SPAD at 1064 nm), eta_t = eta_r = 0.9, fill factor 0.7 with
  microlenses, 32 x 32 pixels per array, 8 cm collector (the study's
  aperture), emitter (beam-waist) radius 1 cm, receiver field of view
  +-1 mrad, range gate 20 ns centred on the expected return.
* Two identical arrays share the return (the 1/2 of Eq. 7); the histogram
  adds the triggers of both (2 n_px pixels).
* Noise PE: sunlight reflected by the fully lit target inside the receiver
  field of view, and direct sunlight on the aperture attenuated by the
  receiver's point-source transmittance ``stray_light_pst``. Taken at face
  value, normally incident sunlight on the aperture (0.647 W m^-2 nm^-1 x
  5 nm x 5e-3 m^2 ~ 1e17 photons/s) triggers every pixel in the first bin
  of any gate, so no ranging at all would be possible; a baffled receiver
  rejects off-axis sunlight by its PST, and the worst case here is the Sun
  just outside the field of view.
* Surface slope: uniform in [0, slope_max_deg] per pulse; a flat facet of
  slope alpha across the illuminated width w = min(beam diameter, D_ast)
  spreads the return uniformly over 2 w tan(alpha) / c.
* Dark-run threshold: the numerical-modelling section's 1000 dark runs and
  3 sigma are the defaults (§5.1.2 states 500 and 5 sigma; both are one
  config change away).
* ISR: satellite B answers A's pulse after t_response + N(0, jitter) with
  its own pulse; the range is c (t_centroid - t_response) / 2 and its error
  statistics over many pulses at a static range give the single-measurement
  noise sigma_ISR (the constant leading-edge bias of the centroid is
  calibrated out, as a static calibration would).

Units: SI inside (m, s, J, W); ranges in km and noise in mm at the API.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import curve_fit
from threadpoolctl import threadpool_limits

H_PLANCK = 6.62607015e-34
C_MS = 299792458.0


@dataclass(frozen=True)
class Lidar:
    wavelength_nm: float = 1064.0
    pulse_ps: float = 100.0
    bin_ps: float = 10.0
    eta_q: float = 0.25
    eta_t: float = 0.9
    eta_r: float = 0.9
    fill: float = 0.7
    n_px: int = 1024
    aperture_diam_m: float = 0.08
    emitter_radius_m: float = 0.01
    m2: float = 1.3
    dcr_hz: float = 5.0e4
    solar_irr_w_m2_nm: float = 0.647
    filter_halfwidth_nm: float = 2.5
    fov_half_mrad: float = 1.0
    stray_light_pst: float = 1.0e-9
    albedo: float = 0.154
    gate_ns: float = 20.0
    slope_max_deg: float = 60.0
    isr_divergence_rad: float = 0.05
    response_ns: float = 10.0
    jitter_ps: float = 5.0
    f_col_form: str = "hemisphere"   # Eq. 6: "hemisphere" A_col/(2 pi R^2) or "as_printed" A_col/(2 pi R), R in m

    @property
    def photon_j(self) -> float:
        return H_PLANCK * C_MS / (self.wavelength_nm * 1e-9)

    @property
    def a_col_m2(self) -> float:
        return np.pi * (0.5 * self.aperture_diam_m) ** 2

    @property
    def divergence_rad(self) -> float:
        return self.m2 * self.wavelength_nm * 1e-9 / (np.pi * self.emitter_radius_m)

    def solar_background_pe_hz(self, range_m: float, target_area_m2: float) -> float:
        """Noise PE rate per pixel (both sources) before the 1/2 split."""
        e_band = self.solar_irr_w_m2_nm * 2 * self.filter_halfwidth_nm  # W/m^2 at 1 au
        fov_area = np.pi * (range_m * self.fov_half_mrad * 1e-3) ** 2
        reflected_w = e_band * self.albedo * min(target_area_m2, fov_area) * self.a_col_m2 / (2 * np.pi * range_m**2)
        direct_w = e_band * self.a_col_m2 * self.stray_light_pst
        return (reflected_w + direct_w) * self.eta_q * self.eta_r * self.fill / (self.photon_j * self.n_px)


def _bin_edges(lid: Lidar, t_center_s: float):
    n = int(round(lid.gate_ns * 1e3 / lid.bin_ps))
    return t_center_s - 0.5 * lid.gate_ns * 1e-9 + lid.bin_ps * 1e-12 * np.arange(n + 1)


def _pulse_in_bins(edges, t_arrive_s: float, width_s: float, spread_s: float, n_sub: int = 10):
    """Fraction of a unit-energy return in each bin: square pulse convolved with uniform spread."""
    fine = np.linspace(edges[0], edges[-1], (edges.size - 1) * n_sub + 1)
    mid = 0.5 * (fine[1:] + fine[:-1])
    x = mid - t_arrive_s
    if spread_s <= 0:
        p = ((x >= 0) & (x < width_s)).astype(float) / width_s
    else:  # trapezoid of total width width+spread, area 1
        a, b = min(width_s, spread_s), max(width_s, spread_s)
        p = np.clip(np.minimum(np.minimum(x, a), np.minimum(a + b - x, a)), 0, None) / (a * b)
        p[(x < 0) | (x > a + b)] = 0.0
    e = p * (fine[1] - fine[0])
    return e.reshape(-1, n_sub).sum(axis=1)


def trigger_means(lid: Lidar, signal_pe_per_bin: np.ndarray, noise_pe_hz: float) -> np.ndarray:
    """Mean number of triggered pixels (both arrays) per bin, Eqs. 7-11."""
    tb = lid.bin_ps * 1e-12
    K = 0.5 * (signal_pe_per_bin + noise_pe_hz * tb) + lid.dcr_hz * tb     # T_PE * t_bin per pixel
    untrig = np.exp(-np.concatenate([[0.0], np.cumsum(K)[:-1]]))
    return 2 * lid.n_px * (1.0 - np.exp(-K)) * untrig


def _gauss4(t, *p):
    y = np.zeros_like(t)
    for k in range(4):
        a, mu, s = p[3 * k: 3 * k + 3]
        y = y + a * np.exp(-0.5 * ((t - mu) / s) ** 2)
    return y


def detect(lid: Lidar, counts: np.ndarray, centers_s: np.ndarray):
    """Smooth, fit 4 Gaussians, return (amplitude, centroid_s) of the strongest term."""
    w = int(round(lid.pulse_ps / lid.bin_ps))
    kern = np.ones(w + 1) / (w + 1)
    sm = np.convolve(counts, kern, mode="same")
    tb = lid.bin_ps * 1e-12
    lo, hi = centers_s[0], centers_s[-1]
    # starting guesses: the four highest smoothed values at least one pulse width apart
    order = np.argsort(sm)[::-1]
    picks: list[int] = []
    for i in order:
        if all(abs(i - j) > w for j in picks):
            picks.append(int(i))
        if len(picks) == 4:
            break
    p0, lb, ub = [], [], []
    s0 = max(lid.pulse_ps * 1e-12 / 2.355, tb)
    for i in picks:
        p0 += [max(sm[i], 1e-3), centers_s[i], s0]
        lb += [0.0, lo, 0.5 * tb]
        ub += [np.inf, hi, 10 * lid.pulse_ps * 1e-12]
    while len(p0) < 12:
        p0 += [1e-3, 0.5 * (lo + hi), s0]
        lb += [0.0, lo, 0.5 * tb]
        ub += [np.inf, hi, 10 * lid.pulse_ps * 1e-12]
    # fit in units of ns for conditioning
    scale = 1e9
    p0s = np.array(p0)
    p0s[1::3] *= scale
    p0s[2::3] *= scale
    lbs, ubs = np.array(lb), np.array(ub)
    lbs[1::3] *= scale
    lbs[2::3] *= scale
    ubs[1::3] *= scale
    ubs[2::3] *= scale
    p0s = np.clip(p0s, lbs + 1e-12, np.where(np.isfinite(ubs), ubs - 1e-12, np.inf))
    try:
        # one BLAS thread: the fit's SVDs are 12 columns wide, and threaded BLAS on them is 20-40x slower
        # (more so next to the other processes of a parallel rule)
        with threadpool_limits(limits=1, user_api="blas"):
            par, _ = curve_fit(_gauss4, centers_s * scale, sm, p0=p0s, bounds=(lbs, ubs), maxfev=4000)
    except (RuntimeError, ValueError):
        par = p0s
    k = int(np.argmax(par[0::3]))
    return float(par[3 * k]), float(par[3 * k + 1] / scale)


def simulate_ranging(lid: Lidar, energy_j: float, range_km: float, diameter_m: float, rng: np.random.Generator):
    """One asteroid-ranging gate. Returns (fitted amplitude, measured range km)."""
    R = range_km * 1e3
    t2 = 2 * R / C_MS
    edges = _bin_edges(lid, t2 + 0.5 * lid.pulse_ps * 1e-12)
    spot_r = lid.emitter_radius_m + lid.divergence_rad * R
    a_ast = np.pi * (0.5 * diameter_m) ** 2
    f_ref = min(1.0, a_ast / (np.pi * spot_r**2))
    f_col = lid.a_col_m2 / (2 * np.pi * R**2) if lid.f_col_form == "hemisphere" else \
        min(1.0, lid.a_col_m2 / (2 * np.pi * R))
    width = min(2 * spot_r, diameter_m)
    slope = np.deg2rad(rng.uniform(0.0, lid.slope_max_deg))
    spread = 2 * width * np.tan(slope) / C_MS
    gain = lid.eta_q * lid.eta_t * lid.eta_r * lid.albedo * lid.fill * f_ref * f_col / (lid.photon_j * lid.n_px)
    sig = gain * energy_j * _pulse_in_bins(edges, t2 - 0.5 * spread, lid.pulse_ps * 1e-12, spread)
    noise = lid.solar_background_pe_hz(R, a_ast)
    mean = trigger_means(lid, sig, noise)
    counts = rng.poisson(mean).astype(float)
    centers = 0.5 * (edges[1:] + edges[:-1])
    amp, tc = detect(lid, counts, centers)
    return amp, C_MS * (tc - 0.5 * lid.pulse_ps * 1e-12) / 2 / 1e3


def simulate_isr(lid: Lidar, energy_j: float, range_km: float, rng: np.random.Generator):
    """One two-way ISR measurement. Returns (fitted amplitude, range error in m before bias removal)."""
    R = range_km * 1e3
    t_resp = lid.response_ns * 1e-9
    jitter = rng.normal(0.0, lid.jitter_ps * 1e-12)
    t_arr = 2 * R / C_MS + t_resp + jitter
    edges = _bin_edges(lid, 2 * R / C_MS + t_resp + 0.5 * lid.pulse_ps * 1e-12)
    spot_r = lid.isr_divergence_rad * R
    f_col = min(1.0, lid.a_col_m2 / (np.pi * spot_r**2))
    gain = lid.eta_q * lid.eta_r * lid.fill * f_col / (lid.photon_j * lid.n_px)
    sig = gain * energy_j * _pulse_in_bins(edges, t_arr, lid.pulse_ps * 1e-12, 0.0)
    noise = lid.solar_background_pe_hz(R, 0.0)
    counts = rng.poisson(trigger_means(lid, sig, noise)).astype(float)
    centers = 0.5 * (edges[1:] + edges[:-1])
    amp, tc = detect(lid, counts, centers)
    r_meas = C_MS * (tc - t_resp - 0.5 * lid.pulse_ps * 1e-12) / 2
    return amp, r_meas - R


def dark_threshold(lid: Lidar, n_runs: int, k_sigma: float, rng: np.random.Generator, range_km: float = 20.0,
                   diameter_m: float = 100.0):
    """Threshold = mean + k sigma of the largest fitted amplitude over dark gates (E_pulse = 0)."""
    amps = np.array([simulate_ranging(lid, 0.0, range_km, diameter_m, rng)[0] for _ in range(n_runs)])
    return float(amps.mean() + k_sigma * amps.std(ddof=1)), amps
