"""Each equation of the plant is written once, in the module docs/model.md names for it.

Every engine and analysis calls the one function instead of repeating its arithmetic, so
a change of the model is one edit and the engines cannot drift apart:

- the body wrench of the wheel torques, ``F = (τ_r + τ_l)/R``, ``τ = (τ_r − τ_l)·L/R``
  (docs/model.md §2.4): :func:`platoonlab.model.robot.body_wrench`, and its inverse
  ``τ_r,l = R (F ± τ/L)/2``: :func:`platoonlab.model.robot.wheel_map_inverse`;
- the Coulomb + viscous wheel friction, ``f = μ N sgn_ε(v) + c v`` (docs/model.md §3.1):
  :func:`platoonlab.model.friction.coulomb_viscous`;
- the disturbance, ``d = d_0 + a sin(2π f t) + n_k`` (docs/model.md §5.1):
  :func:`platoonlab.model.disturbance.disturbance_law`;
- the classical RK4 step, ``q + (h/6)(k1 + 2 k2 + 2 k3 + k4)`` (docs/model.md §10.1):
  :func:`platoonlab.model.integration.rk4_step`.

The scan reads the package's syntax trees: a *wheel map* is a division whose numerator
holds a sum or difference of a right and a left quantity (``tq_r + tq_l``,
``tau_r[r, w] - tau_l[r, w]``); an *inverse wheel map* is a function with a product of ½
and a sum ``a + q`` and one with the difference ``a − q`` of the same terms, q a quotient (or a name
bound to one in the function): ``½ R (F + τ/L)``, ``½ R (F − τ/L)``; a *friction law* is
a sum of a product of at least three factors, one of them a sign (a call of ``tanh`` or
``sign``, a name bound to one or to ``±1`` in the same function, or a name ``sign``), and
a product of two (``c · v``); a *disturbance* is a sum of three terms whose middle one is
a product with a sine (a call of ``sin``, a name bound to one in the same function, a
name ``sine``, or the literal 0.0 of a zero-amplitude sinusoid); an *RK4 step* is a sum of
four terms whose middle two are products with the factor 2 (``k1 + 2 k2 + 2 k3 + k4``).
"""

from __future__ import annotations

import ast
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "src" / "platoonlab"
#: Where each equation lives: (file under src/platoonlab, function).
HOMES = {
    "wheel map": {("model/robot.py", "body_wrench")},
    "inverse wheel map": {("model/robot.py", "wheel_map_inverse")},
    "friction law": {("model/friction.py", "coulomb_viscous")},
    "disturbance": {("model/disturbance.py", "disturbance_law")},
    "RK4 step": {("model/integration.py", "rk4_step")},
}
SIDE = re.compile(r"_(r|l|right|left)\b|\bt(r|l)\b")
SIGN_CALLS = ("tanh", "sign", "TANH")


def _side_pair(node: ast.AST) -> bool:
    """Whether ``node`` is ``a ± b`` with a and b the right and left of one quantity."""
    if not (isinstance(node, ast.BinOp) and isinstance(node.op, ast.Add | ast.Sub)):
        return False
    a, b = ast.unparse(node.left), ast.unparse(node.right)
    return a != b and SIDE.search(a) is not None and SIDE.sub("_X", a) == SIDE.sub("_X", b)


def _arith(node: ast.AST) -> list[ast.AST]:
    """``node`` and the arithmetic below it (not inside calls or subscripts)."""
    out = [node]
    if isinstance(node, ast.BinOp):
        out += _arith(node.left) + _arith(node.right)
    elif isinstance(node, ast.UnaryOp):
        out += _arith(node.operand)
    return out


def _factors(node: ast.AST) -> list[ast.AST]:
    """The factors of a product chain (``a * b * c`` -> [a, b, c]); [node] if not a product."""
    if isinstance(node, ast.BinOp) and isinstance(node.op, ast.Mult):
        return _factors(node.left) + _factors(node.right)
    return [node]


def _is_sign_call(node: ast.AST) -> bool:
    if not isinstance(node, ast.Call):
        return False
    name = node.func.attr if isinstance(node.func, ast.Attribute) else getattr(node.func, "id", "")
    return name in SIGN_CALLS


def _is_unit_choice(node: ast.AST) -> bool:
    """``1.0 if … else -1.0``: a sharp sign."""
    arms = {ast.unparse(node.body), ast.unparse(node.orelse)} if isinstance(node, ast.IfExp) else set()
    return arms == {"1.0", "-1.0"}


def _sign_names(fn: ast.AST) -> set[str]:
    """Names bound in ``fn`` to a sign: a tanh or sign call, or ±1."""
    names = {"sign", "sgn"}
    for node in ast.walk(fn):
        if isinstance(node, ast.Assign) and (_is_sign_call(node.value) or _is_unit_choice(node.value)):
            names |= {t.id for t in node.targets if isinstance(t, ast.Name)}
    return names


