"""Figures a reader can read, checked through matplotlib's objects (not pixels): the panels,
their axis labels with units, legends naming every line, left solid and right dashed, one
colour per muscle everywhere, the bar legend beside the bars, the sweep figure's y axes."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pandas as pd
import pytest
from matplotlib.colors import to_rgba

from envelope.outputs import movement_figures, style
from envelope.outputs import sweep_figures
from envelope.outputs.sweep_figures import plot_sweep
from envelope.studies.sweep import Axis, axis_words
from envelope.config.loader import load_config
from envelope.model.jaw import JawModel
from envelope.control.movement import simulate

from conftest import ROOT

OPENING_M = np.array([0.0, 0.0, -0.06])  # a border movement: 60 mm down
SHORT_S = 0.05  # a few dozen samples: the figures' layout does not depend on the length


@pytest.fixture(scope="module")
def opening(jaw):
    return simulate(jaw, OPENING_M, SHORT_S)


@pytest.fixture(scope="module")
def opening_mobile_hyoid():
    return simulate(JawModel(load_config(ROOT / "configs" / "mobile_hyoid.toml")), OPENING_M,
                    SHORT_S)


def _panels(fig) -> dict[str, object]:
    return {ax.get_title(loc="left"): ax for ax in fig.axes}


def test_activations_are_small_multiples_by_muscle_group(opening):
    fig = movement_figures.activations_figure(opening)
    panels = _panels(fig)
    assert list(panels) == ["closers", "lateral pterygoids", "suprahyoids"]
    named = []
    for title, ax in panels.items():
        assert ax.get_xlabel() == "time [s]" and ax.get_ylabel() == "activation [0-1]"
        lines = ax.get_lines()
        labels = [t.get_text() for t in ax.get_legend().get_texts()]
        assert labels == [line.get_label() for line in lines]  # the legend names every line
        for line in lines:
            words, side = line.get_label().split(", ")  # "deep masseter, left"
            group = words.replace(" ", "_")
            assert group in style.PANELS[title]
            assert line.get_linestyle() == {"left": "-", "right": "--"}[side]
            assert line.get_color() == style.GROUP_COLOURS[group]
        named += labels
    assert sorted(named) == sorted(style.muscle_words(n) for n in opening.muscle_names)


def test_a_mobile_hyoid_adds_the_panel_of_its_muscles(opening_mobile_hyoid):
    panels = _panels(movement_figures.activations_figure(opening_mobile_hyoid))
    assert list(panels) == ["closers", "lateral pterygoids", "suprahyoids", "infrahyoids"]
    below = [t.get_text() for t in panels["infrahyoids"].get_legend().get_texts()]
    assert {n.split(", ")[0].replace(" ", "_") for n in below} == set(style.PANELS["infrahyoids"])
    assert len(below) == 6  # thyrohyoid, sternohyoid, omohyoid on both sides
    above = [t.get_text() for t in panels["suprahyoids"].get_legend().get_texts()]
    assert {"posterior digastric, left", "stylohyoid, right"} <= set(above)


def test_muscles_of_no_known_group_get_a_panel_and_a_stable_colour():
    names = ["buccinator_left", "buccinator_right", "deep_masseter_left"]
    m = SimpleNamespace(muscle_names=names, time=np.linspace(0, 0.1, 5),
                        activation=np.zeros((5, 3)), status=SimpleNamespace(value="reached"))
    panels = _panels(movement_figures.activations_figure(m))
    assert list(panels) == ["closers", style.OTHER_PANEL]
    colours = [line.get_color() for line in panels[style.OTHER_PANEL].get_lines()]
    assert colours == [style.muscle_colour("buccinator_left")] * 2
    assert colours[0] in style.SPARE_COLOURS


def test_every_panel_tells_its_muscle_groups_apart():
    for groups in style.PANELS.values():
        assert len({style.GROUP_COLOURS[g] for g in groups}) == len(groups)
    assert set(style.GROUP_COLOURS) == {g for gs in style.PANELS.values() for g in gs}


def test_bars_are_in_the_muscles_colours_with_the_legend_beside_them(jaw, opening):
    fig = movement_figures.border_bars_figure(opening, jaw.kernel.muscle_max_force, "opening")
    fig.draw_without_rendering()
    ax = fig.axes[0]
    assert ax.get_xlabel() == "muscle" and ax.get_ylabel() == "fraction of maximum [-]"
    legend = ax.get_legend()
    assert [t.get_text() for t in legend.get_texts()] == [s[0] for s in movement_figures.BAR_STYLES]
    assert legend.get_window_extent().x0 >= ax.get_window_extent().x1  # outside the bars
    activation = ax.collections[0]  # the first kind of bar, one box per muscle
    assert len(activation.get_paths()) == len(opening.muscle_names)
    for face, box, name, a in zip(activation.get_facecolor(), activation.get_paths(),
                                  opening.muscle_names, opening.activation[-1]):
        assert tuple(face) == to_rgba(style.muscle_colour(name))
        assert box.vertices[:, 1].max() == pytest.approx(a)  # as tall as the activation
    assert [t.get_text() for t in ax.get_xticklabels()] == [
        style.muscle_words(n) for n in opening.muscle_names]


def test_a_figure_is_laid_out_where_savefig_would_and_alike_in_every_format(jaw, opening):
    """render lays a figure out once (style.lay_out), not through savefig: the axes and the
    legend sit where savefig's own constrained layout of the 150-dpi PNG puts them, and a
    format rendered alone (as a run's two workers draw Posselt's PNG and SVG) is the bytes
    rendered with the other."""
    import io

    def bars():
        return movement_figures.border_bars_figure(opening, jaw.kernel.muscle_max_force,
                                                   "opening")

    by_savefig = bars()
    by_savefig.savefig(io.BytesIO(), format="png", dpi=style.PNG_DPI)
    ours = bars()
    style.lay_out(ours)
    assert ours.get_layout_engine() is None
    for a, b in zip(by_savefig.axes, ours.axes):
        np.testing.assert_allclose(a.get_position().bounds, b.get_position().bounds,
                                   rtol=0, atol=1e-12)
    both = style.render(bars())
    assert list(both) == list(style.FORMATS)
    for fmt in style.FORMATS:
        assert style.render(bars(), (fmt,)) == {fmt: both[fmt]}
    with pytest.raises(ValueError, match=r"\['pdf'\].*\['png', 'svg'\]"):
        style.render(bars(), ("pdf",))


def test_the_png_has_the_pixels_savefig_draws_as_rgb_at_150_dpi(jaw, opening):
    """render writes the PNG itself (RGB where every pixel is opaque, zlib level 3): the
    pixels are those of matplotlib's own 150-dpi PNG of the same figure, laid out alike."""
    import io

    from PIL import Image

    def bars():
        return movement_figures.border_bars_figure(opening, jaw.kernel.muscle_max_force,
                                                   "opening")

    theirs = io.BytesIO()
    bars().savefig(theirs, format="png", dpi=style.PNG_DPI)
    ours = Image.open(io.BytesIO(style.render(bars(), ("png",))["png"]))
    assert ours.mode == "RGB"
    # PNG stores whole pixels per metre: 150 dpi reads back as 150.0124
    assert ours.info["dpi"] == pytest.approx((style.PNG_DPI, style.PNG_DPI), abs=0.02)
    assert ours.info["Software"].startswith("Matplotlib version")
    np.testing.assert_array_equal(np.asarray(ours.convert("RGBA")),
                                  np.asarray(Image.open(theirs).convert("RGBA")))


