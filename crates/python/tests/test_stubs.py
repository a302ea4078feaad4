"""The type stubs (translucent.pyi) name every public function, class and member of the module,
and nothing it lacks, so an editor completes and documents every call."""

import ast
import pathlib

import translucent as tl

STUBS = pathlib.Path(__file__).resolve().parents[1] / "translucent.pyi"
# Names the stubs define for their own signatures, not the module's.
STUB_ONLY = {"PathLike", "Progress", "FloatArray"}


def stub_tree():
    return ast.parse(STUBS.read_text())


def public(names):
    return {n for n in names if not n.startswith("_")}


def test_the_stubs_name_every_module_attribute():
    tree = stub_tree()
    names = set()
    for node in tree.body:
        if isinstance(node, (ast.FunctionDef, ast.ClassDef)):
            names.add(node.name)
        elif isinstance(node, ast.AnnAssign):
            names.add(node.target.id)
        elif isinstance(node, ast.Assign):
            names.update(t.id for t in node.targets)
    # `translucent.translucent` is the compiled module the package re-exports.
    actual = public(dir(tl)) - {"translucent"}
    assert actual == public(names - STUB_ONLY), actual ^ public(names - STUB_ONLY)


def test_the_stubs_name_every_class_member():
    for node in stub_tree().body:
        if not isinstance(node, ast.ClassDef) or node.name not in ("Scene", "Section", "Image"):
            continue
        stubbed = {n.name for n in node.body if isinstance(n, ast.FunctionDef)}
        actual = public(dir(getattr(tl, node.name)))
        assert public(stubbed) == actual, (node.name, public(stubbed) ^ actual)


def test_every_public_function_and_class_has_a_docstring():
    for name in public(dir(tl)):
        obj = getattr(tl, name)
        if callable(obj):
            assert obj.__doc__, name
    assert "numpy" in tl.__doc__
