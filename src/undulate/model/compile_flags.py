"""The floating-point licence of the compiled time step (docs/CHOICES.md, "Compiled time step")."""

from __future__ import annotations

__all__ = ["FASTMATH", "NO_ALLOCATION"]

#: LLVM fast-math flags of every compiled function of the time step: ``contract`` fuses a·b + c into
#: one FMA, ``arcp`` lets x/y become x·(1/y) (the divisions by Δt, h and ĥ in the inner loops) and
#: ``nsz`` ignores the sign of zero.  Not ``nnan``/``ninf``: the step tests for NaN and infinity to
#: report a failed run, which those flags would let the compiler delete.
FASTMATH = {"contract", "arcp", "nsz"}

#: Options of the compiled functions of the time step that allocate nothing: compiled without numba's
#: reference counting (its runtime, NRT), which otherwise counts a reference for every array such a
#: function takes out of a tuple or slices, with an atomic add and a call each time (7 % of a run's
#: time, N = 129; assemble 8.3 -> 7.2-7.3 us in benchmarks/solver_profile.py).  The arrays belong to
#: the caller, which keeps them alive for the call.  numba refuses to compile such a function that
#: would allocate ("NRT required but not enabled"), so a later edit cannot make it leak or free memory
#: silently.
NO_ALLOCATION = {"_nrt": False}