def test_the_paths_have_units_on_every_axis(opening):
    fig = movement_figures.paths_figure(opening)
    assert [ax.get_title() for ax in fig.axes] == ["lateral", "frontal", "superior"]
    for ax in fig.axes:
        assert ax.get_xlabel().endswith("[mm]") and ax.get_ylabel().endswith("[mm]")
    # the goal (60 mm away) is off the plots; the three paths are named
    assert [t.get_text() for t in fig.axes[0].get_legend().get_texts()] == [
        "incisor", "condyle left", "condyle right"]


def test_the_sweep_figure_labels_its_y_axes_with_units(monkeypatch, tmp_path):
    drawn = []
    monkeypatch.setattr(sweep_figures, "save", lambda fig, stem: drawn.append(fig) or [])
    table = pd.DataFrame({"scale:muscles.all.max_force": [0.5, 1.0, 0.5, 1.0],
                          "set:controller.weight_x": [1.0, 1.0, 2.0, 2.0],
                          "volume_cm3": [6.0, 7.0, 6.5, 7.5],
                          "border_max_opening_mm": [30.0, 31.0, 30.5, 31.5],
                          "jaccard": [0.5, 0.6, 0.55, 0.65]})
    metrics = ["volume_cm3", "border_max_opening_mm", "jaccard"]
    axes = [Axis("muscles.all.max_force", ("0.5", "1"), True),
            Axis("controller.weight_x", ("1", "2"))]
    plot_sweep(table, ["scale:muscles.all.max_force", "set:controller.weight_x"],
               metrics, tmp_path / "sweep", {a.column(): axis_words(a) for a in axes})
    visible = [ax for ax in drawn[0].axes if ax.get_visible()]
    assert [ax.get_ylabel() for ax in visible] == [
        "envelope volume [cm³]", "border movement: lowest point [mm]", "jaccard [-]"]
    assert [ax.get_title() for ax in visible] == [
        "envelope volume", "border movement: lowest point", "jaccard"]
    assert {ax.get_xlabel() for ax in visible} == {"every muscle: max force [factor]"}
    legend = drawn[0].legends[0]
    assert [t.get_text() for t in legend.get_texts()] == [
        "controller weight x = 1", "controller weight x = 2"]


