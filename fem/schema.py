"""The case-file schema: every key of a hullvib case, its type, allowed values, units and default.

Declared once, as pydantic models (one per TOML table). :func:`validate_case` checks a merged
case dict against :class:`CaseFile` and returns the same structure with every defaulted key
filled in; the first violation is raised as ``(key, message)`` by :class:`SchemaError`, the
key written as in the file (``beams[2].section.d``). :func:`json_schema` exports the schema
as JSON Schema (draft 2020-12, as pydantic writes it) and :func:`markdown_tables` renders
the key tables of ``docs/case-files.md``.

Run ``python -m hullvib.schema --json`` (JSON Schema), ``--markdown`` (all key tables) or
``--update-docs docs/case-files.md`` (rewrite the tables between ``<!-- schema: TABLE -->``
and ``<!-- /schema -->`` markers).

Keys whose default depends on other keys (``G``, ``beams.orientation``, ``masses.at``,
``analysis.shift`` ...) are documented with the rule and filled only where the rule is a plain
value; keys whose mere presence selects a behaviour (``damping.alpha`` against
``damping.frequencies_hz``, ``loads.force``, ``[motion]``, ``[ride]``) stay absent when not given.
"""

from __future__ import annotations

import difflib
import importlib.util
import json
import math
import re
import sys
import types
from typing import Annotated, Any, Literal, Union, get_args, get_origin

from pydantic import (BaseModel, BeforeValidator, ConfigDict, Discriminator, Field, Tag, ValidationError,
                      WithJsonSchema, field_validator, model_validator)

from .conventions import ANALYSIS_TYPES, DOF_NAMES, SOLVER_MODULES, SOLVER_NAMES
from .errors import SchemaError

MODAL_METHODS = ("lanczos", "arpack", "subspace")
TRANSIENT_METHODS = ("direct", "modal", "craig-bampton", "auto")
OBSTACLE_PROFILES = ("sine", "haversine", "trapezoid")
TERRAIN_PROFILES = ("flat",) + OBSTACLE_PROFILES + ("table",)
#: random courses, generated for both tracks together ([terrain] only)
RANDOM_TERRAIN_PROFILES = ("iso8608", "rms")
#: keys of a random course (none of them applies to another profile)
RANDOM_COURSE_KEYS = ("class", "gd_n0", "rms", "waviness", "n_min", "n_max", "seed", "coherence", "track_width",
                      "dx", "fade")
#: keys that describe one obstacle; when any is given the profile defaults to "haversine"
OBSTACLE_SHAPE_KEYS = ("height", "length", "at", "ramp", "rounding", "file")
SECTION_DIMENSIONS = {"circle": ("d",), "tube": ("d", "t"), "rect": ("b", "h"), "box": ("b", "h", "t"),
                      "explicit": ("A", "Iy", "Iz", "J")}
SECTION_OPTIONAL = {"explicit": ("Asy", "Asz")}
ISO_WEIGHTINGS = ("k", "d", "b", "c", "e", "f", "j")

__all__ = ["CaseFile", "SchemaError", "validate_case", "validate_table", "json_schema", "markdown_tables", "update_docs",
           "suggest", "DOF_NAMES", "ANALYSIS_TYPES", "SOLVER_NAMES", "TERRAIN_PROFILES", "table_keys"]


class KeyedError(ValueError):
    """Raised inside a validator: ``key`` relative to the validated table ("" = the table itself)."""

    def __init__(self, key: str, message: str):
        super().__init__(message)
        self.key = key
        self.message = message


def suggest(key: str, options) -> str:
    """`` (did you mean 'x'?)`` for the closest of ``options`` (difflib ratio >= 0.6), else ``""``."""
    close = difflib.get_close_matches(str(key), [str(o) for o in options], n=1, cutoff=0.6)
    return f" (did you mean '{close[0]}'?)" if close else ""


def _one_of(value, allowed) -> str:
    return f"must be one of {', '.join(repr(a) for a in allowed)}, got {value!r}{suggest(value, allowed)}"


def _field(description: str, default: Any = ..., *, units: str | None = None, default_text: str | None = None,
           type_defaults: dict | None = None, type_text: str | None = None, **constraints):
    """A schema key: meaning, default, units (SI) and optional documentation overrides."""
    extra: dict[str, Any] = {}
    if units:
        extra["units"] = units
    if default_text:
        extra["x-default-text"] = default_text
    if type_defaults:
        extra["x-defaults-by-analysis-type"] = type_defaults
    if type_text:
        extra["x-type-text"] = type_text
    return Field(default, description=description, json_schema_extra=extra or None, **constraints)


# ------------------------------------------------------------------------ value types
def _is_number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _check_str_or_strings(v):
    if isinstance(v, str) or (isinstance(v, list) and v and all(isinstance(x, str) for x in v)):
        return v
    raise ValueError(f"must be a string or a list of strings, got {v!r}")


def _check_number_or_numbers(v):
    ok = _is_number(v) or (isinstance(v, list) and v and all(_is_number(x) for x in v))
    if not ok or not all(math.isfinite(x) for x in (v if isinstance(v, list) else [v])):
        raise ValueError(f"must be a finite number or a list of finite numbers, got {v!r}")
    return v


def _vector(n: int):
    def check(v):
        if not (isinstance(v, list) and len(v) == n and all(_is_number(x) and math.isfinite(x) for x in v)):
            raise ValueError(f"must be a list of {n} numbers, got {v!r}")
        return [float(x) for x in v]
    return Annotated[Any, BeforeValidator(check),
                     WithJsonSchema({"type": "array", "items": {"type": "number"}, "minItems": n, "maxItems": n})]


StrOrStrings = Annotated[Any, BeforeValidator(_check_str_or_strings),
                         WithJsonSchema({"anyOf": [{"type": "string"},
                                                   {"type": "array", "items": {"type": "string"}, "minItems": 1}]})]
NumberOrNumbers = Annotated[Any, BeforeValidator(_check_number_or_numbers),
                            WithJsonSchema({"anyOf": [{"type": "number"},
                                                      {"type": "array", "items": {"type": "number"}, "minItems": 1}]})]
Vec2, Vec3, Vec6 = _vector(2), _vector(3), _vector(6)
Numbers = Annotated[list[float], Field(min_length=1)]


def _dof_list(value) -> list[str]:
    items = [value] if isinstance(value, str) else value
    for d in items:
        if d not in DOF_NAMES:
            raise ValueError(f"unknown DOF '{d}' (use {', '.join(DOF_NAMES)} or \"all\"){suggest(d, DOF_NAMES)}")
    return list(items)


# ------------------------------------------------------------------------ base table
class Table(BaseModel):
    """A TOML table: unknown keys are errors with a suggestion; no type coercion; finite numbers."""

    model_config = ConfigDict(extra="forbid", strict=True, allow_inf_nan=False, validate_default=False)

    @model_validator(mode="before")
    @classmethod
    def _known_keys(cls, data):
        if isinstance(data, dict):
            for key in data:
                if key not in cls.model_fields:
                    raise KeyedError(str(key), f"unknown key{suggest(key, cls.model_fields)}")
        return data

    def given(self, key: str) -> bool:
        return key in self.model_fields_set


# ------------------------------------------------------------------------ model tables
class MeshTable(Table):
    """``[mesh]``"""

    file: str = _field("Mesh file read by meshio: Abaqus `.inp` (`*NSET`, `*ELSET`) or Gmsh `.msh` (2.2 or 4.1, "
                       "named physical groups). 2-node lines, 3-node triangles, 4-node quads and vertices are kept. "
                       "An element that Gmsh stores once per physical group is merged into one element "
                       "(assembled once). Or a Nastran bulk-data deck (`.bdf`, `.nas`): its grids and elements are "
                       "the mesh, with sets named by property or element id (`PSHELL_10`, `PBEAM_5`, `CONM2_7`, "
                       "`RBE2_12`, `SPC_123456`), and its properties, masses, links, supports and gravity are case "
                       "entries that this file's entries for the same set (or material) override key by key.")
    crease_angle: float = _field("Nodal directors of `\"mitc4+\"` shells: at a node, the quads whose normals lie "
                                 "within this angle of an element's own share its director (the mesh's surface "
                                 "normal there); a fold or junction steeper than it keeps each side's own normal "
                                 "(as Nastran's PARAM,SNORM). Coarse meshes of curved shells need it above the "
                                 "angle between neighbouring elements (22.5 degrees for 4 elements on a quarter "
                                 "circle, more where the mesh is graded); the tracked hull's plates meet at 38 "
                                 "degrees and more. In (0, 180).", 30.0, units="degree", gt=0, lt=180)


class Material(Table):
    """``[materials.NAME]``"""

    E: float = _field("Young's modulus, > 0.", units="Pa", gt=0)
    nu: float = _field("Poisson's ratio, in (-1, 0.5).", units="—")
    rho: float = _field("Density, >= 0. With `rho = 0` the elements are massless.", 0.0, units="kg/m^3", ge=0)
    G: float | None = _field("Shear modulus (beams: torsion and shear), > 0.", None, units="Pa",
                             default_text="`E / (2 (1 + nu))`", gt=0)

    @field_validator("nu")
    @classmethod
    def _poisson(cls, v):
        if not -1.0 < v < 0.5:
            raise ValueError(f"must lie in (-1, 0.5), got {v}")
        return v

    @model_validator(mode="after")
    def _shear_modulus(self):
        if self.G is None:
            self.G = self.E / (2.0 * (1.0 + self.nu))
        return self


