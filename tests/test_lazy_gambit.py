"""pygambit is imported only when a mixed sub-game reaches it (its import costs about 0.8 s)."""

from __future__ import annotations

import subprocess
import sys

PROBE = """
import sys
import numpy as np
from gutlab.tree import load_game
saddle = {"name": "saddle", "levels": {"what": {
    "objective": "max", "ally": ["a", "b"], "adversary": ["c", "d"],
    "payoff": {"table": [[3, 1], [4, 2]]}}}}  # pure saddle point (b, d): no Gambit needed
tree = load_game(saddle, source="saddle.yaml", solver="gambit")
print("after load:", "pygambit" in sys.modules, tree.solve().path)
from gutlab.plugins.gambit import lp_solve
print("after plugin import:", "pygambit" in sys.modules)
x, y = lp_solve(np.array([[1.0, 0.0], [0.0, 1.0]]))
print("after mixed solve:", "pygambit" in sys.modules, np.round(x, 6).tolist())
"""


def test_pygambit_is_imported_only_by_a_mixed_solve():
    result = subprocess.run([sys.executable, "-c", PROBE], capture_output=True, text=True,
                            timeout=120)
    assert result.returncode == 0, result.stderr
    assert result.stdout.splitlines() == ["after load: False ('b',)",
                                          "after plugin import: False",
                                          "after mixed solve: True [0.5, 0.5]"]


GREEDY_PROBE = """
import sys
from gutlab.cli import main
try:
    main(["run", "scenario=robotarium_1v1", "method=greedy", "scenario.max_steps=30",
          "hydra.run.dir=" + sys.argv[1]])
finally:
    print("pygambit imported:", "pygambit" in sys.modules)
"""


def test_a_robotarium_greedy_episode_never_imports_pygambit(tmp_path):
    result = subprocess.run([sys.executable, "-c", GREEDY_PROBE, str(tmp_path / "run")],
                            capture_output=True, text=True, timeout=300)
    assert (tmp_path / "run" / "result.json").exists(), result.stderr
    assert result.stdout.splitlines()[-1] == "pygambit imported: False"
