"""The layers of the code: every import of a project module, at a module's top or inside a function, goes to its own
layer or a lower one; the statistics import only numpy, scipy and the standard library; and no two modules reachable
from ``evaluate.py`` import each other (``scripts/module_graph.py``)."""

import ast
import importlib.util
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
_spec = importlib.util.spec_from_file_location("module_graph", ROOT / "scripts" / "module_graph.py")
module_graph = sys.modules.setdefault("module_graph", importlib.util.module_from_spec(_spec))
_spec.loader.exec_module(module_graph)

# From the bottom. A name stands for its module and, for a package, every module under it; the package
# nico_shake_env stands only for its own __init__, each of its modules and subpackages having an entry.
LAYERS = (
    # 0: the package, its vocabulary (capsules, commands, recordings), the statistics and the shared plumbing
    ("nico_shake_env", "nico_shake_env.version", "nico_shake_env.capsules", "nico_shake_env.commands",
     "nico_shake_env.recording", "nico_shake_env.stats", "nico_shake_env.cli", "nico_shake_env.parallel",
     "nico_shake_env.package_data"),
    # 1: the simulator's physics and audio, and the dataset format
    ("nico_shake_env.physics", "nico_shake_env.audio", "nico_shake_env.dataset"),
    # 2: where clips come from: the backends (simulated, replayed, the real NICO), the recorder, the robot, the demo
    ("nico_shake_env.backends", "nico_shake_env.record", "nico_shake_env.robot", "nico_shake_env.demo"),
    # 3: the sensing core
    ("classifiers",),
    # 4: the env and its wrappers
    ("nico_shake_env.envs", "nico_shake_env.wrappers"),
    # 5: the policies
    ("policies",),
    # 6: evaluation and orchestration
    ("nico_shake_env.evaluation", "nico_shake_env.jobs"),
    # 7: the commands and what checks or measures the rest
    ("train_agent", "evaluate", "benchmarks", "scripts", "tests"),
)
LAYER = {name: n for n, names in enumerate(LAYERS) for name in names}


def layer_of(module: str) -> int | None:
    """The layer of ``module``: its own entry's, else its closest listed package's (never the top package's)."""
    parts = module.split(".")
    for n in range(len(parts), 0, -1):
        name = ".".join(parts[:n])
        if name in LAYER and (n == len(parts) or name != "nico_shake_env"):
            return LAYER[name]
    return None


def test_every_module_has_a_layer_and_imports_only_its_own_and_lower_layers():
    modules = module_graph.project_modules()
    assert len(modules) > 100, sorted(modules)  # the checkout's modules were found
    unplaced = sorted(m for m in modules if layer_of(m) is None)
    assert not unplaced, f"modules in no layer of LAYERS: {unplaced}"
    upward = [f"{m}:{i.line} imports {i.target} (layer {layer_of(i.target)}) from layer {layer_of(m)}"
              + (" inside a function" if i.in_function else "")
              for m in modules for i in module_graph.imports_of(m, modules) if layer_of(i.target) > layer_of(m)]
    assert not upward, "imports of a higher layer:\n" + "\n".join(upward)


def test_the_statistics_import_only_numpy_scipy_and_the_standard_library():
    tree = ast.parse((ROOT / "nico_shake_env" / "stats.py").read_text())
    roots = {a.name.split(".")[0] for n in ast.walk(tree) if isinstance(n, ast.Import) for a in n.names}
    roots |= {n.module.split(".")[0] for n in ast.walk(tree) if isinstance(n, ast.ImportFrom) and n.level == 0}
    assert not any(isinstance(n, ast.ImportFrom) and n.level for n in ast.walk(tree))
    assert roots - {"numpy", "scipy", "__future__"} <= sys.stdlib_module_names, roots


def test_no_two_modules_from_evaluate_to_the_table_import_each_other(capsys):
    assert module_graph.main(["evaluate.py"]) == 0, capsys.readouterr().out
    out = capsys.readouterr().out
    assert "nico_shake_env.evaluation.benchmark: " in out and "\nnico_shake_env.envs.shake_v0: " in out
    assert "no cycle" in out


def test_the_graph_names_modules_that_import_each_other_and_longer_cycles(tmp_path):
    (tmp_path / "pkg").mkdir()
    files = {"pkg/__init__.py": "", "pkg/a.py": "from . import b\n", "pkg/b.py": "def f():\n    from .a import x\n",
             "pkg/c.py": "import pkg.d\n", "pkg/d.py": "from pkg import e\n", "pkg/e.py": "from .c import y\n",
             "main.py": "from pkg import a, c\n"}
    for name, text in files.items():
        (tmp_path / name).write_text(text)
    modules = module_graph.project_modules(tmp_path)
    assert module_graph.imports_of("pkg.b", modules) == [module_graph.Import(2, "pkg.a", True)]
    edges = module_graph.graph(["main"], modules)
    assert edges["main"] == ["pkg.a", "pkg.c"]
    assert module_graph.cycles(edges) == ([("pkg.a", "pkg.b")], [["pkg.c", "pkg.d", "pkg.e", "pkg.c"]])
