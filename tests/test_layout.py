"""The layout (README, "Layout"): which package may import which, no package reaching into
another's private modules, no import cycle between modules, no library file over 500 lines,
the dispatch tables that stand in for string comparisons cover their configuration fields,
and the installed package carries the data it needs."""

import ast
import os
import subprocess
import sys
import zipfile

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
# Each package and the project packages it may import (the README's layering, bottom up).
ALLOWED = {
    "diskio": set(),
    "scene": {"diskio"},
    "analytic": {"scene"},
    "reference": {"diskio", "scene", "analytic"},
    "fastpath": {"scene", "analytic"},
    "benchmarks": {"diskio", "scene", "analytic", "reference", "fastpath"},
    "reports": {"diskio", "benchmarks"},
    # renderers outside the suite: the public interface only (scene, and benchmarks.renderers
    # for `Declined`; no private module, checked below)
    "peers": {"diskio", "scene", "benchmarks"},
}
MAX_LINES = 500  # issue 16: "no library file over about 500 lines"


def _modules():
    """{module name: path} of every library module."""
    out = {}
    for pkg in ALLOWED:
        for dirpath, _, files in os.walk(os.path.join(ROOT, pkg)):
            for f in files:
                if f.endswith(".py"):
                    rel = os.path.relpath(os.path.join(dirpath, f), ROOT)[:-3].replace(os.sep, ".")
                    out[rel.removesuffix(".__init__")] = os.path.join(dirpath, f)
    return out


def _read(path):
    with open(path) as f:
        return f.read()


def _imports(name, path, modules=()):
    """(imported module, line) for every import statement in the module, at any depth
    (function-level imports count: they hide cycles just as well). `from pkg import _mod`
    imports the module pkg._mod, and pkg itself only when a name is not such a module."""
    pkg = name if path.endswith("__init__.py") else name.rpartition(".")[0]
    for node in ast.walk(ast.parse(_read(path), path)):
        if isinstance(node, ast.Import):
            for a in node.names:
                yield a.name, node.lineno
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = pkg.split(".")
                base = base[: len(base) - node.level + 1]
                mod = ".".join(base + ([node.module] if node.module else []))
            else:
                mod = node.module
            subs = [f"{mod}.{a.name}" for a in node.names]
            if not all(m in modules for m in subs):
                yield mod, node.lineno
            for m in subs:
                yield m, node.lineno


def test_packages_import_only_the_layers_below():
    bad = []
    for name, path in _modules().items():
        top = name.split(".")[0]
        for mod, line in _imports(name, path):
            other = mod.split(".")[0]
            if other in ALLOWED and other != top and other not in ALLOWED[top]:
                bad.append(f"{path}:{line} imports {mod}")
    assert not bad, "\n".join(bad)


# Subpackages private to their package though their names have no underscore: the rooms of
# benchmarks (its public API is `benchmarks` and `benchmarks.renderers`).
PRIVATE_SUBPACKAGES = ("benchmarks.harness", "benchmarks.commands", "benchmarks.bench")


def test_no_package_imports_another_packages_private_modules():
    bad = []
    for name, path in _modules().items():
        top = name.split(".")[0]
        for mod, line in _imports(name, path):
            parts = mod.split(".")
            private = any(p.startswith("_") for p in parts) or any(
                mod == s or mod.startswith(s + ".") for s in PRIVATE_SUBPACKAGES
            )
            if parts[0] in ALLOWED and parts[0] != top and private:
                bad.append(f"{path}:{line} imports {mod}")
    assert not bad, "\n".join(bad)


