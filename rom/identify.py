"""Natural frequency, damping ratio, modal mass and stiffness of a reed from a lift trace.

The rig of Bhakta et al. (2012, sec. 4.2) measures the reed with a displacement probe; "the
frequency of valve oscillation is a direct measure of the natural frequency of the valve.
This information can be used to extract the mass and stiffness of the valve". Here:

* :func:`identify_response` fits, by nonlinear least squares (Levenberg-Marquardt),
  ``x(t) = B(t) + e^{-sigma tau} (a cos(w_d tau) + b sin(w_d tau))``, ``tau = t - t_0``,
  with ``B`` a polynomial baseline (constant for a free decay or a step, quadratic for the
  oscillation inside a pressure pulse), over a window starting at the first extremum of the
  oscillation. ``w_n = sqrt(w_d^2 + sigma^2)``, ``zeta = sigma / w_n``. Standard
  uncertainties come from the covariance ``s^2 (J^T J)^-1`` (white-noise assumption),
  propagated to ``f_n`` and ``zeta``. Starting values: the zero-padded FFT peak and the
  slope of the log Hilbert envelope (reported too, as the log-decrement cross-check).
* :func:`modal_from_static_stiffness`: ``k = K_static``, ``m = k / w_n^2``;
  :func:`modal_from_added_mass`: two tests, without and with a known mass ``dm`` at the
  port: ``m = dm w_1^2 / (w_0^2 - w_1^2)``, ``k = m w_0^2``.

A linear single-degree-of-freedom reed is assumed inside the window (no seat contact; the
gas stiffness of a pressure-driven trace is part of what is measured, see docs/rig.md).
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np

from rom.errors import ModelError

logger = logging.getLogger(__name__)

MIN_SAMPLES = 32
MIN_CYCLES = 1.5
KINDS = ("auto", "decay", "step", "pulse")


class IdentificationError(ModelError):
    """A trace that cannot be fitted (names what is missing: samples, cycles, contact)."""


@dataclass(frozen=True)
class Identification:
    """Fitted natural frequency and damping ratio with standard uncertainties."""

    natural_frequency_hz: float
    natural_frequency_uncertainty_hz: float
    damping_ratio: float
    damping_ratio_uncertainty: float
    damped_frequency_hz: float
    kind: str
    window_s: tuple[float, float]
    samples: int
    cycles: float
    rms_residual_m: float
    envelope_damping_ratio: float | None  # log-decrement (Hilbert envelope) cross-check
    baseline_degree: int

    def to_dict(self) -> dict:
        return dict(self.__dict__)


@dataclass(frozen=True)
class ModalParameters:
    """Port-referred modal mass and stiffness with standard uncertainties."""

    modal_mass_kg: float
    modal_mass_uncertainty_kg: float
    modal_stiffness_n_per_m: float
    modal_stiffness_uncertainty_n_per_m: float
    method: str

    def to_dict(self) -> dict:
        return dict(self.__dict__)


def check_trace(time_s, lift_m, *, name: str = "trace"):
    """Finite, strictly increasing times and finite lifts, as float arrays."""
    t = np.asarray(time_s, float)
    x = np.asarray(lift_m, float)
    if t.ndim != 1 or t.shape != x.shape:
        raise IdentificationError(f"{name}: expected time and lift of equal length")
    bad = np.flatnonzero(~np.isfinite(t) | ~np.isfinite(x))
    if bad.size:
        raise IdentificationError(f"{name}: non-finite value at sample {bad[0]}")
    step = np.flatnonzero(np.diff(t) <= 0)
    if step.size:
        raise IdentificationError(f"{name}: time not increasing at sample {step[0] + 1}")
    if t.size < MIN_SAMPLES:
        raise IdentificationError(f"{name}: {t.size} samples, too short to fit (need at "
                                  f"least {MIN_SAMPLES})")
    return t, x


def _uniform(t, x):
    n = t.size
    tu = np.linspace(t[0], t[-1], n)
    return tu, np.interp(tu, t, x)


def _fft_frequency(t, x) -> float:
    tu, xu = _uniform(t, x)
    xu = xu - np.polyval(np.polyfit(tu - tu[0], xu, 1), tu - tu[0])
    n = 8 * 2 ** int(np.ceil(np.log2(xu.size)))
    spec = np.abs(np.fft.rfft(xu * np.hanning(xu.size), n))
    j = int(np.argmax(spec[1:])) + 1
    if 1 <= j < spec.size - 1 and min(spec[j - 1], spec[j + 1]) > 0:
        la, lb, lc = np.log(spec[j - 1 : j + 2])
        den = la - 2 * lb + lc
        j = j + (0.5 * (la - lc) / den if den != 0 else 0.0)
    return float(j / (n * (tu[1] - tu[0])))


def _envelope_decay_rate(t, x) -> float | None:
    """sigma from the slope of the log Hilbert envelope (middle part, above 10 % of max)."""
    from scipy.signal import hilbert

    tu, xu = _uniform(t, x)
    env = np.abs(hilbert(xu))
    m = tu.size
    core = slice(m // 10, m - m // 10)
    ok = env[core] > 0.1 * env[core].max()
    if ok.sum() < 8:
        return None
    slope = np.polyfit(tu[core][ok], np.log(env[core][ok]), 1)[0]
    return float(-slope)


def _select_window(t, x, kind):
    """Indices [i0, i1) of the fitted window and the baseline degree."""
    peak = np.max(np.abs(x))
    if kind == "auto":
        contact = x <= 0.01 * peak
        i_first = int(np.argmax(np.abs(x - x[0]) > 0.05 * peak))
        kind = "pulse" if np.count_nonzero(np.diff(contact[i_first:].astype(int)) == 1) >= 1 \
            else "decay"
    if kind == "pulse":
        open_ = x > 0.05 * peak
        runs, i = [], 0
        while i < x.size:
            if open_[i]:
                j = i
                while j < x.size and open_[j]:
                    j += 1
                runs.append((i, j))
                i = j
            else:
                i += 1
        if not runs:
            raise IdentificationError("pulse response: the reed never opens")
        i0, i1 = max(runs, key=lambda r: t[r[1] - 1] - t[r[0]])
        degree = 2
    else:
        i0, i1 = 0, x.size
        degree = 0
    seg = x[i0:i1]
    tail = seg[-max(seg.size // 5, 1):]
    ref = np.median(tail) if degree == 0 else np.polyval(
        np.polyfit(t[i0:i1] - t[i0], seg, degree), t[i0:i1] - t[i0])
    dev = np.abs(seg - ref)
    # start at the first extremum of the deviation (the first overshoot of a step)
    from rom.events import prominences

    peaks, prom = prominences(dev)
    big = peaks[prom >= 0.2 * prom.max()] if peaks.size else peaks
    start = i0 + (int(big[0]) if big.size else int(np.argmax(dev)))
    return start, i1, degree, kind


def identify_response(time_s, lift_m, *, kind: str = "auto",
                      window_s: tuple[float, float] | None = None,
                      baseline_degree: int | None = None) -> Identification:
    """Natural frequency and damping ratio of a measured or simulated lift trace.

    ``kind``: "decay" (free decay about a rest lift), "step" (response to a pressure step),
    "pulse" (the oscillation inside a pressure pulse: the longest interval off the seat,
    quadratic baseline), or "auto" (pulse if the reed returns to the seat, else decay).
    ``window_s`` overrides the automatic window.
    """
    if kind not in KINDS:
        raise IdentificationError(f"kind: expected one of {KINDS}, got {kind!r}")
    t, x = check_trace(time_s, lift_m)
    if window_s is not None:
        sel = (t >= window_s[0]) & (t <= window_s[1])
        i0, i1 = (int(np.argmax(sel)), int(sel.size - np.argmax(sel[::-1]))) if sel.any() \
            else (0, 0)
        degree = 2 if kind == "pulse" else 0
        used = "window" if kind == "auto" else kind
    else:
        i0, i1, degree, used = _select_window(t, x, kind)
    if baseline_degree is not None:
        degree = int(baseline_degree)
    tw, xw = t[i0:i1], x[i0:i1]
    if tw.size < MIN_SAMPLES:
        raise IdentificationError(f"{used} window: {tw.size} samples, too short to fit (need "
                                  f"at least {MIN_SAMPLES})")
    tau = tw - tw[0]
    base0 = np.polyfit(tau, xw, degree) if degree > 0 else np.array([np.median(xw)])
    osc = xw - np.polyval(base0, tau)
    fd0 = _fft_frequency(tw, osc)
    cycles = fd0 * (tau[-1])
    if not np.isfinite(fd0) or fd0 <= 0 or cycles < MIN_CYCLES:
        raise IdentificationError(
            f"{used} window: {cycles:.2f} oscillations in {tw.size} samples, too short to fit "
            f"(need at least {MIN_CYCLES})")
    sigma_env = _envelope_decay_rate(tw, osc)
    sigma0 = max(sigma_env or 0.0, 1e-3 * 2 * np.pi * fd0)
    params, cov, rms = _fit(tau, xw, degree, sigma0, 2 * np.pi * fd0, base0)
    sigma, wd = params[0], params[1]
    wn = float(np.hypot(wd, sigma))
    zeta = sigma / wn
    g_w = np.array([sigma / wn, wd / wn])
    g_z = np.array([wd**2 / wn**3, -sigma * wd / wn**3])
    c2 = cov[:2, :2]
    env_zeta = None
    if sigma_env is not None:
        env_zeta = float(sigma_env / np.hypot(2 * np.pi * fd0, sigma_env))
    return Identification(
        natural_frequency_hz=wn / (2 * np.pi),
        natural_frequency_uncertainty_hz=float(np.sqrt(max(g_w @ c2 @ g_w, 0.0)) / (2 * np.pi)),
        damping_ratio=float(zeta),
        damping_ratio_uncertainty=float(np.sqrt(max(g_z @ c2 @ g_z, 0.0))),
        damped_frequency_hz=float(wd / (2 * np.pi)), kind=used,
        window_s=(float(tw[0]), float(tw[-1])), samples=int(tw.size),
        cycles=float(wd / (2 * np.pi) * tau[-1]), rms_residual_m=rms,
        envelope_damping_ratio=env_zeta, baseline_degree=degree)


def _model(p, tau, degree):
    sigma, wd, a, b = p[:4]
    e = np.exp(-sigma * tau)
    c, s = np.cos(wd * tau), np.sin(wd * tau)
    base = np.polyval(p[4:][::-1], tau) if degree >= 0 else 0.0
    return base + e * (a * c + b * s), e, c, s


def _jacobian(p, tau, degree):
    sigma, wd, a, b = p[:4]
    _, e, c, s = _model(p, tau, degree)
    osc = e * (a * c + b * s)
    cols = [-tau * osc, e * tau * (-a * s + b * c), e * c, e * s]
    cols += [tau**k for k in range(degree + 1)]
    return np.column_stack(cols)


def _fit(tau, x, degree, sigma0, wd0, base0):
    """Levenberg-Marquardt fit; linear amplitudes started by linear least squares."""
    from scipy.optimize import least_squares

    e = np.exp(-sigma0 * tau)
    basis = np.column_stack([e * np.cos(wd0 * tau), e * np.sin(wd0 * tau)]
                            + [tau**k for k in range(degree + 1)])
    lin = np.linalg.lstsq(basis, x, rcond=None)[0]
    p0 = np.concatenate([[sigma0, wd0], lin])
    scale = max(tau[-1], 1e-300)

    def res(p):
        return _model(p, tau, degree)[0] - x

    sol = least_squares(res, p0, jac=lambda p: _jacobian(p, tau, degree), method="lm",
                        x_scale=np.concatenate([[1 / scale, 1 / scale],
                                                np.abs(lin) + np.ptp(x) + 1e-300]))
    if not sol.success:
        raise IdentificationError(f"fit did not converge ({sol.message})")
    n, k = tau.size, sol.x.size
    rss = float(np.sum(sol.fun**2))
    jac = sol.jac
    try:
        cov = np.linalg.inv(jac.T @ jac) * rss / max(n - k, 1)
    except np.linalg.LinAlgError:
        raise IdentificationError("fit: singular Jacobian (the trace does not oscillate)") \
            from None
    return sol.x, cov, float(np.sqrt(rss / n))


def modal_from_static_stiffness(ident: Identification, static_stiffness_n_per_m: float, *,
                                stiffness_uncertainty_n_per_m: float = 0.0) -> ModalParameters:
    """``k = K``, ``m = K / w_n^2`` (K: a static port stiffness measured or computed)."""
    if not static_stiffness_n_per_m > 0:
        raise IdentificationError("static_stiffness_n_per_m: expected a stiffness > 0")
    w = 2 * np.pi * ident.natural_frequency_hz
    sw = 2 * np.pi * ident.natural_frequency_uncertainty_hz
    k = float(static_stiffness_n_per_m)
    m = k / w**2
    rel = np.hypot(stiffness_uncertainty_n_per_m / k, 2 * sw / w)
    return ModalParameters(m, float(m * rel), k, float(stiffness_uncertainty_n_per_m),
                           "static_stiffness")


def modal_from_added_mass(base: Identification, loaded: Identification,
                          added_mass_kg: float) -> ModalParameters:
    """Mass and stiffness from the frequency drop under a known added mass at the port."""
    if not added_mass_kg > 0:
        raise IdentificationError("added_mass_kg: expected a mass > 0")
    w0 = 2 * np.pi * base.natural_frequency_hz
    w1 = 2 * np.pi * loaded.natural_frequency_hz
    if not w1 < w0:
        raise IdentificationError(
            f"added-mass test: the loaded frequency {loaded.natural_frequency_hz:.6g} Hz is not "
            f"below the unloaded {base.natural_frequency_hz:.6g} Hz")
    s0 = 2 * np.pi * base.natural_frequency_uncertainty_hz
    s1 = 2 * np.pi * loaded.natural_frequency_uncertainty_hz
    dm = float(added_mass_kg)
    d = w0**2 - w1**2
    m = dm * w1**2 / d
    k = m * w0**2
    dm_dw0 = -2 * dm * w1**2 * w0 / d**2
    dm_dw1 = 2 * dm * w1 * w0**2 / d**2
    dk_dw0 = dm_dw0 * w0**2 + 2 * m * w0
    dk_dw1 = dm_dw1 * w0**2
    return ModalParameters(float(m), float(np.hypot(dm_dw0 * s0, dm_dw1 * s1)), float(k),
                           float(np.hypot(dk_dw0 * s0, dk_dw1 * s1)), "added_mass")
