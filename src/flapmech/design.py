"""The design description: one resonant wing, its springs, its drive and its air.

A :class:`Design` is frozen and validated on construction. It reads from and writes to TOML;
numbers are SI, strings with units (``"150 mm"``, ``"30 deg"``, ``"0.6 g"``) are converted at load.
Every field's unit, allowed range and meaning is declared once, in the field's metadata
(:func:`flapmech.spec.spec`); validation, loading, the TOML writer and the field tables all read
it from there, through the same :mod:`flapmech.spec` code that mission files use.

Sign conventions (see docs/model-reference.md): theta is the flapping angle about the vertical
stroke axis, psi the passive rotation of the wing about its spar (psi = 0: chord vertical, wing
at 90 deg angle of attack; |psi| = lock angle: alpha = 90 deg - psi*), phi = Phi_o sin(omega t)
the driving lever.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, field, fields
from functools import lru_cache
from importlib import resources
from collections.abc import Mapping
from pathlib import Path
from types import MappingProxyType
from typing import Any

from flapmech.document import Document
from flapmech.errors import InputError
from flapmech.files import read_toml
from flapmech.spec import Section, spec
from flapmech.spec import field_table as _field_table

PLANFORMS = ("rectangular", "tapered", "elliptical")
MASS_MODELS = ("spar_membrane", "total", "inertia")
LOCK_LAWS = ("paper", "hinge")
AERO_MODELS = ("paper", "dickinson1999", "whitney2010")
AERO_TERMS = ("translation", "rotational_circulation", "rotational_damping", "added_mass")
#: Drive kinds (``drive.kind``; unset: the lever). dynamics/force_actuator.py maps the force
#: actuator onto the lever's equations exactly.
LEVER = "lever"
FORCE_ACTUATOR = "force_actuator"
DRIVE_KINDS = (LEVER, FORCE_ACTUATOR)
#: The ``[drive]`` fields a force actuator needs.
ACTUATOR_FIELDS = ("actuator_stiffness_N_per_m", "actuator_mass_kg", "transmission_ratio_rad_per_m",
                   "actuator_amplitude_m")


@dataclass(frozen=True)
class Environment(Section):
    """Air and gravity."""

    air_density_kg_m3: float = spec("kg/m**3", 0, 100, lo_open=True, default=1.225,
                                     doc="air density rho (ISA sea level)")
    gravity_m_s2: float = spec("m/s**2", 0, 100, default=9.81, doc="gravitational acceleration g")


@dataclass(frozen=True)
class Wing(Section):
    """Planform and mass model of one wing (see :mod:`flapmech.wing`).

    ``span_m`` is the membrane's length R along the spar; it starts ``root_offset_m`` from the
    flapping axis. ``chord_m`` is the mean chord; the chord distribution is rectangular, linearly
    tapered (``taper_ratio`` = tip/root chord) or elliptical (a quarter ellipse, root chord
    4/pi times the mean). The leading edge is the straight spar.

    Mass models: ``spar_membrane`` (a spar of linear density plus a membrane of areal density),
    ``total`` (``wing_mass_kg`` spread uniformly over the membrane area, as the paper's z_w = c/2
    assumes) or ``inertia`` (mass, centre of mass and the inertias given directly).
    """

    planform: str = spec("", choices=PLANFORMS, default="rectangular", doc="chord distribution")
    span_m: float = spec("m", 0, 2, lo_open=True, default=0.16, doc="membrane span R", toml_unit="mm")
    chord_m: float = spec("m", 0, 1, lo_open=True, default=0.064, doc="mean chord c", toml_unit="mm")
    taper_ratio: float = spec("1", 0, 1, default=1.0, doc="tip chord / root chord (tapered planform)")
    root_offset_m: float = spec("m", 0, 1, default=0.0, doc="flap axis to wing root", toml_unit="mm")
    mass_model: str = spec("", choices=MASS_MODELS, default="spar_membrane", doc="how mass and inertia are found")
    spar_linear_density_kg_m: float = spec("kg/m", 0, 1, default=1.0e-3, doc="leading-edge spar mass per length",
                                            toml_unit="g/m")
    membrane_areal_density_kg_m2: float = spec("kg/m**2", 0, 10, default=15e-3, doc="membrane mass per area",
                                                toml_unit="g/m**2")
    wing_mass_kg: float | None = spec("kg", 0, 1, lo_open=True, default=None, doc="total wing mass (mass_model total|inertia)",
                                       toml_unit="g")
    com_chord_offset_m: float | None = spec("m", 0, 1, default=None, doc="z_w, centre of mass behind the spar (inertia)",
                                             toml_unit="mm")
    Jx_kg_m2: float | None = spec("kg*m**2", 0, 1, default=None, doc="inertia about the wing normal through the base (inertia)")
    Jy_kg_m2: float | None = spec("kg*m**2", 0, 1, lo_open=True, default=None, doc="inertia about the spar axis (inertia)")
    Jz_kg_m2: float | None = spec("kg*m**2", 0, 1, default=None, doc="inertia about the root chord line (inertia)")
    Jyz_kg_m2: float | None = spec("kg*m**2", -1, 1, default=None, doc="product of inertia (inertia)")
    holder_inertia_kg_m2: float = spec("kg*m**2", 0, 1, default=9.26754e-6, doc="J_h, wing holder about the flap axis")
    pitch_axis_chord_fraction: float = spec("1", 0, 1, hi_open=True, default=0.0,
                                            doc="x0, the spar (pitch axis) behind the leading edge / chord")

    def __post_init__(self):
        super().__post_init__()
        if self.mass_model == "total" and self.wing_mass_kg is None:
            raise InputError("mass_model 'total' needs wing_mass_kg (> 0 kg)", key="wing_mass_kg")
        if self.mass_model == "inertia":
            for name in ("wing_mass_kg", "com_chord_offset_m", "Jx_kg_m2", "Jy_kg_m2", "Jz_kg_m2", "Jyz_kg_m2"):
                if getattr(self, name) is None:
                    raise InputError(f"mass_model 'inertia' needs {name}", key=name)
        if self.mass_model == "spar_membrane" and (self.spar_linear_density_kg_m + self.membrane_areal_density_kg_m2) <= 0:
            raise InputError("spar_membrane needs a positive spar or membrane density",
                             key="membrane_areal_density_kg_m2")
        if self.planform == "tapered" and self.taper_ratio == 0:
            pass  # a triangular wing is allowed


@dataclass(frozen=True)
class Springs(Section):
    """Flapping spring (on delta = phi - theta), rotation spring, rotation lock, spar friction.

    Torques (Eq. 20 as derived, see docs/paper-discrepancies.md): flapping K_f1 delta + K_f2 delta^3;
    rotation K_r1 psi + K_r2 psi^3; lock with ``lock_law`` ``paper`` (Eq. 22: K_r3 psi added while
    |psi| >= psi*) or ``hinge`` (K_r3 (|psi| - psi*) sign(psi), continuous at psi*).
    """

    K_f1_Nm_per_rad: float = spec("N*m/rad", 0, None, default=0.03776, doc="linear flapping stiffness")
    K_f2_Nm_per_rad3: float = spec("N*m/rad**3", None, None, default=2.02602e-4, doc="cubic flapping stiffness (>0 hardening)")
    K_r1_Nm_per_rad: float = spec("N*m/rad", 0, None, default=7.45061e-3, doc="linear rotation stiffness")
    K_r2_Nm_per_rad3: float = spec("N*m/rad**3", None, None, default=2.54738e-5, doc="cubic rotation stiffness")
    K_r3_Nm_per_rad: float = spec("N*m/rad", 0, None, default=0.200061, doc="rotation-lock stiffness")
    lock_angle_rad: float = spec("rad", 0, math.pi / 2, lo_open=True, hi_open=True, default=math.radians(60),
                                  doc="psi*, the lock angle", toml_unit="deg")
    lock_law: str = spec("", choices=LOCK_LAWS, default="paper", doc="lock torque law")
    spar_friction_Nms_per_rad: float = spec("N*m*s/rad", 0, None, default=1.0e-6, doc="c_r, spar-holder friction")


@dataclass(frozen=True)
class Drive(Section):
    """The drive and the design's operating frequency.

    The paper's lever (``kind`` unset or ``lever``): phi = Phi_o sin(omega t) through the flapping
    spring. A force actuator (``kind = "force_actuator"``, e.g. a piezoelectric bimorph): a
    displacement source x_s = A sin(omega t) (``actuator_amplitude_m``) behind the actuator's
    stiffness k_a, with its effective tip mass m_a, through a transmission of ratio T (flap angle
    per tip travel); ``springs.K_f1_Nm_per_rad`` is then the flapping spring to ground, which must
    be linear (``springs.K_f2_Nm_per_rad3`` = 0), and ``amplitude_rad`` is not used. See
    :mod:`flapmech.dynamics.force_actuator` for its exact equivalence with the lever.
    """

    amplitude_rad: float = spec("rad", 0, math.pi / 2, lo_open=True, default=math.radians(30), doc="Phi_o",
                                 toml_unit="deg")
    frequency_hz: float = spec("Hz", 0, 1000, lo_open=True, default=9.200003, doc="operating (drive) frequency")
    kind: str | None = spec("", choices=DRIVE_KINDS, default=None,
                            doc="drive kind (unset: the paper's lever; force_actuator: a bimorph or linear actuator)")
    actuator_stiffness_N_per_m: float | None = spec("N/m", 0, None, lo_open=True, default=None,
                                                    doc="k_a, the force actuator's own stiffness")
    actuator_mass_kg: float | None = spec("kg", 0, 1, default=None, doc="m_a, the force actuator's effective tip mass",
                                          toml_unit="mg")
    transmission_ratio_rad_per_m: float | None = spec("rad/m", 0, None, lo_open=True, default=None,
                                                      doc="T, flap angle per actuator tip travel")
    actuator_amplitude_m: float | None = spec("m", 0, 1, lo_open=True, default=None,
                                              doc="A, the force actuator's free (unloaded) tip amplitude",
                                              toml_unit="um")

    def __post_init__(self):
        super().__post_init__()
        if self.kind == FORCE_ACTUATOR:
            for name in ACTUATOR_FIELDS:
                if getattr(self, name) is None:
                    raise InputError(f"kind 'force_actuator' needs {name} (it needs "
                                     + ", ".join(ACTUATOR_FIELDS) + ")", key=name)


@dataclass(frozen=True)
class Aero(Section):
    """Quasi-steady blade-element model (Eqs. 7-11 and the terms of aerodynamics/blade_element.py).

    ``model`` is the translational coefficient model: ``paper`` (Eq. 9, a force normal to the
    chord at the 3/4-chord velocity) or a measured fit resolved into lift and drag
    (``dickinson1999``, ``whitney2010``). ``terms`` are the quasi-steady terms summed;
    ``rotational_circulation`` needs a measured model (the paper's 3/4-chord velocity already
    carries it, Eq. 8).
    """

    model: str = spec("", choices=AERO_MODELS, default="paper", doc="translational coefficient model")
    n_strips: int = spec("1", 1, 2000, default=20, integer=True, doc="number of blade elements")
    terms: tuple = spec("", choices=AERO_TERMS, multiple=True, default=("translation",),
                        doc="quasi-steady terms summed")

    def __post_init__(self):
        super().__post_init__()
        if not self.terms:
            raise InputError(f"needs at least one term; allowed: {', '.join(AERO_TERMS)}", key="terms")
        if self.model == "paper" and "rotational_circulation" in self.terms:
            raise InputError("'rotational_circulation' needs a measured model ('dickinson1999' or 'whitney2010'): "
                             "the paper's 3/4-chord velocity (Eq. 8) already carries it", key="terms")


@dataclass(frozen=True)
class Design(Document):
    """One resonant wing: the complete input of the oscillator model.

    All numbers SI (angles in rad). Build one with :func:`default_design`, :func:`load_design`
    or by ``dataclasses.replace`` on a section, e.g.
    ``design.replace(springs=dict(K_f1_Nm_per_rad=0.03))``. Every field's default is the
    embedded default design's value (``Design()`` equals :func:`default_design` but for its
    name), so a file or a call that leaves keys out gets the embedded default's.
    """

    name: str = "design"
    environment: Environment = field(default_factory=Environment)
    wing: Wing = field(default_factory=Wing)
    springs: Springs = field(default_factory=Springs)
    drive: Drive = field(default_factory=Drive)
    aero: Aero = field(default_factory=Aero)
    #: The dotted keys (``wing.span_m``) a design file gave; None when not read from a file.
    #: The other keys are the embedded default's. Not part of the design's identity.
    keys_from_file: frozenset | None = field(default=None, compare=False, repr=False)

    KIND = "design"

    def __post_init__(self):
        if self.drive.kind == FORCE_ACTUATOR and self.springs.K_f2_Nm_per_rad3 != 0:
            raise InputError("must be 0 with drive.kind 'force_actuator': its flapping spring to ground is linear "
                             "(the equivalence with the paper's drive holds for linear springs)",
                             key="springs.K_f2_Nm_per_rad3")

    @classmethod
    def from_dict(cls, data, *, source: str | None = None, **context):
        try:
            return super().from_dict(data, source=source, **context)
        except InputError as err:
            if err.source is None and source:  # a check across sections names the file too
                raise InputError(err.message, source=source, key=err.key) from None
            raise

    def to_dict(self) -> dict:
        """Nested plain dict of SI values (``None`` fields left out)."""
        return {"name": self.name, **self.sections_dict()}

    @classmethod
    def load(cls, path) -> "Design":
        """See :func:`load_design`."""
        p = Path(path)
        data, _ = read_toml(p, "a design TOML file")
        if not is_vehicle_table(data):
            return cls.from_file_table(data, p)
        wing_part = {k: v for k, v in data.items() if k not in VEHICLE_SECTIONS}
        return cls.from_file_table(wing_part, p, require_keys=False)


SECTIONS: Mapping[str, type] = MappingProxyType(
    {"environment": Environment, "wing": Wing, "springs": Springs, "drive": Drive, "aero": Aero})
"""The sections of a design, in file order: section name -> its frozen dataclass."""
Design.SECTIONS = SECTIONS


def field_metadata(key: str) -> Mapping[str, Any]:
    """Unit, allowed range, choices and meaning of the design field named by ``key``.

    Parameters
    ----------
    key : str
        A dotted design key, ``section.field`` (e.g. ``"wing.span_m"``).

    Returns
    -------
    Mapping
        The field's :func:`flapmech.spec.spec` metadata: ``unit`` (SI), ``lo``, ``hi``,
        ``integer``, ``choices``, ``doc``, ...

    Raises
    ------
    InputError
        Keyed ``key``, when it does not name a section and one of its fields.
    """
    parts = key.split(".")
    if len(parts) != 2 or parts[0] not in SECTIONS:
        raise InputError(f"not a design key; use section.field with a section of {', '.join(SECTIONS)}", key=key)
    sec, name = parts
    by_name = {f.name: f for f in fields(SECTIONS[sec])}
    if name not in by_name:
        raise InputError(f"unknown key; allowed keys in [{sec}]: {', '.join(sorted(by_name))}", key=key)
    return by_name[name].metadata


def design_from_dict(data: dict, *, source: str | None = None) -> Design:
    """Build a validated :class:`Design` from a nested dict (e.g. parsed TOML).

    Values may be numbers (SI) or strings with units. Unknown keys are refused; a key left out
    takes the embedded default design's value (the fields' defaults), except that a section's
    own rules may require some (e.g. the ``inertia`` mass model). Errors are
    :class:`InputError` naming ``source`` and the key.
    """
    return Design.from_dict(data, source=source)


#: The drive-train sections a vehicle file adds to a design's (:mod:`flapmech.vehicle` defines them).
VEHICLE_SECTIONS = ("motor", "supply", "flywheel", "linkage", "startup", "driver", "battery")


def is_vehicle_table(data) -> bool:
    """Whether a parsed file has a drive-train section (then it is read as a vehicle)."""
    return isinstance(data, dict) and any(k in VEHICLE_SECTIONS for k in data)


def load_design(path) -> Design:
    """Read a design TOML file; keys it leaves out are the embedded default's.

    The result's ``keys_from_file`` lists the keys the file gave. A file that gives no design key
    at all (empty, or only a name) is refused. Of a vehicle file (:mod:`flapmech.vehicle`) it
    reads the wing part, the design's sections; :func:`flapmech.vehicle.load_vehicle` checks the
    drive-train sections. Raises :class:`InputError` (one line: file, key, allowed range), also
    for a missing file, a folder or a file that is not text.
    """
    return Design.load(path)


def design_to_toml(design: Design) -> str:
    """The design as TOML text that :func:`load_design` reads back to an equal design."""
    return design.to_toml()


def save_design(design: Design, path) -> Path:
    """Write ``design`` as TOML to ``path`` (atomically; see :mod:`flapmech.files`) and return the path."""
    return design.save(path)


def default_design() -> Design:
    """The embedded default: one wing of the paper's 22 g KP-00 vehicle (see data/default_design.toml).

    Its values are the fields' defaults too (a test keeps the two equal).
    """
    return _default_design()


@lru_cache(maxsize=1)
def _default_design() -> Design:
    text = resources.files("flapmech").joinpath("data/default_design.toml").read_text()
    return design_from_dict(tomllib.loads(text), source="<default design>")


def field_table(section: str) -> list[dict]:
    """Documentation of every field of a section: name, unit, allowed range, default, meaning."""
    return _field_table(SECTIONS[section])
