"""The cover comparison over many task draws, no RL: how often a held-out task lies within epsilon of a member.

Each trained experiment covers one fixed draw of training and held-out tasks, so PACMAN's cover against
KMeans++'s there is one clustering instance. Here the draw itself is the unit: for each of N draws per family
(HalfCheetahVel and forward/backward: the family's random 30 training and 20 held-out targets at seed d;
Meta-World MT50: a random 30/20 split of the 50 shipped Phi-3 embeddings), the training tasks are covered by
  - PACMAN's cover (GIA for the one-number families, the gradient cover for the embeddings, as the specs do),
  - KMeans++ (its K centres, with the same epsilon),
  - K training tasks chosen at random as representatives,
and the fraction of held-out tasks within epsilon of a representative is counted. For forward/backward also:
how often the selector (nearest representative) sends a held-out target to a member whose training tasks all
lie in the other direction (a backward-running member for a forward target, or the reverse), and how often to
a member whose tasks straddle both directions.

    results.json    per family and method, the fraction per draw and its summary
    results.md      the table (mean, 95 % t interval over draws, the draws where the method covers all)
    cover_draws.png the distribution of the held-out fraction per family and method
"""

from __future__ import annotations

import json
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from pacman_ros.committee import KMEANS, build_cover
from pacman_ros.committee.cover import evaluate_cover, select_member
from pacman_ros.committee.directory import atomic_write
from pacman_ros.experiments.statistics import mean_ci

RANDOM = "random"  # K training tasks drawn at random as the representatives
GIA, GRADIENT = "gia", "gradient"  # PACMAN's cover methods here (committee.METHODS)


@dataclass(frozen=True)
class DrawFamily:
    """A family of draws: how to draw (training, held-out) parameters, and the cover settings of its specs."""

    name: str
    k: int
    epsilon: float
    method: str  # PACMAN's cover method for this family
    draw: Callable[[int], tuple[np.ndarray, np.ndarray]]
    signed: bool = False  # targets of two directions (forward/backward): count the wrong-direction selections


def _velocity_draw(fwdback: bool) -> Callable[[int], tuple[np.ndarray, np.ndarray]]:
    from pacman_ros.tasks.halfcheetah_vel import HalfCheetahFwdBackFamily, HalfCheetahVelFamily

    kind = HalfCheetahFwdBackFamily if fwdback else HalfCheetahVelFamily

    def draw(seed: int) -> tuple[np.ndarray, np.ndarray]:
        family = kind(seed=seed)
        return family.params_matrix("train"), family.params_matrix("test")

    return draw


def _mt50_draw(seed: int) -> tuple[np.ndarray, np.ndarray]:
    from pacman_ros.tasks.registry import get_family

    params = get_family("metaworld_mt50_phi3").params_matrix("all")
    order = np.random.default_rng(seed).permutation(len(params))
    return params[order[:30]], params[order[30:]]


def draw_families() -> dict[str, DrawFamily]:
    """The three families, with K, epsilon and the cover method of experiments/*.yaml."""
    return {
        f.name: f
        for f in (
            DrawFamily("halfcheetah_vel", 3, 0.5, GIA, _velocity_draw(False)),
            DrawFamily("halfcheetah_fwdback", 3, 1.0, GIA, _velocity_draw(True), signed=True),
            DrawFamily("metaworld_mt50_phi3", 3, 0.8, GRADIENT, _mt50_draw),
        )
    }


def _representatives(family: DrawFamily, method: str, train: np.ndarray, seed: int) -> tuple[np.ndarray, list]:
    """(K, d) representatives and each member's training tasks (indices into ``train``)."""
    if method == RANDOM:
        chosen = np.random.default_rng(seed).choice(len(train), family.k, replace=False)
        reps = train[chosen]
        return reps, evaluate_cover(train, reps, family.epsilon).memberships
    cover = build_cover(train, family.k, family.epsilon, method=method, seed=seed)
    return cover.representatives, cover.memberships


def _direction(targets: np.ndarray) -> set[bool]:
    return {bool(t >= 0) for t in targets}


