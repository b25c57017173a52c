"""The documentation names only things that exist: every module, file and ``evoforage.…``
name in the README and in the docstrings and comments of the code is there."""

import ast
import importlib
import io
import re
import tokenize
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
SOURCES = [REPO / "README.md", *sorted((REPO / "evoforage").rglob("*.py")),
           *sorted((REPO / "primitives").rglob("*.py"))]
DOTTED = re.compile(r"\b((?:evoforage|primitives)(?:\.[A-Za-z_][A-Za-z0-9_]*)+)")
PATHS = re.compile(r"`((?:evoforage|primitives|tests|studies|experiments|morphologies|notebooks"
                   r"|automata|docs)/[A-Za-z0-9_./-]*[A-Za-z0-9_])`")


ENTRY_POINT_GROUPS = {"evoforage.sensors", "evoforage.problems"}


def prose(path: Path) -> str:
    """The README, or a module's docstrings and comments (not its code)."""
    text = path.read_text()
    if path.suffix != ".py":
        return text
    parts = [ast.get_docstring(node) or "" for node in ast.walk(ast.parse(text))
             if isinstance(node, (ast.Module, ast.ClassDef, ast.FunctionDef,
                                  ast.AsyncFunctionDef))]
    parts += [tok.string for tok in tokenize.generate_tokens(io.StringIO(text).readline)
              if tok.type == tokenize.COMMENT]
    return "\n".join(parts)


def module_file(name: str) -> Path | None:
    """The repository's source file of module ``name``, if there is one."""
    base = REPO.joinpath(*name.split("."))
    for candidate in (base.with_suffix(".py"), base / "__init__.py"):
        if candidate.is_file():
            return candidate
    return None


def resolves(dotted: str) -> bool:
    """``dotted`` names a module of the repository, or a name defined in one. A module that
    needs an optional extra which is not installed (jax) is read instead of imported."""
    parts = dotted.split(".")
    for cut in range(len(parts), 0, -1):
        path = module_file(".".join(parts[:cut]))
        if path is None:
            continue
        rest = parts[cut:]
        if not rest:
            return True
        try:
            obj = importlib.import_module(".".join(parts[:cut]))
        except ModuleNotFoundError as err:
            if err.name.split(".")[0] in ("evoforage", "primitives"):
                return False
            return len(rest) == 1 and re.search(
                rf"^\s*(def|class)\s+{rest[0]}\b|^{rest[0]}\s*[:=]", path.read_text(), re.M) is not None
        for attr in rest:
            if not hasattr(obj, attr):
                return False
            obj = getattr(obj, attr)
        return True
    return False


def test_named_modules_and_names_exist():
    missing = set()
    for path in SOURCES:
        for name in DOTTED.findall(prose(path)):
            name = name.rstrip(".")
            if name.endswith((".py", ".yaml", ".db")) or name in ENTRY_POINT_GROUPS:
                continue
            if not resolves(name):
                missing.add(f"{path.relative_to(REPO)}: {name}")
    assert not missing, "\n".join(sorted(missing))


def test_named_files_exist():
    missing = set()
    for path in SOURCES:
        for name in PATHS.findall(prose(path)):
            if "*" in name or "NAME" in name or name.endswith("/"):
                continue
            if not (REPO / name).exists():
                missing.add(f"{path.relative_to(REPO)}: {name}")
    assert not missing, "\n".join(sorted(missing))
