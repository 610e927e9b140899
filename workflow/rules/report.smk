# The reproduction report: results/report/index.html, one self-contained page with every
# registered output in thesis order beside its caption, provenance and point counts, plus the
# headline table (undulate.figures.report). Its inputs are the registry's outputs, so a
# registered figure that was not built cannot be left out of the page. `params.code`
# fingerprints the page builder and, through its import of the registry, every title and caption.


localrules:
    report,


rule report:
    input:
        figures=FIGURE_TARGETS,
        headline=rules.headline.output.csv,
        uncertainty=rules.uncertainty_table.output.csv,
    output:
        html=results("report", "index.html"),
        assets=directory(results("report", "assets")),
    log:
        results("logs", "report.log"),
    conda:
        CONDA_ENV
    threads: 1
    resources:
        runtime=5,
        mem_mb=1000,
    params:
        # the results directory, from the headline table's place in it (<results>/tables/headline.csv)
        results_dir=lambda wildcards, input: os.path.dirname(os.path.dirname(input.headline)),
        code=deferred_code_hash("undulate.figures.report:build_report"),
    script:
        "../scripts/report.py"
