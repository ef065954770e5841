"""Parameter study: run scenarios/sweeps/parameter_study.toml into runs/parameter_study (resumable:
a rerun computes only missing points) and draw media/study_*.png.

    python scenarios/parameter_study.py [--workers N] [--scheduler ADDRESS] [--out DIR] [--plot-only]

Reference point of the one-parameter families: h = 0.05, rigid clamp (alpha = beta = inf),
F1 = 30 (mu_B = 1, F_Bmax = 60), mu1 = 0.2. Lengths are shown in h^2 (the small-deformation scaling).
"""
from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from rodsim.sweep import load_records, load_sweep, run_sweep  # noqa: E402

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
SWEEP = HERE / "sweeps" / "parameter_study.toml"
MEDIA = ROOT / "media"
REF = {"channel.h": 0.05, "clamp.alpha": math.inf, "clamp.beta": math.inf, "clamp.preload": 30.0, "walls.mu": 0.2}
LABEL = {"channel.h": "h", "clamp.alpha": "alpha", "clamp.beta": "beta", "clamp.preload": "F1 (mu_B = 1)",
         "walls.mu": "mu1"}
PATTERNS = ["none", "rolling_point", "rolling_sliding_point", "rolling_line", "sliding_line", "multiple"]


def _table(out):
    """One dict per point of the sweep: its full parameters (defaults of the reference filled in),
    record. Records in ``out`` of points no longer in the sweep (another sweep file, or a scene whose
    defaults have changed: rodsim.sweep.point_key) are left out."""
    sweep, records = load_sweep(SWEEP), load_records(out)
    rows = []
    for rec in (records[k] for k in map(sweep.key_of, sweep.points) if k in records):
        p = dict(REF)
        p.update({k: (math.inf if v == "inf" else v) for k, v in rec["point"].items()})
        rows.append((p, rec))
    return rows


def _select(rows, **fixed):
    keys = {k.replace("__", "."): v for k, v in fixed.items()}
    return [(p, r) for p, r in rows if all(p[k] == v for k, v in keys.items())]


def _fmt(v):
    return "inf" if v == math.inf else f"{v:g}"


def _metric(rec, name, h):
    if rec["status"] != "ok":
        return np.nan
    v = rec["metrics"].get(name)
    if v is None:
        return np.nan
    return float(v) / (h * h) if name in ("lost_motion", "backlash") else float(v)


def curves(rows, path):
    fams = ["channel.h", "clamp.alpha", "clamp.beta", "clamp.preload", "walls.mu"]
    fig, axes = plt.subplots(1, 5, figsize=(19, 4.0), sharey=True)
    for ax, fam in zip(axes, fams):
        fixed = {k: v for k, v in REF.items() if k != fam}
        sel = [(p, r) for p, r in rows if all(p[k] == v for k, v in fixed.items()) and r["status"] == "ok"]
        sel.sort(key=lambda pr: pr[0][fam])
        cmap = plt.get_cmap("viridis", max(len(sel), 2))
        for i, (p, r) in enumerate(sel):
            h = p["channel.h"]
            c = r["curve"]
            ax.plot(np.r_[0, c["dlA"]] / h ** 2, np.r_[0, c["dlB"]] / h ** 2, color=cmap(i), lw=1.6,
                    label=f"{LABEL[fam].split(' ')[0]} = {_fmt(p[fam])}")
        ax.set_title(f"varying {LABEL[fam]}")
        ax.set_xlabel("Delta_lA / h^2")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, loc="upper left")
    axes[0].set_ylabel("Delta_lB / h^2")
    fig.suptitle("Output end B against input end A (load and unload); reference h = 0.05, rigid clamp, "
                 "F1 = 30, mu1 = 0.2", fontsize=11)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def _map(ax, rows, xkey, ykey, metric, fixed, title, cmap="magma"):
    sel = [(p, r) for p, r in rows if all(p[k] == v for k, v in fixed.items())]
    xs = sorted({p[xkey] for p, _ in sel})
    ys = sorted({p[ykey] for p, _ in sel})
    Z = np.full((len(ys), len(xs)), np.nan)
    for p, r in sel:
        Z[ys.index(p[ykey]), xs.index(p[xkey])] = _metric(r, metric, p["channel.h"])
    im = ax.imshow(Z, origin="lower", aspect="auto", cmap=cmap)
    for i in range(len(ys)):
        for j in range(len(xs)):
            txt = "-" if np.isnan(Z[i, j]) else f"{Z[i, j]:.3g}"
            ax.text(j, i, txt, ha="center", va="center", fontsize=7,
                    color="w" if np.isnan(Z[i, j]) or Z[i, j] < np.nanmean(Z) else "k")
    ax.set_xticks(range(len(xs)), [_fmt(v) for v in xs])
    ax.set_yticks(range(len(ys)), [_fmt(v) for v in ys])
    ax.set_xlabel(LABEL[xkey])
    ax.set_ylabel(LABEL[ykey])
    ax.set_title(title, fontsize=9)
    plt.colorbar(im, ax=ax, shrink=0.8)


