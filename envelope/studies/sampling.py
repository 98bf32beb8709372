"""The parameters a population varies, their distributions, and the design that draws them.

A ``--vary PATH=DIST[@SOURCE]`` names a config path (the grammar of ``envelope sweep``,
:mod:`envelope.config.overrides`) and a distribution of one random number per sample:

- ``normal:SD``: the config value plus a normal offset of standard deviation SD, in the
  key's unit (``normal:0.5mm``; the unit may be left out); ``normal:0.2rel`` or
  ``normal:20%``: the value times a normal factor of mean 1 and that SD;
- ``lognormal:CV``: the value times a lognormal factor of mean 1 and coefficient of
  variation CV (``lognormal:0.25``, ``lognormal:25%``): always relative, never negative;
- ``uniform:LO,HI``: a value drawn uniformly between LO and HI in the key's unit, or
  ``uniform:0.8,1.2rel``: the value times a uniform factor.

A slope (a key named ``*slope*``: a tangent dz/dx, e.g. ``joint.profile_slope[2]``, the
eminence at rest) may be given in degrees of its angle: ``normal:7deg`` adds a normal angle to
``atan(slope)``, ``uniform:30,50deg`` draws the angle. ``@SOURCE`` is the reference the
spread comes from, kept in the outputs.

A path that addresses both sides of a muscle or ligament (a name without its side, or
``all``) is one factor for both sides with ``paired_sides``, else one factor per side (left
and right drawn independently). Designs (:class:`Design`): a Latin hypercube of ``n``
samples, or Saltelli's design for Sobol' indices (``n = N (k + 2)`` samples from a
scrambled Sobol' sequence, ``N`` a power of two, ``k`` factors; rows in blocks of ``k + 2``:
A, AB_1 ... AB_k, B, as SALib lays them out). Same seed, same samples.
"""

from __future__ import annotations

import copy
import math
import re
from dataclasses import dataclass
from enum import Enum

import numpy as np
from scipy.special import ndtri  # the standard normal's quantile (scipy.stats' norm.ppf)

from ..config import overrides
from ..config.loader import parse_config
from ..config.parameters import JawConfig
from ..config.schema import MUSCLE_GROUPS, ConfigError

#: unit numbers are kept this far inside (0, 1), so that a normal's quantile stays finite
#: (8 standard deviations: a Sobol' point can be 0)
U_MARGIN = 1e-15


class SamplingError(ValueError):
    """A ``--vary`` that cannot be read, or samples that make an invalid config."""


class Kind(str, Enum):
    NORMAL = "normal"
    LOGNORMAL = "lognormal"
    UNIFORM = "uniform"


class Design(str, Enum):
    """How the samples are drawn: ``lhs`` (Latin hypercube; rank correlations) or
    ``saltelli`` (Sobol' indices, first order and total)."""

    LHS = "lhs"
    SALTELLI = "saltelli"


class Mode(str, Enum):
    """What the drawn number does to the config value."""

    SCALE = "scale"  # multiplies it (relative distributions)
    SHIFT = "shift"  # is added to it (absolute normal)
    SET = "set"  # replaces it (absolute uniform)


@dataclass(frozen=True)
class Distribution:
    """One random number per sample: ``params`` are (SD,), (CV,) or (LO, HI) of ``kind``;
    ``relative``: a factor of the config value; ``degrees``: an angle [deg] of a slope."""

    kind: Kind
    params: tuple[float, ...]
    relative: bool = False
    degrees: bool = False

    @property
    def mode(self) -> Mode:
        if self.relative:
            return Mode.SCALE
        return Mode.SHIFT if self.kind is Kind.NORMAL else Mode.SET

    def quantile(self, u: np.ndarray) -> np.ndarray:
        """The drawn numbers for unit numbers ``u`` in (0, 1): factors, offsets or values."""
        u = np.clip(np.asarray(u, dtype=float), U_MARGIN, 1.0 - U_MARGIN)
        if self.kind is Kind.UNIFORM:
            low, high = self.params
            return low + (high - low) * u
        if self.kind is Kind.LOGNORMAL:
            sigma = math.sqrt(math.log1p(self.params[0] ** 2))
            return np.exp(-0.5 * sigma ** 2 + sigma * ndtri(u))  # mean 1
        return (1.0 if self.relative else 0.0) + self.params[0] * ndtri(u)


