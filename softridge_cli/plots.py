"""Figures of a run file: Δθ(v) with the linear theory's small-speed law, θ_S(v) and Δθ_S(v), Δθ against
the ridge rotation, the profiles φ(x), h(x), ε(x), the overview of several run files, and the figures of
fit files. PNG, one file per figure.

What a reader sees is meant to be what the numbers say:
- speeds in the units the scene file used (`SceneData.velocity_units`): m/s, with v/v* on a secondary
  top axis, or v/v*; the profiles' legends and the critical speeds likewise;
- signed quantities keep their sign: a log axis where a curve has one sign, symlog where it changes it
  (Δθ_S with Shuttleworth coefficients changes sign);
- every estimate the run file carries is drawn: error bars on Δθ, θ_S, Δθ_S (invisible where smaller
  than the marker), bands on φ, h, ε;
- the small-speed power law is the linear theory's; on the nonlinear solver's figures it says so;
- a strain profile is drawn over the bulk of its values, with what leaves the small-strain model
  (|ε| > SMALL_STRAIN) shaded, 1 + ε ≤ 0 marked, and the off-scale extremes written out.
"""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np

from .runfile import SceneData

_ADV, _REC, _LAW = "#c0392b", "#2166ac", "0.35"
# the critical speeds of the advancing and the receding line: told apart by colour and dash pattern
_CRIT_STYLE = {"advancing": {"color": _ADV, "ls": "-.", "lw": 1.1},
               "receding": {"color": _REC, "ls": (0, (6, 1.5, 1, 1.5, 1, 1.5)), "lw": 1.1}}
# |ε| beyond which a strain profile is flagged as outside the small-strain (linear-elastic) model
SMALL_STRAIN = 0.1


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    plt.rcParams.update({
        "figure.dpi": 120, "savefig.dpi": 150, "font.size": 10, "axes.grid": True,
        "grid.alpha": 0.3, "legend.frameon": False, "axes.spines.top": False, "axes.spines.right": False,
    })
    return plt


# ---------------------------------------------------------------------------
# numbers as a person reads them
# ---------------------------------------------------------------------------

def format_value_error(value: float, error: float, digits: int = 2) -> str:
    """``value ± error`` with the error to ``digits`` significant digits and the value to the same decimal
    place: 105.03478, 0.061237 → "105.035 ± 0.061"; 389.8, 12.3 → "390 ± 12"; 1.2345e-7, 4.56e-9 →
    "(1.235 ± 0.046)e-7". Without a usable error (NaN, inf, ≤ 0) the value keeps 4 significant digits."""
    if not (math.isfinite(value) and math.isfinite(error) and error > 0):
        return f"{value:.4g} ± {error:.2g}"
    place = math.floor(math.log10(error))
    decimals = digits - 1 - place
    if round(error, decimals) >= 10.0 ** (place + 1):   # 0.0996 → 0.10: one place fewer
        decimals -= 1
    top = math.floor(math.log10(max(abs(value), error)))
    if -4 <= top < 5:
        d = max(decimals, 0)
        v, e = round(value, decimals) + 0.0, round(error, decimals)   # (+ 0.0: no "-0")
        return f"{v:.{d}f} ± {e:.{d}f}"
    scale = 10.0 ** top
    d = max(decimals + top, 0)
    return f"({round(value / scale, d) + 0.0:.{d}f} ± {round(error / scale, d):.{d}f})e{top}"


class _Speeds:
    """How a figure shows speeds: in m/s (with v/v* on a secondary top axis when one v* applies) or
    in v/v*. Speeds come in v/v*, as the run file stores them."""

    def __init__(self, units: str, v_star: float | None, top: bool = True):
        self.si = units == "m/s" and v_star is not None and math.isfinite(v_star)
        self.top = top   # v/v* on a secondary axis (not where scenes of different v* share the figure)
        self.v_star = v_star
        self.factor = v_star if self.si else 1.0
        self.units = "m/s" if self.si else "v*"

    def __call__(self, v):
        """Speeds in v/v* → the figure's units."""
        return np.asarray(v, dtype=float) * self.factor

    def label(self, what: str = "contact-line speed") -> str:
        return f"{what} $|v|$ (m/s)" if self.si else f"{what} " + r"$|v|/v^*$"

    def text(self, v: float, digits: int = 3) -> str:
        """One speed (v/v*) as a legend shows it: "1e-05 m/s (0.0293 v*)" or "0.0293 v*"."""
        if not self.si:
            return f"{v:.{digits}g} v*"
        return "0 m/s" if v == 0 else f"{v * self.factor:.{digits}g} m/s ({v:.{digits}g} v*)"

    def short(self, v: float) -> str:
        """One speed (v/v*) in the figure's units alone: "1e-05 m/s" or "0.0293 v*"."""
        return f"{v * self.factor:.3g} {self.units}"

    def secondary(self, ax) -> None:
        """v/v* along the top of a figure drawn in m/s."""
        if not (self.si and self.top):
            return
        k = self.v_star
        sec = ax.secondary_xaxis("top", functions=(lambda x: x / k, lambda x: x * k))
        sec.set_xlabel(rf"$|v|/v^*$  ($v^*$ = {k:.3g} m/s)", fontsize=8)
        sec.tick_params(labelsize=8)


def _speeds_of(s: SceneData) -> _Speeds:
    return _Speeds(s.velocity_units, s.attrs.get("v_star"))


def _common_speeds(scenes: list[SceneData]) -> _Speeds:
    """m/s where every scene used m/s (v/v* on top only where they share v*), v/v* otherwise."""
    if scenes and all(s.velocity_units == "m/s" for s in scenes):
        stars = {float(s.attrs["v_star"]) for s in scenes}
        return _Speeds("m/s", float(scenes[0].attrs["v_star"]), top=len(stars) == 1)
    return _Speeds("v*", None)


# ---------------------------------------------------------------------------
# the data, split into advancing and receding lines
# ---------------------------------------------------------------------------