class Section(Table):
    """``beams.section``: a cross-section by shape and dimensions (m)."""

    shape: Literal["circle", "tube", "rect", "box", "explicit"] = _field(
        "`\"circle\"` (`d`), `\"tube\"` (`d`, `t`), `\"rect\"` (`b`, `h`), `\"box\"` (`b`, `h`, `t`) or "
        "`\"explicit\"` (`A`, `Iy`, `Iz`, `J`, optional `Asy`, `Asz`).")
    d: float | None = _field("Outer diameter (circle, tube).", None, units="m")
    t: float | None = _field("Wall thickness (tube: < d/2; box: < min(b, h)/2).", None, units="m")
    b: float | None = _field("Width along local y (rect, box).", None, units="m")
    h: float | None = _field("Height along local z (rect, box).", None, units="m")
    A: float | None = _field("Area (explicit).", None, units="m^2")
    Iy: float | None = _field("Second moment about local y, bending in the x-z plane (explicit).", None, units="m^4")
    Iz: float | None = _field("Second moment about local z, bending in the x-y plane (explicit).", None, units="m^4")
    J: float | None = _field("Torsion constant (explicit).", None, units="m^4")
    Asy: Annotated[float | None, Field(allow_inf_nan=True)] = _field(
        "Shear area along local y (explicit); 0 or absent: no shear deformation.", None, units="m^2")
    Asz: Annotated[float | None, Field(allow_inf_nan=True)] = _field(
        "Shear area along local z (explicit); 0 or absent: no shear deformation.", None, units="m^2")

    @model_validator(mode="after")
    def _dimensions(self):
        shape = self.shape
        needed = SECTION_DIMENSIONS[shape]
        allowed = needed + SECTION_OPTIONAL.get(shape, ())
        for name in self.model_fields_set - {"shape"}:
            if name not in allowed:
                raise KeyedError(name, f"section '{shape}' takes {', '.join(allowed)}, not '{name}'")
        for name in needed:
            v = getattr(self, name)
            if v is None:
                raise KeyedError(name, f"section '{shape}': missing dimension '{name}'")
            if not v > 0:
                raise KeyedError(name, f"section '{shape}': dimension '{name}' must be a positive finite number, "
                                       f"got {v!r}")
        for name in SECTION_OPTIONAL.get(shape, ()):
            v = getattr(self, name)
            if v is not None and (math.isnan(v) or v < 0):
                raise KeyedError(name, f"section '{shape}': shear area '{name}' must be >= 0, got {v!r}")
        if shape == "tube" and not self.t < self.d / 2.0:
            raise KeyedError("t", f"section 'tube': wall thickness 't' must be less than d/2 (use shape 'circle' "
                                  f"for a solid bar), got t={self.t!r}, d={self.d!r}")
        if shape == "box" and not 2.0 * self.t < min(self.b, self.h):
            raise KeyedError("t", f"section 'box': wall thickness 't' must be less than min(b, h)/2, "
                                  f"got t={self.t!r}, b={self.b!r}, h={self.h!r}")
        return self


class Beam(Table):
    """``[[beams]]``"""

    set: str = _field("Cell set of 2-node line cells. A zero-length element is an error naming its nodes.")
    material: str = _field("A `[materials.NAME]`.")
    section: Section = _field("Cross-section `{shape = \"...\", ...}`, see *Section* below.", type_text="inline table")
    orientation: Vec3 | None = _field(
        "A vector in the local x-z plane: local z is its component normal to the beam axis, local y = z x x. "
        "`Iy` resists bending in the x-z plane (`uz`), `Iz` in the x-y plane. Parallel to an element's axis (or "
        "zero) is an error.", None, units="—", type_text="[x, y, z]",
        default_text="global z; global y for members within about 8 degrees of vertical")
    shear: bool = _field("Shear deformation (Timoshenko). `false`: Euler-Bernoulli.", True)
    mass: Literal["lumped", "consistent"] = _field(
        "Mass matrix (as Nastran's PARAM,COUPMASS): `\"lumped\"` (diagonal, HRZ rotary terms) or "
        "`\"consistent\"` (cubic Hermite bending, linear axial and torsion, with the section's rotary inertia).",
        "lumped")
    offset: Vec3 | None = _field(
        "Eccentricity: vector from each node to the beam axis, global components, the same at both ends "
        "(Nastran CBAR/CBEAM WA = WB, Abaqus beam section offset); the axis is tied rigidly to its nodes, so "
        "stiffness, consistent mass and section forces are those of the offset member. A lumped mass stays "
        "at the nodes.", None, units="m", type_text="[x, y, z]", default_text="the axis on the nodes")


class Shell(Table):
    """``[[shells]]``"""

    set: str = _field("Cell set with quadrilateral and/or triangular cells.")
    material: str = _field("A `[materials.NAME]`.")
    thickness: float = _field("Shell thickness, > 0.", units="m", gt=0)
    offset: float = _field("Offset of the mid-surface from the nodes along the element normal (the nodes are tied "
                           "to the offset mid-surface rigidly).", 0.0, units="m")
    mass: Literal["lumped", "consistent"] = _field(
        "Mass matrix (as Nastran's PARAM,COUPMASS): `\"lumped\"` (diagonal, rotary inertia `rho t^3/12` on "
        "every rotation, offset mass coupling neglected) or `\"consistent\"` (the element's interpolation of "
        "translations and rotations, same rotary inertia, offset coupling included).", "lumped")
    formulation: Literal["mitc4", "mitc4+", "dkq", "dkmq"] = _field(
        "Quadrilateral formulation: `\"mitc4\"` (flat element on the mean plane with an Allman drilling membrane, "
        "rigid links to the nodes of a warped quad), `\"mitc4+\"` (the MITC4+ shell of Ko, Lee & Bathe 2017: "
        "curved through nodal directors shared by quads meeting at less than 30 degrees, MITC4 shear, MITC4+ "
        "membrane with the 2D-MITC4 in-plane field, as in Ko, Lee, Lee & Bathe 2017's benchmarks), `\"dkq\"` (the flat element of `\"mitc4\"` with Discrete Kirchhoff Quadrilateral bending, "
        "Batoz & Ben Tahar 1982: thin plates and shells only, no transverse shear flexibility) or `\"dkmq\"` "
        "(the same with the Discrete Kirchhoff-Mindlin bending of Katili 1993: thin to moderately thick). "
        "Triangles ignore it. See docs/elements.md for the measured accuracy of each.", "mitc4")


# nonlinear laws: one model per `type`, selected by the value of `type`
def _law_tag(v):
    kind = v.get("type") if isinstance(v, dict) else getattr(v, "type", None)
    return f"type={kind}" if isinstance(kind, str) else None


class TableSpringLaw(Table):
    """``law = {type = "table", ...}``: force-deflection table."""

    type: Literal["table"] = _field("`\"table\"`.")
    deflection: list[float] = _field("Deflections, strictly increasing, at least 2.", units="m", min_length=2)
    force: list[float] = _field("Forces at the deflections (as many).", units="N", min_length=2)
    interpolation: Literal["pchip", "linear"] = _field(
        "`\"pchip\"` (monotone piecewise cubic, Fritsch & Carlson 1980) or `\"linear\"`; linear "
        "extrapolation with the end slopes beyond the table.", "pchip")
    preload: float = _field("Added to the force.", 0.0, units="N")

    @model_validator(mode="after")
    def _table(self):
        x = self.deflection
        if len(self.force) != len(x):
            raise KeyedError("force", f"has {len(self.force)} entries but deflection has {len(x)}")
        for i in range(1, len(x)):
            if not x[i] > x[i - 1]:
                raise KeyedError("deflection", f"must be strictly increasing; entry {i} ({x[i]:g}) is not greater "
                                               f"than entry {i - 1} ({x[i - 1]:g})")
        return self


class PolynomialSpringLaw(Table):
    """``law = {type = "polynomial", coefficients = [c0, c1, ...]}``: F = sum c_i delta^i."""

    type: Literal["polynomial"] = _field("`\"polynomial\"`.")
    coefficients: Numbers = _field("c0, c1, ... of F = sum c_i delta^i.", units="N, N/m, N/m^2, ...")


class HydrogasSpringLaw(Table):
    """``law = {type = "hydrogas", ...}``: F = p0 A (V0 / (V0 - A delta))^n."""

    type: Literal["hydrogas"] = _field("`\"hydrogas\"` (polytropic gas spring, static gas force included).")
    p0: float = _field("Charge pressure, > 0.", units="Pa", gt=0)
    area: float = _field("Piston area, > 0.", units="m^2", gt=0)
    volume: float = _field("Gas volume V0 at the charge state, > 0.", units="m^3", gt=0)
    n: float = _field("Polytropic exponent, > 0.", 1.4, units="—", gt=0)


class LinearSpringLaw(Table):
    """``law = {type = "linear", k = ...}``: F = k delta."""

    type: Literal["linear"] = _field("`\"linear\"`.")
    k: float = _field("Rate.", units="N/m")


