"""One look for every figure: each muscle group's colour (left drawn solid, right dashed), the
activation panels by group, and how a figure is saved (PNG at 150 dpi and SVG with its text
kept as text)."""

from __future__ import annotations

import io
import zlib
from pathlib import Path
from typing import TYPE_CHECKING, Callable

from ..config.schema import MUSCLE_GROUPS
from ..files import write_bytes

if TYPE_CHECKING:  # matplotlib is imported where a figure is drawn (0.6 s a process)
    from matplotlib.figure import Figure


#: panel of the activation figure -> its muscles (names without a side): the config's muscle
#: groups (:data:`envelope.config.schema.MUSCLE_GROUPS`); muscles of no panel go to a panel
#: "other muscles"
PANELS: dict[str, tuple[str, ...]] = {
    "closers": MUSCLE_GROUPS["closers"],
    "lateral pterygoids": MUSCLE_GROUPS["lateral_pterygoid"],
    "suprahyoids": MUSCLE_GROUPS["suprahyoids"],
    "infrahyoids": MUSCLE_GROUPS["infrahyoids"],
}


OTHER_PANEL = "other muscles"


#: the colour of each muscle group in every figure (distinct within each panel)
GROUP_COLOURS: dict[str, str] = {
    "anterior_temporalis": "#1f77b4", "middle_temporalis": "#17becf",
    "posterior_temporalis": "#9467bd", "superficial_masseter": "#d62728",
    "deep_masseter": "#ff7f0e", "medial_pterygoid": "#2ca02c",
    "inferior_lateral_pterygoid": "#8c564b", "superior_lateral_pterygoid": "#e377c2",
    "anterior_digastric": "#9a9a00", "geniohyoid": "#7f7f7f", "anterior_mylohyoid": "#393b79",
    "posterior_mylohyoid": "#ad494a",
    "posterior_digastric": "#637939", "stylohyoid": "#8c6d31", "thyrohyoid": "#843c39",
    "sternohyoid": "#7b4173", "omohyoid": "#3182bd",
}


#: colours of groups not in :data:`GROUP_COLOURS` (by a hash of the name: stable everywhere)
SPARE_COLOURS = ("#e7ba52", "#6b6ecf", "#d6616b", "#31a354", "#636363", "#fd8d3c", "#756bb1",
                 "#969696")


SIDE_STYLES = {"left": "-", "right": "--"}


def split_name(muscle: str) -> tuple[str, str]:
    """``anterior_temporalis_left`` -> (``anterior_temporalis``, ``left``)."""
    group, side = muscle.rsplit("_", 1)
    return group, side


def muscle_words(muscle: str) -> str:
    """A muscle's name as a paper prints it: ``inferior_lateral_pterygoid_left`` ->
    ``inferior lateral pterygoid, left`` (a name without a side: its words only)."""
    group, _, side = muscle.rpartition("_")
    if group and side in ("left", "right"):
        return f"{group.replace('_', ' ')}, {side}"
    return muscle.replace("_", " ")


def muscle_colour(muscle: str) -> str:
    """The colour of a muscle (by its group) in every figure."""
    group = split_name(muscle)[0]
    return GROUP_COLOURS.get(group) or SPARE_COLOURS[zlib.crc32(group.encode())
                                                     % len(SPARE_COLOURS)]


def panel_of(muscle: str) -> str:
    """The activation figure's panel of a muscle (:data:`PANELS`, else :data:`OTHER_PANEL`)."""
    group = split_name(muscle)[0]
    return next((p for p, groups in PANELS.items() if group in groups), OTHER_PANEL)


#: what every figure is saved as, in this order: PNG at :data:`PNG_DPI` and SVG (its text kept
#: as text)
FORMATS = ("png", "svg")
PNG_DPI = 150


def save(fig: Figure, stem: Path, formats: tuple[str, ...] = FORMATS) -> list[Path]:
    """``fig`` as ``stem``.png (150 dpi) and ``stem``.svg, or in those of ``formats``
    (:func:`render`); the files written."""
    return write_rendered(stem, render(fig, formats))


