"""Code fingerprints and provenance (undulate.pipeline.provenance)."""

import textwrap

import pytest

from undulate.pipeline import provenance


def test_code_hash_tracks_only_what_the_function_uses(tmp_path, monkeypatch):
    pkg = tmp_path / "undulate"
    (pkg / "figures").mkdir(parents=True)
    (pkg / "figures" / "__init__.py").write_text("class FigureResult:\n    pass\n")
    (pkg / "figures" / "style.py").write_text("THEME = 1\n")
    (pkg / "helpers.py").write_text("def h():\n    return 1\n\n\ndef unused():\n    return 1\n")
    (pkg / "unrelated.py").write_text("X = 1\n")
    src = textwrap.dedent("""
        from .. import helpers
        from . import FigureResult, style
        SIZE = 3

        def _common():
            return helpers.h()

        def _only_b():
            return 2

        def fig1_1(ds, config):
            return _common()

        def fig1_2(ds, config):
            return _only_b()
    """)
    (pkg / "figures" / "chapter1.py").write_text(src)
    monkeypatch.setattr(provenance, "PACKAGE_DIR", pkg)

    def hashes():
        return [provenance.code_hash(f"undulate.figures.chapter1:fig1_{i}") for i in (1, 2)]

    a, b = hashes()
    assert a != b
    (pkg / "figures" / "chapter1.py").write_text(src.replace("return 2", "return 22"))
    assert hashes()[0] == a and hashes()[1] != b  # editing fig1_2's helper leaves fig1_1 alone
    b = hashes()[1]
    (pkg / "unrelated.py").write_text("X = 2\n")
    assert hashes() == [a, b]  # a module it does not import
    (pkg / "helpers.py").write_text("def h():\n    return 1\n\n\ndef unused():\n    return 2\n")
    assert hashes() == [a, b]  # a function of an imported module that neither calls
    (pkg / "helpers.py").write_text("def h():\n    return 2\n\n\ndef unused():\n    return 2\n")
    assert hashes()[0] != a and hashes()[1] == b  # the one fig1_1 calls, through helpers.h
    a = hashes()[0]
    (pkg / "figures" / "style.py").write_text("THEME = 2\n")
    assert a not in hashes() and b not in hashes()  # what an imported module sets at import counts for both
    with pytest.raises(KeyError):
        provenance.code_hash("undulate.figures.chapter1:fig9_9")


def _package(root, files):
    for name, text in files.items():
        path = root / "undulate" / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(textwrap.dedent(text))


def test_the_fingerprint_follows_names_across_modules_and_takes_a_module_whole_where_it_cannot(tmp_path, monkeypatch):
    """Names re-exported by a package face, names module-level tables hold, a module passed on as an
    object, a ``*`` import and a package's ``__init__``: each edit reruns exactly the targets that can run it."""
    _package(
        tmp_path,
        {
            "__init__.py": "",
            "api/__init__.py": "from .impl import used\n",
            "api/impl.py": "def used():\n    return 1\n\n\ndef other():\n    return 1\n",
            "tools.py": "def a():\n    return 1\n\n\ndef b():\n    return 1\n",
            "star.py": "def s():\n    return 1\n",
            "jobs.py": """
                from . import api, tools
                from .star import *

                TABLE = {"first": tools.a}

                def _hook():
                    return 1

                HOOKS = [_hook]

                def via_face():
                    return api.used()

                def via_table(key):
                    return TABLE[key]()

                def passes_module_on(run):
                    return run(tools)

                def unnamed():
                    return s()
            """,
        },
    )
    monkeypatch.setattr(provenance, "PACKAGE_DIR", tmp_path / "undulate")
    targets = ("via_face", "via_table", "passes_module_on", "unnamed")

    def hashes():
        return {t: provenance.code_hash(f"undulate.jobs:{t}") for t in targets}

    def edit(name, old, new):
        path = tmp_path / "undulate" / name
        path.write_text(path.read_text().replace(old, new, 1))
        return hashes()

    before = hashes()

    def changed(after):
        return {t for t in targets if after[t] != before[t]}

    after = edit("api/impl.py", "return 1\n\n\ndef other", "return 2\n\n\ndef other")  # used()
    assert changed(after) == {"via_face"}
    before = after
    after = edit("api/impl.py", "def other():\n    return 1", "def other():\n    return 2")
    assert changed(after) == set()  # nothing calls other(); via_face reaches impl by name, not whole
    before = after
    after = edit("tools.py", "def b():\n    return 1", "def b():\n    return 2")
    assert changed(after) == {"passes_module_on"}  # the module passed on: it may call any of tools
    before = after
    after = edit("tools.py", "def a():\n    return 1", "def a():\n    return 2")
    # the table at module level names tools.a: a statement of jobs, so every target of jobs holds it
    assert changed(after) == set(targets)
    before = after
    after = edit("star.py", "return 1", "return 2")
    assert changed(after) == set(targets)  # a * import: taken whole wherever jobs runs
    before = after
    after = edit("jobs.py", "return 1", "return 2")
    assert changed(after) == set(targets)  # _hook, which a module-level list holds
    inner = provenance.code_hash("undulate.api.impl:used")
    edit("api/__init__.py", "from .impl import used\n", "from .impl import used\n\nMODE = 2\n")
    assert provenance.code_hash("undulate.api.impl:used") != inner  # its package's __init__ runs first