@dataclass(frozen=True)
class Vary:
    """One ``--vary``: a config path, its distribution, the text given and its source."""

    path: str
    distribution: Distribution
    text: str
    source: str = ""


@dataclass(frozen=True)
class Factor:
    """One random number per sample, applied to the config paths ``targets`` (both sides, one
    side, or a path without sides); ``label`` names it in the outputs."""

    vary: Vary
    label: str
    targets: tuple[str, ...]

    @property
    def column(self) -> str:
        """The population.csv column of the drawn numbers: ``scale:LABEL`` (a factor),
        ``shift:LABEL`` or ``set:LABEL`` with the unit (``_deg``, ``_n`` of max_force)."""
        d = self.vary.distribution
        derived = _derived_unit(self.vary.path)
        unit = "_deg" if d.degrees else f"_{derived.lower()}" if derived else ""
        return f"{d.mode.value}:{self.label}{'' if d.mode is Mode.SCALE else unit}"

    def describe(self, raw: dict) -> str:
        d = self.vary.distribution
        what = overrides.describe_path(raw, self.targets[0])
        if len(self.targets) > 1:  # one side of several elements: their full names
            names = ", ".join(t.split(".")[1] for t in self.targets)
            what = f"{what.rsplit(' of ', 1)[0]} of {names}"
        how = {Mode.SCALE: "factor multiplying the config value of",
               Mode.SHIFT: "offset added to the config value of",
               Mode.SET: "value set for"}[d.mode]
        angle = " (the angle of the slope, deg)" if d.degrees else ""
        source = f"; source: {self.vary.source}" if self.vary.source else ""
        return f"{how} {what}{angle}, drawn from {self.vary.text}{source}"


_NUMBER = r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?"
_DIST = re.compile(rf"(?P<kind>\w+):(?P<args>{_NUMBER}(?:,{_NUMBER})?)(?P<unit>[A-Za-z%0-9]*)")


def _derived_unit(path: str) -> str:
    """The unit of a derived key (``max_force``: N), or ''."""
    key = path.rsplit(".", 1)[-1]
    return next((u for table in overrides.DERIVED.values()
                 for k, (_, _, u) in table.items() if k == key), "")


def _key(path: str) -> str:
    """The last key of a path without list indices (``joint.profile_slope[2]`` -> ...slope)."""
    return re.sub(r"\[\d+\]", "", path.rsplit(".", 1)[-1])


def _unit(path: str, unit: str, spec: str) -> tuple[bool, bool]:
    """(relative, degrees) of a distribution's unit suffix for ``path``."""
    key = _key(path).lower()
    if unit.lower() in ("rel", "%"):
        return True, False
    if unit.lower() == "deg" and "slope" in key:
        return False, True
    if not unit or key.endswith(f"_{unit.lower()}") or unit.lower() == _derived_unit(
            path).lower():
        return False, False
    own = (_derived_unit(path) or (key.rsplit("_", 1)[-1] if "_" in key else "")
           or "none (a pure number)")
    raise SamplingError(f"--vary {spec}: unit {unit!r}: expected rel or % (relative), deg (for "
                        f"a slope) or the unit of {path} ({own})")


def parse_distribution(text: str, path: str = "", spec: str | None = None) -> Distribution:
    """``normal:SD``, ``lognormal:CV``, ``uniform:LO,HI`` with an optional unit suffix (``rel``,
    ``%``, ``deg`` or the key's own unit) -> :class:`Distribution`; :class:`SamplingError`
    names ``spec`` and what was expected."""
    spec = spec or text
    m = _DIST.fullmatch(text.strip())
    kinds = ", ".join(f"{k.value}:{a}" for k, a in zip(Kind, ("SD", "CV", "LO,HI")))
    if not m or m["kind"] not in {k.value for k in Kind}:
        raise SamplingError(f"--vary {spec}: expected a distribution {kinds} (e.g. "
                            "lognormal:0.25, normal:2mm, uniform:0.8,1.2rel)")
    kind = Kind(m["kind"])
    params = tuple(float(x) for x in m["args"].split(","))
    relative, degrees = _unit(path, m["unit"], spec)
    if m["unit"] == "%":
        params = tuple(p / 100.0 for p in params)
    if kind is Kind.LOGNORMAL:
        relative = True  # a CV is relative by definition
    expected = 2 if kind is Kind.UNIFORM else 1
    if len(params) != expected or not all(math.isfinite(p) for p in params):
        raise SamplingError(f"--vary {spec}: {kind.value} takes {expected} finite number"
                            f"{'s' if expected > 1 else ''} ({kinds})")
    if kind is not Kind.UNIFORM and params[0] < 0:
        raise SamplingError(f"--vary {spec}: expected a spread >= 0, got {params[0]:g}")
    if kind is Kind.UNIFORM and params[0] > params[1]:
        raise SamplingError(f"--vary {spec}: expected LO <= HI, got {params[0]:g} > "
                            f"{params[1]:g}")
    if degrees and kind is Kind.UNIFORM and not all(-90 < p < 90 for p in params):
        raise SamplingError(f"--vary {spec}: a slope's angle is within (-90, 90) deg")
    distribution = Distribution(kind, params, relative, degrees)
    try:  # the draws at the design's extremes (a normal's 8 SD) must be numbers
        ends = distribution.quantile(np.array([0.0, 0.5, 1.0]))
    except OverflowError:
        ends = np.array([math.inf])
    if not np.all(np.isfinite(ends)):
        raise SamplingError(f"--vary {spec}: the spread is too large: its draws are not finite "
                            "numbers")
    return distribution