class LinearDamperLaw(Table):
    """``law = {type = "linear", c = ...}``: F = c v."""

    type: Literal["linear"] = _field("`\"linear\"`: F = c v.")
    c: float = _field("Damping coefficient, >= 0.", units="N s/m", ge=0)


class QuadraticDamperLaw(Table):
    """``law = {type = "quadratic", c = ...}``: F = c |v| v (turbulent orifice)."""

    type: Literal["quadratic"] = _field("`\"quadratic\"`: F = c \\|v\\| v.")
    c: float = _field("Damping coefficient, >= 0.", units="N s^2/m^2", ge=0)


class ContactSpringLaw(Table):
    """``law = {type = "contact", k = ..., gap = 0}``: compression-only contact (lift-off)."""

    type: Literal["contact"] = _field("`\"contact\"`: F = k (delta - gap) when delta > gap, else 0 (the element "
                                      "carries no tension: a wheel leaves the ground).")
    k: float = _field("Contact rate, > 0.", units="N/m", gt=0)
    gap: float = _field("Deflection at first contact.", 0.0, units="m")


class StopsSpringLaw(Table):
    """``law = {type = "stops", k = ..., jounce = ..., rebound = ...}``: travel limits."""

    type: Literal["stops"] = _field("`\"stops\"`: bump and rebound stops, F = k (delta - jounce) beyond "
                                    "`jounce`, k (delta + rebound) beyond -`rebound`, 0 between.")
    k: float = _field("Stop rate, > 0.", units="N/m", gt=0)
    jounce: float = _field("Free travel in compression (delta > 0) before the bump stop, > 0.", units="m", gt=0)
    rebound: float = _field("Free travel in extension before the rebound stop, > 0.", units="m", gt=0)


class BilinearDamperLaw(Table):
    """``law = {type = "bilinear", jounce = ..., rebound = ...}``: F = c v, c by direction."""

    type: Literal["bilinear"] = _field("`\"bilinear\"`: F = c_jounce v for v > 0 (compression), c_rebound v "
                                       "for v < 0.")
    jounce: float = _field("Damping in compression, >= 0.", units="N s/m", ge=0)
    rebound: float = _field("Damping in extension, >= 0.", units="N s/m", ge=0)


class BlowOffDamperLaw(Table):
    """``law = {type = "blow_off", ...}``: bilinear with a blow-off knee in each direction."""

    type: Literal["blow_off"] = _field("`\"blow_off\"`: as `bilinear` up to the knee speed; beyond it the "
                                       "blow-off valve opens and the slope falls to the `_after` rates.")
    jounce: float = _field("Damping in compression below the knee, >= 0.", units="N s/m", ge=0)
    rebound: float = _field("Damping in extension below the knee, >= 0.", units="N s/m", ge=0)
    knee_velocity: float = _field("Relative speed at which the valve opens (both directions), > 0.",
                                  units="m/s", gt=0)
    jounce_after: float = _field("Slope in compression beyond the knee, >= 0.", units="N s/m", ge=0)
    rebound_after: float = _field("Slope in extension beyond the knee, >= 0.", units="N s/m", ge=0)


SPRING_LAWS = {"table": TableSpringLaw, "polynomial": PolynomialSpringLaw, "hydrogas": HydrogasSpringLaw,
               "linear": LinearSpringLaw, "contact": ContactSpringLaw, "stops": StopsSpringLaw}
DAMPER_LAWS = {"linear": LinearDamperLaw, "quadratic": QuadraticDamperLaw, "bilinear": BilinearDamperLaw,
               "blow_off": BlowOffDamperLaw}


def _tagged(laws: dict):
    return Annotated[Union[tuple(Annotated[m, Tag(f"type={k}")] for k, m in laws.items())], Discriminator(_law_tag)]


SpringLaw = _tagged(SPRING_LAWS)
DamperLaw = _tagged(DAMPER_LAWS)


def _one_of_set_nodes(entry: Table, what: str) -> None:
    if entry.given("set") == entry.given("nodes"):
        raise KeyedError("", f"give exactly one of 'set' (2-node cells) or 'nodes' ({what} to ground)")


def _single_dof(entry: Table) -> None:
    if entry.dof is None:
        raise KeyedError("dof", "a nonlinear law acts along one DOF: give dof = \"uz\" (or ux ... rz)")
    if entry.dof not in DOF_NAMES:
        raise KeyedError("dof", f"unknown DOF '{entry.dof}' (use {', '.join(DOF_NAMES)}){suggest(entry.dof, DOF_NAMES)}")


class Spring(Table):
    """``[[springs]]``"""

    set: str | None = _field("Cell set of 2-node line cells: springs between their nodes.", None)
    nodes: str | None = _field("Node set: one spring to ground per node.", None)
    stiffness: Vec6 | None = _field(
        "`[kx, ky, kz, krx, kry, krz]`, each >= 0, acting between the same DOFs of the two nodes (or node and "
        "ground).", None, units="N/m, N m/rad", type_text="list of 6 numbers", default_text="— (required unless `law`)")
    axes: Literal["global", "element"] = _field(
        "`\"global\"`: the six stiffnesses act along global x, y, z. `\"element\"` (2-node springs of non-zero "
        "length only): local x along the spring, y and z completing a right-handed frame (y normal to global z, "
        "or to global y for near-vertical springs).", "global")
    law: SpringLaw | None = _field(
        "A **nonlinear** spring along `dof` (then `stiffness` is not used): `{type = \"table\", ...}`, "
        "`{type = \"polynomial\", ...}`, `{type = \"hydrogas\", ...}` or `{type = \"linear\", k = N/m}`; "
        "see *Spring laws* below.", None, type_text="inline table")
    dof: str | None = _field(
        "The one DOF the nonlinear law acts along (`\"uz\"`, ...). Deflection `u_b - u_a` for a cell `(a, b)`, "
        "`u_a` for a spring to ground; positive deflection is compression for cells written (hull point, wheel).",
        None, default_text="— (required with `law`)")

    @model_validator(mode="after")
    def _layout(self):
        _one_of_set_nodes(self, "springs")
        if self.law is not None:
            _single_dof(self)
            return self
        if self.stiffness is None:
            raise KeyedError("stiffness", "required key is missing (or give law = {...} for a nonlinear spring)")
        if any(k < 0 for k in self.stiffness):
            raise KeyedError("stiffness", f"must not be negative, got {self.stiffness}")
        if self.axes == "element" and self.nodes is not None:
            raise KeyedError("axes", "springs to ground have no element axis; use 'global'")
        return self


class Damper(Table):
    """``[[dampers]]``"""

    set: str | None = _field("Cell set of 2-node line cells.", None)
    nodes: str | None = _field("Node set: dampers to ground.", None)
    damping: Vec6 | None = _field("`[cx, cy, cz, crx, cry, crz]`, each >= 0, along the global axes.", None,
                                  units="N s/m, N m s/rad", type_text="list of 6 numbers",
                                  default_text="— (required unless `law`)")
    axes: Literal["global"] = _field("Only `\"global\"` is accepted for dampers.", "global")
    law: DamperLaw | None = _field(
        "Nonlinear damper along `dof`: `{type = \"linear\", c = N s/m}` (F = c v) or "
        "`{type = \"quadratic\", c = N s^2/m^2}` (F = c \\|v\\| v).", None, type_text="inline table")
    dof: str | None = _field("The DOF the law acts along.", None, default_text="— (required with `law`)")

    @model_validator(mode="after")
    def _layout(self):
        _one_of_set_nodes(self, "dampers")
        if self.law is not None:
            _single_dof(self)
            return self
        if self.damping is None:
            raise KeyedError("damping", "required key is missing (or give law = {...} and dof)")
        if any(c < 0 for c in self.damping):
            raise KeyedError("damping", f"must not be negative, got {self.damping}")
        return self


class Mass(Table):
    """``[[masses]]``"""

    nodes: str = _field("Node set that carries the mass.")
    mass: float = _field("Mass, > 0.", units="kg", gt=0)
    distribute: Literal["rbe3", "rigid", "equal"] = _field(
        "How a mass on several nodes (or with `at`) is attached: `\"rbe3\"`: a new reference node at `at` carries "
        "the mass and `inertia`, tied to the nodes' translations by a distributing link (weighted least-squares "
        "rigid fit, equal weights), which adds no stiffness; the set's nodes should not be collinear, or the "
        "rotation about their line is left unconstrained (set to zero). `\"rigid\"`: the reference node and the "
        "set's nodes move as one rigid body (an RBE2 of all six DOFs, from a supported node of the set if it has "
        "one, else from the node nearest `at`), which stiffens the structure between those nodes; on a single "
        "node it is a mass offset rigidly to `at`. Rigid sets that share a node, or touch a `[[rigid_links]]` "
        "link, are one rigid body. `\"equal\"`: `mass / n` on each node's translations (no `at`, no "
        "`inertia`).", "rbe3")
    at: Vec3 | None = _field("Position of the mass (its CG), `rbe3` or `rigid`.", None, units="m",
                             type_text="[x, y, z]", default_text="centroid of the nodes")
    inertia: Vec3 | None = _field(
        "The mass's own moments of inertia about its CG, global axes, each >= 0 (`rbe3`, `rigid` or a single "
        "node).", None,
        units="kg m^2", type_text="[Ixx, Iyy, Izz]", default_text="[0, 0, 0] (filled unless `distribute = \"equal\"`)")
    name: str | None = _field("Label in `hullvib info` and summaries.", None, default_text="the set name")

    @model_validator(mode="after")
    def _attachment(self):
        if self.inertia is not None and any(i < 0 for i in self.inertia):
            raise KeyedError("inertia", f"must not be negative, got {self.inertia}")
        if self.distribute == "equal" and (self.given("inertia") or self.given("at")):
            raise KeyedError("distribute", "'equal' spreads the mass over the nodes; 'inertia' and 'at' need "
                                           "distribute = \"rbe3\" or \"rigid\"")
        if self.inertia is None and self.distribute != "equal":
            self.inertia = [0.0, 0.0, 0.0]
        if self.name is None:
            self.name = self.nodes
        return self


