# One rule per thesis figure, named by its number: fig3_5 -> results/figures/fig3_5.{pdf,png}
# plus the sidecar results/figures/fig3_5.json (inputs, failed points, provenance).
# Every rule calls undulate.figures.make_figure(name, inputs, outputs, config) through
# draw_figure().  `params.code` is a fingerprint of the code that draws that figure
# (undulate.pipeline.provenance.figure_code_hash), so editing one plotting function reruns only its
# figure, and nothing here can rerun a simulation.
from undulate.pipeline.provenance import figure_code_hash


def figure_outputs(name, formats=("pdf", "png")):
    out = {fmt: results("figures", f"{name}.{fmt}") for fmt in formats}
    out["sidecar"] = results("figures", f"{name}.json")
    return out


def figure_params(name):
    return {
        "code": lambda wc: figure_code_hash(name),
        "options": (config.get("figures") or {}).get(name, {}),
    }


SHOWCASE = results("sweeps/showcase.nc")
CONVERGENCE = results("sweeps/convergence.nc")

FIGURES = ["fig3_3", "fig3_4", "fig3_5", "fig3_6", "fig3_7", "fig3_8", "fig3_9", "fig3_10", "video3_1"]
FIGURE_TARGETS = [
    path
    for name in FIGURES
    for path in figure_outputs(name, ("gif",) if name.startswith("video") else ("pdf", "png")).values()
]


# Fig 3.3B: body waves for several c0 (analytic, no simulation)
rule fig3_3:
    output:
        **figure_outputs("fig3_3"),
    params:
        **figure_params("fig3_3"),
    resources:
        runtime=RESOURCES["figure_runtime"],
        mem_mb=RESOURCES["figure_mem_mb"],
    run:
        draw_figure("fig3_3", input, output, params)


# Fig 3.4B: actuation mask (analytic, no simulation)
rule fig3_4:
    output:
        **figure_outputs("fig3_4"),
    params:
        **figure_params("fig3_4"),
    resources:
        runtime=RESOURCES["figure_runtime"],
        mem_mb=RESOURCES["figure_mem_mb"],
    run:
        draw_figure("fig3_4", input, output, params)


# Fig 3.5: showcase trajectories and velocities (S0)
rule fig3_5:
    input:
        showcase=SHOWCASE,
    output:
        **figure_outputs("fig3_5"),
    params:
        **figure_params("fig3_5"),
    resources:
        runtime=RESOURCES["figure_runtime"],
        mem_mb=RESOURCES["figure_mem_mb"],
    run:
        draw_figure("fig3_5", input, output, params)


# Fig 3.6: kymograms of curvature, preferred curvature, shear and stretch (S0)
rule fig3_6:
    input:
        showcase=SHOWCASE,
    output:
        **figure_outputs("fig3_6"),
    params:
        **figure_params("fig3_6"),
    resources:
        runtime=RESOURCES["figure_runtime"],
        mem_mb=RESOURCES["figure_mem_mb"],
    run:
        draw_figure("fig3_6", input, output, params)


# Fig 3.7: powers, energies and their balances (S0)
rule fig3_7:
    input:
        showcase=SHOWCASE,
    output:
        **figure_outputs("fig3_7"),
    params:
        **figure_params("fig3_7"),
    resources:
        runtime=RESOURCES["figure_runtime"],
        mem_mb=RESOURCES["figure_mem_mb"],
    run:
        draw_figure("fig3_7", input, output, params)


# Fig 3.8: convergence with Picard iteration (S1)
rule fig3_8:
    input:
        convergence=CONVERGENCE,
    output:
        **figure_outputs("fig3_8"),
    params:
        **figure_params("fig3_8"),
    resources:
        runtime=RESOURCES["figure_runtime"],
        mem_mb=RESOURCES["figure_mem_mb"],
    run:
        draw_figure("fig3_8", input, output, params)


# Fig 3.9: runtimes of our solver (S1)
rule fig3_9:
    input:
        convergence=CONVERGENCE,
    output:
        **figure_outputs("fig3_9"),
    params:
        **figure_params("fig3_9"),
    resources:
        runtime=RESOURCES["figure_runtime"],
        mem_mb=RESOURCES["figure_mem_mb"],
    run:
        draw_figure("fig3_9", input, output, params)


# Fig 3.10: convergence without Picard iteration (S1)
rule fig3_10:
    input:
        convergence=CONVERGENCE,
    output:
        **figure_outputs("fig3_10"),
    params:
        **figure_params("fig3_10"),
    resources:
        runtime=RESOURCES["figure_runtime"],
        mem_mb=RESOURCES["figure_mem_mb"],
    run:
        draw_figure("fig3_10", input, output, params)


# Video 3.1: animation of the showcase swimmer (GIF through matplotlib's Pillow writer)
rule video3_1:
    input:
        showcase=SHOWCASE,
    output:
        **figure_outputs("video3_1", ("gif",)),
    params:
        **figure_params("video3_1"),
    resources:
        runtime=RESOURCES["figure_runtime"],
        mem_mb=RESOURCES["figure_mem_mb"],
    run:
        draw_figure("video3_1", input, output, params)
