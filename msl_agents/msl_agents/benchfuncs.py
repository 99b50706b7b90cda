"""The 30 two-dimensional benchmark functions of the thesis (§3.1, Table 4.2) and ZDT1–3.

Every function is vectorised: it takes ``x`` of shape ``(n, 2)`` and returns ``(n,)``
floats (float64). Labels F1..F30 follow Table 4.2 / Addendum A of the thesis.

Formulas, domains and optima are the checked ones of ``shared/benchmark_functions.md``.
Sources: Jamil & Yang 2013, "A literature survey of benchmark functions for global
optimization problems" (J&Y below), the go_benchmark_functions of scipy's benchmark suite,
Haupt & Haupt 2004 ("Practical genetic algorithms"), and the thesis's own code (Addendum B)
where the thesis defines a variant. Each function's docstring names its source and where the
thesis's printed equation differs.

The minimisers stored in ``x_opt`` were polished numerically (L-BFGS-B / Nelder-Mead from the
published minimiser); ``f_opt`` is the checked global minimum.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from msl_agents.optim.problem import Problem

PI = np.pi

__all__ = [
    "FUNCTIONS",
    "BenchFunction",
    "get_function",
    "zdt1",
    "zdt2",
    "zdt3",
    "zdt_problem",
]


def _xy(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    x = np.asarray(x, dtype=float)
    return x[..., 0], x[..., 1]


def ackley2(x: np.ndarray) -> np.ndarray:
    """F1 Ackley 2 (J&Y no. 2), eq. 3.1 as printed."""
    x1, x2 = _xy(x)
    return -200.0 * np.exp(-0.02 * np.sqrt(x1**2 + x2**2))


def bartels_conn(x: np.ndarray) -> np.ndarray:
    """F2 Bartels Conn (J&Y no. 9), eq. 3.2 as printed."""
    x1, x2 = _xy(x)
    return np.abs(x1**2 + x2**2 + x1 * x2) + np.abs(np.sin(x1)) + np.abs(np.cos(x2))


def beale(x: np.ndarray) -> np.ndarray:
    """F3 Beale (J&Y no. 10). Eq. 3.3 prints x2² in the last term; the standard form and the
    thesis's code use x1·x2³."""
    x1, x2 = _xy(x)
    return (
        (1.5 - x1 + x1 * x2) ** 2
        + (2.25 - x1 + x1 * x2**2) ** 2
        + (2.625 - x1 + x1 * x2**3) ** 2
    )


def bird(x: np.ndarray) -> np.ndarray:
    """F4 Bird (J&Y no. 11), eq. 3.4 as printed."""
    x1, x2 = _xy(x)
    return (
        np.sin(x1) * np.exp((1.0 - np.cos(x2)) ** 2)
        + np.cos(x2) * np.exp((1.0 - np.sin(x1)) ** 2)
        + (x1 - x2) ** 2
    )


def bohachevsky1(x: np.ndarray) -> np.ndarray:
    """F5 Bohachevsky 1 (J&Y no. 17), eq. 3.5 as printed."""
    x1, x2 = _xy(x)
    return x1**2 + 2 * x2**2 - 0.3 * np.cos(3 * PI * x1) - 0.4 * np.cos(4 * PI * x2) + 0.7


def bohachevsky3(x: np.ndarray) -> np.ndarray:
    """F6 Bohachevsky 3 (J&Y no. 19), eq. 3.6 as printed."""
    x1, x2 = _xy(x)
    return x1**2 + 2 * x2**2 - 0.3 * np.cos(3 * PI * x1 + 4 * PI * x2) + 0.3


def booth(x: np.ndarray) -> np.ndarray:
    """F7 Booth (J&Y no. 20), eq. 3.7 as printed."""
    x1, x2 = _xy(x)
    return (x1 + 2 * x2 - 7) ** 2 + (2 * x1 + x2 - 5) ** 2