def _split(s: SceneData, key: str):
    """(|v| in v/v*, advancing values, receding values) over the converged points, by |v|."""
    ok = s.converged
    v = s.velocity[ok]
    front, rear = s.front[key][ok], s.rear[key][ok]
    adv = np.where(v >= 0, front, rear)
    rec = np.where(v >= 0, rear, front)
    order = _by_speed(s)
    return np.abs(v)[order], adv[order], rec[order]


def _by_speed(s: SceneData) -> np.ndarray:
    """Order of the converged points by |v| (±v overlay; no zig-zag between them)."""
    return np.argsort(np.abs(s.velocity[s.converged]), kind="stable")


def _law(s: SceneData) -> np.ndarray:
    """|small-speed law| at the converged points, in the order of :func:`_split`."""
    return np.abs(s.delta_theta_asymptote[s.converged][_by_speed(s)])


def _law_label(s: SceneData) -> str:
    if s.attrs.get("method") == "nonlinear":
        return r"linear theory's small-speed asymptote $\propto |v|^n$"
    return r"small-speed asymptote $\propto |v|^n$"


_CRITICAL = re.compile(r"critical speed v_c = [^:]*? of the (front|rear) line")   # whatever units the text uses


def critical_speeds(s: SceneData) -> list[tuple[str, float]]:
    """The critical speeds as (role, |v_c| in v/v*), role "advancing" or "receding": the line that has no
    travelling wave beyond v_c, for v > 0 and for v < 0. Which line it is, the messages of the points
    beyond say ("... of the front line"): the front line advances for v > 0, the rear for v < 0. Without
    such a message each line's own record counts, with the role it has at that sign."""
    out: list[tuple[str, float]] = []
    for i, sign in enumerate((1.0, -1.0)):
        records = {line: float(s.critical[line][i]) for line in ("front", "rear")
                   if line in s.critical and np.isfinite(s.critical[line][i])}
        if not records:
            continue
        named = {m.group(1) for v, m in ((v, _CRITICAL.search(msg)) for v, msg in zip(s.velocity, s.message))
                 if m and np.sign(v) == sign}
        lines = [line for line in ("front", "rear") if line in named and line in records] or list(records)
        for line in lines:
            role = "advancing" if (line == "front") == (sign > 0) else "receding"
            vc = abs(records[line])
            if not any(r == role and math.isclose(vc, w, rel_tol=1e-9) for r, w in out):
                out.append((role, vc))
    return out


def _draw_critical(ax, s: SceneData, speeds: _Speeds, *, color=None, label=True) -> None:
    for role, vc in critical_speeds(s):
        style = dict(_CRIT_STYLE[role])
        if color is not None:
            style["color"] = color
        ax.axvline(float(speeds(vc)), **style, label=f"critical speed, {role} line: {speeds.text(vc, 4)}"
                   if label else None)


def linear_range(s: SceneData) -> tuple[float, float, int] | None:
    """Where a linear scene's stored answer leaves the linear theory's range, by the sweep's test
    (SceneRun.linear_range_issue): (the largest tip slope or tip angle |φ±|, |π − θ_S| in rad, the
    slowest |v| in v/v* where one exceeds LINEAR_SLOPE_LIMIT, how many speeds do); None where none
    does, and for the nonlinear solver, which holds at any slope."""
    from .sweep.assembly import linear_range as criterion

    if s.attrs.get("method") != "linear":
        return None
    ok = s.converged
    if not ok.any():
        return None
    tips = [np.abs(d[k][ok]) for d in (s.front, s.rear) for k in ("phi_minus", "phi_plus") if k in d]
    tips += [np.abs(math.pi - d["theta_s"][ok]) for d in (s.front, s.rear) if "theta_s" in d]
    return criterion(np.fmax.reduce(np.vstack(tips), axis=0), s.velocity[ok])   # (NaN only where every one is)


def linear_range_issue(s: SceneData) -> str | None:
    """:func:`linear_range` in the words of the sweep's warning, or None."""
    from .sweep.assembly import linear_range_text

    found = linear_range(s)
    if found is None:
        return None
    return linear_range_text(found, s.velocity.size, _Speeds(s.velocity_units, s.v_star).text(found[1], digits=4))


def _range_box(ax, worst: float | None) -> None:
    """The text box that says the linear theory is outside its range, bottom right."""
    what = f" (tip angle up to {worst:.3g} rad)" if worst is not None else ""
    ax.text(0.98, 0.03, f"linear theory outside its range{what}", transform=ax.transAxes, ha="right", va="bottom",
            fontsize=8, color="#8c2d04", bbox=dict(boxstyle="round", fc="#fee6ce", ec="#e6550d", alpha=0.9))


def _mark_linear_range(ax, s: SceneData, speeds: _Speeds) -> None:
    """Shade the speeds where the linear theory is outside its range, and say so in a text box."""
    from .sweep.assembly import LINEAR_SLOPE_LIMIT

    found = linear_range(s)
    if found is None:
        return
    worst, slowest, _ = found
    lo, hi = ax.get_xlim()
    ax.axvspan(float(speeds(slowest)), hi, color="#fdae6b", alpha=0.25, lw=0, zorder=0,
               label=f"linear theory outside its range (tip angle > {LINEAR_SLOPE_LIMIT:g} rad)")
    ax.set_xlim(lo, hi)
    _range_box(ax, worst)


# ---------------------------------------------------------------------------
# axes
# ---------------------------------------------------------------------------

def _symlog_threshold(values, errors=None) -> float:
    """The linear range of a symlog axis: the decade below the smallest |value| that stands clear of its
    error estimate (so that every such value lies on the log part)."""
    a = np.abs(np.asarray(values, dtype=float))
    e = np.zeros_like(a) if errors is None else np.nan_to_num(np.abs(np.asarray(errors, dtype=float)))
    clear = a[np.isfinite(a) & (a > 0) & (a > 2 * e)]
    if not clear.size:
        clear = a[np.isfinite(a) & (a > 0)]
    if not clear.size:
        return 1.0
    return 10.0 ** math.floor(math.log10(clear.min()))


