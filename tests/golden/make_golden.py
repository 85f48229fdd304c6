#!/usr/bin/env python3
"""Golden values for fertibond's fit engine, computed once by statsmodels.

Run from this directory:  python3 make_golden.py
(needs numpy, pandas, scipy, statsmodels; made with numpy 2.4.6, pandas 3.1.2,
scipy 1.17.1, statsmodels 0.15.0).

Writes two synthetic run tables (not the paper's data) and fit_golden.json:

- three_factor.csv: a 3-factor Box-Behnken design (12 edge runs, 3 centre
  runs) plus 2 off-grid runs that break its orthogonality; full quadratic.
- five_factor.csv: a 5-factor face-centred central-composite design with 7
  runs removed and 2 replicated axial runs; two-factor-interaction model.

Responses are a known polynomial plus seeded Gaussian noise. Factors are
coded from each column's min and max (coded = (x - mid) / half range), as
fertibond's automatic coding does. Per-term sums of squares are Type III:
the rise in the residual sum of squares when the term alone is dropped,
each reduced model refitted by statsmodels OLS.
"""
import itertools
import json

import numpy as np
import pandas as pd
import statsmodels.api as sm
from scipy import stats
from statsmodels.stats.outliers_influence import OLSInfluence

RNG = np.random.default_rng(20261213)


def bbd3():
    pts = []
    for i, j in itertools.combinations(range(3), 2):
        for a, b in itertools.product([-1, 1], repeat=2):
            p = [0.0, 0.0, 0.0]
            p[i], p[j] = a, b
            pts.append(p)
    pts += [[0.0, 0.0, 0.0]] * 3
    pts += [[0.5, -0.3, 0.8], [-0.7, 0.6, -0.2]]
    return np.array(pts, float)


def ccd5():
    pts = [list(p) for p in itertools.product([-1.0, 1.0], repeat=5)]
    for i in range(5):
        for s in (-1.0, 1.0):
            p = [0.0] * 5
            p[i] = s
            pts.append(p)
    pts += [[0.0] * 5] * 4
    drop = {3, 9, 14, 20, 27, 30, 31}
    pts = [p for k, p in enumerate(pts) if k not in drop]
    pts.append([1.0, 0, 0, 0, 0])
    pts.append([0, 0, -1.0, 0, 0])
    return np.array(pts, float)


def terms_for(k, model):
    t = [()] + [(i,) for i in range(k)]
    if model in ("interactions", "quadratic"):
        t += list(itertools.combinations(range(k), 2))
    if model == "quadratic":
        t += [(i, i) for i in range(k)]
    return t


def name(t, names):
    if t == ():
        return "intercept"
    if len(t) == 1:
        return names[t[0]]
    if t[0] == t[1]:
        return names[t[0]] + "^2"
    return names[t[0]] + "*" + names[t[1]]


def column(t, x):
    c = np.ones(len(x))
    for i in t:
        c = c * x[:, i]
    return c


