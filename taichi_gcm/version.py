"""The package's version, in a module of its own so that the run directory's provenance can
name it without importing the package root (which sits above every layer)."""

__version__ = "0.2.0"   # the one place; pyproject.toml and taichi_gcm.__version__ read it
