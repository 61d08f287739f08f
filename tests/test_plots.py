"""Figures: speeds in the scene's units, signs kept, the linear theory's law named, critical speeds told
apart, strain profiles clipped and flagged, titles that fit, error bars, the fit title's rounding."""

from __future__ import annotations

import math

import numpy as np
import pytest
from matplotlib.container import ErrorbarContainer

from softridge_cli import plots
from softridge_cli.plots import SMALL_STRAIN, critical_speeds, format_value_error
from softridge_cli.results import Status
from softridge_cli.runfile import LINE_QUANTITIES, SceneData, read_run, write_run
from softridge_cli.scene import scenes_from_text
from softridge_cli.sweep import run_scene
from scenes import scene_toml

V_STAR = 0.072 / (390.0 * 0.54)   # m/s
N = 0.5


@pytest.fixture(scope="module")
def plt():
    return plots._pyplot()


@pytest.fixture
def figures(monkeypatch):
    """The figures the plot functions draw, kept open (not written) for the test to read."""
    kept = []

    def keep(plt, fig, path):
        fig.canvas.draw()   # the layout and the tick labels, as on saving
        kept.append(fig)
        return path

    monkeypatch.setattr(plots, "_save", keep)
    yield kept
    import matplotlib.pyplot as mpl

    for fig in kept:
        mpl.close(fig)


def synthetic(name="syn", *, units="v*", method="nonlinear", speeds=(0.0, 1e-3, 1e-2, 0.1, 1.0, 10.0),
              dtheta_s=None, critical=None, messages=None, profiles=None, gamma_sv=(0.36, 0.0, 0.0)) -> SceneData:
    """A scene read back as the plots see it, at the speeds given (v/v*), with chosen values: Δθ = 0.1 v|v|^(n-1)
    (front; the rear mirrored), errors 1e-3 of that, Δθ_S as given (front; the rear has the opposite sign)."""
    v = np.asarray(speeds, dtype=float)
    sgn = np.sign(v)
    dt = 0.1 * sgn * np.abs(v) ** N
    line = {k: np.full(v.size, np.nan) for k in LINE_QUANTITIES}
    front = dict(line, delta_theta=dt, delta_theta_error=1e-3 * np.abs(dt) + 1e-9, delta_rotation=dt,
                 theta_s=np.full(v.size, 3.0), theta_s_error=np.full(v.size, 1e-9))
    ds = np.zeros(v.size) if dtheta_s is None else np.asarray(dtheta_s, dtype=float)
    front["delta_theta_s"] = ds
    rear = dict(front, delta_theta=-dt, delta_rotation=-dt, delta_theta_s=-ds)
    front["theta_s"] = 3.0 + ds
    rear["theta_s"] = 3.0 - ds
    attrs = {"n": N, "method": method, "thickness": math.inf, "v_star": V_STAR,
             "gamma_SV": np.asarray(gamma_sv), "gamma_SL": np.asarray(gamma_sv)}
    return SceneData(name=name, attrs=attrs, velocity=v, status=np.zeros(v.size, dtype=int),
                     message=list(messages) if messages else ["converged"] * v.size,
                     delta_theta_asymptote=0.08 * sgn * np.abs(v) ** N, front=front, rear=rear,
                     critical=critical or {}, velocity_units=units, profiles=profiles)


def errorbar_lines(ax):
    """(x, y) of the data lines drawn with error bars, in drawing order."""
    return [(c.lines[0].get_xdata(), c.lines[0].get_ydata()) for c in ax.containers
            if isinstance(c, ErrorbarContainer)]


# ---------------------------------------------------------------------------
# numbers
# ---------------------------------------------------------------------------

