"""The types are checked: the native module's stub (`_native.pyi`) against the compiled module,
and the package, its example and the README's Python lines under `mypy --strict` and
basedpyright's strict mode (the settings in `crates/python/pyproject.toml`). `cargo xtask
test` installs both checkers; without them those tests skip, saying so."""
import ast
import importlib.util
import inspect
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

import generalist
from generalist import _native

PACKAGE = Path(__file__).resolve().parents[1]
SOURCE = PACKAGE / "python"
STUB = SOURCE / "generalist" / "_native.pyi"
CONFIG = PACKAGE / "pyproject.toml"


def _has(module):
    return importlib.util.find_spec(module) is not None


needs_mypy = pytest.mark.skipif(
    not _has("mypy"), reason="mypy is not installed (cargo xtask test installs it: pip install mypy)"
)


def _basedpyright():
    """The basedpyright command beside this interpreter (or on PATH), else None."""
    here = Path(sys.executable).parent / "basedpyright"
    return str(here) if here.is_file() else shutil.which("basedpyright")


needs_pyright = pytest.mark.skipif(
    _basedpyright() is None,
    reason="basedpyright is not installed (cargo xtask test installs it: pip install basedpyright)",
)


def _run(args, cwd=PACKAGE):
    # The source's package first; no mypy cache written into the source tree.
    env = dict(os.environ, MYPYPATH=str(SOURCE), MYPY_CACHE_DIR=os.devnull)
    return subprocess.run(args, cwd=cwd, env=env, capture_output=True, text=True, timeout=600)


def mypy(*targets):
    return _run([sys.executable, "-m", "mypy", "--config-file", str(CONFIG), "--no-incremental", *targets])


def pyright(*targets):
    return _run([_basedpyright(), "--pythonpath", sys.executable, "-p", str(CONFIG), *targets])


def readme_snippets(tmp_path):
    """The Python blocks of the README's "From Python" section and of crates/python/README.md,
    each as a file to check."""
    root = PACKAGE.parents[1]
    text = (root / "README.md").read_text()
    blocks = re.findall(r"```python\n(.*?)```", text[text.index("## From Python"):], re.S)
    blocks += re.findall(r"```python\n(.*?)```", (PACKAGE / "README.md").read_text(), re.S)
    assert blocks, "no Python block in the READMEs"
    files = []
    for i, b in enumerate(blocks):
        f = tmp_path / f"readme_{i}.py"
        f.write_text(b)
        files.append(str(f))
    return files


def examples():
    found = sorted(str(p) for p in (PACKAGE / "examples").glob("*.py"))
    assert found, "no examples"
    return found


# -- the stub against the module ------------------------------------------------------------


@needs_mypy
def test_the_stub_matches_the_compiled_module(tmp_path):
    """mypy's stubtest: every name of the module is in the stub and every stub name in the
    module, each function's and method's parameters (names, kinds, defaults, from pyo3's
    ``__text_signature__``) as the Rust signatures declare them. (Run in ``tmp_path``: it
    writes its cache where it runs.)"""
    r = _run(
        [sys.executable, "-m", "mypy.stubtest", "generalist._native", "--mypy-config-file", str(CONFIG)],
        cwd=tmp_path,
    )
    assert r.returncode == 0, r.stdout + r.stderr


def _stub_functions():
    """The stub's module functions and class methods: ``{qualified name: ast arguments}``."""
    tree = ast.parse(STUB.read_text())
    out = {}
    for node in tree.body:
        if isinstance(node, ast.FunctionDef):
            out[node.name] = node.args
        elif isinstance(node, ast.ClassDef):
            out[node.name] = None
            for item in node.body:
                if isinstance(item, ast.FunctionDef):
                    out[f"{node.name}.{item.name}"] = item.args
    return out


