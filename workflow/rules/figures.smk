# One rule per registered output (undulate.pipeline.catalogue), named by its id:
# fig4_2 -> results/figures/fig4_2.{pdf,png} (videos: .gif) plus the sidecar fig4_2.json.
# `params.code` fingerprints the code that draws and saves it (undulate.pipeline.provenance.code_hash of
# Figure.code), so editing one plotting function reruns only the figures that call it; nothing here can
# rerun a simulation.
# `params.entry` hashes the figure's registry entry (undulate.pipeline.catalogue.entry_hash).


for _fig in catalogue.FIGURES:

    rule:
        name:
            _fig.id
        input:
            **input_paths(_fig.inputs),
        output:
            **figure_outputs(_fig),
        log:
            results("logs", "figures", f"{_fig.id}.log"),
        conda:
            CONDA_ENV
        threads: 1
        resources:
            runtime=RESOURCES["figure_runtime"],
            mem_mb=RESOURCES["figure_mem_mb"],
        params:
            figure_id=_fig.id,
            code=deferred_code_hash(*_fig.code),
            entry=catalogue.entry_hash(_fig),
            options=(config.get("figures") or {}).get(_fig.id) or {},
        script:
            "../scripts/figure.py"
