"""Time SymPy's unsimplified feedback-linearization derivation of the n-state benchmark families.

Usage:
  python sympy_scaling.py --dir DIR [--family F[,F...]] [--min-n N] [--max-n N] [--cap SECONDS]
  python sympy_scaling.py [--cap SECONDS] FILE.toml ...

Reads the system files that the Rust generator (`brunovsky_plants::families::system_text`) wrote
-- `{family}_n{n}.toml` in DIR, written by `bench_scaling --write-systems DIR` -- so both sides
derive the same system from the same text. For each file it derives, with SymPy and no
simplification (no `simplify`, no `expand`: SymPy's automatic evaluation only), the quantities
`brunovsky analyze` computes:

- ad_f^k g for k = 0..n-1 (`[f, g] = (dg/dx) f - (df/dx) g`), each Jacobian computed once (and
  only those the chain and the brackets use: df/dx and d(ad_f^k g)/dx for k <= n-2);
- det M, M = [g, ad_f g, ..., ad_f^(n-1) g], by `Matrix.det(method="berkowitz")`, and its zero test;
- the rank of Delta = [g, ..., ad_f^(n-2) g]: the first maximal minor (delete row 1, then row 2,
  ...) that is not zero (Berkowitz determinants);
- involutivity: every bracket [ad^i g, ad^j g], 0 <= i < j <= n-2, and the rank test of the
  augmented n x n matrix [Delta | bracket]. Choice: a generic symbolic determinant. Delta has
  generic rank n-1 (the minor above), so the bracket lies in Delta iff det [Delta | bracket] is
  identically zero; that determinant (Berkowitz, unsimplified) is zero-tested;
- L_f^k h for k = 0..n and L_g L_f^k h for k = 0..n-1 (the relative degree: the first k whose
  L_g L_f^k h is not zero);
- T = (h, L_f h, ..., L_f^(n-1) h), alpha = -L_f^n h / (L_g L_f^(n-1) h), beta = 1/(L_g L_f^(n-1) h).

Zero tests (det M, the minors, the augmented determinants, L_g L_f^k h): structural first (the
expression is SymPy's 0 after automatic evaluation); otherwise the expression is evaluated at 3
seeded random points of the box [-2, 2]^n (the CLI's default region), substituted as 30-digit
Floats, and called zero when every |value| < 1e-20 (the counts of each kind are reported; see
`ZeroTest`). `Matrix.rank()` is not used:
it simplifies entries (slow) and can still miss an unsimplified zero.

Each sample runs in a forked child (SymPy's cache cleared first), killed after --cap seconds
(default 60) of wall time; after the first n of a family that times out, the larger n of that
family are not run. Fast cases are repeated (up to 5 samples while the samples sum to less than
3 s). The timed part is reading and parsing the file plus the derivation. Node counts (distinct
subexpressions, as `Expr::node_count` on the Rust side: ad_f^(n-1) g summed over its entries,
L_f^n h, T summed, alpha) are computed after the timing, from the last sample.

Prints one JSON object per line (JSON Lines), one per (family, n):
  {"task": "sympy_scaling_trig_chain_n5", "family": ..., "n": ..., "status": "ok" | "timeout" | "error",
   "seconds": <median or null>, "repeats": R, "samples": [...], "cap_seconds": ..., "seconds_load": ...,
   "relative_degree": ..., "det_M_zero": ..., "involutive": ..., "zero_tests": {...},
   "ad_nodes": ..., "lf_n_nodes": ..., "t_nodes": ..., "alpha_nodes": ..., "sympy": "<version>"}
"""

import argparse
import json
import math
import multiprocessing as mp
import os
import platform
import random
import re
import resource
import statistics
import sys
import time
import tomllib

import sympy as sp
from sympy.core.cache import clear_cache
from sympy.parsing.sympy_parser import convert_xor, parse_expr, rationalize, standard_transformations

MAX_SAMPLES = 5
SAMPLE_BUDGET = 3.0
ZERO_POINTS = 3
ZERO_DIGITS = 30
ZERO_TOL = 1e-20
BOX = (-2, 2)
FILE_RE = re.compile(r"^(?P<family>[a-z_]+)_n(?P<n>\d+)\.toml$")

TRANSFORMS = standard_transformations + (convert_xor, rationalize)
FUNCTIONS = {
    "sin": sp.sin,
    "cos": sp.cos,
    "tan": sp.tan,
    "exp": sp.exp,
    "ln": sp.log,
    "sqrt": sp.sqrt,
    "abs": sp.Abs,
    "pi": sp.pi,
}