def _signed_yscale(ax, values, errors=None) -> str:
    """Log where every value is positive, symlog (with a zero line) where not; returns the scale."""
    y = np.asarray(values, dtype=float)
    y = y[np.isfinite(y)]
    if y.size and np.all(y > 0):
        ax.set_yscale("log")
        return "log"
    ax.set_yscale("symlog", linthresh=_symlog_threshold(values, errors), linscale=0.5)
    ax.axhline(0.0, color="0.5", lw=0.7)
    return "symlog"


def _errorbar(ax, x, y, err, fmt, *, logy=False, **kw):
    """Points with their error bars (hidden behind the marker where smaller); on a log axis a bar that
    reaches zero ends at the bottom of the axes. A series with no number (a line not solved,
    velocity.lines = "front") is left out, legend entry included."""
    if not np.isfinite(np.asarray(y, dtype=float)).any():
        return None
    err = None if err is None else np.abs(np.asarray(err, dtype=float))
    yerr = err
    if err is not None and logy:
        yerr = np.vstack([np.minimum(err, np.abs(y) * (1 - 1e-9)), err])
    return ax.errorbar(x, y, yerr=yerr, fmt=fmt, elinewidth=0.8, capsize=1.5, **kw)


def _sign_changes(v, y, err=None) -> list[tuple[float, float]]:
    """Consecutive speeds between which y changes sign (values within twice their error of 0 skipped)."""
    e = np.zeros(np.shape(y)) if err is None else np.nan_to_num(np.abs(np.asarray(err, dtype=float)))
    ok = np.isfinite(y) & (np.abs(y) > 2 * e)
    v, y = np.asarray(v)[ok], np.asarray(y)[ok]
    flips = np.nonzero(np.sign(y[1:]) != np.sign(y[:-1]))[0]
    return [(float(v[i]), float(v[i + 1])) for i in flips]


def _title(s: SceneData) -> str:
    a = s.attrs
    sub = "half-space" if math.isinf(a.get("thickness", math.inf)) else f"layer {a['thickness']:.3g} m"
    return f"{s.name}  (n = {a['n']:.3g}, {a.get('method', '')}, {sub})"


def _fit_text(fig, pieces: list[str], sep: str, fontsize: float, width_px: float) -> str:
    """``pieces`` joined by ``sep`` into lines no wider than ``width_px`` (as the figure's renderer sets
    them in ``fontsize``); a piece wider than a line is wrapped at its spaces."""
    renderer = fig.canvas.get_renderer()

    def width(text: str) -> float:
        t = fig.text(0, 0, text, fontsize=fontsize)
        w = t.get_window_extent(renderer).width
        t.remove()
        return w

    words: list[str] = []
    for piece in pieces:   # pieces too wide alone are split at their spaces
        if width(piece) <= width_px:
            words.append(piece)
            continue
        line = ""
        for word in piece.split(" "):
            trial = f"{line} {word}".strip()
            if line and width(trial) > width_px:
                words.append(line)
                line = word
            else:
                line = trial
        words.append(line)
    lines: list[str] = []
    for piece in words:
        if lines and width(lines[-1] + sep + piece) <= width_px:
            lines[-1] += sep + piece
        else:
            lines.append(piece)
    return "\n".join(lines)


def _suptitle(fig, text: str | list[str], fontsize: float = 9, sep: str = ", ") -> None:
    """A figure title wrapped to the figure's width (never clipped at its edges)."""
    pieces = [text] if isinstance(text, str) else list(text)
    width = 0.94 * fig.get_figwidth() * fig.dpi
    fig.suptitle(_fit_text(fig, pieces, sep, fontsize, width), fontsize=fontsize)


def _legend(ax, **kwargs):
    """The axes' legend with the data (error-bar containers) before the lines drawn for reference."""
    from matplotlib.container import ErrorbarContainer

    handles, labels = ax.get_legend_handles_labels()
    if not handles:
        return None
    order = sorted(range(len(handles)), key=lambda i: not isinstance(handles[i], ErrorbarContainer))
    return ax.legend([handles[i] for i in order], [labels[i] for i in order], **kwargs)


def _failed_note(ax, s: SceneData) -> None:
    bad = int((~s.converged).sum())
    if bad == s.velocity.size and bad:
        import textwrap

        ax.text(0.5, 0.5, "no point has a result:\n" + "\n".join(textwrap.wrap(s.message[0], 60)),
                transform=ax.transAxes, ha="center", va="center", fontsize=8, color="0.3")
    if bad:
        ax.text(0.02, 0.02, f"{bad} of {s.velocity.size} points without result (see status)",
                transform=ax.transAxes, fontsize=8, color="0.3")


def _figure(plt, *args, **kwargs):
    return plt.subplots(*args, layout="constrained", **kwargs)


# ---------------------------------------------------------------------------
# the figures of a run
# ---------------------------------------------------------------------------

def plot_delta_theta(plt, s: SceneData, path: Path) -> Path:
    """Δθ(v) of the advancing line and −Δθ of the receding one against |v| (log–log where both keep
    their sign, symlog otherwise), with error bars, the small-speed law and the critical speeds."""
    sp = _speeds_of(s)
    fig, ax = _figure(plt, figsize=(5.8, 4.6))
    v, adv, rec = _split(s, "delta_theta")
    _, eadv, erec = _split(s, "delta_theta_error")
    pos = v > 0
    if pos.any():
        x = sp(v[pos])
        scale = _signed_yscale(ax, np.concatenate([adv[pos], -rec[pos]]), np.concatenate([eadv[pos], erec[pos]]))
        _errorbar(ax, x, adv[pos], eadv[pos], "o-", logy=scale == "log", ms=3.5, color=_ADV,
                  label=r"advancing, $\Delta\theta$")
        _errorbar(ax, x, -rec[pos], erec[pos], "s--", logy=scale == "log", ms=3.0, color=_REC, mfc="none",
                  label=r"receding, $-\Delta\theta$")
        law = _law(s)[pos]
        if np.isfinite(law).any():
            ax.plot(x, law, ":", color=_LAW, lw=1.4, label=_law_label(s))
            top = np.nanmax(np.abs(np.concatenate([adv[pos], rec[pos]])))
            if np.isfinite(top) and top > 0:
                ax.set_ylim(top=3 * top)
        ax.set_xscale("log")
    _draw_critical(ax, s, sp)
    if pos.any():
        _mark_linear_range(ax, s, sp)
    ax.set_xlabel(sp.label())
    ax.set_ylabel(r"$\Delta\theta$ advancing, $-\Delta\theta$ receding (rad)")
    sp.secondary(ax)
    _suptitle(fig, _title(s))
    _legend(ax, loc="upper left", fontsize=8)
    _failed_note(ax, s)
    return _save(plt, fig, path)