@pytest.mark.parametrize("value, error, text", [
    (105.03477853832233, 0.06123723541578161, "105.035 ± 0.061"),   # was "105 ± 0.061"
    (0.026830354516302085, 0.00022028412337908517, "0.02683 ± 0.00022"),
    (389.8, 1.0, "389.8 ± 1.0"),
    (389.8, 12.3, "390 ± 12"),
    (389.8, 123.0, "390 ± 120"),
    (0.579923, 0.00042, "0.57992 ± 0.00042"),
    (1.0, 0.0996, "1.00 ± 0.10"),            # the error rounds up into the next decade
    (-0.00004, 0.5, "0.00 ± 0.50"),            # no "-0.00"
    (1.2345e-7, 4.56e-9, "(1.235 ± 0.046)e-7"),
    (6.02e23, 3.1e21, "(6.020 ± 0.031)e23"),
])
def test_value_and_error_are_rounded_to_the_same_place(value, error, text):
    assert format_value_error(value, error) == text


def test_a_value_without_a_usable_error_keeps_four_digits():
    assert format_value_error(105.03477, math.nan) == "105 ± nan"
    assert format_value_error(0.123456, 0.0) == "0.1235 ± 0"


# ---------------------------------------------------------------------------
# units
# ---------------------------------------------------------------------------

SI_SCENE = scene_toml("si", velocity=('units = "m/s"', "values = [1e-7, 1e-6, 1e-5]", "profiles = [0.0, 1e-5]"),
                      extra="[output]\nprofile_points = 16\n")


@pytest.fixture(scope="module")
def si_scene(tmp_path_factory) -> SceneData:
    """A linear scene given in m/s, swept, written and read back."""
    (scene,) = scenes_from_text(SI_SCENE, "si.toml")
    path = write_run(tmp_path_factory.mktemp("plots") / "si.h5", [run_scene(scene)], scene_text=SI_SCENE)
    return read_run(path)[1][0]


def test_a_scene_in_m_s_is_drawn_in_m_s_with_v_over_v_star_on_top(plt, figures, si_scene, tmp_path):
    plots.plot_delta_theta(plt, si_scene, tmp_path / "d.png")
    plots.plot_theta_s(plt, si_scene, tmp_path / "t.png")
    plots.plot_profiles(plt, si_scene, tmp_path / "p.png")
    dfig, tfig, pfig = figures
    ax = dfig.axes[0]
    assert "(m/s)" in ax.get_xlabel() and "v^*" not in ax.get_xlabel()
    (x, y), _ = errorbar_lines(ax)
    np.testing.assert_allclose(x, [1e-7, 1e-6, 1e-5], rtol=1e-12)   # the data at their SI speeds
    top = [a for a in ax.child_axes if "v^*" in a.get_xlabel()]
    assert top and f"{V_STAR:.3g} m/s" in top[0].get_xlabel()
    assert top[0].get_xlim() == pytest.approx(np.array(ax.get_xlim()) / V_STAR, rel=1e-9)
    assert "(m/s)" in tfig.axes[0].get_xlabel()
    legend = [t.get_text() for t in pfig.axes[0].get_legend().get_texts()]
    assert legend == ["v = 0 m/s", f"v = 1e-05 m/s ({1e-5 / V_STAR:.3g} v*)"]


def test_a_scene_in_v_star_stays_in_v_star(plt, figures, tmp_path):
    s = synthetic(units="v*")
    plots.plot_delta_theta(plt, s, tmp_path / "d.png")
    (fig,) = figures
    assert fig.axes[0].get_xlabel().endswith(r"$|v|/v^*$")
    assert len(fig.axes) == 1 and not fig.axes[0].child_axes   # no secondary axis
    (x, _), _ = errorbar_lines(fig.axes[0])
    np.testing.assert_allclose(x, [1e-3, 1e-2, 0.1, 1.0, 10.0])


# ---------------------------------------------------------------------------
# what the figures say
# ---------------------------------------------------------------------------