class RigidLink(Table):
    """``[[rigid_links]]``"""

    master: str = _field("Node set of exactly one node.")
    slaves: str = _field("Node set of the slaves (the master is skipped if it is in it).")


class DistributingLink(Table):
    """``[[distributing_links]]``"""

    reference: str = _field("Node set of exactly one (mesh) node.")
    nodes: str = _field("Node set the reference is spread over (the reference is skipped if in it).")


class Support(Table):
    """``[[supports]]``"""

    nodes: str = _field("Node set.")
    fix: StrOrStrings = _field("The fixed DOFs: `\"all\"` or a list of `\"ux\"`, `\"uy\"`, `\"uz\"`, `\"rx\"`, "
                               "`\"ry\"`, `\"rz\"`.", "all", type_text="string or list of strings")
    driven: Literal["terrain"] | None = _field(
        "`\"terrain\"` (transient only): the nodes' `uz` follows the ground height under them (needs `uz` in `fix` "
        "and a `[motion]` table). A driven node at body position x meets ground point "
        "`s = v t - start - (x_front - x)`, `x_front` the largest x of all driven nodes; nodes with y >= 0 run on "
        "the left track, y < 0 on the right one.", None)

    @field_validator("fix")
    @classmethod
    def _dofs(cls, v):
        if v == "all":
            return v
        _dof_list(v)
        return v

    @model_validator(mode="after")
    def _driven_uz(self):
        if self.driven is not None and self.fix != "all" and "uz" not in _dof_list(self.fix):
            raise KeyedError("fix", f"a driven support must fix uz, got {self.fix!r}")
        return self


class Load(Table):
    """``[[loads]]``"""

    nodes: str | None = _field("Node set.", None, default_text="— (required with `force`/`moment`)")
    force: Vec3 | None = _field("Applied to **each node** of the set, unless `total = true`.", None, units="N",
                                type_text="[Fx, Fy, Fz]")
    moment: Vec3 | None = _field("As `force`.", None, units="N m", type_text="[Mx, My, Mz]")
    total: bool = _field("`true`: `force` and `moment` are totals, shared equally among the set's nodes.", False)
    gravity: Vec3 | None = _field(
        "Acceleration of gravity on every mass of the model (element masses and lumped masses), e.g. "
        "`[0, 0, -9.81]`. Several gravity entries add up.", None, units="m/s^2", type_text="[gx, gy, gz]")

    @model_validator(mode="after")
    def _something(self):
        if (self.force is not None or self.moment is not None) and self.nodes is None:
            raise KeyedError("nodes", "required with 'force' or 'moment'")
        if self.force is None and self.moment is None and self.gravity is None:
            raise KeyedError("", "a load needs 'force', 'moment' or 'gravity'")
        return self


# ------------------------------------------------------------------------ analysis
class Analysis(Table):
    """``[analysis]``: keys of every analysis type; defaults per type are declared at each key."""

    type: str = _field("`\"static\"`, `\"modal\"` or `\"transient\"`.", type_text="string")
    modes: int | None = _field("Number of modes, >= 1 (modal; transient with `method = \"modal\"`). Modal: at most "
                               "the number of free DOFs with mass; all of them, or any number on a model of at most "
                               "800 free DOFs (default method, no `shift`), by dense LAPACK `eigh` with the massless "
                               "DOFs condensed statically.", None, ge=1,
                               type_defaults={"modal": 10, "transient": 25})
    method: str | None = _field(
        "Modal: `\"lanczos\"` (block shift-invert Lanczos at two shifts, the Sturm count from the factor of "
        "the upper one), `\"arpack\"` (ARPACK Lanczos, shift-invert) or `\"subspace\"` (Bathe's subspace "
        "iteration with shifting). "
        "Transient: `\"direct\"` (Newmark on the full model; with nonlinear springs the structure is factorised "
        "once and Newton runs on the springs' deflections), `\"modal\"` (modal superposition with `modes` "
        "modes) or `\"craig-bampton\"` (nonlinear springs/dampers on a Craig-Bampton reduced structure: the DOFs "
        "they act on and the DOFs coupled to the driven supports are the interface, `modes` fixed-interface "
        "modes) or `\"auto\"` (picks the path and the factorisation and prints why in one line: the exact direct "
        "path, with the fastest installed factorisation of the effective matrix).",
        None, type_text="string", type_defaults={"modal": "lanczos", "transient": "direct"})
    solver: str = _field(
        "Sparse factorisation: `\"auto\"` (PARDISO's Cholesky solved on both cores for the linear direct "
        "Newmark's effective matrix; cholespy for other positive definite matrices; PARDISO for indefinite "
        "ones and Sturm counts; SuperLU where these are not installed), `\"cholespy\"`, `\"pardiso\"`, "
        "`\"superlu\"`, `\"cholmod\"`. A backend that is not installed is an error.", "auto", type_text="string")
    shift: float | None = _field("Modal: spectral shift; the modes nearest the shift are found. The small negative "
                                 "default keeps rigid-body modes solvable.", None, units="rad^2/s^2",
                                 default_text="`-1e-9 trace(K) / trace(M)`")
    tol: float | None = _field("Modal: eigen-solver tolerance, > 0.", None, gt=0,
                               default_text="1e-8 (lanczos), 0 (ARPACK: machine precision), 1e-8 (subspace)")
    sturm_check: bool | None = _field("Modal: count the eigenvalues below the highest one found (Sturm sequence) "
                                      "and warn on stderr if any was missed.", None, type_defaults={"modal": True})
    dt: float | None = _field("Transient: time step, > 0.", None, units="s", gt=0,
                              default_text="— (required for transient)")
    duration: float | None = _field("Transient: simulated time, >= `dt`; `floor(duration / dt)` steps.", None,
                                    units="s", gt=0, default_text="— (required for transient)")
    beta: float | None = _field("Transient: Newmark beta, > 0.", None, gt=0, type_defaults={"transient": 0.3025})
    gamma: float | None = _field(
        "Transient: Newmark gamma, >= 1/2 (gamma < 1/2 is unstable). Unconditionally stable when "
        "`2 beta >= gamma`; the defaults add slight numerical damping of high modes. With `2 beta < gamma` the "
        "highest frequency is computed (Lanczos) and a `dt` above the critical step is rejected, naming it.", None,
        type_defaults={"transient": 0.6})
    output_every: int | None = _field("Transient: write the probe histories every N steps (>= 1).", None, ge=1,
                                      type_defaults={"transient": 1})
    pvd_every: int | None = _field("Transient: store the whole displacement field every N steps as `transient.pvd` "
                                   "+ `transient_fields/` (0: never).", None, ge=0, type_defaults={"transient": 0})
    static_preload: bool | None = _field("Transient: with loads, start from the static equilibrium under them (the "
                                         "run then starts at rest).", None, type_defaults={"transient": True})
    newton_tol: float | None = _field("Transient with nonlinear springs: relative force tolerance of the Newton "
                                      "iterations, > 0.", None, gt=0, type_defaults={"transient": 1e-8})
    max_iterations: int | None = _field("Transient with nonlinear springs: Newton iterations allowed per step.",
                                        None, ge=1, type_defaults={"transient": 30})
    newton_space: Literal["auto", "condensed", "full"] = _field(
        "Transient with nonlinear springs (`method = \"direct\"`): `\"condensed\"` factorises the linear "
        "structure once and runs Newton on the nonlinear elements' deflections only (exact); `\"full\"` runs "
        "Newton on all DOFs (dense compiled kernel up to 200 free DOFs, else sparse, refactorising); `\"auto\"`: "
        "full up to 200 free DOFs, condensed above.", "auto")
    boundary_inertia: bool = _field(
        "`method = \"craig-bampton\"`: add the static response of the held interior to a unit acceleration of "
        "each interface DOF to the basis (residual vectors; measured: the hull's system frequencies to 1e-5 "
        "instead of 3e-3 below the fixed-interface cut-off / 1.5).", True)

    @model_validator(mode="after")
    def _per_type(self):
        kind = self.type
        if kind not in ANALYSIS_TYPES:
            raise KeyedError("type", _one_of(kind, ANALYSIS_TYPES))
        methods = {"modal": MODAL_METHODS, "transient": TRANSIENT_METHODS}.get(kind, MODAL_METHODS + TRANSIENT_METHODS)
        if self.method is not None and self.method not in methods:
            raise KeyedError("method", f"a {kind} analysis takes {_one_of(self.method, methods)[len('must be '):]}")
        if self.solver not in SOLVER_NAMES:
            raise KeyedError("solver", _one_of(self.solver, SOLVER_NAMES))
        module = SOLVER_MODULES.get(self.solver)
        if module is not None and importlib.util.find_spec(module) is None:
            avail = ["superlu"] + [s for s, m in SOLVER_MODULES.items() if importlib.util.find_spec(m) is not None]
            raise KeyedError("solver", f"solver '{self.solver}' is not installed (needs the Python package "
                                       f"{module}); available: auto, {', '.join(avail)}")
        if kind == "transient":
            for key in ("dt", "duration"):
                if getattr(self, key) is None:
                    raise KeyedError(key, "required for a transient analysis")
            if not self.duration >= self.dt:
                raise KeyedError("duration", f"duration ({self.duration!r} s) must be at least one time step dt "
                                             f"({self.dt!r} s)")
        if self.gamma is not None and not self.gamma >= 0.5:
            raise KeyedError("gamma", f"Newmark gamma = {self.gamma!r} < 1/2 gives negative numerical damping "
                                      "(unstable); use gamma >= 0.5")
        for name, info in type(self).model_fields.items():
            by_type = (info.json_schema_extra or {}).get("x-defaults-by-analysis-type", {})
            if getattr(self, name) is None and kind in by_type:
                setattr(self, name, by_type[kind])
        return self


