"""The whitelisted polynomial parser of issue #11 item 4 (nfgen.world.polynomial)."""

from __future__ import annotations

import builtins
import inspect
import io
import tokenize
from fractions import Fraction

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import nfgen.world.polynomial as polynomial
from nfgen.world.polynomial import (
    MAX_CHARS,
    MAX_DEGREE,
    MAX_DEPTH,
    PolynomialError,
    parse_polynomial,
    polynomial_terms,
)


def terms(text: str) -> dict[tuple[int, int], float]:
    return {(i, j): c for i, j, c in polynomial_terms(text)}


def test_expansion_is_exact_then_rounded_once() -> None:
    # In floats 0.1 * 10 - 1 = 0 but 0.1 * 3 - 0.3 = 5.6e-17: exact arithmetic cancels both.
    assert terms("0.1*3*x - 0.3*x + x**2 + y**2 - 1") == {(0, 0): -1.0, (2, 0): 1.0, (0, 2): 1.0}
    # (x + 0.1)^3 = x^3 + 0.3 x^2 + 0.03 x + 0.001, each the double nearest the decimal
    assert terms("(x + 0.1)**3 + y**2") == {
        (3, 0): 1.0,
        (2, 0): 0.3,
        (1, 0): 0.03,
        (0, 0): 0.001,
        (0, 2): 1.0,
    }
    # division by a constant: the double nearest 1/3, not 1 * (1/3.0) rounded twice
    assert terms("x**2/3 + y**2/(1.5*2) - 1/3")[(2, 0)] == float(Fraction(1, 3))
    assert parse_polynomial("(x - y)*(x + y)") == {(2, 0): 1, (0, 2): -1}


def test_grammar_accepts_what_the_issue_lists() -> None:
    assert terms("-x**2 + +y - -1") == {(2, 0): -1.0, (0, 1): 1.0, (0, 0): 1.0}
    assert terms("1.5e1*x + .5*y + 2.*x**0") == {(1, 0): 15.0, (0, 1): 0.5, (0, 0): 2.0}
    assert terms(" ( x*y ) ** 6 - 1 ")[(6, 6)] == 1.0


@pytest.mark.parametrize(
    ("text", "words", "position"),
    [
        ("__import__('os').system('rm -rf /')", "name '__import__' is not allowed", 1),
        ("x.__class__", "character '.' is not allowed", 2),
        ("(lambda: x)()", "name 'lambda' is not allowed", 2),
        ("sin(x)", "name 'sin' is not allowed", 1),
        ("x**99999999", "exponent 99999999 exceeds 12", 4),
        ("x**-1", "literal non-negative integer", 2),
        ("x**0.5", "literal non-negative integer", 2),
        ("x**y", "literal non-negative integer", 2),
        ("x**2**2", "chained '**'", 5),
        ("x/y", "division by an expression in x or y", 2),
        ("x/(1 - 1)", "division by zero", 2),
        ("nan*x", "'nan' is not allowed", 1),
        ("x + inf", "'inf' is not allowed", 5),
        ("1e999999*x", "exponent exceeds 400", 2),
        ("2x", "an operator is missing", 2),
        ("x**7*y**6", "degree 13", 5),
        ("(x + y)**7*(x - y)**6", "degree 13", 11),
        ("x^2", "character '^' is not allowed", 2),
        ("x +", "ends too early", 4),
        ("(x", "'(' is never closed", 1),
        ("x)", "unbalanced ')'", 2),
        ("", "empty", 1),
        ("x;", "character ';' is not allowed", 2),
        ("x\n+ y", "character '\\\\n' is not allowed", 2),
        ("((2**12)**12)**12 * x", "exceeds the double range", 1),
        ("0*x + 1", "constant", 1),
    ],
)
def test_refusals_say_what_and_where(text: str, words: str, position: int) -> None:
    with pytest.raises(PolynomialError) as exc:
        polynomial_terms(text)
    assert words in exc.value.problem, exc.value.problem
    assert exc.value.position == position, str(exc.value)


