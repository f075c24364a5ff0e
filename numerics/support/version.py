"""The package version (one place; ``numerics.__version__`` and pyproject agree, tested)."""

__version__ = "0.11.0"
