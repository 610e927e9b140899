"""The floating-point licence of the compiled time step (docs/CHOICES.md, "Compiled time step")."""

from __future__ import annotations

__all__ = ["FASTMATH"]

#: LLVM fast-math flags of every compiled function of the time step: ``contract`` fuses a·b + c into
#: one FMA, ``arcp`` lets x/y become x·(1/y) (the divisions by Δt, h and ĥ in the inner loops) and
#: ``nsz`` ignores the sign of zero.  Not ``nnan``/``ninf``: the step tests for NaN and infinity to
#: report a failed run, which those flags would let the compiler delete.
FASTMATH = {"contract", "arcp", "nsz"}
