"""Every public function of the package (named in a module's ``__all__``) carries type hints.

mypy (run by ``make test``) checks lang, network and sim strictly and the rest of the package leniently; a
lenient module does not require annotations, so this test keeps the public API of every subpackage annotated.
"""

import ast
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "snnctl"

#: Public functions still without full annotations, as ``path:function``: the fit entry points, whose
#: signatures are being reworked with the search core. Annotate them, then delete their names here.
NOT_YET_TYPED: set[str] = set()


def _exported(tree):
    for node in tree.body:
        target = node.targets[0] if isinstance(node, ast.Assign) else getattr(node, "target", None)
        if isinstance(target, ast.Name) and target.id == "__all__":
            return set(ast.literal_eval(node.value))
    return set()


def _missing(fn):
    """The parameters (and ``->`` for the return) of ``fn`` without an annotation."""
    a = fn.args
    params = [p for p in a.posonlyargs + a.args + a.kwonlyargs if p.arg not in ("self", "cls")]
    params += [p for p in (a.vararg, a.kwarg) if p is not None]
    out = [p.arg for p in params if p.annotation is None]
    if fn.returns is None and fn.name != "__init__":
        out.append("->")
    return out


def _public_functions():
    for path in sorted(PACKAGE.rglob("*.py")):
        if "vendor" in path.parts:
            continue
        tree = ast.parse(path.read_text(encoding="utf-8"))
        exported = _exported(tree)
        rel = path.relative_to(ROOT).as_posix()
        for node in tree.body:
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)) and node.name in exported:
                yield f"{rel}:{node.name}", node
            elif isinstance(node, ast.ClassDef) and node.name in exported:
                for item in node.body:
                    if isinstance(item, ast.FunctionDef) and (not item.name.startswith("_")
                                                              or item.name in ("__init__", "__call__")):
                        yield f"{rel}:{node.name}.{item.name}", item


def test_public_functions_are_annotated():
    functions = dict(_public_functions())
    assert len(functions) > 150  # the walk found the package's public API
    untyped = {name: _missing(fn) for name, fn in functions.items() if _missing(fn)}
    assert set(untyped) - NOT_YET_TYPED == set(), {k: v for k, v in untyped.items() if k not in NOT_YET_TYPED}
    # an entry that has been annotated meanwhile must leave the list
    assert NOT_YET_TYPED <= set(untyped), NOT_YET_TYPED - set(untyped)


def test_the_type_checker_is_strict_on_lang_network_and_sim():
    config = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))["tool"]["mypy"]
    strict = [o for o in config["overrides"] if "snnctl.sim.*" in o["module"]]
    assert len(strict) == 1 and {"snnctl.lang.*", "snnctl.network.*"} <= set(strict[0]["module"])
    for flag in ("disallow_untyped_defs", "disallow_incomplete_defs", "disallow_untyped_calls", "check_untyped_defs",
                 "warn_return_any"):
        assert strict[0][flag] is True, flag
