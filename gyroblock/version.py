"""The package version (one definition, read by ``gyroblock.__version__`` and the table metadata)."""

__all__ = ["__version__"]

__version__ = "0.1.0"