def branin_rcos2(x: np.ndarray) -> np.ndarray:
    """F8 Branin RCOS 2 in the thesis's variant (its code, Addendum B). Eq. 3.8 prints
    ln(x1 + x2 + 1); the code and the thesis's f* use ln(x1² + x2² + 1) multiplied into the
    cosine term. (J&Y no. 23 / scipy add the logarithm instead, f* = 5.5589: not used here.)"""
    x1, x2 = _xy(x)
    a = x2 - 5.1 * x1**2 / (4 * PI**2) + 5 * x1 / PI - 6
    return a**2 + 10 * (1 - 1 / (8 * PI)) * np.cos(x1) * np.cos(x2) * np.log(
        x1**2 + x2**2 + 1
    ) + 10


def brent(x: np.ndarray) -> np.ndarray:
    """F9 Brent (J&Y no. 24), eq. 3.9 as printed; minimum on the domain corner (−10, −10)."""
    x1, x2 = _xy(x)
    return (x1 + 10) ** 2 + (x2 + 10) ** 2 + np.exp(-(x1**2) - x2**2)


def camel6(x: np.ndarray) -> np.ndarray:
    """F10 six-hump camel (J&Y no. 29), eq. 3.10 as printed."""
    x1, x2 = _xy(x)
    return (4 - 2.1 * x1**2 + x1**4 / 3) * x1**2 + x1 * x2 + (4 * x2**2 - 4) * x2**2


def camel3(x: np.ndarray) -> np.ndarray:
    """F11 three-hump camel (J&Y no. 28), eq. 3.11 as printed."""
    x1, x2 = _xy(x)
    return 2 * x1**2 - 1.05 * x1**4 + x1**6 / 6 + x1 * x2 + x2**2


def chichinadze(x: np.ndarray) -> np.ndarray:
    """F12 Chichinadze (J&Y no. 33). Eq. 3.12 drops the sine in 8·sin(5πx1/2); the thesis's
    code has it."""
    x1, x2 = _xy(x)
    return (
        x1**2
        - 12 * x1
        + 11
        + 10 * np.cos(PI * x1 / 2)
        + 8 * np.sin(5 * PI * x1 / 2)
        - 5.0**-0.5 * np.exp(-((x2 - 0.5) ** 2) / 2)
    )


def cube(x: np.ndarray) -> np.ndarray:
    """F13 Cube (J&Y no. 38 in the literature's 2-D form), eq. 3.13 as printed."""
    x1, x2 = _xy(x)
    return 100 * (x2 - x1**3) ** 2 + (1 - x1) ** 2


def deckkers_aarts(x: np.ndarray) -> np.ndarray:
    """F14 Deckkers-Aarts (J&Y no. 41), eq. 3.14 as printed."""
    x1, x2 = _xy(x)
    r2 = x1**2 + x2**2
    return 1e5 * x1**2 + x2**2 - r2**2 + 1e-5 * r2**4


def easom(x: np.ndarray) -> np.ndarray:
    """F15 Easom (J&Y no. 50), eq. 3.15 as printed."""
    x1, x2 = _xy(x)
    return -np.cos(x1) * np.cos(x2) * np.exp(-((x1 - PI) ** 2) - (x2 - PI) ** 2)


def freudenstein_roth(x: np.ndarray) -> np.ndarray:
    """F16 Freudenstein-Roth (J&Y no. 56). Eq. 3.16 prints −2 in the second inner term; the
    standard form has −14."""
    x1, x2 = _xy(x)
    return (x1 - 13 + ((5 - x2) * x2 - 2) * x2) ** 2 + (x1 - 29 + ((x2 + 1) * x2 - 14) * x2) ** 2


def haupt16(x: np.ndarray) -> np.ndarray:
    """F17, the thesis's variant of Haupt & Haupt's function 16 (eq. 3.17 and its code,
    leading minus on x1). As printed it reproduces the thesis's f* = −25.2305; the book's
    function differs (f* −23.806)."""
    x1, x2 = _xy(x)
    return -x1 * np.sin(np.sqrt(np.abs(x1 - (x2 + 9)))) - (x2 + 9) * np.sin(
        np.sqrt(np.abs(x2 + 0.5 * x1 + 9))
    )


