"""gutlab: Game-theoretic Utility Trees, declared in YAML and solved with Gambit."""

__version__ = "0.1.0"