def maps(rows, metric, name, path, unit):
    rigid = {"clamp.alpha": math.inf, "clamp.beta": math.inf}
    fig, axes = plt.subplots(1, 3, figsize=(16, 4.4))
    _map(axes[0], rows, "clamp.preload", "walls.mu", metric, dict(rigid, **{"channel.h": 0.05}),
         f"{name} ({unit}), h = 0.05, rigid clamp")
    _map(axes[1], rows, "clamp.alpha", "clamp.beta", metric, {"channel.h": 0.05, "clamp.preload": 30.0, "walls.mu": 0.2},
         f"{name} ({unit}), h = 0.05, F1 = 30, mu1 = 0.2")
    _map(axes[2], rows, "channel.h", "clamp.preload", metric, dict(rigid, **{"walls.mu": 0.2}),
         f"{name} ({unit}), rigid clamp, mu1 = 0.2")
    fig.suptitle(f"{name}; '-': B never slips (or the point failed)" if metric == "lost_motion" else name, fontsize=11)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def pattern_map(rows, path):
    from matplotlib.colors import ListedColormap
    colors = ["#dddddd", "#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd"]
    panels = [("clamp.preload", "walls.mu", {"channel.h": 0.05, "clamp.alpha": math.inf, "clamp.beta": math.inf},
               "h = 0.05, rigid clamp"),
              ("clamp.alpha", "clamp.beta", {"channel.h": 0.05, "clamp.preload": 30.0, "walls.mu": 0.2},
               "h = 0.05, F1 = 30, mu1 = 0.2"),
              ("channel.h", "clamp.preload", {"clamp.alpha": math.inf, "clamp.beta": math.inf, "walls.mu": 0.2},
               "rigid clamp, mu1 = 0.2")]
    fig, axes = plt.subplots(1, 3, figsize=(16, 4.4))
    for ax, (xk, yk, fixed, title) in zip(axes, panels):
        sel = [(p, r) for p, r in rows if all(p[k] == v for k, v in fixed.items())]
        xs = sorted({p[xk] for p, _ in sel})
        ys = sorted({p[yk] for p, _ in sel})
        Z = np.full((len(ys), len(xs)), np.nan)
        for p, r in sel:
            pat = r["metrics"].get("pattern_at_protrusion") if r["status"] == "ok" else None
            if pat is not None:
                Z[ys.index(p[yk]), xs.index(p[xk])] = PATTERNS.index(pat)
        ax.imshow(Z, origin="lower", aspect="auto", cmap=ListedColormap(colors), vmin=-0.5, vmax=5.5)
        for i in range(len(ys)):
            for j in range(len(xs)):
                txt = "no slip" if np.isnan(Z[i, j]) else PATTERNS[int(Z[i, j])].replace("_", "\n")
                ax.text(j, i, txt, ha="center", va="center", fontsize=6)
        ax.set_xticks(range(len(xs)), [_fmt(v) for v in xs])
        ax.set_yticks(range(len(ys)), [_fmt(v) for v in ys])
        ax.set_xlabel(LABEL[xk])
        ax.set_ylabel(LABEL[yk])
        ax.set_title(title, fontsize=9)
    fig.suptitle("Contact pattern when B starts to slip (protrusion)", fontsize=11)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=str(ROOT / "runs" / "parameter_study"))
    ap.add_argument("--workers", type=int, default=None)
    ap.add_argument("--scheduler", default=None)
    ap.add_argument("--plot-only", action="store_true")
    args = ap.parse_args(argv)
    if not args.plot_only:
        info = run_sweep(SWEEP, args.out, workers=args.workers, scheduler=args.scheduler)
        print(f"{info['table']}: {info['points']} points ({info['ok']} ok, {info['failed']} failed), "
              f"{info['computed']} computed now", file=sys.stderr)
    rows = _table(args.out)
    n_sweep = len(load_sweep(SWEEP).points)
    MEDIA.mkdir(exist_ok=True)
    outputs = [MEDIA / "study_curves.png", MEDIA / "study_lost_motion.png", MEDIA / "study_hysteresis.png",
               MEDIA / "study_backlash.png", MEDIA / "study_pattern.png"]
    curves(rows, outputs[0])
    maps(rows, "lost_motion", "Lost motion Delta_lA*", outputs[1], "h^2")
    maps(rows, "loop_area", "Hysteresis loop area = dissipated work", outputs[2], "EI/L")
    maps(rows, "backlash", "Backlash on unloading", outputs[3], "h^2")
    pattern_map(rows, outputs[4])
    for p in outputs:
        print(f"{p} ({p.stat().st_size / 1e3:.0f} kB)", file=sys.stderr)
    print(f"{len(rows)} of {n_sweep} points plotted", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