def one_draw(family: DrawFamily, seed: int) -> dict[str, dict[str, float]]:
    """Per method: the held-out fraction within epsilon (and, for a signed family, the wrong-direction and the
    straddling selections' fractions) at draw ``seed``."""
    train, test = family.draw(seed)
    out: dict[str, dict[str, float]] = {}
    for method in (family.method, KMEANS, RANDOM):
        reps, members = _representatives(family, method, train, seed)
        row = {"held_out_covered": evaluate_cover(test, reps, family.epsilon).coverage}
        if family.signed:
            wrong = mixed = 0
            for theta in test:
                member = select_member(theta, reps, family.epsilon).member
                ways = _direction(train[members[member], 0])
                wrong += ways == {not bool(theta[0] >= 0)}
                mixed += len(ways) == 2
            row |= {"other_direction": wrong / len(test), "both_directions": mixed / len(test)}
        out["pacman" if method == family.method else method] = row
    return out


def run_draws(draws: int, families: list[str], out: Path, progress: bool = True) -> list[Path]:
    """``draws`` draws of each family; writes results.json, results.md and cover_draws.png into ``out``."""
    known = draw_families()
    unknown = sorted(set(families) - set(known))
    if unknown:
        raise ValueError(f"unknown family(s) {', '.join(unknown)}; known: {', '.join(known)}")
    doc: dict[str, Any] = {"draws": draws, "families": {}}
    for name in families:
        family = known[name]
        rows = []
        for seed in range(draws):
            rows.append(one_draw(family, seed))
            if progress:
                print(f"\r{name}: {seed + 1}/{draws} draws", end="", flush=True)
        if progress:
            print()
        methods = {m: {key: [r[m][key] for r in rows] for key in rows[0][m]} for m in rows[0]}
        doc["families"][name] = {
            "k": family.k,
            "epsilon": family.epsilon,
            "pacman_method": family.method,
            "methods": {
                m: {key: {"per_draw": v} | mean_ci(v) for key, v in keys.items()} for m, keys in methods.items()
            },
        }
    out.mkdir(parents=True, exist_ok=True)
    atomic_write(out / "results.json", json.dumps(doc, indent=1).encode())
    atomic_write(out / "results.md", _markdown(doc).encode())
    return [out / "results.json", out / "results.md", _plot(doc, out / "cover_draws.png")]


def _markdown(doc: dict[str, Any]) -> str:
    lines = [
        f"# Held-out tasks within epsilon of a member, over {doc['draws']} task draws per family",
        "",
        "Per draw: the family's training and held-out tasks drawn anew (HalfCheetah: 30 and 20 targets at family "
        "seed d; MT50: a random 30/20 split of the 50 Phi-3 embeddings), the training tasks covered by PACMAN's "
        "cover, by KMeans++ and by K random training tasks, and the fraction of held-out tasks within epsilon of a "
        "representative counted. Mean over draws ± 95 % t interval (n = draws); 'all covered': the draws where "
        "every held-out task is within epsilon. For forward/backward: the fraction of held-out targets the "
        "selector sends to a member trained only on the other direction, and to one trained on both.",
        "",
        "| family | K | epsilon | method | held-out within epsilon | all covered | other direction | both directions |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for name, fam in doc["families"].items():
        for method, keys in fam["methods"].items():
            covered = keys["held_out_covered"]
            label = f"pacman ({fam['pacman_method']})" if method == "pacman" else method
            cells = [f"{covered['mean']:.3f} ± {covered['ci95']:.3f}",
                     f"{sum(v == 1.0 for v in covered['per_draw'])} of {covered['n']}"]  # fmt: skip
            for key in ("other_direction", "both_directions"):
                cells.append(f"{keys[key]['mean']:.3f} ± {keys[key]['ci95']:.3f}" if key in keys else "-")
            lines.append(f"| {name} | {fam['k']} | {fam['epsilon']} | {label} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def _plot(doc: dict[str, Any], path: Path) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from pacman_ros.experiments.report import save_figure

    families = doc["families"]
    fig, axes = plt.subplots(1, len(families), figsize=(4 * len(families), 3.6), squeeze=False)
    for ax, (name, fam) in zip(axes[0], families.items()):
        methods = list(fam["methods"])
        data = [fam["methods"][m]["held_out_covered"]["per_draw"] for m in methods]
        ax.boxplot(data, showmeans=True)
        ax.set_xticks(range(1, len(methods) + 1), methods)
        ax.set_ylim(-0.02, 1.02)
        ax.set_title(f"{name}\nK={fam['k']}, epsilon={fam['epsilon']}", fontsize=9)
        ax.set_ylabel("held-out tasks within epsilon")
    fig.suptitle(f"{doc['draws']} draws of training and held-out tasks per family (triangles: means)", fontsize=9)
    return save_figure(fig, path)