def plot_theta_s(plt, s: SceneData, path: Path) -> Path:
    """The solid opening angle θ_S at the tip against |v|, and beside it, where it varies, the signed
    Δθ_S = θ_S(v) − θ_S(0) (symlog: a change of sign shows as a crossing of zero, not as a dip)."""
    sp = _speeds_of(s)
    v, adv, rec = _split(s, "theta_s")
    _, eadv, erec = _split(s, "theta_s_error")
    _, dadv, drec = _split(s, "delta_theta_s")
    pos = v > 0
    varies = bool(pos.any()) and np.nanmax(np.abs(np.concatenate([dadv[pos], drec[pos]]))) > 1e-9
    fig, axes = _figure(plt, 1, 2 if varies else 1, figsize=(10.6 if varies else 5.8, 4.6), squeeze=False)
    ax = axes[0, 0]
    if pos.any():
        x = sp(v[pos])
        _errorbar(ax, x, np.degrees(adv[pos]), np.degrees(eadv[pos]), "o-", ms=3.5, color=_ADV, label="advancing")
        _errorbar(ax, x, np.degrees(rec[pos]), np.degrees(erec[pos]), "s--", ms=3.0, color=_REC, mfc="none",
                  label="receding")
        ax.set_xscale("log")
        _mark_linear_range(ax, s, sp)
    ax.set_xlabel(sp.label())
    ax.set_ylabel(r"solid angle $\theta_S$ (deg)")
    ax.ticklabel_format(axis="y", useOffset=False)
    sp.secondary(ax)
    _legend(ax, fontsize=8)
    _failed_note(ax, s)
    if varies:
        ax = axes[0, 1]
        x = sp(v[pos])
        _signed_yscale(ax, np.concatenate([dadv[pos], drec[pos]]), np.concatenate([eadv[pos], erec[pos]]))
        _errorbar(ax, x, dadv[pos], eadv[pos], "o-", ms=3.5, color=_ADV, label=r"advancing, $\Delta\theta_S$")
        _errorbar(ax, x, drec[pos], erec[pos], "s--", ms=3.0, color=_REC, mfc="none",
                  label=r"receding, $\Delta\theta_S$")
        ref = v[pos] ** s.attrs["n"]
        k = int(np.nanargmin(v[pos]))
        if np.isfinite(dadv[pos][k]) and dadv[pos][k] != 0:
            ax.plot(x, ref * dadv[pos][k] / ref[k], ":", color=_LAW, label=r"$\propto |v|^n$ from the slowest point")
        ax.set_xscale("log")
        ax.set_xlabel(sp.label())
        ax.set_ylabel(r"$\Delta\theta_S = \theta_S(v) - \theta_S(0)$ (rad)")
        flips: dict = {}   # said in words too: (from, to) → the lines whose Δθ_S changes sign there
        for name, y, e in (("advancing", dadv[pos], eadv[pos]), ("receding", drec[pos], erec[pos])):
            for ab in _sign_changes(v[pos], y, e):
                flips.setdefault(ab, []).append(name)
        for (a, b), names in flips.items():
            ax.plot([], [], " ", label=f"{' and '.join(names)}: sign change\nbetween {sp.short(a)} and {sp.short(b)}")
        sp.secondary(ax)
        _legend(ax, loc="best", fontsize=7.5, frameon=True, framealpha=0.85, edgecolor="none")
    _suptitle(fig, _title(s))
    return _save(plt, fig, path)


def plot_rotation(plt, s: SceneData, path: Path) -> Path:
    """Δθ against the ridge rotation Δφ_rot: the diagonal when the Neumann triangle is rigid."""
    fig, ax = _figure(plt, figsize=(4.8, 4.8))
    ok = s.converged
    for line, color, marker in (("front", _ADV, "o"), ("rear", _REC, "s")):
        d = getattr(s, line)
        _errorbar(ax, d["delta_rotation"][ok], d["delta_theta"][ok], d["delta_theta_error"][ok], marker, ms=4,
                  color=color, mfc="none" if line == "rear" else color, label=line)
    both = np.concatenate([s.front["delta_rotation"][ok], s.rear["delta_rotation"][ok]])
    if both.size and np.isfinite(both).any():
        lim = 1.1 * np.nanmax(np.abs(both)) or 1.0
        ax.plot([-lim, lim], [-lim, lim], "-", color=_LAW, lw=0.8, label=r"$\Delta\theta = \Delta\phi_{rot}$")
    ax.set_xlabel(r"ridge rotation $\Delta\phi_{rot}$ (rad)")
    ax.set_ylabel(r"$\Delta\theta$ (rad)")
    _suptitle(fig, _title(s))
    _legend(ax, fontsize=8)
    return _save(plt, fig, path)


