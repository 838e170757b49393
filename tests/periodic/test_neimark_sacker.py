"""Neimark-Sacker points of the forced van der Pol oscillator x'' - eps (1 - x^2) x' + x = F cos(W t):
located on the HB branch where a complex pair of multipliers crosses the unit circle, checked
against shooting's monodromy at the located Omega and against first-order averaging, by which the
trace of the slow flow vanishes at the amplitude a = sqrt(2) (the error is O(eps^2))."""

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from deafm.periodic.api import frequency_response, periodic_orbit


@dataclass(frozen=True)
class VanDerPol:
    eps: float = 0.1
    F: float = 0.2
    Omega: float = 1.0
    params: None = None
    n: int = 1

    def at(self, **changes):
        return dataclasses.replace(self, **changes)

    def residual(self, u, ut, utt, t=0.0):
        x, v = u[0], ut[0]
        return np.array([utt[0] - self.eps * (1 - x * x) * v + x - self.F * math.cos(self.Omega * t)])

    def tangents(self, u, ut=None, utt=None, t=0.0):
        x, v = u[0], ut[0]
        return (np.array([[2 * self.eps * x * v + 1.0]]), np.array([[-self.eps * (1 - x * x)]]),
                np.array([[1.0]]))

    def tip_value(self, u):
        return float(u[0])

    def gap(self, u):
        return 1e6 - float(u[0])

    def static_state(self):
        return np.zeros(1)


def test_neimark_sacker_points_of_forced_van_der_pol():
    for eps, tol in ((0.1, 3e-4), (0.05, 7.5e-5)):  # 0.03 eps^2
        s = VanDerPol(eps=eps, F=2.0 * eps)
        o = periodic_orbit(s, 0.7, harmonics=9, guess=np.r_[0.0, 0.3, np.zeros(17)])
        br = frequency_response(s, (0.7, 1.3), harmonics=9, start=o)
        ns = [b for b in br.bifurcations if b.kind == "neimark-sacker"]
        assert len(ns) == 2 and len(br.bifurcations) == 2
        assert ns[0].Omega < 1.0 < ns[1].Omega
        for b in ns:
            assert abs(abs(b.multiplier) - 1) < 1e-9 and abs(b.multiplier.imag) > 0.1
            assert abs(b.amplitude - math.sqrt(2.0)) < tol
            sh = periodic_orbit(s, b.Omega, method="shooting", guess=br.orbits[b.index], n_steps=192)
            assert np.max(np.abs(np.abs(sh.multipliers) - 1)) < 1e-6
            assert np.min(np.abs(sh.multipliers - b.multiplier)) < 1e-6
        # the orbits between the two points (entrained) are stable, outside unstable
        inside = (br.Omega > ns[0].Omega + 1e-3) & (br.Omega < ns[1].Omega - 1e-3)
        assert np.all(br.stable[inside]) and not np.any(br.stable[br.Omega < ns[0].Omega - 1e-3])
