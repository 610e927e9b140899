"""The words a drawn figure shows: every title, axis label, legend entry and text, with a check that no
literal subscript underscore (``f_c``) is left outside math text."""

import re


def texts_of(fig) -> list[str]:
    """Every non-empty string drawn on ``fig``: figure texts (suptitle, supxlabel), and per axes its
    titles, axis labels, texts and legend entries and title."""
    out = [t.get_text() for t in fig.texts]
    for ax in fig.axes:
        out += [ax.get_title(loc=loc) for loc in ("left", "center", "right")]
        out += [ax.get_xlabel(), ax.get_ylabel()]
        out += [t.get_text() for t in ax.texts]
        legend = ax.get_legend()
        if legend is not None:
            out += [t.get_text() for t in legend.get_texts()] + [legend.get_title().get_text()]
    return [t for t in out if t]


def plain_underscores(fig) -> list[str]:
    """The texts of ``fig`` with an underscore outside ``$…$`` (a subscript the reader sees as ``_``)."""
    return [t for t in texts_of(fig) if "_" in re.sub(r"\$[^$]*\$", "", t)]