def render(fig: Figure, formats: tuple[str, ...] = FORMATS) -> dict[str, bytes]:
    """``fig`` as ``{format: bytes}`` for each of ``formats`` (:data:`FORMATS`): the PNG at
    150 dpi, the SVG with its text kept as text (editable in a vector editor, and a fraction
    of the size and time of text as glyph outlines). Laid out once for both
    (:func:`lay_out`): an SVG rendered alone is the one rendered with the PNG. Every text is
    drawn as written: names and labels from a config (``jaw $^$``) are not math markup. The
    same figure gives the same bytes in every process and run: the SVG carries no date, and
    its element ids are hashes of their content (matplotlib's default ids are random)."""
    from matplotlib import rc_context
    from matplotlib.text import Text

    unknown = [f for f in formats if f not in FORMATS]
    if unknown:
        raise ValueError(f"figure formats {unknown}: expected some of {list(FORMATS)}")
    for text in fig.findobj(Text):
        text.set_parse_math(False)
    lay_out(fig)
    out = {}
    for fmt in formats:
        if fmt == "png":
            out[fmt] = _png(fig)
        else:
            buffer = io.BytesIO()
            with rc_context({"svg.fonttype": "none", "svg.hashsalt": "envelope"}):
                fig.savefig(buffer, format="svg", metadata={"Date": None})
            out[fmt] = buffer.getvalue()
    return out


#: zlib's level for the PNGs: at 3 the Posselt figure's RGB compresses in 0.07 s into 278 kB,
#: at 6 (matplotlib's) in 0.12 s into 269 kB; matplotlib's RGBA at 6: 0.17 s, 297 kB
PNG_COMPRESSION = 3


def _png(fig: Figure) -> bytes:
    """``fig``, laid out (:func:`lay_out`, which gives it its Agg canvas), at 150 dpi as PNG
    bytes: the pixels savefig draws, written as RGB where every pixel is opaque (matplotlib
    writes RGBA: a quarter more to compress, for an alpha channel of 255 everywhere), with
    the dpi and matplotlib's Software tag."""
    import matplotlib
    import numpy as np
    from PIL import Image, PngImagePlugin

    fig.savefig(io.BytesIO(), format="rgba", dpi=PNG_DPI)
    rgba = np.asarray(fig.canvas.buffer_rgba())
    image = Image.fromarray(np.ascontiguousarray(rgba[..., :3])
                            if (rgba[..., 3] == 255).all() else rgba)
    info = PngImagePlugin.PngInfo()
    info.add_text("Software", f"Matplotlib version{matplotlib.__version__}, "
                              "https://matplotlib.org/")
    buffer = io.BytesIO()
    image.save(buffer, format="png", dpi=(PNG_DPI, PNG_DPI), pnginfo=info,
               compress_level=PNG_COMPRESSION)
    return buffer.getvalue()


def lay_out(fig: Figure) -> None:
    """Place ``fig``'s axes, legends and titles by its layout engine (constrained), with the
    text measured on the renderer that then draws the 150-dpi PNG (positions are fractions of
    the figure: the same in every format), and take the engine off, so that each format is
    drawn once at those positions. savefig would lay the figure out itself by drawing it
    once unseen first, on a renderer of its own, then measure the text again to draw it (the
    two cost 5-10 % of a figure: 0.06 s of the bars figure's 0.9 s); matplotlib's
    placeholder engine ("none") would still make it draw twice."""
    from matplotlib import rc_context
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    # the figure's canvas from now on: savefig draws the PNG on this canvas's renderer,
    # which it keeps for the same size and dpi, with the text metrics measured here
    if not isinstance(fig.canvas, FigureCanvasAgg):
        FigureCanvasAgg(fig)
    engine = fig.get_layout_engine()
    if engine is not None and fig.axes:
        dpi = fig.dpi
        fig.dpi = PNG_DPI
        try:
            engine.execute(fig)
        finally:
            fig.dpi = dpi
    with rc_context({"figure.autolayout": False, "figure.constrained_layout.use": False}):
        fig.set_layout_engine(None)


def rendered(make: Callable, args: tuple) -> dict[str, bytes]:
    """The PNG and SVG of the figure ``make(*args)`` (:func:`render`): drawn on a run's worker,
    written by the run once its movements are recorded."""
    return render(make(*args))


def draw(plot: Callable, args: tuple) -> list[Path]:
    """``plot(*args)``: one figure of a result drawn and saved (on a worker); the files it
    wrote. A run's workers import this module and the figure modules, which need only numpy
    and matplotlib (:data:`envelope.studies.envelope.DRAWING`)."""
    return plot(*args)


def by_format(plot: Callable, args: tuple) -> list[tuple]:
    """:func:`draw`'s jobs that draw the figure ``plot(*args)`` one format each (``plot``
    takes the formats after ``args``): on two workers its PNG and SVG are drawn at once, each
    worker building and laying out the figure (the Posselt figure, which a run waits for at
    its end: 1.2 s in one job, 0.9 s for its PNG and 0.7 s for its SVG)."""
    return [(plot, (*args, (fmt,))) for fmt in FORMATS]


