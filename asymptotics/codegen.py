"""Turn SymPy expressions into the numeric code the solver runs.

Two forms are produced from one expression list:

* straight-line Python (``def f(y, mu, p, c_s, sin, cos, q)``) that works on
  floats or on mpmath numbers: rationals are printed as ``q(n, d)`` so they
  are bound to the caller's precision, never rounded to a double;
* a *tape* -- a flat tuple of elementary operations (add, sub, mul, div,
  sincos, neg) over numbered slots -- from which the Taylor integrator
  computes Taylor coefficients of any order by automatic differentiation.
"""

from __future__ import annotations

import sympy as sp
from sympy.printing.pycode import PythonCodePrinter


class _GenericPrinter(PythonCodePrinter):
    """Prints exact rationals as q(n, d) and sin/cos as bare names."""

    def _print_Rational(self, expr):
        return f"q({expr.p}, {expr.q})"

    def _print_Integer(self, expr):
        return str(expr.p)

    def _print_Half(self, expr):
        return "q(1, 2)"

    def _print_sin(self, expr):
        return f"sin({self._print(expr.args[0])})"

    def _print_cos(self, expr):
        return f"cos({self._print(expr.args[0])})"

    def _print_Pi(self, expr):
        return "pi"

    def _print_Pow(self, expr, rational=False):
        b, e = expr.as_base_exp()
        if e.is_Integer and e > 0:
            # parenthesised as a whole: it may stand after a "/" (x/(a)*(a) was a bug)
            body = "*".join([f"({self._print(b)})"] * int(e))
            return body if e == 1 else f"({body})"
        if e.is_Integer and e < 0:
            return "1/(" + "*".join([f"({self._print(b)})"] * int(-e)) + ")"
        return super()._print_Pow(expr, rational)


def pycode(expr: sp.Expr) -> str:
    return _GenericPrinter().doprint(expr)


def _function_source(name, args, exprs, printer, prefix, doc) -> str:
    """``def name(args)`` returning the tuple of ``exprs``, common subexpressions named."""
    repl, reduced = sp.cse(exprs, symbols=sp.numbered_symbols(prefix))
    lines = [f"def {name}({args}):", f'    """{doc}"""']
    lines += [f"    {sym} = {printer.doprint(val)}" for sym, val in repl]
    lines.append("    return (")
    lines += [f"        {printer.doprint(e)}," for e in reduced]
    lines.append("    )")
    return "\n".join(lines) + "\n"


class _TypedPrinter(_GenericPrinter):
    """Integers as q(n, 1) too, so every value has the caller's number type (a
    compiled caller needs a tuple of one type)."""

    def _print_Integer(self, expr):
        return f"q({expr.p}, 1)"


def straight_line_function(name: str, args: str, exprs, symbols_map: dict, doc: str,
                           uniform: bool = False) -> str:
    """Python source of a function returning a tuple of ``exprs`` (after CSE).

    ``uniform``: integer constants are printed as ``q(n, 1)`` (one number type in the
    returned tuple).
    """
    exprs = [sp.sympify(e).subs(symbols_map) for e in exprs]
    printer = _TypedPrinter() if uniform else _GenericPrinter()
    return _function_source(name, args, exprs, printer, "t", doc)