def _bulk_range(x, profiles, lo: float = 2.0, hi: float = 98.0) -> tuple[float, float]:
    """The lo … hi percentiles of the profiles' values, each sample weighted by the length of x it
    stands for (the output mesh is dense at the line: by count, the singular tip would be the bulk)."""
    w = np.abs(np.gradient(np.asarray(x, dtype=float)))
    vals, weights = [], []
    for y in profiles:
        ok = np.isfinite(y)
        vals.append(y[ok])
        weights.append(w[ok])
    vals, weights = np.concatenate(vals), np.concatenate(weights)
    if not vals.size:
        return (-1.0, 1.0)
    order = np.argsort(vals)
    cum = np.cumsum(weights[order])
    cum = (cum - 0.5 * weights[order]) / cum[-1]
    a, b = np.interp([lo / 100, hi / 100], cum, vals[order])
    return float(a), float(b)


def _strain_panel(ax, x, p, drawn: list[tuple[int, tuple]], speeds: _Speeds) -> None:
    """ε(x) over the bulk of its values; what the small-strain model does not cover is shaded (|ε| >
    SMALL_STRAIN) or marked (1 + ε ≤ 0), and the values off the scale are written out."""
    eps = [p["eps"][i] for i, _ in drawn]
    finite = [e[np.isfinite(e)] for e in eps]
    if not any(f.size for f in finite):
        return
    lo, hi = min(float(f.min()) for f in finite if f.size), max(float(f.max()) for f in finite if f.size)
    blo, bhi = _bulk_range(x, eps)
    pad = 0.25 * max(bhi - blo, 1e-12)
    ylo, yhi = min(blo - pad, 0.0), max(bhi + pad, 0.0)
    clipped = hi - lo > 2.5 * (yhi - ylo)   # only where the extremes would squeeze the bulk (a singular tip)
    if not clipped:
        ylo, yhi = lo - 0.05 * (hi - lo), hi + 0.05 * (hi - lo)
    ax.set_ylim(ylo, yhi)
    big = 1e6 * max(abs(lo), abs(hi), 1.0)
    notes = []
    if max(abs(lo), abs(hi)) > SMALL_STRAIN:
        ax.axhspan(SMALL_STRAIN, big, color="#f4a261", alpha=0.18, lw=0,
                   label=rf"$|\varepsilon| > {SMALL_STRAIN:g}$: outside the small-strain model"
                   + ("" if yhi > SMALL_STRAIN or ylo < -SMALL_STRAIN else " (beyond the scale shown)"))
        ax.axhspan(-big, -SMALL_STRAIN, color="#f4a261", alpha=0.18, lw=0)
    if lo <= -1.0:
        ax.axhspan(-big, -1.0, color="#9b2226", alpha=0.25, lw=0)
        ax.plot([], [], "x", color="0.2", ms=6, mew=1.6, label=r"$1 + \varepsilon \leq 0$ (the surface folds over)"
                + (", marked at the lower edge" if ylo > -1.0 else ""))
    for (i, color), e in zip(drawn, eps):
        parts = []
        out = np.isfinite(e) & (np.abs(e) > SMALL_STRAIN)
        if out.any():
            parts.append(f"|ε| > {SMALL_STRAIN:g} within |x| ≤ {float(np.max(np.abs(x[out]))):.2g} γ/G of the line")
        inverted = np.isfinite(e) & (e <= -1.0)
        if inverted.any():
            ax.plot(x[inverted], np.full(inverted.sum(), ylo), "x", color=color, ms=6, mew=1.6, clip_on=False)
            reach = float(np.max(np.abs(x[inverted])))
            parts.append(f"1 + ε ≤ 0 at {inverted.sum()} points (×), |x| ≤ {reach:.2g} γ/G")
        if clipped:
            for k, edge, arrow in ((int(np.nanargmax(e)), yhi, "^"), (int(np.nanargmin(e)), ylo, "v")):
                if (arrow == "^" and e[k] > yhi) or (arrow == "v" and e[k] < ylo):
                    ax.plot([x[k]], [edge], arrow, color=color, ms=5, clip_on=False)
                    parts.append(f"{'max' if arrow == '^' else 'min'} ε = {e[k]:.3g} at x = {x[k]:.2g} γ/G "
                                 f"({'▲' if arrow == '^' else '▼'}, off scale)")
        if parts:
            parts[0] = f"v = {speeds.short(p['velocity'][i])}: " + parts[0]
            notes.append(_fit_text(ax.figure, [q + ";" for q in parts[:-1]] + parts[-1:], " ", 7,
                                   0.82 * ax.figure.get_figwidth() * ax.figure.dpi))
    if notes:   # under the axes, where no curve runs
        ax.annotate("\n".join(notes), xy=(0.0, 0.0), xycoords="axes fraction", xytext=(0, -34),
                    textcoords="offset points", ha="left", va="top", fontsize=7, color="0.2")


def plot_profiles(plt, s: SceneData, path: Path) -> Path:
    """φ(x), h(x) and ε(x) of the front line at the stored speeds, with their error bands."""
    sp = _speeds_of(s)
    p = s.profiles
    fig, axes = _figure(plt, 3, 1, figsize=(6.4, 8.2), sharex=True)
    x = p["x"]
    cmap = plt.get_cmap("viridis")
    nv = len(p["velocity"])
    drawn = []
    for i, v in enumerate(p["velocity"]):
        if p["status"][i] != 0:
            continue
        color = cmap(i / max(nv - 1, 1) * 0.85)
        drawn.append((i, color))
        left, right = x < 0, x > 0
        for ax, key in ((axes[0], "phi"), (axes[1], "h"), (axes[2], "eps")):
            y = p[key][i]
            err = p.get(f"{key}_error")
            for k, side in enumerate((left, right)):
                ax.plot(x[side], y[side], color=color, label=f"v = {sp.text(v)}" if key == "phi" and k == 0
                        else None)
                if err is not None and np.isfinite(err[i][side]).any():
                    e = np.nan_to_num(np.abs(err[i][side]))
                    ax.fill_between(x[side], y[side] - e, y[side] + e, color=color, alpha=0.3, lw=0)
        axes[0].plot([0, 0], [p["phi_minus"][i], p["phi_plus"][i]], ":", color=color, lw=0.8)
    for ax in axes:
        ax.axvline(0.0, color="0.6", lw=0.6)
    axes[0].set_ylabel(r"surface angle $\phi$ (rad)")
    axes[1].set_ylabel(r"height $h - h(0)$ ($\gamma/G$)")
    passive = s.attrs.get("method") == "nonlinear" and not _has_shuttleworth(s)   # constant tensions
    axes[2].set_ylabel("passive surface strain $\\varepsilon$" if passive else r"surface strain $\varepsilon$")
    axes[2].set_xlabel(r"position from the contact line $x$ ($\gamma/G$); liquid at $x<0$")
    if not np.isfinite(p["eps"]).any():
        reason = s.profile_attrs.get("eps_undefined", "")
        axes[2].text(0.5, 0.5, "no surface strain in the linear theory\n(tangential traction is second order)"
                     if not reason else "\n".join(_wrap_words(reason, 70)), transform=axes[2].transAxes,
                     ha="center", va="center", fontsize=9, color="0.3")
        axes[2].set_yticks([])
    else:
        _strain_panel(axes[2], x, p, drawn, sp)
        if axes[2].get_legend_handles_labels()[0]:
            axes[2].legend(fontsize=7, loc="lower left")
    axes[0].legend(fontsize=8)
    _suptitle(fig, _title(s) + ", front line")
    fig.align_ylabels(axes)
    return _save(plt, fig, path)