def load(path):
    """The system file at `path` (format: systems/README.md) as (x, f, g, h); single input only."""
    with open(path, "rb") as fh:
        doc = tomllib.load(fh)
    x = [sp.Symbol(s) for s in doc["states"]]
    local = dict(FUNCTIONS)
    local.update({s.name: s for s in x})
    for name, value in doc.get("params", {}).items():
        if value == "symbolic":
            local[name] = sp.Symbol(name)
        else:
            # bound parameters are substituted as exact numbers (decimals as rationals)
            local[name] = sp.Rational(str(value))

    def parse(text):
        return parse_expr(text, local_dict=local, transformations=TRANSFORMS)

    dyn = doc["dynamics"]
    f = sp.Matrix([parse(e) for e in dyn["f"]])
    g = dyn.get("g", [])
    if g and isinstance(g[0], list):
        if len(g) != 1:
            raise ValueError(f"{path}: {len(g)} inputs; this script handles single-input systems")
        g = g[0]
    g = sp.Matrix([parse(e) for e in g])
    out = doc.get("output")
    if isinstance(out, list):
        out = out[0]
    h = parse(out) if out is not None else x[0]
    return x, f, g, h


class ZeroTest:
    """Structural zero test, then sampled evaluation at seeded random points (counted).

    The sample points are 30-digit Floats substituted with `xreplace`: SymPy's automatic evaluation
    then computes the value in one bottom-up pass at 30 digits. (`N(e, 30, subs=...)` gives the same
    decisions but re-evaluates with rising precision when terms cancel, as in det M = 1: 4 s instead
    of 0.13 s for trig_chain n = 5.) A value that is not a finite number (a pole at the point) leaves
    the point undecided; an expression no point decides counts as non-zero.
    """

    def __init__(self, x, seed=1):
        rng = random.Random(seed)
        lo, hi = BOX
        self.points = [
            {xi: sp.Float(sp.Rational(rng.randint(lo * 1000, hi * 1000), 1000), ZERO_DIGITS) for xi in x}
            for _ in range(ZERO_POINTS)
        ]
        self.structural = 0
        self.sampled = 0
        self.undecided = 0

    def __call__(self, e):
        if e == 0:
            self.structural += 1
            return True
        self.sampled += 1
        decided = False
        for pt in self.points:
            v = e.xreplace(pt)
            if not v.is_Number:
                v = sp.N(v, ZERO_DIGITS)
            try:
                a = abs(complex(v))
            except (TypeError, ValueError):
                continue
            if not math.isfinite(a):
                continue
            decided = True
            if a >= ZERO_TOL:
                return False
        if not decided:
            self.undecided += 1
            return False
        return True


def derive(x, f, g, h):
    """The unsimplified derivation described in the module docstring."""
    n = len(x)
    is_zero = ZeroTest(x)
    jf = f.jacobian(x)
    ad = [g]
    jac = [g.jacobian(x)]
    for k in range(1, n):
        v = jac[-1] * f - jf * ad[-1]
        ad.append(v)
        if k < n - 1:  # ad_f^(n-1) g's Jacobian is needed neither by the chain nor by a bracket
            jac.append(v.jacobian(x))
    m = sp.Matrix.hstack(*ad)
    det_m = m.det(method="berkowitz")
    det_zero = is_zero(det_m)

    delta = sp.Matrix.hstack(*ad[: n - 1])
    delta_rank = None
    for i in range(n):
        minor = delta.copy()
        minor.row_del(i)
        if not is_zero(minor.det(method="berkowitz")):
            delta_rank = n - 1
            break
    involutive = True
    brackets = 0
    for i in range(n - 1):
        for j in range(i + 1, n - 1):
            b = jac[j] * ad[i] - jac[i] * ad[j]
            brackets += 1
            aug = delta.row_join(b)
            if not is_zero(aug.det(method="berkowitz")):
                involutive = False

    lf = [h]
    for _ in range(n):
        lf.append(sum((sp.diff(lf[-1], xi) * fi for xi, fi in zip(x, f)), sp.Integer(0)))
    lg = [sum((sp.diff(lf[k], xi) * gi for xi, gi in zip(x, g)), sp.Integer(0)) for k in range(n)]
    r = None
    for k in range(n):
        if not is_zero(lg[k]):
            r = k + 1
            break
    t = lf[:n]
    alpha = -lf[n] / lg[n - 1]
    beta = 1 / lg[n - 1]
    return {
        "ad": ad,
        "det_M": det_m,
        "det_M_zero": det_zero,
        "delta_rank": delta_rank,
        "involutive": involutive,
        "brackets": brackets,
        "lf": lf,
        "relative_degree": r,
        "T": t,
        "alpha": alpha,
        "beta": beta,
        "zero_tests": {
            "structural": is_zero.structural,
            "sampled": is_zero.sampled,
            "undecided": is_zero.undecided,
        },
    }


def nodes(e):
    """Distinct subexpressions of `e` (a DAG count, like `Expr::node_count`)."""
    seen = set()
    stack = [e]
    while stack:
        a = stack.pop()
        if a in seen:
            continue
        seen.add(a)
        stack.extend(a.args)
    return len(seen)