class TapeBuilder:
    """Record expressions as elementary operations on numbered slots.

    Slots 0..n_inputs-1 are the inputs (state, then parameters); constants
    get slots of their own (kind 'const', value as an exact (p, q) pair).
    """

    def __init__(self, inputs):
        self.slot = {s: i for i, s in enumerate(inputs)}
        self.n = len(inputs)
        self.ops: list[tuple] = []
        self.consts: list[tuple[int, tuple[int, int]]] = []
        self.memo: dict = {}

    def _new(self):
        self.n += 1
        return self.n - 1

    def const(self, value: sp.Rational) -> int:
        value = sp.Rational(value)
        key = ("const", value)
        if key not in self.memo:
            k = self._new()
            self.consts.append((k, (int(value.p), int(value.q))))
            self.memo[key] = k
        return self.memo[key]

    def emit(self, op, *args) -> int:
        key = (op, *args)
        if key in self.memo:
            return self.memo[key]
        out = self._new()
        self.ops.append((op, out, *args))
        self.memo[key] = out
        return out

    def build(self, expr: sp.Expr) -> int:
        if expr in self.slot:
            return self.slot[expr]
        if expr.is_Rational:
            return self.const(expr)
        if expr.is_Add:
            terms = list(expr.args)
            pos = [t for t in terms if not _is_negative(t)]
            neg = [-t for t in terms if _is_negative(t)]
            acc = self.build(pos[0]) if pos else None
            for t in pos[1:]:
                acc = self.emit("add", acc, self.build(t))
            for t in neg:
                acc = self.emit("sub", acc, self.build(t)) if acc is not None else self.emit(
                    "neg", self.build(t))
            return acc
        if expr.is_Mul:
            coeff, rest = expr.as_coeff_Mul()
            if coeff == -1:
                return self.emit("neg", self.build(rest))
            num, den = sp.fraction(expr)
            if den != 1:
                return self.emit("div", self.build(num), self.build(den))
            factors = list(expr.args)
            # constants first: the integrator multiplies by a constant in O(1)
            factors.sort(key=lambda f: 0 if f.is_Rational else 1)
            acc = self.build(factors[0])
            for f in factors[1:]:
                acc = self.emit("mul", acc, self.build(f))
            return acc
        if expr.is_Pow:
            b, e = expr.as_base_exp()
            if e.is_Integer and e > 0:
                base = self.build(b)
                acc = base
                for _ in range(int(e) - 1):
                    acc = self.emit("mul", acc, base)
                return acc
            if e.is_Integer and e < 0:
                return self.emit("div", self.const(1), self.build(b ** (-e)))
        if isinstance(expr, (sp.sin, sp.cos)):
            arg = self.build(expr.args[0])
            key = ("sincos", arg)
            if key not in self.memo:
                s_out, c_out = self._new(), self._new()
                self.ops.append(("sincos", s_out, c_out, arg))
                self.memo[key] = (s_out, c_out)
            s_out, c_out = self.memo[key]
            return s_out if isinstance(expr, sp.sin) else c_out
        raise TypeError(f"no tape operation for {expr!r}")


def _is_negative(term) -> bool:
    c, _ = term.as_coeff_Mul()
    return c.is_negative


def build_tape(inputs, exprs):
    """Tape for ``exprs`` (after CSE); returns (ops, consts, outputs, n_slots)."""
    repl, reduced = sp.cse([sp.sympify(e) for e in exprs], symbols=sp.numbered_symbols("_t"))
    tb = TapeBuilder(inputs)
    for sym, val in repl:
        tb.slot[sym] = tb.build(val)
    outputs = [tb.build(e) for e in reduced]
    return tuple(tb.ops), tuple(tb.consts), tuple(outputs), tb.n


class _NamespacePrinter(_GenericPrinter):
    """Like the generic printer, with every elementary function taken from ``fn``.

    ``fn`` is an object with sqrt, asinh, atan, log, exp, sin, cos, tanh,
    cosh, power, pi and q(n, d): an mpmath context wrapper or numpy (see
    ``asymptotics.predict``), so one generated function serves both.
    """

    def _print_Function(self, expr):
        name = expr.func.__name__
        if name == "acot":  # acot(t) = pi/2 - atan(t) for t >= 0
            return f"(fn.pi/2 - fn.atan({self._print(expr.args[0])}))"
        return f"fn.{name}({', '.join(self._print(a) for a in expr.args)})"

    _print_sin = _print_cos = _print_tanh = _print_sech = _print_cosh = _print_asinh = \
        _print_atanh = _print_atan = _print_asin = _print_log = _print_exp = _print_acot = \
        _print_Function

    def _print_Rational(self, expr):
        return f"fn.q({expr.p}, {expr.q})"

    def _print_Half(self, expr):
        return "fn.q(1, 2)"

    def _print_Pi(self, expr):
        return "fn.pi"

    def _print_Pow(self, expr, rational=False):
        b, e = expr.as_base_exp()
        if e == sp.S.Half:
            return f"fn.sqrt({self._print(b)})"
        if e == -sp.S.Half:
            return f"(1/fn.sqrt({self._print(b)}))"
        if e.is_Integer:
            return super()._print_Pow(expr, rational)
        return f"fn.power({self._print(b)}, {self._print(e)})"


def namespace_function(name: str, args: str, exprs, doc: str) -> str:
    """Python source of ``def name(args, fn)`` returning a tuple of ``exprs`` (after CSE)."""
    exprs = [sp.sympify(e) for e in exprs]
    return _function_source(name, f"{args}, fn", exprs, _NamespacePrinter(), "t_", doc)
