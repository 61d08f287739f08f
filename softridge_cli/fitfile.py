"""FIT.json: the parameters of a fit with their errors and correlations, its χ², the resolved scene
and where the data came from (schema in docs/file-format.md). Written atomically."""

from __future__ import annotations

import json
import math
import os
from pathlib import Path

import numpy as np

from .fitting import FitResult
from .outputs import temporary_beside

FORMAT = "softridge-fit"
FORMAT_VERSION = 1


class FitFileError(ValueError):
    """A file that is not a softridge fit or cannot be read."""


def _plain(x):
    """JSON-safe values: numpy scalars and arrays as Python numbers and lists, non-finite as None."""
    if isinstance(x, dict):
        return {str(k): _plain(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_plain(v) for v in x]
    if isinstance(x, np.ndarray):
        return _plain(x.tolist())
    if isinstance(x, (np.generic,)):
        return _plain(x.item())
    if isinstance(x, float) and not math.isfinite(x):
        return None
    return x


def _degrees(values):
    return None if values is None else [math.degrees(x) for x in values]


def fit_document(result: FitResult, data, provenance: dict) -> dict:
    """The FIT.json content of a converged fit to the Measurements ``data``. Data with more than
    theta at every row add the fields of the joint fit (``observables``, the residuals and χ² of
    each observable, their data columns); theta-only data give the plain contact-angle document."""
    params = {p.key: {"value": float(v), "error": float(e), "units": p.units}
              for p, v, e in zip(result.parameters, result.value, result.error)}
    joint = not data.theta_only
    if not joint:
        note = ("standard errors from the Jacobian with the data's theta_error" if result.weighted else
                "standard errors from the Jacobian, scaled by chi2/dof (the data have no theta_error)")
    else:
        given = ", ".join(f"{name}_error" for name in result.observables)
        note = (f"standard errors from the Jacobian of the joint chi2 with the data's {given}" if result.weighted
                else "standard errors from the Jacobian of the joint chi2, scaled by chi2/dof (the data have no "
                     "errors: one common scatter for every observable)")
    doc = {
        "format": FORMAT, "format_version": FORMAT_VERSION, "kind": "contact-angles",
        "success": result.success, "status": result.status, "message": result.message, "nfev": result.nfev,
        "parameters": params,
        "correlation": result.correlation,
        "chi2": result.chi2, "dof": result.dof, "n_points": result.n_points,
        "weighted": result.weighted,
        "errors_note": note,
        "residuals_deg": [math.degrees(r) for r in result.residuals],
    }
    if joint:
        doc["observables"] = list(result.observables)
        doc["residuals_by_observable_deg"] = {name: _degrees(result.residual_parts[name])
                                              for name in result.observables}
        doc["chi2_by_observable"] = dict(result.chi2_parts)
        doc["n_by_observable"] = {name: int(data.measured(name).sum()) for name in result.observables}
    doc.update({
        "warnings": result.warnings,
        "neumann": result.neumann,
        "curve": result.curve,
        "scene": result.scene.si_attributes(),
        "data_files": list(data.files),
        "data": {"v": data.v, "theta_deg": [math.degrees(t) for t in data.theta],
                 "theta_error_deg": None if data.theta_error is None else [math.degrees(e) for e in data.theta_error],
                 "v_units": result.scene.settings.get("velocity", {}).get("units", "v*")},
        "provenance": provenance,
    })
    if joint:
        for name in ("theta_s", "rotation"):
            doc["data"][f"{name}_deg"] = _degrees(getattr(data, name))
            doc["data"][f"{name}_error_deg"] = _degrees(data.error(name))
    return _plain(doc)


def rheology_document(fit, data_file, omega, g1, g2, provenance: dict) -> dict:
    """The RHEO.json content of a power-law gel fitted to rheometer data: FIT.json's schema with
    the keys rheology.G, rheology.tau, rheology.n, ready to go into a scene."""
    from .rheology import power_law_moduli

    keys = (("rheology.G", "Pa"), ("rheology.tau", "s"), ("rheology.n", "1"))
    grid = np.geomspace(min(omega) / 2.0, max(omega) * 2.0, 80)
    c1, c2 = power_law_moduli(grid, *fit.value)
    return _plain({
        "format": FORMAT, "format_version": FORMAT_VERSION, "kind": "rheometry",
        "success": fit.success, "status": 1 if fit.success else 0, "message": fit.message, "nfev": fit.nfev,
        "parameters": {k: {"value": float(v), "error": float(e), "units": u}
                       for (k, u), v, e in zip(keys, fit.value, fit.error)},
        "correlation": fit.correlation, "chi2": fit.chi2, "dof": fit.dof, "n_points": fit.n_points,
        "weighted": False,
        "errors_note": "standard errors from the Jacobian of ln G', ln G'' residuals, scaled by chi2/dof",
        "residuals_log": fit.residuals, "warnings": [], "neumann": None,
        "curve": {"omega": grid, "G1": c1, "G2": c2},
        "data_files": [str(data_file)],
        "data": {"omega": omega, "G1": g1, "G2": g2},
        "provenance": provenance,
    })


def write_fit(path: str | Path, doc: dict) -> Path:
    """Write FIT.json atomically (a temporary file renamed into place)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = temporary_beside(path)
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            json.dump(doc, f, indent=2)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


def read_fit(path: str | Path) -> dict:
    """A FIT.json document; FitFileError if it is none."""
    try:
        doc = json.loads(Path(path).read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise FitFileError(f"{path}: not a readable JSON file ({exc})") from None
    if not isinstance(doc, dict) or doc.get("format") != FORMAT:
        raise FitFileError(f"{path}: not a softridge fit file (format {FORMAT!r} missing)")
    return doc