class Damping(Table):
    """``[damping]`` (transient)"""

    type: Literal["none", "rayleigh", "modal"] = _field(
        "`\"none\"`, `\"rayleigh\"` (C = alpha M + beta K, direct or modal method) or `\"modal\"` (a damping ratio "
        "per mode, `method = \"modal\"` only). Linear `[[dampers]]` are added to C in any case.", "none")
    alpha: float | None = _field("Rayleigh mass coefficient, >= 0.", None, units="1/s", ge=0, default_text="0")
    beta: float | None = _field("Rayleigh stiffness coefficient, >= 0.", None, units="s", ge=0, default_text="0")
    frequencies_hz: Vec2 | None = _field(
        "Rayleigh from two distinct positive frequencies and `ratio`: alpha and beta such that the damping ratio "
        "is `ratio` at both (Chopra eq. 11.4.9); instead of `alpha`/`beta`.", None, units="Hz", type_text="[f1, f2]")
    ratio: NumberOrNumbers | None = _field(
        "Damping ratio (0.02 = 2 %), >= 0: with `frequencies_hz` one value or two; for `\"modal\"` one value for "
        "all modes or one per mode.", None, units="—", type_text="number or list")

    @model_validator(mode="after")
    def _rayleigh(self):
        if self.ratio is not None and any(r < 0 for r in (self.ratio if isinstance(self.ratio, list) else [self.ratio])):
            raise KeyedError("ratio", f"must not be negative, got {self.ratio!r}")
        if self.type == "rayleigh":
            coeff = self.alpha is not None or self.beta is not None
            if self.frequencies_hz is not None and coeff:
                raise KeyedError("", "give either alpha/beta or frequencies_hz with ratio, not both")
            if self.frequencies_hz is None and not coeff:
                raise KeyedError("", "Rayleigh damping needs alpha and/or beta, or frequencies_hz and ratio")
            if self.frequencies_hz is not None:
                f1, f2 = self.frequencies_hz
                if not (f1 > 0 and f2 > 0 and f1 != f2):
                    raise KeyedError("frequencies_hz", f"must be two distinct positive frequencies, "
                                                       f"got {self.frequencies_hz!r}")
                if self.ratio is None:
                    raise KeyedError("ratio", "Rayleigh damping from two frequencies needs 'ratio'")
                if isinstance(self.ratio, list) and len(self.ratio) > 2:
                    raise KeyedError("ratio", f"give one ratio or two (one per frequency), got {self.ratio!r}")
        if self.type == "modal" and self.ratio is None:
            raise KeyedError("ratio", "modal damping needs 'ratio' (one value or one per mode)")
        return self


# ------------------------------------------------------------------------ terrain
class Obstacle(Table):
    """``terrain.obstacles`` entries: one bump of a sequence."""

    profile: Literal["sine", "haversine", "trapezoid"] = _field(
        "`\"sine\"`, `\"haversine\"` or `\"trapezoid\"`.", "haversine")
    height: float = _field("Peak height H; negative for a pothole.", units="m")
    length: float = _field("Footprint length L, > 0.", units="m", gt=0)
    at: float = _field("Ground distance s at which the obstacle begins.", 0.0, units="m")
    ramp: float | None = _field("Trapezoid: length of the rise and of the fall, in (0, L/2].", None, units="m",
                                default_text="L/4")
    rounding: float = _field("Trapezoid: corner blend length as a fraction of `ramp`, in (0, 0.5].", 0.1, units="—")

    @model_validator(mode="after")
    def _trapezoid(self):
        _check_trapezoid(self.profile, self.length, self.ramp, self.rounding)
        return self


def _check_trapezoid(profile, length, ramp, rounding) -> None:
    if profile != "trapezoid":
        return
    r = 0.25 * length if ramp is None else ramp
    if not 0.0 < r <= 0.5 * length:
        raise KeyedError("ramp", f"trapezoid ramp must be in (0, length/2] = (0, {0.5 * length}], got {r}")
    if not 0.0 < rounding <= 0.5:
        raise KeyedError("rounding", f"trapezoid rounding must be in (0, 0.5], got {rounding}")


class TerrainProfile(Table):
    """``[terrain.left]``, ``[terrain.right]``: a profile under one track."""

    profile: str | None = _field(
        "`\"flat\"`, `\"sine\"` (half-sine bump `H sin(pi u / L)`), `\"haversine\"` (`H/2 (1 - cos(2 pi u / L))`), "
        "`\"trapezoid\"` (ramps with smoothed corners) or `\"table\"` (a CSV file); `[terrain]` only: "
        "`\"iso8608\"` (an ISO 8608 random course, both tracks) or `\"rms\"` (a random course of given RMS height).",
        None, type_text="string",
        default_text="`\"haversine\"` when a bump key (`height`, `length`, `at`, `ramp`, `rounding`, `file`) is "
                     "given, else `\"flat\"`")
    height: float | None = _field("Peak height H; negative for a pothole.", None, units="m",
                                  default_text="— (required for bumps)")
    length: float | None = _field("Footprint length L, > 0; a random course: its length (from s = 0).", None,
                                  units="m", gt=0, default_text="— (required for bumps); 500 for a random course")
    at: float | None = _field("Ground distance s at which the obstacle begins.", None, units="m", default_text="0")
    ramp: float | None = _field("Trapezoid: length of the rise and of the fall, in (0, L/2].", None, units="m",
                                default_text="L/4")
    rounding: float | None = _field("Trapezoid: corner blend length as a fraction of `ramp`, in (0, 0.5].", None,
                                    units="—", default_text="0.1")
    file: str | None = _field(
        "`profile = \"table\"`: CSV with header `distance,height` (m), distance strictly increasing, at least 2 rows; "
        "`#` lines skipped; a C2 clamped cubic spline through the points, flat beyond the table's ends. Errors name "
        "the file and line.", None)
    obstacles: list[Obstacle] | None = _field(
        "Several obstacles `[{profile = \"haversine\", height = 0.05, length = 0.5, at = 0.0}, ...]` (keys "
        "`profile height length at ramp rounding`, see *Obstacles* below); footprints must not overlap (touching "
        "is allowed). Replaces the single-obstacle keys.", None, type_text="array of tables", min_length=1)

    @model_validator(mode="after")
    def _profile(self):
        return _check_profile(self)


def _check_profile(self: "TerrainProfile") -> "TerrainProfile":
    """Defaults and checks of one track's profile (shared by [terrain], [terrain.left], [terrain.right])."""
    if self.obstacles is not None:
        single = sorted(k for k in self.model_fields_set if k != "obstacles" and k in TerrainProfile.model_fields)
        if single:
            raise KeyedError(single[0], "give either 'obstacles' or the keys of a single obstacle, not both")
        _check_overlap(self.obstacles)
        return self
    if self.profile is None:
        self.profile = "haversine" if any(self.given(k) for k in OBSTACLE_SHAPE_KEYS) else "flat"
    if self.profile not in TERRAIN_PROFILES:
        raise KeyedError("profile", _one_of(self.profile, TERRAIN_PROFILES))
    if self.profile == "table":
        if self.file is None:
            raise KeyedError("file", "profile = \"table\" needs file = \"profile.csv\"")
    elif self.file is not None:
        raise KeyedError("file", f"a profile file needs profile = \"table\", got profile = '{self.profile}'")
    if self.profile in OBSTACLE_PROFILES:
        for key in ("height", "length"):
            if getattr(self, key) is None:
                raise KeyedError(key, f"profile '{self.profile}' needs '{key}'")
        self.at = 0.0 if self.at is None else self.at
        self.rounding = 0.1 if self.rounding is None else self.rounding
        _check_trapezoid(self.profile, self.length, self.ramp, self.rounding)
    return self