def child(conn, path):
    clear_cache()
    t0 = time.perf_counter()
    x, f, g, h = load(path)
    t1 = time.perf_counter()
    out = derive(x, f, g, h)
    t2 = time.perf_counter()
    conn.send(
        {
            "seconds": t2 - t0,
            "seconds_load": t1 - t0,
            "relative_degree": out["relative_degree"],
            "det_M_zero": out["det_M_zero"],
            "delta_rank": out["delta_rank"],
            "involutive": out["involutive"],
            "brackets": out["brackets"],
            "zero_tests": out["zero_tests"],
            "peak_rss_mib": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0,
        }
    )
    n = len(x)
    conn.send(
        {
            "ad_nodes": sum(nodes(e) for e in out["ad"][n - 1]),
            "lf_n_nodes": nodes(out["lf"][n]),
            "t_nodes": sum(nodes(e) for e in out["T"]),
            "alpha_nodes": nodes(out["alpha"]),
        }
    )
    conn.close()


def sample(path, cap):
    """One forked sample: ("ok", result, sizes) | ("timeout", None, None) | ("error", message, None)."""
    ctx = mp.get_context("fork")
    recv, send = ctx.Pipe(duplex=False)
    p = ctx.Process(target=child, args=(send, path))
    p.start()
    send.close()
    try:
        if not recv.poll(cap):
            p.kill()
            p.join()
            return "timeout", None, None
        result = recv.recv()
        sizes = None
        # the sizes are not timed; give them as long again as the sample, at most the cap
        if recv.poll(min(cap, max(5.0, 2 * result["seconds"]))):
            sizes = recv.recv()
    except EOFError:
        p.join()
        return "error", f"child exited with code {p.exitcode}", None
    finally:
        if p.is_alive():
            p.kill()
        p.join()
    return "ok", result, sizes


def warm_up():
    """Parse and derive a 2-state system once in this process before any sample is forked, so that
    SymPy's one-time lazy imports and parser set-up (about 0.25 s) are not charged to the first
    sample of every child. Each child still starts with SymPy's cache cleared."""
    x = [sp.Symbol("x1"), sp.Symbol("x2")]
    local = dict(FUNCTIONS, x1=x[0], x2=x[1])
    f = sp.Matrix([parse_expr(t, local_dict=local, transformations=TRANSFORMS) for t in ["x2 + sin(x1)/10", "x1^2"]])
    g = sp.Matrix([0, parse_expr("2 + cos(x1)", local_dict=local, transformations=TRANSFORMS)])
    derive(x, f, g, x[0])
    clear_cache()


def measure(family, n, path, cap):
    samples, last, sizes, status, message = [], None, None, "ok", None
    while len(samples) < MAX_SAMPLES and sum(samples) < SAMPLE_BUDGET:
        st, res, sz = sample(path, cap)
        if st != "ok":
            status, message = st, res
            break
        samples.append(res["seconds"])
        last, sizes = res, sz or sizes
        if sum(samples) > cap / 4:
            break
    if status == "timeout" and samples:
        status = "ok"
    rec = {
        "task": f"sympy_scaling_{family}_n{n}",
        "family": family,
        "n": n,
        "status": status,
        "seconds": statistics.median(samples) if status == "ok" else None,
        "repeats": len(samples),
        "samples": samples,
        "cap_seconds": cap,
    }
    if message:
        rec["message"] = message
    if status == "ok":
        rec.update({k: v for k, v in last.items() if k != "seconds"})
        rec.update(sizes or {})
    rec["file"] = str(path)
    rec["sympy"] = sp.__version__
    rec["python"] = platform.python_version()
    return rec


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("files", nargs="*", help="system files named {family}_n{n}.toml")
    ap.add_argument("--dir", help="directory of {family}_n{n}.toml files (bench_scaling --write-systems)")
    ap.add_argument("--family", default="trig_chain,poly_chain,pendulum_chain")
    ap.add_argument("--min-n", type=int, default=3)
    ap.add_argument("--max-n", type=int, default=12)
    ap.add_argument("--cap", type=float, default=60.0, help="wall-time cap per sample, seconds")
    a = ap.parse_args()

    jobs = []  # (family, n, path) in run order
    if a.dir:
        for family in [s.strip() for s in a.family.split(",") if s.strip()]:
            for n in range(a.min_n, a.max_n + 1):
                path = os.path.join(a.dir, f"{family}_n{n}.toml")
                if not os.path.exists(path):
                    sys.exit(f"sympy_scaling.py: {path} does not exist (write it with bench_scaling --write-systems)")
                jobs.append((family, n, path))
    for path in a.files:
        m = FILE_RE.match(os.path.basename(path))
        if not m:
            sys.exit(f"sympy_scaling.py: {path}: expected a name {{family}}_n{{n}}.toml")
        jobs.append((m["family"], int(m["n"]), path))
    if not jobs:
        ap.error("give --dir DIR or system files")

    warm_up()
    stopped = set()
    for family, n, path in jobs:
        if family in stopped:
            continue
        rec = measure(family, n, path, a.cap)
        print(json.dumps(rec), flush=True)
        shown = f"{rec['seconds']:.4f} s (median of {rec['repeats']})" if rec["status"] == "ok" else ""
        print(f"sympy_scaling: {family} n = {n}: {rec['status']} {shown}", file=sys.stderr, flush=True)
        if rec["status"] != "ok":
            stopped.add(family)


if __name__ == "__main__":
    main()
