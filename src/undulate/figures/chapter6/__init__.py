"""Chapter 6 and Appendix A figures: C. elegans (Figs 6.1–6.4, A.1–A.3).

One module per figure group: :mod:`undulate.figures.chapter6.gaits` (6.1, 6.4),
:mod:`undulate.figures.chapter6.water` (6.2), :mod:`undulate.figures.chapter6.inference` (6.3),
:mod:`undulate.figures.chapter6.appendix` (A.1–A.3) and :mod:`undulate.figures.chapter6.common` (what more
than one of them uses).

Each function draws one analysis product of :mod:`undulate.analysis.products.chapter6` (inputs named as in
``undulate.pipeline.catalogue.chapter6``) and computes nothing itself:

==========  ====================  =====================================================================
figure      input(s)              product
==========  ====================  =====================================================================
fig6_1      ``fits``              Eq. 6.1 fits of the Fang-Yen data
fig6_2      ``water``             S6 map, regime lines, frequency line, f_max, f_min(β), β_max
fig6_3      ``inference``         D_I/D(µ), µ_ip, the log-error map and the constant-η line
fig6_4      ``gait``              fastest / optimal waveform against µ with the experimental fits
figA_1      ``geometric``         the geometric model
figA_2      ``shape_water``       shape space in water
figA_3      ``drag_fit``          U(µ) per Kc with the Sznitman / Gagnon data and the Kc fit
==========  ====================  =====================================================================

Colours follow the thesis where it names them (f green, λ blue, A red in Fig 6.1; red optimal
band and black fastest line in Fig 6.4; red f_max and yellow f_min lines in Fig 6.2) and every
line also differs in style or marker, so the figures read in grey.
"""
