"""Issue 19: the registry pattern (references resolved on use, labreduce.core.lazy) follows the layer rules an
import would: every ``"labreduce.module:attribute"`` string in the package names an object that exists, in the
same layer or below; an experiment kind's references stay in its own package."""
from __future__ import annotations

import ast
import importlib
import re
import tomllib

import pytest

from conftest import ROOT

REF = re.compile(r"^labreduce(\.\w+)+(:\w+)?$")


def _layers() -> list[list[str]]:
    cfg = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))
    c = next(c for c in cfg["tool"]["importlinter"]["contracts"] if c["type"] == "layers")
    return [[m.strip() for m in layer.split("|")] for layer in c["layers"]]


def _layer_of(module: str, layers) -> int | None:
    for i, layer in enumerate(layers):
        if any(module == m or module.startswith(m + ".") for m in layer):
            return i
    return None


def _references():
    """(module name, referenced string) for every reference-like string constant in the package."""
    for path in sorted((ROOT / "labreduce").rglob("*.py")):
        module = ".".join(path.relative_to(ROOT).with_suffix("").parts).removesuffix(".__init__")
        tree = ast.parse(path.read_text(encoding="utf-8"))
        for node in ast.walk(tree):
            if isinstance(node, ast.JoinedStr):  # f"{_ENTRY}:reduce": rebuilt from the module's constant
                continue
            if isinstance(node, ast.Constant) and isinstance(node.value, str) and REF.match(node.value):
                yield module, node.value


def test_every_reference_resolves_down_the_layers():
    layers = _layers()
    refs = list(_references())
    assert len(refs) > 20  # the CLI, the kinds' entries, labreduce/__init__
    for module, ref in refs:
        target = ref.split(":")[0]
        imported = importlib.import_module(target)
        if ":" in ref:
            assert hasattr(imported, ref.split(":")[1]), ref
        lm, lt = _layer_of(module, layers), _layer_of(target, layers)
        if lm is None:  # labreduce/__init__ and labreduce/api: above every layer
            continue
        assert lt is not None and lt >= lm, f"{module} refers up the layers to {ref}"


def test_kind_references_stay_in_the_kind_and_resolve():
    from labreduce import kinds

    for name, k in kinds.discover().items():
        package = f"labreduce.kinds.{name}"
        for field, ref in k.references().items():  # those not resolved yet (another test may have used some)
            assert ref.startswith(package + "."), (name, field, ref)
        assert callable(k.reduce) and k.reduce.__module__.startswith(package + "."), name
        assert k.add_arguments is None or callable(k.add_arguments)
        assert k.settings_from_args is None or callable(k.settings_from_args)
        assert (k.schema is not None) == k.has_schema  # known without importing: `template` lists it
        assert k.known_settings(), name
        assert k.references() == {}  # all resolved now, and kept


def test_resolve_and_forwarding_refuse_what_is_not_there():
    from labreduce.core.lazy import is_reference, resolve
    from labreduce.kinds import impact

    assert resolve("not a reference") == "not a reference"
    assert not is_reference("labreduce.x") and is_reference("labreduce.x:y")
    with pytest.raises(AttributeError):
        resolve("labreduce.core.errors:NoSuchThing")
    with pytest.raises(AttributeError):
        impact.no_such_name  # noqa: B018
    assert impact.reduce is impact.KIND.reduce
