"""The Python face's conventions, for every public name: ``__all__`` complete,
unknown keywords refused, ``omega_r`` keyword-only, documentation at runtime,
value classes equal to their pickles (the results': test_results.py)."""

import ast
import copy
import importlib
import inspect
import pathlib
import pickle
import re

import numpy as np
import pytest

import safb

PACKAGE = pathlib.Path(safb.__file__).parent
SUBMODULES = ("reference", "study", "sweeps", "gym")


def _module(name):
    if name == "gym":
        pytest.importorskip("gymnasium")
    return importlib.import_module(f"safb.{name}") if name else safb


def _defined_names(module):
    """The public names a module's source defines at its top level (def, class, assignment)."""
    tree = ast.parse(pathlib.Path(module.__file__).read_text(encoding="utf-8"))
    names = set()
    for node in tree.body:
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
            names.add(node.name)
        elif isinstance(node, ast.Assign):
            names.update(t.id for t in node.targets if isinstance(t, ast.Name))
        elif isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
            names.add(node.target.id)
        elif isinstance(node, ast.ImportFrom) and node.module == "safb._safb" and module is safb:
            # The package re-exports the extension's names.
            names.update(a.asname or a.name for a in node.names)
    return {n for n in names if not n.startswith("_") or n == "__version__"} - {"__all__"}


@pytest.mark.parametrize("name", ("",) + SUBMODULES)
def test_all_lists_every_public_name(name):
    module = _module(name)
    missing = sorted(_defined_names(module) - set(module.__all__))
    assert not missing, f"{module.__name__} defines {missing} but its __all__ does not list them"
    absent = [n for n in module.__all__ if not hasattr(module, n)]
    assert not absent, f"{module.__name__}.__all__ lists {absent}, which it does not have"
    assert len(set(module.__all__)) == len(module.__all__), f"{module.__name__}.__all__ repeats a name"


def test_extension_names_match_the_stub():
    """Every public name of the extension is in the stub's ``__all__`` and back."""
    stub = ast.parse((PACKAGE / "_safb.pyi").read_text(encoding="utf-8"))
    stub_all = next(
        ast.literal_eval(n.value)
        for n in stub.body
        if isinstance(n, ast.Assign) and any(isinstance(t, ast.Name) and t.id == "__all__" for t in n.targets)
    )
    runtime = {n for n in dir(safb._safb) if not n.startswith("_")} | {"__version__"}
    assert runtime == set(stub_all)


# ---------------------------------------------------------------------------------------------
# Unknown keywords


def _public_callables():
    for name in ("",) + SUBMODULES:
        try:
            module = _module(name)
        except pytest.skip.Exception:
            continue
        for attr in module.__all__:
            obj = getattr(module, attr)
            if inspect.ismodule(obj) and not callable(obj):
                continue
            if isinstance(obj, type) and issubclass(obj, BaseException):
                continue
            if callable(obj):
                yield f"{module.__name__}.{attr}", obj


def _has_constructor(cls):
    try:
        cls()
    except TypeError as e:
        return "cannot create" not in str(e)
    except Exception:  # noqa: BLE001 - any other refusal means a constructor ran
        return True
    return True


@pytest.mark.parametrize(("name", "obj"), list(_public_callables()), ids=lambda v: v if isinstance(v, str) else "")
def test_unknown_keywords_are_refused(name, obj):
    # The message names the keyword, or says the callable takes none; a
    # class made only by the library (a command, an actuation) refuses to
    # be made at all.
    refusal = "not_a_keyword|takes no keyword arguments"
    if isinstance(obj, type) and not _has_constructor(obj):
        refusal = "cannot create"
    with pytest.raises(TypeError, match=refusal):
        obj(not_a_keyword=1)


@pytest.mark.parametrize(
    "method",
    [
        lambda x: safb.AdaptiveBackstepping().update(x, 0.0),
        lambda x: safb.AdaptiveBackstepping().command(x, 0.0),
        lambda x: safb.Tracking().update(0.0, x, 0.0),
        lambda x: safb.Tracking().command(0.0, x, 0.0),
        lambda x: safb.Quadrotor().step(x, np.zeros(4), 0.0),
        lambda x: safb.Quadrotor().derivative(x, np.zeros(4), 0.0),
    ],
)
def test_omega_r_is_keyword_only(method):
    with pytest.raises(TypeError):
        method(np.zeros(12))


