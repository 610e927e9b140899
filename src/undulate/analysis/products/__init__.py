"""Registry adapters: one function per analysis product, ``(inputs, options) -> xr.Dataset``.

Each function here is what an entry of ``undulate.pipeline.catalogue`` names as its ``compute``:
it takes the opened input datasets by name and the product's options, calls the concept modules
of :mod:`undulate.analysis` (waves, regimes, costs, optima, convergence, showcase, …) and returns
the labelled product.  The headline rows that read the products are in
:mod:`undulate.analysis.expectations`.  Concept modules never import this package.
"""
