"""The contact law for one pair, on scalars (docs/model.md §4).

Hertz normal force, Mindlin tangential spring with history and a Coulomb limit,
Tsuji-form viscous damping calibrated to a coefficient of restitution. The same
law acts between two particles and between a particle and a wall (a wall is a
body of infinite radius and mass).

For a pair with overlap delta, effective radius R* = R_i R_j / (R_i + R_j), mass
m* = m_i m_j / (m_i + m_j), E* and G* of the two materials:

    k_n = 4/3 E* sqrt(R* delta)              F_n = k_n delta - eta_n v_n   (>= 0)
    k_t = 8 G* sqrt(R* delta)                F_t = -k_t xi - eta_t v_t,   |F_t| <= mu F_n
    eta_n = alpha(e) sqrt(m* k_n)            eta_t = alpha(e) sqrt(2/3 m* k_t)

``alpha(e)`` is solved so that a head-on collision rebounds with exactly the
restitution e (the damping term scales as delta^(1/4), so e does not depend on the
impact speed; Tsuji, Tanaka & Ishida, Powder Technol. 71 (1992) 239). LIGGGHTS
writes the same form as eta_n = -2 sqrt(5/6) beta sqrt(S_n m*), with beta from
the linear spring; that gives a restitution a few per cent off e for Hertz, which
the exact calibration here avoids.

Units: SI throughout. The law compiled for the force loop is in
``dem/contact_force.py``; this module holds its parameters and calibration, and
imports no compiler (the LAMMPS backend uses it too).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from functools import lru_cache

from scipy.integrate import solve_ivp
from scipy.optimize import brentq

__all__ = [
    "ContactMaterial",
    "ContactLaw",
    "tsuji_alpha",
    "restitution_of_alpha",
    "rayleigh_time",
    "damping_step_factor",
    "effective_moduli",
    "DEFAULT_COHESION",
    "DEFAULT_ROLLING_FRICTION",
    "DEFAULT_SLIDING_RULE",
    "SLIDING_RULES",
    "WATER_SURFACE_TENSION",
]

DEFAULT_FRICTION = 0.5
"""Coulomb friction coefficient, docs/model.md §4 (LIGGGHTS' usual default)."""
DEFAULT_RESTITUTION = 0.5
"""Coefficient of restitution, docs/model.md §4."""
DEFAULT_COHESION = 0.0
"""Surface energy of the particles' contacts (J/m²): none, the paper's model (its
LIGGGHTS contacts are Hertz-Mindlin without cohesion). WATER_SURFACE_TENSION is the
wetting agent's scale."""
SLIDING_RULES = ("lammps", "liggghts")
"""How a sliding contact's tangential force and history are limited
(contact_force.spring_slider): "lammps", the spring and the damper together held to
the Coulomb limit and the history made consistent with the held force (LAMMPS'
gran/hertz/history and pair granular); "liggghts", the spring alone held and
rescaled, no damping while sliding (LIGGGHTS' tangential_model_history, the paper's
engine). They differ where the damping is large against the limit."""
DEFAULT_SLIDING_RULE = "lammps"
"""The rule of the model so far (docs/model.md §4, "Decisions")."""
DEFAULT_ROLLING_FRICTION = 0.0
"""Rolling friction mu_r (-): none, the paper's model (its LIGGGHTS contacts have no
rolling resistance model; a sphere's rolling then meets no torque but that of
sliding friction). Typical values for rough or angular grains are 0.05-0.3 (Ai et
al., Powder Technol. 206 (2011) 269; Wensrich & Katterfeld, Powder Technol. 217
(2012) 409, where mu_r stands in for particle shape)."""
WATER_SURFACE_TENSION = 0.072
"""J/m² at 25 °C (CRC Handbook of Chemistry and Physics): with it the DMT pull-off
4 pi gamma R* of two equal spheres, 2 pi gamma R, is the largest force of a water
bridge between them at zero contact angle."""

@dataclass(frozen=True)
class ContactMaterial:
    """Elastic properties of a contacting body (Pa, -)."""

    youngs_modulus: float
    poisson_ratio: float

    def __post_init__(self) -> None:
        if not (math.isfinite(self.youngs_modulus) and self.youngs_modulus > 0):
            raise ValueError(f"Young's modulus {self.youngs_modulus!r} Pa must be positive")
        if not -1.0 < self.poisson_ratio < 0.5:
            raise ValueError(f"Poisson ratio {self.poisson_ratio!r} must lie in (-1, 0.5)")

    @property
    def shear_modulus(self) -> float:
        return self.youngs_modulus / (2.0 * (1.0 + self.poisson_ratio))

    @property
    def compliance(self) -> float:
        """(1 - nu²) / E (1/Pa): how far this body's surface gives way in a Hertz
        contact, per unit of the contact's pressure integral."""
        return (1.0 - self.poisson_ratio ** 2) / self.youngs_modulus

    def scaled(self, factor: float) -> "ContactMaterial":
        """The same material with its modulus multiplied by ``factor`` (fast pour)."""
        return ContactMaterial(self.youngs_modulus * factor, self.poisson_ratio)


def effective_moduli(a: ContactMaterial, b: ContactMaterial) -> tuple[float, float]:
    """E* and G* of a contact between materials a and b (Pa)."""
    e_star = 1.0 / ((1 - a.poisson_ratio ** 2) / a.youngs_modulus
                    + (1 - b.poisson_ratio ** 2) / b.youngs_modulus)
    g_star = 1.0 / (2 * (2 - a.poisson_ratio) * (1 + a.poisson_ratio) / a.youngs_modulus
                    + 2 * (2 - b.poisson_ratio) * (1 + b.poisson_ratio) / b.youngs_modulus)
    return e_star, g_star


@dataclass(frozen=True)
class ContactLaw:
    """Everything the force loop needs to know about contacts."""

    particle: ContactMaterial
    wall: ContactMaterial
    restitution: float = DEFAULT_RESTITUTION
    friction: float = DEFAULT_FRICTION
    wall_friction: float = DEFAULT_FRICTION
    cohesion: float = DEFAULT_COHESION
    """Surface energy gamma (J/m²) of contacts between particles (not the walls: a
    mould is released): while two particles overlap, the DMT pull-off 4 pi gamma R*
    pulls them together and adds to the normal force that bounds friction
    (docs/model.md §4)."""
    rolling_friction: float = DEFAULT_ROLLING_FRICTION
    """mu_r (-) of every contact, particles and walls: a rolling spring-dashpot with
    Mindlin's tangential stiffness, its torque capped at mu_r R* F_n (docs/model.md
    §4; contact_force.rolling_resistance)."""
    sliding_rule: str = DEFAULT_SLIDING_RULE
    """One of SLIDING_RULES: how the Coulomb limit holds a sliding contact."""

    def __post_init__(self) -> None:
        if not 0.0 < self.restitution <= 1.0:
            raise ValueError(f"restitution {self.restitution!r} must lie in (0, 1]")
        if self.sliding_rule not in SLIDING_RULES:
            raise ValueError(f"sliding rule {self.sliding_rule!r}: expected one of "
                             f"{', '.join(SLIDING_RULES)}")
        for name in ("friction", "wall_friction", "cohesion", "rolling_friction"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0.0):
                raise ValueError(f"{name} {v!r} must be finite and >= 0")

    @property
    def alpha(self) -> float:
        return tsuji_alpha(self.restitution)

    @property
    def particle_share_against_wall(self) -> float:
        """The particle's share of the approach delta in a contact with a wall (-).

        In a Hertz contact both surfaces carry the same pressure, and each gives way
        in proportion to its compliance (1 - nu²)/E (Johnson, Contact Mechanics,
        1985, §4.2): the particle's own surface moves in by this share of delta, the
        wall's by the rest. 1/2 for a wall of the particle's material; 0.97 for a
        vitrified bond (6.2 GPa) on steel (210 GPa)."""
        c_p, c_w = self.particle.compliance, self.wall.compliance
        return c_p / (c_p + c_w)

    def with_modulus_factor(self, factor: float) -> "ContactLaw":
        """Both materials' moduli scaled by ``factor`` (the fast pour of docs/model.md §4)."""
        return replace(self, particle=self.particle.scaled(factor),
                       wall=self.wall.scaled(factor))


def rayleigh_time(radius: float, density: float, material: ContactMaterial) -> float:
    """T_R = pi R sqrt(rho / G) / (0.1631 nu + 0.8766), docs/model.md §4 (s)."""
    nu = material.poisson_ratio
    return math.pi * radius * math.sqrt(density / material.shear_modulus) / (0.1631 * nu + 0.8766)


def damping_step_factor(restitution: float) -> float:
    """What the time step's fraction of the Rayleigh time is multiplied by for a
    restitution below DEFAULT_RESTITUTION: alpha(DEFAULT_RESTITUTION) / alpha(e)
    (1 at and above the default; 0.205 at e = 0.1).

    The force loop takes the damping from the half-step velocity, an explicit step:
    a mode whose damping rate D (damping over mass) exceeds 2 / dt grows whatever its
    stiffness. In a pressed bed the most damped mode is a particle's tangential
    motion with its spin against its z contacts, D = (1/m + R²/I) sum eta_t =
    3.5 sum eta_t / m (Simulation.highest_damping_rate), z times a single contact's
    and larger again where the neighbours move against it. Measured on pressed beds
    (n_edge 15, grit 20, docs/verification.md): at the default restitution and step,
    dt D_max = 2.0 at 8.8 % compression and the bed is still (its spins' energy
    decays as at half the step); at 1.25x the step the spins heat without end, the
    0.25 T_R cliff of the press. The damping scales with alpha(e) at a given state
    (eta = alpha sqrt(m* k)), so the step verified at the default keeps its margin
    where it shrinks as 1 / alpha. The earlier factor took the damping ratio of one
    contact between two free spheres (zeta = alpha sqrt(7/12)), 0.34 at e = 0.1:
    there the press's dt D_max reached 4.0, its spins heated 10^7-fold and the
    contacts chattered at the Coulomb limit, and the bed pressed to twice the
    compression (an artefact: at half that step it stopped where e = 0.5 does)."""
    if restitution >= DEFAULT_RESTITUTION:
        return 1.0
    return tsuji_alpha(DEFAULT_RESTITUTION) / tsuji_alpha(restitution)


def _rebound(alpha: float) -> tuple[float, float]:
    """Dimensionless head-on collision x'' = -x^1.5 - alpha x^0.25 x' (force >= 0).

    Starts at x = 0 with x' = 1; returns (restitution, contact time). The solver
    (RK45) chooses its own steps: capped at 0.01 it takes 40-94 ms a collision
    instead of 16-26, and every process that sets up a contact law would spend ~2 s
    in tsuji_alpha's 13 collisions. The two agree to 2e-9
    in the restitution and 2e-8 in the contact time (alpha 0-4); DOP853, or
    tolerances 100x tighter, differ from either by no more than 6e-9 and 2e-8 (the
    x^0.25 at the contact's ends limits every solver alike).
    """

    def rhs(_t, y):
        x, u = y
        xp = max(x, 0.0)
        f = xp ** 1.5 + alpha * xp ** 0.25 * u
        return [u, -max(f, 0.0)]

    def separated(_t, y):
        return y[0]

    separated.terminal = True
    separated.direction = -1
    sol = solve_ivp(rhs, (0.0, 50.0), [1e-12, 1.0], events=separated,
                    rtol=1e-10, atol=1e-13)
    if not sol.t_events[0].size:
        return 0.0, math.inf
    return float(-sol.y_events[0][0][1]), float(sol.t_events[0][0])


def restitution_of_alpha(alpha: float) -> float:
    """The restitution a damping coefficient ``alpha`` gives for Hertz contact."""
    return _rebound(alpha)[0]


@lru_cache(maxsize=64)
def tsuji_alpha(restitution: float) -> float:
    """Damping coefficient alpha giving the restitution ``restitution`` exactly."""
    if restitution >= 1.0:
        return 0.0
    if restitution <= 0.0:
        raise ValueError("restitution must be positive")
    return float(brentq(lambda a: restitution_of_alpha(a) - restitution, 0.0, 20.0, xtol=1e-10))
