"""Dependencies run one way, downward (issue 13, item 6): every dampopt
module belongs to a layer, and no module imports (at the top or inside a
function) a module of a higher layer, the command line, or a private name of
another module."""

import ast
from pathlib import Path

import dampopt

SRC = Path(dampopt.__file__).parent

#: lowest first; a module may import its own layer and those below
LAYERS = [
    ("errors, arguments and reading files", ["errors", "config.errors", "arguments", "config.yamlfile"]),
    # the compiled-functions cache needs only errors: the responses (physics) use it as the NLPs do
    ("where jobs and functions run (executors, compiled functions)", ["executors", "optimise.compiled"]),
    ("models and their arithmetic", ["models", "models.*"]),
    ("physics", ["physics", "physics.quarter_car", "physics.road", "physics.orifice", "physics.timedomain",
                 "physics.sizing", "physics.response", "physics.modelcheck",
                 "physics.dynamometer", "physics.frequency", "physics.events"]),
    ("design quantities, constraints and objectives", ["constraints", "constraints.*", "objectives"]),
    ("the study (domain)", ["study"]),
    ("optimise", ["optimise", "optimise.*", "physics.sensitivity"]),
    ("config (reading input)", ["config", "config.*"]),
    ("results and progress reports (a loaded result re-reads its study)", ["results", "results.*", "progress"]),
    ("the generated config and result reference", ["config.reference"]),
    ("campaigns", ["campaign", "campaign.*"]),
    ("Python API", ["api"]),
    ("command line", ["cli", "__main__", "__init__"]),
]


def layer_of(module: str) -> int:
    for i, (_, members) in enumerate(LAYERS):  # a module named is in its layer, whatever its package's
        if module in members:
            return i
    for i, (_, members) in enumerate(LAYERS):
        for m in members:
            if m.endswith(".*") and module.startswith(m[:-1]):
                return i
    raise AssertionError(f"dampopt.{module} is in no layer of tests/test_layers.py: add it")


def modules():
    for path in sorted(SRC.rglob("*.py")):
        rel = path.relative_to(SRC).with_suffix("")
        name = ".".join(rel.parts)
        yield name[:-len(".__init__")] if name.endswith(".__init__") else name, path


def is_module(name: str) -> bool:
    path = SRC.joinpath(*name.split("."))
    return path.with_suffix(".py").is_file() or (path / "__init__.py").is_file()


def imports(path: Path):
    """(imported dampopt module, names) for every import in the file, lazy ones
    included; ``from . import report`` (or ``from ..results import report``)
    gives the modules it names, and a name imported from the top-level package
    counts as an import of ``__init__``."""
    package = list(path.relative_to(SRC).parent.parts)
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = package[:len(package) - (node.level - 1)]
                target = ".".join(base + ([node.module] if node.module else []))
            elif node.module and (node.module == "dampopt" or node.module.startswith("dampopt.")):
                target = node.module[len("dampopt."):] if node.module != "dampopt" else ""
            else:
                continue
            names = [a.name for a in node.names]
            for n in names:
                if is_module(f"{target}.{n}" if target else n):
                    yield f"{target}.{n}" if target else n, []
            attributes = [n for n in names if not is_module(f"{target}.{n}" if target else n)]
            if attributes:
                yield target or "__init__", attributes
        elif isinstance(node, ast.Import):
            for a in node.names:
                if a.name.startswith("dampopt."):
                    yield a.name[len("dampopt."):], []


def test_no_import_runs_back_up():
    wrong = []
    for name, path in modules():
        here = layer_of(name)
        for target, _ in imports(path):
            there = layer_of(target)
            if there > here:
                wrong.append(f"{name} ({LAYERS[here][0]}) imports {target} ({LAYERS[there][0]})")
    assert not wrong, "\n".join(wrong)


def test_no_private_name_crosses_a_module():
    wrong = [f"{name} imports {n} from {target}" for name, path in modules()
             for target, names in imports(path) for n in names
             if n.startswith("_") and not n.startswith("__") and target != name]
    assert not wrong, "\n".join(wrong)


def test_every_module_says_what_it_is_for():
    missing = [name for name, path in modules() if name != "__main__" and not ast.get_docstring(ast.parse(path.read_text()))]
    assert not missing, missing
