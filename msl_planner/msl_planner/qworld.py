"""The §6.3 Q-learning world (Fig. 6.1): 30 × 20 cells, walls, absorbing cells, a door, a goal.

The thesis shows the world only as a picture (walls white, absorbing states
red, the door blue, the goal green) and gives no coordinates; this layout
has the same ingredients: a wall splits the world, with a door (``D``) that
toggles between episodes and a gap at the southern end; absorbing penalty
cells (``X``) are scattered on both routes; the goal (``G``) sits behind a
second wall on the eastern side; ``S`` is the start used for scoring.

With the door open the shortest route from ``S`` to ``G`` goes through the
door (about 24 moves); with the door closed it goes round through the gap
(about 50 moves).

Pure numpy; no rclpy.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from msl_planner.errors import MdpConfigError
from msl_planner.mdp import GridMDP, grid_mdp, parse_ascii_grid

#: Fig. 6.1-style world; first line is the northern-most row (row 19).
WORLD_6_1 = """
..............#...............
..............#...............
..............#....X..........
..S...........#...........G...
..............#...............
..............D.......#.......
..............#.......#.......
.....X........#.......#....X..
..............#.......#.......
..............#.......#.......
########......#.......#.......
..............#...X...#.......
..............#.......#.......
..............#.......#.......
.........X....#...............
..............#...............
..............#.....X.........
..............................
...........X..................
..............................
"""


@dataclass(frozen=True, eq=False)
class DoorWorld:
    """The two MDPs of a door world and the start state of each.

    Attributes:
        names: ("door open", "door closed").
        mdps: the two grid MDPs (the closed door is an obstacle).
        starts: start state of each MDP (state indices differ between them).
        masks: the parsed masks of the ASCII map (see :func:`parse_ascii_grid`).
    """

    names: tuple[str, ...]
    mdps: tuple[GridMDP, ...]
    starts: tuple[int, ...]
    masks: dict[str, np.ndarray]


def door_world(
    text: str = WORLD_6_1,
    *,
    p_intended: float = 0.8,
    living_cost: float = 1.0,
    goal_reward: float = 100.0,
    penalty_reward: float = -100.0,
    gamma: float = 1.0,
    connectivity: int = 4,
) -> DoorWorld:
    """Build the door-open and door-closed MDPs of an ASCII door world.

    The thesis's agents move UP, DOWN, LEFT, RIGHT (§3.5), hence 4 moves by default.

    Raises:
        MdpConfigError: the map has no start or no goal, or more than one start.
    """
    masks = parse_ascii_grid(text)
    if masks["start"].sum() != 1:
        raise MdpConfigError("map", "expected exactly one start cell 'S'")
    if not masks["goal"].any():
        raise MdpConfigError("map", "expected at least one goal cell 'G'")
    start_rc = np.argwhere(masks["start"])[0]
    mdps = []
    starts = []
    for closed in (False, True):
        occ = masks["occupied"] | (masks["door"] if closed else np.zeros_like(masks["door"]))
        mdp = grid_mdp(
            occ,
            masks["goal"],
            penalties=masks["penalty"],
            connectivity=connectivity,
            p_intended=p_intended,
            living_cost=living_cost,
            metric_costs=False,
            goal_reward=goal_reward,
            penalty_reward=penalty_reward,
            gamma=gamma,
        )
        mdps.append(mdp)
        starts.append(int(mdp.state_index[start_rc[0], start_rc[1]]))
    return DoorWorld(("door open", "door closed"), tuple(mdps), tuple(starts), masks)