def haupt7(x: np.ndarray) -> np.ndarray:
    """F18 Haupt & Haupt function 7, eq. 3.18 as printed."""
    x1, x2 = _xy(x)
    return x1 * np.sin(4 * x1) + 1.1 * x2 * np.sin(2 * x2)


def haupt15(x: np.ndarray) -> np.ndarray:
    """F19, the thesis's variant of Haupt & Haupt's function 15 (eq. 3.19 and its code)."""
    x1, x2 = _xy(x)
    return -np.exp(-0.2 * np.sqrt(x1**2 + x2**2) + 3 * (np.cos(2 * x1) + np.sin(2 * x2)))


def egg_crate(x: np.ndarray) -> np.ndarray:
    """F20 egg crate (J&Y no. 52), eq. 3.20 as printed."""
    x1, x2 = _xy(x)
    return x1**2 + x2**2 + 25 * (np.sin(x1) ** 2 + np.sin(x2) ** 2)


def goldstein_price(x: np.ndarray) -> np.ndarray:
    """F21 Goldstein-Price (J&Y no. 58). Eq. 3.21 prints −48x2 + 36x1x2 and the domain
    [−5, 5]; the standard form (and the thesis's code) has +48x2 − 36x1x2 on [−2, 2]."""
    x1, x2 = _xy(x)
    a = 1 + (x1 + x2 + 1) ** 2 * (19 - 14 * x1 + 3 * x1**2 - 14 * x2 + 6 * x1 * x2 + 3 * x2**2)
    b = 30 + (2 * x1 - 3 * x2) ** 2 * (
        18 - 32 * x1 + 12 * x1**2 + 48 * x2 - 36 * x1 * x2 + 27 * x2**2
    )
    return a * b


def rosenbrock_modified(x: np.ndarray) -> np.ndarray:
    """F22 modified Rosenbrock (J&Y no. 111), eq. 3.22 as printed. The true minimum is
    34.0402431, not the printed 34.0412."""
    x1, x2 = _xy(x)
    return (
        74
        + 100 * (x2 - x1**2) ** 2
        + (1 - x1) ** 2
        - 400 * np.exp(-((x1 + 1) ** 2 + (x2 + 1) ** 2) / 0.1)
    )


def rotated_ellipse(x: np.ndarray) -> np.ndarray:
    """F23 rotated ellipse (J&Y no. 106), eq. 3.23 as printed."""
    x1, x2 = _xy(x)
    return 7 * x1**2 - 6 * np.sqrt(3) * x1 * x2 + 13 * x2**2


def schaffer1(x: np.ndarray) -> np.ndarray:
    """F24 Schaffer 1 (J&Y no. 112), eq. 3.24 as printed."""
    x1, x2 = _xy(x)
    r2 = x1**2 + x2**2
    return 0.5 + (np.sin(r2) ** 2 - 0.5) / (1 + 0.001 * r2) ** 2


def testtube_holder(x: np.ndarray) -> np.ndarray:
    """F25 test-tube holder (J&Y no. 136, Mishra). Eq. 3.25 is garbled (no cos x2, no
    absolute values); the standard form has the thesis's minimum."""
    x1, x2 = _xy(x)
    return -4 * np.abs(np.sin(x1) * np.cos(x2) * np.exp(np.abs(np.cos((x1**2 + x2**2) / 200))))


def pen_holder(x: np.ndarray) -> np.ndarray:
    """F26 pen holder (J&Y no. 86, Mishra). Eq. 3.26 is garbled; the standard form has the
    thesis's minimum."""
    x1, x2 = _xy(x)
    g = np.abs(np.cos(x1) * np.cos(x2) * np.exp(np.abs(1 - np.sqrt(x1**2 + x2**2) / PI)))
    with np.errstate(divide="ignore"):
        return -np.exp(-1.0 / g)


