"""Wind for a flight: RotorPy's wind models from a one-word spec (docs/design.md, "Flight").

A spec names one of RotorPy's ``rotorpy.wind`` models and its numbers (m/s, Hz, s):

==========================================  ==========================================
``none``                                    still air (:class:`~rotorpy.wind.default_winds.NoWind`)
``constant:VX,VY,VZ``                       a steady wind, m/s (``ConstantWind``)
``sinusoid:AX,AY,AZ[:FX,FY,FZ[:PX,PY,PZ]]`` ``A sin(2π f (t + p))`` on each axis: amplitudes
                                            m/s, frequencies Hz (default 1), phases s
                                            (default 0) (``SinusoidWind``)
``dryden:MX,MY,MZ[:SX,SY,SZ]``              the Dryden gust model: mean wind m/s plus
                                            turbulence of intensity σ m/s (default 1) at
                                            2 m altitude (``DrydenGust``)
==========================================  ==========================================

The wind acts through RotorPy's aerodynamics: rotor drag (the H force) and,
for vehicles that have it, parasitic drag, on the airspeed ``v - wind``.
RotorPy's Dryden model draws its gusts from NumPy's global generator;
:func:`make_wind` runs it on a private generator of its own seed instead, so a
gusty flight is the same for the same seed and leaves the caller's global
random state alone. Its σ is the filter's parameter, not the spread of the
gusts it gives: RotorPy drives the filter with uniform noise in [-1, 1] at every
step, unscaled by the step, so at the 100 Hz loop σ = 1 m/s gives gusts with a
standard deviation of about 0.014, 0.007 and 0.014 m/s on x, y and z (measured
over 10 s); the gusts scale linearly with σ.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from quadnav.errors import QuadnavError

__all__ = [
    "MAX_SIGMA_M_S",
    "MAX_WIND_M_S",
    "InvalidWindError",
    "WindSpec",
    "make_wind",
    "parse_wind",
]

MAX_WIND_M_S = 30.0
"""Largest wind component or amplitude accepted, m/s (a storm: the Crazyflie cannot hold
its place beyond a few m/s)."""

MAX_SIGMA_M_S = 1000.0
"""Largest Dryden σ accepted, m/s (σ = 1000 gives gusts of about 14 m/s at 100 Hz)."""

MAX_FREQUENCY_HZ = 50.0
"""Largest sinusoid frequency accepted, Hz (the Nyquist rate of the default 100 Hz loop)."""

_FORMS = ("none, constant:VX,VY,VZ, sinusoid:AX,AY,AZ[:FX,FY,FZ[:PX,PY,PZ]] "
          "or dryden:MX,MY,MZ[:SX,SY,SZ]")

_DEFAULTS: dict[str, tuple[tuple[float, float, float], ...]] = {
    "none": (),
    "constant": ((0.0, 0.0, 0.0),),
    "sinusoid": ((0.0, 0.0, 0.0), (1.0, 1.0, 1.0), (0.0, 0.0, 0.0)),
    "dryden": ((0.0, 0.0, 0.0), (1.0, 1.0, 1.0)),
}
_REQUIRED = {"none": 0, "constant": 1, "sinusoid": 1, "dryden": 1}
_NAMES = {"constant": ("VX,VY,VZ",), "sinusoid": ("AX,AY,AZ", "FX,FY,FZ", "PX,PY,PZ"),
          "dryden": ("MX,MY,MZ", "SX,SY,SZ")}


class InvalidWindError(QuadnavError, ValueError):
    """A wind spec that does not parse or holds values out of range."""


Triple = tuple[float, float, float]


@dataclass(frozen=True)
class WindSpec:
    """A parsed wind spec (see the module docstring); ``str(spec)`` gives it back.

    Attributes
    ----------
    kind
        ``"none"``, ``"constant"``, ``"sinusoid"`` or ``"dryden"``.
    values
        Its triples, defaults filled in: constant ``(velocity,)``; sinusoid
        ``(amplitudes, frequencies_hz, phases_s)``; dryden ``(mean, sigma)``.
    """

    kind: str
    values: tuple[Triple, ...] = ()

    def __str__(self) -> str:
        if self.kind == "none":
            return "none"
        return self.kind + ":" + ":".join(",".join(f"{v:g}" for v in t) for t in self.values)

    @property
    def random(self) -> bool:
        """Whether the wind is random (drawn from the seed)."""
        return self.kind == "dryden" and any(s > 0 for s in self.values[1])

    @property
    def mean_m_s(self) -> np.ndarray:
        """The wind's mean velocity, m/s (zero for a sinusoid)."""
        if self.kind in ("constant", "dryden"):
            return np.array(self.values[0], dtype=float)
        return np.zeros(3)