def test_delta_theta_s_keeps_its_sign(plt, figures, tmp_path):
    # Shuttleworth-like: the advancing Δθ_S positive at small speeds, negative above 0.1 v*
    values = [0.0, 1.5e-8, 4.6e-8, 1.0e-7, -5.4e-7, -1.1e-5]
    s = synthetic(dtheta_s=values)
    plots.plot_theta_s(plt, s, tmp_path / "t.png")
    (fig,) = figures
    right = fig.axes[1]
    assert right.get_yscale() == "symlog"
    (x, adv), (_, rec) = errorbar_lines(right)
    np.testing.assert_allclose(x, [1e-3, 1e-2, 0.1, 1.0, 10.0])
    np.testing.assert_array_equal(adv, values[1:])                   # signed, not |Δθ_S|
    np.testing.assert_array_equal(rec, -np.asarray(values[1:]))
    # every value clear of zero lies on the log part of the axis, and the crossing is said in words
    assert right.yaxis.get_transform().linthresh <= 1.5e-8
    labels = [t.get_text() for t in right.get_legend().get_texts()]
    assert "advancing and receding: sign change between 0.1 v* and 1 v*" in [t.replace("\n", " ") for t in labels]


def test_the_small_speed_law_is_named_the_linear_theorys_on_nonlinear_figures(plt, figures, tmp_path):
    plots.plot_delta_theta(plt, synthetic(method="nonlinear"), tmp_path / "a.png")
    plots.plot_delta_theta(plt, synthetic(method="linear"), tmp_path / "b.png")
    nonlinear, linear = ([t.get_text() for t in f.axes[0].get_legend().get_texts()] for f in figures)
    assert any("linear theory" in t and "asymptote" in t for t in nonlinear)
    assert not any("linear theory" in t for t in linear) and any("asymptote" in t for t in linear)


def critical_scene(units="m/s"):
    """v_c = 0.5 v* (the front line, advancing, for v > 0) and 0.2 v* (the front line, receding, v < 0)."""
    s = synthetic(units=units, speeds=(-1.0, -0.1, 0.0, 0.1, 1.0),
                  critical={"front": np.array([0.5, -0.2]), "rear": np.array([0.5, -0.2])})
    for i, v in enumerate(s.velocity):
        if abs(v) == 1.0:   # the points beyond: no solution, and the message names the line
            s.status[i] = int(Status.NO_SOLUTION)
            vc = 0.5 if v > 0 else -0.2
            s.message[i] = f"beyond the critical speed v_c = {vc:g} ± 1e-05 v* of the front line: no travelling wave"
    return s


def test_critical_speeds_are_told_apart(plt, figures, tmp_path):
    s = critical_scene()
    assert critical_speeds(s) == [("advancing", 0.5), ("receding", 0.2)]
    plots.plot_delta_theta(plt, s, tmp_path / "d.png")
    (fig,) = figures
    ax = fig.axes[0]
    vlines = {ln.get_label(): ln for ln in ax.get_lines() if ln.get_label().startswith("critical speed")}
    adv = vlines[f"critical speed, advancing line: {0.5 * V_STAR:.4g} m/s (0.5 v*)"]
    rec = vlines[f"critical speed, receding line: {0.2 * V_STAR:.4g} m/s (0.2 v*)"]
    assert adv.get_xdata()[0] == pytest.approx(0.5 * V_STAR) and rec.get_xdata()[0] == pytest.approx(0.2 * V_STAR)
    assert adv.get_linestyle() != rec.get_linestyle() and adv.get_color() != rec.get_color()


def test_without_messages_each_lines_record_gives_its_role():
    s = synthetic(critical={"front": np.array([0.5, np.nan]), "rear": np.array([0.7, np.nan])})
    assert critical_speeds(s) == [("advancing", 0.5), ("receding", 0.7)]


def test_the_overview_draws_receding_lines_and_critical_speeds(plt, figures, tmp_path):
    a, b = synthetic("a"), critical_scene(units="v*")
    b.name = "b"
    plots.plot_overview(plt, [a, b], tmp_path / "all.png")
    (fig,) = figures
    ax = fig.axes[0]
    data = errorbar_lines(ax)
    assert len(data) == 4   # advancing and receding of both
    np.testing.assert_allclose(data[1][1], 0.1 * np.array([1e-3, 1e-2, 0.1, 1.0, 10.0]) ** N)   # a's −Δθ receding
    styles = [c.lines[0].get_linestyle() for c in ax.containers if isinstance(c, ErrorbarContainer)]
    assert styles == ["-", "--", "-", "--"]
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert "critical speed, advancing line: b at 0.5 v*" in labels
    assert "critical speed, receding line: b at 0.2 v*" in labels
    vertical = sorted(ln.get_xdata()[0] for ln in ax.get_lines() if list(ln.get_ydata()) == [0, 1])
    assert vertical == pytest.approx([0.2, 0.5])


