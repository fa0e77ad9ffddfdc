"""Episode metrics (one row per episode) and their aggregation into the paper's figures (§7).

Definitions follow the authors' result sheets: system energy and HP costs are summed over the
explorers (initial minus remaining; a dead explorer has 0 HP left); "average" figures divide
by the number of explorers; "per alien killed" figures divide by the aliens put out of action
(dead or retreated, see the world's rules); per-won-round costs are the mean over trials
divided by the win rate, which only makes sense over many rows, so :func:`aggregate` does it.
Ratios with a zero denominator are ``None`` (JSON null), never NaN or infinity, so rows stay
valid JSON.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from gutlab.explore.world import ExploreWorld

OUTCOMES = ("win", "loss", "timeout")


def _ratio(num: float, den: float) -> float | None:
    return float(num) / float(den) if den else None


def episode_row(world: ExploreWorld, **extra: Any) -> dict[str, Any]:
    """The metrics row of a finished (or interrupted) episode; ``extra`` keys are added first.

    Every value is a plain Python bool, int, float, str or None.
    """
    sc = world.scenario
    e, a = world.explorers, world.aliens
    n, m = len(e.hp), len(a.hp)
    energy_cost = float(np.sum(sc.explorers.energy - e.energy))
    hp_cost = float(np.sum(sc.explorers.hp - e.hp))
    lost = int(np.sum(world.explorers_lost))
    killed = int(np.sum(world.aliens_out))
    row: dict[str, Any] = dict(extra)
    row.update(
        scenario=sc.name,
        n_explorers=n,
        n_aliens=m,
        outcome=world.outcome or "timeout",
        won=world.outcome == "win",
        steps=int(world.step_count),
        seconds=float(world.step_count * sc.dt),
        system_energy_cost=energy_cost,
        system_hp_cost=hp_cost,
        explorer_avg_energy_cost=_ratio(energy_cost, n),
        explorer_avg_hp_cost=_ratio(hp_cost, n),
        explorers_lost=lost,
        explorers_dead=int(np.sum(e.dead)),
        explorers_retreated=int(np.sum(e.retreated & ~e.dead)),
        explorers_depleted=int(np.sum((e.energy <= 0) & ~e.dead & ~e.retreated)),
        aliens_killed=killed,
        aliens_dead=int(np.sum(a.dead)),
        aliens_retreated=int(np.sum(a.retreated & ~a.dead)),
        alien_system_hp_cost=float(np.sum(sc.aliens.hp - a.hp)),
        alien_system_energy_cost=float(np.sum(sc.aliens.energy - a.energy)),
        explorers_lost_per_alien_killed=_ratio(lost, killed),
        hp_cost_per_alien_killed=_ratio(hp_cost, killed),
        energy_cost_per_alien_killed=_ratio(energy_cost, killed),
        decisions=int(world.decisions),
        decision_mix=dict(sorted(world.decision_mix.items())),
        attack_share=_ratio(world.attack_decisions, world.engaged_decisions),
        mean_groups=_ratio(world.groups_decided, world.engaged_decisions),
        mean_deciding_groups=_ratio(world.deciding_groups, world.step_count),
        communication_rounds=int(np.sum(e.comms)),
        explorer_attacks=int(np.sum(e.attacks)),
        alien_attacks=int(np.sum(a.attacks)),
    )
    return row


def aggregate(rows: Iterable[Mapping[str, Any]]) -> dict[str, Any]:
    """Trial-level summary of rows of one (scenario, method) cell: the tables' numbers.

    ``win_rate`` (WR), ``energy_cost_per_win`` (C_se/w) and ``hp_cost_per_win`` (C_shp/w) are
    the mean system cost over all trials divided by the win rate (None without a win);
    ``lost_per_win`` is explorers lost per winning round; the other means average the rows.
    """
    rows = list(rows)
    if not rows:
        return {"trials": 0}
    wins = np.array([bool(r["won"]) for r in rows])
    wr = float(wins.mean())

    def mean(key: str) -> float | None:
        vals = [r[key] for r in rows if r.get(key) is not None]
        return float(np.mean(vals)) if vals else None

    energy, hp, lost = mean("system_energy_cost"), mean("system_hp_cost"), mean("explorers_lost")
    return {
        "trials": len(rows),
        "win_rate": wr,
        "timeouts": int(sum(r["outcome"] == "timeout" for r in rows)),
        "energy_cost_per_win": energy / wr if wr and energy is not None else None,
        "hp_cost_per_win": hp / wr if wr and hp is not None else None,
        "lost_per_win": lost / wr if wr and lost is not None else None,
        "explorer_avg_energy_cost": mean("explorer_avg_energy_cost"),
        "explorer_avg_hp_cost": mean("explorer_avg_hp_cost"),
        "explorers_lost_per_alien_killed": mean("explorers_lost_per_alien_killed"),
        "hp_cost_per_alien_killed": mean("hp_cost_per_alien_killed"),
        "mean_steps": mean("steps"),
    }
