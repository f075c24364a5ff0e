"""The problem's inputs (constraint, c_s, r0, dps): their ranges and validation.

The one statement of what a shape's inputs may be, shared by the expansions
(``asymptotics.predict``) and the numerics (``numerics.solve`` and everything
above it); standard library only, so either side imports it without pointing
up.  ``InputError`` names the argument and says expected versus got; the
command line turns it into one line and exit status 2 (``cli_line``).
"""

from __future__ import annotations

import math
import numbers
import re
from decimal import Decimal, localcontext
from fractions import Fraction

CONSTRAINTS = ("area", "volume")
SQRT2 = math.sqrt(2.0)
MIN_DPS, MAX_DPS = 15, 1000
# The smallest ring radius the solver is measured to reach: at dps 30 both constraints
# converge down to r0 = 1e-16 (15 s and 25 s on the 2-core machine; guard digits
# 2 log10(1/r0)); at r0 = 1e-20 the double-precision continuation had not finished after
# 300 s (a neck far below double precision's resolution of a vesicle of size 1).
MIN_R0 = 1e-16
MAX_R0_VOLUME = 3.0  # fixed volume: beyond self-contact (r0 ~ 1.66) the profile self-intersects


class InputError(ValueError):
    """Bad input to a public entry point; the message names the argument."""

    def __init__(self, argument: str, expected: str, got):
        self.argument = argument
        self.expected = expected
        self.got = got
        super().__init__(f"{argument}: expected {expected}, got {got!r}")

    def cli_line(self, command: str) -> str:
        """The one line the command line prints for this error (an exact real shown as
        the text it was given)."""
        got = self.got.text if isinstance(self.got, ExactReal) else self.got
        option = self.argument.replace("_", "-")  # the option's spelling (--area-fraction)
        return (f"ringvesicle {command}: error: argument --{option}: expected "
                f"{self.expected}, got {got!r}\n")


# --- exact real inputs -------------------------------------------------------------------
# A real input keeps every digit it was given (docs/exact_inputs.md).  Strings are read by a
# small recursive-descent grammar, never eval:
#   expr  := term (("+" | "-") term)*         term := unary (("*" | "/") unary)*
#   unary := ("+" | "-") unary | power        power := atom (("^" | "**") unary)?
#   atom  := number | "pi" | ("sqrt" | "cbrt") "(" expr ")" | "(" expr ")"
MAX_TEXT = 10000  # characters of one real input
MAX_DEPTH = 60  # nesting of parentheses and unary signs
MAX_EXPONENT = 10000  # |exponent| of ^ (10^(10^10) would not finish)
GUARD_BITS = 40  # an expression is evaluated this many bits above the context, then rounded
_TOKEN = re.compile(r"\s*(?:(?P<num>(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)|(?P<name>[A-Za-z_]+)"
                    r"|(?P<op>\*\*|[-+*/^()]))")
FUNCTIONS = ("sqrt", "cbrt")


class _Syntax(ValueError):
    pass


def _tokens(text):
    out, i = [], 0
    text = text.strip()
    while i < len(text):
        m = _TOKEN.match(text, i)
        if not m or m.end() == i:
            raise _Syntax(f"unexpected {text[i:i + 10]!r}")
        kind = m.lastgroup
        out.append((kind, m.group(kind)))
        i = m.end()
        while i < len(text) and text[i].isspace():
            i += 1
    return out


