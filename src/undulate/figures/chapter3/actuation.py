"""Figs 3.3B and 3.4B: the preferred body wave at t = 0 and the actuation mask (analytic: no run drawn)."""

from __future__ import annotations

import math

import numpy as np

from ...analysis.expectations.chapter3 import (
    THESIS_MASK_WIDTH,
)
from ...model.actuation import body_wave, mask
from ...model.parameters import Parameters
from .. import FigureResult, style
from .common import S_LABEL

__all__ = ["fig3_3", "fig3_4"]


# analytic figures


def fig3_3(inputs, options: dict) -> FigureResult:
    """Fig 3.3B: centrelines whose curvature is the (unmasked) preferred wave at t = 0, several c0."""
    c0s = [float(c) for c in options.get("c0", (0.4, 0.8, 1.2, 1.6))]
    lam0 = float(options.get("lam0", 1.0))
    fig, axes = style.figure(1, 1, width="single", height=3.0, panel_labels=["B"])
    ax = axes[0]
    colours = style.discrete_colours(len(c0s))
    offset = 0.0
    extents = {}
    for c0, col in zip(c0s, colours):
        x, y = body_wave(c0, lam0)
        # rotate so that the head-to-tail vector is horizontal (head on the left)
        phi = math.atan2(x[-1] - x[0], y[-1] - y[0])
        lon = math.cos(phi) * (y - y[0]) + math.sin(phi) * (x - x[0])
        tra = -math.sin(phi) * (y - y[0]) + math.cos(phi) * (x - x[0])
        h = np.ptp(tra)
        offset -= tra.max()
        ax.plot(lon, tra + offset, color=col, lw=1.8)
        ax.plot(lon[0], tra[0] + offset, "o", color=col, ms=3.5)  # head
        ax.text(lon.min() - 0.06, offset, f"$c_0 = {c0:g}$", ha="right", va="center", fontsize=8)
        extents[f"{c0:g}"] = {"transverse": float(h), "head_tail_distance": float(np.hypot(x[-1] - x[0], y[-1] - y[0]))}
        offset -= -tra.min() + 0.12
    ax.set_aspect("equal")
    ax.set_axis_off()
    ax.text(
        0.5,
        0.0,
        rf"$\lambda_0 = {lam0:g}\,L_0$; dot: head ($s = 0$)",
        transform=ax.transAxes,
        ha="center",
        va="top",
        fontsize=7,
    )
    return FigureResult(fig, {"c0": c0s, "lam0": lam0, "extents": extents})


def fig3_4(inputs, options: dict) -> FigureResult:
    """Fig 3.4B: mask σ_H σ_T (Eq. 3.82) with the code's Δs = 0.01 and the thesis text's 0.1."""
    s_head = float(options.get("s_head", 0.05))
    s_tail = float(options.get("s_tail", 0.95))
    widths = [float(w) for w in options.get("widths", (0.01, 0.1))]
    s = np.linspace(0, 1, 1001)
    fig, axes = style.figure(1, 1, width="single", height=2.4, panel_labels=["B"])
    ax = axes[0]
    styles = ["-", "--", ":", "-."]
    used = Parameters().mask_width  # the width every run uses (docs/CHOICES.md E4)
    at_ends = {}
    labels = {}
    for w, ls in zip(widths, styles):
        m = mask(s, s_head, s_tail, w)
        which = " (used)" if math.isclose(w, used) else " (thesis §3.4.1)" if math.isclose(w, THESIS_MASK_WIDTH) else ""
        labels[f"{w:g}"] = rf"$\Delta s = {w:g}${which}"
        ax.plot(s, m, ls, color="black" if ls == "-" else "0.45", label=labels[f"{w:g}"])
        at_ends[f"{w:g}"] = {"s=0": float(m[0]), "s=1": float(m[-1]), "max": float(m.max())}
    for x, name, side in ((s_head, "s_H", 1), (s_tail, "s_T", -1)):
        ax.axvline(x, color="0.7", lw=0.7, ls=":")
        # named low inside the panel, on the side of the line away from the end, where no curve passes
        ax.annotate(
            rf"${name} = {x:g}$",
            xy=(x, 0.1),
            xycoords=("data", "axes fraction"),
            xytext=(3 * side, 0),
            textcoords="offset points",
            ha="left" if side > 0 else "right",
            va="center",
            fontsize=7,
            color="0.35",
        )
    ax.set_xlabel(S_LABEL)
    ax.set_ylabel(r"$\sigma_H(s)\,\sigma_T(s)$")
    ax.set_xlim(0, 1)
    ax.set_ylim(-0.02, 1.05)
    style.place_clear(ax, lambda loc: ax.legend(loc=loc, fontsize=7), locations=("center", "lower center"))
    notes = ["thesis text Δs = 0.1 violates zero end torque (E4); code value 0.01 is the default"]
    return FigureResult(
        fig,
        {"s_head": s_head, "s_tail": s_tail, "mask": at_ends, "used_width": used, "labels": labels, "notes": notes},
    )