def _has_shuttleworth(s: SceneData) -> bool:
    sv, sl = np.asarray(s.attrs.get("gamma_SV", [0, 0, 0])), np.asarray(s.attrs.get("gamma_SL", [0, 0, 0]))
    return bool(np.any(sv[1:] != 0) or np.any(sl[1:] != 0))


def _wrap_words(text: str, width: int) -> list[str]:
    import textwrap

    return textwrap.wrap(text, width)


def plot_overview(plt, scenes: list[SceneData], path: Path) -> Path:
    """Δθ(v) of every scene on one log–log plot: advancing (solid) and receding (−Δθ, dashed), the linear
    theory's small-speed laws (dotted), the critical speeds (vertical, advancing and receding line
    dashed differently), each scene in its colour."""
    sp = _common_speeds(scenes)
    fig, ax = _figure(plt, figsize=(7.0, 5.0))
    cmap = plt.get_cmap("tab10")
    ys, es = [], []
    for s in scenes:
        v, adv, rec = _split(s, "delta_theta")
        _, eadv, erec = _split(s, "delta_theta_error")
        pos = v > 0
        ys += [adv[pos], -rec[pos]]
        es += [eadv[pos], erec[pos]]
    scale = _signed_yscale(ax, np.concatenate(ys) if ys else [], np.concatenate(es) if es else None)
    for i, s in enumerate(scenes):
        color = cmap(i % 10)
        own = _speeds_of(s) if sp.si else sp   # m/s: each scene with its own v*
        v, adv, rec = _split(s, "delta_theta")
        _, eadv, erec = _split(s, "delta_theta_error")
        pos = (v > 0) & (np.isfinite(adv) | np.isfinite(rec))
        if pos.any():
            x = own(v[pos])
            _errorbar(ax, x, adv[pos], eadv[pos], "o-", logy=scale == "log", ms=3, color=color, label=s.name)
            _errorbar(ax, x, -rec[pos], erec[pos], "s--", logy=scale == "log", ms=2.6, color=color, mfc="none",
                      lw=1.0)
            law = _law(s)[pos]
            if np.isfinite(law).any():
                ax.plot(x, law, ":", color=color, lw=1.0)
        _draw_critical(ax, s, own, color=color, label=False)
    ax.set_xscale("log")
    # the key to the styles, in grey
    ax.plot([], [], "o-", ms=3, color="0.4", label=r"advancing, $\Delta\theta$")
    ax.plot([], [], "s--", ms=2.6, mfc="none", color="0.4", label=r"receding, $-\Delta\theta$")
    ax.plot([], [], ":", color=_LAW, label="small-speed laws (linear theory)")
    crit = [(s.name, role, (_speeds_of(s) if sp.si else sp).short(vc)) for s in scenes
            for role, vc in critical_speeds(s)]
    for role in ("advancing", "receding"):
        found = [f"{name} at {text}" for name, r, text in crit if r == role]
        if found:
            ax.plot([], [], **{**_CRIT_STYLE[role], "color": "0.4"},
                    label=f"critical speed, {role} line: " + "; ".join(found))
    ax.set_xlabel(sp.label())
    ax.set_ylabel(r"$\Delta\theta$ advancing, $-\Delta\theta$ receding (rad)")
    sp.secondary(ax)
    _legend(ax, fontsize=7, loc="upper left", frameon=True, framealpha=0.85, edgecolor="none")
    return _save(plt, fig, path)


# ---------------------------------------------------------------------------
# fit files
# ---------------------------------------------------------------------------

def _parameter_text(key: str, p: dict) -> str:
    units = p.get("units", "")
    text = f"{key} = {format_value_error(float(p['value']), float(p['error']))}"
    return text + (f" {units}" if units not in ("", "1", None) else "")


