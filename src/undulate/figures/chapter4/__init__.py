"""Chapter 4 figures: wave kinematics over (a, b) (4.2–4.4), regimes (4.5–4.7), energetics (4.8, 4.9, Video 4.1).

One module per figure group: :mod:`undulate.figures.chapter4.kinematics` (4.2–4.4),
:mod:`undulate.figures.chapter4.regimes` (4.5–4.7), :mod:`undulate.figures.chapter4.energetics` (4.8),
:mod:`undulate.figures.chapter4.basal_metabolism` (4.9, Video 4.1) and :mod:`undulate.figures.chapter4.common`
(what more than one of them uses).

Every draw function takes the named inputs of its catalogue entry
(undulate.pipeline.catalogue.chapter4) — the analysis products of undulate.analysis.products.chapter4 —
and options, and returns a :class:`~undulate.figures.FigureResult`.  Maps are drawn with
:mod:`undulate.figures.maps` in log10 a / log10 b; regime boundaries are the lines the
``regimes`` product stores (never recomputed here).  Failed grid points are marked and counted.

Options (``config["figures"][<id>]``): ``cross`` / ``star`` — the (a, b) of the example runs
(defaults (300, 0.01) for Fig 4.2's cross, (1, 0.01) / (300, 0.01) for Figs 4.3 and 4.4); ``t_range``
of Fig 4.2A ([1, 4]); ``f_max`` of the spectra (4); ``lam_max`` of Fig 4.4's λ axis (3); ``fps`` of
Video 4.1 (4).
"""