def _friction_form(node: ast.AST, signs: set[str]) -> bool:
    """Whether ``node`` is ``μ·N·sgn + c·v`` (either order of the two terms)."""
    if not (isinstance(node, ast.BinOp) and isinstance(node.op, ast.Add)):
        return False
    for coulomb, viscous in ((node.left, node.right), (node.right, node.left)):
        f, g = _factors(coulomb), _factors(viscous)
        sign = any(_is_sign_call(x) or (isinstance(x, ast.Name) and x.id in signs) for x in f)
        if len(f) >= 3 and sign and len(g) == 2:
            return True
    return False


def _calls(node: ast.AST, name: str) -> bool:
    """Whether ``node`` holds a call of a function named ``name`` (``math.sin``, ``np.sin``)."""
    return any(isinstance(n, ast.Call) and ast.unparse(n.func).split(".")[-1] == name for n in ast.walk(node))


def _sine_names(fn: ast.AST) -> set[str]:
    """Names bound in ``fn`` to an expression with a ``sin`` call."""
    names = {"sine"}
    for node in ast.walk(fn):
        if isinstance(node, ast.Assign) and _calls(node.value, "sin"):
            names |= {t.id for t in node.targets if isinstance(t, ast.Name)}
    return names


def _disturbance_form(node: ast.AST, sines: set[str]) -> bool:
    """Whether ``node`` is ``d_0 + a · sin + n``."""
    if not (isinstance(node, ast.BinOp) and isinstance(node.op, ast.Add)):
        return False
    inner = node.left
    if not (isinstance(inner, ast.BinOp) and isinstance(inner.op, ast.Add)):
        return False
    f = _factors(inner.right)
    return len(f) == 2 and any(
        (isinstance(x, ast.Name) and x.id in sines)
        or (isinstance(x, ast.Constant) and x.value == 0.0)
        or _calls(x, "sin")
        for x in f
    )


def _quotient_names(fn: ast.AST) -> set[str]:
    """Names bound in ``fn`` to a quotient."""
    names = set()
    for node in ast.walk(fn):
        if isinstance(node, ast.Assign) and isinstance(node.value, ast.BinOp):
            if isinstance(node.value.op, ast.Div):
                names |= {t.id for t in node.targets if isinstance(t, ast.Name)}
    return names


def _halved_terms(fn: ast.AST, quotients: set[str]) -> set[tuple[str, str, str]]:
    """(op, a, q) of every ``0.5 · … · (a ± q)`` in ``fn`` whose q is a quotient or bound to one."""
    out = set()
    for node in ast.walk(fn):
        if not (isinstance(node, ast.BinOp) and isinstance(node.op, ast.Mult)):
            continue
        f = _factors(node)
        if not any(isinstance(x, ast.Constant) and x.value == 0.5 for x in f):
            continue
        for x in f:
            if isinstance(x, ast.BinOp) and isinstance(x.op, ast.Add | ast.Sub):
                q = x.right
                if (isinstance(q, ast.BinOp) and isinstance(q.op, ast.Div)) or (
                    isinstance(q, ast.Name) and q.id in quotients
                ):
                    out.add((type(x.op).__name__, ast.unparse(x.left), ast.unparse(q)))
    return out


def _inverse_form(fn: ast.AST) -> bool:
    """Whether ``fn`` writes ``½ R (F + τ/L)`` and ``½ R (F − τ/L)``: the same two terms both ways."""
    terms = _halved_terms(fn, _quotient_names(fn))
    return any(("Add", a, q) in terms for op, a, q in terms if op == "Sub")


def _terms(node: ast.AST) -> list[ast.AST]:
    """The terms of a sum chain (``a + b + c`` -> [a, b, c]); [node] if not a sum."""
    if isinstance(node, ast.BinOp) and isinstance(node.op, ast.Add):
        return _terms(node.left) + _terms(node.right)
    return [node]


def _rk4_form(node: ast.AST) -> bool:
    """Whether ``node`` is ``k1 + 2·k2 + 2·k3 + k4``: RK4's weights 1, 2, 2, 1."""
    t = _terms(node)
    if len(t) != 4 or not (isinstance(node, ast.BinOp) and isinstance(node.op, ast.Add)):
        return False
    two = [any(isinstance(x, ast.Constant) and x.value == 2 for x in _factors(term)) for term in t]
    return two == [False, True, True, False]


def copies(package: Path) -> dict[str, set[tuple[str, str]]]:
    """Where the package writes each equation: name -> {(file, function)}."""
    found: dict[str, set[tuple[str, str]]] = {eq: set() for eq in HOMES}
    for f in sorted(package.rglob("*.py")):
        rel = f.relative_to(package).as_posix()
        tree = ast.parse(f.read_text(encoding="utf-8"))
        scopes = [n for n in ast.walk(tree) if isinstance(n, ast.FunctionDef)]
        for fn in scopes:
            signs, sines = _sign_names(fn), _sine_names(fn)
            if _inverse_form(fn):
                found["inverse wheel map"].add((rel, fn.name))
            for node in ast.walk(fn):
                if isinstance(node, ast.BinOp) and isinstance(node.op, ast.Div):
                    if any(_side_pair(x) for x in _arith(node.left)):
                        found["wheel map"].add((rel, fn.name))
                if _friction_form(node, signs):
                    found["friction law"].add((rel, fn.name))
                if _disturbance_form(node, sines):
                    found["disturbance"].add((rel, fn.name))
                if _rk4_form(node):
                    found["RK4 step"].add((rel, fn.name))
    return found


