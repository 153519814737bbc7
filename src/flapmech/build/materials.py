"""The catalogue of spring and structure materials (``data/materials.toml``).

A :class:`Material` holds E, G, density, the tensile strength (a function of the wire diameter
for spring wire, Shigley Eq. 10-14), the allowable static bending stress and the fully reversed
endurance limit at 1e7 cycles as fractions of it, the standard sizes stocked and the source of
the numbers. SI throughout.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass
from functools import lru_cache
from importlib import resources
from types import MappingProxyType

from flapmech.errors import InputError

__all__ = ["FORMS", "Material", "catalogue", "material"]

FORMS = ("wire", "strip", "bar")


@dataclass(frozen=True)
class Material:
    """One catalogue material (SI).

    Attributes
    ----------
    key, name : str
        Catalogue key (``music_wire``) and the material's name with its standard.
    form : {"wire", "strip", "bar"}
        Wire (torsion springs, pins), strip (flexures, plates) or bar and tube stock (turned parts:
        the wing holders).
    youngs_modulus_Pa, shear_modulus_Pa, density_kg_m3 : float
    tensile_strength_Pa : float
        S_ut of a strip or a bar (NaN for a wire: see :meth:`tensile_strength`).
    tensile_A_MPa_mm_m, tensile_m : float
        S_ut = A / d^m (MPa, d in mm) of a wire (Shigley Eq. 10-14, Table 10-4); NaN for a strip.
    allowable_fraction, endurance_fraction : float
        Allowable static bending stress and fully reversed endurance limit at 1e7 cycles, as
        fractions of S_ut.
    sizes_m : tuple of float
        Standard wire diameters or strip thicknesses stocked (m), ascending.
    source : str
    """

    key: str
    name: str
    form: str
    youngs_modulus_Pa: float
    shear_modulus_Pa: float
    density_kg_m3: float
    allowable_fraction: float
    endurance_fraction: float
    sizes_m: tuple
    source: str
    tensile_strength_Pa: float = math.nan
    tensile_A_MPa_mm_m: float = math.nan
    tensile_m: float = math.nan

    def tensile_strength(self, size_m: float) -> float:
        """S_ut (Pa) of a wire of diameter ``size_m`` (Shigley Eq. 10-14), or of the strip."""
        if self.form == "wire":
            return self.tensile_A_MPa_mm_m * 1e6 / (size_m * 1e3) ** self.tensile_m
        return self.tensile_strength_Pa

    def allowable_stress(self, size_m: float) -> float:
        """Allowable static bending stress (Pa) at this wire diameter or strip thickness."""
        return self.allowable_fraction * self.tensile_strength(size_m)

    def endurance_limit(self, size_m: float) -> float:
        """Fully reversed bending endurance limit at 1e7 cycles (Pa)."""
        return self.endurance_fraction * self.tensile_strength(size_m)

    def to_dict(self) -> dict:
        return {k: (list(v) if isinstance(v, tuple) else v) for k, v in self.__dict__.items()}


_REQUIRED = ("name", "form", "youngs_modulus_Pa", "shear_modulus_Pa", "density_kg_m3", "allowable_fraction",
             "endurance_fraction", "sizes_m", "source")


def _material(key: str, entry: dict, source: str) -> Material:
    for name in _REQUIRED:
        if name not in entry:
            raise InputError(f"missing {name}", source=source, key=key)
    form = entry["form"]
    if form not in FORMS:
        raise InputError(f"form must be one of {FORMS}, got {form!r}", source=source, key=f"{key}.form")
    strength = ("tensile_A_MPa_mm_m", "tensile_m") if form == "wire" else ("tensile_strength_Pa",)
    for name in strength:
        if not entry.get(name, 0) > 0:
            raise InputError(f"a {form} needs {name} > 0", source=source, key=f"{key}.{name}")
    sizes = tuple(sorted(float(s) for s in entry["sizes_m"]))
    if not sizes or sizes[0] <= 0:
        raise InputError("needs positive sizes", source=source, key=f"{key}.sizes_m")
    kwargs = {k: entry[k] for k in entry if k != "sizes_m"}
    return Material(key=key, sizes_m=sizes, **kwargs)


@lru_cache(maxsize=1)
def catalogue() -> MappingProxyType:
    """All catalogue materials, ``{key: Material}``, in file order."""
    text = resources.files("flapmech.build").joinpath("data/materials.toml").read_text()
    data = tomllib.loads(text)
    return MappingProxyType({k: _material(k, v, "materials.toml") for k, v in data.items()})


def material(key: str) -> Material:
    """The catalogue material ``key``; ``InputError`` naming the allowed keys otherwise."""
    cat = catalogue()
    if key not in cat:
        raise InputError(f"unknown material {key!r}; allowed: {', '.join(cat)}", key="material")
    return cat[key]
