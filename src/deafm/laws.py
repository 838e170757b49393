"""Tip-sample force laws as objects, shared by the ROM and the FE (Eq. 9-11, 18, 20, 22).

A law is chosen once from :class:`~deafm.params.Params` (``Params.force_law`` is the user's
switch; :attr:`Nondim.law <deafm.params.Nondim>` holds the object) and carries everything a
solver asks of it, so that no solver tests the law's name:

* :meth:`TipLaw.force` -- F(g) and its gap derivatives (k = 0..3), positive towards the sample
  (attractive), nondimensional F L^2 / (mu I) (the paper's tip force is eta3 / g^2, Eq. 20);
* :meth:`TipLaw.potential` -- U(g) with dU/dg = F (so F = -dU/dw1);
* :meth:`TipLaw.scalar` -- the same four values at one float gap, in plain arithmetic, for the
  step loops (no checks: callers check the gap once);
* :attr:`TipLaw.singular` -- F is unbounded as g -> 0+: the law is undefined at g <= 0, which
  raises ``ValueError`` instead of returning inf or NaN;
* :attr:`TipLaw.contact_event` -- the singularity is attractive, so a trajectory can reach it:
  time integrators and static paths stop at a contact distance and report it as an event;
* :attr:`TipLaw.kinks` -- gaps where dF/dg jumps (the contact onset of a contact law), where
  static paths and periodic quadrature split;
* :meth:`TipLaw.in_contact` and :attr:`TipLaw.onset` -- the contact region g < onset;
* :attr:`TipLaw.active` -- whether any force acts at all (eta3 = 0 under "vdw" means none);
* :meth:`TipLaw.check` -- the law's own validation of the SI parameters it reads;
* :attr:`TipLaw.dissipative` and :meth:`TipLaw.rate_scalar` / :meth:`TipLaw.rate_force` -- a part
  Fv(g, dg/dt) of the force that depends on the gap rate (zero for a conservative law), with its
  derivatives in g and in dg/dt: solvers add it to F and its rate derivative to the damping.

The gap is g = Z - y_b(t) - w(1) (Eq. 10 with a moving holder), nondimensional (g = D / L).
Laws are registered by name in :data:`LAWS`; :func:`law_for` builds one from ``Params``. Their
formulas and sources are in docs/reference.md#tip-sample-laws.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

__all__ = ["TipLaw", "LAWS", "register", "law_for", "law_names", "VanDerWaals", "DMT"]

#: the registry: name -> law class (:func:`register`)
LAWS: dict[str, type["TipLaw"]] = {}


def register(cls):
    """Class decorator adding a :class:`TipLaw` subclass to :data:`LAWS` under ``cls.name``."""
    if cls.name in LAWS:
        raise ValueError(f"a tip-sample law named {cls.name!r} is already registered")
    LAWS[cls.name] = cls
    return cls


def law_names() -> tuple[str, ...]:
    """The registered law names, in registration order (the values ``force_law`` accepts)."""
    return tuple(LAWS)


def law_class(name) -> type["TipLaw"]:
    """The law class registered as ``name``; ValueError naming the allowed names otherwise."""
    try:
        return LAWS[name]
    except (KeyError, TypeError):
        raise ValueError(f"force_law must be one of {law_names()}, got {name!r}") from None


def law_for(params) -> "TipLaw":
    """The law object of ``params.force_law`` with its nondimensional groups (validated)."""
    cls = law_class(params.force_law)
    cls.check(params)
    return cls.from_params(params)


def _eta3(p) -> float:
    """eta3 = H R / (6 mu I) (Eq. 18), I = b d^3 / 12."""
    return p.H * p.R / (6.0 * p.mu * (p.b * p.d**3 / 12.0))


def _kappa(p) -> float:
    """(4/3) E* sqrt(R) L^(7/2) / (mu I): the Hertz stiffness group, F = kappa delta^(3/2)."""
    return (4.0 / 3.0) * p.E_star * math.sqrt(p.R) * p.L**3.5 / (p.mu * (p.b * p.d**3 / 12.0))


def _vdw(eta3, g, k):
    """d^k/dg^k eta3 g^-2 = eta3 (-1)^k (k+1)! g^-(k+2)."""
    return (1.0, -2.0, 6.0, -24.0)[k] * eta3 / g ** (k + 2)


def _vdw_scalar(eta3, g):
    """eta3 / g^2 and its first three g-derivatives at the float g."""
    e = eta3 / (g * g)
    ig = 1.0 / g
    return e, -2.0 * e * ig, 6.0 * e * ig * ig, -24.0 * e * ig * ig * ig


def _hertz(kap, s, k):
    """d^k/dg^k of the Hertz repulsion -kap s^(3/2), s = a0 - g > 0 (an array)."""
    return (-kap * s**1.5, 1.5 * kap * np.sqrt(s), -0.75 * kap / np.sqrt(s), -0.375 * kap / s**1.5)[k]


def _hertz_scalar(kap, s):
    """-kap s^(3/2) and its first three g-derivatives at the float s = a0 - g > 0."""
    rs = math.sqrt(s)
    return -kap * s * rs, 1.5 * kap * rs, -0.75 * kap / rs, -0.375 * kap / (s * rs)


def _require_positive(p, name: str, law: str, why: str) -> None:
    value = getattr(p, name)
    if not value > 0:
        raise ValueError(f"{name} must be > 0 with force_law={law!r} ({why}), got {value!r}")


def _require_onset_below_Z(p, law: str) -> None:
    if not p.a0 < p.Z:
        raise ValueError(f"a0 must be < Z = {p.Z!r} m with force_law={law!r} (the tip starts out "
                         f"of contact), got {p.a0!r}")


@dataclass(frozen=True)
class TipLaw:
    """Base of the tip-sample laws (module docstring). Subclasses set the class attributes and
    write :meth:`from_params`, :meth:`scalar` (one gap, plain floats), :meth:`_force` and
    :meth:`_potential` (vectorised); the checked array methods follow from them."""

    name: ClassVar[str] = ""
    #: F -> +-inf as g -> 0+: undefined at g <= 0
    singular: ClassVar[bool] = False
    #: an attractive singularity: runs stop at a contact distance (an event)
    contact_event: ClassVar[bool] = False
    #: SI Params fields the law reads (beyond the geometry), for docs and sweeps
    fields: ClassVar[tuple[str, ...]] = ()
    #: a part of the force depends on the gap rate (:meth:`rate_scalar`)
    dissipative: ClassVar[bool] = False
    #: Params must have Z > a0 (:meth:`check`): static paths in Z stop at the onset
    Z_above_onset: ClassVar[bool] = False

    @classmethod
    def check(cls, params) -> None:
        """Raise ValueError if ``params`` do not admit this law (default: nothing to check)."""

    @classmethod
    def from_params(cls, params) -> "TipLaw":  # pragma: no cover - abstract
        raise NotImplementedError

    # -- what a solver asks -------------------------------------------------------------------
    @property
    def kinks(self) -> tuple[float, ...]:
        """Gaps where dF/dg jumps (empty for a smooth law)."""
        return ()

    def kink_function(self, g: float) -> tuple[float, float]:
        """(prod_i (g - k_i), its g-derivative) over :attr:`kinks`: a root function that changes
        sign at every kink, for path followers that must land on them (only if kinks exist)."""
        value, slope = 1.0, 0.0
        for k in self.kinks:
            value, slope = value * (g - k), slope * (g - k) + value
        return value, slope

    @property
    def critical_gaps(self) -> tuple[float, ...]:
        """Gaps where F may take an interior extremum: the kinks and the roots of F' = 0."""
        return self.kinks

    @property
    def onset(self) -> float | None:
        """The contact onset gap (contact is g < onset), or None for a law without contact."""
        return None

    @property
    def active(self) -> bool:
        """False when the law exerts no force at any gap (e.g. van der Waals with H = 0)."""
        return True

    def scalar(self, g: float, inside: bool | None = None) -> tuple[float, float, float, float]:  # pragma: no cover
        """F and its first three gap derivatives at the float gap g, unchecked (fast path).
        ``inside`` True/False evaluates the contact/outside piece of a law with an onset whatever
        g is (an integrator segment stays on one side of the kink); None picks it by g."""
        raise NotImplementedError

    def _force(self, g: np.ndarray, k: int) -> np.ndarray:  # pragma: no cover
        """d^k F / dg^k on a checked float array."""
        raise NotImplementedError

    def rate_scalar(self, g: float, gdot: float) -> tuple[float, float, float]:
        """(Fv, dFv/dg, dFv/dgdot): the gap-rate dependent part of the force at one state
        (towards the sample, added to F); zeros for a conservative law."""
        return 0.0, 0.0, 0.0

    def rate_force(self, g, gdot):
        """(Fv, dFv/dg, dFv/dgdot) as arrays of the broadcast shape of g and gdot."""
        z = np.zeros(np.broadcast(np.asarray(g, dtype=float), np.asarray(gdot, dtype=float)).shape)
        return z, z, z

    def _potential(self, g: np.ndarray) -> np.ndarray:  # pragma: no cover
        raise NotImplementedError

    # -- checked array forms ------------------------------------------------------------------
    def check_gap(self, g, what: str = ""):
        """g as a float array; ValueError where it is not finite, or (singular laws) not > 0."""
        g = np.asarray(g, dtype=float)
        if self.singular:
            if np.any(~(g > 0)):
                raise ValueError(f"tip-sample gap must be > 0 ({what}gap {np.min(g)!r}); the "
                                 f"{self.name!r} law is singular at contact")
        elif not np.all(np.isfinite(g)):
            raise ValueError(f"tip-sample gap must be finite, got {g!r}")
        return g

    def force(self, g, k: int = 0):
        """k-th gap derivative of F(g) (k = 0..3), positive towards the sample; float for a
        scalar g, else an array of g's shape."""
        if isinstance(k, bool) or k not in (0, 1, 2, 3):
            raise ValueError(f"k must be 0, 1, 2 or 3, got {k!r}")
        out = self._force(self.check_gap(g), k)
        return float(out) if np.ndim(out) == 0 else out

    def potential(self, g):
        """U(g) with dU/dg = F(g); float for a scalar g."""
        out = self._potential(self.check_gap(g))
        return float(out) if np.ndim(out) == 0 else out

    def in_contact(self, g):
        """Boolean array: True where g < :attr:`onset` (always False without contact)."""
        g = np.asarray(g, dtype=float)
        return g < self.onset if self.onset is not None else np.zeros(g.shape, dtype=bool)


