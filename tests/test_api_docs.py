"""The public API documented as diffrax documents its own (issue 32, part 5): every public
function of the library packages (the names their `__init__` re-exports) says what it takes
under **Arguments:** and what it gives under **Returns:** (unless it returns nothing), every
public class lists its **Fields:** (an abstract class, its interface; a protocol, its
**Members:**); shapes are written as tuples, e.g. (H, W, 3)."""

import enum
import importlib
import inspect

import pytest

PACKAGES = (
    "scene",
    "analytic",
    "reference",
    "fastpath",
    "diskio",
    "benchmarks",
    "benchmarks.renderers",
)


def _public(pkg):
    mod = importlib.import_module(pkg)
    names = getattr(mod, "_LAZY", None) or vars(mod)  # benchmarks: its lazy public functions
    for name in sorted(names):
        obj = getattr(mod, name)
        if name.startswith("_") or inspect.ismodule(obj):
            continue
        if inspect.isfunction(obj) or inspect.isclass(obj):
            yield name, obj


def _takes_arguments(fn):
    try:
        sig = inspect.signature(fn)
    except (TypeError, ValueError):
        return True
    return any(p.name not in ("self", "cls") for p in sig.parameters.values())


def _returns_nothing(fn):
    src = inspect.getsource(fn)
    return "return " not in src.replace("return None", "") and "yield" not in src


@pytest.mark.parametrize("pkg", PACKAGES)
def test_every_public_function_and_class_is_documented(pkg):
    missing = []
    for name, obj in _public(pkg):
        doc = inspect.getdoc(obj) or ""
        if inspect.isclass(obj):
            if issubclass(obj, (enum.Enum, Exception)):
                if not doc:
                    missing.append(f"{pkg}.{name}: no docstring")
                continue
            if getattr(obj, "_is_protocol", False):  # a typing.Protocol: its members
                if "**Members:**" not in doc:
                    missing.append(f"{pkg}.{name}: a protocol without **Members:**")
            elif inspect.isabstract(obj):  # an interface: its methods, not fields
                if "interface" not in doc.lower():
                    missing.append(f"{pkg}.{name}: an abstract class that states no interface")
            elif "**Fields:**" not in doc:
                missing.append(f"{pkg}.{name}: no **Fields:**")
            continue
        if _takes_arguments(obj) and "**Arguments:**" not in doc:
            missing.append(f"{pkg}.{name}: no **Arguments:**")
        if not _returns_nothing(obj) and "**Returns:**" not in doc:
            missing.append(f"{pkg}.{name}: no **Returns:**")
    assert not missing, "\n".join(missing)
