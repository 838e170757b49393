"""Physical parameters of the DE-AFM cantilever and the nondimensional groups of Eq. 18.

All fields of :class:`Params` are SI; the symbols follow the paper (Sections 2 and 4):

====== ==================================================== ==========
field  meaning                                              unit
====== ==================================================== ==========
L      cantilever length                                    m
b      width                                                m
d      thickness (electrode gap)                            m
mu     shear modulus; bending stiffness is 52 mu I (Eq. 7)  Pa
ell    internal length scale (modified couple stress)       m
eps    permittivity of the elastomer (the paper's eps_0)    F/m
H      Hamaker constant                                     J
R      tip radius                                           m
Z      initial tip-sample separation (Eq. 10)               m
rho    mass density -- not given in the paper (assumption)  kg/m^3
c      nondimensional viscous damping (Eq. 18)              --
phi_dc DC voltage                                           V
phi_ac AC voltage amplitude                                 V
Omega  nondimensional excitation frequency (Eq. 41)         --
y_base base (holder) displacement amplitude: y_b = y_base    m
       cos(Omega t) (not in the paper; docs/reference.md#base-excitation)
force_law  tip-sample law, a name registered in deafm.laws   --
       ("vdw", Eq. 9, the paper's; "dmt"; ... ; docs/reference.md#tip-sample-laws)
a0     intermolecular distance (contact onset) of a contact law   m
E_star reduced tip-sample modulus of a contact law            Pa
gamma  work of adhesion of an adhesive contact law (JKR)     J/m^2
eta_v  tip-sample viscosity of a viscoelastic contact law    Pa s
====== ==================================================== ==========

``stretching`` switches the von Karman stretching term (the 51 mu A / 2 w'^4 energy of
Eq. 7, beta1 of Eq. 18) on or off; the Section 7 linear-cantilever check sets it off.

The nondimensional voltage is V(t) = (eps/mu) ((phi_dc + phi_ac cos(Omega t)) / d)^2, which is
V_DC (1 + V_AC cos(Omega t))^2 of Eq. 40-41 and stays defined at phi_dc = 0.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np

from . import laws as _laws

__all__ = ["Params", "Nondim", "FORCE_LAWS"]

# Allowed ranges: (lower bound, inclusive?) per field; None means any finite real.
_POSITIVE = ("L", "b", "d", "mu", "R", "Z", "rho", "a0")
_NONNEG = ("ell", "eps", "H", "c", "Omega", "y_base", "E_star", "gamma", "eta_v")
#: the registered tip-sample law names when this module was imported (:func:`deafm.laws.law_names`)
FORCE_LAWS = _laws.law_names()
#: a0 of the DMT law by default: 0.165 nm, the usual intermolecular distance of AFM simulators
A0_DEFAULT = 0.165e-9
_REAL = ("phi_dc", "phi_ac")


@dataclass(frozen=True)
class Nondim:
    """The dimensionless groups of Eq. 18 (and Eq. 41 for the voltage split).

    ``V`` is the DC voltage group (Eq. 34), ``V_DC``/``V_AC`` those of Eq. 41 (``V_AC`` is
    ``nan``-free: it is 0 when phi_dc = 0 and phi_ac = 0, and ``inf`` is never produced --
    use :meth:`voltage` for V(t), which needs neither).
    """

    eta1: float
    eta2: float
    beta1: float
    beta2: float
    eta3: float
    V: float
    Z: float
    c: float
    Omega: float
    V_DC: float
    V_AC: float
    #: base amplitude y_base / L; the base moves as y_b(t) = Y cos(Omega t)
    Y: float = 0.0
    #: the law's registered name (:mod:`deafm.laws`)
    force_law: str = "vdw"
    #: a0 / L, the contact onset gap of a contact law (set by Params.nondim)
    a0: float = 0.0
    #: the tip-sample law object with its nondimensional groups (:mod:`deafm.laws`)
    law: _laws.TipLaw = field(default_factory=_laws.VanDerWaals)
    # (eps/mu)/d^2 * phi^2 split into its DC and AC voltages, for V(t)
    _v_scale: float = field(repr=False, default=0.0)
    _phi_dc: float = field(repr=False, default=0.0)
    _phi_ac: float = field(repr=False, default=0.0)

    @property
    def eta(self) -> float:
        """eta1 + eta2, the nondimensional bending stiffness (Eq. 19)."""
        return self.eta1 + self.eta2

    def voltage(self, t):
        """V(t) = (eps/mu) ((phi_dc + phi_ac cos(Omega t))/d)^2 (Eq. 40), nondimensional time t."""
        phi = self._phi_dc + self._phi_ac * np.cos(self.Omega * np.asarray(t, dtype=float))
        return self._v_scale * phi * phi

    def voltage_rate(self, t):
        """dV/dt of :meth:`voltage` (nondimensional time)."""
        t = np.asarray(t, dtype=float)
        phi = self._phi_dc + self._phi_ac * np.cos(self.Omega * t)
        return -2.0 * self._v_scale * phi * self._phi_ac * self.Omega * np.sin(self.Omega * t)

    def base(self, t):
        """y_b(t) / L = Y cos(Omega t), the base (holder) displacement, nondimensional time t."""
        return self.Y * np.cos(self.Omega * np.asarray(t, dtype=float))

    def base_acceleration(self, t):
        """d^2 y_b / dt^2 (nondimensional) = -Omega^2 Y cos(Omega t); the beam, in the coordinate
        relative to the holder, carries the distributed inertial load -y_b'' per unit length."""
        return -self.Omega**2 * self.base(t)

    @property
    def steady_base(self) -> bool:
        """True when the base does not move (Y = 0 or Omega = 0)."""
        return self.Y == 0.0 or self.Omega == 0.0

    @property
    def steady_voltage(self) -> bool:
        """True when V(t) is constant (no AC part, or Omega = 0)."""
        return self._phi_ac == 0.0 or self.Omega == 0.0


@dataclass(frozen=True)
class Params:
    """Parameters of the DE-AFM cantilever in SI units (paper symbols; see module docstring).

    Construct directly, from :mod:`deafm.presets`, or by ``p.replace(field=value)``.
    Every value is validated: a bad one raises ``ValueError`` naming the field, its value and
    the allowed range.
    """

    L: float
    b: float
    d: float
    mu: float
    ell: float
    eps: float
    H: float
    R: float
    Z: float
    rho: float = 1000.0
    c: float = 0.0
    phi_dc: float = 0.0
    phi_ac: float = 0.0
    Omega: float = 0.0
    stretching: bool = True
    y_base: float = 0.0
    force_law: str = "vdw"
    a0: float = A0_DEFAULT
    E_star: float = 0.0
    gamma: float = 0.0
    eta_v: float = 0.0

    def __post_init__(self):
        for f in dataclasses.fields(self):
            name, value = f.name, getattr(self, f.name)
            if name == "stretching":
                if not isinstance(value, (bool, np.bool_)):
                    raise ValueError(f"stretching must be True or False, got {value!r}")
                continue
            if name == "force_law":
                _laws.law_class(value)  # ValueError naming the registered laws
                continue
            if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
                raise ValueError(f"{name} must be a real number, got {value!r}")
            v = float(value)
            if not math.isfinite(v):
                raise ValueError(f"{name} must be finite, got {value!r}")
            if name in _POSITIVE and not v > 0:
                raise ValueError(f"{name} must be > 0, got {value!r}")
            if name in _NONNEG and not v >= 0:
                raise ValueError(f"{name} must be >= 0, got {value!r}")
            object.__setattr__(self, name, v)
        _laws.law_class(self.force_law).check(self)
        self._check_groups()

    def _check_groups(self) -> None:
        """Every derived group (section, Eq. 18, time scale, the tip force at rest) finite and of
        its sign, or a ValueError naming the fields it comes from: per-field bounds alone admit
        L = 1e308 or d = 1e-300, whose groups overflow or underflow to 0 and would poison every
        result downstream. Each group is formed as :attr:`nondim` forms it, on its own, so the
        message names the group that fails."""
        groups = (
            ("A = b d", ("b", "d"), lambda: self.A, True),
            ("I = b d^3 / 12", ("b", "d"), lambda: self.I, True),
            ("bending stiffness 52 mu I + 2 mu A ell^2 (Eq. 16)", ("mu", "b", "d", "ell"), lambda: self.EI, True),
            ("eta2 = 2 A ell^2 / I (Eq. 18)", ("ell", "d"), lambda: 24.0 * self.ell**2 / self.d**2, False),
            ("beta1, beta2 = A L^2 / I (Eq. 18)", ("L", "d"), lambda: 306.0 * 12.0 * self.L**2 / self.d**2, True),
            ("eta3 = H R / (6 mu I) (Eq. 18)", ("H", "R", "mu", "b", "d"), lambda: self.H * self.R / (6.0 * self.mu * self.I), False),
            ("V = (eps / mu) ((|phi_dc| + |phi_ac|) / d)^2 (Eq. 18, 40)", ("eps", "mu", "phi_dc", "phi_ac", "d"),
             lambda: (self.eps / self.mu) / self.d**2 * (abs(self.phi_dc) + abs(self.phi_ac)) ** 2, False),
            ("V_AC = phi_ac / phi_dc (Eq. 41)", ("phi_ac", "phi_dc"), lambda: self.phi_ac / self.phi_dc if self.phi_dc != 0.0 else 0.0, False),
            ("Z / L (Eq. 18)", ("Z", "L"), lambda: self.Z / self.L, True),
            ("tip force at rest eta3 / (Z/L)^2 (Eq. 20)", ("H", "R", "Z", "L", "mu", "b", "d"),
             lambda: self.H * self.R / (6.0 * self.mu * self.I) / (self.Z / self.L) ** 2, False),
            ("time scale sqrt(rho A L^4 / (mu I)) (Eq. 18)", ("rho", "L", "mu", "d"), lambda: self.time_scale, True),
            ("y_base / L", ("y_base", "L"), lambda: self.y_base / self.L, False),
            ("a0 / L", ("a0", "L"), lambda: self.a0 / self.L, True),
        )
        law_fields = _laws.law_class(self.force_law).fields + ("L", "mu", "b", "d")
        groups += tuple((f"{self.force_law!r} law group {k}", law_fields,
                         (lambda k=k: getattr(self._law, k)), False)
                        for k in (f.name for f in dataclasses.fields(_laws.law_class(self.force_law))))
        for label, fields, compute, positive in groups:
            try:
                value = float(compute())
            except (OverflowError, ZeroDivisionError):
                value = math.inf
            if not math.isfinite(value) or (positive and not value > 0):
                values = ", ".join(f"{f} = {getattr(self, f)!r}" for f in fields)
                what = "overflows" if not math.isfinite(value) else "underflows to 0"
                raise ValueError(f"parameters {values}: the group {label} {what}; "
                                 "choose values whose derived groups are finite and nonzero")

    @property
    def _law(self) -> _laws.TipLaw:
        """The tip-sample law object of ``force_law`` (validated by __post_init__)."""
        return _laws.law_class(self.force_law).from_params(self)

    # -- construction -------------------------------------------------------------------------
    def replace(self, **changes) -> "Params":
        """A new validated Params with ``changes`` applied; unknown names raise ValueError."""
        names = {f.name for f in dataclasses.fields(self)}
        unknown = sorted(set(changes) - names)
        if unknown:
            raise ValueError(
                f"unknown parameter(s) {', '.join(map(repr, unknown))}; allowed: {', '.join(sorted(names))}"
            )
        return dataclasses.replace(self, **changes)

    def as_dict(self) -> dict:
        return dataclasses.asdict(self)

    # -- section properties -------------------------------------------------------------------
    @property
    def A(self) -> float:
        """Cross-section area A = b d (m^2)."""
        return self.b * self.d

    @property
    def I(self) -> float:  # noqa: E743 -- the paper's symbol
        """Second moment of area I = b d^3 / 12 (m^4)."""
        return self.b * self.d**3 / 12.0

    @property
    def EI(self) -> float:
        """Effective bending stiffness 52 mu I + 2 mu A ell^2 (Eq. 16), N m^2."""
        return 52.0 * self.mu * self.I + 2.0 * self.mu * self.A * self.ell**2

    # -- Eq. 18 -------------------------------------------------------------------------------
    @property
    def nondim(self) -> Nondim:
        """The nondimensional groups of Eq. 18 (x* = x/L, w* = w/L, t* = t / time_scale)."""
        L, d = self.L, self.d
        a_over_i = 12.0 / d**2  # A / I = b d / (b d^3 / 12), formed without b d^3 (no overflow)
        v_scale = (self.eps / self.mu) / d**2
        V_DC = v_scale * self.phi_dc**2
        V_AC = self.phi_ac / self.phi_dc if self.phi_dc != 0.0 else 0.0
        return Nondim(
            eta1=52.0,
            eta2=2.0 * a_over_i * self.ell**2,
            beta1=(306.0 * a_over_i * L**2) if self.stretching else 0.0,
            beta2=a_over_i * L**2,
            eta3=self.H * self.R / (6.0 * self.mu * self.I),
            V=V_DC,
            Z=self.Z / L,
            c=self.c,
            Omega=self.Omega,
            V_DC=V_DC,
            V_AC=V_AC,
            Y=self.y_base / L,
            force_law=self.force_law,
            a0=self.a0 / L,
            law=self._law,
            _v_scale=v_scale,
            _phi_dc=self.phi_dc,
            _phi_ac=self.phi_ac,
        )

    # -- conversions --------------------------------------------------------------------------
    @property
    def time_scale(self) -> float:
        """Seconds per unit nondimensional time: sqrt(rho A L^4 / (mu I)) (Eq. 18). Uses rho."""
        return math.sqrt(12.0 * self.rho / self.mu) * self.L**2 / self.d  # = sqrt(rho A L^4 / (mu I))

    def to_seconds(self, t):
        """Nondimensional time -> seconds."""
        return np.asarray(t, dtype=float) * self.time_scale

    def to_rad_per_s(self, omega):
        """Nondimensional circular frequency -> rad/s."""
        return np.asarray(omega, dtype=float) / self.time_scale

    def to_hz(self, omega):
        """Nondimensional circular frequency -> Hz."""
        return self.to_rad_per_s(omega) / (2.0 * math.pi)

    def force_to_newtons(self, F):
        """Nondimensional force (the tip force of Eq. 20 is eta3 / gap^2) -> newtons: F mu I / L^2."""
        return np.asarray(F, dtype=float) * (self.mu * self.I / self.L**2)

    def stiffness_to_si(self, k):
        """Nondimensional stiffness (force per nondimensional length) -> N/m: k mu I / L^3."""
        return np.asarray(k, dtype=float) * (self.mu * self.I / self.L**3)

    def to_metres(self, w):
        """Nondimensional deflection (w/L) -> metres."""
        return np.asarray(w, dtype=float) * self.L

    def damping_from_si(self, c_d: float) -> float:
        """Nondimensional c of Eq. 18 from the dimensional c_d (N s/m^2): c_d L^2 / sqrt(mu I rho A)."""
        return c_d * self.L**2 / math.sqrt(self.mu * self.I * self.rho * self.A)