def _check_overlap(obstacles: list[Obstacle]) -> None:
    order = sorted(range(len(obstacles)), key=lambda i: obstacles[i].at)
    for a, b in zip(order[:-1], order[1:]):
        end_a = obstacles[a].at + obstacles[a].length
        if obstacles[b].at < end_a - 1e-12 * max(1.0, abs(end_a)):
            raise KeyedError("obstacles", f"obstacles {a} and {b} overlap: [{obstacles[a].at:g}, {end_a:g}) and "
                                          f"[{obstacles[b].at:g}, {obstacles[b].at + obstacles[b].length:g})")


class Terrain(TerrainProfile):
    """``[terrain]`` (transient): the ground under ``driven = "terrain"`` supports."""

    wheel_radius: float | None = _field(
        "The driven supports follow the path of a rigid wheel of this radius rolling on the profile (its lowest "
        "point, so flat ground stays at 0) instead of the profile itself: the road-wheel envelope. The "
        "compliance between this point and the wheel hub is the tyre/pad spring.", None, units="m", gt=0)
    track_bridging: float | None = _field(
        "Track band: the profile is first averaged over this length (a fixed footprint of the track under the "
        "wheel), then the wheel rolls on it.", None, units="m", gt=0)

    start: float = _field("Distance of the front-most driven support before s = 0 at t = 0.", 1.5, units="m")
    tracks: Literal["both", "left", "right"] = _field(
        "The profile above runs under `\"both\"` tracks, or only the `\"left\"` (y >= 0) or `\"right\"` one (the "
        "other is flat).", "both")
    left: TerrainProfile | None = _field("A separate profile for the left track (y >= 0), with the keys above "
                                         "(`profile`, `height`, ..., `obstacles`); overrides the common profile.",
                                         None, type_text="table")
    right: TerrainProfile | None = _field("As `left`, for the right track (y < 0).", None, type_text="table")
    name: str | None = _field("A label for the terrain.", None)
    gd_n0: float | None = _field(
        "`profile = \"iso8608\"`: displacement PSD Gd(n0) at n0 = 0.1 cycles/m instead of `class`, > 0.", None,
        units="m^3", gt=0, default_text="the mean of `class`")
    rms: float | None = _field(
        "`profile = \"rms\"`: RMS height of the course over the band `n_min`..`n_max` (the ISO 8608 spectrum shape "
        "scaled to it; with the default band, the US Army ride-course RMS: wavelengths above 10 ft removed), > 0.",
        None, units="m", gt=0)
    waviness: float | None = _field("Random course: waviness w of Gd(n) = Gd(n0) (n/n0)^-w, > 0.", None, units="—",
                                    gt=0, default_text="2")
    n_min: float | None = _field("Random course: lowest spatial frequency, > 0.", None, units="cycles/m", gt=0,
                                 default_text="0.05 (off-road limit) for iso8608, 1/(10 ft) = 0.328 for rms")
    n_max: float | None = _field("Random course: highest spatial frequency, > `n_min`, below 1/(2 `dx`).", None,
                                 units="cycles/m", gt=0, default_text="2.83")
    seed: int | None = _field("Random course: seed of the generator (the same seed gives the same course on any "
                              "machine), >= 0.", None, ge=0, default_text="0")
    coherence: Literal["model", "independent", "identical"] | None = _field(
        "Random course: left/right coherence. `\"model\"`: gamma(n) = [1 + (2 pi n b / omega_p)^w]^-p with the "
        "per-class (omega_p, p) of Project Chrono's RandomSurfaceTerrain (A-E; rougher classes: independent), "
        "b = `track_width`; `\"independent\"` or `\"identical\"` tracks.", None, type_text="string",
        default_text="`\"model\"`")
    track_width: float | None = _field("Random course: lateral distance between the two tracks (`coherence = "
                                       "\"model\"`, classes A-E), > 0.", None, units="m", gt=0)
    dx: float | None = _field("Random course: sample spacing (a C2 cubic spline through the samples), > 0.", None,
                              units="m", gt=0, default_text="0.02")
    fade: float | None = _field("Random course: the heights fade in over the first and out over the last `fade` "
                                "metres (C2), so the course joins level ground; >= 0, < `length`/2.", None,
                                units="m", ge=0, default_text="5")
    # the key `class` is a Python keyword: declared through the class namespace
    __annotations__["class"] = 'Literal["A", "B", "C", "D", "E", "F", "G", "H"] | None'
    locals()["class"] = _field(
        "`profile = \"iso8608\"`: ISO 8608 road class `\"A\"` .. `\"H\"`, Gd(n0) = 16, 64, 256, 1024, 4096, 16384, "
        "65536, 262144 x 10^-6 m^3 (each class spans a factor 4).", None, type_text="string")

    @model_validator(mode="after")
    def _profile(self):
        given_random = [k for k in RANDOM_COURSE_KEYS if self.given(k)]
        if self.profile not in RANDOM_TERRAIN_PROFILES:
            if given_random:
                raise KeyedError(given_random[0], "applies to a random course (profile = \"iso8608\" or \"rms\") only")
            return _check_profile(self)
        for key in ("left", "right", "obstacles", "height", "at", "ramp", "rounding", "file", "tracks"):
            if self.given(key) and not (key == "tracks" and self.tracks == "both"):
                raise KeyedError(key, f"does not apply to profile = '{self.profile}' (a random course under both "
                                      "tracks)")
        iso_class = getattr(self, "class")
        if self.profile == "iso8608":
            if self.rms is not None:
                raise KeyedError("rms", "applies to profile = \"rms\"; iso8608 takes 'class' or 'gd_n0'")
            if (iso_class is None) == (self.gd_n0 is None):
                raise KeyedError("class", "profile = \"iso8608\" needs either 'class' (\"A\" .. \"H\") or "
                                          "'gd_n0', not both")
            default_n_min = 0.05
        else:
            for key in ("class", "gd_n0"):
                if self.given(key):
                    raise KeyedError(key, "applies to profile = \"iso8608\"; profile = \"rms\" takes 'rms'")
            if self.rms is None:
                raise KeyedError("rms", "profile = \"rms\" needs 'rms' (m)")
            default_n_min = 1.0 / 3.048
        self.length = 500.0 if self.length is None else self.length
        self.waviness = 2.0 if self.waviness is None else self.waviness
        self.n_min = default_n_min if self.n_min is None else self.n_min
        self.n_max = 2.83 if self.n_max is None else self.n_max
        self.seed = 0 if self.seed is None else self.seed
        self.coherence = "model" if self.coherence is None else self.coherence
        self.dx = 0.02 if self.dx is None else self.dx
        self.fade = 5.0 if self.fade is None else self.fade
        if not self.n_min < self.n_max:
            raise KeyedError("n_max", f"must be greater than n_min = {self.n_min:g}, got {self.n_max:g}")
        if not self.n_max < 0.5 / self.dx:
            raise KeyedError("dx", f"must be below 1/(2 n_max) = {0.5 / self.n_max:g} m, got {self.dx:g}")
        if not 2.0 * self.fade < self.length:
            raise KeyedError("fade", f"must be less than half the course length {self.length:g} m, got {self.fade:g}")
        if not self.length / self.dx >= 16:
            raise KeyedError("length", f"gives fewer than 16 samples of dx = {self.dx:g} m")
        if self.coherence == "model" and self.track_width is None and self.profile == "iso8608" and (
                iso_class or _iso_class_of(self.gd_n0)) in "ABCDE":
            raise KeyedError("track_width", "coherence = \"model\" needs track_width (lateral distance between the "
                                            "tracks, m)")
        return self


def _iso_class_of(gd_n0: float) -> str:
    """ISO 8608 class whose range (its mean times 2^-1 .. 2^+1, means 16e-6 * 4^k m^3) holds ``gd_n0``."""
    k = math.floor(math.log(gd_n0 / 32e-6) / math.log(4.0)) + 1
    return "ABCDEFGH"[min(max(k, 0), 7)]


class Motion(Table):
    """``[motion]`` (transient)"""

    speed_kmh: float = _field("Constant forward speed (+x), > 0. Needed when a support is `driven`.", units="km/h",
                              gt=0)


class Probe(Table):
    """``[[probes]]`` (transient)"""

    name: str = _field("Column prefix; unique.")
    nodes: str | None = _field("A node set; with several nodes the one nearest their centroid is used.", None)
    node: int | None = _field("A mesh node id (1-based).", None, ge=1)
    at: Vec3 | None = _field("A point; the nearest mesh node is used.", None, units="m", type_text="[x, y, z]")
    signals: StrOrStrings | None = _field("Accepted for forward compatibility; currently every probe records all 18 "
                                          "columns.", None, type_text="string or list")

    @model_validator(mode="after")
    def _one_place(self):
        if sum(self.given(k) for k in ("nodes", "node", "at")) != 1:
            raise KeyedError("", "give exactly one of nodes = \"SET\", node = ID or at = [x, y, z]")
        return self