def test_error_bars_carry_the_estimates(plt, figures, tmp_path):
    s = synthetic()
    s.front["delta_theta_error"] = 0.2 * np.abs(s.front["delta_theta"])   # larger than a marker
    s.rear["delta_theta_error"] = s.front["delta_theta_error"]
    plots.plot_rotation(plt, s, tmp_path / "r.png")
    (fig,) = figures
    front = next(c for c in fig.axes[0].containers if isinstance(c, ErrorbarContainer))
    segments = front.lines[2][0].get_segments()
    half = [(seg[1][1] - seg[0][1]) / 2 for seg in segments]
    np.testing.assert_allclose(half, s.front["delta_theta_error"], rtol=1e-12)


def test_the_passive_strain_is_clipped_to_its_bulk_and_flagged(plt, figures, tmp_path):
    x = np.concatenate([-np.geomspace(3, 1e-3, 100), np.geomspace(1e-3, 3, 100)])
    bulk = 0.02 * np.exp(-np.abs(x))
    tip = np.exp(-np.abs(x) / 2e-3)
    eps = np.vstack([bulk + 3.7 * tip, bulk - 1.9 * tip * (x > 0)])   # a singular tip: +3.7 and 1 + ε < 0
    nan = np.full_like(eps, np.nan)
    profiles = {"x": x, "velocity": np.array([0.0, 0.1]), "status": np.zeros(2, dtype=int), "eps": eps,
                "phi": 0.1 * eps, "h": eps, "phi_error": nan, "h_error": nan, "eps_error": nan,
                "phi_minus": np.zeros(2), "phi_plus": np.zeros(2)}
    s = synthetic(profiles=profiles)
    plots.plot_profiles(plt, s, tmp_path / "p.png")
    (fig,) = figures
    ax = fig.axes[2]
    lo, hi = ax.get_ylim()
    assert -0.05 < lo < 0 < 0.02 < hi < 0.1   # the bulk sets the range, not the tip's 3.7 and -1.9
    assert "passive" in ax.get_ylabel()
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert any(f"{SMALL_STRAIN:g}" in t and "small-strain" in t for t in labels)
    assert any(r"1 + \varepsilon \leq 0" in t for t in labels)
    notes = " ".join(t.get_text() for t in ax.texts).replace("\n", " ")
    assert f"max ε = {eps[0].max():.3g} at x = -0.001 γ/G (▲, off scale)" in notes
    assert f"min ε = {eps[1].min():.3g} at x = 0.001 γ/G (▼, off scale)" in notes
    assert f"1 + ε ≤ 0 at {int((eps[1] <= -1).sum())} points (×)" in notes


def test_titles_fit_their_figures(plt, figures, tmp_path):
    s = synthetic("a-scene-name-long-enough-to-overflow-the-narrow-rotation-figure")
    s.attrs["thickness"] = 1.846e-3
    plots.plot_rotation(plt, s, tmp_path / "r.png")
    doc = {"parameters": {"linear.upsilon": {"value": 0.0268304, "error": 0.00022, "units": "N/m"},
                          "linear.theta_eq": {"value": 105.03477853832233, "error": 0.0612372, "units": "deg"},
                          "rheology.n": {"value": 0.5762057, "error": 0.0041126, "units": "1"}},
           "chi2": 8.197, "dof": 21, "data": {"v": [1e-8, -1e-8, 1e-6, -1e-6], "theta_deg": [105, 104, 110, 99],
                                              "theta_error_deg": None, "v_units": "m/s"},
           "residuals_deg": [0.1, -0.1, 0.0, 0.2], "curve": {}, "scene": {"name": "pdms-water", "v_star": V_STAR}}
    plots.plot_fit(doc, tmp_path / "fit.png")
    for fig in figures:
        box = fig._suptitle.get_window_extent(fig.canvas.get_renderer())
        assert 0 <= box.x0 and box.x1 <= fig.bbox.width and box.y1 <= fig.bbox.height
    rotation, fit = (f._suptitle.get_text().replace("\n", " ") for f in figures)
    assert "half-space" not in rotation and "layer 0.00185 m)" in rotation
    assert "linear.theta_eq = 105.035 ± 0.061 deg" in fit and "rheology.n = 0.5762 ± 0.0041," in fit
    assert figures[1]._suptitle.get_text().count("\n") >= 1   # wrapped, not cut


