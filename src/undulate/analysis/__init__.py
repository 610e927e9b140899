"""Derived quantities computed from aggregated results (convergence errors, ...)."""

from . import convergence

__all__ = ["convergence"]
