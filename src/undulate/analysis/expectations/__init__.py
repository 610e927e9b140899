"""Headline expectations: what the thesis states, made comparable, one module per part of the thesis.

``chapter3`` … ``chapter6`` and ``appendix`` each hold the expectations of that part as row builders
named ``rows_<analysis product>`` (one per product they read; a builder that needs two products names
both) and one registry compute function ``headline(inputs, options)`` (analysis ids ``headline_ch3`` …
``headline_ch6``, ``headline_appendix``; undulate.pipeline.catalogue).  Rows, tolerances and verdicts
are built with :mod:`undulate.analysis.headline`; the analyses they read stay in the concept and
chapter modules of :mod:`undulate.analysis`.
"""
