"""Chapter 3 figures, one module per figure group:

* :mod:`undulate.figures.chapter3.actuation`: the preferred wave and the mask (3.3B, 3.4B, analytic);
* :mod:`undulate.figures.chapter3.showcase`: the showcase run (3.5–3.7, Video 3.1);
* :mod:`undulate.figures.chapter3.convergence`: the errors against Δt and N (3.8, 3.10);
* :mod:`undulate.figures.chapter3.runtime`: the runtimes (3.9);
* :mod:`undulate.figures.chapter3.common`: what more than one of them uses.

Every function is ``draw(inputs, options) -> FigureResult``: ``inputs`` are the opened input
datasets by the names declared in ``undulate.pipeline.catalogue.chapter3``, ``options`` the
figure's options (``config["figures"][id]``).  The functions only draw: every number they show
or report comes from the analysis products of :mod:`undulate.analysis.products.chapter3`.

Inputs
======
* Showcase figures (3.5, 3.6, 3.7, Video 3.1): ``showcase_energy`` (analysis product: kinematics,
  field maxima, powers and energies of the cleaned run, see
  :func:`undulate.analysis.products.chapter3.showcase_energy`) and ``showcase`` (the single-run
  aggregate; its fields are drawn in the kymograms and the video, restricted to the samples the
  analysis kept, i.e. its ``t`` coordinate).
* Convergence and runtime figures (3.8, 3.9, 3.10): ``convergence_analysis`` (analysis product
  ``convergence``: errors, fits, saturation levels, runtimes, see
  :func:`undulate.analysis.products.chapter3.convergence`) and ``convergence`` (the sweep aggregate, for
  the sidecar's account of points, failures and provenance).

Options
=======
``fig3_3``: ``c0`` (0.4, 0.8, 1.2, 1.6), ``lam0`` (1.0).  ``fig3_4``: ``s_head`` (0.05),
``s_tail`` (0.95), ``widths`` (0.01, 0.1).  ``video3_1``: ``frames`` (125), ``stride``, ``fps``
(20), ``width``/``height`` (4 in).  ``fig3_8``/``fig3_10``: ``iterate`` (True / False: which
slice of the analysis is drawn), ``fit_orders`` ((1, 2): the BDF orders whose time fits are
drawn and averaged in the sidecar).

Failed points (and dropped samples) are left out, counted in ``n_failed`` and annotated.
"""