@register
@dataclass(frozen=True)
class VanDerWaals(TipLaw):
    """The paper's law (Eq. 9, 20): F(g) = eta3 / g^2, eta3 = H R / (6 mu I) (Eq. 18).

    Singular at g = 0: d^k F / dg^k = eta3 (-1)^k (k+1)! g^-(k+2), U = -eta3 / g (Eq. 11)."""

    name: ClassVar[str] = "vdw"
    singular: ClassVar[bool] = True
    contact_event: ClassVar[bool] = True
    fields: ClassVar[tuple[str, ...]] = ("H", "R")
    eta3: float = 0.0

    @classmethod
    def from_params(cls, params) -> "VanDerWaals":
        return cls(eta3=_eta3(params))

    @property
    def active(self) -> bool:
        return self.eta3 != 0.0

    def scalar(self, g, inside=None):
        return _vdw_scalar(self.eta3, g)

    def _force(self, g, k):
        return _vdw(self.eta3, g, k)

    def _potential(self, g):
        return -self.eta3 / g


class _ContactAtA0:
    """A contact law's onset and kink at the gap a0 (its field)."""

    @property
    def kinks(self):
        return (self.a0,)

    @property
    def onset(self):
        return self.a0


@register
@dataclass(frozen=True)
class DMT(_ContactAtA0, TipLaw):
    """Derjaguin-Muller-Toporov: van der Waals for g >= a0, and inside, with s = a0 - g > 0,

        F(g) = eta3 / a0^2 - kappa s^(3/2),   kappa = (4/3) E* sqrt(R) L^(7/2) / (mu I),

    the dimensional -H R / (6 a0^2) + (4/3) E* sqrt(R) (a0 - D)^(3/2) as a repulsion. F is
    continuous at a0, dF/dg is not (-2 eta3 / a0^3 outside, 0 inside): a kink at g = a0.
    Inside F' = (3/2) kappa s^(1/2), F'' = -(3/4) kappa s^(-1/2), F''' = -(3/8) kappa s^(-3/2),
    U = -eta3/a0 + eta3 (g - a0)/a0^2 + (2/5) kappa s^(5/2). Defined at every real g."""

    name: ClassVar[str] = "dmt"
    fields: ClassVar[tuple[str, ...]] = ("H", "R", "a0", "E_star")
    Z_above_onset: ClassVar[bool] = True
    eta3: float = 0.0
    a0: float = 0.0
    kappa: float = 0.0

    @classmethod
    def check(cls, params) -> None:
        _require_positive(params, "E_star", cls.name, "the DMT repulsion needs a reduced modulus, Pa")
        _require_onset_below_Z(params, cls.name)

    @classmethod
    def from_params(cls, params) -> "DMT":
        return cls(eta3=_eta3(params), a0=params.a0 / params.L, kappa=_kappa(params))

    def scalar(self, g, inside=None):
        if not (g < self.a0 if inside is None else inside):
            return _vdw_scalar(self.eta3, g)
        F, F1, F2, F3 = _hertz_scalar(self.kappa, self.a0 - g)
        return self.eta3 / self.a0**2 + F, F1, F2, F3

    def _force(self, g, k):
        a0 = self.a0
        inside = g < a0
        out = np.where(inside, 0.0, _vdw(self.eta3, np.maximum(g, a0), k))
        if np.any(inside):
            s = np.where(inside, a0 - g, 1.0)  # no 0 ** negative power outside
            val = _hertz(self.kappa, s, k) + (self.eta3 / a0**2 if k == 0 else 0.0)
            out = np.where(inside, val, out)
        return out

    def _potential(self, g):
        a0 = self.a0
        s = np.maximum(a0 - g, 0.0)
        inside = -self.eta3 / a0 + self.eta3 * (g - a0) / a0**2 + 0.4 * self.kappa * s**2.5
        return np.where(g >= a0, -self.eta3 / np.maximum(g, a0), inside)


