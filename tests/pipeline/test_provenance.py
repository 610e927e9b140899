"""Code fingerprints and provenance (undulate.pipeline.provenance)."""

import textwrap

from undulate.pipeline import provenance


def test_figure_hash_tracks_only_that_figure(tmp_path, monkeypatch):
    pkg = tmp_path / "undulate"
    (pkg / "figures").mkdir(parents=True)
    (pkg / "figures" / "style.py").write_text("THEME = 1\n")
    (pkg / "helpers.py").write_text("def h():\n    return 1\n")
    # like the real package: the figure module imports its package, whose registry imports it back
    (pkg / "figures" / "__init__.py").write_text("class FigureResult:\n    pass\n\nfrom . import chapter1\n")
    src = textwrap.dedent('''
        from .. import helpers
        from . import FigureResult
        SIZE = 3

        def _common():
            return 1

        def _only_b():
            return 2

        def fig1_1(ds, config):
            return _common()

        def fig1_2(ds, config):
            return _only_b()
    ''')
    (pkg / "figures" / "chapter1.py").write_text(src)
    monkeypatch.setattr(provenance, "PACKAGE_DIR", pkg)
    a, b = provenance.figure_code_hash("fig1_1"), provenance.figure_code_hash("fig1_2")
    assert a != b
    (pkg / "figures" / "chapter1.py").write_text(src.replace("return 2", "return 22"))
    assert provenance.figure_code_hash("fig1_1") == a  # editing fig1_2's helper leaves fig1_1 alone
    assert provenance.figure_code_hash("fig1_2") != b
    (pkg / "helpers.py").write_text("def h():\n    return 2\n")
    assert provenance.figure_code_hash("fig1_1") != a  # an imported package module counts
    a2 = provenance.figure_code_hash("fig1_1")
    (pkg / "figures" / "style.py").write_text("THEME = 2\n")
    assert provenance.figure_code_hash("fig1_1") != a2  # style serves every figure


def test_provenance_attrs():
    attrs = provenance.provenance_attrs({"sweeps": {}, "results_dir": "x"})
    assert attrs["config_hash"] == provenance.config_hash({"sweeps": {}, "results_dir": "elsewhere"})
    assert attrs["git_commit"] and attrs["numerics_version"] and attrs["undulate_version"]
