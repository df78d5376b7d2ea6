"""The type stubs describe the extension as it is: every public class,
method, property and function of `_core` is in `_core.pyi`, and nothing more."""

from __future__ import annotations

import ast
import inspect
import pathlib

import anytime_rmpc as ar
from anytime_rmpc import _core

STUB = pathlib.Path(ar.__file__).with_name("_core.pyi")
PRIVATE_STUB_NAMES = {"FloatArray", "ArrayLike", "ScenarioLike", "ProgressArg", "_Bar", "_Calibration"}


def stub_names() -> dict[str, set[str] | None]:
    tree = ast.parse(STUB.read_text())
    out: dict[str, set[str] | None] = {}
    for node in tree.body:
        if isinstance(node, ast.ClassDef):
            members = set()
            for item in node.body:
                if isinstance(item, ast.FunctionDef):
                    members.add(item.name)
                elif isinstance(item, ast.AnnAssign) and isinstance(item.target, ast.Name):
                    members.add(item.target.id)
            out[node.name] = members
        elif isinstance(node, ast.FunctionDef):
            out[node.name] = None
        elif isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
            out[node.target.id] = None
        elif isinstance(node, ast.Assign):
            for t in node.targets:
                if isinstance(t, ast.Name):
                    out[t.id] = None
    return out


def runtime_members(cls: type) -> set[str]:
    return {n for n, _ in inspect.getmembers(cls) if not n.startswith("_") or n == "__init__"} - {"__init__"}


def test_stubs_match_the_extension():
    stubs = stub_names()
    public = {n for n in dir(_core) if not n.startswith("_")} | {"__version__"}
    assert public == set(stubs) - PRIVATE_STUB_NAMES
    for name in public:
        obj = getattr(_core, name)
        if inspect.isclass(obj):
            declared = stubs[name] - {"__init__"}
            assert runtime_members(obj) == declared, name
    # The two campaign primitives are used through `anytime_rmpc.campaign`.
    primitives = {"campaign_run", "campaign_merge"}
    assert set(ar.__all__) == ((public - primitives) | {"RmpcError", "ScenarioError", "OfflineError", "InfeasibleStartError", "load_scenario", "campaign"})