def test_each_equation_is_written_once() -> None:
    found = copies(PACKAGE)
    wrong = [
        f"the {eq} written in {sorted(found[eq] - home)}: call {sorted(home)} instead"
        for eq, home in HOMES.items()
        if found[eq] - home
    ]
    wrong += [f"the {eq} is no longer in {sorted(h)}" for eq, h in HOMES.items() if not h <= found[eq]]
    assert not wrong, "\n".join(wrong)


def test_the_homes_are_the_documented_functions() -> None:
    from platoonlab.model.disturbance import disturbance_law
    from platoonlab.model.friction import coulomb_viscous
    from platoonlab.model.robot import body_wrench

    assert body_wrench(0.3, 0.1, 0.033, 0.1435) == ((0.3 + 0.1) / 0.033, (0.3 - 0.1) * 0.1435 / 0.033)
    assert body_wrench(0.2, 0.2, 0.033, 0.1435)[1] == 0.0
    assert coulomb_viscous(0.13, 8.0, -1.0, 0.5, -0.2) == 0.13 * 8.0 * -1.0 + 0.5 * -0.2
    assert disturbance_law(0.1, 0.2, -0.5, 0.05) == 0.1 + 0.2 * -0.5 + 0.05
    assert "§2.4" in body_wrench.__doc__ and "§3.1" in coulomb_viscous.__doc__
    assert "§5.1" in disturbance_law.__doc__


def test_the_scan_finds_what_it_looks_for(tmp_path: Path) -> None:
    pkg = tmp_path / "pkg"
    pkg.mkdir()
    (pkg / "copies.py").write_text(
        "import math\nimport numpy as np\n"
        "def a(tq_r, tq_l, rw, L):\n    return (tq_r[0] + tq_l[0]) / rw\n"
        "def b(tau_r, tau_l, R, L):\n    return (tau_r - tau_l) * L / R\n"
        "def c(mu, n, v, e, c):\n    return mu * n * np.tanh(v / e) + c * v\n"
        "def d(mu, n, u, c, v):\n    th = 1.0 if u > 0.0 else -1.0\n    return mu * (n * 1.0) * th + c * v\n"
        "def e(mu, n, v, e, c):\n    return c * v + mu * n * math.tanh(v / e)\n"
        "def f(dp, t, nv):\n    sa = math.sin(6.28 * dp[4] * t)\n    return dp[0] + dp[2] * sa + nv\n"
        "def g(d, a, n):\n    return d + a * 0.0 + n\n"
        "def h(d0, a, f, t, n):\n    return d0 + a * np.sin(2.0 * np.pi * f * t) + n\n"
        "def i(rw, f, tau, L):\n    return 0.5 * rw * (f + tau / L), 0.5 * rw * (f - tau / L)\n"
        "def j(rw, f, tau, L):\n    yaw = tau / L\n    return rw * 0.5 * (f - yaw), 0.5 * (f + yaw) * rw\n"
        "def k(x, s6, a1, a2, a3, a4):\n    return x + s6 * (a1 + 2 * a2 + 2 * a3 + a4)\n"
        "def m(q, h, k1, k2, k3, k4):\n    return q + h / 6.0 * (k1 + 2.0 * k2 + k3 * 2 + k4)\n"
    )
    (pkg / "clean.py").write_text(
        "def speeds(v, w, L, R):\n    return (v + w * L) / R, (v - w * L) / R\n"
        "def effort(tq_r, tq_l):\n    return 0.5 * (tq_r * tq_r + tq_l * tq_l)\n"
        "def body(fr, fl, L):\n    return fr + fl, (fr - fl) * L\n"
        "def law(k, s, rho, sw):\n    return k * s + rho * sw\n"
        "def pose(x, L, th, h, a):\n    return x + L * math.sin(th), x + h * a + L\n"
        "def mid(a, b, h):\n    return 0.5 * (a + b), 0.5 * h * (a + b)\n"
        "def trapezoid(o, vr, vl, L, h):\n    wh = (vr - vl) / L\n    return 0.5 * h * (o + wh)\n"
        "def simpson(h, f0, f1, f2):\n    return h / 3.0 * (f0 + 4 * f1 + f2)\n"
        "def weights(a, b, c, d):\n    return 2 * a + b + c + 2 * d\n"
    )
    found = copies(pkg)
    assert found["wheel map"] == {("copies.py", "a"), ("copies.py", "b")}
    assert found["friction law"] == {("copies.py", "c"), ("copies.py", "d"), ("copies.py", "e")}
    assert found["disturbance"] == {("copies.py", "f"), ("copies.py", "g"), ("copies.py", "h")}
    assert found["inverse wheel map"] == {("copies.py", "i"), ("copies.py", "j")}
    assert found["RK4 step"] == {("copies.py", "k"), ("copies.py", "m")}