class _Parser:
    """Recursive descent over the tokens; nodes are tuples ("num", text), ("pi",),
    (op, a, b) for + - * / ^, ("neg", a), (function, a)."""

    def __init__(self, tokens):
        self.t, self.i, self.depth = tokens, 0, 0

    def peek(self):
        return self.t[self.i] if self.i < len(self.t) else (None, None)

    def take(self, value=None):
        tok = self.peek()
        if tok[0] is None or (value is not None and tok[1] != value):
            raise _Syntax(f"expected {value or 'more'}")
        self.i += 1
        return tok

    def parse(self):
        node = self.expr()
        if self.i != len(self.t):
            raise _Syntax(f"unexpected {self.t[self.i][1]!r}")
        return node

    def deeper(self):
        self.depth += 1
        if self.depth > MAX_DEPTH:
            raise _Syntax("nested too deeply")

    def expr(self):
        node = self.term()
        while self.peek()[1] in ("+", "-"):
            op = self.take()[1]
            node = (op, node, self.term())
        return node

    def term(self):
        node = self.unary()
        while self.peek()[1] in ("*", "/"):
            op = self.take()[1]
            node = (op, node, self.unary())
        return node

    def unary(self):
        if self.peek()[1] in ("+", "-"):
            op = self.take()[1]
            self.deeper()
            inner = self.unary()
            self.depth -= 1
            return ("neg", inner) if op == "-" else inner
        return self.power()

    def power(self):
        base = self.atom()
        if self.peek()[1] in ("^", "**"):
            self.take()
            self.deeper()
            exponent = self.unary()
            self.depth -= 1
            return ("^", base, exponent)
        return base

    def atom(self):
        kind, value = self.take()
        if kind == "num":
            exponent = value.lower().partition("e")[2]
            if exponent and abs(int(exponent)) > MAX_EXPONENT:
                raise OverflowError(f"exponent beyond +-{MAX_EXPONENT}")
            return ("num", value)
        if kind == "name":
            name = value.lower()
            if name == "pi":
                return ("pi",)
            if name in FUNCTIONS:
                self.take("(")
                self.deeper()
                inner = self.expr()
                self.depth -= 1
                self.take(")")
                return (name, inner)
            raise _Syntax(f"unknown name {value!r} (known: pi, sqrt, cbrt)")
        if value == "(":
            self.deeper()
            inner = self.expr()
            self.depth -= 1
            self.take(")")
            return inner
        raise _Syntax(f"unexpected {value!r}")


def _arithmetic(op, a, b):
    """a op b for + - * / (Fractions, mpf or Decimal alike)."""
    if op == "+":
        return a + b
    if op == "-":
        return a - b
    if op == "*":
        return a * b
    if b == 0:
        raise ZeroDivisionError("division by zero")
    return a / b


def _rational(node):
    """The exact value of a node as a Fraction, or None where it is not rational."""
    kind = node[0]
    if kind == "num":
        return Fraction(node[1])
    if kind == "pi" or kind in FUNCTIONS:
        return None
    if kind == "neg":
        a = _rational(node[1])
        return None if a is None else -a
    a, b = _rational(node[1]), _rational(node[2])
    if a is None or b is None:
        return None
    if kind != "^":
        return _arithmetic(kind, a, b)
    # "^": exact only for an integer exponent
    if b.denominator != 1:
        return None
    if abs(b) > MAX_EXPONENT:
        raise _Syntax(f"exponent beyond +-{MAX_EXPONENT}")
    if a == 0 and b < 0:
        raise ZeroDivisionError("0 to a negative power")
    return a ** int(b)


def _evaluate(node, ctx):
    kind = node[0]
    if kind == "num":
        return ctx.mpf(node[1])
    if kind == "pi":
        return +ctx.pi
    if kind == "neg":
        return -_evaluate(node[1], ctx)
    if kind == "sqrt":
        a = _evaluate(node[1], ctx)
        if a < 0:
            raise _Syntax("sqrt of a negative number")
        return ctx.sqrt(a)
    if kind == "cbrt":
        a = _evaluate(node[1], ctx)
        return ctx.cbrt(a) if a >= 0 else -ctx.cbrt(-a)
    a, b = _evaluate(node[1], ctx), _evaluate(node[2], ctx)
    if kind != "^":
        return _arithmetic(kind, a, b)
    if abs(b) > MAX_EXPONENT:
        raise _Syntax(f"exponent beyond +-{MAX_EXPONENT}")
    if a == 0 and b <= 0:
        raise ZeroDivisionError("0 to a power <= 0")
    if a < 0 and b != int(b):
        raise _Syntax("a negative number to a non-integer power")
    return ctx.power(a, int(b)) if b == int(b) else ctx.power(a, b)