def test_each_command_is_a_module_of_benchmarks_commands_owning_its_arguments():
    """The commands' room (issue 32): one module per command in `benchmarks.commands`, each with
    HELP, arguments(parser) and run(args); at module level they import only the argument
    types (`benchmarks.harness._args`), never JAX or the rest of the harness, so that the parser
    is built before XLA's device count is set; the CLI's parser is exactly their subcommands.
    A command's logic, where it is long, is the private module beside it (`_regress.py`)."""
    from benchmarks import _cli
    from benchmarks.commands import COMMANDS

    folder = os.path.join(ROOT, "benchmarks", "commands")
    files = sorted(f[:-3] for f in os.listdir(folder) if f.endswith(".py") and f[0] != "_")
    assert sorted(COMMANDS) == files
    for name in COMMANDS:
        path = os.path.join(folder, f"{name}.py")
        tree = ast.parse(_read(path), path)
        top = [n for n in tree.body if isinstance(n, (ast.Import, ast.ImportFrom))]
        assert all(isinstance(n, ast.ImportFrom) and n.level == 2 and n.module == "harness._args"
                   for n in top), (name, [ast.dump(n) for n in top])  # fmt: skip
        defs = {n.name for n in tree.body if isinstance(n, ast.FunctionDef)}
        assert {"arguments", "run"} <= defs, name
        assert any(isinstance(n, ast.Assign) and n.targets[0].id == "HELP" for n in tree.body)
    sub = next(a for a in _cli.parser()._actions if a.dest == "cmd")
    assert list(sub.choices) == list(COMMANDS)
    probe = subprocess.run(
        [sys.executable, "-c", "import sys; from benchmarks import _cli; _cli.parser(); "
         "print('jax' in sys.modules)"],
        capture_output=True, text=True, cwd=ROOT, check=True,
    )  # fmt: skip
    assert probe.stdout.strip() == "False", probe.stdout + probe.stderr


# The rooms of `benchmarks` (issue 32) and the rooms each may import: the interface imports
# none; the machinery the commands share imports the interface; the commands import both; the
# `make bench` scripts, the CLI and the public functions sit on top. `_rayset` is machinery
# (the certification's and the conformance sets' rays) kept at benchmarks._rayset because the
# frozen conformance manifests (benchmarks/conformance/rays-v*.json) name it as their generator.
ROOMS = {
    "interface": ({"benchmarks.renderers", "benchmarks._interface", "benchmarks._results"}, set()),
    "harness": ({"benchmarks.harness", "benchmarks._rayset"}, {"interface"}),
    "commands": ({"benchmarks.commands"}, {"harness", "interface"}),
    "bench": ({"benchmarks.bench"}, {"commands", "harness", "interface", "api"}),
    "cli": ({"benchmarks._cli", "benchmarks.__main__"}, {"commands", "harness"}),
    "api": ({"benchmarks", "benchmarks._api"}, {"harness", "interface"}),
}


def _room(module):
    for room, (members, _) in ROOMS.items():
        if any(module == m or module.startswith(m + ".") and m != "benchmarks" for m in members):
            return room
    return None


def test_benchmarks_rooms_import_only_the_rooms_below():
    """Every module of `benchmarks` is in one room, and imports only the rooms below its own."""
    mods = _modules()
    bench_mods = [n for n in mods if n.split(".")[0] == "benchmarks"]
    homeless = [n for n in bench_mods if _room(n) is None]
    assert not homeless, homeless
    bad = []
    for name in bench_mods:
        room = _room(name)
        for mod, line in _imports(name, mods[name], mods):
            if mod in mods and mod.split(".")[0] == "benchmarks":
                other = _room(mod)
                if other != room and other not in ROOMS[room][1]:
                    bad.append(f"{mods[name]}:{line} ({room}) imports {mod} ({other})")
    assert not bad, "\n".join(bad)
    # and the test sees the rooms: each holds modules, and the commands do import the machinery
    assert {_room(n) for n in bench_mods} == set(ROOMS)


def test_no_import_cycle_between_modules():
    mods = _modules()
    graph = {
        n: {m for m, _ in _imports(n, p, mods) if m in mods and m != n} for n, p in mods.items()
    }
    # A module importing its own package's __init__ closes a cycle through it as well.
    state, stack, cycles = {}, [], []

    def visit(n):
        state[n] = "open"
        stack.append(n)
        for m in sorted(graph[n]):
            if state.get(m) == "open":
                cycles.append(stack[stack.index(m) :] + [m])
            elif m not in state:
                visit(m)
        stack.pop()
        state[n] = "done"

    for n in sorted(graph):
        if n not in state:
            visit(n)
    assert not cycles, "\n".join(" -> ".join(c) for c in cycles)


def test_library_files_stay_small():
    long = {p: n for p in _modules().values() if (n := _read(p).count("\n")) > MAX_LINES}
    assert not long, long


