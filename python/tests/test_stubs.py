"""The hand-written stubs match the extension: mypy's stubtest when mypy is
installed, and, always, every default the stub spells equal to the one the
runtime reports and (for ``Params``) to the core's values."""

import ast
import inspect
import pathlib
import subprocess
import sys

import pytest

import safb

STUB = pathlib.Path(safb.__file__).parent / "_safb.pyi"


def test_stubs_match_runtime():
    pytest.importorskip("mypy")
    proc = subprocess.run([sys.executable, "-m", "mypy.stubtest", "safb"], capture_output=True, text=True, check=False)
    assert proc.returncode == 0, proc.stdout + proc.stderr


def _stub_signatures():
    """(qualified name, {parameter: default}, keyword-only names) of every function and method in the stub."""
    tree = ast.parse(STUB.read_text(encoding="utf-8"))

    def signature(fn):
        args = fn.args
        positional = args.posonlyargs + args.args
        defaults = dict(zip([a.arg for a in positional[len(positional) - len(args.defaults) :]], args.defaults))
        defaults.update({a.arg: d for a, d in zip(args.kwonlyargs, args.kw_defaults) if d is not None})
        literal = {}
        for name, node in defaults.items():
            try:
                literal[name] = ast.literal_eval(node)
            except ValueError:
                pass
        return literal, {a.arg for a in args.kwonlyargs}

    for node in tree.body:
        if isinstance(node, ast.FunctionDef):
            yield (node.name, *signature(node))
        elif isinstance(node, ast.ClassDef):
            for item in node.body:
                if isinstance(item, ast.FunctionDef) and (item.name == "__new__" or not item.name.startswith("_")):
                    yield (f"{node.name}.{item.name}", *signature(item))


def _runtime(qualname):
    obj = safb._safb
    for part in qualname.split("."):
        obj = getattr(obj, part)
    if qualname.endswith(".__new__"):
        obj = getattr(safb._safb, qualname.split(".")[0])
    return obj


STUBBED = [s for s in _stub_signatures() if s[1] or s[2]]


@pytest.mark.parametrize(("name", "defaults", "keyword_only"), STUBBED, ids=[s[0] for s in STUBBED])
def test_stub_defaults_and_keyword_only_match_runtime(name, defaults, keyword_only):
    try:
        sig = inspect.signature(_runtime(name))
    except (TypeError, ValueError):
        pytest.skip(f"{name} has no runtime signature")
    params = sig.parameters
    if any(p.kind is inspect.Parameter.VAR_KEYWORD for p in params.values()):
        return
    for arg, value in defaults.items():
        assert arg in params, f"{name}: the stub's {arg} is not a runtime parameter"
        assert params[arg].default == value, f"{name}({arg}=...): stub {value!r}, runtime {params[arg].default!r}"
    for arg in keyword_only:
        assert params[arg].kind is inspect.Parameter.KEYWORD_ONLY, f"{name}: {arg} is keyword-only in the stub only"


def test_params_defaults_are_the_cores():
    """The stub, the runtime signature and a default ``Params()`` (the core's
    ``Params::default()``, the paper's Table 1) agree on every default."""
    stub = dict(next(d for n, d, _ in _stub_signatures() if n == "Params.__new__"))
    runtime = {k: p.default for k, p in inspect.signature(safb.Params).parameters.items()}
    core = safb.Params().to_dict()
    assert stub == runtime == core
    assert safb.Params() == safb.Params.paper()