def _stub_params(args):
    """``[(name, default as Python text or None)]`` of a stub's arguments, without self/cls."""
    pos = args.posonlyargs + args.args
    defaults = [None] * (len(pos) - len(args.defaults)) + [ast.unparse(d) for d in args.defaults]
    params = [(a.arg, d) for a, d in zip(pos, defaults)]
    params += [(a.arg, None if d is None else ast.unparse(d)) for a, d in zip(args.kwonlyargs, args.kw_defaults)]
    return [p for p in params if p[0] not in ("self", "cls")]


def test_the_stub_names_and_parameters_are_the_modules():
    """The same check without mypy: the stub's names are the module's ``__all__``, and every
    native function and method has the stub's parameter names and defaults (its
    ``__text_signature__``), so a Rust signature changed without the stub fails here."""
    stub = _stub_functions()
    stub_names = {n for n in stub if "." not in n}
    tree = ast.parse(STUB.read_text())
    assigned = {
        t.id
        for node in tree.body
        if isinstance(node, (ast.Assign, ast.AnnAssign))
        for t in (node.targets if isinstance(node, ast.Assign) else [node.target])
        if isinstance(t, ast.Name) and not t.id.startswith("_")
    }
    assert set(_native.__all__) == (stub_names | assigned | {"__version__"}) - {"__all__"}
    checked = 0
    for name, args in stub.items():
        if args is None:
            continue
        owner, _, attr = name.rpartition(".")
        runtime = getattr(getattr(_native, owner), attr) if owner else getattr(_native, name)
        if attr == "__new__":
            runtime = getattr(_native, owner)
        try:
            sig = inspect.signature(runtime)
        except ValueError:
            pytest.fail(f"{name} has no __text_signature__ to check the stub against")
        kinds = {p.kind for p in sig.parameters.values() if p.name not in ("self", "$self")}
        if kinds == {inspect.Parameter.VAR_POSITIONAL, inspect.Parameter.VAR_KEYWORD}:
            # A slot (``__call__``): Python shows no signature of its own, stubtest checks it.
            continue
        got = [
            (p.name, None if p.default is inspect.Parameter.empty else repr(p.default))
            for p in sig.parameters.values()
            if p.name not in ("self", "cls", "$self", "$cls")
        ]
        assert got == _stub_params(args), f"the stub of {name} says {_stub_params(args)}, the module {got}"
        checked += 1
    assert checked >= 30


# -- the checkers ---------------------------------------------------------------------------


@needs_mypy
def test_mypy_strict_on_the_package():
    r = mypy("-p", "generalist")
    assert r.returncode == 0, r.stdout + r.stderr


@needs_mypy
def test_mypy_strict_on_the_examples_and_the_readme(tmp_path):
    r = mypy(*examples(), *readme_snippets(tmp_path))
    assert r.returncode == 0, r.stdout + r.stderr


@needs_pyright
def test_basedpyright_strict_on_the_package():
    r = pyright(str(SOURCE / "generalist"))
    assert r.returncode == 0, r.stdout + r.stderr
    assert "0 errors, 0 warnings" in r.stdout


@needs_pyright
def test_basedpyright_strict_on_the_examples_and_the_readme(tmp_path):
    r = pyright(*examples(), *readme_snippets(tmp_path))
    assert r.returncode == 0, r.stdout + r.stderr
    assert "0 errors, 0 warnings" in r.stdout


#: A user's mistakes that the checkers must catch: misspelt keywords (where a ``**kwargs: Any``
#: would take anything), an options value of the wrong kind, a body of strings.
WRONG = '''\
import generalist

generalist.make_vec("ant", [(0.3, 0.6)], thread=2)
generalist.evolve("cartpole", out="runs/x", generation=3)
generalist.evolve("cartpole", out="runs/x", generations="3")
generalist.evaluate([[0.0]], "cartpole", [(0.5, 1.0)], seeds=1)
generalist.make("ant", options=3)
generalist.Evaluator("cartpole", [("a", "b")])
'''