def write_rendered(stem: Path, rendered: dict[str, bytes]) -> list[Path]:
    """Write :func:`render`'s figures as ``stem``.png and ``stem``.svg (those rendered)."""
    return [write_bytes(stem.with_suffix(f".{fmt}"), data) for fmt, data in rendered.items()]


#: metric column suffix -> its unit on the sweep figure's y axes
UNITS = {"mm": "mm", "cm3": "cm³", "cm2": "cm²", "s": "s", "deg": "deg", "n": "N"}


#: measures in words (metrics.csv columns without their unit): the clinical measures as a
#: clinician names them, the hull's extremes named as extremes; others by their words
MEASURE_WORDS = {
    "volume": "envelope volume", "area": "envelope area",
    "interincisal_opening": "interincisal opening",
    "protrusion_contact": "protrusion, teeth in contact",
    "laterotrusion_contact_left": "laterotrusion left, teeth in contact",
    "laterotrusion_contact_right": "laterotrusion right, teeth in contact",
    "retruded_contact": "retruded contact", "hinge_opening": "hinge opening",
    "max_opening": "lowest point (hull extreme)",
    "max_opening_distance": "farthest point (hull extreme)",
    "protrusion": "most anterior point (hull extreme)",
    "retrusion": "most posterior point (hull extreme)",
    "laterotrusion_left": "farthest point left (hull extreme)",
    "laterotrusion_right": "farthest point right (hull extreme)",
}


def _split_unit(metric: str) -> tuple[str, str | None]:
    stem, _, suffix = metric.rpartition("_")
    return (stem, UNITS[suffix]) if stem and suffix in UNITS else (metric, None)


def metric_words(metric: str) -> str:
    """A metrics column in words, without its unit: ``interincisal_opening_mm`` ->
    ``interincisal opening``, ``border_protrusion_mm`` -> ``border movement: most anterior
    point``, ``jaccard`` -> ``jaccard``."""
    stem, _ = _split_unit(metric)
    border = stem.startswith("border_")
    stem = stem.removeprefix("border_")
    words = MEASURE_WORDS.get(stem) or stem.replace("_", " ")
    if border:
        words = "border movement: " + words.removesuffix(" (hull extreme)")
    return words


def metric_label(metric: str) -> str:
    """A metrics column in words with its unit, for an axis: ``border_max_opening_mm`` ->
    ``border movement: lowest point [mm]``; ``jaccard`` -> ``jaccard [-]``."""
    return f"{metric_words(metric)} [{_split_unit(metric)[1] or '-'}]"


def path_words(path: str) -> str:
    """A config path in words: ``muscles.lateral_pterygoid_left.max_force`` -> ``lateral
    pterygoid, left: max force``; ``joint.profile_slope[3]`` -> ``joint profile slope [3]``;
    ``jaw_scale`` -> ``jaw size``."""
    if path == "jaw_scale":
        return "jaw size"
    top, _, rest = path.partition(".")
    selector, dot, key = rest.rpartition(".")
    key = _split_unit(key)[0].replace("[", " [").replace("_", " ").replace("pcsa", "PCSA")
    if top in ("muscles", "ligaments") and dot:
        who = "every muscle" if (selector == "all" and top == "muscles") else \
            "every ligament" if selector == "all" else muscle_words(selector)
        return f"{who}: {key}"
    return f"{top} {key}" if rest else key


def change_words(path: str, value: str, scale: bool) -> str:
    """A sweep's change in words: ``lateral pterygoid: max force ×0.5`` (a factor) or
    ``controller weight x = 2`` (a value, with the unit of its key)."""
    unit = _split_unit(path.rpartition(".")[2])[1]
    unit = "N" if path.endswith(".max_force") else unit
    if scale:
        return f"{path_words(path)} ×{value}"
    return f"{path_words(path)} = {value}" + (f" {unit}" if unit else "")


def factor_words(column: str) -> str:
    """A population factor's column in words: ``scale:muscles.all.max_force:left`` -> ``every
    muscle: max force, left (factor)``; ``shift:joint.profile_slope[2]_deg`` -> ``joint
    profile slope [2] (shift, deg)``; another text as it is."""
    mode, colon, rest = column.partition(":")
    if not colon or mode not in ("scale", "shift", "set"):
        return column
    path, _, side = rest.partition(":")
    unit = None
    if mode != "scale":
        stem, _, suffix = path.rpartition("_")
        if stem and suffix in ("deg", "n", "mm"):
            path, unit = stem, UNITS.get(suffix, suffix)
    words = path_words(path) + (f", {side}" if side else "")
    how = "factor" if mode == "scale" else mode + (f", {unit}" if unit else "")
    return f"{words} ({how})"