def plot_fit(doc: dict, path: Path) -> Path:
    """A FIT.json: the data with error bars against |v| (advancing and receding), the fitted θ(v) and
    the linear theory's small-speed law, the residuals underneath (rheometry: G′, G″ and the power-law
    gel). A joint fit (θ, θ_S, the rotation) has one column per observable, its residuals underneath.
    Speeds in the data's units, v/v* on top where those are m/s."""
    plt = _pyplot()
    if doc.get("kind") == "rheometry":
        return _plot_rheometry(plt, doc, path)
    if doc.get("observables"):
        return _plot_joint_fit(plt, doc, path)
    fig, (ax, axr) = _figure(plt, 2, 1, figsize=(6.0, 6.0), sharex=True, gridspec_kw={"height_ratios": [3, 1]})
    data = doc.get("data", {})
    v = np.asarray(data.get("v", []), dtype=float)
    theta = np.asarray(data.get("theta_deg", []), dtype=float)
    err = data.get("theta_error_deg")
    res = np.asarray(doc.get("residuals_deg", []), dtype=float)
    sp = _Speeds(data.get("v_units", "v*"), (doc.get("scene") or {}).get("v_star"))
    for sign, name, colour, marker in ((1.0, "advancing", _ADV, "o"), (-1.0, "receding", _REC, "s")):
        pick = np.sign(v) == sign
        if pick.any():
            e = None if err is None else np.asarray(err, dtype=float)[pick]
            ax.errorbar(np.abs(v[pick]), theta[pick], yerr=e, fmt=marker, ms=3.5, color=colour, mfc="none",
                        lw=0.8, label=f"data, {name}")
            axr.errorbar(np.abs(v[pick]), -res[pick], yerr=e, fmt=marker, ms=3.0, color=colour, mfc="none", lw=0.8)
        curve = doc.get("curve", {}).get(name)
        if curve:
            cv = np.abs(np.asarray(curve["v"], dtype=float))
            ax.plot(cv, np.degrees(curve["theta"]), "-", color=colour, lw=1.2, label=f"fit, {name}")
            law = np.asarray([np.nan if x is None else x for x in curve["law"]], dtype=float)
            if np.isfinite(law).any():
                ax.plot(cv, np.degrees(law), ":", color=_LAW, lw=1.0)
    ax.plot([], [], ":", color=_LAW, label=r"linear theory's small-speed asymptote $\propto |v|^n$")
    ax.set_xscale("log")
    ax.set_ylabel(r"liquid angle $\theta$ (deg)")
    red = doc["chi2"] / doc["dof"] if doc.get("dof") else float("nan")
    pieces = [f"{doc.get('scene', {}).get('name', '')}:"] + [_parameter_text(k, p) + ","
                                                            for k, p in doc["parameters"].items()]
    pieces.append(rf"$\chi^2$/dof = {red:.3g}")
    _suptitle(fig, pieces, fontsize=8, sep=" ")
    _legend(ax, fontsize=7)
    _fit_range_box(ax, doc)
    _residual_axis(ax, axr, sp, data)
    return _save(plt, fig, path)


def _residual_axis(ax, axr, sp, data: dict) -> None:
    """A fit figure's residual panel: the zero line, its label, and the speed axis (m/s with v* above, or v*)."""
    axr.axhline(0.0, color="0.6", lw=0.6)
    axr.set_ylabel("data − fit (deg)")
    if sp.si or data.get("v_units", "v*") == "m/s":
        axr.set_xlabel("contact-line speed $|v|$ (m/s)")
        sp.secondary(ax)
    else:
        axr.set_xlabel(r"contact-line speed $|v|/v^*$")


def _fit_range_box(ax, doc: dict) -> None:
    """The fit's own test of the linear theory's range (fitting._linear_range), drawn where it warned."""
    for w in doc.get("warnings") or ():
        if "the linear theory is outside its range" in w:
            m = re.search(r"tip angles up to ([-+0-9.eE]+) rad", w)
            _range_box(ax, float(m.group(1)) if m else None)
            break


_OBSERVABLE_LABEL = {"theta": r"liquid angle $\theta$ (deg)", "theta_s": r"solid opening angle $\theta_S$ (deg)",
                     "rotation": r"ridge rotation $\varphi_\mathrm{rot}$ (deg)"}


def _column(values) -> np.ndarray:
    return np.asarray([np.nan if x is None else x for x in values], dtype=float)


def _plot_joint_fit(plt, doc: dict, path: Path) -> Path:
    """A joint fit's figure: per observable, the data with error bars against |v| (advancing and
    receding), the fitted curve, and its residuals (data − fit) in the panel below."""
    names = list(doc["observables"])
    fig, axes = _figure(plt, 2, len(names), figsize=(4.6 * len(names) + 0.6, 6.0), sharex="col", squeeze=False,
                        gridspec_kw={"height_ratios": [3, 1]})
    data = doc.get("data", {})
    v = np.asarray(data.get("v", []), dtype=float)
    sp = _Speeds(data.get("v_units", "v*"), (doc.get("scene") or {}).get("v_star"))
    for col, name in enumerate(names):
        ax, axr = axes[0, col], axes[1, col]
        laws = False
        values = _column(data.get(f"{name}_deg") or [])
        errors = data.get(f"{name}_error_deg")
        res = _column(doc.get("residuals_by_observable_deg", {}).get(name) or [])
        for sign, branch, colour, marker in ((1.0, "advancing", _ADV, "o"), (-1.0, "receding", _REC, "s")):
            pick = (np.sign(v) == sign) & np.isfinite(values)
            if pick.any():
                e = None if errors is None else _column(errors)[pick]
                ax.errorbar(np.abs(v[pick]), values[pick], yerr=e, fmt=marker, ms=3.5, color=colour, mfc="none",
                            lw=0.8, label=f"data, {branch}")
                axr.errorbar(np.abs(v[pick]), -res[pick], yerr=e, fmt=marker, ms=3.0, color=colour, mfc="none",
                             lw=0.8)
            curve = doc.get("curve", {}).get(branch)
            if curve and name in curve:
                cv = np.abs(np.asarray(curve["v"], dtype=float))
                ax.plot(cv, np.degrees(_column(curve[name])), "-", color=colour, lw=1.2, label=f"fit, {branch}")
                law = _column(curve.get("law") or []) if name == "theta" else np.zeros(0)
                if np.isfinite(law).any():
                    ax.plot(cv, np.degrees(law), ":", color=_LAW, lw=1.0)
                    laws = True
        if laws:
            ax.plot([], [], ":", color=_LAW, label=r"linear theory's small-speed asymptote $\propto |v|^n$")
        ax.set_xscale("log")
        ax.set_ylabel(_OBSERVABLE_LABEL.get(name, name))
        chi2 = (doc.get("chi2_by_observable") or {}).get(name)
        count = (doc.get("n_by_observable") or {}).get(name)
        if chi2 is not None:
            ax.set_title(rf"{name}: {count} values, $\chi^2$ = {chi2:.3g}", fontsize=8)
        _legend(ax, fontsize=7)
        _residual_axis(ax, axr, sp, data)
    _fit_range_box(axes[0, 0], doc)
    red = doc["chi2"] / doc["dof"] if doc.get("dof") else float("nan")
    pieces = [f"{doc.get('scene', {}).get('name', '')}:"] + [_parameter_text(k, p) + ","
                                                            for k, p in doc["parameters"].items()]
    pieces.append(rf"joint $\chi^2$/dof = {red:.3g}")
    _suptitle(fig, pieces, fontsize=8, sep=" ")
    return _save(plt, fig, path)


