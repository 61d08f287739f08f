"""Scene-file texts for the tests: one template, the variations as arguments."""

from __future__ import annotations


def scene_toml(name: str, *, sv: str = "[10.0, 0.0, 0.0]", sl: str | None = None,
               velocity: tuple[str, ...] = ("values = [0.01, 1.0, 100.0]",), description: str | None = None,
               extra: str = "") -> str:
    """A water-on-PDMS scene (γ = 0.072 N/m, G = 390 Pa, τ = 0.54 s, n = 0.5) with the given surfaces,
    [velocity] lines and further tables appended as text."""
    lines = [f'name = "{name}"']
    if description is not None:
        lines.append(f'description = "{description}"')
    lines += ["", "[liquid]", "gamma = 0.072", "", "[rheology]", "G = 390.0", "tau = 0.54", "n = 0.5", "",
              "[surface]", f"SV = {sv}", f"SL = {sl or sv}", "", "[velocity]", *velocity]
    return "\n".join(lines) + "\n" + extra