def test_limits_are_checked_before_the_work() -> None:
    deep = "(" * 100_000 + "x" + ")" * 100_000  # never parsed: the length comes first
    with pytest.raises(PolynomialError, match=f"more than {MAX_CHARS}"):
        polynomial_terms(deep)
    nested = "(" * (MAX_DEPTH + 1) + "x" + ")" * (MAX_DEPTH + 1) + "**2 + y**2 - 1"
    assert len(nested) < MAX_CHARS
    with pytest.raises(PolynomialError, match=f"nested more than {MAX_DEPTH} deep") as exc:
        polynomial_terms(nested)
    assert exc.value.position == MAX_DEPTH + 1
    ok = "(" * MAX_DEPTH + "x" + ")" * MAX_DEPTH + "**2 + y**2 - 1"
    assert terms(ok) == {(2, 0): 1.0, (0, 2): 1.0, (0, 0): -1.0}
    assert max(i + j for i, j, _ in polynomial_terms(f"x**{MAX_DEGREE} + y**2 - 1")) == 12


def test_the_parser_never_evaluates_the_text(monkeypatch: pytest.MonkeyPatch) -> None:
    # No name of an evaluator appears in the module's code (docstrings aside).
    tokens = tokenize.generate_tokens(io.StringIO(inspect.getsource(polynomial)).readline)
    names = {t.string for t in tokens if t.type == tokenize.NAME}
    banned = {"eval", "exec", "compile", "sympify", "parse_expr", "ast", "sympy", "__import__"}
    assert not names & banned, names & banned

    def refuse(*args: object, **kwargs: object) -> None:
        raise AssertionError("eval called")

    monkeypatch.setattr(builtins, "eval", refuse)
    monkeypatch.setattr(builtins, "exec", refuse)
    assert terms("(x - 1)**2 + y**2 - 0.25")[(1, 0)] == -2.0


# -- against an independent expansion (SymPy on trusted, generated text) -------------------


_NUMBERS = st.sampled_from(["0", "1", "2", "0.5", "1.25", "3e-1", ".75", "10", "1e2", "0.001"])


def _expressions(depth: int = 3):
    leaf = st.one_of(_NUMBERS, st.sampled_from(["x", "y"]))
    if depth == 0:
        return leaf
    sub = _expressions(depth - 1)
    return st.one_of(
        leaf,
        st.tuples(sub, st.sampled_from(["+", "-", "*"]), sub).map(
            lambda t: f"({t[0]} {t[1]} {t[2]})"
        ),
        st.tuples(sub, st.integers(0, 3)).map(lambda t: f"({t[0]})**{t[1]}"),
        st.tuples(sub, _NUMBERS.filter(lambda s: float(s) != 0)).map(lambda t: f"{t[0]}/{t[1]}"),
        sub.map(lambda s: f"-{s}"),
    )


@settings(max_examples=300, deadline=None)
@given(_expressions())
def test_exact_expansion_agrees_with_sympy(text: str) -> None:
    import sympy as sp

    x, y = sp.symbols("x y")
    try:
        got = parse_polynomial(text)
    except PolynomialError as exc:
        assert "degree" in exc.problem, (text, exc)  # the only refusal of such text
        return
    # The oracle: SymPy with every decimal literal read as an exact rational.
    want = sp.Poly(sp.expand(sp.sympify(text, rational=True)), x, y)
    expected = {m: Fraction(int(c.p), int(c.q)) for m, c in want.terms() if c != 0}
    assert got == expected, text


@settings(max_examples=500, deadline=None)
@given(st.text(alphabet="xy0123456789.eE+-*/() \tnaisl_'[]", max_size=60))
def test_any_text_gives_terms_or_a_polynomial_error(text: str) -> None:
    try:
        out = polynomial_terms(text)
    except PolynomialError as exc:
        assert 1 <= exc.position <= max(1, len(text) + 1), (text, exc.position)
    else:
        assert out and all(isinstance(c, float) and c == c for _, _, c in out)


# -- the centred coefficients generated code holds (issue #11, docs/numerics.md) ------------