class _DecimalContext:
    """The few operations ``_evaluate`` needs, in ``decimal`` at the current precision."""

    @staticmethod
    def mpf(text):
        return Decimal(text)

    @property
    def pi(self):  # Machin: pi = 16 atan(1/5) - 4 atan(1/239)
        return 16 * self._atan_inv(5) - 4 * self._atan_inv(239)

    @staticmethod
    def _atan_inv(n):
        term = Decimal(1) / n
        total, k, n2 = term, 1, n * n
        while True:
            term = -term / n2
            add = term / (2 * k + 1)
            if total + add == total:
                return total
            total, k = total + add, k + 1

    @staticmethod
    def sqrt(a):
        return a.sqrt()

    @staticmethod
    def cbrt(a):
        return a if a == 0 else (a.ln() / 3).exp()

    @staticmethod
    def power(a, b):
        return a ** b if isinstance(b, int) else (b * a.ln()).exp()


class ExactReal(float):
    """A real input with every digit it was given (docs/exact_inputs.md).

    As a ``float`` it is the double view (correctly rounded): double-precision stages use
    it as they are.  ``text`` is what was given (``str``, the JSON echo), ``key`` a
    canonical form (the cache key), ``at(ctx)`` the value at a context's precision, and
    ``fraction`` the exact rational value (None for irrational expressions).  Arithmetic
    gives plain floats (the double view); working-precision code uses ``at(ctx)``.

    >>> x = ExactReal("2^(4/3)")
    >>> float(x), str(x), x.fraction is None
    (2.5198420997897464, '2^(4/3)', True)
    """

    __slots__ = ("text", "key", "fraction", "_node")

    def __new__(cls, text: str):
        if not isinstance(text, str):
            raise TypeError("ExactReal takes text; use exact_real(name, value) for others")
        if len(text) > MAX_TEXT:
            raise _Syntax(f"longer than {MAX_TEXT} characters")
        node = _Parser(_tokens(text)).parse()
        fraction = _rational(node)
        if fraction is not None:
            double = float(fraction)  # correctly rounded
        else:  # 40 digits in decimal arithmetic (no mpmath here: standard library only)
            with localcontext() as dctx:
                dctx.prec, dctx.Emax, dctx.Emin = 40, 10**6, -10**6
                double = float(_evaluate(node, _DecimalContext()))
        self = super().__new__(cls, double)
        self.text = "".join(text.split())
        self.fraction = fraction
        if fraction is None:
            self.key = self.text.lower()
        elif fraction.denominator == 1:
            self.key = str(fraction.numerator)
        else:
            self.key = f"{fraction.numerator}/{fraction.denominator}"
        self._node = node
        return self

    def at(self, ctx):
        """The value at ``ctx``'s precision (an mpf of that context)."""
        if self._node[0] == "num":
            return ctx.mpf(self._node[1])  # a decimal literal: correctly rounded
        if self.fraction is not None:
            n, d = self.fraction.numerator, self.fraction.denominator
            with ctx.workprec(max(ctx.prec, n.bit_length(), d.bit_length()) + GUARD_BITS):
                v = ctx.mpf(n) / ctx.mpf(d)
        else:
            with ctx.extraprec(GUARD_BITS):
                v = _evaluate(self._node, ctx)
        return +v

    def __str__(self):
        return self.text

    def __repr__(self):
        return f"ExactReal({self.text!r})"

    def __format__(self, spec):
        return float.__format__(float(self), spec)

    def __eq__(self, other):
        if isinstance(other, ExactReal):
            return self.key == other.key
        return float(self) == other

    def __ne__(self, other):
        return not self == other

    __hash__ = float.__hash__

    def __reduce__(self):
        return (ExactReal, (self.text,))

    def __copy__(self):
        return self

    def __deepcopy__(self, memo):
        return self


def _mpf_text(man, exp):
    """The exact decimal of man * 2^exp."""
    if exp >= 0:
        return str(man << exp)
    digits = str(abs(man) * 5 ** (-exp)).rjust(-exp + 1, "0")
    sign = "-" if man < 0 else ""
    return f"{sign}{digits[:exp]}.{digits[exp:]}".rstrip("0").rstrip(".") or "0"


