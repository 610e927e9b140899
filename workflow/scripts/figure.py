from undulate.figures import render_figure

render_figure(
    snakemake.params.figure_id,
    dict(snakemake.input.items()),
    {key: path for key, path in snakemake.output.items() if key != "sidecar"},
    snakemake.output.sidecar,
    snakemake.params.options,
    config=snakemake.config,
    code_hash=snakemake.params.code,
    log=snakemake.log[0],
)
