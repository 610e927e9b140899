"""Chapter 5 outputs: analysis products and figures (see undulate.pipeline.catalogue)."""

from __future__ import annotations

ANALYSES: list = []
DEPENDENT_SWEEPS: list = []
FIGURES: list = []