def parse_vary(text: str, raw: dict) -> Vary:
    """``PATH=DIST[@SOURCE]`` -> :class:`Vary`, the path checked against ``raw`` (unknown
    paths get the nearest valid ones)."""
    body, _, source = text.partition("@")
    path, eq, dist = body.partition("=")
    path = path.strip()
    if not eq or not path or not dist.strip():
        raise SamplingError(f"--vary {text}: expected PATH=DIST[@SOURCE] (a dotted config "
                            "path, e.g. muscles.all.max_force=lognormal:0.25)")
    try:
        overrides.describe_path(raw, path)
    except ConfigError as exc:
        raise SamplingError(f"--vary {text}: {exc}") from None
    values = overrides.values_at(raw, path)
    if not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in values):
        raise SamplingError(f"--vary {text}: {path} is {values[0]!r}, not a number; --vary "
                            "draws numbers (use sweep --set for a choice)")
    return Vary(path, parse_distribution(dist, path, text), dist.strip(), source.strip())


def _sides(raw: dict, path: str) -> dict[str, tuple[str, ...]]:
    """The one-side paths of a path that addresses both sides of named elements (by side),
    or {} when it addresses one side or has no sides."""
    top, _, rest = path.partition(".")
    items = raw.get(top)
    if not (isinstance(items, list) and "." in rest):
        return {}
    selector, key = rest.rsplit(".", 1)
    if top == "muscles" and selector in MUSCLE_GROUPS:  # a group: its side paths
        return {side: (f"{top}.{selector}_{side}.{key}",) for side in ("left", "right")} \
            if all(_addresses(raw, f"{top}.{selector}_{side}.{key}") for side in
                   ("left", "right")) else {}
    named = [x["name"] for x in items if isinstance(x, dict) and isinstance(x.get("name"), str)]
    members = [n for n in named if selector == overrides.ALL or n == selector
               or n.rpartition("_")[0] == selector]
    by_side: dict[str, list[str]] = {}
    for name in members:
        side = name.rpartition("_")[2]
        if side in ("left", "right"):
            by_side.setdefault(side, []).append(f"{top}.{name}.{key}")
    if set(by_side) != {"left", "right"}:
        return {}
    return {side: tuple(by_side[side]) for side in ("left", "right")}


def _addresses(raw: dict, path: str) -> bool:
    try:
        return bool(overrides.locations(raw, path))
    except overrides.OverrideError:
        return False


def factors(raw: dict, varies: list[Vary], paired_sides: bool) -> list[Factor]:
    """The factors of ``varies``: one per path, or one per side for a two-sided path unless
    ``paired_sides``. A path given twice, or two paths that change one value (their draws
    would compound: ``muscles.all.max_force`` and ``muscles.deep_masseter.max_force``), are
    refused."""
    seen: dict[tuple, str] = {}
    out = []
    for v in varies:
        for loc in overrides.locations(raw, v.path):
            if loc in seen:
                what = ("given twice; give each path once" if seen[loc] == v.path else
                        f"changes a value {seen[loc]} changes too ({overrides.location_path(loc)}); "
                        "their draws would compound: give each value one --vary")
                raise SamplingError(f"--vary {v.path}: {what}")
            seen[loc] = v.path
        sides = {} if paired_sides else _sides(raw, v.path)
        if sides:
            out += [Factor(v, f"{v.path}:{side}", paths) for side, paths in sides.items()]
        else:
            out.append(Factor(v, v.path, (v.path,)))
    return out