@needs_mypy
def test_mypy_refuses_wrong_calls(tmp_path):
    f = tmp_path / "wrong.py"
    f.write_text(WRONG)
    r = mypy(str(f))
    lines = [ln for ln in r.stdout.splitlines() if ": error:" in ln]
    flagged = {int(ln.split(":")[1]) for ln in lines}
    assert flagged == {3, 4, 5, 6, 7, 8}, r.stdout


@needs_pyright
def test_basedpyright_refuses_wrong_calls(tmp_path):
    f = tmp_path / "wrong.py"
    f.write_text(WRONG)
    r = pyright(str(f))
    flagged = {int(m) for m in re.findall(r"wrong\.py:(\d+):\d+ - error", r.stdout)}
    assert flagged == {3, 4, 5, 6, 7, 8}, r.stdout


# -- signatures -----------------------------------------------------------------------------


def _public_callables():
    """Every public function, class and method of the package's public names."""
    for name in generalist.__all__:
        obj = getattr(generalist, name)
        if inspect.isclass(obj) and not issubclass(obj, BaseException):
            yield name, obj
            for attr, member in vars(obj).items():
                if not attr.startswith("_") or attr in ("__init__", "__call__"):
                    if inspect.isfunction(member) or isinstance(member, (classmethod, staticmethod)):
                        yield f"{name}.{attr}", getattr(obj, attr)
        elif inspect.isfunction(obj):
            yield name, obj


#: The one ``**kwargs`` of a public signature: ``VectorEnv.call``'s own, which passes them to
#: each env's method (Gymnasium's signature, kept so the class is a ``VectorEnv``).
KWARGS_ALLOWED = {"GeneralistVectorEnv.call"}


def test_no_public_signature_takes_untyped_keywords():
    """No ``**kwargs: Any``: keywords are named (or a TypedDict, ``evolve``'s flags), so a
    misspelt one is a type error and a ``TypeError``. Every parameter and return of a public
    function is annotated."""
    seen = 0
    for name, f in _public_callables():
        if inspect.isclass(f):
            continue
        seen += 1
        sig = inspect.signature(f)
        for p in sig.parameters.values():
            if p.name in ("self", "cls"):
                continue
            assert p.annotation is not inspect.Parameter.empty, f"{name}({p.name}) has no annotation"
            if p.kind is inspect.Parameter.VAR_KEYWORD and name not in KWARGS_ALLOWED:
                assert "Unpack[" in str(p.annotation), f"{name} takes **{p.name}: {p.annotation}"
        assert sig.return_annotation is not inspect.Signature.empty, f"{name} has no return annotation"
    assert seen > 20


def test_a_misspelt_keyword_is_a_type_error(tmp_path):
    with pytest.raises(TypeError, match="thread"):
        generalist.make_vec("cartpole", [(0.5, 1.0)], thread=2)
    with pytest.raises(TypeError, match="seeds"):
        generalist.evaluate([[0.0] * 121], "cartpole", [(0.5, 1.0)], seeds=1)


def test_every_evolve_flag_is_one_the_configuration_reads(tmp_path):
    """``EvolveFlags`` names only flags the Rust configuration reads: each given a value of
    the wrong kind is refused for its value (not as an unknown option), and an unknown one
    as unknown."""
    flags = generalist.EvolveFlags.__annotations__
    assert len(flags) >= 25
    for flag in flags:
        with pytest.raises(generalist.ArgumentError) as e:
            generalist.evolve("cartpole", out=tmp_path / flag, progress=False, **{flag: object()})
        assert "unknown option" not in str(e.value), flag
        assert flag in str(e.value) or "option" in str(e.value), (flag, str(e.value))
        assert not (tmp_path / flag).exists()
    with pytest.raises(generalist.ArgumentError, match="unknown option `schedules`"):
        generalist.evolve("cartpole", out=tmp_path / "x", progress=False, **{"schedules": "random"})