@register
@dataclass(frozen=True)
class Hertz(_ContactAtA0, TipLaw):
    """Hertz contact of a sphere on a flat, no adhesion and no long-range force: with the
    indentation s = a0 - g > 0 (contact below the onset gap a0),

        F(g) = -kappa s^(3/2),   kappa = (4/3) E* sqrt(R) L^(7/2) / (mu I),

    the dimensional (4/3) E* sqrt(R) delta^(3/2) as a repulsion (Hertz 1882; Johnson, Contact
    Mechanics, 1985, Sec. 4.2), and F = 0 outside. F and F' are continuous at a0, F'' ~ s^(-1/2) is
    unbounded inside it: a0 counts as a kink (static paths and integrator segments split there).
    U = (2/5) kappa s^(5/2) inside, 0 outside. Defined at every real g."""

    name: ClassVar[str] = "hertz"
    fields: ClassVar[tuple[str, ...]] = ("R", "a0", "E_star")
    a0: float = 0.0
    kappa: float = 0.0

    @classmethod
    def check(cls, params) -> None:
        _require_positive(params, "E_star", cls.name, "the Hertz repulsion needs a reduced modulus, Pa")

    @classmethod
    def from_params(cls, params) -> "Hertz":
        return cls(a0=params.a0 / params.L, kappa=_kappa(params))

    def scalar(self, g, inside=None):
        if not (g < self.a0 if inside is None else inside):
            return 0.0, 0.0, 0.0, 0.0
        return _hertz_scalar(self.kappa, self.a0 - g)

    def _force(self, g, k):
        inside = g < self.a0
        s = np.where(inside, self.a0 - g, 1.0)  # no 0 ** negative power outside
        return np.where(inside, _hertz(self.kappa, s, k), 0.0)

    def _potential(self, g):
        return 0.4 * self.kappa * np.maximum(self.a0 - g, 0.0) ** 2.5