def test_provenance_attrs():
    attrs = provenance.provenance_attrs({"sweeps": {}, "results_dir": "x"})
    assert attrs["config_hash"] == provenance.config_hash({"sweeps": {}, "results_dir": "elsewhere"})
    assert attrs["git_commit"] and attrs["numerics_version"] and attrs["undulate_version"]
    assert attrs["versions"] == provenance.package_versions()


def test_the_bookkeeping_attributes_are_what_the_jobs_write_and_the_figure_cache_ignores_them():
    """One list says which attributes record how a product was made: provenance_attrs writes its RUN_ATTRS
    (and the numerics version, which says what the numbers are), the jobs their JOB_ATTRS; the figure cache
    ignores exactly those, so a product written again with the same numbers is the same input."""
    import numpy as np
    import xarray as xr

    from undulate.pipeline import figure_cache

    written = set(provenance.provenance_attrs({"sweeps": {}}))
    assert written == set(provenance.RUN_ATTRS) | {"numerics_version"}
    assert "numerics_version" not in provenance.BOOKKEEPING_ATTRS
    ds = xr.Dataset({"x": ("i", np.arange(3.0), {"units": "1", "long_name": "x"})})
    base = figure_cache.dataset_digest(ds)
    bookkeeping = {name: f"value of {name}" for name in provenance.BOOKKEEPING_ATTRS}
    assert figure_cache.dataset_digest(ds.assign_attrs(bookkeeping)) == base
    assert figure_cache.dataset_digest(ds.assign_attrs(numerics_version="2")) != base
    assert figure_cache.dataset_digest(ds.assign_attrs(options="{}")) != base  # options change what is drawn


def test_package_versions_are_the_installed_ones_in_the_lock_files_form():
    import platform

    import numpy
    import scipy
    import xarray

    pins = dict(item.split("==") for item in provenance.package_versions().split(", "))
    assert pins["python"] == platform.python_version()
    assert (pins["numpy"], pins["scipy"], pins["xarray"]) == (numpy.__version__, scipy.__version__, xarray.__version__)
    assert set(pins) - {"python"} <= set(provenance.VERSIONED_PACKAGES)


def test_the_headline_and_dependent_sweep_fingerprints_do_not_follow_the_registry():
    """Editing a figure's registry entry must not rerun the headline table or a dependent sweep
    (those rules carry their own entry's hash); the registry is imported where it is used."""
    from undulate.pipeline.provenance import code_sources

    for target in ("undulate.pipeline.products:write_headline", "undulate.pipeline.products:run_dependent_sweep"):
        files = {label.partition(":")[0] for label, _ in code_sources(target)}
        assert "pipeline/products.py" in files and not any(f.startswith("pipeline/catalogue") for f in files), target