def trefethen(x: np.ndarray) -> np.ndarray:
    """F27 Trefethen (J&Y no. 134), eq. 3.27 as printed. Its true minimum is −3.3068686;
    the printed −3.388 is wrong."""
    x1, x2 = _xy(x)
    return (
        np.exp(np.sin(50 * x1))
        + np.sin(60 * np.exp(x2))
        + np.sin(70 * np.sin(x1))
        + np.sin(np.sin(80 * x2))
        - np.sin(10 * (x1 + x2))
        + 0.25 * (x1**2 + x2**2)
    )


def adjiman(x: np.ndarray) -> np.ndarray:
    """F28 Adjiman (J&Y no. 5), eq. 3.28 as printed; minimum on the boundary x1 = 2."""
    x1, x2 = _xy(x)
    return np.cos(x1) * np.sin(x2) - x1 / (x2**2 + 1)


def cross_in_tray(x: np.ndarray) -> np.ndarray:
    """F29 cross-in-tray (J&Y no. 39). Eq. 3.29 misplaces the absolute value and π."""
    x1, x2 = _xy(x)
    e = np.exp(np.abs(100 - np.sqrt(x1**2 + x2**2) / PI))
    return -1e-4 * (np.abs(np.sin(x1) * np.sin(x2) * e) + 1) ** 0.1


def damavandi(x: np.ndarray) -> np.ndarray:
    """F30 Damavandi (J&Y no. 40), eq. 3.30 as printed. The ratio is 0/0 on x1 = 2 or
    x2 = 2; ``numpy.sinc`` evaluates its limit (sinc(t) = sin(πt)/(πt), sinc(0) = 1)."""
    x1, x2 = _xy(x)
    ratio = np.abs(np.sinc(x1 - 2) * np.sinc(x2 - 2))
    return (1 - ratio**5) * (2 + (x1 - 7) ** 2 + 2 * (x2 - 7) ** 2)


@dataclass(frozen=True)
class BenchFunction:
    """One benchmark function with its domain and known optimum.

    ``func`` maps ``(n, 2)`` to ``(n,)``; ``lower``/``upper`` are ``(2,)``; ``x_opt`` is
    ``(k, 2)`` (every known global minimiser); ``thesis_hyb`` is the thesis's Table 4.2 HYB
    mean (20 runs).
    """

    key: str
    name: str
    func: Callable[[np.ndarray], np.ndarray]
    lower: tuple[float, float]
    upper: tuple[float, float]
    f_opt: float
    x_opt: tuple[tuple[float, float], ...]
    thesis_hyb: float
    thesis_f_opt: float
    notes: str = field(default="")

    def __call__(self, x: np.ndarray) -> np.ndarray:
        return self.func(x)

    @property
    def tolerance(self) -> float:
        """Success tolerance on |f − f*|: 1e-4·max(1, |f*|)."""
        return 1e-4 * max(1.0, abs(self.f_opt))

    def problem(self) -> Problem:
        """This function as a :class:`~msl_agents.optim.problem.Problem` (minimisation)."""
        return Problem(
            objective=self.func,
            lower=np.asarray(self.lower, dtype=float),
            upper=np.asarray(self.upper, dtype=float),
            name=f"{self.key} {self.name}",
            f_opt=self.f_opt,
        )


def _sym(a: float, b: float) -> tuple[tuple[float, float], ...]:
    return ((a, b), (-a, b), (a, -b), (-a, -b))