def case(label, coded, names, columns, lows, highs, model, truth, noise):
    k = len(names)
    actual = np.array([lows[i] + (coded[:, i] + 1) / 2 * (highs[i] - lows[i]) for i in range(k)]).T
    terms = terms_for(k, model)
    y = sum(truth.get(name(t, names), 0.0) * column(t, coded) for t in terms)
    y = y + RNG.normal(0, noise, len(coded))
    y = np.round(y, 6)
    df = pd.DataFrame(actual, columns=columns)
    df.insert(0, "run", range(1, len(df) + 1))
    df["Y_response_N"] = y
    df.to_csv(f"{label}.csv", index=False, float_format="%.10g")
    # Code from the data, exactly as written to the CSV.
    back = pd.read_csv(f"{label}.csv")
    a = back[columns].to_numpy()
    lo, hi = a.min(0), a.max(0)
    x = (a - (lo + hi) / 2) / ((hi - lo) / 2)
    yv = back["Y_response_N"].to_numpy()
    X = np.column_stack([column(t, x) for t in terms])
    tn = [name(t, names) for t in terms]
    fit = sm.OLS(yv, X).fit()
    n, p = X.shape
    sse = float(fit.ssr)
    mse = sse / (n - p)
    sst = float(((yv - yv.mean()) ** 2).sum())
    rows = []
    for j in range(1, p):
        red = sm.OLS(yv, np.delete(X, j, axis=1)).fit()
        ss = float(red.ssr - sse)
        f = ss / mse
        rows.append({"term": tn[j], "ss": ss, "df": 1, "f": f, "p": float(stats.f.sf(f, 1, n - p))})
    # Pure error from identical coded settings.
    keys = [tuple(np.round(r, 9)) for r in x]
    groups = pd.Series(yv).groupby(pd.Series([str(k) for k in keys]))
    sspe = float(sum(((g - g.mean()) ** 2).sum() for _, g in groups))
    dfpe = int(sum(len(g) - 1 for _, g in groups))
    df_lof = n - p - dfpe
    f_lof = ((sse - sspe) / df_lof) / (sspe / dfpe)
    h = OLSInfluence(fit).hat_matrix_diag
    press = float(((fit.resid / (1 - h)) ** 2).sum())
    yhat = fit.fittedvalues
    out = {
        "name": label,
        "data": f"{label}.csv",
        "response": "Y",
        "factors": names,
        "model": model,
        "runs": n,
        "coefficients_coded": dict(zip(tn, map(float, fit.params))),
        "std_errors": dict(zip(tn, map(float, fit.bse))),
        "t": dict(zip(tn, map(float, fit.tvalues))),
        "p": dict(zip(tn, map(float, fit.pvalues))),
        "anova": rows,
        "model_ss": sst - sse,
        "model_df": p - 1,
        "model_f": float(fit.fvalue),
        "model_p": float(fit.f_pvalue),
        "residual_ss": sse,
        "residual_df": n - p,
        "pure_error_ss": sspe,
        "pure_error_df": dfpe,
        "lack_of_fit_ss": sse - sspe,
        "lack_of_fit_df": df_lof,
        "lack_of_fit_f": f_lof,
        "lack_of_fit_p": float(stats.f.sf(f_lof, df_lof, dfpe)),
        "total_ss": sst,
        "r2": float(fit.rsquared),
        "adj_r2": float(fit.rsquared_adj),
        "press": press,
        "pred_r2": 1 - press / sst,
        "adeq_precision": float((yhat.max() - yhat.min()) / np.sqrt(p * mse / n)),
        "cv_percent": float(100 * np.sqrt(mse) / yv.mean()),
    }
    return out


def main():
    cases = [
        case(
            "three_factor", bbd3(), ["P", "Q", "R"],
            ["P_mm", "Q_kPa", "R_N_per_m3"], [0.2, 150.0, 1.5e10], [0.4, 450.0, 4.5e10],
            "quadratic",
            {"intercept": 50.0, "P": 4.0, "Q": -2.5, "R": 1.2, "P*Q": 0.8, "P*R": -0.4,
             "Q*R": 0.1, "P^2": -1.5, "Q^2": 0.6, "R^2": 0.3},
            0.35,
        ),
        case(
            "five_factor", ccd5(), ["A", "B", "C", "D", "E"],
            ["A_N_per_m3", "B_N_per_m3", "C_Pa", "D_Pa", "E_mm"],
            [2.8e10, 1.76e10, 1.6e7, 3.0e6, 0.27], [3.92e10, 2.72e10, 2.4e7, 4.2e6, 0.33],
            "interactions",
            {"intercept": 78.0, "A": 2.1, "B": -2.8, "C": 0.3, "D": 6.6, "E": 7.2,
             "A*B": 0.3, "B*D": -0.7, "D*E": 0.9, "C*E": -0.2},
            1.1,
        ),
    ]
    with open("fit_golden.json", "w") as f:
        json.dump({"generator": "tests/golden/make_golden.py (statsmodels OLS)", "cases": cases}, f, indent=1)


if __name__ == "__main__":
    main()