def _plot_rheometry(plt, doc: dict, path: Path) -> Path:
    fig, (ax, axr) = _figure(plt, 2, 1, figsize=(5.8, 5.4), sharex=True, gridspec_kw={"height_ratios": [3, 1]})
    d, c = doc["data"], doc["curve"]
    omega = np.asarray(d["omega"], dtype=float)
    res = np.asarray(doc["residuals_log"], dtype=float)
    for key, name, colour, marker, part in (("G1", "G′", _ADV, "o", 0), ("G2", "G″", _REC, "s", 1)):
        ax.loglog(omega, d[key], marker, ms=3.5, mfc="none", color=colour, label=f"{name}, data")
        ax.loglog(c["omega"], c[key], "-", color=colour, lw=1.2, label=f"{name}, power-law gel")
        axr.semilogx(omega, -res[part * omega.size:(part + 1) * omega.size], marker, ms=3.0, mfc="none", color=colour)
    p = doc["parameters"]
    pieces = [r"$\mu = G[1 + (i\omega\tau)^n]$:"]
    for key, symbol, units in (("rheology.G", "G", "Pa"), ("rheology.tau", "τ", "s"), ("rheology.n", "n", "")):
        text = f"{symbol} = {format_value_error(float(p[key]['value']), float(p[key]['error']))}"
        pieces.append(text + (f" {units}" if units else "") + ("," if key != "rheology.n" else ""))
    _suptitle(fig, pieces, fontsize=8, sep=" ")
    ax.set_ylabel("modulus (Pa)")
    ax.legend(fontsize=7)
    axr.axhline(0.0, color="0.6", lw=0.6)
    axr.set_ylabel("ln(data / fit)")
    axr.set_xlabel(r"angular frequency $\omega$ (rad/s)")
    return _save(plt, fig, path)


def _save(plt, fig, path: Path) -> Path:
    if fig.get_layout_engine() is None:
        fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return path


def plot_run(root: dict, scenes: list[SceneData], outdir: str | Path) -> list[Path]:
    """Draw every figure of a run into ``outdir``; returns the written paths."""
    plt = _pyplot()
    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    paths = []
    for s in scenes:
        paths.append(plot_delta_theta(plt, s, outdir / f"{s.name}-delta_theta.png"))
        paths.append(plot_theta_s(plt, s, outdir / f"{s.name}-theta_s.png"))
        paths.append(plot_rotation(plt, s, outdir / f"{s.name}-rotation.png"))
        if s.profiles is not None:
            paths.append(plot_profiles(plt, s, outdir / f"{s.name}-profiles.png"))
    if len(scenes) > 1:
        paths.append(plot_overview(plt, scenes, outdir / "all-delta_theta.png"))
    return paths


_METHOD_STYLE = {"truncated": ("#7f7f7f", "s"), "tail": ("#e08214", "^"), "isolated": ("#2166ac", "o"),
                 "graded": ("#1b7837", "D")}


def plot_converge(name: str, study: dict, path: Path) -> Path:
    """Work–precision diagram of a convergence study (actual error against run time, log–log, one
    curve per method and speed) and the observed order against the expected 1 − n."""
    plt = _pyplot()
    cols, attrs = study["columns"], study["attrs"]
    front = cols["line"] == "front"
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(10, 4))
    speeds = sorted(set(cols["velocity"][front]))
    dashes = ["-", "--", ":", "-."]
    graded = bool(np.any(cols["method"] == "graded"))
    for i, v in enumerate(speeds):
        for method, (color, marker) in _METHOD_STYLE.items():
            m = front & (cols["velocity"] == v) & (cols["method"] == method)
            # the periodic methods against the finest graded mesh where there is one (an independent route)
            other = graded and method != "graded" and bool(np.isfinite(cols["independent_error"][m]).any())
            t, err = cols["run_time"][m], cols["independent_error" if other else "actual_error"][m]
            ok = np.isfinite(err) & (err > 0)
            if ok.any():
                ax.loglog(t[ok], err[ok], dashes[i % 4], color=color, marker=marker, ms=4,
                          label=f"{method}, v = {v:g} v*")
            order = cols["order"][m]
            lv = cols["level"][m]
            fin = np.isfinite(order)
            if fin.any():
                bx.plot(lv[fin], order[fin], dashes[i % 4], color=color, marker=marker, ms=4)
    from matplotlib.ticker import NullFormatter

    ax.xaxis.set_minor_formatter(NullFormatter())
    bx.set_ylim(-1.0, 6.0)   # (the graded mesh converges at 3 … 5)
    ax.set_xlabel("run time per point (s)")
    ax.set_ylabel(r"error of $\Delta\theta$ against the finest graded mesh (rad)" if graded
                  else r"actual error of $\Delta\theta$ (rad)")
    ax.set_title(f"{name}: work–precision", fontsize=10)
    ax.legend(fontsize=7)
    bx.axhline(attrs["expected_order"], color="0.3", lw=1, ls="--", label=f"1 − n = {attrs['expected_order']:g}")
    bx.set_xlabel("level k (spacing × 2^(2−k))")
    bx.set_ylabel("observed order")
    bx.set_title("observed convergence order", fontsize=10)
    bx.legend(fontsize=8)
    return _save(plt, fig, path)