def _triple(spec: str, kind: str, index: int, text: str) -> Triple:
    parts = text.split(",")
    name = _NAMES[kind][index]
    try:
        numbers = tuple(float(p) for p in parts)
    except ValueError:
        numbers = ()
    if len(numbers) != 3 or not all(math.isfinite(v) for v in numbers):
        raise InvalidWindError(
            f"wind {spec!r}: expected three finite numbers {name}, got {text!r}")
    return numbers[0], numbers[1], numbers[2]


def parse_wind(spec: str) -> WindSpec:
    """Parse a wind spec such as ``"constant:3,0,0"`` (see the module docstring).

    >>> str(parse_wind("sinusoid:1,0,0"))
    'sinusoid:1,0,0:1,1,1:0,0,0'
    >>> parse_wind("gale:9")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    quadnav.flight.wind.InvalidWindError: unknown wind 'gale:9'; expected none, ...
    """
    if not isinstance(spec, str):
        raise InvalidWindError(f"wind must be a spec string such as 'constant:3,0,0', got {spec!r}")
    kind, _, rest = spec.strip().partition(":")
    kind = kind.lower()
    if kind not in _DEFAULTS:
        raise InvalidWindError(f"unknown wind {spec!r}; expected {_FORMS}")
    given = rest.split(":") if rest else []
    defaults = _DEFAULTS[kind]
    if not _REQUIRED[kind] <= len(given) <= len(defaults):
        forms = ":".join(_NAMES.get(kind, ()))
        raise InvalidWindError(
            f"wind {spec!r}: expected {kind}" + (f":{forms}" if forms else "")
            + (f" (the first {_REQUIRED[kind]} required)" if len(defaults) > 1 else ""))
    values = tuple(_triple(spec, kind, i, text) for i, text in enumerate(given))
    values += defaults[len(values):]
    bounds: tuple[tuple[str, float, float], ...] = {
        "constant": (("wind speed", -MAX_WIND_M_S, MAX_WIND_M_S),),
        "sinusoid": (("amplitude", 0.0, MAX_WIND_M_S), ("frequency", 0.0, MAX_FREQUENCY_HZ),
                     ("phase", -math.inf, math.inf)),
        "dryden": (("mean wind", -MAX_WIND_M_S, MAX_WIND_M_S),
                   ("turbulence intensity", 0.0, MAX_SIGMA_M_S)),
    }.get(kind, ())
    for triple, (what, low, high) in zip(values, bounds, strict=True):
        for v in triple:
            if not low <= v <= high:
                raise InvalidWindError(
                    f"wind {spec!r}: {what} {v:g} out of range; expected {low:g} to {high:g}")
    return WindSpec(kind, values)


class _PrivateRandom:
    """A RotorPy wind whose draws from ``np.random`` come from its own seeded state."""

    def __init__(self, wind: Any, seed: int) -> None:
        self._wind = wind
        self._state = np.random.RandomState(seed).get_state()

    def update(self, t: float, position: np.ndarray) -> np.ndarray:
        # RotorPy's gust filter calls np.random.uniform itself: lend it this wind's own
        # state for the call and give the caller's back.
        outer = np.random.get_state()  # noqa: NPY002
        np.random.set_state(self._state)  # noqa: NPY002
        try:
            wind: np.ndarray = np.asarray(self._wind.update(t, position), dtype=float)
        finally:
            self._state = np.random.get_state()  # noqa: NPY002
            np.random.set_state(outer)  # noqa: NPY002
        return wind


def make_wind(spec: str | WindSpec, *, dt_s: float, seed: int = 0) -> Any:
    """A fresh RotorPy wind object for ``spec``, stepped every ``dt_s`` s, seeded by ``seed``.

    Build one per flight: the Dryden model keeps filter state between steps.

    >>> make_wind("constant:3,0,0", dt_s=0.01).update(0.0, np.zeros(3)).tolist()
    [3.0, 0.0, 0.0]
    """
    wind = parse_wind(spec) if isinstance(spec, str) else spec
    if wind.kind == "none":
        from rotorpy.wind.default_winds import NoWind

        return NoWind()
    if wind.kind == "constant":
        from rotorpy.wind.default_winds import ConstantWind

        return ConstantWind(*wind.values[0])
    if wind.kind == "sinusoid":
        from rotorpy.wind.default_winds import SinusoidWind

        amplitudes, frequencies, phases = (np.array(t, dtype=float) for t in wind.values)
        return SinusoidWind(amplitudes=amplitudes, frequencies=frequencies, phase=phases)
    from rotorpy.wind.dryden_winds import DrydenGust

    mean, sigma = (np.array(t, dtype=float) for t in wind.values)
    return _PrivateRandom(DrydenGust(dt=dt_s, avg_wind=mean, sig_wind=sigma), seed)