_TAB: list[tuple] = [
    # key, name, func, lower, upper, f*, minimisers, thesis HYB mean, thesis f(X*)
    ("F1", "Ackley 2", ackley2, -32, 32, -200.0, ((0.0, 0.0),), -199.99985, -200),
    ("F2", "Bartels Conn", bartels_conn, -500, 500, 1.0, ((0.0, 0.0),), 1.0000125, 1),
    ("F3", "Beale", beale, -4.5, 4.5, 0.0, ((3.0, 0.5),), 0.00000445, 0),
    ("F4", "Bird", bird, -2 * PI, 2 * PI, -106.76453674926468,
     ((4.701043134492903, 3.152938523720099), (-1.582142172055011, -3.130246799635430)),
     -106.7638, -106.765),
    ("F5", "Bohachevsky 1", bohachevsky1, -100, 100, 0.0, ((0.0, 0.0),), 1e-10, 0),
    ("F6", "Bohachevsky 3", bohachevsky3, -100, 100, 0.0, ((0.0, 0.0),), 3.7165e-06, 0),
    ("F7", "Booth", booth, -10, 10, 0.0, ((1.0, 3.0),), 1.9705e-06, 0),
    ("F8", "Branin RCOS 2", branin_rcos2, -5, 15, -39.1956539,
     ((-3.172104142157323, 12.585674796360566),), -39.189025, -39.1956),
    ("F9", "Brent", brent, -10, 10, 0.0, ((-10.0, -10.0),), 0.0, 0),
    ("F10", "Six-hump camel", camel6, -5, 5, -1.0316284534898774,
     ((0.08984201368301331, -0.7126564032704135), (-0.08984201368301331, 0.7126564032704135)),
     -1.03163, -1.03163),
    ("F11", "Three-hump camel", camel3, -5, 5, 0.0, ((0.0, 0.0),), 5.02e-08, 0),
    ("F12", "Chichinadze", chichinadze, -30, 30, -42.944387,
     ((6.189866586965680, 0.5),), -42.9444, -42.9444),
    ("F13", "Cube", cube, -10, 10, 0.0, ((1.0, 1.0),), 2.7823e-05, 0),
    ("F14", "Deckkers-Aarts", deckkers_aarts, -20, 20, -24776.518342,
     ((0.0, 14.945112135180366), (0.0, -14.945112135180366)), -24776.5, -24776.5),
    ("F15", "Easom", easom, -100, 100, -1.0, ((PI, PI),), -1.0, -1),
    ("F16", "Freudenstein-Roth", freudenstein_roth, -10, 10, 0.0, ((5.0, 4.0),),
     0.0002405, 0),
    ("F17", "Haupt 16 (thesis)", haupt16, -20, 20, -25.230532,
     ((-17.00697890838986, 2.073023508110078),), -25.2305, -25.2305),
    ("F18", "Haupt 7", haupt7, 0, 10, -18.554721,
     ((9.03899160108076, 8.668188960279334),), -18.5547, -18.5547),
    ("F19", "Haupt 15 (thesis)", haupt15, -5, 5, -345.359944,
     ((0.0, 0.7687284081973158),), -345.35985, -345.36),
    ("F20", "Egg crate", egg_crate, -5, 5, 0.0, ((0.0, 0.0),), 3.208e-07, 0),
    ("F21", "Goldstein-Price", goldstein_price, -2, 2, 3.0, ((0.0, -1.0),), 3.0000135, 3),
    ("F22", "Rosenbrock modified", rosenbrock_modified, -2, 2, 34.0402431,
     ((-0.9095537369111448, -0.950571713271869),), 34.086535, 34.0412),
    ("F23", "Rotated ellipse", rotated_ellipse, -500, 500, 0.0, ((0.0, 0.0),),
     3.8552e-05, 0),
    ("F24", "Schaffer 1", schaffer1, -100, 100, 0.0, ((0.0, 0.0),), 0.0, 0),
    ("F25", "Test-tube holder", testtube_holder, -10, 10, -10.872300,
     ((1.570602609106754, 0.0), (-1.570602609106754, 0.0)), -10.8723, -10.8723),
    ("F26", "Pen holder", pen_holder, -11, 11, -0.9635348,
     _sym(9.646167677989528, 9.646167628537379), -0.963535, -0.963535),
    ("F27", "Trefethen", trefethen, -10, 10, -3.3068686,
     ((-0.024403079402574, 0.210612427486795),), -3.381076, -3.38814),
    ("F28", "Adjiman", adjiman, (-1, -1), (2, 1), -2.0218068,
     ((2.0, 0.10578345954215529),), -2.02181, -2.02181),
    ("F29", "Cross-in-tray", cross_in_tray, -10, 10, -2.0626119,
     _sym(1.3494065945404468, 1.3494066111470135), -2.06261, -2.06261),
    ("F30", "Damavandi", damavandi, 0, 14, 0.0, ((2.0, 2.0),), 0.21866506, 0),
]


