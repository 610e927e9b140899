# Sweep-level analysis, generated from the registry (undulate.pipeline.catalogue): one rule per
# analysis product, results/analysis/<id>.nc; one per dependent sweep (points an analysis chose,
# then simulated), results/sweeps/<id>.nc; and the headline table of every chapter's rows.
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
        params:
            analysis_id=_product.id,
            code=code_hash(_product.compute),
            options=(config.get("analysis") or {}).get(_product.id) or {},
        threads: 1
        resources:
            runtime=_product.resources.get("runtime", RESOURCES["analysis_runtime"]),
            mem_mb=_product.resources.get("mem_mb", RESOURCES["analysis_mem_mb"]),
        conda:
            CONDA_ENV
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
        params:
            sweep_id=_dep.id,
            numerics=config.get("numerics"),
        threads: 1
        resources:
            runtime=60,
            mem_mb=2000,
        conda:
            CONDA_ENV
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
    threads: 1
    resources:
        runtime=5,
        mem_mb=1000,
    conda:
        CONDA_ENV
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
    params:
        code=code_hash("undulate.analysis.uncertainty:render_table"),
    threads: 1
    resources:
        runtime=5,
        mem_mb=1000,
    conda:
        CONDA_ENV
    script:
        "../scripts/uncertainty_table.py"