def saltelli_base(samples: int, k: int) -> int | None:
    """N of a Saltelli design of ``samples`` = N (k + 2) samples, N a power of two >= 2, or
    None when ``samples`` is not of that form."""
    n, rest = divmod(samples, k + 2)
    return n if rest == 0 and n >= 2 and n & (n - 1) == 0 else None


def unit_design(design: Design, samples: int, k: int, seed: int) -> np.ndarray:
    """(samples, k) unit numbers in (0, 1): a scrambled Latin hypercube, or Saltelli's
    blocks A, AB_1 ... AB_k, B of a scrambled Sobol' sequence of dimension 2k."""
    from scipy.stats import qmc  # scipy.stats takes half a second to import: not for every command

    if design is Design.LHS:
        return qmc.LatinHypercube(d=k, rng=np.random.default_rng(seed)).random(samples)
    n = saltelli_base(samples, k)
    if n is None:
        raise SamplingError(f"--samples {samples}: the saltelli design of {k} factor(s) takes "
                            f"N x {k + 2} samples with N a power of two (e.g. "
                            f"{', '.join(str(2 ** m * (k + 2)) for m in range(2, 6))})")
    base = qmc.Sobol(d=2 * k, rng=np.random.default_rng(seed)).random_base2(int(math.log2(n)))
    a, b = base[:, :k], base[:, k:]
    blocks = [a, *(np.where(np.arange(k) == i, b, a) for i in range(k)), b]
    return np.stack(blocks, axis=1).reshape(n * (k + 2), k)


def draw(design: Design, samples: int, distributions: list[Distribution],
         seed: int) -> np.ndarray:
    """(samples, k) drawn numbers (factors, offsets or values) of the distributions."""
    u = unit_design(design, samples, len(distributions), seed)
    return np.column_stack([d.quantile(u[:, j]) for j, d in enumerate(distributions)]) \
        if distributions else np.zeros((samples, 0))


def _apply(raw: dict, factor: Factor, x: float, source: str) -> dict:
    """``raw`` with the factor's drawn number ``x`` applied to each of its paths."""
    d = factor.vary.distribution
    for path in factor.targets:
        if d.mode is Mode.SCALE:
            raw = overrides.apply(raw, path, float(x), scale=True, source=source)
            continue
        if path == overrides.JAW_SCALE:  # derived, 1 in every config
            raw = overrides.apply(raw, path, 1.0 + x if d.mode is Mode.SHIFT else x,
                                  source=source)
            continue
        for loc, derived in overrides._lookup(raw, path):
            old = overrides._get(raw, loc)
            if derived:  # the derived value's unit (max_force: N)
                table, key = overrides.DERIVED[loc[0]][derived][1]
                old = old * raw[table][key]
            if d.degrees:
                angle = math.degrees(math.atan(old)) + x if d.mode is Mode.SHIFT else x
                new = math.tan(math.radians(angle))
            else:
                new = old + x if d.mode is Mode.SHIFT else x
            # one value at a time: each element of a named array by its full name
            one = (f"{loc[0]}.{raw[loc[0]][loc[1]]['name']}.{path.split('.', 2)[2]}"
                   if isinstance(raw[loc[0]], list) else path)
            raw = overrides.apply(raw, one, new, source=source)
    return raw


def sample_config(raw: dict, source: str, factors_: list[Factor], values: np.ndarray,
                  name: str) -> JawConfig:
    """The config of one sample: ``raw`` with each factor's drawn number applied, named
    ``name`` (``meta.name``); :class:`SamplingError` when a drawn value makes the config
    invalid, naming the factor and the key."""
    changed = copy.deepcopy(raw)
    for f, x in zip(factors_, values):
        try:
            changed = _apply(changed, f, float(x), source)
        except ConfigError as exc:
            raise SamplingError(
                f"sample {name}: --vary {f.vary.path}={f.vary.text} drew {float(x):.6g} "
                f"({f.label}), which the config refuses: {exc}. Narrow the spread, or use "
                "lognormal for a quantity that must stay positive") from None
    changed["meta"]["name"] = name
    return parse_config(changed, f"{source} [sample {name}]")