def test_the_overview_converts_each_m_s_scene_with_its_own_v_star(plt, figures, tmp_path):
    a, b = synthetic("a", units="m/s"), synthetic("b", units="m/s")
    b.attrs["v_star"] = 6.3 * V_STAR   # another gel: m/s on the axis, and no single v/v* scale on top
    plots.plot_overview(plt, [a, b], tmp_path / "all.png")
    (fig,) = figures
    ax = fig.axes[0]
    assert "(m/s)" in ax.get_xlabel() and not ax.child_axes
    speeds = np.array([1e-3, 1e-2, 0.1, 1.0, 10.0])
    (xa, _), _, (xb, _), _ = errorbar_lines(ax)
    np.testing.assert_allclose(xa, speeds * V_STAR, rtol=1e-12)
    np.testing.assert_allclose(xb, speeds * 6.3 * V_STAR, rtol=1e-12)


def test_a_linear_run_outside_its_range_is_shaded_and_says_so(plt, figures, tmp_path):
    s = synthetic("lin", method="linear")
    s.front["phi_minus"] = np.array([0.0, 0.01, 0.05, 0.2, 0.7, 1.3])   # beyond 0.5 rad from 1 v*
    assert plots.linear_range(s) == (1.3, 1.0, 2)
    assert "at 2 of 6 speeds (the slowest 1 v*): tip angles up to 1.3 rad" in plots.linear_range_issue(s)
    plots.plot_delta_theta(plt, s, tmp_path / "d.png")
    plots.plot_theta_s(plt, s, tmp_path / "t.png")
    for fig in figures:
        ax = fig.axes[0]
        texts = [t.get_text() for t in ax.texts]
        assert "linear theory outside its range (tip angle up to 1.3 rad)" in texts, texts
        (span,) = [p for p in ax.patches if "outside its range" in (p.get_label() or "")]
        assert span.get_x() == pytest.approx(1.0)   # from the slowest speed beyond (x in v/v*, the data's units)
    figures.clear()
    plots.plot_delta_theta(plt, synthetic("nl"), tmp_path / "n.png")   # the nonlinear solver: no mark
    assert not any("outside its range" in t.get_text() for t in figures[0].axes[0].texts)
    assert plots.linear_range(synthetic("small", method="linear")) is None   # tip angles 0.14 rad


def test_a_fit_outside_the_linear_range_says_so_on_its_figure(plt, figures, tmp_path):
    doc = {"kind": "contact-angles", "parameters": {"linear.upsilon": {"value": 0.027, "error": 0.001, "units": "N/m"}},
           "chi2": 4.0, "dof": 3, "data": {"v": [1e-7, 1e-6, -1e-7, -1e-6], "theta_deg": [106, 108, 104, 102],
                                             "theta_error_deg": None, "v_units": "m/s"},
           "residuals_deg": [0.1, -0.1, 0.0, 0.2], "curve": {}, "scene": {"name": "pdms-water", "v_star": V_STAR},
           "warnings": ["at the fitted values the linear theory is outside its range (small slopes) at 4 of 4 "
                        "speeds (the slowest 1e-07 m/s (0.0003 v*)): tip angles up to 2.58 rad; ..."]}
    plots.plot_fit(doc, tmp_path / "f.png")
    assert "linear theory outside its range (tip angle up to 2.58 rad)" in [t.get_text() for t in figures[0].axes[0].texts]
