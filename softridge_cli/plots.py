"""Figures of a run file: Δθ(v) with its small-speed law, θ_S(v), Δθ against the
ridge rotation, and the profiles φ(x), h(x), ε(x). PNG, one file per figure.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from .runfile import SceneData

_ADV, _REC, _LAW = "#c0392b", "#2166ac", "0.35"


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    plt.rcParams.update({
        "figure.dpi": 120, "savefig.dpi": 150, "font.size": 10, "axes.grid": True,
        "grid.alpha": 0.3, "legend.frameon": False, "axes.spines.top": False, "axes.spines.right": False,
    })
    return plt


def _split(s: SceneData, key: str):
    """(|v|, advancing values, receding values) over the converged points."""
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


def _title(s: SceneData) -> str:
    a = s.attrs
    sub = "half-space" if math.isinf(a.get("thickness", math.inf)) else f"layer {a['thickness']:.3g} m"
    text = f"{s.name}  (n = {a['n']:.3g}, {a.get('method', '')}, {sub})"
    return text


def _failed_note(ax, s: SceneData) -> None:
    bad = int((~s.converged).sum())
    if bad == s.velocity.size and bad:
        import textwrap

        ax.text(0.5, 0.5, "no point has a result:\n" + "\n".join(textwrap.wrap(s.message[0], 60)),
                transform=ax.transAxes, ha="center", va="center", fontsize=8, color="0.3")
    if bad:
        ax.text(0.02, 0.02, f"{bad} of {s.velocity.size} points without result (see status)",
                transform=ax.transAxes, fontsize=8, color="0.3")


def plot_delta_theta(plt, s: SceneData, path: Path) -> Path:
    """Δθ(v) log–log, advancing and receding, with the small-speed asymptote."""
    fig, ax = plt.subplots(figsize=(5.6, 4.2))
    v, adv, rec = _split(s, "delta_theta")
    pos = v > 0
    if pos.any():
        ax.loglog(v[pos], np.abs(adv[pos]), "o-", ms=3.5, color=_ADV, label=r"advancing, $\Delta\theta$")
        ax.loglog(v[pos], np.abs(rec[pos]), "s--", ms=3.0, color=_REC, mfc="none",
                  label=r"receding, $-\Delta\theta$")
        law = _law(s)[pos]
        if np.isfinite(law).any():
            ax.loglog(v[pos], law, ":", color=_LAW, lw=1.4, label=r"small-speed law $\propto v^n$")
            top = np.nanmax(np.abs(adv[pos])) if np.isfinite(adv[pos]).any() else 1.0
            ax.set_ylim(top=3 * top)
    # the critical speeds (front for v > 0 and rear for v < 0 advance, the others recede), one line each
    drawn: dict = {}
    for line, i, kind in (("front", 0, "advancing"), ("rear", 1, "advancing"), ("front", 1, "receding"),
                          ("rear", 0, "receding")):
        vc = abs(s.critical.get(line, np.full(2, np.nan))[i])
        if np.isfinite(vc):
            drawn.setdefault(f"{vc:.4g}", set()).add(kind)
    for vc, kinds in drawn.items():
        ax.axvline(float(vc), color="0.35", ls="-.", lw=1.0,
                   label=f"critical speed {vc} ({' and '.join(sorted(kinds))})")
    ax.set_xlabel(r"contact-line speed $|v|/v^*$")
    ax.set_ylabel(r"$|\Delta\theta|$ (rad)")
    ax.set_title(_title(s), fontsize=9)
    if ax.get_legend_handles_labels()[0]:
        ax.legend(loc="upper left")
    _failed_note(ax, s)
    return _save(plt, fig, path)


def plot_theta_s(plt, s: SceneData, path: Path) -> Path:
    """Solid opening angle at the tip against speed, and |Δθ_S| log–log where it varies."""
    v, adv, rec = _split(s, "theta_s")
    _, dadv, drec = _split(s, "delta_theta_s")
    pos = v > 0
    varies = pos.any() and np.nanmax(np.abs(np.concatenate([dadv[pos], drec[pos]]))) > 1e-9
    fig, axes = plt.subplots(1, 2 if varies else 1, figsize=(10.4 if varies else 5.6, 4.2), squeeze=False)
    ax = axes[0, 0]
    if pos.any():
        ax.semilogx(v[pos], np.degrees(adv[pos]), "o-", ms=3.5, color=_ADV, label="advancing")
        ax.semilogx(v[pos], np.degrees(rec[pos]), "s--", ms=3.0, color=_REC, mfc="none", label="receding")
    ax.set_xlabel(r"contact-line speed $|v|/v^*$")
    ax.set_ylabel(r"solid angle $\theta_S$ (deg)")
    ax.ticklabel_format(axis="y", useOffset=False)
    ax.set_title(_title(s), fontsize=9)
    if ax.get_legend_handles_labels()[0]:
        ax.legend()
    _failed_note(ax, s)
    if varies:
        ax = axes[0, 1]
        ax.loglog(v[pos], np.abs(dadv[pos]), "o-", ms=3.5, color=_ADV, label=r"advancing, $-\Delta\theta_S$"
                  if np.nanmean(dadv[pos]) < 0 else r"advancing, $\Delta\theta_S$")
        ax.loglog(v[pos], np.abs(drec[pos]), "s--", ms=3.0, color=_REC, mfc="none",
                  label=r"receding, $\Delta\theta_S$" if np.nanmean(drec[pos]) > 0 else r"receding, $-\Delta\theta_S$")
        ref = v[pos] ** s.attrs["n"]
        k = np.nanargmin(v[pos])
        ax.loglog(v[pos], ref * abs(dadv[pos][k]) / ref[k], ":", color=_LAW, label=r"$\propto v^n$")
        ax.set_xlabel(r"contact-line speed $|v|/v^*$")
        ax.set_ylabel(r"$|\Delta\theta_S|$ (rad)")
        ax.legend(loc="upper left")
    return _save(plt, fig, path)


def plot_rotation(plt, s: SceneData, path: Path) -> Path:
    """Δθ against the ridge rotation Δφ_rot: the diagonal when the Neumann triangle is rigid."""
    fig, ax = plt.subplots(figsize=(4.6, 4.4))
    ok = s.converged
    for line, color, marker in (("front", _ADV, "o"), ("rear", _REC, "s")):
        ax.plot(s.__dict__[line]["delta_rotation"][ok], s.__dict__[line]["delta_theta"][ok], marker, ms=4,
                color=color, mfc="none" if line == "rear" else color, label=line, ls="none")
    both = np.concatenate([s.front["delta_rotation"][ok], s.rear["delta_rotation"][ok]])
    if both.size and np.isfinite(both).any():
        lim = 1.1 * np.nanmax(np.abs(both)) or 1.0
        ax.plot([-lim, lim], [-lim, lim], "-", color=_LAW, lw=0.8, label=r"$\Delta\theta = \Delta\phi_{rot}$")
    ax.set_xlabel(r"ridge rotation $\Delta\phi_{rot}$ (rad)")
    ax.set_ylabel(r"$\Delta\theta$ (rad)")
    ax.set_title(_title(s), fontsize=9)
    if ax.get_legend_handles_labels()[0]:
        ax.legend()
    return _save(plt, fig, path)


def plot_profiles(plt, s: SceneData, path: Path) -> Path:
    """φ(x), h(x) and ε(x) of the front line at the stored speeds."""
    p = s.profiles
    fig, axes = plt.subplots(3, 1, figsize=(6.0, 7.6), sharex=True)
    x = p["x"]
    cmap = plt.get_cmap("viridis")
    nv = len(p["velocity"])
    for i, v in enumerate(p["velocity"]):
        if p["status"][i] != 0:
            continue
        color = cmap(i / max(nv - 1, 1) * 0.85)
        label = f"v = {v:.3g} v*"
        left, right = x < 0, x > 0
        for ax, key in ((axes[0], "phi"), (axes[1], "h"), (axes[2], "eps")):
            y = p[key][i]
            ax.plot(x[left], y[left], color=color, label=label if key == "phi" else None)
            ax.plot(x[right], y[right], color=color)
        axes[0].plot([0, 0], [p["phi_minus"][i], p["phi_plus"][i]], ":", color=color, lw=0.8)
    for ax in axes:
        ax.axvline(0.0, color="0.6", lw=0.6)
    axes[0].set_ylabel(r"surface angle $\phi$ (rad)")
    axes[1].set_ylabel(r"height $h - h(0)$ ($\gamma/G$)")
    axes[2].set_ylabel(r"surface strain $\varepsilon$")
    axes[2].set_xlabel(r"position from the contact line $x$ ($\gamma/G$); liquid at $x<0$")
    if not np.isfinite(p["eps"]).any():
        reason = s.profile_attrs.get("eps_undefined", "")
        axes[2].text(0.5, 0.5, "no surface strain in the linear theory\n(tangential traction is second order)"
                     if not reason else reason, transform=axes[2].transAxes, ha="center", va="center",
                     fontsize=9, color="0.3")
        axes[2].set_yticks([])
    axes[0].legend(fontsize=8)
    axes[0].set_title(_title(s) + ", front line", fontsize=9)
    fig.align_ylabels(axes)
    return _save(plt, fig, path)


def plot_overview(plt, scenes: list[SceneData], path: Path) -> Path:
    """Advancing Δθ(v) of every scene on one log–log plot."""
    fig, ax = plt.subplots(figsize=(6.0, 4.4))
    cmap = plt.get_cmap("tab10")
    for i, s in enumerate(scenes):
        v, adv, _ = _split(s, "delta_theta")
        pos = (v > 0) & np.isfinite(adv) & (adv != 0)
        if pos.any():
            ax.loglog(v[pos], np.abs(adv[pos]), "o-", ms=3, color=cmap(i % 10), label=s.name)
            law = _law(s)[pos]
            if np.isfinite(law).any():
                ax.loglog(v[pos], law, ":", color=cmap(i % 10), lw=1.0)
    ax.plot([], [], ":", color=_LAW, label="small-speed laws (linear theory)")
    ax.set_xlabel(r"contact-line speed $|v|/v^*$")
    ax.set_ylabel(r"advancing $\Delta\theta$ (rad)")
    ax.legend(fontsize=8)
    return _save(plt, fig, path)


def plot_fit(doc: dict, path: Path) -> Path:
    """A FIT.json: the data with error bars against |v| (advancing and receding), the fitted θ(v) and
    the small-speed law, the residuals underneath (rheometry: G′, G″ and the power-law gel)."""
    plt = _pyplot()
    if doc.get("kind") == "rheometry":
        return _plot_rheometry(plt, doc, path)
    fig, (ax, axr) = plt.subplots(2, 1, figsize=(5.8, 5.6), sharex=True, gridspec_kw={"height_ratios": [3, 1]})
    data = doc.get("data", {})
    v = np.asarray(data.get("v", []), dtype=float)
    theta = np.asarray(data.get("theta_deg", []), dtype=float)
    err = data.get("theta_error_deg")
    res = np.asarray(doc.get("residuals_deg", []), dtype=float)
    units = data.get("v_units", "v*")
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
    ax.plot([], [], ":", color=_LAW, label=r"small-speed law $\propto v^n$")
    ax.set_xscale("log")
    ax.set_ylabel(r"liquid angle $\theta$ (deg)")
    fitted = ", ".join(f"{k} = {p['value']:.4g} ± {p['error']:.2g} {p['units']}" for k, p in doc["parameters"].items())
    red = doc["chi2"] / doc["dof"] if doc.get("dof") else float("nan")
    ax.set_title(f"{doc['scene'].get('name', '')}: {fitted}\n" + rf"$\chi^2$/dof = {red:.3g}", fontsize=8)
    ax.legend(fontsize=7)
    axr.axhline(0.0, color="0.6", lw=0.6)
    axr.set_ylabel("data − fit (deg)")
    axr.set_xlabel(f"contact-line speed |v| ({units})")
    return _save(plt, fig, path)


def _plot_rheometry(plt, doc: dict, path: Path) -> Path:
    fig, (ax, axr) = plt.subplots(2, 1, figsize=(5.6, 5.2), sharex=True, gridspec_kw={"height_ratios": [3, 1]})
    d, c = doc["data"], doc["curve"]
    omega = np.asarray(d["omega"], dtype=float)
    res = np.asarray(doc["residuals_log"], dtype=float)
    for key, name, colour, marker, part in (("G1", "G′", _ADV, "o", 0), ("G2", "G″", _REC, "s", 1)):
        ax.loglog(omega, d[key], marker, ms=3.5, mfc="none", color=colour, label=f"{name}, data")
        ax.loglog(c["omega"], c[key], "-", color=colour, lw=1.2, label=f"{name}, power-law gel")
        axr.semilogx(omega, -res[part * omega.size:(part + 1) * omega.size], marker, ms=3.0, mfc="none", color=colour)
    p = doc["parameters"]
    ax.set_title(rf"$\mu = G[1 + (i\omega\tau)^n]$: G = {p['rheology.G']['value']:.4g} ± "
                 f"{p['rheology.G']['error']:.2g} Pa, τ = {p['rheology.tau']['value']:.4g} ± "
                 f"{p['rheology.tau']['error']:.2g} s, n = {p['rheology.n']['value']:.3f} ± "
                 f"{p['rheology.n']['error']:.2g}", fontsize=8)
    ax.set_ylabel("modulus (Pa)")
    ax.legend(fontsize=7)
    axr.axhline(0.0, color="0.6", lw=0.6)
    axr.set_ylabel("ln(data / fit)")
    axr.set_xlabel(r"angular frequency $\omega$ (rad/s)")
    return _save(plt, fig, path)


def _save(plt, fig, path: Path) -> Path:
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