def test_dispatch_tables_cover_their_configuration_fields():
    """Variants are chosen by tables of functions; each table has exactly the values its
    FastConfig field accepts (a value without a function would fail only when used)."""
    from fastpath import _config, _families, _interp, _psi, _psi_table

    # one configuration class per table kind, each a FastConfig with every capability a method
    # (none abstract left), and the thesis's polar arithmetic a program of the psi family
    assert set(_families.FAMILIES) == set(_config.TABLES)
    for cls in _families.FAMILIES.values():
        assert issubclass(cls, _config.FastConfig) and not cls.__abstractmethods__, cls
    arith = {_families.PsiConfig(arithmetic=a).pipeline for a in _config.ARITHMETICS}
    assert arith == {"psi", "psi-polar"}
    assert set(_psi._STORAGE) | {"pipeline"} == set(_config.STORAGES)
    assert set(_psi_table.STEPS) == set(_config.SCHEMES)
    assert set(_psi_table.CROSSINGS) == set(_config.ROOTS)
    assert set(_interp.INTERPOLANTS) == set(_config.INTERPS)
    assert set(_psi.TILT_RULES) == set(_config.TILTS)


def test_status_legend_names_every_status_in_order():
    import diskio
    from scene import Status

    assert list(diskio.STATUS_COLOURS) == [s.name for s in Status]


def test_wheel_ships_the_catalogue_and_baselines_and_runs_from_anywhere(tmp_path):
    """A non-editable install (`pip install` into a user's CI) must carry the scene catalogue,
    the baselines and the conformance ray set as package data and the renderers' entry
    points: the wheel lists them, and the harness, run from the unpacked wheel in another
    directory, lists the whole catalogue and scores a registered renderer on the ray set."""
    dist = tmp_path / "dist"
    p = subprocess.run(
        [sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "-q",
         "-w", str(dist), ROOT],
        capture_output=True, text=True, cwd=tmp_path,
    )  # fmt: skip
    assert p.returncode == 0, p.stderr
    # every data folder declared (pyproject.toml's packages): setuptools warns of one it
    # finds undeclared (benchmarks/scenes/disk was, until 2026-12-23)
    assert "Warning" not in p.stderr + p.stdout, p.stderr
    (wheel,) = dist.glob("*.whl")
    names = zipfile.ZipFile(wheel).namelist()
    scene_dir = os.path.join(ROOT, "benchmarks", "scenes")
    scenes = sorted(f for f in os.listdir(scene_dir) if f.endswith(".toml"))
    disk = sorted(os.listdir(os.path.join(scene_dir, "disk")))  # the disk scenes (issue 31)
    baselines = sorted(os.listdir(os.path.join(ROOT, "benchmarks", "baselines")))
    assert {f"benchmarks/scenes/{f}" for f in scenes} <= set(names)
    assert disk and {f"benchmarks/scenes/disk/{f}" for f in disk} <= set(names)
    assert {f"benchmarks/baselines/{f}" for f in baselines} <= set(names)
    assert "scene/spectra/mallett2019.npz" in names  # the spectral model's data (scene._shift)
    for pkg in ALLOWED:
        assert f"{pkg}/__init__.py" in names, pkg
    site = tmp_path / "site"
    zipfile.ZipFile(wheel).extractall(site)
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    env = dict(os.environ, PYTHONPATH=str(site))
    p = subprocess.run(
        [sys.executable, "-m", "benchmarks", "scenes"],
        capture_output=True, text=True, cwd=elsewhere, env=env,
    )  # fmt: skip
    assert p.returncode == 0, p.stderr
    listed = {line.split()[0] for line in p.stdout.splitlines() if line and not line[0].isspace()}
    assert listed == {f[:-5] for f in scenes}
    # the conformance set ships, and renderers registered by entry point (a peer, by name)
    # resolve from the installed metadata; the console scripts are declared
    conf = sorted(os.listdir(os.path.join(ROOT, "benchmarks", "conformance")))
    assert {f"benchmarks/conformance/{f}" for f in conf} <= set(names)
    (ep,) = [n for n in names if n.endswith(".dist-info/entry_points.txt")]
    eps = zipfile.ZipFile(wheel).read(ep).decode()
    assert "[bh_validation.renderers]" in eps and "weak-field = peers.weak_field:renderer" in eps
    assert "bh-validate = benchmarks._cli:main" in eps
    p = subprocess.run(
        [sys.executable, "-m", "benchmarks", "conformance", "--renderer", "weak-field",
         "--out", str(elsewhere / "conf")],
        capture_output=True, text=True, cwd=elsewhere, env=env,
    )  # fmt: skip
    assert p.returncode == 0, p.stderr
    assert "conformance set rays-v2 (2875 rays" in p.stdout


@pytest.mark.parametrize("pkg", sorted(ALLOWED))
def test_every_package_imports_on_its_own(pkg):
    """Each package imports in a fresh interpreter (no hidden dependence on import order)."""
    p = subprocess.run([sys.executable, "-c", f"import {pkg}"], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