class Ride(Table):
    """``[ride]`` (transient)"""

    bounce: str | None = _field("Probe name whose `az` is the bounce signal.", None)
    cg: str | None = _field("Probe name whose `ary` / `arx` are pitch / roll (weighting We).", None,
                            default_text="`bounce`")
    seat: str | None = _field("Probe name whose `az` is the seat signal.", None)
    weighting: Literal["k", "d", "b", "c", "e", "f", "j"] = _field(
        "ISO 2631-1 frequency weighting of the translations: `\"k\"` (Wk, vertical), `\"d\"`, `\"b\"`, `\"c\"`, "
        "`\"e\"`, `\"f\"`, `\"j\"`.", "k")

    @model_validator(mode="after")
    def _signals(self):
        if self.cg is None:
            self.cg = self.bounce
        if self.bounce is None and self.cg is None and self.seat is None:
            raise KeyedError("", "give at least one of bounce, cg or seat (probe names)")
        return self


class Crew(Table):
    """``[[crew]]`` (transient): a seated crew member on a floor node"""

    name: str = _field("Station name (column prefix `crew_<name>`).")
    nodes: str = _field("Node set of the floor point (one node; with several, the one nearest their centroid).")
    mass: float = _field("Seat + occupant mass on the seat spring, > 0.", 100.0, units="kg", gt=0)
    stiffness: float = _field("Seat cushion rate, > 0.", 25e3, units="N/m", gt=0)
    damping: float = _field("Seat cushion damping, >= 0.", 100.0, units="N s/m", ge=0)
    weighting: Literal["k", "d", "b", "c", "e", "f", "j"] = _field("ISO 2631-1 weighting of the seat acceleration.",
                                                                   "k")
    skip: float = _field("Settling time left out of the comfort metrics.", 0.0, units="s", ge=0)


class Shock(Table):
    """``[shock]`` (transient): shock response spectra of probe accelerations"""

    probes: list[str] = _field("Probe names.")
    q: float = _field("Amplification factor Q of the SDOF oscillators (damping ratio 1/(2Q)), > 0.", 10.0, gt=0)
    fraction: int = _field("Frequencies every 1/`fraction` octave.", 12, ge=1)
    f_min: float = _field("Lowest frequency, > 0.", 1.0, units="Hz", gt=0)
    f_max: float | None = _field("Highest frequency; capped at min(1/(10 dt), highest mode kept).", None, units="Hz",
                                 gt=0, default_text="the cap")


class Output(Table):
    """``[output]``"""

    folder: str | None = _field("Output folder, relative to the case file. `--out DIR` on the command line "
                                "overrides it.", None,
                                default_text="`results/<case file stem>/` (relative to the current folder)")
    vtk: bool = _field("Write VTU/PVD files.", True)
    plots: bool = _field("Write PNG plots (transient).", True)
    mode_scale: float = _field("Mode animations: largest displacement as a fraction of the model's largest "
                               "dimension, > 0.", 0.05, units="—", gt=0)
    frames_per_cycle: int = _field("Mode animations: frames per cycle, >= 1.", 12, ge=1)
    animate: bool = _field("Modal: also write the mode animation `modes_anim.exo` (one ExodusII file; ParaView "
                           "plays mode m over the times m-1 to m). `hullvib animate RESULTS` writes it later "
                           "from the results folder.", False)
    lowpass_hz: float = _field("Transient: the probe peaks are also given after this zero-phase Butterworth "
                               "low-pass (4th order, run forward and backward).", 30.0, units="Hz", gt=0)


# ------------------------------------------------------------------------ the case
class CaseFile(Table):
    """A whole case (after includes are merged)."""

    title: str | None = _field("Title printed by the CLI and written into `summary.json`.", None,
                               default_text="file name without `.toml`")
    include: StrOrStrings | None = _field(
        "Case files merged *before* this one (shared model definitions). The including file's tables override "
        "included ones key by key; arrays of tables (`[[beams]]` ...) are concatenated. A missing file or an "
        "include cycle is an error.", None, type_text="string or list of strings")
    mesh: MeshTable = _field("The mesh.", type_text="table")
    materials: dict[str, Material] = _field("One table per material.", {}, type_text="tables")
    beams: list[Beam] = _field("Beams.", [], type_text="array of tables")
    shells: list[Shell] = _field("Shells.", [], type_text="array of tables")
    springs: list[Spring] = _field("Springs.", [], type_text="array of tables")
    dampers: list[Damper] = _field("Dampers.", [], type_text="array of tables")
    masses: list[Mass] = _field("Lumped masses.", [], type_text="array of tables")
    rigid_links: list[RigidLink] = _field("RBE2 links.", [], type_text="array of tables")
    distributing_links: list[DistributingLink] = _field("RBE3 links.", [], type_text="array of tables")
    supports: list[Support] = _field("Supports.", [], type_text="array of tables")
    loads: list[Load] = _field("Loads.", [], type_text="array of tables")
    analysis: Analysis = _field("The analysis.", type_text="table")
    damping: Damping = _field("Damping (transient).", Damping(), type_text="table")
    terrain: Terrain = _field("Ground profile (transient).", Terrain(), type_text="table")
    motion: Motion | None = _field("Vehicle speed (transient).", None, type_text="table")
    probes: list[Probe] = _field("Probes (transient).", [], type_text="array of tables")
    ride: Ride | None = _field("Ride-comfort metrics (transient).", None, type_text="table")
    crew: list[Crew] = _field("Crew stations (transient).", [], type_text="array of tables")
    shock: Shock | None = _field("Shock response spectra (transient).", None, type_text="table")
    output: Output = _field("Output options.", Output(), type_text="table")

    @model_validator(mode="after")
    def _cross_references(self):
        for group in ("beams", "shells"):
            for i, entry in enumerate(getattr(self, group)):
                if entry.material not in self.materials:
                    raise KeyedError(f"{group}[{i}].material", f"material '{entry.material}' is not defined"
                                                               f"{suggest(entry.material, self.materials)}")
        names = set()
        for i, p in enumerate(self.probes):
            if p.name in names:
                raise KeyedError(f"probes[{i}].name", f"probe name '{p.name}' is used twice")
            names.add(p.name)
        if self.shock is not None:
            for i, probe in enumerate(self.shock.probes):
                if probe not in names:
                    raise KeyedError(f"shock.probes[{i}]", f"probe '{probe}' is not a [[probes]] name"
                                                           f"{suggest(probe, names)}")
        crew_names = set()
        for i, c in enumerate(self.crew):
            if c.name in crew_names:
                raise KeyedError(f"crew[{i}].name", f"crew station '{c.name}' is used twice")
            crew_names.add(c.name)
        if self.analysis.method == "craig-bampton" and not any(e.law is not None for e in self.springs + self.dampers):
            raise KeyedError("analysis.method", "craig-bampton reduces the structure around nonlinear springs/"
                                                "dampers; this model has none (use method = \"modal\")")
        if self.ride is not None:
            for key in ("bounce", "cg", "seat"):
                probe = getattr(self.ride, key)
                if probe is not None and probe not in names:
                    raise KeyedError(f"ride.{key}", f"probe '{probe}' is not a [[probes]] name{suggest(probe, names)}")
        if self.analysis.type == "transient":
            if not self.probes:
                raise KeyedError("probes", "a transient analysis needs at least one [[probes]] entry")
            if self.motion is None and any(s.driven for s in self.supports):
                raise KeyedError("motion", "driven supports need [motion] speed_kmh = ...")
            if self.damping.type == "modal" and self.analysis.method != "modal":
                raise KeyedError("damping.type", "modal damping applies to method = \"modal\" only; use rayleigh "
                                                 "for the direct method")
            if self.analysis.method == "modal" and any(e.law is not None for e in self.springs + self.dampers):
                raise KeyedError("analysis.method", "the model has nonlinear springs/dampers: use method = \"direct\"")
        return self


# ------------------------------------------------------------------------ validation
def _key_of(loc) -> str:
    parts: list[str] = []
    for item in loc:
        if isinstance(item, int) and parts:
            parts[-1] += f"[{item}]"
        elif isinstance(item, str) and item.startswith("type="):
            continue  # the tag of a law union, not a key
        else:
            parts.append(str(item))
    return ".".join(parts)


def _join(base: str, rel: str) -> str:
    return f"{base}.{rel}" if base and rel else (base or rel)


def _limit(ctx: dict, value) -> str:
    if "gt" in ctx:
        return "must be positive" if ctx["gt"] == 0 else f"must be greater than {ctx['gt']}"
    if "ge" in ctx:
        return "must not be negative" if ctx["ge"] == 0 else f"must be at least {ctx['ge']}"
    if "lt" in ctx:
        return f"must be less than {ctx['lt']}"
    return f"must be at most {ctx['le']}"


_TYPE_WORDS = {"float_type": "a number", "float_parsing": "a number", "int_type": "an integer",
               "int_parsing": "an integer", "int_from_float": "an integer", "string_type": "a string",
               "bool_type": "true or false", "bool_parsing": "true or false", "list_type": "a list",
               "model_type": "a table", "model_attributes_type": "a table", "dict_type": "a table",
               "literal_error": None, "finite_number": "a finite number"}


