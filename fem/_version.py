"""The installed version of the package (a core module, so that anything may import it)."""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("fem")
except PackageNotFoundError:  # running from a source tree that is not installed
    __version__ = "0.0.0+unknown"