@pytest.mark.parametrize(
    ("text", "center"),
    [
        ("((x - 1.5)**2 + (y - 1)**2)**6 - 0.5**12", (1.5, 1.0)),  # dyadic: terms exact
        ("x**5*y - 3*x**2*y**3 + 0.25*y**4 + 2*x - 7", (0.375, -1.25)),
        ("((x + 1.5)**2 + 2*(y - 1.5)**2 + 0.3*(x + 1.5)*(y - 1.5))**6 - 0.001", (-1.5, 1.5)),
        ("(x - 0.3)**4 + (y + 0.7)**2 - 0.01", (0.3, -0.7)),  # a centre that is no decimal
    ],
)
def test_centred_coefficients_are_the_polynomial_exactly_rounded_once(text, center) -> None:
    """sum c'_ij d^i d^j with the exact centred coefficients is the model's polynomial
    sum c_ij x^i y^j exactly (rationals, at random points), the user's text itself where
    its coefficients are doubles, and each stored c'_ij is the double nearest the exact
    one (one rounding)."""
    import random

    from nfgen.world.model import Polynomial
    from nfgen.world.polynomial import centred_terms, shifted_terms

    user = parse_polynomial(text)
    model = polynomial_terms(text)
    o = Polynomial(center=center, beta=text, terms=model)
    exact = shifted_terms(model, center)
    stored = {(i, j): c for i, j, c in o.centred}
    assert o.centred == centred_terms(model, center)
    assert set(stored) == {k for k, v in exact.items() if float(v) != 0.0}
    for key, c in stored.items():
        assert c == float(exact[key])  # Fraction -> float: correctly rounded
    dyadic = all(Fraction(c) == user[(i, j)] for i, j, c in model) and len(model) == len(user)
    assert dyadic == (text.startswith("((x - 1.5)") or text.startswith("x**5"))
    rng = random.Random(11)
    cx, cy = Fraction(center[0]), Fraction(center[1])
    for _ in range(25):
        x_ = Fraction(rng.uniform(-4, 4)) + Fraction(rng.randint(-9, 9), 7)
        y_ = Fraction(rng.uniform(-4, 4)) - Fraction(rng.randint(-9, 9), 13)
        absolute = sum(Fraction(c) * x_**i * y_**j for i, j, c in model)
        centred = sum(v * (x_ - cx) ** i * (y_ - cy) ** j for (i, j), v in exact.items())
        assert centred == absolute
        if dyadic:
            assert centred == sum(v * x_**i * y_**j for (i, j), v in user.items())


def test_centred_coefficients_beyond_the_double_range_are_refused() -> None:
    from nfgen.world.polynomial import centred_terms

    with pytest.raises(PolynomialError, match="about the center exceeds the double range"):
        centred_terms(((12, 0, 1e300),), (1e4, 0.0))


def _world_with_polynomial(beta: str, center: tuple[float, float]):
    from pathlib import Path

    from nfgen.world import parse_world

    text = (Path(__file__).parent / "data" / "mixed.toml").read_text()
    head, rest = text.split('beta = "', 1)
    text = head.replace("center = [-1.5, 1.5]", f"center = [{center[0]}, {center[1]}]")
    text += f'beta = "{beta}"' + rest.split('"', 1)[1]
    return parse_world(text.encode(), "w.toml", "w")


def test_the_domain_of_a_polynomial_is_one_rule() -> None:
    """World.warnings applies POLY_CONDITION_MAX to poly_condition (the centred form): a
    degree-12 disc far from the origin is inside it (it was warned about in absolute
    coordinates), a thin rotated ellipse whose centred terms cancel 1e4-fold is outside
    the float domain only; docs/numerics.md states the same limits."""
    from pathlib import Path

    from nfgen.float_domain import POLY_CONDITION_MAX, poly_condition

    disc = _world_with_polynomial("((x + 1.5)**2 + (y - 1.5)**2)**6 - 0.4**12", (-1.5, 1.5))
    assert poly_condition(disc.obstacles[3]) < 2
    assert not [w for w in disc.warnings if "polynomial" in w]
    thin = _world_with_polynomial(
        "10001*(x + 1.5)**2 - 19998*(x + 1.5)*(y - 1.5) + 10001*(y - 1.5)**2 - 0.01", (-1.5, 1.5)
    )
    cond = poly_condition(thin.obstacles[3])
    assert POLY_CONDITION_MAX["float"] < cond < POLY_CONDITION_MAX["double"]
    got = [w for w in thin.warnings if "polynomial" in w]
    assert len(got) == 1 and got[0].startswith("float code: polynomial obstacle #4")
    docs = Path(__file__).parents[1] / "docs"
    numerics = (docs / "numerics.md").read_text()
    assert f"≈ {POLY_CONDITION_MAX['float']:.0f} (float)" in numerics
    assert f"≈ {POLY_CONDITION_MAX['double'] / 1e6:.1f}·10⁶ (double)" in numerics
    assert "3·10⁹" not in numerics  # the former second rule
    assert "1700" not in (docs / "world-format.md").read_text()  # stated once, in numerics
