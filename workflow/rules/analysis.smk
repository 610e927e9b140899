# Sweep-level analysis, generated from the registry (undulate.pipeline.catalogue): one rule per
# analysis product, results/analysis/<id>.nc; one per dependent sweep (points an analysis chose,
# then simulated), results/sweeps/<id>.nc; and the headline table of every chapter's rows.
# Rerun triggers: `params.code` fingerprints the code a rule runs (undulate.pipeline.provenance.code_hash)
# and `params.entry` hashes its registry entry (undulate.pipeline.catalogue.entry_hash), so editing
# either reruns the rule (tests/workflow/test_rule_fingerprints.py checks every generated rule).
for _product in catalogue.ANALYSES:

    rule:
        name:
            f"analysis_{_product.id}"
        input:
            **input_paths(_product.inputs),
        output:
            results("analysis", f"{_product.id}.nc"),
        log:
            results("logs", "analysis", f"{_product.id}.log"),
        priority: AHEAD_OF_FIGURES
        conda:
            CONDA_ENV
        threads: 1
        resources:
            runtime=_product.resources.get("runtime", RESOURCES["analysis_runtime"]),
            mem_mb=_product.resources.get("mem_mb", RESOURCES["analysis_mem_mb"]),
        params:
            analysis_id=_product.id,
            code=deferred_code_hash(_product.compute),
            entry=catalogue.entry_hash(_product),
            options=(config.get("analysis") or {}).get(_product.options_id) or {},
        script:
            "../scripts/analysis.py"


for _dep in catalogue.DEPENDENT_SWEEPS:

    rule:
        name:
            f"dependent_{_dep.id}"
        input:
            results("analysis", f"{_dep.source}.nc"),
        output:
            results("sweeps", f"{_dep.id}.nc"),
        log:
            results("logs", "sweeps", f"{_dep.id}.log"),
        priority: AHEAD_OF_FIGURES
        conda:
            CONDA_ENV
        threads: _dep.threads
        resources:
            runtime=60,
            mem_mb=2000,
        params:
            **base_sweep_param(_dep),
            sweep_id=_dep.id,
            numerics=config.get("numerics"),
            code=deferred_code_hash("undulate.pipeline.products:run_dependent_sweep"),
            entry=catalogue.entry_hash(_dep),
        script:
            "../scripts/dependent_sweep.py"


HEADLINE_TABLES = [results("analysis", f"{a.id}.nc") for a in catalogue.ANALYSES if a.id.startswith("headline_")]


rule headline:
    input:
        HEADLINE_TABLES,
    output:
        csv=results("tables/headline.csv"),
        md=results("tables/headline.md"),
    log:
        results("logs/headline.log"),
    priority: AHEAD_OF_FIGURES
    conda:
        CONDA_ENV
    threads: 1
    resources:
        runtime=5,
        mem_mb=1000,
    params:
        # the writer, and the row schema and Markdown layout it imports inside the function
        code=deferred_code_hash("undulate.pipeline.products:write_headline", "undulate.analysis.headline"),
    script:
        "../scripts/headline.py"


# Beyond the thesis: the uncertainty table of the Chapter 6 conclusions (undulate.analysis.uncertainty),
# drawn from the analysis product into results/tables/uncertainty.{csv,md} for the report's own section.
rule uncertainty_table:
    input:
        results("analysis", "uncertainty.nc"),
    output:
        csv=results("tables/uncertainty.csv"),
        md=results("tables/uncertainty.md"),
    log:
        results("logs/uncertainty_table.log"),
    priority: AHEAD_OF_FIGURES
    conda:
        CONDA_ENV
    threads: 1
    resources:
        runtime=5,
        mem_mb=1000,
    params:
        # the table writer (rows, number format, the cost line)
        code=deferred_code_hash("undulate.analysis.uncertainty.table:render_table"),
    script:
        "../scripts/uncertainty_table.py"