# ---------------------------------------------------------------------------------------------
# Runtime documentation


def _extension_callables():
    """Every public function, class, method and property of the extension."""
    for name in sorted(n for n in dir(safb._safb) if not n.startswith("_")):
        obj = getattr(safb._safb, name)
        if isinstance(obj, type) and issubclass(obj, BaseException):
            continue
        yield name, obj
        if isinstance(obj, type):
            for attr in vars(obj):
                if not attr.startswith("_"):
                    yield f"{name}.{attr}", getattr(obj, attr)


def _parameters(obj):
    try:
        sig = inspect.signature(obj)
    except (TypeError, ValueError):
        return []
    return [
        p.name
        for p in sig.parameters.values()
        if p.name not in ("self", "cls") and p.kind is not inspect.Parameter.VAR_KEYWORD
    ]


@pytest.mark.parametrize(("name", "obj"), list(_extension_callables()), ids=lambda v: v if isinstance(v, str) else "")
def test_every_extension_name_is_documented(name, obj):
    doc = inspect.getdoc(obj)
    assert doc and doc.strip(), f"{name} has no docstring"
    if isinstance(obj, property) or inspect.isdatadescriptor(obj):
        return
    params = _parameters(obj)
    undocumented = [p for p in params if not re.search(rf"\b{re.escape(p)}\b", doc)]
    assert not undocumented, f"{name}'s docstring does not mention {undocumented}"


@pytest.mark.parametrize(
    "obj",
    [safb.simulate, safb.simulate_batch, safb.Params, safb.Scenario, safb.AdaptiveBackstepping, safb.Tracking],
    ids=lambda o: o.__name__,
)
def test_main_entry_points_have_numpydoc_sections(obj):
    doc = inspect.getdoc(obj)
    for section in ("Parameters", "Raises"):
        assert re.search(rf"^{section}\n-+$", doc, re.M), f"{obj.__name__} has no {section} section"
    if not isinstance(obj, type):
        assert re.search(r"^Returns\n-+$", doc, re.M)


def test_results_state_the_array_layout():
    for cls in (safb.SimulationResult, safb.BatchResult):
        assert "time-major" in inspect.getdoc(cls)
    assert "time-major" in inspect.getdoc(safb.simulate) and "time-major" in inspect.getdoc(safb.simulate_batch)


# ---------------------------------------------------------------------------------------------
# Value classes


@pytest.mark.parametrize(
    "value",
    [
        safb.Params(mass=0.8),
        safb.Gains.paper_roll(),
        safb.Setpoint(altitude=1.0),
        safb.State(attitude=[0.1, 0, 0]),
        safb.Scenario.paper(4),
        safb.TrackingGains(tilt_max=0.4),
        safb.Quadrotor(safb.Params.os4()),
        safb.PaperFigure(7),
        safb.AdaptiveBackstepping(gains=safb.Gains.paper_roll(), dt=2e-3),
    ],
    ids=lambda v: type(v).__name__,
)
def test_value_classes_equal_their_pickles_and_copies(value):
    assert pickle.loads(pickle.dumps(value)) == value
    assert copy.deepcopy(value) == value
    assert value != object()


def test_controller_equality_follows_its_state():
    a = safb.AdaptiveBackstepping(gains=safb.Gains.paper_roll())
    b = copy.copy(a)
    assert a == b
    x = np.zeros(12)
    x[0], x[1] = 0.1, 0.5  # φ̇ ≠ 0: the roll error e2 moves the estimates
    a.update(x)
    assert a != b
    b.update(x)
    assert a == b


def test_paper_figures_name_their_angle_as_the_state_order_does():
    for fig in safb.paper_figures():
        assert safb.STATE_NAMES[fig.state_index] == fig.angle_name
    assert {f.angle_name: f.symbol for f in safb.paper_figures()} == {"phi": "φ", "theta": "θ", "psi": "ψ"}
