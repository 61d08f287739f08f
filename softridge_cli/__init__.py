"""softridge: travelling wetting ridges and dynamic contact angles on soft viscoelastic solids."""

from importlib.metadata import PackageNotFoundError, version as _version

try:
    __version__ = _version("softridge")
except PackageNotFoundError:  # running from a source tree that is not installed
    __version__ = "0.1.0"

__all__ = ["__version__"]
