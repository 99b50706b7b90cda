"""Statistics of msl-optbench: one-way ANOVA, Scheffé and Tukey HSD post-hoc tests, HYB vs DE."""

from __future__ import annotations

import functools
import warnings
from typing import Any

import numpy as np


# ======================================================================= statistics
def anova_posthoc(groups: dict[str, np.ndarray], alpha: float = 0.05) -> dict[str, Any]:
    """One-way ANOVA of ``groups`` (name -> samples) with Scheffé and Tukey HSD post-hoc.

    Returns ``{"p": ANOVA p-value (nan when undefined), "scheffe": {a: [b, ...]},
    "tukey": {a: [b, ...]}}`` where ``a: [b, ...]`` lists the groups whose mean is
    significantly *larger* than a's (a is significantly better, minimisation).

    Scheffé (Scheffé 1953): pair (i, j) differs when
    ``(m_i − m_j)² / (MS_within·(1/n_i + 1/n_j)) > (k − 1)·F_{α; k−1, N−k}``. The thesis's
    eq. 4.1 multiplies in α and n as well, which is a typo. Tukey HSD (Tukey–Kramer for
    unequal n) uses ``scipy.stats.studentized_range`` and decides as
    ``scipy.stats.tukey_hsd`` does. When every group has zero variance the ANOVA is undefined
    (the thesis prints "-----"); then any two different means count as different.
    """
    from scipy import stats

    names = list(groups)
    data = [np.asarray(groups[n], dtype=float) for n in names]
    k = len(data)
    ns = np.array([d.size for d in data], dtype=float)
    means = np.array([d.mean() for d in data])
    total_n = ns.sum()
    ssw = sum(float(((d - d.mean()) ** 2).sum()) for d in data)
    dfw = total_n - k
    msw = ssw / dfw if dfw > 0 else 0.0
    scheffe: dict[str, list[str]] = {n: [] for n in names}
    tukey: dict[str, list[str]] = {n: [] for n in names}
    finite = np.all([np.all(np.isfinite(d)) for d in data])
    if not finite or k < 2:
        return {"p": float("nan"), "scheffe": scheffe, "tukey": tukey}
    scale = max(1.0, float(np.max(np.abs(means))))
    degenerate = msw <= (1e-300 + 1e-24 * scale**2)
    if degenerate:
        p = float("nan")
        for i in range(k):
            for j in range(k):
                if means[j] - means[i] > 1e-12 * scale:
                    scheffe[names[i]].append(names[j])
                    tukey[names[i]].append(names[j])
        return {"p": p, "scheffe": scheffe, "tukey": tukey}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        p = float(stats.f_oneway(*data).pvalue)
    fcrit = _f_crit(alpha, k - 1, dfw)
    qcrit = _q_crit(alpha, k, dfw)
    for i in range(k):
        for j in range(k):
            if i == j or not means[j] > means[i]:
                continue
            diff = means[j] - means[i]
            stat = diff**2 / (msw * (1 / ns[i] + 1 / ns[j]))
            if stat > (k - 1) * fcrit:
                scheffe[names[i]].append(names[j])
            # Tukey-Kramer: q = diff / sqrt(MS_within/2·(1/n_i + 1/n_j)) against the
            # studentized range, the decision scipy.stats.tukey_hsd makes (p < α <=> q > q_α)
            q = diff / np.sqrt(msw / 2 * (1 / ns[i] + 1 / ns[j]))
            if q > qcrit:
                tukey[names[i]].append(names[j])
    return {"p": p, "scheffe": scheffe, "tukey": tukey}


@functools.lru_cache(maxsize=64)
def _f_crit(alpha: float, dfn: float, dfd: float) -> float:
    from scipy import stats

    return float(stats.f.ppf(1 - alpha, dfn, dfd))


@functools.lru_cache(maxsize=64)
def _q_crit(alpha: float, k: int, df: float) -> float:
    """Upper α point of the studentized range for k groups and df degrees of freedom
    (cached: the root finding in ``scipy.stats.studentized_range.ppf`` takes seconds)."""
    from scipy import stats

    return float(stats.studentized_range.ppf(1 - alpha, k, df))


def compare_hyb_de(
    err_h: np.ndarray, err_d: np.ndarray, best_h: np.ndarray, best_d: np.ndarray, tol: float
) -> str:
    """"win", "tie" or "loss" of HYB against DE on one function.

    Both medians reach f* (|f − f*| <= tol): tie; exactly one: that one wins; neither: the
    lower median best value wins, within ``tol`` a tie."""
    ok_h = float(np.median(np.abs(err_h))) <= tol
    ok_d = float(np.median(np.abs(err_d))) <= tol
    if ok_h and ok_d:
        return "tie"
    if ok_h != ok_d:
        return "win" if ok_h else "loss"
    mh, md = float(np.median(best_h)), float(np.median(best_d))
    if abs(mh - md) <= tol:
        return "tie"
    return "win" if mh < md else "loss"
