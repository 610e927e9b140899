"""Chapter 5 figures: gait modulation over frequency, waveform and viscosity (Figs 5.1–5.8, ext5_pareto),
one module per figure group:

* :mod:`undulate.figures.chapter5.frequency`: frequency modulation at a fixed waveform (5.1);
* :mod:`undulate.figures.chapter5.shape_maps`: the shape-space maps (5.2, 5.5);
* :mod:`undulate.figures.chapter5.optimal_waveforms`: the fastest and optimal waveforms (5.3, 5.7, 5.8);
* :mod:`undulate.figures.chapter5.viscosity`: fixed against adapted frequency, the optima's centrelines (5.4, 5.6);
* :mod:`undulate.figures.chapter5.pareto`: the single strategies against the joint optimum (ext5_pareto);
* :mod:`undulate.figures.chapter5.common`: what more than one of them uses.

Every function is ``draw(inputs, options) -> FigureResult`` with the named inputs of its entry in
undulate.pipeline.catalogue.chapter5: the analysis products of undulate.analysis.products.chapter5 (and
undulate.analysis.pareto), plus the rerun sweep S5_optima for the centrelines of Fig 5.6.  The
functions only draw: optima, normalisations, contour levels of the refined spline maps and regime
lines all come from the analysis.  Failed grid points are marked on the maps and counted.

Conventions of the thesis figures: fastest waveform black cross, optimal waveforms on the speed
levels red dots (squares with BMR), most cost-effective waveform red cross, constant-speed
contours red dashed; speed levels U/Umax coloured with the sequential map and one colour bar.

Options (``config["figures"][<id>]``): ``cot_max`` — upper end of the COT/COT_max colour scale of
the shape maps (3); ``n_snapshots`` — centrelines per panel of Fig 5.6 (6).
"""