def _build() -> tuple[BenchFunction, ...]:
    out = []
    for key, name, func, lo, hi, fopt, xopt, hyb, tf in _TAB:
        lo2 = tuple(float(v) for v in lo) if isinstance(lo, tuple) else (float(lo),) * 2
        hi2 = tuple(float(v) for v in hi) if isinstance(hi, tuple) else (float(hi),) * 2
        out.append(
            BenchFunction(
                key=key, name=name, func=func, lower=lo2, upper=hi2, f_opt=float(fopt),
                x_opt=tuple(tuple(float(v) for v in p) for p in xopt),
                thesis_hyb=float(hyb), thesis_f_opt=float(tf),
                notes=(func.__doc__ or "").split("\n")[0],
            )
        )
    return tuple(out)


#: The 30 functions in Table 4.2 order (F1..F30).
FUNCTIONS: tuple[BenchFunction, ...] = _build()
_BY_KEY = {f.key: f for f in FUNCTIONS}


def get_function(key: str) -> BenchFunction:
    """The benchmark function labelled ``key`` ("F1".."F30", case-insensitive)."""
    try:
        return _BY_KEY[key.upper()]
    except KeyError:
        raise KeyError(f"unknown benchmark function {key!r}; expected F1..F30") from None


# ---------------------------------------------------------------- multi-objective: ZDT1-3
# Zitzler, Deb & Thiele 2000, "Comparison of multiobjective evolutionary algorithms:
# empirical results". x in [0, 1]^d (d = 30 in the paper), two objectives, minimised.


def _zdt_g(x: np.ndarray) -> np.ndarray:
    d = x.shape[1]
    return 1 + 9 * x[:, 1:].sum(axis=1) / (d - 1)


def zdt1(x: np.ndarray) -> np.ndarray:
    """ZDT1: convex front f2 = 1 − √f1. ``x`` (n, d) in [0, 1] -> (n, 2)."""
    x = np.asarray(x, dtype=float)
    f1 = x[:, 0]
    g = _zdt_g(x)
    return np.column_stack([f1, g * (1 - np.sqrt(f1 / g))])


def zdt2(x: np.ndarray) -> np.ndarray:
    """ZDT2: concave front f2 = 1 − f1². ``x`` (n, d) in [0, 1] -> (n, 2)."""
    x = np.asarray(x, dtype=float)
    f1 = x[:, 0]
    g = _zdt_g(x)
    return np.column_stack([f1, g * (1 - (f1 / g) ** 2)])


def zdt3(x: np.ndarray) -> np.ndarray:
    """ZDT3: disconnected front. ``x`` (n, d) in [0, 1] -> (n, 2)."""
    x = np.asarray(x, dtype=float)
    f1 = x[:, 0]
    g = _zdt_g(x)
    h = 1 - np.sqrt(f1 / g) - (f1 / g) * np.sin(10 * PI * f1)
    return np.column_stack([f1, g * h])


def zdt_problem(which: int, n_var: int = 30) -> Problem:
    """ZDT1, ZDT2 or ZDT3 (``which`` in 1..3) with ``n_var`` variables as a 2-objective
    :class:`~msl_agents.optim.problem.Problem`."""
    funcs = {1: zdt1, 2: zdt2, 3: zdt3}
    if which not in funcs:
        raise KeyError(f"ZDT{which} is not provided (1, 2 or 3)")
    return Problem(
        objective=funcs[which],
        lower=np.zeros(n_var),
        upper=np.ones(n_var),
        n_obj=2,
        name=f"ZDT{which}",
    )