@register
@dataclass(frozen=True)
class LennardJones(TipLaw):
    """Lennard-Jones sphere-plane force: the Hamaker attraction with a smooth D^-8 repulsion,

        F(g) = eta3 / g^2 - eta3 a0^6 / g^8 = (eta3 / g^2) (1 - (a0 / g)^6),

    the dimensional H R / (6 D^2) - H R sigma^6 / (180 D^8) of the 6-12 pair potential summed over
    a sphere and a half-space (Israelachvili, Intermolecular and Surface Forces, 3rd ed., 2011,
    Ch. 13), written with its zero a0 = sigma / 30^(1/6), the equilibrium separation. Smooth for
    g > 0, no kink and no contact event: the repulsion keeps a trajectory off g = 0, below which
    the law is undefined (singular). The attraction peaks at g = 4^(1/6) a0.
    U = -eta3 / g + eta3 a0^6 / (7 g^7)."""

    name: ClassVar[str] = "lj"
    singular: ClassVar[bool] = True
    fields: ClassVar[tuple[str, ...]] = ("H", "R", "a0")
    eta3: float = 0.0
    a0: float = 0.0

    @classmethod
    def check(cls, params) -> None:
        _require_positive(params, "H", cls.name, "the Lennard-Jones force scales with the Hamaker constant")

    @classmethod
    def from_params(cls, params) -> "LennardJones":
        return cls(eta3=_eta3(params), a0=params.a0 / params.L)

    @property
    def onset(self):
        return self.a0

    @property
    def critical_gaps(self):
        return (4.0 ** (1.0 / 6.0) * self.a0,)

    def scalar(self, g, inside=None):
        e, ig = self.eta3 / (g * g), 1.0 / g
        r = e * (self.a0 * ig) ** 6
        return (e - r, (-2.0 * e + 8.0 * r) * ig, (6.0 * e - 72.0 * r) * ig * ig,
                (-24.0 * e + 720.0 * r) * ig * ig * ig)

    def _force(self, g, k):
        # d^k/dg^k of eta3 (g^-2 - a0^6 g^-8) = eta3 g^-(k+2) (c0 + c1 (a0/g)^6)
        c0, c1 = ((1.0, -1.0), (-2.0, 8.0), (6.0, -72.0), (-24.0, 720.0))[k]
        return self.eta3 / g ** (k + 2) * (c0 + c1 * (self.a0 / g) ** 6)

    def _potential(self, g):
        return -self.eta3 / g + self.eta3 * self.a0**6 / (7.0 * g**7)