def _as_text(value):
    """The decimal (or expression) a Python number spells, or None if it is not one."""
    if isinstance(value, float):  # float and np.float64: the shortest round-trip decimal
        return float.__repr__(value)
    if isinstance(value, int):
        return str(value)
    if isinstance(value, Decimal):
        return str(value) if value.is_finite() else None
    if isinstance(value, numbers.Rational):  # Fraction, gmpy2.mpq, ...
        n, d = int(value.numerator), int(value.denominator)
        return str(n) if d == 1 else f"{n}/{d}"
    if type(value).__name__ == "mpf" and hasattr(value, "man_exp"):  # mpmath: exact binary
        if not value == value or value in (value.context.inf, value.context.ninf):
            return None
        man, exp = value.man_exp
        return _mpf_text(int(man), int(exp))
    dtype = getattr(value, "dtype", None)
    if dtype is not None and getattr(value, "shape", None) == ():  # numpy scalar, 0-d array
        scalar = value[()]
        if dtype.kind == "f":
            return str(scalar)  # numpy prints the shortest decimal of its own dtype
        if dtype.kind in "iu":
            return str(int(scalar))
    return None


def exact_real(name: str, value) -> ExactReal:
    """``value`` as an ExactReal, or InputError naming ``name``.

    Accepted: ExactReal; int; float and numpy scalars / 0-d arrays (the decimal they
    print); Decimal; Fraction (any numbers.Rational); mpmath mpf (its exact binary value);
    a string in the grammar above (``"2.732"``, ``"2*sqrt(2)"``, ``"2^(4/3)"``).
    """
    if isinstance(value, ExactReal):
        return value
    if isinstance(value, bool) or getattr(getattr(value, "dtype", None), "kind", "") == "b":
        raise InputError(name, "a real number", value)
    text = value if isinstance(value, str) else _as_text(value)
    if text is None:
        raise InputError(name, "a real number (int, float, Decimal, Fraction, mpf, numpy "
                         "scalar, or a decimal or expression as text)", value)
    try:
        x = ExactReal(text)
    except OverflowError:
        raise InputError(name, "a finite real number", value) from None
    except (_Syntax, ZeroDivisionError, ValueError) as exc:
        what = "a finite real number" if text.strip().lower().lstrip("+-") in (
            "inf", "infinity", "nan") else "a real number or an expression of numbers, + - * / " \
            f"^, sqrt, cbrt, pi ({exc})"
        raise InputError(name, what, value) from None
    if not math.isfinite(x):
        raise InputError(name, "a finite real number", value)
    return x


def check_inputs(constraint, cs, r0, dps, min_r0: float = MIN_R0):
    """Validate the public inputs; returns them normalised: c_s and r0 as ExactReal (their
    double view where used as floats, every digit given through ``at(ctx)``).
    ``min_r0``: the smallest r0 accepted (the solver's measured range by default; the
    expansions, which hold for any small r0, pass 0)."""
    if constraint not in CONSTRAINTS:
        raise InputError("constraint", "'area' or 'volume'", constraint)
    csf = exact_real("cs", cs)
    r0f = exact_real("r0", r0)
    if r0f <= 0:
        raise InputError("r0", "r0 > 0", r0)
    if r0f < min_r0:
        raise InputError("r0", f"r0 >= {min_r0:g} (the smallest ring radius the solver is "
                         "measured to reach; below it the neck expansion holds)", r0)
    if constraint == "area" and r0f >= SQRT2:
        raise InputError("r0", "r0 < sqrt(2) for fixed area (the disc limit)", r0)
    if constraint == "volume" and r0f > MAX_R0_VOLUME:
        raise InputError("r0", "r0 <= 3 for fixed volume (self-contact is near 1.66)", r0)
    if isinstance(dps, bool) or not isinstance(dps, int):
        raise InputError("dps", f"an integer in [{MIN_DPS}, {MAX_DPS}]", dps)
    if not MIN_DPS <= dps <= MAX_DPS:
        raise InputError("dps", f"an integer in [{MIN_DPS}, {MAX_DPS}]", dps)
    if abs(csf) > 50:
        raise InputError("cs", "|cs| <= 50", cs)
    return constraint, csf, r0f, dps