def test_a_long_axis_label_is_wrapped_not_cut_off(monkeypatch, tmp_path):
    """Every text of the sweep figure lies inside the figure (issue 20: an x label of
    sweep.png was cut off)."""
    drawn = []
    monkeypatch.setattr(sweep_figures, "save", lambda fig, stem: drawn.append(fig) or [])
    axis = Axis("muscles.inferior_lateral_pterygoid_left.max_force", ("0.5", "1"), True)
    table = pd.DataFrame({axis.column(): [0.5, 1.0], "volume_cm3": [6.0, 7.0]})
    plot_sweep(table, [axis.column()], ["volume_cm3"], tmp_path / "s",
               {axis.column(): axis_words(axis)})
    fig = drawn[0]
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    canvas = FigureCanvasAgg(fig)
    canvas.draw()  # lays the figure out as it is saved
    renderer = canvas.get_renderer()
    box = fig.bbox
    ax = fig.axes[0]
    for text in (ax.xaxis.label, ax.yaxis.label, ax.title, fig._suptitle):
        ext = text.get_window_extent(renderer)
        assert box.x0 - 1 <= ext.x0 and ext.x1 <= box.x1 + 1, text.get_text()
    assert fig.axes[0].get_xlabel() == ("inferior lateral pterygoid, left: max force\n"
                                        "[factor]")


def test_measures_paths_and_factors_print_in_words():
    """Figures print words, not generated names (issue 20): measures with their clinical
    names, hull extremes as extremes, config paths and population factors in words."""
    assert style.metric_label("interincisal_opening_mm") == "interincisal opening [mm]"
    assert style.metric_label("laterotrusion_left_mm") == (
        "farthest point left (hull extreme) [mm]")
    assert style.metric_words("border_protrusion_contact_mm") == (
        "border movement: protrusion, teeth in contact")
    assert style.path_words("muscles.lateral_pterygoid_right.max_force") == (
        "lateral pterygoid, right: max force")
    assert style.change_words("muscles.all.pcsa_cm2", "3", False) == "every muscle: PCSA = 3 cm²"
    assert style.factor_words("scale:muscles.deep_masseter.max_force:left") == (
        "deep masseter: max force, left (factor)")
    assert style.factor_words("shift:joint.profile_slope[2]_deg") == (
        "joint profile slope [2] (shift, deg)")
    assert style.factor_words("jaccard") == "jaccard"