@register
@dataclass(frozen=True)
class DMTKelvinVoigt(DMT):
    """DMT with a Kelvin-Voigt viscous term inside contact: the conservative DMT force plus, with
    the indentation s = a0 - g > 0,

        Fv(g, dg/dt) = nu sqrt(s) dg/dt,   nu = eta_v sqrt(R) L^(7/2) / (mu I T),

    T the time scale of Eq. 18: the dimensional -eta_v sqrt(R delta) d(delta)/dt, a force opposing
    the indentation rate (R. Garcia et al., Phys. Rev. Lett. 97, 016103, 2006; the viscoelastic
    model of dynamic-AFM simulators). Fv = 0 outside contact. dFv/dg = -nu dg/dt / (2 sqrt(s)),
    dFv/d(dg/dt) = nu sqrt(s) >= 0 (a positive damping). The potential is DMT's (Fv does work
    only as dissipation: E_ts > 0 per tapping cycle)."""

    name: ClassVar[str] = "dmt_kv"
    fields: ClassVar[tuple[str, ...]] = ("H", "R", "a0", "E_star", "eta_v", "rho")
    dissipative: ClassVar[bool] = True
    nu: float = 0.0

    @classmethod
    def check(cls, params) -> None:
        super().check(params)
        _require_positive(params, "eta_v", cls.name, "the Kelvin-Voigt term needs a viscosity, Pa s")

    @classmethod
    def from_params(cls, params) -> "DMTKelvinVoigt":
        base = DMT.from_params(params)
        T = math.sqrt(12.0 * params.rho / params.mu) * params.L**2 / params.d  # Eq. 18
        nu = params.eta_v * math.sqrt(params.R) * params.L**3.5 / (params.mu * (params.b * params.d**3 / 12.0) * T)
        return cls(eta3=base.eta3, a0=base.a0, kappa=base.kappa, nu=nu)

    def rate_scalar(self, g, gdot):
        if not g < self.a0:
            return 0.0, 0.0, 0.0
        rs = math.sqrt(self.a0 - g)
        return self.nu * rs * gdot, -0.5 * self.nu * gdot / rs, self.nu * rs

    def rate_force(self, g, gdot):
        g, gdot = np.broadcast_arrays(np.asarray(g, dtype=float), np.asarray(gdot, dtype=float))
        inside = g < self.a0
        rs = np.sqrt(np.where(inside, self.a0 - g, 1.0))
        z = np.zeros(g.shape)
        return (np.where(inside, self.nu * rs * gdot, z), np.where(inside, -0.5 * self.nu * gdot / rs, z),
                np.where(inside, self.nu * rs, z))