def _error_line(err: dict, top_level: bool) -> tuple[str, str]:
    """(key, message) of one pydantic error, in the words of the case-file documentation."""
    kind, loc, value, ctx = err["type"], err["loc"], err.get("input"), err.get("ctx") or {}
    key = _key_of(loc)
    if kind == "value_error" and isinstance(ctx.get("error"), KeyedError):
        exc = ctx["error"]
        return _join(key, exc.key), exc.message
    if kind in ("value_error", "assertion_error"):
        return key, str(ctx.get("error", err["msg"]))
    if kind == "missing":
        table = len(loc) == 1 and top_level and loc[0] in ("mesh", "analysis")
        return key, "required table is missing" if table else "required key is missing"
    if kind == "literal_error":
        allowed = re.findall(r"'([^']*)'", ctx.get("expected", ""))
        return key, _one_of(value, allowed)
    if kind in ("union_tag_invalid", "union_tag_not_found"):
        if not isinstance(value, dict):
            return key, f"must be a table like {{type = \"...\", ...}}, got {value!r}"
        allowed = re.findall(r"'type=([^']*)'", ctx.get("expected_tags", ""))
        if kind == "union_tag_not_found" or "type" not in value:
            return f"{key}.type", "required key is missing"
        return f"{key}.type", _one_of(value.get("type"), allowed)
    if kind in ("greater_than", "greater_than_equal", "less_than", "less_than_equal"):
        return key, f"{_limit(ctx, value)}, got {value!r}"
    if kind in ("too_short", "too_long"):
        n = ctx.get("min_length") if kind == "too_short" else ctx.get("max_length")
        word = "at least" if kind == "too_short" else "at most"
        return key, f"must have {word} {n} entries, got {value!r}"
    if kind in _TYPE_WORDS:
        return key, f"must be {_TYPE_WORDS[kind]}, got {value!r}"
    return key, err["msg"]


def validate_case(data: dict) -> dict:
    """The case dict validated against :class:`CaseFile`, with every plain default filled in.

    Raises :class:`SchemaError` (the first violation, key as written in the file).
    """
    try:
        model = CaseFile.model_validate(data)
    except ValidationError as exc:
        key, message = _error_line(exc.errors()[0], top_level=True)
        raise SchemaError(key or "case", message) from None
    return model.model_dump(exclude_none=True)


def validate_table(model: type[BaseModel], data: dict) -> BaseModel:
    """``data`` validated against ``model`` (any :class:`Table`, e.g. a study file's), the first violation
    raised as :class:`SchemaError` in the words of :func:`validate_case`."""
    try:
        return model.model_validate(data)
    except ValidationError as exc:
        key, message = _error_line(exc.errors()[0], top_level=False)
        raise SchemaError(key or "file", message) from None


def table_keys() -> dict[str, list[str]]:
    """Dotted table path -> its keys, for every table of the schema (documentation checks)."""
    return {title: list(model.model_fields) for title, model, _ in _doc_tables()}


# ------------------------------------------------------------------------ exports
def json_schema() -> dict:
    """JSON Schema of a case file (pydantic's draft 2020-12 output)."""
    schema = CaseFile.model_json_schema()
    schema["$schema"] = "https://json-schema.org/draft/2020-12/schema"
    schema["title"] = "hullvib case file"
    return schema


def _doc_tables():
    """(marker name, model, heading) of every table documented in docs/case-files.md, in order."""
    return [
        ("top", CaseFile, "Top level"), ("mesh", MeshTable, "`[mesh]`"), ("materials", Material, "`[materials.NAME]`"),
        ("beams", Beam, "`[[beams]]`"), ("beams.section", Section, "Section"), ("shells", Shell, "`[[shells]]`"),
        ("springs", Spring, "`[[springs]]`"),
        ("springs.law.table", TableSpringLaw, "law table"), ("springs.law.polynomial", PolynomialSpringLaw, "law"),
        ("springs.law.hydrogas", HydrogasSpringLaw, "law"), ("springs.law.linear", LinearSpringLaw, "law"),
        ("springs.law.contact", ContactSpringLaw, "law"), ("springs.law.stops", StopsSpringLaw, "law"),
        ("dampers", Damper, "`[[dampers]]`"), ("dampers.law.linear", LinearDamperLaw, "law"),
        ("dampers.law.quadratic", QuadraticDamperLaw, "law"),
        ("dampers.law.bilinear", BilinearDamperLaw, "law"), ("dampers.law.blow_off", BlowOffDamperLaw, "law"),
        ("masses", Mass, "`[[masses]]`"),
        ("rigid_links", RigidLink, "`[[rigid_links]]`"), ("distributing_links", DistributingLink, "`[[distributing_links]]`"),
        ("supports", Support, "`[[supports]]`"), ("loads", Load, "`[[loads]]`"), ("analysis", Analysis, "`[analysis]`"),
        ("damping", Damping, "`[damping]`"), ("terrain", Terrain, "`[terrain]`"),
        ("terrain.obstacles", Obstacle, "obstacles"), ("motion", Motion, "`[motion]`"), ("probes", Probe, "`[[probes]]`"),
        ("ride", Ride, "`[ride]`"), ("crew", Crew, "`[[crew]]`"), ("shock", Shock, "`[shock]`"),
        ("output", Output, "`[output]`"),
    ]


def _type_text(info) -> str:
    extra = info.json_schema_extra or {}
    if "x-type-text" in extra:
        return extra["x-type-text"]
    ann = info.annotation
    args = [a for a in get_args(ann) if a is not type(None)]
    base = args[0] if get_origin(ann) in (Union, types.UnionType) else ann
    if get_origin(base) is Literal:
        return "string"
    if get_origin(base) is list or base is list:
        return "list of numbers"
    return {float: "number", int: "integer", str: "string", bool: "bool"}.get(base, "value")


def _default_text(info, analysis: bool) -> str:
    extra = info.json_schema_extra or {}
    if "x-default-text" in extra:
        return extra["x-default-text"]
    by_type = extra.get("x-defaults-by-analysis-type")
    if by_type:
        return ", ".join(f"{_literal(v)} ({k})" for k, v in by_type.items())
    if info.is_required():
        return "— (**required**)"
    if info.default is None or isinstance(info.default, (BaseModel, dict, list)):
        return "—"
    return _literal(info.default)


def _literal(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return f"`\"{v}\"`"
    return f"{v:g}" if isinstance(v, float) else str(v)


def markdown_table(model: type[BaseModel], skip: tuple[str, ...] = ()) -> str:
    """The key table of one schema table: key, type, default, units, meaning."""
    rows = ["| key | type | default | units | meaning |", "| --- | --- | --- | --- | --- |"]
    for name, info in model.model_fields.items():
        if name in skip:
            continue
        extra = info.json_schema_extra or {}
        rows.append(f"| `{name}` | {_type_text(info)} | {_default_text(info, model is Analysis)} | "
                    f"{extra.get('units', '—')} | {info.description} |")
    return "\n".join(rows)


_TOP_SKIP = tuple(k for k in CaseFile.model_fields if k not in ("title", "include"))


def _table_markdown(name: str, model) -> str:
    return markdown_table(model, _TOP_SKIP if model is CaseFile else ())


def markdown_tables() -> str:
    """Every key table, each under its marker name (for reading the whole schema at once)."""
    return "\n\n".join(f"### {name}\n\n{_table_markdown(name, model)}" for name, model, _ in _doc_tables())


_MARKER = re.compile(r"(<!-- schema: (?P<name>[\w.]+) -->\n)(?P<body>(?:(?!<!-- schema: ).)*?)(<!-- /schema -->)",
                     re.S)


def render_docs(text: str) -> str:
    """``text`` with the table between each ``<!-- schema: NAME -->`` / ``<!-- /schema -->`` pair regenerated."""
    models = {name: model for name, model, _ in _doc_tables()}

    def fill(m):
        name = m.group("name")
        if name not in models:
            raise KeyError(f"unknown schema table '{name}' in a docs marker")
        return m.group(1) + _table_markdown(name, models[name]) + "\n" + m.group(4)
    return _MARKER.sub(fill, text)


def documented_tables(text: str) -> list[str]:
    """Names of the schema tables that ``text`` has markers for."""
    return [m.group("name") for m in _MARKER.finditer(text)]


def update_docs(path: str) -> bool:
    """Regenerate the marked tables of a Markdown file in place; True if it changed."""
    with open(path, encoding="utf-8") as fh:
        old = fh.read()
    new = render_docs(old)
    if new != old:
        with open(path, "w", encoding="utf-8") as fh:
            fh.write(new)
    return new != old


def main(argv: list[str] | None = None) -> int:
    import argparse

    p = argparse.ArgumentParser(prog="python -m hullvib.schema", description="Export the case-file schema.")
    g = p.add_mutually_exclusive_group()
    g.add_argument("--json", action="store_true", help="JSON Schema (default)")
    g.add_argument("--markdown", action="store_true", help="every key table as Markdown")
    g.add_argument("--update-docs", metavar="FILE", help="regenerate the marked tables of FILE in place")
    args = p.parse_args(argv)
    if args.update_docs:
        changed = update_docs(args.update_docs)
        print(f"{args.update_docs}: {'updated' if changed else 'up to date'}")
    elif args.markdown:
        print(markdown_tables())
    else:
        print(json.dumps(json_schema(), indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