def _forget_in_memory(monkeypatch):
    """A new process's view: nothing parsed or hashed yet in memory (the outline cache file is kept)."""
    monkeypatch.setattr(provenance, "_MODULE_CACHE", {})
    monkeypatch.setattr(provenance, "_HASH_CACHE", {})
    monkeypatch.setattr(provenance, "_OUTLINES", None)
    monkeypatch.setattr(provenance, "_OUTLINES_ADDED", set())


def test_outlines_kept_on_disk_give_the_fingerprints_of_a_fresh_parse_and_follow_every_edit(tmp_path, monkeypatch):
    pkg = tmp_path / "undulate"
    (pkg / "figures").mkdir(parents=True)
    (pkg / "figures" / "__init__.py").write_text("")
    (pkg / "figures" / "style.py").write_text("THEME = 1\n")
    src = "from . import style\n\n\ndef _helper():\n    return 1\n\n\ndef fig1_1(ds):\n    return _helper()\n"
    (pkg / "figures" / "chapter1.py").write_text(src)
    monkeypatch.setattr(provenance, "PACKAGE_DIR", pkg)
    target = "undulate.figures.chapter1:fig1_1"

    _forget_in_memory(monkeypatch)
    parsed = provenance.code_hash(target)  # parses and writes the outlines
    cache = provenance._outline_cache_path()
    assert cache.parent == pkg / "__pycache__" and cache.is_file()
    _forget_in_memory(monkeypatch)
    monkeypatch.setattr(provenance, "_outline", lambda *a: pytest.fail("parsed although the outline is kept"))
    assert provenance.code_hash(target) == parsed  # from the kept outlines alone
    monkeypatch.undo()

    # an edit: a new content digest, so a new outline (the one kept for the old text is never used for it)
    (pkg / "figures" / "chapter1.py").write_text(src.replace("return 1", "return 2"))
    _forget_in_memory(monkeypatch)
    monkeypatch.setattr(provenance, "PACKAGE_DIR", pkg)
    edited = provenance.code_hash(target)
    assert edited != parsed
    cache.unlink()
    _forget_in_memory(monkeypatch)
    assert provenance.code_hash(target) == edited  # what a parse without any kept outline gives
    (pkg / "figures" / "style.py").write_text("THEME = 2\n")
    _forget_in_memory(monkeypatch)
    assert provenance.code_hash(target) not in {parsed, edited}  # an imported module's edit counts too


def test_a_re_export_that_loops_ends(tmp_path, monkeypatch):
    """Two modules that re-export a name from each other (Python would refuse to import them): the
    fingerprint still ends, with both modules' statements in it."""
    _package(
        tmp_path,
        {
            "__init__.py": "",
            "a.py": "from .b import x\n\n\ndef f():\n    return x()\n",
            "b.py": "from .a import x\n",
        },
    )
    monkeypatch.setattr(provenance, "PACKAGE_DIR", tmp_path / "undulate")
    labels = {label for label, _ in provenance.code_sources("undulate.a:f")}
    assert {"a.py:f", "a.py:<module>", "b.py:<module>"} <= labels


def test_a_plain_dotted_import_takes_the_module_whole(tmp_path, monkeypatch):
    """``import undulate.pkg.mod`` binds ``undulate``, and ``undulate.pkg.mod.f()`` is a chain of
    attributes the fingerprint does not resolve: the module is held whole, every function of it."""
    _package(
        tmp_path,
        {
            "__init__.py": "",
            "pkg/__init__.py": "",
            "pkg/mod.py": "def f():\n    return 1\n\n\ndef g():\n    return 1\n",
            "user.py": "import undulate.pkg.mod\n\n\ndef run():\n    return undulate.pkg.mod.f()\n",
        },
    )
    monkeypatch.setattr(provenance, "PACKAGE_DIR", tmp_path / "undulate")
    before = provenance.code_hash("undulate.user:run")
    mod = tmp_path / "undulate" / "pkg" / "mod.py"
    mod.write_text(mod.read_text().replace("def g():\n    return 1", "def g():\n    return 2"))
    assert provenance.code_hash("undulate.user:run") != before
